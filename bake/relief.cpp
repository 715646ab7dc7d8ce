// Relief estimation by a texture-space plane sweep with ZNCC (bake/relief.h). The sweep is
// Collins' space-sweep (CVPR 1996) with the proxy's normals as the sweep direction, scored by
// zero-mean normalised cross-correlation over texel patches as in multi-view stereo (Goesele et al.
// 2007, "Multi-view stereo for community photo collections"); the regularisation is a
// confidence-weighted median (robust at steps) followed by a short box filter. The self-check is
// two-fold cross-validation over the cameras (Stone 1974): heights estimated from one fold are
// scored on the photos of the other.

#include "bake/relief.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "bake/detail/sampling.h"
#include "runtime/image.h"
#include "runtime/relief.h"
#include "runtime/seam_filter.h"
#include "runtime/timing.h"

namespace machtex {

Status validate(const ReliefBakeOptions& o) {
  if (!(o.range >= 0.f) || !std::isfinite(o.range))
    return Status::error("relief: the height range must be a positive number of metres (or 0 to derive it)");
  if (o.heights < 3 || o.heights > 1025) return Status::error("relief: the sweep needs 3 to 1025 heights");
  if (o.window < 1 || o.window > 8) return Status::error("relief: the ZNCC window radius must be 1 to 8 texels");
  if (o.max_cameras < 2 || o.max_cameras > 64) return Status::error("relief: 2 to 64 cameras per texel");
  if (o.median_radius < 0 || o.fill_radius < 0 || o.slope_radius < 0)
    return Status::error("relief: filter radii must be non-negative");
  if (o.region_size < 4 || o.region_size > 1024)
    return Status::error("relief: the self-check's regions must be 4 to 1024 texels wide");
  if (!(o.min_gain >= 0.f && o.min_gain < 1.f))
    return Status::error("relief: the self-check's margin must be in [0, 1)");
  return Status::ok();
}

float relief_range_for(const Mesh& mesh, const ReliefBakeOptions& options) {
  if (options.range > 0.f) return options.range;
  const Bounds3 b = bounds(mesh);
  return b.empty() ? 0.f : 0.06f * glm::length(b.extent());
}

namespace {


constexpr uint16_t kNoCamera = 0xffff;
constexpr int16_t kAbsent = -1;
// Luma in [0, 1] as fixed point in 1/8 of an 8-bit level: every patch sum of the sweep is then an
// exact integer (the largest, 17^2 * 2040^2, fits 31 bits), the same in any order.
constexpr float kLumaScale = 2040.f;
constexpr int kBandRows = 64;  // rows of the atlas a sweep task scores at once (kept in cache)

// The estimators: the texel's M most frontal cameras, or the M most frontal of one fold (the
// cameras of even or odd index). Bit e of a mask selects estimator e.
constexpr int kEstimators = 3;
inline int fold_of(uint16_t camera) { return int(camera & 1u); }

// Bilinear sample of an 8-bit luma image at continuous pixel coordinates, in [0, 1].
inline float sample_luma(const LumaImage& im, glm::vec2 px) {
  const float fx = px.x - 0.5f, fy = px.y - 0.5f;
  const float x0f = std::floor(fx), y0f = std::floor(fy);
  const float ax = fx - x0f, ay = fy - y0f;
  const int x0 = std::clamp(int(x0f), 0, im.width - 1), x1 = std::clamp(int(x0f) + 1, 0, im.width - 1);
  const int y0 = std::clamp(int(y0f), 0, im.height - 1), y1 = std::clamp(int(y0f) + 1, 0, im.height - 1);
  const uint8_t* r0 = im.y.data() + size_t(y0) * im.width;
  const uint8_t* r1 = im.y.data() + size_t(y1) * im.width;
  const float v = (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
  return v * (1.f / 255.f);
}

// Box sums over (2r+1)^2 of `channels` interleaved grid images (NaN-free), in double running sums
// per row and column (sequential within a row or column: deterministic).
void box_sum(const std::vector<float>& in, int w, int h, int channels, int r, std::vector<float>* out,
             std::vector<float>* tmp) {
  tmp->resize(in.size());
  out->resize(in.size());
  tbb::parallel_for(0, h, [&](int y) {
    const float* row = in.data() + size_t(y) * w * channels;
    float* o = tmp->data() + size_t(y) * w * channels;
    for (int c = 0; c < channels; ++c) {
      double s = 0;
      for (int x = 0; x < std::min(r, w); ++x) s += row[x * channels + c];
      for (int x = 0; x < w; ++x) {
        if (x + r < w) s += row[(x + r) * channels + c];
        if (x - r - 1 >= 0) s -= row[(x - r - 1) * channels + c];
        o[x * channels + c] = float(s);
      }
    }
  });
  const int band = 32;
  tbb::parallel_for(0, (w + band - 1) / band, [&](int b) {
    const int x0 = b * band, x1 = std::min(w, x0 + band);
    const size_t n = size_t(x1 - x0) * channels;
    std::vector<double> s(n, 0.0);
    auto add_row = [&](int y, double sign) {
      const float* row = tmp->data() + (size_t(y) * w + x0) * channels;
      for (size_t i = 0; i < n; ++i) s[i] += sign * row[i];
    };
    for (int y = 0; y < std::min(r, h); ++y) add_row(y, 1.0);
    for (int y = 0; y < h; ++y) {
      if (y + r < h) add_row(y + r, 1.0);
      if (y - r - 1 >= 0) add_row(y - r - 1, -1.0);
      float* o = out->data() + (size_t(y) * w + x0) * channels;
      for (size_t i = 0; i < n; ++i) o[i] = float(s[i]);
    }
  });
}

// Heights and weights as the medians read them: a height as one of kHeightBins levels over
// [-range, range] (a 4095th of the range apart, 0.4 mm on the demo's façade), a weight as an
// integer in 1/1024ths, so that a median is an exact function of its window, whichever way it is
// computed (a sorted selection here, a sliding histogram over runs of interior texels).
constexpr int kHeightBins = 4096, kCoarseBins = 64, kBinsPerCoarse = kHeightBins / kCoarseBins;
struct Quantiser {
  float range = 0;
  int bin(float h) const {
    return std::clamp(int((h + range) / (2.f * range) * float(kHeightBins - 1) + 0.5f), 0, kHeightBins - 1);
  }
  float height(int bin) const { return -range + 2.f * range * float(bin) / float(kHeightBins - 1); }
  static uint32_t weight(float w) { return w > 0.f ? std::max<uint32_t>(1u, uint32_t(w * 1024.f + 0.5f)) : 0u; }
};

struct WeightedBin {
  int bin;
  uint32_t w;
};
// Weighted median: the lowest bin at which the weight of the entries at or below it reaches half
// the total (2 * weight >= total). Quickselect with weights (expected linear time, the middle
// entry as pivot). Reorders `v`, which must not be empty.
int weighted_median(std::vector<WeightedBin>& v, uint64_t total) {
  size_t lo = 0, hi = v.size();  // the answer lies in [lo, hi)
  uint64_t below = 0;            // weight of the entries before lo (all lower than those in range)
  while (hi - lo > 1) {
    const int pivot = v[lo + (hi - lo) / 2].bin;
    // Three-way partition of [lo, hi): < pivot, == pivot, > pivot.
    size_t lt = lo, i = lo, gt = hi;
    uint64_t w_lt = 0, w_eq = 0;
    while (i < gt) {
      if (v[i].bin < pivot) {
        w_lt += v[i].w;
        std::swap(v[i++], v[lt++]);
      } else if (v[i].bin > pivot) {
        std::swap(v[i], v[--gt]);
      } else {
        w_eq += v[i++].w;
      }
    }
    if (2 * (below + w_lt) >= total) {
      hi = lt;
    } else if (2 * (below + w_lt + w_eq) >= total) {
      return pivot;
    } else {
      below += w_lt + w_eq;
      lo = gt;
    }
    if (lo >= hi) return pivot;
  }
  return v[lo].bin;
}

// A weighted histogram of bins with a coarse level, for sliding-window medians.
class SlidingMedian {
 public:
  SlidingMedian() : fine_(kHeightBins, 0u), coarse_(kCoarseBins, 0u) {}
  void add(int bin, uint32_t w) {
    fine_[size_t(bin)] += w;
    coarse_[size_t(bin / kBinsPerCoarse)] += w;
    total_ += w;
  }
  void remove(int bin, uint32_t w) {
    fine_[size_t(bin)] -= w;
    coarse_[size_t(bin / kBinsPerCoarse)] -= w;
    total_ -= w;
  }
  uint64_t total() const { return total_; }
  // The same bin weighted_median gives for the entries added (total() > 0).
  int median() const {
    uint64_t acc = 0;
    int c = 0;
    while (2 * (acc + coarse_[size_t(c)]) < total_) acc += coarse_[size_t(c++)];
    int b = c * kBinsPerCoarse;
    while (2 * (acc + fine_[size_t(b)]) < total_) acc += fine_[size_t(b++)];
    return b;
  }

 private:
  std::vector<uint32_t> fine_, coarse_;
  uint64_t total_ = 0;
};

// A grid the sweep scores on: the atlas's texels, or (the coarse sweep) one texel of every 2 x 2
// block, with the patch radius scaled to cover about the same surface.
struct Grid {
  int W = 0, H = 0;
  std::vector<int32_t> record_at;  // per cell: the texel record it samples, -1 off the proxy
  // Per cell: whether its patch is textured enough to decide a height (only those are scored),
  // and whether such a patch reaches it (only those are sampled).
  std::vector<uint8_t> scored, sampled;
  int r = 0;                       // ZNCC patch radius, cells
  float min_count = 0;             // cells a patch needs for a score
};

// What every stage reads: the atlas grid, the cameras, each texel's camera set.
struct Sweep {
  const Atlas* atlas = nullptr;
  const std::vector<LumaImage>* lumas = nullptr;
  int W = 0, H = 0;
  std::vector<int32_t> record_at;  // per atlas texel: its index in atlas->texels, -1 off the proxy
  std::vector<detail::CameraF> cams;
  int M = 0;                       // cameras per estimator and texel
  int K = 0;                       // slots per texel: the cameras of any estimator's set
  std::vector<uint16_t> slot;      // per texel, K cameras, the most frontal first (kNoCamera: none)
  std::vector<uint8_t> member;     // per slot, the estimators whose set holds it (bit e)
  int r = 0;                       // ZNCC patch radius, texels
  Grid fine, coarse;               // the grids the sweep scores on
  float range = 0;

  const TexelSample& texel(size_t k) const { return atlas->texels[k]; }
  uint16_t camera(size_t k, int j) const { return slot[k * size_t(K) + size_t(j)]; }
  bool in(size_t k, int j, int e) const { return (member[k * size_t(K) + size_t(j)] >> e) & 1u; }
  // Camera c's luma where it sees texel k displaced by h, fixed point (kAbsent when it does not).
  int16_t luma(size_t k, uint16_t c, float h) const {
    const TexelSample& ts = atlas->texels[k];
    glm::vec2 px;
    float w, dist;
    glm::vec3 dir;
    if (!cams[c].candidate(ts.position + h * ts.normal, ts.normal, &px, &w, &dir, &dist)) return kAbsent;
    return int16_t(sample_luma((*lumas)[c], px) * kLumaScale + 0.5f);
  }
};

// Per texel, its unoccluded cameras at the proxy, the most frontal first (ties: lower index), as
// far as every estimator's set of M reaches.
void find_camera_sets(const RayScene& scene, const std::vector<Camera>& cameras, Sweep* s) {
  const size_t ntex = s->atlas->texels.size(), ncam = cameras.size();
  const float offset = float(default_ray_offset(s->atlas->mesh));
  s->slot.assign(ntex * size_t(s->K), kNoCamera);
  s->member.assign(ntex * size_t(s->K), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<std::pair<float, uint16_t>> seen;
    for (size_t k = r.begin(); k < r.end(); ++k) {
      const TexelSample& ts = s->texel(k);
      seen.clear();
      for (size_t c = 0; c < ncam; ++c) {
        glm::vec2 px;
        float w, dist;
        glm::vec3 dir;
        if (!s->cams[c].candidate(ts.position, ts.normal, &px, &w, &dir, &dist)) continue;
        if (scene.occluded(ts.position, dir, offset, dist - offset)) continue;
        seen.push_back({-glm::dot(dir, ts.normal), uint16_t(c)});
      }
      std::sort(seen.begin(), seen.end());
      int taken[kEstimators] = {0, 0, 0}, j = 0;
      for (const auto& [frontal, c] : seen) {
        uint8_t m = 0;
        if (taken[0] < s->M) m |= 1u, ++taken[0];
        if (taken[1 + fold_of(c)] < s->M) m |= uint8_t(2u << fold_of(c)), ++taken[1 + fold_of(c)];
        if (m == 0) continue;
        s->slot[k * s->K + size_t(j)] = c;
        s->member[k * s->K + size_t(j)] = m;
        if (++j == s->K) break;
      }
    }
  });
}

// Scores the texels of a band of atlas rows at per-texel heights: for each estimator of a subset
// mask, per texel the mean over the estimator's cameras c of ZNCC(c's patch, the patch of the mean
// of the estimator's other cameras), the patch (2r+1)^2 texels of the atlas grid. Scratch buffers
// are kept between bands (one scorer per thread).
class BandScorer {
 public:
  void score(const Sweep& s, const Grid& g, int y0, int y1, const std::array<const float*, kEstimators>& heights,
             unsigned estimators, const std::array<float*, kEstimators>& out);

