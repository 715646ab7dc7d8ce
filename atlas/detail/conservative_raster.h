#pragma once
// Conservative rasterisation of one triangle in texel coordinates: every texel whose square
// [x, x+1] x [y, y+1] the triangle (grown by `margin` texels on every side) overlaps with positive
// area, as one span of texels per row. Shared by the packer (chart bitmaps) and the atlas (gutter
// ownership), so both agree on which texels a chart touches.

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace machtex::detail {

// Calls fn(y, x0, x1) for every touched row y with the touched texels [x0, x1) of that row.
// Rows and columns are not clamped to any image; the caller clips. A triangle with no area still
// touches the texels its points or segments fall in.
template <class Fn>
void conservative_rows(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c, double margin,
                       Fn&& fn) {
  const glm::dvec2 p[3] = {a, b, c};
  const double ymin = std::min({a.y, b.y, c.y}) - margin;
  const double ymax = std::max({a.y, b.y, c.y}) + margin;
  if (!std::isfinite(ymin) || !std::isfinite(ymax)) return;
  const int y0 = int(std::floor(ymin));
  const int y1 = std::max(y0 + 1, int(std::ceil(ymax)));  // exclusive
  for (int y = y0; y < y1; ++y) {
    // The triangle's x-range inside the slab [y - margin, y + 1 + margin]: the slab cuts the
    // triangle in a convex polygon whose corners are edge points at the slab's two borders or
    // triangle corners inside it; clipping each edge to the slab finds all of them.
    const double lo_y = y - margin, hi_y = y + 1 + margin;
    double xmin = 1e300, xmax = -1e300;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2& s = p[k];
      const glm::dvec2& e = p[(k + 1) % 3];
      const double dy = e.y - s.y;
      double t0 = 0, t1 = 1;
      if (dy == 0) {
        if (s.y < lo_y || s.y > hi_y) continue;
      } else {
        double ta = (lo_y - s.y) / dy, tb = (hi_y - s.y) / dy;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(0.0, ta);
        t1 = std::min(1.0, tb);
        if (t0 > t1) continue;
      }
      const double xa = s.x + t0 * (e.x - s.x), xb = s.x + t1 * (e.x - s.x);
      xmin = std::min({xmin, xa, xb});
      xmax = std::max({xmax, xa, xb});
    }
    if (xmin > xmax) continue;
    const int x0 = int(std::floor(xmin - margin));
    const int x1 = std::max(x0 + 1, int(std::ceil(xmax + margin)));
    fn(y, x0, x1);
  }
}

}  // namespace machtex::detail
