// The frequency split of Watson, O'Brien and Wright, "Towards a perceptual method of blending
// for image-based models", §7: Marr-Hildreth edges (Marr and Hildreth 1980) on the perceptual
// (sRGB-encoded) luma pick out the edges that produce Mach bands; inside a feathered region
// around them the photo is replaced by its Gaussian blur in linear light (t_n, to be blended
// smoothly between cameras) and the remainder t_m = t - t_n carries the edges (taken from
// almost one camera).

#include "bake/frequency_split.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

#include "bake/image_filters.h"

namespace machtex {

namespace {

std::string number(float v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

Status positive(const char* name, float v, const char* unit) {
  if (std::isfinite(v) && v > 0.f) return Status::ok();
  return Status::error(std::string(name) + " must be a positive finite number" + unit +
                       " (got " + number(v) + ")");
}

Status non_negative(const char* name, float v, const char* unit) {
  if (std::isfinite(v) && v >= 0.f) return Status::ok();
  return Status::error(std::string(name) + " must be a finite number >= 0" + unit + " (got " +
                       number(v) + ")");
}

float smoothstep01(float u) { return u * u * (3.f - 2.f * u); }

}  // namespace

float effective_sigma_e(const SplitOptions& o) {
  if (o.pixels_per_degree > 0.f && o.cutoff_cycles_per_degree > 0.f) {
    const double cutoff_per_pixel = double(o.cutoff_cycles_per_degree) / o.pixels_per_degree;
    return float(std::sqrt(2.0 * std::log(2.0)) / (2.0 * M_PI * cutoff_per_pixel));
  }
  return o.sigma_e;
}

float effective_region_radius(const SplitOptions& o) {
  return o.region_radius > 0.f ? o.region_radius : 2.5f * o.sigma_g;
}

float effective_feather(const SplitOptions& o) { return o.feather > 0.f ? o.feather : o.sigma_g; }

Status validate(const SplitOptions& o) {
  MACHTEX_RETURN_IF_ERROR(non_negative("pixels_per_degree", o.pixels_per_degree, ""));
  MACHTEX_RETURN_IF_ERROR(non_negative("cutoff_cycles_per_degree", o.cutoff_cycles_per_degree, ""));
  if ((o.pixels_per_degree > 0.f) != (o.cutoff_cycles_per_degree > 0.f))
    return Status::error("pixels_per_degree and cutoff_cycles_per_degree must be given together (got " +
                         number(o.pixels_per_degree) + " and " + number(o.cutoff_cycles_per_degree) + ")");
  if (o.pixels_per_degree > 0.f)
    MACHTEX_RETURN_IF_ERROR(positive("sigma_e derived from the viewing condition", effective_sigma_e(o), " of pixels"));
  else
    MACHTEX_RETURN_IF_ERROR(positive("sigma_e", o.sigma_e, " of pixels"));
  MACHTEX_RETURN_IF_ERROR(positive("edge_threshold", o.edge_threshold, ""));
  MACHTEX_RETURN_IF_ERROR(positive("sigma_g", o.sigma_g, " of pixels"));
  MACHTEX_RETURN_IF_ERROR(non_negative("region_radius", o.region_radius, " of pixels"));
  MACHTEX_RETURN_IF_ERROR(non_negative("feather", o.feather, " of pixels"));
  return Status::ok();
}

std::vector<uint8_t> marr_hildreth_edges(const Image& luma, float sigma, float threshold) {
  return zero_crossings(scale_normalized_log(luma, sigma), threshold);
}

Result<SplitResult> frequency_split(const Image& linear, const SplitOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (linear.empty() || linear.width <= 0 || linear.height <= 0)
    return Status::error("frequency split: empty image");
  const int c = linear.channels;
  if (c != 1 && c != 3 && c != 4)
    return Status::error("frequency split: " + std::to_string(c) + " channels (expected 1, 3 or 4)");
  const int w = linear.width, h = linear.height;
  const int colour = c == 4 ? 3 : c;

  SplitResult r;
  r.sigma_e = effective_sigma_e(options);
  r.region_radius = effective_region_radius(options);
  r.feather = effective_feather(options);

  // 1. Edges on the perceptual luma.
  r.edges = marr_hildreth_edges(fast_srgb_luma(linear), r.sigma_e, options.edge_threshold);

  // 2. The feathered region from the exact distance to the nearest edge pixel.
  const float R = r.region_radius, F = r.feather;
  r.alpha.width = w;
  r.alpha.height = h;
  r.alpha.channels = 1;
  r.alpha.pixels = distance_transform(r.edges, w, h, R + F);  // turned into alpha in place
  std::vector<uint8_t> row_in_region(size_t(h), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y < range.end(); ++y) {
      bool any = false;
      for (int x = 0; x < w; ++x) {
        const size_t p = size_t(y) * w + x;
        const float d = r.alpha.pixels[p];
        float a = 0.f;
        if (d <= R) a = 1.f;
        else if (d < R + F) a = 1.f - smoothstep01((d - R) / F);
        r.alpha.pixels[p] = a;
        any = any || a > 0.f;
      }
      row_in_region[y] = any;
    }
  });

  // 3-4. t_n = t + alpha (G * t - t) in linear light, t_m = t - t_n; the blur is computed only
  // on rows that meet the region and consumed as it is produced.
  r.t_n = linear;
  r.t_m = Image(w, h, c, 0.f);
  Image colour_only;
  if (c == 4) {
    colour_only = Image(w, h, 3);
    for (size_t p = 0; p < linear.pixel_count(); ++p)
      for (int k = 0; k < 3; ++k) colour_only.pixels[p * 3 + k] = linear.pixels[p * 4 + k];
  }
  const int radius = int(std::min(std::ceil(4.f * options.sigma_g), 1e9f));
  gaussian_blur_rows(c == 4 ? colour_only : linear, options.sigma_g, radius, row_in_region,
                     [&](int y, const float* blurred) {
                       const float* a = r.alpha.row(y);
                       const float* t = linear.row(y);
                       float* tn = r.t_n.row(y);
                       float* tm = r.t_m.row(y);
                       for (int x = 0; x < w; ++x) {
                         if (a[x] == 0.f) continue;
                         for (int k = 0; k < colour; ++k) {
                           const size_t i = size_t(x) * c + k;
                           const float v = t[i] + a[x] * (blurred[size_t(x) * colour + k] - t[i]);
                           tn[i] = v;
                           tm[i] = t[i] - v;
                         }
                       }
                     });
  return r;
}

}  // namespace machtex
