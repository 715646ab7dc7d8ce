#include "atlas/texel_size.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>


namespace machtex {

namespace {
// Van der Corput radical inverse in base b: a deterministic low-discrepancy sequence.
double radical_inverse(uint64_t i, uint64_t base) {
  double inv = 1.0 / double(base), f = inv, r = 0;
  while (i) {
    r += double(i % base) * f;
    i /= base;
    f *= inv;
  }
  return r;
}
}  // namespace

Result<float> derive_texel_size(const Mesh& proxy, const RayScene& scene,
                                const std::vector<Camera>& cameras, const TexelSizeOptions& options) {
  const size_t tris = proxy.triangle_count();
  if (tris == 0) return Status::error("texel size: the proxy has no triangles");
  std::vector<double> cumulative(tris);
  double total = 0;
  for (size_t t = 0; t < tris; ++t) cumulative[t] = total += proxy.area(t);
  if (!(total > 0)) return Status::error("texel size: the proxy has no area");
  const double offset = options.ray_offset > 0 ? options.ray_offset : default_ray_offset(proxy);
  const size_t n = std::max<size_t>(1, options.sample_count);
  std::vector<float> finest(n, -1.f);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    // Halton point (bases 2, 3) mapped to a triangle by area and to barycentrics.
    const double a = (double(i) + 0.5) / double(n) * total;
    const size_t t = size_t(std::lower_bound(cumulative.begin(), cumulative.end(), a) - cumulative.begin());
    double r1 = radical_inverse(i + 1, 2), r2 = radical_inverse(i + 1, 3);
    if (r1 + r2 > 1) { r1 = 1 - r1; r2 = 1 - r2; }
    const glm::dvec3 p0(proxy.vertex(std::min(t, tris - 1), 0)), p1(proxy.vertex(std::min(t, tris - 1), 1)),
        p2(proxy.vertex(std::min(t, tris - 1), 2));
    const glm::dvec3 x = p0 + r1 * (p1 - p0) + r2 * (p2 - p0);
    const glm::dvec3 n3 = glm::normalize(glm::dvec3(proxy.face_normal(std::min(t, tris - 1))));
    float best = -1.f;
    for (const Camera& c : cameras) {
      const glm::dvec3 to_cam = c.center() - x;
      const double dist = glm::length(to_cam);
      const double cos_theta = glm::dot(n3, to_cam) / dist;
      if (!(cos_theta > 1e-3)) continue;
      glm::dvec2 pixel;
      double depth;
      if (!c.project(x, &pixel, &depth)) continue;
      if (pixel.x < 0 || pixel.y < 0 || pixel.x > c.width || pixel.y > c.height) continue;
      if (scene.occluded(glm::vec3(x), glm::vec3(to_cam / dist), float(offset), float(dist - offset))) continue;
      const double f = std::sqrt(c.fx * c.fy);
      const float footprint = float(depth / f / std::sqrt(cos_theta));
      if (best < 0 || footprint < best) best = footprint;
    }
    finest[i] = best;
  });
  std::vector<float> seen;
  for (float f : finest)
    if (f > 0) seen.push_back(f);
  if (seen.empty()) return Status::error("texel size: no camera sees the proxy");
  std::nth_element(seen.begin(), seen.begin() + seen.size() / 2, seen.end());
  return seen[seen.size() / 2];
}

}  // namespace machtex