 private:
  void sample(const Sweep& s, const Grid& g, unsigned estimators, const std::array<const float*, kEstimators>& heights);
  void score_estimator(const Sweep& s, const Grid& g, int e, float* out);
  void score_camera(const Sweep& s, const Grid& g, uint16_t c);
  // f(i, x, y, c, luma) for every sample of estimator e over the sampled rows that has a luma:
  // i its index in the band, (x, y) its texel, c its camera.
  template <class F>
  void for_each_luma(const Sweep& s, const Grid& g, int e, F f) const;

  int y0_ = 0, y1_ = 0, ya_ = 0, yb_ = 0;  // output rows, sampled rows (with the patch's halo)
  std::array<std::vector<int16_t>, kEstimators> luma_;  // per estimator: (row - ya) * W + x, K slots
  std::vector<int32_t> count_, sum_;       // per texel of the sampled rows, the estimator's cameras
  struct Box {
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  };
  std::vector<Box> boxes_;                 // per camera, the texels where it has luma (estimator's)
  std::vector<uint32_t> ring_, colsum_;    // rows of patch quantities (6 channels), their column sums
  std::vector<int> plane_of_;              // per camera, its plane in camera_luma_ (-1: none)
  std::vector<int16_t> camera_luma_;       // per camera plane, its luma per texel of the sampled rows
  std::vector<uint32_t> prefix_;
  std::vector<float> score_sum_, score_n_;  // per texel of the output rows
};

void BandScorer::score(const Sweep& s, const Grid& g, int y0, int y1,
                       const std::array<const float*, kEstimators>& heights, unsigned estimators,
                       const std::array<float*, kEstimators>& out) {
  y0_ = y0;
  y1_ = y1;
  ya_ = std::max(0, y0 - g.r);
  yb_ = std::min(g.H, y1 + g.r);
  sample(s, g, estimators, heights);
  for (int e = 0; e < kEstimators; ++e)
    if (estimators & (1u << e)) score_estimator(s, g, e, out[size_t(e)]);
}

// Every estimator's cameras' luma at its heights; a camera that several estimators read at the
// same height is sampled once.
void BandScorer::sample(const Sweep& s, const Grid& g, unsigned estimators,
                        const std::array<const float*, kEstimators>& heights) {
  const size_t n = size_t(yb_ - ya_) * size_t(g.W);
  for (int e = 0; e < kEstimators; ++e)
    if (estimators & (1u << e)) luma_[size_t(e)].assign(n * size_t(s.K), kAbsent);
  for (int y = ya_; y < yb_; ++y)
    for (int x = 0; x < g.W; ++x) {
      const int32_t k = g.record_at[size_t(y) * g.W + x];
      if (k < 0 || !g.sampled[size_t(y) * g.W + x]) continue;
      const size_t base = (size_t(y - ya_) * g.W + size_t(x)) * size_t(s.K);
      for (int j = 0; j < s.K; ++j) {
        const uint16_t c = s.camera(size_t(k), j);
        if (c == kNoCamera) break;
        const unsigned m = s.member[size_t(k) * s.K + size_t(j)] & estimators;
        float last_h = std::numeric_limits<float>::quiet_NaN();
        int16_t last = kAbsent;
        for (int e = 0; e < kEstimators; ++e) {
          if (!(m & (1u << e))) continue;
          const float h = heights[size_t(e)][k];
          if (!(h == last_h)) last = s.luma(size_t(k), c, last_h = h);
          luma_[size_t(e)][base + size_t(j)] = last;
        }
      }
    }
}

template <class F>
void BandScorer::for_each_luma(const Sweep& s, const Grid& g, int e, F f) const {
  for (int y = ya_; y < yb_; ++y)
    for (int x = 0; x < g.W; ++x) {
      const int32_t k = g.record_at[size_t(y) * g.W + x];
      if (k < 0) continue;
      const size_t i = size_t(y - ya_) * g.W + size_t(x);
      const int16_t* l = luma_[size_t(e)].data() + i * size_t(s.K);
      for (int j = 0; j < s.K; ++j) {
        const uint16_t c = s.camera(size_t(k), j);
        if (c == kNoCamera) break;
        if (l[j] != kAbsent && s.in(size_t(k), j, e)) f(i, x, y, c, l[j]);
      }
    }
}

void BandScorer::score_estimator(const Sweep& s, const Grid& g, int e, float* out) {
  const size_t n = size_t(yb_ - ya_) * size_t(g.W);
  count_.assign(n, 0);
  sum_.assign(n, 0);
  boxes_.assign(s.cams.size(), Box{});
  for_each_luma(s, g, e, [&](size_t i, int x, int y, uint16_t c, int16_t l) {
    ++count_[i];
    sum_[i] += l;
    Box& b = boxes_[c];
    if (b.x1 < b.x0) b = Box{x, x, y, y};
    b = Box{std::min(b.x0, x), std::max(b.x1, x), std::min(b.y0, y), std::max(b.y1, y)};
  });
  // Every camera's luma in a plane of its own over the sampled rows (kAbsent where it has none),
  // so that its patch rows read it without searching the texels' camera lists.
  plane_of_.assign(s.cams.size(), -1);
  int planes = 0;
  for (size_t c = 0; c < s.cams.size(); ++c)
    if (boxes_[c].x1 >= boxes_[c].x0) plane_of_[c] = planes++;
  camera_luma_.assign(size_t(planes) * n, kAbsent);
  for_each_luma(s, g, e, [&](size_t i, int, int, uint16_t c, int16_t l) {
    camera_luma_[size_t(plane_of_[c]) * n + i] = l;
  });
  const size_t out_n = size_t(y1_ - y0_) * size_t(g.W);
  score_sum_.assign(out_n, 0.f);
  score_n_.assign(out_n, 0.f);
  for (size_t c = 0; c < s.cams.size(); ++c)  // camera order: the same sums for any thread count
    if (plane_of_[c] >= 0) score_camera(s, g, uint16_t(c));
  for (int y = y0_; y < y1_; ++y)
    for (int x = 0; x < g.W; ++x) {
      const int32_t k = g.record_at[size_t(y) * g.W + x];
      if (k < 0) continue;
      const size_t i = size_t(y - y0_) * g.W + size_t(x);
      out[k] = score_n_[i] > 0.f ? score_sum_[i] / score_n_[i] : -2.f;
    }
}

// Camera c's ZNCC against the mean of the estimator's other cameras, over the texels of the output
// rows where it has luma, added to the running scores. Patch sums by columns, then rows (prefix
// sums modulo 2^32: every window sum is below 2^31, so its difference of prefixes is exact).
void BandScorer::score_camera(const Sweep& s, const Grid& g, uint16_t c) {
  const Box& b = boxes_[c];
  const int r = g.r;
  const int oy0 = std::max(y0_, b.y0), oy1 = std::min(y1_, b.y1 + 1);
  if (oy0 >= oy1) return;
  const int iy0 = std::max(ya_, oy0 - r), iy1 = std::min(yb_, oy1 + r);
  const int ix0 = std::max(0, b.x0 - r), ix1 = std::min(g.W, b.x1 + 1 + r);
  const int rw = ix1 - ix0;
  // The patch quantities of one row (6 channels of rw cells: 1, x, y, x^2, y^2, xy where c has
  // luma and the texel a second camera, else 0), kept for the 2r + 2 rows a window slides over.
  const int ring = 2 * r + 2;
  ring_.resize(size_t(ring) * 6 * size_t(rw));
  auto row_of = [&](int y) { return ring_.data() + size_t((y - iy0) % ring) * 6 * size_t(rw); };
  const int16_t* luma = camera_luma_.data() + size_t(plane_of_[c]) * size_t(yb_ - ya_) * size_t(g.W);
  auto fill_row = [&](int y) {
    uint32_t* q = row_of(y);
    std::fill(q, q + 6 * size_t(rw), 0u);
    for (int x = ix0; x < ix1; ++x) {
      const size_t i = size_t(y - ya_) * g.W + size_t(x);
      const int32_t v = luma[i];
      if (v == kAbsent || count_[i] < 2) continue;
      const uint32_t xv = uint32_t(v), yv = uint32_t((sum_[i] - v) / (count_[i] - 1));
      const size_t p = size_t(x - ix0);
      q[p] = 1u;
      q[rw + p] = xv;
      q[2 * rw + p] = yv;
      q[3 * rw + p] = xv * xv;
      q[4 * rw + p] = yv * yv;
      q[5 * rw + p] = xv * yv;
    }
  };
  // Column sums over the window's rows, slid down the output rows: the row entering is added, the
  // row leaving taken away (sums modulo 2^32 of values whose window sums stay below 2^31).
  colsum_.assign(6 * size_t(rw), 0u);
  for (int yy = std::max(iy0, oy0 - r); yy < std::min(iy1, oy0 + r + 1); ++yy) {
    fill_row(yy);
    const uint32_t* q = row_of(yy);
    for (size_t i = 0; i < 6 * size_t(rw); ++i) colsum_[i] += q[i];
  }
  prefix_.resize(size_t(rw + 1) * 6);
  for (int y = oy0; y < oy1; ++y) {
    if (y > oy0) {
      const int enter = y + r, leave = y - r - 1;
      if (leave >= iy0) {
        const uint32_t* q = row_of(leave);
        for (size_t i = 0; i < 6 * size_t(rw); ++i) colsum_[i] -= q[i];
      }
      if (enter < iy1) {
        fill_row(enter);
        const uint32_t* q = row_of(enter);
        for (size_t i = 0; i < 6 * size_t(rw); ++i) colsum_[i] += q[i];
      }
    }
    // The six channels' prefix sums side by side: six independent chains of additions, not one
    // chain after another (the loop is bound by the adds' latency).
    {
      const uint32_t* col = colsum_.data();
      uint32_t* p = prefix_.data();
      const size_t cs = size_t(rw), ps = size_t(rw) + 1;
      uint32_t a0 = 0u, a1 = 0u, a2 = 0u, a3 = 0u, a4 = 0u, a5 = 0u;
      p[0] = p[ps] = p[2 * ps] = p[3 * ps] = p[4 * ps] = p[5 * ps] = 0u;
      for (size_t x = 0; x < cs; ++x) {
        p[x + 1] = a0 += col[x];
        p[ps + x + 1] = a1 += col[cs + x];
        p[2 * ps + x + 1] = a2 += col[2 * cs + x];
        p[3 * ps + x + 1] = a3 += col[3 * cs + x];
        p[4 * ps + x + 1] = a4 += col[4 * cs + x];
        p[5 * ps + x + 1] = a5 += col[5 * cs + x];
      }
    }
    const uint32_t* centre = row_of(y);
    for (int x = std::max(ix0, b.x0); x <= std::min(ix1 - 1, b.x1); ++x) {
      if (centre[x - ix0] == 0u) continue;  // c has no luma here (or the texel no second camera)
      if (!g.scored[size_t(y) * g.W + x]) continue;
      const int lo = std::max(0, x - r - ix0), hi = std::min(rw, x + r + 1 - ix0);
      uint32_t w[6];
      for (int ch = 0; ch < 6; ++ch) {
        const uint32_t* p = prefix_.data() + size_t(ch) * (rw + 1);
        w[ch] = p[hi] - p[lo];
      }
      const double n = double(w[0]);
      if (n < double(g.min_count)) continue;
      const double vx = n * double(w[3]) - double(w[1]) * double(w[1]);
      const double vy = n * double(w[4]) - double(w[2]) * double(w[2]);
      const double floor_var = n * n * 1e-6 * double(kLumaScale) * double(kLumaScale);
      if (!(vx > floor_var && vy > floor_var)) continue;
      const double zncc = (n * double(w[5]) - double(w[1]) * double(w[2])) / std::sqrt(vx * vy);
      const size_t oi = size_t(y - y0_) * g.W + size_t(x);
      score_sum_[oi] += std::clamp(float(zncc), -1.f, 1.f);
      score_n_[oi] += 1.f;
    }
  }
}

// Every texel's score at `heights` for the estimators of the mask (one sampling of the photos).
void score_pass(const Sweep& s, const Grid& g, tbb::enumerable_thread_specific<BandScorer>& scorers,
                const std::array<const float*, kEstimators>& heights, unsigned estimators,
                const std::array<float*, kEstimators>& out) {
  const int bands = (g.H + kBandRows - 1) / kBandRows;
  tbb::parallel_for(0, bands, [&](int b) {
    scorers.local().score(s, g, b * kBandRows, std::min(g.H, (b + 1) * kBandRows), heights, estimators, out);
  });
}

// One estimator's sweep results per texel.
struct SweepTrack {
  std::vector<float> best, mean, coarse_h, at_proxy;             // coarse
  std::vector<float> fine_best, best_left, best_right, prev;     // fine
  std::vector<int> best_j;
  void init(size_t n) {
    best.assign(n, -2.f);
    mean.assign(n, 0.f);
    coarse_h.assign(n, 0.f);
    at_proxy.assign(n, -2.f);
    fine_best.assign(n, -2.f);
    best_left.assign(n, -2.f);
    best_right.assign(n, -2.f);
    prev.assign(n, -2.f);
    best_j.assign(n, -1);
  }
};

constexpr int kFine = 9;

// The coarse sweep (`heights` hypotheses over [-range, range], shared by every estimator: one
// sampling per height), then per estimator 9 finer heights within a coarse step of its best.
Status run_sweep(const Sweep& s, const ReliefBakeOptions& o, const ProgressFn& progress,
                 std::array<SweepTrack, kEstimators>* tracks, float* fine_step_out) {
  const size_t ntex = s.atlas->texels.size();
  tbb::enumerable_thread_specific<BandScorer> scorers;
  std::array<std::vector<float>, kEstimators> score;
  std::array<float*, kEstimators> out{};
  for (int e = 0; e < kEstimators; ++e) {
    score[size_t(e)].assign(ntex, -2.f);
    out[size_t(e)] = score[size_t(e)].data();
    (*tracks)[size_t(e)].init(ntex);
  }
  std::vector<float> pass_height(ntex);
  const int J = std::max(3, o.heights | 1);
  const float coarse_step = 2.f * s.range / float(J - 1);
  for (int j = 0; j < J; ++j) {
    const float h = -s.range + coarse_step * float(j);
    std::fill(pass_height.begin(), pass_height.end(), h);
    const float* p = pass_height.data();
    score_pass(s, s.coarse, scorers, {p, p, p}, 0x7u, out);
    for (int e = 0; e < kEstimators; ++e) {
      SweepTrack& t = (*tracks)[size_t(e)];
      const std::vector<float>& sc = score[size_t(e)];
      for (size_t k = 0; k < ntex; ++k) {
        if (sc[k] > t.best[k]) {
          t.best[k] = sc[k];
          t.coarse_h[k] = h;
        }
        t.mean[k] += (sc[k] > -2.f ? sc[k] : 0.f) / float(J);
        if (j == J / 2) t.at_proxy[k] = sc[k];  // h = 0 exactly (J is odd)
      }
    }
    if (progress && !progress("relief", 0.05f + 0.5f * float(j + 1) / float(J))) return Status::error("cancelled");
  }
  // Every texel takes the coarse results of its block's sampled texel.
  for (int y = 0; y < s.H; ++y)
    for (int x = 0; x < s.W; ++x) {
      const int32_t k = s.record_at[size_t(y) * s.W + x];
      const int32_t rep = s.coarse.record_at[size_t(y / 2) * s.coarse.W + size_t(x / 2)];
      if (k < 0 || k == rep) continue;
      for (SweepTrack& t : *tracks) {
        t.best[size_t(k)] = t.best[size_t(rep)];
        t.mean[size_t(k)] = t.mean[size_t(rep)];
        t.coarse_h[size_t(k)] = t.coarse_h[size_t(rep)];
        t.at_proxy[size_t(k)] = t.at_proxy[size_t(rep)];
      }
    }
  const float fine_step = coarse_step / float(kFine - 1) * 2.f;
  *fine_step_out = fine_step;
  std::array<std::vector<float>, kEstimators> fine_height;
  for (auto& f : fine_height) f.resize(ntex);
  for (int j = 0; j < kFine; ++j) {
    const float delta = fine_step * float(j - kFine / 2);
    for (int e = 0; e < kEstimators; ++e)
      for (size_t k = 0; k < ntex; ++k)
        fine_height[size_t(e)][k] = std::clamp((*tracks)[size_t(e)].coarse_h[k] + delta, -s.range, s.range);
    score_pass(s, s.fine, scorers, {fine_height[0].data(), fine_height[1].data(), fine_height[2].data()}, 0x7u, out);
    for (int e = 0; e < kEstimators; ++e) {
      SweepTrack& t = (*tracks)[size_t(e)];
      const std::vector<float>& sc = score[size_t(e)];
      for (size_t k = 0; k < ntex; ++k) {
        if (t.best_j[k] == j - 1) t.best_right[k] = sc[k];
        if (sc[k] > t.fine_best[k]) {
          t.fine_best[k] = sc[k];
          t.best_j[k] = j;
          t.best_left[k] = t.prev[k];
          t.best_right[k] = -2.f;
        }
        t.prev[k] = sc[k];
      }
    }
    if (progress && !progress("relief", 0.55f + 0.3f * float(j + 1) / float(kFine))) return Status::error("cancelled");
  }
  return Status::ok();
}

// Cells of a grid within `radius` cells of a marked one.
std::vector<uint8_t> dilate(const std::vector<uint8_t>& marked, int w, int h, int radius) {
  std::vector<float> in(marked.begin(), marked.end()), sums, tmp;
  box_sum(in, w, h, 1, radius, &sums, &tmp);
  std::vector<uint8_t> out(marked.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = sums[i] > 0.5f;
  return out;
}

// The grids of the sweep. Scored: the texels whose patch (in their most frontal camera, at the
// proxy) has the contrast a height can be read from (the others never decide one, step 3), and
// the coarse cells holding one; sampled: those within a patch radius of a scored one. The coarse
// grid samples the first texel of each 2 x 2 block (row by row) and scores patches of half the
// radius (rounded up), about the same surface.
void build_grids(float min_contrast, Sweep* s) {
  const size_t ntex = s->atlas->texels.size(), grid = size_t(s->W) * s->H;
  std::vector<float> q(grid * 3, 0.f), sums, tmp;
  for (size_t k = 0; k < ntex; ++k) {
    const uint16_t c = s->camera(k, 0);
    if (c == kNoCamera) continue;
    const int16_t l = s->luma(k, c, 0.f);
    if (l == kAbsent) continue;
    const float v = float(l) / kLumaScale;
    const size_t t = s->texel(k).texel;
    q[t * 3] = 1.f;
    q[t * 3 + 1] = v;
    q[t * 3 + 2] = v * v;
  }
  box_sum(q, s->W, s->H, 3, s->r, &sums, &tmp);
  Grid& f = s->fine;
  f.W = s->W;
  f.H = s->H;
  f.record_at = s->record_at;
  f.r = s->r;
  f.scored.assign(grid, 0);
  for (size_t k = 0; k < ntex; ++k) {
    const size_t t = s->texel(k).texel;
    const float* b = sums.data() + t * 3;
    if (!(b[0] > 0.f)) continue;
    const float var = std::max(0.f, b[2] / b[0] - (b[1] / b[0]) * (b[1] / b[0]));
    f.scored[t] = std::sqrt(var) >= min_contrast;
  }
  f.sampled = dilate(f.scored, f.W, f.H, f.r);
  Grid& c = s->coarse;
  c.W = (s->W + 1) / 2;
  c.H = (s->H + 1) / 2;
  c.r = (s->r + 1) / 2;
  c.record_at.assign(size_t(c.W) * c.H, -1);
  c.scored.assign(c.record_at.size(), 0);
  for (int y = 0; y < s->H; ++y)
    for (int x = 0; x < s->W; ++x) {
      const size_t t = size_t(y) * s->W + x, cell = size_t(y / 2) * c.W + size_t(x / 2);
      if (s->record_at[t] < 0) continue;
      if (c.record_at[cell] < 0) c.record_at[cell] = s->record_at[t];
      c.scored[cell] |= f.scored[t];
    }
  c.sampled = dilate(c.scored, c.W, c.H, c.r);
  for (Grid* g : {&f, &c}) g->min_count = 0.6f * float((2 * g->r + 1) * (2 * g->r + 1));
}

// One estimator's raw height and confidence per texel (docs/relief.md step 3).
void decide_heights(const SweepTrack& t, float fine_step, float range,
                    const ReliefBakeOptions& o, std::vector<float>* raw, std::vector<float>* conf) {
  const size_t ntex = t.best.size();
  raw->assign(ntex, 0.f);
  conf->assign(ntex, 0.f);
  for (size_t k = 0; k < ntex; ++k) {
    if (t.best_j[k] < 0 || std::max(t.best[k], t.fine_best[k]) < o.min_zncc) continue;
    float h = t.coarse_h[k] + fine_step * float(t.best_j[k] - kFine / 2);
    const float a = t.best_left[k], b = t.fine_best[k], c = t.best_right[k];
    if (a > -2.f && c > -2.f) {  // parabola through the best and its two neighbours
      const float den = a - 2.f * b + c;
      if (den < 0.f) h += fine_step * std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f);
    }
    // The proxy is the prior: where the photos agree with it almost as well as with the best
    // height, the texel decides for the proxy.
    if (t.at_proxy[k] > -2.f && std::max(b, t.best[k]) - t.at_proxy[k] < o.proxy_margin) h = 0.f;
    (*raw)[k] = std::clamp(h, -range, range);
    (*conf)[k] = std::clamp(std::max(b, t.best[k]) - t.mean[k], 0.f, 1.f);
  }
}

// The texel neighbourhood of the seam map: the record seen at texel offset (dx, dy) from record k
// (SeamNeighbourhood::locate), or -1. Without a seam map every chart's border is closed.
class Neighbours {
 public:
  Neighbours(const Sweep& s, const std::vector<uint32_t>& texel_chart, const std::vector<SeamCrossing>& crossings,
             float seam_radius)
      : s_(s), texel_chart_(texel_chart) {
    const size_t ntex = s.atlas->texels.size();
    records_.resize(ntex);
    for (size_t k = 0; k < ntex; ++k) records_[k] = detail::texel_record(s.texel(k), 1);
    view_.atlas_width = uint32_t(s.W);
    view_.atlas_height = uint32_t(s.H);
    view_.texels = {records_.data(), records_.size()};
    view_.texel_charts = {texel_chart.data(), texel_chart.size()};
    view_.seam_crossings = {crossings.data(), crossings.size()};
    view_.seam_radius = seam_radius;
    seams_.emplace(view_);
  }
  uint32_t chart(size_t k) const { return texel_chart_.empty() ? 0u : texel_chart_[k]; }
  uint32_t texel_of(size_t k) const { return s_.texel(k).texel; }
  int32_t operator()(size_t k, int dx, int dy) const {
    const uint32_t texel = s_.texel(k).texel;
    uint32_t t;
    if (!seams_->locate(chart(k), int(texel % uint32_t(s_.W)) + dx, int(texel / uint32_t(s_.W)) + dy, &t)) return -1;
    return s_.record_at[t];
  }
  // Per texel, whether every texel of its (2 radius + 1)^2 grid window is a texel of its own chart:
  // there the neighbourhood is the grid window itself (no border, no crossing), so windowed sums
  // over the grid are exact and neighbours can be read straight off the grid. (No texel of the
  // window is off the proxy or touches another chart: two grid neighbours of different charts
  // would both be border texels.)
  std::vector<uint8_t> interior(int radius) const {
    const size_t grid = size_t(s_.W) * s_.H;
    std::vector<uint8_t> border(grid, 1);
    for (int y = 0; y < s_.H; ++y)
      for (int x = 0; x < s_.W; ++x) {
        const int32_t k = s_.record_at[size_t(y) * s_.W + x];
        if (k < 0) continue;
        bool b = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int xx = x + dx, yy = y + dy;
          const int32_t q = xx < 0 || yy < 0 || xx >= s_.W || yy >= s_.H ? -1 : s_.record_at[size_t(yy) * s_.W + xx];
          b |= q < 0 || chart(size_t(q)) != chart(size_t(k));
        }
        border[size_t(y) * s_.W + x] = b;
      }
    // Off the atlas counts as border too: pad by the radius.
    const int pw = s_.W + 2 * radius, ph = s_.H + 2 * radius;
    std::vector<uint8_t> padded(size_t(pw) * ph, 1);
    for (int y = 0; y < s_.H; ++y)
      std::copy_n(border.data() + size_t(y) * s_.W, s_.W, padded.data() + size_t(y + radius) * pw + radius);
    const std::vector<uint8_t> near = dilate(padded, pw, ph, radius);
    std::vector<uint8_t> out(s_.atlas->texels.size());
    for (size_t k = 0; k < out.size(); ++k) {
      const uint32_t t = s_.texel(k).texel;
      out[k] = !near[size_t(t / uint32_t(s_.W) + radius) * pw + t % uint32_t(s_.W) + radius];
    }
    return out;
  }
  int width() const { return s_.W; }
  const int32_t* record_at() const { return s_.record_at.data(); }

