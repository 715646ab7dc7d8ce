// Separable Gaussian and scale-normalised LoG filters (Marr and Hildreth, "Theory of edge
// detection", Proc. R. Soc. Lond. B 207, 1980; Lindeberg's sigma^2 scale normalisation), the
// exact Euclidean distance transform of Felzenszwalb and Huttenlocher ("Distance transforms of
// sampled functions", Theory of Computing 8, 2012), binary square erosion/dilation (separable:
// runs along rows, sliding counts down columns) and a table-driven sRGB encoding.
//
// Every pass is parallel over rows (or column strips) with each output value computed by one
// thread in a fixed order, so results do not depend on the thread count.

#include "bake/image_filters.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/check.h"

namespace machtex {

namespace {

constexpr int kRowGrain = 8;  // rows per task; every output row is independent

// Half kernel k[0..r] of a symmetric 1D filter applied in "difference form":
//   out(x) = base * f(x) + sum_{i=1..r} k[i] * (f(x-i) + f(x+i) - 2 f(x)).
// base = 1 for the Gaussian (sum k = 1 folded into the difference), 0 for the second derivative.
struct HalfKernel {
  std::vector<float> k;  // k[0] unused
  float base = 1.f;
  int radius() const { return int(k.size()) - 1; }
};

HalfKernel gaussian_half_kernel(float sigma, int radius) {
  HalfKernel h;
  h.k.assign(size_t(radius) + 1, 0.f);
  std::vector<double> w(size_t(radius) + 1);
  double sum = 0;
  for (int i = 0; i <= radius; ++i) {
    w[i] = std::exp(-double(i) * i / (2.0 * double(sigma) * sigma));
    sum += i == 0 ? w[i] : 2 * w[i];
  }
  for (int i = 1; i <= radius; ++i) h.k[i] = float(w[i] / sum);
  h.base = 1.f;
  return h;
}

// Sampled g''(x) = (x^2/sigma^4 - 1/sigma^2) G(x); the centre tap is implied by the difference
// form (zero sum), and the taps are rescaled so that sum_{i>0} d_i i^2 = 1 (exact on x^2).
HalfKernel second_derivative_half_kernel(float sigma, int radius) {
  HalfKernel h;
  h.k.assign(size_t(radius) + 1, 0.f);
  const double s2 = double(sigma) * sigma;
  std::vector<double> d(size_t(radius) + 1);
  double moment = 0;
  for (int i = 1; i <= radius; ++i) {
    const double x2 = double(i) * i;
    d[i] = (x2 / (s2 * s2) - 1.0 / s2) * std::exp(-x2 / (2 * s2));
    moment += d[i] * x2;
  }
  for (int i = 1; i <= radius; ++i) h.k[i] = float(d[i] / moment);
  h.base = 0.f;
  return h;
}

// The separable filters run the vertical pass first, straight from the source rows, into one
// row buffer, then the horizontal pass on that row: no intermediate image, and every output row
// is computed on its own (so any subset of rows can be asked for).

// out[j] = the kernel along columns at row y, for the n floats of a row.
void vertical_row(const float* src, size_t n, int height, int y, const HalfKernel& h, float* out) {
  const int r = h.radius();
  const float* centre = src + size_t(y) * n;
  for (size_t j = 0; j < n; ++j) out[j] = h.base * centre[j];
  for (int i = 1; i <= r; ++i) {
    const float ki = h.k[i];
    const float* up = src + size_t(std::max(y - i, 0)) * n;
    const float* down = src + size_t(std::min(y + i, height - 1)) * n;
    for (size_t j = 0; j < n; ++j) out[j] += ki * ((up[j] + down[j]) - 2.f * centre[j]);
  }
}

// Both LoG kernels along columns at once (they share the row differences).
void vertical_row_pair(const float* src, size_t n, int height, int y, const HalfKernel& g,
                       const HalfKernel& d, float* out_g, float* out_d) {
  const int r = g.radius();
  const float* centre = src + size_t(y) * n;
  for (size_t j = 0; j < n; ++j) {
    out_g[j] = g.base * centre[j];
    out_d[j] = 0.f;
  }
  for (int i = 1; i <= r; ++i) {
    const float gi = g.k[i], di = d.k[i];
    const float* up = src + size_t(std::max(y - i, 0)) * n;
    const float* down = src + size_t(std::min(y + i, height - 1)) * n;
    for (size_t j = 0; j < n; ++j) {
      const float diff = (up[j] + down[j]) - 2.f * centre[j];
      out_g[j] += gi * diff;
      out_d[j] += di * diff;
    }
  }
}

// out (+)= the kernel along the row `in` (width pixels of `channels` interleaved floats), borders
// clamped through `padded` (scratch of (width + 2r) * channels floats).
void horizontal_row(const float* in, int width, int channels, const HalfKernel& h, float* padded,
                    float* out, bool accumulate) {
  const int r = h.radius();
  const int c = channels;
  const size_t n = size_t(width) * c;
  for (int x = -r; x < 0; ++x) std::copy_n(in, c, padded + size_t(x + r) * c);
  std::copy_n(in, n, padded + size_t(r) * c);
  for (int x = width; x < width + r; ++x) std::copy_n(in + size_t(width - 1) * c, c, padded + size_t(x + r) * c);
  const float* centre = padded + size_t(r) * c;
  if (!accumulate) std::fill_n(out, n, 0.f);
  if (h.base != 0.f)
    for (size_t j = 0; j < n; ++j) out[j] += h.base * centre[j];
  for (int i = 1; i <= r; ++i) {
    const float ki = h.k[i];
    const float* left = centre - size_t(i) * c;
    const float* right = centre + size_t(i) * c;
    for (size_t j = 0; j < n; ++j) out[j] += ki * ((left[j] + right[j]) - 2.f * centre[j]);
  }
}

template <class Body>
void parallel_rows(int height, Body&& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height, kRowGrain),
                    [&](const tbb::blocked_range<int>& range) {
                      for (int y = range.begin(); y < range.end(); ++y) body(y);
                    });
}

