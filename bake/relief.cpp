// Relief estimation by a texture-space plane sweep with ZNCC (bake/relief.h). The sweep is
// Collins' space-sweep (CVPR 1996) with the proxy's normals as the sweep direction, scored by
// zero-mean normalised cross-correlation over texel patches as in multi-view stereo (Goesele et al.
// 2007, "Multi-view stereo for community photo collections"); the regularisation is a
// confidence-weighted median (robust at steps) followed by a short box filter.

#include "bake/relief.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "bake/detail/sampling.h"
#include "runtime/image.h"
#include "runtime/seam_filter.h"

namespace machtex {

Status validate(const ReliefBakeOptions& o) {
  if (!(o.range >= 0.f) || !std::isfinite(o.range))
    return Status::error("--relief-range must be a positive number of metres");
  if (o.heights < 3 || o.heights > 1025) return Status::error("relief: the sweep needs 3 to 1025 heights");
  if (o.window < 1 || o.window > 8) return Status::error("relief: the ZNCC window radius must be 1 to 8 texels");
  if (o.max_cameras < 2 || o.max_cameras > 64) return Status::error("relief: 2 to 64 cameras per texel");
  if (o.median_radius < 0 || o.fill_radius < 0 || o.slope_radius < 0)
    return Status::error("relief: filter radii must be non-negative");
  return Status::ok();
}

float relief_range_for(const Mesh& mesh, const ReliefBakeOptions& options) {
  if (options.range > 0.f) return options.range;
  const Bounds3 b = bounds(mesh);
  return b.empty() ? 0.f : 0.06f * glm::length(b.extent());
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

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
  // Columns in bands of 32, each band walking the rows with running sums (cache-friendly).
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

struct WeightedHeight {
  float h, w;
};
// Weighted median of the entries (sorted in place by height, ties by weight for determinism).
float weighted_median(std::vector<WeightedHeight>& v, float total) {
  std::sort(v.begin(), v.end(), [](const WeightedHeight& a, const WeightedHeight& b) {
    return a.h < b.h || (a.h == b.h && a.w < b.w);
  });
  float acc = 0.f;
  for (const WeightedHeight& e : v) {
    acc += e.w;
    if (acc >= 0.5f * total) return e.h;
  }
  return v.empty() ? 0.f : v.back().h;
}

}  // namespace

Result<ReliefEstimate> estimate_relief(const Atlas& atlas, const std::vector<uint32_t>& texel_chart,
                                       const std::vector<SeamCrossing>& crossings, float seam_radius,
                                       const RayScene& scene, const std::vector<Camera>& cameras,
                                       const std::vector<LumaImage>& lumas, const ReliefBakeOptions& options,
                                       const ProgressFn& progress) {
  const auto t0 = Clock::now();
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (lumas.size() != cameras.size()) return Status::error("relief: one luma image per camera is needed");
  for (size_t c = 0; c < cameras.size(); ++c)
    if (lumas[c].width != cameras[c].width || lumas[c].height != cameras[c].height ||
        lumas[c].y.size() != size_t(lumas[c].width) * lumas[c].height)
      return Status::error("relief: the photo of camera '" + cameras[c].name + "' does not have its camera's size");
  if (!texel_chart.empty() && texel_chart.size() != atlas.texels.size())
    return Status::error("relief: one chart id per atlas texel is needed");

  ReliefEstimate est;
  est.range = relief_range_for(atlas.mesh, options);
  if (!(est.range > 0.f)) return Status::error("relief: the proxy has no extent to derive a range from; give --relief-range");
  const size_t ntex = atlas.texels.size();
  est.heights.assign(ntex, 0.f);
  const size_t ncam = cameras.size();
  if (ntex == 0 || ncam < 2) {
    est.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return est;
  }
  const int W = atlas.width, H = atlas.height;
  const size_t grid = size_t(W) * H;
  std::vector<int32_t> record_at(grid, -1);
  for (size_t k = 0; k < ntex; ++k) record_at[atlas.texels[k].texel] = int32_t(k);

  // 1. Visibility at the proxy: per texel its most frontal cameras (ties: lower index).
  std::vector<detail::CameraF> cams;
  for (const Camera& c : cameras) cams.emplace_back(c, 0.f);
  const float offset = float(default_ray_offset(atlas.mesh));
  const int M = std::min<int>(options.max_cameras, int(ncam));
  std::vector<uint16_t> slot(ntex * size_t(M), uint16_t(0xffff));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<std::pair<float, uint16_t>> seen;
    for (size_t k = r.begin(); k < r.end(); ++k) {
      const TexelSample& ts = atlas.texels[k];
      seen.clear();
      for (size_t c = 0; c < ncam; ++c) {
        glm::vec2 px;
        float w, dist;
        glm::vec3 dir;
        if (!cams[c].candidate(ts.position, ts.normal, &px, &w, &dir, &dist)) continue;
        if (scene.occluded(ts.position, dir, offset, dist - offset)) continue;
        seen.push_back({-glm::dot(dir, ts.normal), uint16_t(c)});
      }
      std::sort(seen.begin(), seen.end());
      for (int j = 0; j < M && j < int(seen.size()); ++j) slot[k * M + j] = seen[size_t(j)].second;
    }
  });
  if (progress && !progress("relief", 0.05f)) return Status::error("cancelled");

  // 2. The sweep. One pass evaluates every texel k at a height height_of(k): every camera's luma
  //    per texel (grid images, NaN where it does not see the texel), the leave-one-out mean of the
  //    others, masked box sums, ZNCC averaged over the cameras -> score[k] (-2: no score).
  const int r = options.window;
  const float min_count = 0.6f * float((2 * r + 1) * (2 * r + 1));
  std::vector<float> luma(grid * ncam, kNaN);
  std::vector<float> sum(grid), count(grid);
  std::vector<float> score_sum(grid), score_n(grid);
  std::vector<float> quantities(grid * 6), sums, tmp;
  std::vector<float> pass_height(ntex), score(ntex);
  std::vector<uint8_t> used_camera(ncam, 0);
  for (uint16_t c : slot)
    if (c != 0xffff) used_camera[c] = 1;
  auto run_pass = [&]() {
    std::fill(luma.begin(), luma.end(), kNaN);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 2048), [&](const tbb::blocked_range<size_t>& rr) {
      for (size_t k = rr.begin(); k < rr.end(); ++k) {
        const TexelSample& ts = atlas.texels[k];
        const glm::vec3 x = ts.position + pass_height[k] * ts.normal;
        for (int s = 0; s < M; ++s) {
          const uint16_t c = slot[k * M + s];
          if (c == 0xffff) break;
          glm::vec2 px;
          float w, dist;
          glm::vec3 dir;
          if (!cams[c].candidate(x, ts.normal, &px, &w, &dir, &dist)) continue;
          luma[size_t(c) * grid + ts.texel] = sample_luma(lumas[c], px);
        }
      }
    });
    std::fill(sum.begin(), sum.end(), 0.f);
    std::fill(count.begin(), count.end(), 0.f);
    for (size_t c = 0; c < ncam; ++c)  // camera order: deterministic sums
      tbb::parallel_for(tbb::blocked_range<size_t>(0, grid, 8192), [&](const tbb::blocked_range<size_t>& rr) {
        for (size_t t = rr.begin(); t < rr.end(); ++t) {
          const float v = luma[c * grid + t];
          if (v == v) {
            sum[t] += v;
            count[t] += 1.f;
          }
        }
      });
    std::fill(score_sum.begin(), score_sum.end(), 0.f);
    std::fill(score_n.begin(), score_n.end(), 0.f);
    for (size_t c = 0; c < ncam; ++c) {
      const float* L = luma.data() + c * grid;
      if (!used_camera[c]) continue;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, grid, 8192), [&](const tbb::blocked_range<size_t>& rr) {
        for (size_t t = rr.begin(); t < rr.end(); ++t) {
          float* q = quantities.data() + t * 6;
          const float x = L[t];
          if (x == x && count[t] >= 2.f) {
            const float y = (sum[t] - x) / (count[t] - 1.f);
            q[0] = 1.f;
            q[1] = x;
            q[2] = y;
            q[3] = x * x;
            q[4] = y * y;
            q[5] = x * y;
          } else {
            q[0] = q[1] = q[2] = q[3] = q[4] = q[5] = 0.f;
          }
        }
      });
      box_sum(quantities, W, H, 6, r, &sums, &tmp);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, grid, 8192), [&](const tbb::blocked_range<size_t>& rr) {
        for (size_t t = rr.begin(); t < rr.end(); ++t) {
          if (!(L[t] == L[t]) || count[t] < 2.f) continue;
          const float* s = sums.data() + t * 6;
          const float n = s[0];
          if (n < min_count) continue;
          const float vx = s[3] - s[1] * s[1] / n, vy = s[4] - s[2] * s[2] / n;
          const float floor_var = n * 1e-6f;
          if (!(vx > floor_var && vy > floor_var)) continue;
          const float zncc = (s[5] - s[1] * s[2] / n) / std::sqrt(vx * vy);
          score_sum[t] += std::clamp(zncc, -1.f, 1.f);
          score_n[t] += 1.f;
        }
      });
    }
    for (size_t k = 0; k < ntex; ++k) {
      const uint32_t t = atlas.texels[k].texel;
      score[k] = score_n[t] > 0.f ? score_sum[t] / score_n[t] : -2.f;
    }
  };

  // Coarse: `heights` hypotheses over [-range, range]; fine: 9 offsets within one coarse step
  // around each texel's best coarse height, then a parabola through the best fine score and its
  // neighbours.
  const int J = std::max(3, options.heights | 1);
  const float coarse_step = 2.f * est.range / float(J - 1);
  std::vector<float> best(ntex, -2.f), mean(ntex, 0.f), coarse_h(ntex, 0.f), at_proxy(ntex, -2.f);
  for (int j = 0; j < J; ++j) {
    const float h = -est.range + coarse_step * float(j);
    std::fill(pass_height.begin(), pass_height.end(), h);
    run_pass();
    for (size_t k = 0; k < ntex; ++k) {
      if (score[k] > best[k]) {
        best[k] = score[k];
        coarse_h[k] = h;
      }
      mean[k] += (score[k] > -2.f ? score[k] : 0.f) / float(J);
      if (j == J / 2) at_proxy[k] = score[k];  // h = 0 exactly (J is odd)
    }
    if (progress && !progress("relief", 0.05f + 0.6f * float(j + 1) / float(J))) return Status::error("cancelled");
  }
  constexpr int kFine = 9;
  const float fine_step = coarse_step / float(kFine - 1) * 2.f;
  std::vector<float> fine_best(ntex, -2.f), best_left(ntex, -2.f), best_right(ntex, -2.f), prev(ntex, -2.f);
  std::vector<int> best_j(ntex, -1);
  for (int j = 0; j < kFine; ++j) {
    const float delta = fine_step * float(j - kFine / 2);
    for (size_t k = 0; k < ntex; ++k) pass_height[k] = std::clamp(coarse_h[k] + delta, -est.range, est.range);
    run_pass();
    for (size_t k = 0; k < ntex; ++k) {
      const float sc = score[k];
      if (best_j[k] == j - 1) best_right[k] = sc;
      if (sc > fine_best[k]) {
        fine_best[k] = sc;
        best_j[k] = j;
        best_left[k] = prev[k];
        best_right[k] = -2.f;
      }
      prev[k] = sc;
    }
    if (progress && !progress("relief", 0.65f + 0.25f * float(j + 1) / float(kFine))) return Status::error("cancelled");
  }

  // 3. Heights and confidence per texel. Contrast: the luma standard deviation of the patch of the
  //    most frontal camera at the best height is approximated by that of the proxy (h = 0).
  std::vector<float> raw(ntex, 0.f), conf(ntex, 0.f);
  {
    std::vector<float> q(grid * 3, 0.f);
    for (size_t k = 0; k < ntex; ++k) {
      const TexelSample& ts = atlas.texels[k];
      const uint16_t c = slot[k * M];
      if (c == 0xffff) continue;
      glm::vec2 px;
      float w, dist;
      glm::vec3 dir;
      if (!cams[c].candidate(ts.position, ts.normal, &px, &w, &dir, &dist)) continue;
      const float v = sample_luma(lumas[c], px);
      q[size_t(ts.texel) * 3] = 1.f;
      q[size_t(ts.texel) * 3 + 1] = v;
      q[size_t(ts.texel) * 3 + 2] = v * v;
    }
    box_sum(q, W, H, 3, r, &sums, &tmp);
    for (size_t k = 0; k < ntex; ++k) {
      if (best_j[k] < 0 || std::max(best[k], fine_best[k]) < options.min_zncc) continue;
      const float* s = sums.data() + size_t(atlas.texels[k].texel) * 3;
      if (!(s[0] > 0.f)) continue;
      const float var = std::max(0.f, s[2] / s[0] - (s[1] / s[0]) * (s[1] / s[0]));
      if (std::sqrt(var) < options.min_contrast) continue;
      float h = coarse_h[k] + fine_step * float(best_j[k] - kFine / 2);
      const float a = best_left[k], b = fine_best[k], c = best_right[k];
      if (a > -2.f && c > -2.f) {  // parabola through the best and its two neighbours
        const float den = a - 2.f * b + c;
        if (den < 0.f) h += fine_step * std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f);
      }
      // The proxy is the prior: where the photos agree with it almost as well as with the best
      // height, the texel decides for the proxy.
      if (at_proxy[k] > -2.f && std::max(b, best[k]) - at_proxy[k] < options.proxy_margin) h = 0.f;
      raw[k] = std::clamp(h, -est.range, est.range);
      conf[k] = std::clamp(std::max(b, best[k]) - mean[k], 0.f, 1.f);
      est.confident_texels += conf[k] > 0.f;
    }
  }
  if (progress && !progress("relief", 0.9f)) return Status::error("cancelled");

  // 4. Regularisation over neighbourhoods that continue across charts (seam map).
  // The neighbourhood of the seam map (without one: the texels of each chart, borders closed).
  std::vector<TexelRecord> records(ntex);
  for (size_t k = 0; k < ntex; ++k) records[k] = detail::texel_record(atlas.texels[k], 1);
  AssetView view;
  view.atlas_width = uint32_t(W);
  view.atlas_height = uint32_t(H);
  view.texels = {records.data(), records.size()};
  view.texel_charts = {texel_chart.data(), texel_chart.size()};
  view.seam_crossings = {crossings.data(), crossings.size()};
  view.seam_radius = seam_radius;
  const SeamNeighbourhood seams(view);
  const auto chart_of = [&](size_t k) { return texel_chart.empty() ? 0u : texel_chart[k]; };
  // The record seen at texel offset (dx, dy) from record k (SeamNeighbourhood::locate), or -1.
  const auto neighbour = [&](size_t k, int dx, int dy) -> int32_t {
    const uint32_t texel = atlas.texels[k].texel;
    uint32_t t;
    if (!seams.locate(chart_of(k), int(texel % uint32_t(W)) + dx, int(texel / uint32_t(W)) + dy, &t)) return -1;
    return record_at[t];
  };
  std::vector<float> med(ntex, 0.f), support(ntex, 0.f);
  const int mr = options.median_radius;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& rr) {
    std::vector<WeightedHeight> v;
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      v.clear();
      float total = 0.f;
      for (int dy = -mr; dy <= mr; ++dy)
        for (int dx = -mr; dx <= mr; ++dx) {
          const int32_t q = neighbour(k, dx, dy);
          if (q < 0 || !(conf[size_t(q)] > 0.f)) continue;
          v.push_back({raw[size_t(q)], conf[size_t(q)]});
          total += conf[size_t(q)];
        }
      support[k] = total;
      med[k] = total > 0.f ? weighted_median(v, total) : 0.f;
    }
  });
  // Decided: enough confidence around (a quarter of the window at full confidence 0.2).
  const float decided = 0.05f * float((2 * mr + 1) * (2 * mr + 1)) * 0.2f;
  std::vector<float> filled = med;
  const int fr = options.fill_radius;
  const int stride = std::max(1, fr / 6);
  std::atomic<size_t> filled_count{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& rr) {
    std::vector<WeightedHeight> v;
    size_t local = 0;
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      if (support[k] >= decided) continue;
      v.clear();
      float total = 0.f;
      for (int dy = -fr; dy <= fr; dy += stride)
        for (int dx = -fr; dx <= fr; dx += stride) {
          const int32_t q = neighbour(k, dx, dy);
          if (q < 0 || support[size_t(q)] < decided) continue;
          v.push_back({med[size_t(q)], support[size_t(q)]});
          total += support[size_t(q)];
        }
      // The neighbours decide when they surround the texel well enough; else h = 0.
      if (v.size() * 4 >= size_t((2 * fr / stride + 1) * (2 * fr / stride + 1))) {
        filled[k] = weighted_median(v, total);
        ++local;
      } else {
        filled[k] = 0.f;
      }
    }
    filled_count += local;
  });
  est.filled_texels = filled_count.load();
  // Slopes: a box filter over the chart (and across seams), so steps keep texels for their faces.
  std::vector<float>& out = est.heights;
  const int sr = options.slope_radius;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 1024), [&](const tbb::blocked_range<size_t>& rr) {
    for (size_t k = rr.begin(); k < rr.end(); ++k) {
      double s = 0;
      int n = 0;
      for (int dy = -sr; dy <= sr; ++dy)
        for (int dx = -sr; dx <= sr; ++dx) {
          const int32_t q = neighbour(k, dx, dy);
          if (q < 0) continue;
          s += filled[size_t(q)];
          ++n;
        }
      out[k] = std::clamp(n > 0 ? float(s / n) : filled[k], -est.range, est.range);
    }
  });

  // 5. Folds: the displaced texel frame (central differences within the chart) against the proxy's.
  for (int pass = 0; pass < 5; ++pass) {
    std::vector<uint8_t> folded(ntex, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 4096), [&](const tbb::blocked_range<size_t>& rr) {
      for (size_t k = rr.begin(); k < rr.end(); ++k) {
        if (out[k] == 0.f) continue;
        const int32_t xp = neighbour(k, 1, 0), xm = neighbour(k, -1, 0), yp = neighbour(k, 0, 1), ym = neighbour(k, 0, -1);
        if (xp < 0 || xm < 0 || yp < 0 || ym < 0) continue;
        auto P = [&](int32_t q) { return atlas.texels[size_t(q)].position; };
        auto D = [&](int32_t q) { return atlas.texels[size_t(q)].position + out[size_t(q)] * atlas.texels[size_t(q)].normal; };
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
    if (pass == 0) est.folded_texels = nf;
    if (nf == 0) break;
  }
  est.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (progress) progress("relief", 1.f);
  return est;
}

}  // namespace machtex