 private:
  const Sweep& s_;
  const std::vector<uint32_t>& texel_chart_;
  std::vector<TexelRecord> records_;
  AssetView view_;
  std::optional<SeamNeighbourhood> seams_;
};

// The mean over the (2 radius + 1)^2 neighbourhood of every texel (across seams), within +-range.
std::vector<float> box_filter(const Neighbours& nb, const std::vector<float>& in, int radius, float range) {
  std::vector<float> out(in.size(), 0.f);
  const std::vector<uint8_t> inner = nb.interior(radius);
  const int W = nb.width();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, in.size(), 1024), [&](const tbb::blocked_range<size_t>& rr) {
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      double sum = 0;
      int n = 0;
      const int32_t* at = nb.record_at() + nb.texel_of(k);
      for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
          const int32_t q = inner[k] ? at[dy * W + dx] : nb(k, dx, dy);
          if (q < 0) continue;
          sum += in[size_t(q)];
          ++n;
        }
      out[k] = std::clamp(n > 0 ? float(sum / n) : in[k], -range, range);
    }
  });
  return out;
}

// The weighted median (a bin) of the confident heights around texel k, gathered through the
// seam map, and their total weight.
int median_around(const Neighbours& nb, size_t k, int radius, const std::vector<int>& bins,
                  const std::vector<uint32_t>& weights, std::vector<WeightedBin>* v, uint64_t* total) {
  v->clear();
  *total = 0;
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int32_t q = nb(k, dx, dy);
      if (q < 0 || weights[size_t(q)] == 0) continue;
      v->push_back({bins[size_t(q)], weights[size_t(q)]});
      *total += weights[size_t(q)];
    }
  return *total > 0 ? weighted_median(*v, *total) : 0;
}