// Runs the separable Gaussian over the wanted rows; emit(y, scratch_row) may consume the row or
// the caller may pass `target(y)` to write it in place.
template <class Target, class Emit>
void blur_rows(const Image& in, const HalfKernel& h, const std::vector<uint8_t>& rows, Target&& target,
               Emit&& emit) {
  const size_t n = size_t(in.width) * in.channels;
  const int r = h.radius();
  tbb::parallel_for(tbb::blocked_range<int>(0, in.height, kRowGrain), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> column(n), padded(size_t(in.width + 2 * r) * in.channels), scratch;
    for (int y = range.begin(); y < range.end(); ++y) {
      if (!rows.empty() && !rows[size_t(y)]) continue;
      float* out = target(y);
      if (!out) {
        scratch.resize(n);
        out = scratch.data();
      }
      vertical_row(in.pixels.data(), n, in.height, y, h, column.data());
      horizontal_row(column.data(), in.width, in.channels, h, padded.data(), out, false);
      emit(y, out);
    }
  });
}

}  // namespace

// Taps beyond the image's larger side would all read border pixels: the kernel is cut there
// (and renormalised), which only matters for blurs as wide as the image.
namespace {
int capped_radius(const Image& in, int radius) { return std::min(radius, std::max(in.width, in.height)); }
}  // namespace

Image gaussian_blur(const Image& in, float sigma, int radius) {
  if (!(sigma > 0.f) || radius <= 0 || in.empty()) return in;
  const HalfKernel h = gaussian_half_kernel(sigma, capped_radius(in, radius));
  Image out(in.width, in.height, in.channels);
  blur_rows(in, h, {}, [&](int y) { return out.row(y); }, [](int, const float*) {});
  return out;
}

Image gaussian_blur(const Image& in, float sigma) {
  return gaussian_blur(in, sigma, int(std::min(std::ceil(4.f * sigma), 1e9f)));
}

void gaussian_blur_rows(const Image& in, float sigma, int radius, const std::vector<uint8_t>& rows,
                        const std::function<void(int, const float*)>& sink) {
  MACHTEX_CHECK(rows.empty() || rows.size() == size_t(in.height));
  if (in.empty()) return;
  if (!(sigma > 0.f) || radius <= 0) {
    parallel_rows(in.height, [&](int y) {
      if (rows.empty() || rows[size_t(y)]) sink(y, in.row(y));
    });
    return;
  }
  const HalfKernel h = gaussian_half_kernel(sigma, capped_radius(in, radius));
  blur_rows(in, h, rows, [](int) { return static_cast<float*>(nullptr); }, sink);
}

