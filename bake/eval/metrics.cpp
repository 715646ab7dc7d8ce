// The evaluation metrics of docs/method.md "The Mach band metric": the Mach band count of Watson, O'Brien and Wright
// (paper §6, Fig. 5: zero crossings of the scale-normalised LoG of the perceptual luma whose
// slope exceeds a threshold), its comparison against ground truth (spurious / missing bands,
// F1, edge fidelity), PSNR, SSIM (Wang, Bovik, Sheikh and Simoncelli, IEEE TIP 13(4), 2004) and
// popping in texture space.
//
// Sums are accumulated per row in double and added in row order, so every figure is the same for
// any thread count.

#include "bake/eval/metrics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bake/image_filters.h"
#include "runtime/check.h"

namespace machtex {

namespace {

template <class Body>
void parallel_rows(int height, int grain, Body&& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height, grain),
                    [&](const tbb::blocked_range<int>& range) {
                      for (int y = range.begin(); y < range.end(); ++y) body(y);
                    });
}

double ordered_sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}


// Pixels set in `a` with no pixel of `b` within Chebyshev `radius`.
size_t unmatched(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int width,
                 int height, int radius) {
  const std::vector<uint8_t> near_b = dilate(b, width, height, radius);
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, a.size(), 1 << 16), size_t(0),
      [&](const tbb::blocked_range<size_t>& r, size_t acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) acc += a[i] && !near_b[i];
        return acc;
      },
      [](size_t x, size_t y) { return x + y; });
}

// One tap pair of SSIM's vertical window: o* += g (f(up) + f(down)) for the five local sums
// (f = a, b, a^2, b^2, ab); with no down row (the centre tap), o* = g f(up).
void ssim_column_sums(const float* __restrict au, const float* __restrict bu,
                      const float* __restrict ad, const float* __restrict bd, float g, size_t n,
                      float* __restrict oa, float* __restrict ob, float* __restrict oaa,
                      float* __restrict obb, float* __restrict oab) {
  if (!ad) {
    for (size_t x = 0; x < n; ++x) {
      const float pa = au[x], pb = bu[x];
      oa[x] = g * pa;
      ob[x] = g * pb;
      oaa[x] = g * (pa * pa);
      obb[x] = g * (pb * pb);
      oab[x] = g * (pa * pb);
    }
    return;
  }
  for (size_t x = 0; x < n; ++x) {
    const float pau = au[x], pad = ad[x], pbu = bu[x], pbd = bd[x];
    oa[x] += g * (pau + pad);
    ob[x] += g * (pbu + pbd);
    oaa[x] += g * (pau * pau + pad * pad);
    obb[x] += g * (pbu * pbu + pbd * pbd);
    oab[x] += g * (pau * pbu + pad * pbd);
  }
}

}  // namespace

int mach_erosion_radius(const MachBandOptions& options) {
  return int(std::ceil(3.f * options.sigma)) + 1;
}

namespace {

MachBands mach_bands_in(const Image& luma, std::vector<uint8_t> eroded, const MachBandOptions& options) {
  const int w = luma.width, h = luma.height;
  MachBands m;
  m.eroded = std::move(eroded);
  m.response = scale_normalized_log(luma, options.sigma);
  m.bands = zero_crossings(m.response, options.threshold, m.eroded);

  std::vector<double> energy(size_t(h), 0.0);
  std::vector<size_t> inside(size_t(h), 0), bands(size_t(h), 0);
  parallel_rows(h, 32, [&](int y) {
    const size_t base = size_t(y) * w;
    double e = 0;
    size_t n = 0, b = 0;
    for (int x = 0; x < w; ++x) {
      if (!m.eroded[base + x]) continue;
      e += std::fabs(m.response.pixels[base + x]);
      ++n;
      b += m.bands[base + x];
    }
    energy[y] = e;
    inside[y] = n;
    bands[y] = b;
  });
  for (int y = 0; y < h; ++y) {
    m.eroded_count += inside[y];
    m.count += bands[y];
  }
  m.edge_energy = m.eroded_count ? ordered_sum(energy) / double(m.eroded_count) : 0.0;
  return m;
}

std::vector<uint8_t> eroded_mask(const std::vector<uint8_t>& mask, int w, int h, const MachBandOptions& options) {
  return erode(mask.empty() ? std::vector<uint8_t>(size_t(w) * h, 1) : mask, w, h, mach_erosion_radius(options));
}

}  // namespace