// The median stage over one atlas row: runs of interior texels slide a histogram along the row
// (one column in, one out per texel); the other texels gather their neighbourhood.
void median_row(const Sweep& s, const Neighbours& nb, int y, int radius, const std::vector<uint8_t>& inner,
                const std::vector<int>& bins, const std::vector<uint32_t>& weights, std::vector<int>* med_bin,
                std::vector<uint64_t>* total, SlidingMedian* hist, std::vector<WeightedBin>* v) {
  const int W = s.W;
  auto column = [&](int x, bool in) {
    for (int dy = -radius; dy <= radius; ++dy) {
      const int32_t q = s.record_at[size_t(y + dy) * W + size_t(x)];
      if (weights[size_t(q)] == 0) continue;
      if (in) hist->add(bins[size_t(q)], weights[size_t(q)]);
      else hist->remove(bins[size_t(q)], weights[size_t(q)]);
    }
  };
  int run_start = -1;
  for (int x = 0; x <= W; ++x) {
    const int32_t k = x < W ? s.record_at[size_t(y) * W + size_t(x)] : -1;
    const bool interior = k >= 0 && inner[size_t(k)];
    if (interior) {
      if (run_start < 0) {
        run_start = x;
        for (int dx = -radius; dx <= radius; ++dx) column(x + dx, true);
      } else {
        column(x - radius - 1, false);
        column(x + radius, true);
      }
      (*total)[size_t(k)] = hist->total();
      (*med_bin)[size_t(k)] = hist->total() > 0 ? hist->median() : 0;
      continue;
    }
    if (run_start >= 0) {  // the run ended at x - 1: empty the histogram
      for (int dx = -radius; dx <= radius; ++dx) column(x - 1 + dx, false);
      run_start = -1;
    }
    if (k >= 0) (*med_bin)[size_t(k)] = median_around(nb, size_t(k), radius, bins, weights, v, &(*total)[size_t(k)]);
  }
}

