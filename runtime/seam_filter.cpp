#include "runtime/seam_filter.h"

#include <algorithm>
#include <cmath>

#include "runtime/check.h"
#include "runtime/parallel.h"

namespace machtex {

SeamNeighbourhood::SeamNeighbourhood(const AssetView& asset)
    : asset_(asset), width_(int(asset.atlas_width)), height_(int(asset.atlas_height)) {
  chart_at_.assign(size_t(width_) * height_, kNoChart);
  has_seams_ = !asset.texel_charts.empty();
  uint32_t charts = 0;
  for (size_t k = 0; k < asset.texels.size; ++k) {
    const uint32_t c = has_seams_ ? asset.texel_charts[k] : 0u;
    chart_at_[asset.texels[k].texel] = c;
    charts = std::max(charts, c + 1);
  }
  chart_crossings_.assign(size_t(charts) + 1, 0);
  for (const SeamCrossing& g : asset.seam_crossings) ++chart_crossings_[size_t(g.chart) + 1];
  for (size_t c = 0; c < charts; ++c) chart_crossings_[c + 1] += chart_crossings_[c];
}

const SeamCrossing* SeamNeighbourhood::find_crossing(uint32_t chart, int x, int y) const {
  if (size_t(chart) + 1 >= chart_crossings_.size()) return nullptr;
  const SeamCrossing* b = asset_.seam_crossings.data + chart_crossings_[chart];
  const SeamCrossing* e = asset_.seam_crossings.data + chart_crossings_[size_t(chart) + 1];
  SeamCrossing key{};
  key.chart = chart;
  key.x = x;
  key.y = y;
  const SeamCrossing* it = std::lower_bound(b, e, key, seam_crossing_less);
  return it != e && it->x == x && it->y == y ? it : nullptr;
}

bool SeamNeighbourhood::interpolate(const float* image, const uint8_t* valid, int channels, uint32_t chart,
                                    float tx, float ty, bool follow_crossings, float* out) const {
  // Bilinear over the four texels around (tx, ty), as seen from `chart`.
  const float fx = tx - 0.5f, fy = ty - 0.5f;
  const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  const float ax = fx - float(x0), ay = fy - float(y0);
  float acc[8] = {0};
  float total = 0;
  float tap[8];
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const float w = (i ? ax : 1 - ax) * (j ? ay : 1 - ay);
      if (w <= 0) continue;
      const int x = x0 + i, y = y0 + j;
      const bool inside = x >= 0 && y >= 0 && x < width_ && y < height_;
      const size_t t = inside ? size_t(y) * width_ + x : 0;
      bool got = false;
      if (inside && chart_at_[t] == chart) {
        if (!valid || valid[t]) {
          for (int c = 0; c < channels; ++c) tap[c] = image[t * channels + c];
          got = true;
        }
      } else if (follow_crossings) {
        if (const SeamCrossing* g = find_crossing(chart, x, y))
          got = interpolate(image, valid, channels, g->target_chart, g->target[0], g->target[1], false, tap);
      }
      if (!got) continue;
      for (int c = 0; c < channels; ++c) acc[c] += w * tap[c];
      total += w;
    }
  if (!(total > 0)) return false;
  for (int c = 0; c < channels; ++c) out[c] = acc[c] / total;
  return true;
}

bool SeamNeighbourhood::fetch(const float* image, const uint8_t* valid, int channels, uint32_t chart, int x,
                              int y, float* out) const {
  if (x >= 0 && y >= 0 && x < width_ && y < height_) {
    const size_t t = size_t(y) * width_ + x;
    if (chart_at_[t] == chart) {
      if (valid && !valid[t]) return false;
      for (int c = 0; c < channels; ++c) out[c] = image[t * channels + c];
      return true;
    }
  }
  const SeamCrossing* g = find_crossing(chart, x, y);
  if (!g) return false;
  return interpolate(image, valid, channels, g->target_chart, g->target[0], g->target[1], true, out);
}

