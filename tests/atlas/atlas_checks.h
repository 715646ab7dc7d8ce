#pragma once
// Independent checks of packed atlases for the atlas tests: which texels a triangle touches is
// decided here by a separating-axis test of the triangle against every texel square (not by the
// packer's row-span rasteriser), and gutters are measured by brute force.

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace machtex::test {

// True when the triangle and the open texel square [x, x+1] x [y, y+1] overlap with positive area
// (2D separating axis theorem: the square's two axes and the triangle's three edge normals).
inline bool triangle_overlaps_texel(const glm::dvec2 t[3], int x, int y) {
  const glm::dvec2 box[4] = {{x, y}, {x + 1, y}, {x + 1, y + 1}, {x, y + 1}};
  auto separated = [&](const glm::dvec2& axis) {
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    for (int k = 0; k < 3; ++k) {
      const double d = glm::dot(t[k], axis);
      a0 = std::min(a0, d);
      a1 = std::max(a1, d);
    }
    for (const glm::dvec2& p : box) {
      const double d = glm::dot(p, axis);
      b0 = std::min(b0, d);
      b1 = std::max(b1, d);
    }
    return a1 <= b0 || b1 <= a0;
  };
  if (separated({1, 0}) || separated({0, 1})) return false;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 e = t[(k + 1) % 3] - t[k];
    if (e == glm::dvec2(0)) continue;
    if (separated({-e.y, e.x})) return false;
  }
  return true;
}

struct GutterCheck {
  size_t shared_texels = 0;   // texels touched by two charts
  size_t close_pairs = 0;     // texels of different charts within `padding` (Chebyshev)
  size_t outside_texels = 0;  // touched texels outside the grid
};

// `triangles`: 3 texel-space corners per triangle; `chart`: chart id per triangle. Texels of
// different charts must be more than `padding` apart in Chebyshev distance (padding free texels
// between them).
inline GutterCheck check_gutters(const std::vector<glm::dvec2>& triangles, const std::vector<uint32_t>& chart,
                                 int width, int height, int padding) {
  GutterCheck r;
  std::vector<int64_t> owner(size_t(width) * height, -1);
  for (size_t i = 0; i < chart.size(); ++i) {
    const glm::dvec2* t = &triangles[3 * i];
    const int x0 = int(std::floor(std::min({t[0].x, t[1].x, t[2].x}))) - 1;
    const int x1 = int(std::ceil(std::max({t[0].x, t[1].x, t[2].x}))) + 1;
    const int y0 = int(std::floor(std::min({t[0].y, t[1].y, t[2].y}))) - 1;
    const int y1 = int(std::ceil(std::max({t[0].y, t[1].y, t[2].y}))) + 1;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        if (!triangle_overlaps_texel(t, x, y)) continue;
        if (x < 0 || y < 0 || x >= width || y >= height) {
          ++r.outside_texels;
          continue;
        }
        int64_t& o = owner[size_t(y) * width + x];
        if (o >= 0 && o != int64_t(chart[i])) ++r.shared_texels;
        else o = int64_t(chart[i]);
      }
  }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int64_t o = owner[size_t(y) * width + x];
      if (o < 0) continue;
      bool close = false;
      for (int dy = -padding; dy <= padding && !close; ++dy)
        for (int dx = -padding; dx <= padding && !close; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= width || v >= height) continue;
          const int64_t p = owner[size_t(v) * width + u];
          close = p >= 0 && p != o;
        }
      r.close_pairs += close;
    }
  return r;
}

}  // namespace machtex::test
