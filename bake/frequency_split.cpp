// The frequency split of Watson, O'Brien and Wright, "Towards a perceptual method of blending
// for image-based models", §7: Marr-Hildreth edges (Marr and Hildreth 1980) on the perceptual
// (sRGB-encoded) luma pick out the edges that produce Mach bands; inside a feathered region
// around them the photo is replaced by its Gaussian blur in linear light (t_n, to be blended
// smoothly between cameras) and the remainder t_m = t - t_n carries the edges (taken from
// almost one camera).

#include "bake/frequency_split.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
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

// The feathered region's alpha at distance d (pixels) from the nearest edge pixel.
inline float region_alpha(float d, float R, float F) {
  if (d <= R) return 1.f;
  if (d < R + F) return 1.f - smoothstep01((d - R) / F);
  return 0.f;
}

int filter_radius(float sigma) { return int(std::min(std::ceil(4.f * sigma), 1e9f)); }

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
        const float a = region_alpha(r.alpha.pixels[p], R, F);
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
  const int radius = filter_radius(options.sigma_g);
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

int split_band_margin(const SplitOptions& options) {
  // Output row y reads: the blur, photo rows y +- r_blur; alpha, edge pixels within the distance
  // transform's cap (R + F, rounded up: its column pass looks ceil(R + F) + 1 rows away); an edge
  // at row e, the LoG at rows e +- 1 (zero-crossing pairs), which reads luma rows +- r_log.
  const int r_log = std::max(1, filter_radius(effective_sigma_e(options)));
  const int r_blur = filter_radius(options.sigma_g);
  const int cap_rows = int(std::ceil(effective_region_radius(options) + effective_feather(options)));
  return std::max(r_blur, cap_rows + 1 + 1 + r_log) + 1;
}

Status frequency_split_rows(int w, int h, const RowReader& read_rows, const SplitOptions& options,
                            float* tn_tm, int band_rows) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (w <= 0 || h <= 0) return Status::error("frequency split: empty image");
  const float sigma_e = effective_sigma_e(options);
  const float R = effective_region_radius(options), F = effective_feather(options);
  const int r_log = std::max(1, filter_radius(sigma_e)), r_blur = filter_radius(options.sigma_g);
  const int margin = split_band_margin(options);
  band_rows = std::max(band_rows, 1);
  // The filters cap their radii at the image's larger side and the distance transform its reach
  // at width + height: with radii below the width a band (as wide as the photo) caps nothing the
  // whole image would not.
  const bool whole = h <= band_rows + 2 * margin || r_log >= w || r_blur >= w || !(R + F < float(w));
  const size_t ws = size_t(w);
  if (whole) {
    Image photo(w, h, 3);
    MACHTEX_RETURN_IF_ERROR(read_rows(0, h, photo.pixels.data()));
    auto split = frequency_split(photo, options);
    if (!split) return split.status();
    const float* tn = split->t_n.pixels.data();
    const float* tm = split->t_m.pixels.data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, photo.pixel_count(), 1 << 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i < r.end(); ++i)
                          for (int k = 0; k < 3; ++k) {
                            tn_tm[i * 6 + k] = tn[i * 3 + k];
                            tn_tm[i * 6 + 3 + k] = tm[i * 3 + k];
                          }
                      });
    return Status::ok();
  }

  Image band;
  std::vector<uint8_t> rows;
  for (int y0 = 0; y0 < h; y0 += band_rows) {
    const int y1 = std::min(h, y0 + band_rows);
    const int a = std::max(0, y0 - margin), b = std::min(h, y1 + margin);
    const int bh = b - a;
    band.width = w;
    band.height = bh;
    band.channels = 3;
    band.pixels.resize(ws * size_t(bh) * 3);
    MACHTEX_RETURN_IF_ERROR(read_rows(a, b, band.pixels.data()));
    // The whole-image steps on the band (frequency_split above); rows [y0, y1) are exact.
    const std::vector<uint8_t> edges = marr_hildreth_edges(fast_srgb_luma(band), sigma_e, options.edge_threshold);
    std::vector<float> alpha = distance_transform(edges, w, bh, R + F);
    rows.assign(size_t(bh), 0);
    tbb::parallel_for(tbb::blocked_range<int>(y0 - a, y1 - a, 16), [&](const tbb::blocked_range<int>& range) {
      for (int y = range.begin(); y < range.end(); ++y) {
        bool any = false;
        float* al = alpha.data() + size_t(y) * ws;
        const float* t = band.row(y);
        float* out = tn_tm + size_t(a + y) * ws * 6;
        for (size_t x = 0; x < ws; ++x) {
          al[x] = region_alpha(al[x], R, F);
          any = any || al[x] > 0.f;
          for (int k = 0; k < 3; ++k) {
            out[x * 6 + size_t(k)] = t[x * 3 + size_t(k)];
            out[x * 6 + 3 + size_t(k)] = 0.f;
          }
        }
        rows[size_t(y)] = any;
      }
    });
    gaussian_blur_rows(band, options.sigma_g, r_blur, rows, [&](int y, const float* blurred) {
      const float* al = alpha.data() + size_t(y) * ws;
      const float* t = band.row(y);
      float* out = tn_tm + size_t(a + y) * ws * 6;
      for (size_t x = 0; x < ws; ++x) {
        if (al[x] == 0.f) continue;
        for (size_t k = 0; k < 3; ++k) {
          const float v = t[x * 3 + k] + al[x] * (blurred[x * 3 + k] - t[x * 3 + k]);
          out[x * 6 + k] = v;
          out[x * 6 + 3 + k] = t[x * 3 + k] - v;
        }
      }
    });
  }
  return Status::ok();
}

}  // namespace machtex