// Per texel, how many marked texels its (2 radius + 1)^2 grid window holds (exact for interior
// texels, Neighbours::interior).
std::vector<float> window_counts(const Neighbours& nb, const Sweep& s, const std::vector<uint8_t>& marked, int radius) {
  std::vector<float> grid(size_t(s.W) * s.H, 0.f), sums, tmp;
  for (size_t k = 0; k < marked.size(); ++k) grid[nb.texel_of(k)] = marked[k];
  box_sum(grid, s.W, s.H, 1, radius, &sums, &tmp);
  std::vector<float> out(marked.size());
  for (size_t k = 0; k < out.size(); ++k) out[k] = sums[nb.texel_of(k)];
  return out;
}

// Regularisation (docs/relief.md step 4): the confidence-weighted median, the neighbours' decision for
// undecided texels, the slope filter. Returns the heights and counts the texels filled. Interior
// texels (Neighbours::interior) whose window holds nothing to decide are skipped, by exact counts.
std::vector<float> regularise(const Sweep& s, const Neighbours& nb, const std::vector<float>& raw,
                              const std::vector<float>& conf, const ReliefBakeOptions& o, size_t* filled_texels) {
  const size_t ntex = raw.size();
  const Quantiser quant{s.range};
  std::vector<int> bins(ntex), med_bin(ntex, 0);
  std::vector<uint32_t> weights(ntex);
  std::vector<uint64_t> total(ntex, 0);
  for (size_t k = 0; k < ntex; ++k) {
    bins[k] = quant.bin(raw[k]);
    weights[k] = Quantiser::weight(conf[k]);
  }
  const int mr = o.median_radius;
  {
    const std::vector<uint8_t> inner = nb.interior(mr);
    tbb::enumerable_thread_specific<SlidingMedian> hists;
    tbb::parallel_for(0, s.H, [&](int y) {
      std::vector<WeightedBin> v;
      median_row(s, nb, y, mr, inner, bins, weights, &med_bin, &total, &hists.local(), &v);
    });
  }
  std::vector<float> med(ntex, 0.f), support(ntex, 0.f);
  for (size_t k = 0; k < ntex; ++k) {
    med[k] = total[k] > 0 ? quant.height(med_bin[k]) : 0.f;
    support[k] = float(double(total[k]) / 1024.0);
  }
  // Decided: enough confidence around (a quarter of the window at full confidence 0.2).
  const float decided = 0.05f * float((2 * mr + 1) * (2 * mr + 1)) * 0.2f;
  std::vector<float> filled = med;
  const int fr = o.fill_radius;
  const int stride = std::max(1, fr / 6);
  const size_t samples = size_t((2 * fr / stride + 1) * (2 * fr / stride + 1));
  std::vector<uint8_t> is_decided(ntex);
  for (size_t k = 0; k < ntex; ++k) is_decided[k] = support[k] >= decided;
  const std::vector<uint8_t> inner = nb.interior(fr);
  const std::vector<float> decided_around = window_counts(nb, s, is_decided, fr);
  std::atomic<size_t> filled_count{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& rr) {
    std::vector<WeightedBin> v;
    size_t local = 0;
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      if (is_decided[k]) continue;
      filled[k] = 0.f;
      // The strided samples are a subset of the window: too few decided in the whole window
      // means too few among them.
      if (inner[k] && double(decided_around[k]) * 4.0 < double(samples)) continue;
      v.clear();
      uint64_t sum = 0;
      const int32_t* at = s.record_at.data() + nb.texel_of(k);
      for (int dy = -fr; dy <= fr; dy += stride)
        for (int dx = -fr; dx <= fr; dx += stride) {
          const int32_t q = inner[k] ? at[dy * s.W + dx] : nb(k, dx, dy);
          if (q < 0 || !is_decided[size_t(q)]) continue;
          v.push_back({med_bin[size_t(q)], uint32_t(std::min<uint64_t>(total[size_t(q)], 0xffffffffu))});
          sum += v.back().w;
        }
      // The neighbours decide when they surround the texel well enough; else h = 0.
      if (v.size() * 4 >= samples) {
        filled[k] = quant.height(weighted_median(v, sum));
        ++local;
      }
    }
    filled_count += local;
  });
  if (filled_texels) *filled_texels = filled_count.load();
  return box_filter(nb, filled, o.slope_radius, s.range);
}

