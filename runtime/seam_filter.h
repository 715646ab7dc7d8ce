#pragma once
// Texel neighbourhoods that continue across chart seams (the seam map, runtime/asset.h
// SeamCrossing; built by atlas/seam_map.h). A filter at a texel of chart A reads a neighbour texel q:
// when q belongs to A it is read directly; otherwise the seam map says where the surface beyond
// A's border continues (a point in another chart B) and the value is interpolated there from B's
// texels, continuing through B's own crossings for taps that leave B. Without a crossing (an open
// boundary, or where several charts meet at a vertex) the neighbour is missing and the filter
// renormalises over the rest.

#include <cstdint>
#include <vector>

#include "runtime/asset.h"

namespace machtex {

class SeamNeighbourhood {
 public:
  static constexpr uint32_t kNoChart = 0xffffffffu;

  // The asset must outlive this object. Without a seam map every texel is its own chart's and
  // no neighbour crosses a border (the filters then stop at chart borders).
  explicit SeamNeighbourhood(const AssetView& asset);

  bool has_seam_map() const { return has_seams_; }
  int width() const { return width_; }
  int height() const { return height_; }
  uint32_t chart_at(int x, int y) const { return chart_at_[size_t(y) * width_ + x]; }
  // The chart of every atlas texel, row-major (what chart_at reads; for kernels that gather it).
  const uint32_t* chart_map() const { return chart_at_.data(); }

  // Value of `image` (width * height * channels floats; only texels marked in `valid` are read)
  // at texel (x, y) as seen from chart `chart` (x, y may lie beyond the atlas's edge, where only
  // crossings are). False when there is nothing to read there.
  bool fetch(const float* image, const uint8_t* valid, int channels, uint32_t chart, int x, int y,
             float* out) const;
  // The texel (index y * width + x) that shows the surface at texel (x, y) as seen from chart
  // `chart`: (x, y) itself when it is the chart's, otherwise the texel of the chart beyond the
  // border nearest to where the seam map says the surface continues. For values that cannot be
  // interpolated (camera labels). False when there is none.
  // Inline for the common case, (x, y) in the chart itself.
  bool locate(uint32_t chart, int x, int y, uint32_t* texel) const {
    if (x >= 0 && y >= 0 && x < width_ && y < height_ && chart_at_[size_t(y) * width_ + x] == chart) {
      *texel = uint32_t(size_t(y) * width_ + x);
      return true;
    }
    return locate_beyond(chart, x, y, texel);
  }

 private:
  bool locate_beyond(uint32_t chart, int x, int y, uint32_t* texel) const;
  const SeamCrossing* find_crossing(uint32_t chart, int x, int y) const;
  bool interpolate(const float* image, const uint8_t* valid, int channels, uint32_t chart,
                   float tx, float ty, bool follow_crossings, float* out) const;

  const AssetView& asset_;
  int width_ = 0, height_ = 0;
  bool has_seams_ = false;
  std::vector<uint32_t> chart_at_;       // per atlas texel, kNoChart off the proxy
  std::vector<uint64_t> chart_crossings_;   // per chart: first crossing index (CSR over seam_crossings)
};

// Gaussian blur of a texel image (width * height * channels, 1..8 channels, `valid` per texel,
// sigma > 0 texels) over the surface: each valid texel averages its neighbourhood within
// 3 sigma through `neighbourhood`, weights renormalised over the neighbours that exist. Invalid
// texels are copied through.
void seam_gaussian_blur(const SeamNeighbourhood& neighbourhood, const float* image, const uint8_t* valid,
                        int channels, float sigma, float* out);

// What a filter does with the taps that have nothing to read (no crossing, an invalid texel).
enum class MissingTaps {
  renormalise,  // where some are missing, scale the taps that exist by sum(kernel) / sum(their
                // weights): for smoothing kernels (positive sum); a texel with no tap keeps its value
  centre,       // read the texel's own value there: for kernels summing to zero (derivatives)
};
const char* to_string(MissingTaps missing);  // "renormalise", "centre"

// Any (2 radius + 1)^2 kernel (row-major, dy outer, the centre at [radius][radius]; radius
// 0..64) over a texel image (width * height * channels, 1..16 channels), through `neighbourhood`:
// out(t) = sum over (dx, dy) of kernel[dy][dx] * image(t + (dx, dy)), the taps continuing across
// chart borders through the seam map as seam_gaussian_blur's do. Texels off the proxy or not in
// `valid` are copied through. Multi-threaded; `out` must not alias `image`.
void seam_filter(const SeamNeighbourhood& neighbourhood, const float* image, const uint8_t* valid, int channels,
                 const float* kernel, int radius, MissingTaps missing, float* out);

}  // namespace machtex