MachBands mach_bands(const Image& luma, const std::vector<uint8_t>& mask,
                     const MachBandOptions& options) {
  MACHTEX_CHECK_EQ(luma.channels, 1);
  MACHTEX_CHECK(mask.empty() || mask.size() == luma.pixel_count());
  return mach_bands_in(luma, eroded_mask(mask, luma.width, luma.height, options), options);
}

MachComparison compare_mach_bands(const MachBands& render, const MachBands& truth,
                                  const MachBandOptions& options) {
  const int w = render.response.width, h = render.response.height;
  MACHTEX_CHECK_EQ(w, truth.response.width);
  MACHTEX_CHECK_EQ(h, truth.response.height);
  const int radius = std::max(0, int(std::floor(options.match_radius)));
  MachComparison c;
  c.count = render.count;
  c.truth_count = truth.count;
  c.spurious = c.count ? unmatched(render.bands, truth.bands, w, h, radius) : 0;
  c.missing = c.truth_count ? unmatched(truth.bands, render.bands, w, h, radius) : 0;
  c.precision = c.count ? 1.0 - double(c.spurious) / double(c.count) : 1.0;
  c.recall = c.truth_count ? 1.0 - double(c.missing) / double(c.truth_count) : 1.0;
  const double pr = c.precision + c.recall;
  c.f1 = pr > 0 ? 2.0 * c.precision * c.recall / pr : 0.0;
  if (truth.edge_energy > 0)
    c.edge_fidelity = render.edge_energy / truth.edge_energy;
  else
    c.edge_fidelity = render.edge_energy > 0 ? std::numeric_limits<double>::infinity() : 1.0;
  return c;
}

size_t spurious_mach_bands_in(const MachBands& render, const MachBands& truth, const std::vector<uint8_t>& region,
                              const MachBandOptions& options) {
  const int w = render.response.width, h = render.response.height;
  MACHTEX_CHECK_EQ(w, truth.response.width);
  MACHTEX_CHECK_EQ(h, truth.response.height);
  MACHTEX_CHECK_EQ(region.size(), size_t(w) * h);
  std::vector<uint8_t> inside(render.bands.size());
  for (size_t i = 0; i < inside.size(); ++i) inside[i] = render.bands[i] && region[i];
  return unmatched(inside, truth.bands, w, h, std::max(0, int(std::floor(options.match_radius))));
}

namespace {

double psnr_impl(const Image& a, const Image& b, const std::vector<uint8_t>& mask, bool encode) {
  MACHTEX_CHECK_EQ(a.width, b.width);
  MACHTEX_CHECK_EQ(a.height, b.height);
  MACHTEX_CHECK_EQ(a.channels, b.channels);
  MACHTEX_CHECK(mask.empty() || mask.size() == a.pixel_count());
  const int w = a.width, h = a.height, c = a.channels;
  const int used = c >= 3 ? 3 : 1;
  std::vector<double> sse(size_t(h), 0.0);
  std::vector<size_t> inside(size_t(h), 0);
  const size_t row_floats = size_t(w) * c;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> ea, eb;
    if (encode) {
      ea.resize(row_floats);
      eb.resize(row_floats);
    }
    for (int y = range.begin(); y < range.end(); ++y) {
      const uint8_t* m = mask.empty() ? nullptr : mask.data() + size_t(y) * w;
      if (m && std::none_of(m, m + w, [](uint8_t v) { return v != 0; })) continue;
      const float* ra = a.row(y);
      const float* rb = b.row(y);
      if (encode) {
        linear_to_srgb_fast(ra, ea.data(), row_floats);
        linear_to_srgb_fast(rb, eb.data(), row_floats);
        ra = ea.data();
        rb = eb.data();
      }
      double s = 0;
      size_t n = 0;
      for (int x = 0; x < w; ++x) {
        if (m && !m[x]) continue;
        ++n;
        for (int k = 0; k < used; ++k) {
          const size_t i = size_t(x) * c + k;
          const double d = double(std::clamp(ra[i], 0.f, 1.f)) - double(std::clamp(rb[i], 0.f, 1.f));
          s += d * d;
        }
      }
      sse[y] = s;
      inside[y] = n;
    }
  });
  size_t n = 0;
  for (size_t v : inside) n += v;
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const double mse = ordered_sum(sse) / (double(n) * used);
  if (mse <= 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(1.0 / mse);
}

}  // namespace

double psnr(const Image& a, const Image& b, const std::vector<uint8_t>& mask) {
  return psnr_impl(a, b, mask, true);
}

double psnr_srgb(const Image& a, const Image& b, const std::vector<uint8_t>& mask) {
  return psnr_impl(a, b, mask, false);
}