// A fold's heights as the runtime's march reads them (runtime/relief.h): the texel records, the
// heights, the page bounds, the seam map; no samples (the march's turn toward the cameras is off
// in the check, so nothing reads them).
class FoldField {
 public:
  FoldField(const Sweep& s, const std::vector<float>& heights, const std::vector<uint32_t>& texel_chart,
            const std::vector<SeamCrossing>& crossings, float seam_radius, const std::vector<Camera>& cameras)
      : heights_(heights) {
    const Atlas& atlas = *s.atlas;
    const size_t ntex = atlas.texels.size();
    records_.resize(ntex);
    for (size_t k = 0; k < ntex; ++k) records_[k] = detail::texel_record(atlas.texels[k], 1);
    offsets_.assign(ntex + 1, 0);
    const int pages = std::max(atlas.pages, 1);
    pages_.assign(size_t(pages), ReliefPage{0.f, 0.f, s.range, 0u});
    const uint32_t page_texels = uint32_t(atlas.width) * uint32_t(std::max(atlas.page_height, 1));
    std::vector<uint8_t> any(pages_.size(), 0);
    for (size_t k = 0; k < ntex; ++k) {
      ReliefPage& p = pages_[std::min<size_t>(atlas.texels[k].texel / page_texels, pages_.size() - 1)];
      const float h = heights_[k];
      p.h_min = any[&p - pages_.data()] ? std::min(p.h_min, h) : h;
      p.h_max = any[&p - pages_.data()] ? std::max(p.h_max, h) : h;
      any[&p - pages_.data()] = 1;
    }
    view_.atlas_width = uint32_t(atlas.width);
    view_.atlas_height = uint32_t(atlas.height);
    view_.texel_size = atlas.texel_size;
    view_.cameras = cameras;
    view_.texels = {records_.data(), records_.size()};
    view_.sample_offsets = {offsets_.data(), offsets_.size()};
    view_.pages = uint32_t(pages);
    view_.texel_charts = {texel_chart.data(), texel_chart.size()};
    view_.seam_crossings = {crossings.data(), crossings.size()};
    view_.seam_radius = seam_radius;
    view_.heights = {heights_.data(), heights_.size()};
    view_.relief_pages = {pages_.data(), pages_.size()};
    field_.emplace(view_);
  }
  const ReliefField& field() const { return *field_; }