Image scale_normalized_log(const Image& in, float sigma) {
  MACHTEX_CHECK_EQ(in.channels, 1);
  MACHTEX_CHECK_GT(sigma, 0.f);
  const int radius = std::max(1, capped_radius(in, int(std::min(std::ceil(4.f * sigma), 1e9f))));
  const HalfKernel g = gaussian_half_kernel(sigma, radius);
  const HalfKernel d = second_derivative_half_kernel(sigma, radius);
  Image out(in.width, in.height, 1);
  const size_t n = size_t(in.width);
  const float s2 = sigma * sigma;
  // sigma^2 (d2/dx2 (G_y * I) + G_x (d2/dy2 I)), the two separable halves of the Laplacian.
  tbb::parallel_for(tbb::blocked_range<int>(0, in.height, kRowGrain), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> col_g(n), col_d(n), padded(n + 2 * size_t(radius));
    for (int y = range.begin(); y < range.end(); ++y) {
      vertical_row_pair(in.pixels.data(), n, in.height, y, g, d, col_g.data(), col_d.data());
      float* o = out.row(y);
      horizontal_row(col_g.data(), in.width, 1, d, padded.data(), o, false);
      horizontal_row(col_d.data(), in.width, 1, g, padded.data(), o, true);
      for (size_t j = 0; j < n; ++j) o[j] *= s2;
    }
  });
  return out;
}

namespace {

// Each 4-neighbour pair is evaluated once. For pairs (a, b) along a row or down a column,
// first[i] / second[i] = 1 when the pair qualifies and its first / second pixel (left or upper /
// right or lower) is the one marked. Branch-free so that the loops vectorise.
void qualify_pairs(const float* a, const float* b, const uint8_t* ma, const uint8_t* mb, size_t n,
                   float t, uint8_t* first, uint8_t* second) {
  for (size_t i = 0; i < n; ++i) {
    const float la = a[i], lb = b[i];
    const bool same = ((la > 0.f) & (lb > 0.f)) | ((la < 0.f) & (lb < 0.f));
    // |la - lb| > t > 0 also rules out la == lb == 0, so !same means the signs differ.
    const bool q = (std::fabs(la - lb) > t) & !same & (ma[i] != 0) & (mb[i] != 0);
    const bool first_wins = std::fabs(la) <= std::fabs(lb);  // ties: the first in raster order
    first[i] = uint8_t(q & first_wins);
    second[i] = uint8_t(q & !first_wins);
  }
}

}  // namespace

std::vector<uint8_t> zero_crossings(const Image& response, float threshold,
                                    const std::vector<uint8_t>& mask) {
  MACHTEX_CHECK_EQ(response.channels, 1);
  const int w = response.width, h = response.height;
  MACHTEX_CHECK(mask.empty() || mask.size() == response.pixel_count());
  std::vector<uint8_t> out(response.pixel_count(), 0);
  if (w == 0 || h == 0) return out;
  const std::vector<uint8_t> all(size_t(w), 1);
  auto mask_row = [&](int y) { return mask.empty() ? all.data() : mask.data() + size_t(y) * w; };
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    const size_t ws = size_t(w);
    std::vector<uint8_t> left(ws), right(ws), top(ws), bottom(ws), carry(ws, 0);
    const int y0 = range.begin(), y1 = range.end();
    // Marks that the pair (y0 - 1, y0) puts on row y0 (that pair is also evaluated by the task
    // above, which only writes its own rows).
    if (y0 > 0)
      qualify_pairs(response.row(y0 - 1), response.row(y0), mask_row(y0 - 1), mask_row(y0), ws,
                    threshold, top.data(), carry.data());
    for (int y = y0; y < y1; ++y) {
      uint8_t* o = out.data() + size_t(y) * w;
      const float* L = response.row(y);
      const uint8_t* M = mask_row(y);
      // Along the row: pair (x, x + 1) marks x (left) or x + 1 (right).
      if (w > 1) qualify_pairs(L, L + 1, M, M + 1, ws - 1, threshold, left.data(), right.data());
      left[ws - 1] = 0;
      o[0] = left[0] | carry[0];
      for (size_t x = 1; x < ws; ++x) o[x] = left[x] | right[x - 1] | carry[x];
      // Down the column: pair (y, y + 1) marks row y (top) or row y + 1 (bottom -> carry).
      if (y + 1 < h) {
        qualify_pairs(L, response.row(y + 1), M, mask_row(y + 1), ws, threshold, top.data(), bottom.data());
        for (size_t x = 0; x < ws; ++x) o[x] |= top[x];
        std::swap(carry, bottom);
      }
    }
  });
  return out;
}