double ssim(const Image& a, const Image& b, const std::vector<uint8_t>& mask) {
  MACHTEX_CHECK_EQ(a.channels, 1);
  MACHTEX_CHECK_EQ(b.channels, 1);
  MACHTEX_CHECK_EQ(a.width, b.width);
  MACHTEX_CHECK_EQ(a.height, b.height);
  MACHTEX_CHECK(mask.empty() || mask.size() == a.pixel_count());
  const int w = a.width, h = a.height;
  if (w == 0 || h == 0) return std::numeric_limits<double>::quiet_NaN();
  // Wang et al.'s window: 11x11 Gaussian, sigma 1.5, normalised.
  constexpr int R = 5;
  float g[R + 1];
  {
    double e[R + 1], sum = 0;
    for (int i = 0; i <= R; ++i) {
      e[i] = std::exp(-double(i) * i / (2.0 * 1.5 * 1.5));
      sum += i ? 2 * e[i] : e[i];
    }
    for (int i = 0; i <= R; ++i) g[i] = float(e[i] / sum);
  }
  constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;

  std::vector<uint8_t> row_used(size_t(h), 0);
  parallel_rows(h, 64, [&](int y) {
    if (mask.empty()) { row_used[y] = 1; return; }
    const uint8_t* m = mask.data() + size_t(y) * w;
    row_used[y] = std::any_of(m, m + w, [](uint8_t v) { return v != 0; });
  });

  // Per output row: the five local sums (a, b, a^2, b^2, ab under the window) down the columns
  // straight from the source rows, then along the row; the SSIM map in float (its terms are
  // well inside float's range and precision), summed over the mask in double.
  std::vector<double> sums(size_t(h), 0.0);
  std::vector<size_t> counts(size_t(h), 0);
  const size_t ws = size_t(w);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> vert(5 * ws), horiz(5 * ws), padded(ws + 2 * R), map(ws);
    for (int y = range.begin(); y < range.end(); ++y) {
      if (!row_used[y]) continue;
      float* va = vert.data();
      float* vb = va + ws;
      float* vaa = vb + ws;
      float* vbb = vaa + ws;
      float* vab = vbb + ws;
      ssim_column_sums(a.row(y), b.row(y), nullptr, nullptr, g[0], ws, va, vb, vaa, vbb, vab);
      for (int i = 1; i <= R; ++i) {
        const int yu = std::max(y - i, 0), yd = std::min(y + i, h - 1);
        ssim_column_sums(a.row(yu), b.row(yu), a.row(yd), b.row(yd), g[i], ws, va, vb, vaa, vbb, vab);
      }
      for (int k = 0; k < 5; ++k) {
        const float* src = vert.data() + size_t(k) * ws;
        float* dst = horiz.data() + size_t(k) * ws;
        std::fill_n(padded.data(), R, src[0]);
        std::copy_n(src, ws, padded.data() + R);
        std::fill_n(padded.data() + R + ws, R, src[ws - 1]);
        const float* c = padded.data() + R;
        for (size_t x = 0; x < ws; ++x) dst[x] = g[0] * c[x];
        for (int i = 1; i <= R; ++i) {
          const float gi = g[i];
          for (size_t x = 0; x < ws; ++x) dst[x] += gi * (c[x - i] + c[x + i]);
        }
      }
      const float* mu_a = horiz.data();
      const float* mu_b = mu_a + ws;
      const float* e_aa = mu_b + ws;
      const float* e_bb = e_aa + ws;
      const float* e_ab = e_bb + ws;
      const float c1 = float(kC1), c2 = float(kC2);
      for (size_t x = 0; x < ws; ++x) {
        const float ma = mu_a[x], mb = mu_b[x];
        const float sa = e_aa[x] - ma * ma, sb = e_bb[x] - mb * mb, sab = e_ab[x] - ma * mb;
        map[x] = ((2.f * ma * mb + c1) * (2.f * sab + c2)) / ((ma * ma + mb * mb + c1) * (sa + sb + c2));
      }
      const uint8_t* m = mask.empty() ? nullptr : mask.data() + size_t(y) * w;
      double sum = 0;
      size_t n = 0;
      for (size_t x = 0; x < ws; ++x) {
        if (m && !m[x]) continue;
        sum += map[x];
        ++n;
      }
      sums[y] = sum;
      counts[y] = n;
    }
  });
  size_t n = 0;
  for (size_t v : counts) n += v;
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  return ordered_sum(sums) / double(n);
}