 private:
  std::vector<float> heights_;
  std::vector<TexelRecord> records_;
  std::vector<uint64_t> offsets_;
  std::vector<ReliefPage> pages_;
  AssetView view_;
  std::optional<ReliefField> field_;
};

// The held-out render error of one fold's heights, per texel: what a render from each camera c of
// the held-out fold shows against what c photographed. A render from c shows, through the proxy
// point of texel r, the texel s the march from c lands on, in the colour of the choosing fold's
// cameras there (their mean sRGB luma where they see s displaced by its height); c photographed
// its luma where it sees r's proxy point. On the proxy (h = 0) s = r and the choosing fold's
// cameras are read at r's proxy point. Squared errors in [0, 1], summed per texel over the
// held-out cameras that see it; `count` of them, both errors over the same cameras. Every other
// texel of every other row is checked (`checked`).
struct HeldOut {
  std::vector<float> error_h, error_0;
  std::vector<uint8_t> count;
};
HeldOut held_out_render(const Sweep& s, const FoldField& fold, const std::vector<float>& heights, int chosen_fold,
                        const std::vector<uint32_t>& checked, const std::vector<Camera>& cameras) {
  const size_t ntex = s.atlas->texels.size();
  // The choosing fold's mean luma at every texel, displaced and on the proxy (-1: none sees it).
  auto chosen_mean = [&](const std::vector<float>* h) {
    std::vector<float> mean(ntex, -1.f);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 2048), [&](const tbb::blocked_range<size_t>& rr) {
      for (size_t k = rr.begin(); k < rr.end(); ++k) {
        int sum = 0, n = 0;
        for (int j = 0; j < s.K; ++j) {
          const uint16_t c = s.camera(k, j);
          if (c == kNoCamera) break;
          if (!s.in(k, j, 1 + chosen_fold)) continue;
          const int16_t l = s.luma(k, c, h ? (*h)[k] : 0.f);
          if (l == kAbsent) continue;
          sum += l;
          ++n;
        }
        if (n > 0) mean[k] = float(sum) / (float(n) * kLumaScale);
      }
    });
    return mean;
  };
  const std::vector<float> shown_h = chosen_mean(&heights), shown_0 = chosen_mean(nullptr);
  HeldOut ho;
  ho.error_h.assign(ntex, 0.f);
  ho.error_0.assign(ntex, 0.f);
  ho.count.assign(ntex, 0);
  ReliefOptions march;
  march.fade_end = 0.f;  // the march from the camera itself: its direction is a checked one
  std::vector<uint32_t> source;
  const int held_estimator = 2 - chosen_fold;
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (fold_of(uint16_t(c)) == chosen_fold) continue;
    march_records(fold.field(), glm::vec3(cameras[c].center()), march, checked, &source);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, checked.size(), 2048), [&](const tbb::blocked_range<size_t>& rr) {
      for (size_t i = rr.begin(); i < rr.end(); ++i) {
        const size_t r = checked[i];
        bool held = false;
        for (int j = 0; j < s.K && !held; ++j) held = s.camera(r, j) == c && s.in(r, j, held_estimator);
        if (!held || shown_h[source[i]] < 0.f || shown_0[r] < 0.f) continue;
        const int16_t truth = s.luma(r, uint16_t(c), 0.f);
        if (truth == kAbsent) continue;
        const float t = float(truth) / kLumaScale;
        ho.error_h[r] += (t - shown_h[source[i]]) * (t - shown_h[source[i]]);
        ho.error_0[r] += (t - shown_0[r]) * (t - shown_0[r]);
        ++ho.count[r];
      }
    });
  }
  return ho;
}

// The self-check's regions: per texel, its region (a tile of region_size texels of the atlas grid
// within one chart), numbered in ascending (tile, chart) order.
std::vector<uint32_t> region_of_texels(const Sweep& s, const Neighbours& nb, int region_size, size_t* count) {
  const size_t ntex = s.atlas->texels.size();
  const uint32_t tiles_x = uint32_t((s.W + region_size - 1) / region_size);
  std::vector<uint64_t> keys(ntex);
  for (size_t k = 0; k < ntex; ++k) {
    const uint32_t t = s.texel(k).texel;
    const uint64_t tile = uint64_t(t / uint32_t(s.W) / uint32_t(region_size)) * tiles_x +
                          (t % uint32_t(s.W)) / uint32_t(region_size);
    keys[k] = (tile << 32) | nb.chart(k);
  }
  std::vector<uint64_t> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<uint32_t> region(ntex);
  for (size_t k = 0; k < ntex; ++k)
    region[k] = uint32_t(std::lower_bound(sorted.begin(), sorted.end(), keys[k]) - sorted.begin());
  *count = sorted.size();
  return region;
}

// The self-check (docs/relief.md step 5): per region, the held-out error at the heights each fold chose
// against at the proxy, on the other fold's cameras. Returns per texel whether its region keeps
// relief, and fills the estimate's figures.
std::vector<uint8_t> self_check(const Sweep& s, const Neighbours& nb, const std::array<std::vector<float>, 2>& fold_heights,
                                const std::vector<uint32_t>& texel_chart, const std::vector<SeamCrossing>& crossings,
                                float seam_radius, const std::vector<Camera>& cameras, const ReliefBakeOptions& o,
                                ReliefEstimate* est) {
  const size_t ntex = s.atlas->texels.size();
  size_t regions = 0;
  const std::vector<uint32_t> region = region_of_texels(s, nb, o.region_size, &regions);
  std::vector<uint32_t> checked;
  for (size_t k = 0; k < ntex; ++k) {
    const uint32_t t = s.texel(k).texel;
    if ((t % uint32_t(s.W)) % 2 == 0 && (t / uint32_t(s.W)) % 2 == 0) checked.push_back(uint32_t(k));
  }
  // Fold f chose heights fold_heights[f]; the other fold's cameras (held out) score them.
  std::array<HeldOut, 2> held;
  for (int f = 0; f < 2; ++f) {
    const FoldField fold(s, fold_heights[size_t(f)], texel_chart, crossings, seam_radius, cameras);
    held[size_t(f)] = held_out_render(s, fold, fold_heights[size_t(f)], f, checked, cameras);
  }
  struct Sums {
    double e_h[2] = {0, 0}, e_0[2] = {0, 0};
    size_t n[2] = {0, 0};
  };
  std::vector<Sums> sums(regions);
  for (size_t k = 0; k < ntex; ++k)
    for (int f = 0; f < 2; ++f) {
      const HeldOut& h = held[size_t(f)];
      if (h.count[k] == 0) continue;
      Sums& r = sums[region[k]];
      r.e_h[f] += h.error_h[k];
      r.e_0[f] += h.error_0[k];
      r.n[f] += h.count[k];
    }
  // A gain below one 8-bit grey level squared per sample is within the photos' quantisation and
  // the sampling's interpolation: it says nothing about the surface.
  const double floor_gain = 1.0 / (255.0 * 255.0);
  std::vector<uint8_t> keep_region(regions, 0);
  double e_h = 0, e_0 = 0, e_kept = 0;
  size_t n = 0;
  for (size_t g = 0; g < regions; ++g) {
    const Sums& r = sums[g];
    // Pooled over both folds (two-fold cross-validation's error).
    const double eh = r.e_h[0] + r.e_h[1], e0 = r.e_0[0] + r.e_0[1];
    const size_t rn = r.n[0] + r.n[1];
    // ... and each fold's heights must lower the other fold's error (both halves agree).
    const bool keep = rn >= size_t(o.min_region_samples) && eh < (1.0 - o.min_gain) * e0 &&
                      e0 - eh >= floor_gain * double(rn) && r.e_h[0] < r.e_0[0] && r.e_h[1] < r.e_0[1];
    keep_region[g] = keep;
    est->kept_regions += keep;
    for (int f = 0; f < 2; ++f) {
      e_h += r.e_h[f];
      e_0 += r.e_0[f];
      e_kept += keep ? r.e_h[f] : r.e_0[f];
      n += r.n[f];
    }
  }
  est->regions = regions;
  est->checked_samples = n;
  if (n > 0) {
    est->heldout_rms_proxy = std::sqrt(e_0 / double(n));
    est->heldout_rms_relief = std::sqrt(e_h / double(n));
    est->heldout_rms_kept = std::sqrt(e_kept / double(n));
  }
  std::vector<uint8_t> keep(ntex);
  for (size_t k = 0; k < ntex; ++k) keep[k] = keep_region[region[k]];
  return keep;
}