namespace {

// Felzenszwalb-Huttenlocher 1D squared distance transform of f (n samples; f[q] < 0 marks
// +inf, i.e. no site). d[q] = min_p (q - p)^2 + f[p]; +inf when there is no site.
void squared_distance_1d(const float* f, int n, float* d, std::vector<int>& v,
                         std::vector<double>& z) {
  v.resize(size_t(n));
  z.resize(size_t(n) + 1);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] < 0.f) continue;
    const double fq = double(f[q]) + double(q) * q;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    // z[0] = -inf stops the pop loop at the first parabola.
    double s;
    for (;;) {
      const int p = v[k];
      s = (fq - (double(f[p]) + double(p) * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) {
    std::fill_n(d, n, std::numeric_limits<float>::infinity());
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = double(q) - v[j];
    d[q] = float(dq * dq + f[v[j]]);
  }
}

}  // namespace

std::vector<float> distance_transform(const std::vector<uint8_t>& seeds, int width, int height,
                                      float max_distance) {
  MACHTEX_CHECK_EQ(seeds.size(), size_t(width) * height);
  const size_t n = seeds.size();
  const float inf = std::numeric_limits<float>::infinity();
  // Sites farther than max_distance along their column cannot be nearest within max_distance.
  const float cap = max_distance >= float(width + height) || !(max_distance >= 0.f)
                        ? float(width + height)
                        : max_distance;
  const int cap_rows = int(std::ceil(cap));
  // Along columns the sites are binary, so the 1D transform is two scans (distance to the
  // nearest seed above and below); -1 = no site within the cap. Kept in the output, which the
  // row pass then overwrites row by row.
  std::vector<float> column(n);
  constexpr int kStrip = 256;
  tbb::parallel_for(tbb::blocked_range<int>(0, width, kStrip), [&](const tbb::blocked_range<int>& r) {
    const int x0 = r.begin(), x1 = r.end();
    std::vector<int> run(size_t(x1 - x0));
    const int none = cap_rows + 1;
    std::fill(run.begin(), run.end(), none);
    for (int y = 0; y < height; ++y) {
      const uint8_t* s = seeds.data() + size_t(y) * width;
      float* c = column.data() + size_t(y) * width;
      for (int x = x0; x < x1; ++x) {
        int& d = run[x - x0];
        d = s[x] ? 0 : std::min(d + 1, none);
        c[x] = float(d);
      }
    }
    std::fill(run.begin(), run.end(), none);
    for (int y = height - 1; y >= 0; --y) {
      const uint8_t* s = seeds.data() + size_t(y) * width;
      float* c = column.data() + size_t(y) * width;
      for (int x = x0; x < x1; ++x) {
        int& d = run[x - x0];
        d = s[x] ? 0 : std::min(d + 1, none);
        const float best = std::min(c[x], float(d));
        c[x] = best > cap ? -1.f : best * best;
      }
    }
  });
  const float cap2 = max_distance >= 0.f && max_distance < inf ? max_distance * max_distance : inf;
  tbb::parallel_for(tbb::blocked_range<int>(0, height, kRowGrain), [&](const tbb::blocked_range<int>& r) {
    std::vector<int> v;
    std::vector<double> z;
    std::vector<float> f(static_cast<size_t>(width));
    for (int y = r.begin(); y < r.end(); ++y) {
      float* d = column.data() + size_t(y) * width;
      std::copy_n(d, width, f.data());
      squared_distance_1d(f.data(), width, d, v, z);
      for (int x = 0; x < width; ++x) d[x] = d[x] > cap2 ? inf : std::sqrt(d[x]);
    }
  });
  return column;
}