bool SeamNeighbourhood::locate_beyond(uint32_t chart, int x, int y, uint32_t* texel) const {
  const SeamCrossing* g = find_crossing(chart, x, y);
  if (!g) return false;
  // The target chart's texel of largest bilinear weight around the crossing's target point.
  const float fx = g->target[0] - 0.5f, fy = g->target[1] - 0.5f;
  const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  const float ax = fx - float(x0), ay = fy - float(y0);
  float best = -1.f;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int tx = x0 + i, ty = y0 + j;
      if (tx < 0 || ty < 0 || tx >= width_ || ty >= height_) continue;
      const size_t t = size_t(ty) * width_ + tx;
      if (chart_at_[t] != g->target_chart) continue;
      const float w = (i ? ax : 1 - ax) * (j ? ay : 1 - ay);
      if (w > best) {
        best = w;
        *texel = uint32_t(t);
      }
    }
  return best >= 0.f;
}

void seam_gaussian_blur(const SeamNeighbourhood& nb, const float* image, const uint8_t* valid, int channels,
                        float sigma, float* out) {
  MACHTEX_CHECK(channels >= 1 && channels <= 8);
  MACHTEX_CHECK(sigma > 0.f);
  const int w = nb.width(), h = nb.height();
  const int r = std::max(1, int(std::ceil(3.f * sigma)));
  std::vector<float> kernel(size_t(2 * r + 1) * (2 * r + 1));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      kernel[size_t(dy + r) * (2 * r + 1) + (dx + r)] =
          (dx * dx + dy * dy <= r * r) ? std::exp(-0.5f * float(dx * dx + dy * dy) / (sigma * sigma)) : 0.f;
  parallel_for(size_t(h), 8, [&](size_t yb, size_t ye) {
    float v[8], acc[8];
    for (int y = int(yb); y < int(ye); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t t = size_t(y) * w + x;
        const uint32_t chart = nb.chart_at(x, y);
        if (chart == SeamNeighbourhood::kNoChart || (valid && !valid[t])) {
          for (int c = 0; c < channels; ++c) out[t * channels + c] = image[t * channels + c];
          continue;
        }
        std::fill(acc, acc + channels, 0.f);
        float total = 0;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const float k = kernel[size_t(dy + r) * (2 * r + 1) + (dx + r)];
            if (k == 0.f || !nb.fetch(image, valid, channels, chart, x + dx, y + dy, v)) continue;
            for (int c = 0; c < channels; ++c) acc[c] += k * v[c];
            total += k;
          }
        for (int c = 0; c < channels; ++c) out[t * channels + c] = total > 0 ? acc[c] / total : image[t * channels + c];
      }
  });
}

const char* to_string(MissingTaps missing) {
  return missing == MissingTaps::renormalise ? "renormalise" : "centre";
}

void seam_filter(const SeamNeighbourhood& nb, const float* image, const uint8_t* valid, int channels,
                 const float* kernel, int r, MissingTaps missing, float* out) {
  MACHTEX_CHECK(channels >= 1 && channels <= 16);
  MACHTEX_CHECK(r >= 0 && r <= 64);
  MACHTEX_CHECK(image != out);
  const int w = nb.width(), h = nb.height(), side = 2 * r + 1;
  double kernel_sum = 0;
  for (int i = 0; i < side * side; ++i) kernel_sum += kernel[i];
  parallel_for(size_t(h), 8, [&](size_t yb, size_t ye) {
    float v[16], acc[16];
    for (int y = int(yb); y < int(ye); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t t = size_t(y) * w + x;
        const float* own = image + t * channels;
        float* dst = out + t * channels;
        const uint32_t chart = nb.chart_at(x, y);
        if (chart == SeamNeighbourhood::kNoChart || (valid && !valid[t])) {
          std::copy(own, own + channels, dst);
          continue;
        }
        std::fill(acc, acc + channels, 0.f);
        float found = 0.f;
        bool any = false, lost = false;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const float k = kernel[size_t(dy + r) * side + (dx + r)];
            if (k == 0.f) continue;
            const float* tap = v;
            if (!nb.fetch(image, valid, channels, chart, x + dx, y + dy, v)) {
              lost = true;
              if (missing == MissingTaps::renormalise) continue;
              tap = own;
            }
            for (int c = 0; c < channels; ++c) acc[c] += k * tap[c];
            found += k;
            any = true;
          }
        if (missing == MissingTaps::renormalise && lost) {
          if (!any || found == 0.f) {
            std::copy(own, own + channels, dst);
            continue;
          }
          const float scale = float(kernel_sum) / found;
          for (int c = 0; c < channels; ++c) dst[c] = acc[c] * scale;
        } else {
          std::copy(acc, acc + channels, dst);
        }
      }
  });
}

}  // namespace machtex