// The heights of the kept regions (0 elsewhere); where a kept region meets one that keeps the
// proxy, the box filter of the slope radius over both, so that the border is a slope, not a step.
std::vector<float> apply_decision(const Neighbours& nb, const std::vector<float>& heights,
                                  const std::vector<uint8_t>& keep, int slope_radius) {
  const size_t ntex = heights.size();
  std::vector<float> masked(ntex);
  for (size_t k = 0; k < ntex; ++k) masked[k] = keep[k] ? heights[k] : 0.f;
  std::vector<float> out = masked;
  const int sr = slope_radius;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& rr) {
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      double sum = 0;
      int n = 0;
      bool mixed = false;
      for (int dy = -sr; dy <= sr; ++dy)
        for (int dx = -sr; dx <= sr; ++dx) {
          const int32_t q = nb(k, dx, dy);
          if (q < 0) continue;
          mixed |= keep[size_t(q)] != keep[k];
          sum += masked[size_t(q)];
          ++n;
        }
      if (mixed && n > 0) out[k] = float(sum / n);
    }
  });
  return out;
}

// Folds (docs/relief.md step 6): where the displaced texel frame flips against the proxy's, halve h
// (five times at most, then 0). Returns the texels folded at first.
size_t reduce_folds(const Sweep& s, const Neighbours& nb, std::vector<float>* heights) {
  std::vector<float>& out = *heights;
  const size_t ntex = out.size();
  size_t first = 0;
  for (int pass = 0; pass < 5; ++pass) {
    std::vector<uint8_t> folded(ntex, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 4096), [&](const tbb::blocked_range<size_t>& rr) {
      for (size_t k = rr.begin(); k < rr.end(); ++k) {
        if (out[k] == 0.f) continue;
        const int32_t xp = nb(k, 1, 0), xm = nb(k, -1, 0), yp = nb(k, 0, 1), ym = nb(k, 0, -1);
        if (xp < 0 || xm < 0 || yp < 0 || ym < 0) continue;
        auto P = [&](int32_t q) { return s.texel(size_t(q)).position; };
        auto D = [&](int32_t q) { return s.texel(size_t(q)).position + out[size_t(q)] * s.texel(size_t(q)).normal; };
        const glm::vec3 n0 = glm::cross(P(xp) - P(xm), P(yp) - P(ym));
        const glm::vec3 n1 = glm::cross(D(xp) - D(xm), D(yp) - D(ym));
        if (glm::dot(n0, n1) <= 0.f) folded[k] = 1;
      }
    });
    size_t nf = 0;
    for (size_t k = 0; k < ntex; ++k)
      if (folded[k]) {
        out[k] = pass == 4 ? 0.f : 0.5f * out[k];
        ++nf;
      }
    if (pass == 0) first = nf;
    if (nf == 0) break;
  }
  return first;
}

Status check_inputs(const Atlas& atlas, const std::vector<uint32_t>& texel_chart, const std::vector<Camera>& cameras,
                    const std::vector<LumaImage>& lumas, const ReliefBakeOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (lumas.size() != cameras.size()) return Status::error("relief: one luma image per camera is needed");
  for (size_t c = 0; c < cameras.size(); ++c)
    if (lumas[c].width != cameras[c].width || lumas[c].height != cameras[c].height ||
        lumas[c].y.size() != size_t(lumas[c].width) * lumas[c].height)
      return Status::error("relief: the photo of camera '" + cameras[c].name + "' does not have its camera's size");
  if (!texel_chart.empty() && texel_chart.size() != atlas.texels.size())
    return Status::error("relief: one chart id per atlas texel is needed");
  if (cameras.size() > kNoCamera) return Status::error("relief: at most 65535 cameras");
  return Status::ok();
}

}  // namespace

Result<ReliefEstimate> estimate_relief(const Atlas& atlas, const std::vector<uint32_t>& texel_chart,
                                       const std::vector<SeamCrossing>& crossings, float seam_radius,
                                       const RayScene& scene, const std::vector<Camera>& cameras,
                                       const std::vector<LumaImage>& lumas, const ReliefBakeOptions& options,
                                       const ProgressFn& progress) {
  const auto t0 = Clock::now();
  MACHTEX_RETURN_IF_ERROR(check_inputs(atlas, texel_chart, cameras, lumas, options));
  ReliefEstimate est;
  est.range = relief_range_for(atlas.mesh, options);
  if (!(est.range > 0.f)) return Status::error("relief: the proxy has no extent to derive a height range from; give one");
  const size_t ntex = atlas.texels.size();
  est.heights.assign(ntex, 0.f);
  // Two folds of at least two cameras each are needed to check the heights on held-out photos.
  if (ntex == 0 || cameras.size() < 4) {
    est.seconds = seconds_since(t0);
    return est;
  }
  Sweep s;
  s.atlas = &atlas;
  s.lumas = &lumas;
  s.W = atlas.width;
  s.H = atlas.height;
  s.record_at.assign(size_t(s.W) * s.H, -1);
  for (size_t k = 0; k < ntex; ++k) s.record_at[atlas.texels[k].texel] = int32_t(k);
  for (const Camera& c : cameras) s.cams.emplace_back(c, 0.f);
  s.M = std::min<int>(options.max_cameras, int(cameras.size()));
  s.K = std::min<int>(2 * s.M, int(cameras.size()));
  s.r = options.window;
  s.range = est.range;

  find_camera_sets(scene, cameras, &s);
  build_grids(options.min_contrast, &s);
  if (progress && !progress("relief", 0.05f)) return Status::error("cancelled");
  std::array<SweepTrack, kEstimators> tracks;
  float fine_step = 0.f;
  MACHTEX_RETURN_IF_ERROR(run_sweep(s, options, progress, &tracks, &fine_step));
  const Neighbours nb(s, texel_chart, crossings, seam_radius);
  // Every estimator's heights: all cameras (kept where the check passes) and each fold.
  std::array<std::vector<float>, kEstimators> heights;
  for (int e = 0; e < kEstimators; ++e) {
    std::vector<float> raw, conf;
    decide_heights(tracks[size_t(e)], fine_step, est.range, options, &raw, &conf);
    if (e == 0)
      for (float c : conf) est.confident_texels += c > 0.f;
    heights[size_t(e)] = regularise(s, nb, raw, conf, options, e == 0 ? &est.filled_texels : nullptr);
    tracks[size_t(e)] = SweepTrack{};
  }
  if (progress && !progress("relief", 0.9f)) return Status::error("cancelled");
  std::vector<uint8_t> keep(ntex, 1);
  if (options.self_check)
    keep = self_check(s, nb, {heights[1], heights[2]}, texel_chart, crossings, seam_radius, cameras, options, &est);
  est.heights = apply_decision(nb, heights[0], keep, options.slope_radius);
  for (size_t k = 0; k < ntex; ++k) est.kept_texels += keep[k];
  est.folded_texels = reduce_folds(s, nb, &est.heights);
  est.seconds = seconds_since(t0);
  if (progress) progress("relief", 1.f);
  return est;
}

}  // namespace machtex