namespace {

// Square erosion / dilation as two separable 1D passes, O(1) per pixel for any radius: along
// rows from the runs of set pixels (a run [a, b) erodes to [a + r, b - r) and dilates to
// [a - r, b + r)), down columns by a sliding count of set row-pass pixels over the 2r + 1 rows of
// the window (erosion: all of them, dilation: any). Each task recomputes the row pass for the 2r
// rows of context it needs, kept in a ring, so no intermediate image is stored.

void morph_row(const uint8_t* m, int w, int r, bool erosion, uint8_t* out) {
  std::fill_n(out, w, 0);
  int x = 0;
  while (x < w) {
    while (x < w && !m[x]) ++x;
    const int a = x;
    while (x < w && m[x]) ++x;
    const int b = x;
    if (a == b) break;
    const int lo = erosion ? a + r : std::max(a - r, 0);
    const int hi = erosion ? b - r : std::min(b + r, w);
    if (lo < hi) std::fill(out + lo, out + hi, uint8_t(1));
  }
}

std::vector<uint8_t> morphology(const std::vector<uint8_t>& mask, int w, int h, int r, bool erosion) {
  std::vector<uint8_t> out(mask.size());
  if (w == 0 || h == 0) return out;
  r = std::min(r, std::max(w, h));  // a larger square changes nothing
  MACHTEX_CHECK_LT(r, 32767);       // the column counts are 16-bit
  const int window = 2 * r + 1;
  const int block = std::max(32, 4 * r);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, block), [&](const tbb::blocked_range<int>& range) {
    const size_t ws = size_t(w);
    std::vector<uint8_t> ring(size_t(window) * ws);
    std::vector<uint16_t> count(ws, 0);
    auto slot = [&](int y) { return ring.data() + size_t(y % window) * ws; };
    auto add_row = [&](int y) {
      uint8_t* row = slot(y);
      morph_row(mask.data() + size_t(y) * w, w, r, erosion, row);
      for (size_t x = 0; x < ws; ++x) count[x] = uint16_t(count[x] + row[x]);
    };
    auto remove_row = [&](int y) {
      const uint8_t* row = slot(y);
      for (size_t x = 0; x < ws; ++x) count[x] = uint16_t(count[x] - row[x]);
    };
    const int y0 = range.begin(), y1 = range.end();
    for (int y = std::max(y0 - r, 0); y <= std::min(y0 + r, h - 1); ++y) add_row(y);
    const uint16_t full = uint16_t(window);
    for (int y = y0; y < y1; ++y) {
      if (y > y0) {
        if (y - r - 1 >= 0) remove_row(y - r - 1);
        if (y + r < h) add_row(y + r);
      }
      uint8_t* o = out.data() + size_t(y) * w;
      if (erosion) {
        for (size_t x = 0; x < ws; ++x) o[x] = count[x] == full;
      } else {
        for (size_t x = 0; x < ws; ++x) o[x] = count[x] != 0;
      }
    }
  });
  return out;
}

std::vector<uint8_t> as_binary(const std::vector<uint8_t>& mask) {
  std::vector<uint8_t> out(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) out[i] = mask[i] != 0;
  return out;
}

}  // namespace

std::vector<uint8_t> erode(const std::vector<uint8_t>& mask, int width, int height, int radius) {
  MACHTEX_CHECK_EQ(mask.size(), size_t(width) * height);
  if (radius <= 0) return as_binary(mask);
  return morphology(mask, width, height, radius, true);
}

std::vector<uint8_t> dilate(const std::vector<uint8_t>& mask, int width, int height, int radius) {
  MACHTEX_CHECK_EQ(mask.size(), size_t(width) * height);
  if (radius <= 0) return as_binary(mask);
  return morphology(mask, width, height, radius, false);
}

Image fast_srgb_luma(const Image& linear) {
  Image out(linear.width, linear.height, 1);
  const int c = linear.channels;
  const int w = linear.width;
  const size_t n = size_t(w) * c;
  tbb::parallel_for(tbb::blocked_range<int>(0, linear.height, kRowGrain), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> encoded(n);
    for (int y = range.begin(); y < range.end(); ++y) {
      linear_to_srgb_fast(linear.row(y), encoded.data(), n);
      const float* p = encoded.data();
      float* o = out.row(y);
      if (c >= 3) {
        for (int x = 0; x < w; ++x, p += c) o[x] = luma709(p[0], p[1], p[2]);
      } else {
        for (int x = 0; x < w; ++x, p += c) o[x] = p[0];
      }
    }
  });
  return out;
}

Image fast_srgb_encode(const Image& linear) {
  Image out(linear.width, linear.height, linear.channels);
  const size_t n = size_t(linear.width) * linear.channels;
  const bool alpha = linear.channels == 4;
  parallel_rows(linear.height, [&](int y) {
    linear_to_srgb_fast(linear.row(y), out.row(y), n);
    if (alpha)
      for (int x = 0; x < linear.width; ++x) out.row(y)[size_t(x) * 4 + 3] = linear.row(y)[size_t(x) * 4 + 3];
  });
  return out;
}

Image rec709_luma(const Image& image) {
  Image out(image.width, image.height, 1);
  const int c = image.channels;
  const int w = image.width;
  parallel_rows(image.height, [&](int y) {
    const float* p = image.row(y);
    float* o = out.row(y);
    if (c >= 3) {
      for (int x = 0; x < w; ++x, p += c) o[x] = luma709(p[0], p[1], p[2]);
    } else {
      for (int x = 0; x < w; ++x, p += c) o[x] = p[0];
    }
  });
  return out;
}

}  // namespace machtex