TruthFrame prepare_truth_frame(const Image& truth_linear, std::vector<uint8_t> mask,
                               const MachBandOptions& options) {
  MACHTEX_CHECK(mask.empty() || mask.size() == truth_linear.pixel_count());
  TruthFrame t;
  t.srgb = fast_srgb_encode(truth_linear);
  t.luma = rec709_luma(t.srgb);
  t.mask = std::move(mask);
  t.bands = mach_bands(t.luma, t.mask, options);
  return t;
}

FrameMetrics measure_frame(const Image& render_linear, const TruthFrame& truth,
                           const MachBandOptions& options) {
  const Image& r = render_linear;
  const Image& t = truth.srgb;
  MACHTEX_CHECK_EQ(r.width, t.width);
  MACHTEX_CHECK_EQ(r.height, t.height);
  MACHTEX_CHECK_EQ(r.channels, t.channels);
  const int w = r.width, h = r.height, c = r.channels;
  const int used = c >= 3 ? 3 : 1;
  const std::vector<uint8_t>& mask = truth.mask;
  // One pass over the render: encode each row once, for its luma and for PSNR against the
  // truth's encoding.
  Image luma(w, h, 1);
  std::vector<double> sse(size_t(h), 0.0);
  std::vector<size_t> inside(size_t(h), 0);
  const size_t row_floats = size_t(w) * c;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> encoded(row_floats);
    for (int y = range.begin(); y < range.end(); ++y) {
      linear_to_srgb_fast(r.row(y), encoded.data(), row_floats);
      const float* e = encoded.data();
      float* l = luma.row(y);
      if (c >= 3) {
        for (int x = 0; x < w; ++x) l[x] = luma709(e[size_t(x) * c], e[size_t(x) * c + 1], e[size_t(x) * c + 2]);
      } else {
        for (int x = 0; x < w; ++x) l[x] = e[size_t(x) * c];
      }
      const float* te = t.row(y);
      const uint8_t* m = mask.empty() ? nullptr : mask.data() + size_t(y) * w;
      double s = 0;
      size_t n = 0;
      for (int x = 0; x < w; ++x) {
        if (m && !m[x]) continue;
        ++n;
        for (int k = 0; k < used; ++k) {
          const size_t i = size_t(x) * c + k;
          const double d = double(e[i]) - double(std::clamp(te[i], 0.f, 1.f));
          s += d * d;
        }
      }
      sse[y] = s;
      inside[y] = n;
    }
  });
  FrameMetrics f;
  size_t n = 0;
  for (size_t v : inside) n += v;
  if (n == 0) {
    f.psnr = std::numeric_limits<double>::quiet_NaN();
  } else {
    const double mse = ordered_sum(sse) / (double(n) * used);
    f.psnr = mse <= 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(1.0 / mse);
  }
  f.render = mach_bands_in(luma, truth.bands.eroded, options);
  f.mach = compare_mach_bands(f.render, truth.bands, options);
  f.ssim = ssim(luma, truth.luma, truth.bands.eroded);
  return f;
}

void PoppingMeter::add_view(const std::vector<float>& luma, const std::vector<uint8_t>& seen) {
  MACHTEX_CHECK(seen.empty() || seen.size() == luma.size());
  if (has_previous_) {
    MACHTEX_CHECK_EQ(luma.size(), previous_.size());
    const float threshold = options_.threshold;
    const bool all_now = seen.empty(), all_before = previous_seen_.empty();
    using Pair = std::pair<size_t, size_t>;  // (changed, seen in both)
    const Pair r = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, luma.size(), 1 << 15), Pair(0, 0),
        [&](const tbb::blocked_range<size_t>& range, Pair acc) {
          for (size_t i = range.begin(); i < range.end(); ++i) {
            if (!(all_now || seen[i]) || !(all_before || previous_seen_[i])) continue;
            ++acc.second;
            acc.first += std::fabs(luma[i] - previous_[i]) > threshold;
          }
          return acc;
        },
        [](Pair x, Pair y) { return Pair(x.first + y.first, x.second + y.second); });
    fractions_.push_back(r.second ? double(r.first) / double(r.second) : 0.0);
  }
  previous_ = luma;
  previous_seen_ = seen;
  has_previous_ = true;
}

Popping PoppingMeter::result() const {
  Popping p;
  p.fractions = fractions_;
  if (fractions_.empty()) return p;
  p.percentile_95 = percentile(fractions_, 95.0);
  p.mean = ordered_sum(fractions_) / double(fractions_.size());
  return p;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  p = std::clamp(p, 0.0, 100.0);
  const double rank = p / 100.0 * double(values.size() - 1);
  const size_t lo = size_t(std::floor(rank));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (rank - double(lo)) * (values[hi] - values[lo]);
}

}  // namespace machtex
