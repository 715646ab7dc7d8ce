// geometry/mesh.h refine_uniform: the same surface in cuts^2 triangles per triangle, watertight
// where the input is, attributes interpolated.

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "geometry/mesh.h"

namespace machtex {
namespace {

Mesh quad() {
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {2, 0, 1}, {0, 0, 1}};
  m.normals = {{0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}};
  m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.materials = {4, 7};
  return m;
}

double total_area(const Mesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) a += m.area(t);
  return a;
}

TEST(RefineUniform, KeepsTheSurfaceTheWindingAndTheAttributes) {
  const Mesh q = quad();
  for (const int cuts : {1, 2, 5, 16}) {
    const Mesh r = refine_uniform(q, cuts);
    ASSERT_TRUE(validate(r, "refined").is_ok());
    EXPECT_EQ(r.triangle_count(), 2u * size_t(cuts * cuts));
    // Shared edge and corners shared: a grid of (cuts + 1)^2 vertices.
    EXPECT_EQ(r.vertex_count(), size_t((cuts + 1) * (cuts + 1))) << cuts;
    EXPECT_NEAR(total_area(r), 2.0, 1e-5);
    for (size_t t = 0; t < r.triangle_count(); ++t) {
      const glm::vec3 n = r.face_normal(t);
      EXPECT_LT(n.y, 0.f);  // the input's winding: facing -y
      EXPECT_EQ(r.materials[t], t < r.triangle_count() / 2 ? 4u : 7u);
    }
    for (size_t v = 0; v < r.vertex_count(); ++v) {
      const glm::vec3 p = r.positions[v];
      EXPECT_NEAR(r.uvs[v].x, p.x / 2.f, 1e-6f);  // uv is linear in position on this quad
      EXPECT_NEAR(r.uvs[v].y, 1.f - p.z, 1e-6f);
      EXPECT_NEAR(r.normals[v].y, -1.f, 1e-6f);
    }
    // Watertight: every edge inside the quad borders two triangles, every edge on its border one.
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (size_t t = 0; t < r.triangle_count(); ++t)
      for (int e = 0; e < 3; ++e) {
        uint32_t a = r.indices[3 * t + e], b = r.indices[3 * t + (e + 1) % 3];
        ++edges[{std::min(a, b), std::max(a, b)}];
      }
    size_t border = 0;
    for (const auto& [edge, count] : edges) {
      ASSERT_LE(count, 2);
      if (count == 1) ++border;
    }
    EXPECT_EQ(border, size_t(4 * cuts));
  }
}

}  // namespace
}  // namespace machtex
