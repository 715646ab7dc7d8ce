// The Embree ray scene: hit distances, barycentrics and triangle ids on a known plane,
// occlusion, and the 16-wide packet forms agree with single rays.

#include <gtest/gtest.h>

#include "geometry/ray_scene.h"

namespace machtex {
namespace {

// The square x, z in [-1, 1] in the plane y = 0, two triangles.
Mesh plane() {
  Mesh m;
  m.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

TEST(RayScene, RejectsEmptyAndInvalidMeshes) {
  EXPECT_FALSE(RayScene::build(Mesh{}).is_ok());
  Mesh bad = plane();
  bad.indices[4] = 99;
  auto r = RayScene::build(bad);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.message().find("out of range"), std::string::npos) << r.message();
}

TEST(RayScene, HitDistanceOnAPlane) {
  auto rs = RayScene::build(plane());
  ASSERT_TRUE(rs.is_ok()) << rs.message();
  EXPECT_EQ(rs->triangle_count(), 2u);
  for (float x = -0.9f; x < 1.f; x += 0.3f)
    for (float d = 0.5f; d < 20.f; d *= 2.f) {
      const glm::vec3 target(x, 0, 0.3f);
      const glm::vec3 origin = target + glm::vec3(0.2f, -d, 0.1f);
      const glm::vec3 dir = glm::normalize(target - origin);
      const RayHit h = rs->intersect(origin, dir);
      ASSERT_TRUE(h.hit);
      EXPECT_NEAR(h.t, glm::length(target - origin), 1e-4f * (1.f + d));
      const glm::vec3 p = origin + h.t * dir;
      EXPECT_NEAR(p.y, 0.f, 1e-4f);
      // The barycentrics locate the hit on its triangle.
      const Mesh m = plane();
      const glm::vec3 q = (1.f - h.u - h.v) * m.vertex(h.triangle, 0) + h.u * m.vertex(h.triangle, 1) +
                          h.v * m.vertex(h.triangle, 2);
      EXPECT_NEAR(glm::length(q - p), 0.f, 1e-4f);
      EXPECT_NEAR(std::abs(glm::normalize(h.geometric_normal).y), 1.f, 1e-5f);
    }
  EXPECT_FALSE(rs->intersect({0, -1, 0}, {0, -1, 0}).hit) << "pointing away";
  EXPECT_FALSE(rs->intersect({3, -1, 0}, {0, 1, 0}).hit) << "beside the square";
  EXPECT_FALSE(rs->intersect({0, -5, 0}, {0, 1, 0}, 0.f, 4.f).hit) << "t_far before the plane";
  EXPECT_FALSE(rs->intersect({0, -5, 0}, {0, 1, 0}, 6.f).hit) << "t_near after the plane";
}

TEST(RayScene, Occlusion) {
  auto rs = RayScene::build(plane());
  ASSERT_TRUE(rs.is_ok());
  EXPECT_TRUE(rs->occluded({0, -1, 0}, {0, 1, 0}, 0.f, 2.f));
  EXPECT_FALSE(rs->occluded({0, -1, 0}, {0, 1, 0}, 0.f, 0.9f)) << "segment ends before the plane";
  EXPECT_FALSE(rs->occluded({0, -1, 0}, {0, -1, 0}, 0.f, 100.f));
  EXPECT_FALSE(rs->occluded({1.5f, -1, 0}, {0, 1, 0}, 0.f, 100.f));
  EXPECT_TRUE(rs->occluded({0, 1, 0}, {0, -1, 0}, 0.f, 100.f)) << "from behind: no culling";
}

TEST(RayScene, PacketsAgreeWithSingleRays) {
  auto rs = RayScene::build(plane());
  ASSERT_TRUE(rs.is_ok());
  int valid[16];
  glm::vec3 origin[16], dir[16];
  float t_far[16];
  for (int i = 0; i < 16; ++i) {
    valid[i] = i % 5 != 3;
    origin[i] = {-1.6f + 0.2f * float(i), -2.f, 0.1f * float(i % 4)};
    dir[i] = glm::normalize(glm::vec3(0.05f * float(i % 3), 1.f, 0.f));
    t_far[i] = i % 2 ? 100.f : 1.f;
  }
  RayHit hits[16];
  rs->intersect16(valid, origin, dir, hits);
  bool blocked[16];
  rs->occluded16(valid, origin, dir, 0.f, t_far, blocked);
  int hit_count = 0;
  for (int i = 0; i < 16; ++i) {
    if (!valid[i]) {
      EXPECT_FALSE(hits[i].hit);
      EXPECT_TRUE(blocked[i]) << "skipped rays report occluded";
      continue;
    }
    const RayHit single = rs->intersect(origin[i], dir[i]);
    EXPECT_EQ(hits[i].hit, single.hit) << i;
    if (single.hit) {
      ++hit_count;
      EXPECT_NEAR(hits[i].t, single.t, 1e-5f);
      EXPECT_EQ(hits[i].triangle, single.triangle);
    }
    EXPECT_EQ(blocked[i], rs->occluded(origin[i], dir[i], 0.f, t_far[i])) << i;
  }
  EXPECT_GT(hit_count, 4);
  EXPECT_LT(hit_count, 13);
}

TEST(RayScene, MoveKeepsTheScene) {
  auto rs = RayScene::build(plane());
  ASSERT_TRUE(rs.is_ok());
  RayScene moved = std::move(rs.value());
  EXPECT_TRUE(moved.intersect({0, -1, 0}, {0, 1, 0}).hit);
}

}  // namespace
}  // namespace machtex
