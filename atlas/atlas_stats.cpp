#include "atlas/atlas_stats.h"

#include <cmath>
#include <cstdio>
#include <vector>

namespace machtex {

AtlasStats atlas_stats(const Atlas& atlas) {
  AtlasStats s;
  s.charts = atlas.chart_count;
  s.pages = atlas.pages;
  s.width = atlas.width;
  s.page_height = atlas.page_height;
  s.valid_texels = atlas.texels.size();
  s.gutter_texels = atlas.gutter.size();
  const double grid = double(atlas.width) * double(atlas.height);
  s.utilization = grid > 0 ? double(atlas.texels.size()) / grid : 0.0;

  const Mesh& mesh = atlas.mesh;
  const size_t n = mesh.triangle_count();
  if (!mesh.has_uvs() || n == 0) return s;
  std::vector<double> uv_area(n, 0.0);  // signed, texels^2
  double weight = 0, distortion = 0, log_sum = 0, log_sq = 0;
  for (size_t t = 0; t < n; ++t) {
    const glm::dvec3 p0(mesh.vertex(t, 0)), p1(mesh.vertex(t, 1)), p2(mesh.vertex(t, 2));
    auto texel = [&](int k) {
      const glm::vec2& uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
      return glm::dvec2(double(uv.x) * atlas.width, double(uv.y) * atlas.height);
    };
    const glm::dvec2 q0 = texel(0), q1 = texel(1), q2 = texel(2);
    const glm::dvec2 d1 = q1 - q0, d2 = q2 - q0;
    uv_area[t] = 0.5 * (d1.x * d2.y - d1.y * d2.x);
    // The surface triangle in its own orthonormal frame (e1 along the first edge).
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const double l1 = glm::length(e1);
    const glm::dvec3 nrm = glm::cross(e1, e2);
    const double area = 0.5 * glm::length(nrm);
    if (!(area > 0) || !(l1 > 0) || uv_area[t] == 0) continue;
    const glm::dvec3 x = e1 / l1, y = glm::normalize(glm::cross(nrm, e1));
    const glm::dvec2 a1(l1, 0), a2(glm::dot(e2, x), glm::dot(e2, y));
    // J maps surface coordinates to texel coordinates: J [a1 a2] = [d1 d2].
    const glm::dmat2 A(a1, a2), D(d1, d2);
    const glm::dmat2 J = D * glm::inverse(A);
    // Singular values of a 2x2 matrix from its Frobenius norm and determinant.
    const double f = J[0][0] * J[0][0] + J[0][1] * J[0][1] + J[1][0] * J[1][0] + J[1][1] * J[1][1];
    const double det = std::abs(glm::determinant(J));
    const double disc = std::sqrt(std::max(0.0, f * f - 4 * det * det));
    const double s1 = std::sqrt(0.5 * (f + disc)), s2 = std::sqrt(std::max(0.0, 0.5 * (f - disc)));
    if (!(s2 > 0)) continue;
    const double log_density = 0.5 * std::log(det);
    weight += area;
    distortion += area * s1 / s2;
    log_sum += area * log_density;
    log_sq += area * log_density * log_density;
  }
  if (weight > 0) {
    s.conformal_distortion = distortion / weight;
    const double mean = log_sum / weight;
    s.density_spread = std::sqrt(std::max(0.0, log_sq / weight - mean * mean));
    s.mean_density = std::exp(mean);
  }
  // Orientation per chart: the area-weighted majority sign.
  const bool charts = atlas.triangle_chart.size() == n;
  const size_t chart_count = charts ? atlas.chart_count : 1;
  std::vector<double> balance(chart_count, 0.0);
  for (size_t t = 0; t < n; ++t) balance[charts ? atlas.triangle_chart[t] : 0] += uv_area[t];
  for (size_t t = 0; t < n; ++t) {
    if (!(mesh.area(t) > 0)) continue;
    const double b = balance[charts ? atlas.triangle_chart[t] : 0];
    if (uv_area[t] == 0 || (b >= 0) != (uv_area[t] > 0)) ++s.flipped_triangles;
  }
  s.overlapping_texels = overlapping_texels(mesh, atlas.width, atlas.height);
  return s;
}

std::string to_string(const AtlasStats& s) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%zu charts, %d page%s of %dx%d texels, utilisation %.1f%%, conformal distortion %.4f, "
                "density spread %.4f, %zu overlapping texels, %zu flipped triangles, %.3f s",
                s.charts, s.pages, s.pages == 1 ? "" : "s", s.width, s.page_height, 100.0 * s.utilization,
                s.conformal_distortion, s.density_spread, s.overlapping_texels, s.flipped_triangles, s.seconds);
  return buf;
}

}  // namespace machtex
