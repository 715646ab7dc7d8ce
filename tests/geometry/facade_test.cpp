// The built-in scenes: their relief is what facade.h says it is, the proxy covers the façade with
// valid uvs, the flat scene is flat, and the albedo behaves (finite, in [0, 1], smooth plaster,
// resolvable brick mortar); the variants of the façade differ from it only in what they
// name (camera layout, a specular lobe, a per-photo sun).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <string>

#include "geometry/facade.h"
#include "geometry/ray_scene.h"

namespace machtex {
namespace {

// Bounds of the triangles of one material.
Bounds3 material_bounds(const Mesh& mesh, uint32_t material) {
  Bounds3 b;
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    if (mesh.materials[t] == material)
      for (int k = 0; k < 3; ++k) b.add(mesh.vertex(t, k));
  return b;
}

const SceneKind kAllKinds[] = {SceneKind::facade,        SceneKind::facade_brick,    SceneKind::flat,
                               SceneKind::facade_levels, SceneKind::facade_specular, SceneKind::facade_light};
const SceneKind kFacadeVariants[] = {SceneKind::facade_levels, SceneKind::facade_specular, SceneKind::facade_light};

TEST(SceneKind, NamesRoundTrip) {
  for (SceneKind k : kAllKinds) {
    SceneKind parsed = SceneKind::flat == k ? SceneKind::facade : SceneKind::flat;
    ASSERT_TRUE(parse_scene_kind(to_string(k), &parsed)) << to_string(k);
    EXPECT_EQ(parsed, k);
  }
  EXPECT_STREQ(to_string(SceneKind::facade_brick), "facade-brick");
  EXPECT_STREQ(to_string(SceneKind::facade_levels), "facade-levels");
  EXPECT_STREQ(to_string(SceneKind::facade_specular), "facade-specular");
  EXPECT_STREQ(to_string(SceneKind::facade_light), "facade-light");
  // The list for help texts and errors names every kind, in order, and nothing else.
  std::string names;
  for (SceneKind k : kAllKinds) names += (names.empty() ? "" : "|") + std::string(to_string(k));
  EXPECT_EQ(names, scene_kind_names());
  SceneKind untouched = SceneKind::flat;
  for (const char* bad : {"", "Facade", "brick", "facade_brick", "flat ", "facade_levels", "facade-level",
                          "facade-specular ", "facade-lights"})
    EXPECT_FALSE(parse_scene_kind(bad, &untouched)) << bad;
  EXPECT_EQ(untouched, SceneKind::flat);
}

TEST(Scene, MeshesAreValidWithAMaterialPerTriangle) {
  for (SceneKind k : kAllKinds) {
    const ProceduralScene s = build_scene(k);
    SCOPED_TRACE(s.name);
    EXPECT_EQ(s.name, to_string(k));
    EXPECT_TRUE(validate(s.geometry, "geometry").is_ok());
    ASSERT_EQ(s.geometry.materials.size(), s.geometry.triangle_count());
    EXPECT_TRUE(s.geometry.has_normals());
    for (uint32_t m : s.geometry.materials) EXPECT_LT(m, kMaterialCount);
    for (size_t t = 0; t < s.geometry.triangle_count(); ++t) {
      EXPECT_GT(s.geometry.area(t), 1e-6f) << "triangle " << t;
      // Stored normals agree with the winding (counter-clockwise seen from the front).
      const glm::vec3 n = glm::normalize(s.geometry.face_normal(t));
      EXPECT_GT(glm::dot(n, s.geometry.normals[s.geometry.indices[3 * t]]), 0.99f) << "triangle " << t;
    }
  }
}

TEST(Scene, BuildIsDeterministic) {
  const ProceduralScene a = build_scene(SceneKind::facade), b = build_scene(SceneKind::facade);
  EXPECT_EQ(a.geometry.positions, b.geometry.positions);
  EXPECT_EQ(a.geometry.indices, b.geometry.indices);
  EXPECT_EQ(a.geometry.materials, b.geometry.materials);
}

TEST(Scene, FacadeRectangleAndRelief) {
  const ProceduralScene s = build_scene(SceneKind::facade);
  const FacadeDimensions& d = s.dimensions;
  EXPECT_NEAR(d.max_x - d.min_x, 12.f, 1e-6f);
  EXPECT_NEAR(d.max_z - d.min_z, 8.f, 1e-6f);

  // The wall itself lies in y = 0 and spans the rectangle.
  const Bounds3 wall = material_bounds(s.geometry, kMaterialWall);
  EXPECT_FLOAT_EQ(wall.min.y, 0.f);
  EXPECT_FLOAT_EQ(wall.max.y, 0.f);
  EXPECT_FLOAT_EQ(wall.min.x, -6.f);
  EXPECT_FLOAT_EQ(wall.max.x, 6.f);
  EXPECT_FLOAT_EQ(wall.min.z, 0.f);
  EXPECT_FLOAT_EQ(wall.max.z, 8.f);

  // Recesses: glass and the door leaf about 0.25 m into the wall, reveals from 0 to that depth,
  // frames and glazing bars inside the recess (behind the wall plane).
  const Bounds3 glass = material_bounds(s.geometry, kMaterialGlass);
  EXPECT_NEAR(glass.min.y, 0.25f, 0.03f);
  EXPECT_NEAR(glass.max.y, 0.25f, 0.03f);
  EXPECT_NEAR(material_bounds(s.geometry, kMaterialDoor).min.y, 0.25f, 0.03f);
  const Bounds3 reveal = material_bounds(s.geometry, kMaterialReveal);
  EXPECT_FLOAT_EQ(reveal.min.y, 0.f);
  EXPECT_NEAR(reveal.max.y, 0.25f, 0.03f);
  const Bounds3 frame = material_bounds(s.geometry, kMaterialFrame);
  EXPECT_GT(frame.min.y, 0.1f) << "frames sit inside the recesses";
  EXPECT_LE(frame.max.y, glass.max.y + 1e-5f);

  // Proud elements: pilasters and cornice about 0.2 m, the balcony about 0.8 m.
  const Bounds3 trim = material_bounds(s.geometry, kMaterialTrim);
  EXPECT_LE(trim.max.y, 0.f);
  EXPECT_NEAR(d.pilaster_depth, 0.2f, 0.05f);
  EXPECT_NEAR(d.cornice_depth, 0.2f, 0.05f);
  const Bounds3 railing = material_bounds(s.geometry, kMaterialRailing);
  EXPECT_NEAR(railing.min.y, -0.8f, 0.05f);
  EXPECT_NEAR(trim.min.y, -0.8f, 0.05f) << "the balcony slab";
  EXPECT_GT(railing.min.z, 3.f);
  EXPECT_GT(railing.max.z - railing.min.z, 0.8f) << "railing at least 0.8 m tall";

  // Some trim triangle reaches the pilaster depth in the lower storey (a pilaster, not the
  // balcony) and some reaches the cornice depth near the top.
  bool pilaster = false, cornice = false;
  for (size_t t = 0; t < s.geometry.triangle_count(); ++t) {
    if (s.geometry.materials[t] != kMaterialTrim) continue;
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 p = s.geometry.vertex(t, k);
      if (p.z < 3.f && std::abs(p.y + d.pilaster_depth) < 1e-4f) pilaster = true;
      if (p.z > 7.f && std::abs(p.y + d.cornice_depth) < 1e-4f) cornice = true;
    }
  }
  EXPECT_TRUE(pilaster);
  EXPECT_TRUE(cornice);

  // The occluder stands free in front of the wall, taller than a person, inside the façade's span.
  Bounds3 lamp = material_bounds(s.geometry, kMaterialLampPost);
  lamp.add(material_bounds(s.geometry, kMaterialLampGlass).min);
  EXPECT_LT(lamp.max.y, -1.f);
  EXPECT_GT(lamp.max.z, 3.5f);
  EXPECT_GT(lamp.min.x, -6.f);
  EXPECT_LT(lamp.max.x, 6.f);

  // Nothing but the ground and the lamp post stands farther out than the balcony.
  for (size_t t = 0; t < s.geometry.triangle_count(); ++t) {
    const uint32_t m = s.geometry.materials[t];
    if (m == kMaterialGround || m == kMaterialLampPost || m == kMaterialLampGlass) continue;
    for (int k = 0; k < 3; ++k) EXPECT_GE(s.geometry.vertex(t, k).y, -0.8f - 1e-4f);
  }
  // The ground is the street: z = 0, in front of the wall.
  const Bounds3 ground = material_bounds(s.geometry, kMaterialGround);
  EXPECT_FLOAT_EQ(ground.min.z, 0.f);
  EXPECT_FLOAT_EQ(ground.max.z, 0.f);
  EXPECT_LE(ground.max.y, 0.f);
  EXPECT_LT(ground.min.y, -20.f);
}

TEST(Scene, BrickSharesTheReliefAndDiffersInFinish) {
  const ProceduralScene a = build_scene(SceneKind::facade), b = build_scene(SceneKind::facade_brick);
  EXPECT_EQ(a.geometry.positions, b.geometry.positions);
  EXPECT_EQ(a.geometry.materials, b.geometry.materials);
  const glm::vec3 p(1.234f, 0.f, 2.345f);
  EXPECT_NE(scene_albedo(a, kMaterialWall, p), scene_albedo(b, kMaterialWall, p));
}

TEST(Scene, FlatHasNoReliefAndNoOccluder) {
  const ProceduralScene s = build_scene(SceneKind::flat);
  std::set<uint32_t> used(s.geometry.materials.begin(), s.geometry.materials.end());
  EXPECT_EQ(used.count(kMaterialLampPost), 0u);
  EXPECT_EQ(used.count(kMaterialLampGlass), 0u);
  EXPECT_EQ(used.count(kMaterialRailing), 0u);
  EXPECT_EQ(used.count(kMaterialTrim), 0u);
  EXPECT_EQ(used.count(kMaterialWall), 1u);
  // Nothing in front of the wall plane but the ground; nothing inside the façade rectangle
  // off the plane.
  for (size_t t = 0; t < s.geometry.triangle_count(); ++t) {
    if (s.geometry.materials[t] == kMaterialGround) continue;
    for (int k = 0; k < 3; ++k) EXPECT_GE(s.geometry.vertex(t, k).y, 0.f);
    if (s.geometry.materials[t] == kMaterialWall) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(s.geometry.vertex(t, k).y, 0.f);
    }
  }
  // A ray from the street straight at any point of the façade hits the wall at y = 0.
  auto rays = RayScene::build(s.geometry);
  ASSERT_TRUE(rays.is_ok()) << rays.message();
  for (float x = -5.9f; x < 6.f; x += 0.37f)
    for (float z = 0.05f; z < 8.f; z += 0.41f) {
      const RayHit h = rays->intersect({x, -10.f, z}, {0, 1, 0});
      ASSERT_TRUE(h.hit);
      EXPECT_NEAR(h.t, 10.f, 1e-3f);
      EXPECT_EQ(s.geometry.materials[h.triangle], kMaterialWall);
    }
}

TEST(Scene, ProxyCoversTheFacadeWithValidUvs) {
  for (SceneKind k : kAllKinds) {
    const ProceduralScene s = build_scene(k);
    const Mesh& p = s.proxy;
    ASSERT_TRUE(validate(p, "proxy").is_ok());
    ASSERT_EQ(p.vertex_count(), 4u);
    ASSERT_EQ(p.triangle_count(), 2u);
    ASSERT_TRUE(p.has_uvs());
    ASSERT_TRUE(p.has_normals());
    float area = 0;
    for (size_t t = 0; t < 2; ++t) {
      const glm::vec3 n = p.face_normal(t);
      EXPECT_GT(glm::dot(glm::normalize(n), glm::vec3(0, -1, 0)), 0.999f) << "faces the street";
      area += p.area(t);
    }
    EXPECT_NEAR(area, 96.f, 1e-3f);
    for (size_t i = 0; i < 4; ++i) {
      const glm::vec3 q = p.positions[i];
      const glm::vec2 uv = p.uvs[i];
      EXPECT_EQ(q.y, 0.f);
      EXPECT_EQ(p.normals[i], glm::vec3(0, -1, 0));
      // uv (0, 0) top-left (x = -6, z = 8), (1, 1) bottom-right (x = 6, z = 0).
      EXPECT_FLOAT_EQ(uv.x, (q.x + 6.f) / 12.f);
      EXPECT_FLOAT_EQ(uv.y, (8.f - q.z) / 8.f);
    }
    const Bounds3 b = bounds(p);
    EXPECT_EQ(b.min, glm::vec3(-6, 0, 0));
    EXPECT_EQ(b.max, glm::vec3(6, 0, 8));
  }
}

TEST(Scene, AlbedoIsFiniteAndInRange) {
  for (SceneKind k : kAllKinds) {
    const ProceduralScene s = build_scene(k);
    for (size_t t = 0; t < s.geometry.triangle_count(); t += 3) {
      const glm::vec3 c = (s.geometry.vertex(t, 0) + s.geometry.vertex(t, 1) + s.geometry.vertex(t, 2)) / 3.f;
      const glm::vec3 a = scene_albedo(s, s.geometry.materials[t], c);
      for (int i = 0; i < 3; ++i) {
        EXPECT_TRUE(std::isfinite(a[i]));
        EXPECT_GE(a[i], 0.f);
        EXPECT_LE(a[i], 0.9f);
      }
    }
  }
}

TEST(Scene, PlasterIsSmoothAndBrickHasResolvableMortar) {
  const ProceduralScene plain = build_scene(SceneKind::facade);
  const ProceduralScene brick = build_scene(SceneKind::facade_brick);
  // Plaster: no step above 1% between points 1 cm apart anywhere on the wall.
  float worst = 0;
  for (float x = -6.f; x < 6.f; x += 0.05f)
    for (float z = 0.f; z < 8.f; z += 0.07f) {
      const glm::vec3 a = scene_albedo(plain, kMaterialWall, {x, 0, z});
      const glm::vec3 b = scene_albedo(plain, kMaterialWall, {x + 0.01f, 0, z + 0.01f});
      worst = std::max(worst, glm::length(a - b));
    }
  EXPECT_LT(worst, 0.01f);
  // Brick: along a vertical line, mortar runs are at least 1.5 cm and there are many of them.
  const glm::vec3 mortar = scene_albedo(brick, kMaterialWall, {0.1f, 0, 0.005f});
  int runs = 0;
  float run = 0, shortest = 1e9f;
  bool in_mortar = false;
  const float step = 0.001f;
  for (float z = 0.5f; z < 4.5f; z += step) {
    const bool m = scene_albedo(brick, kMaterialWall, {0.1f, 0, z}) == mortar;
    if (m) run += step;
    if (!m && in_mortar) {
      shortest = std::min(shortest, run);
      ++runs;
    }
    if (!m) run = 0;
    in_mortar = m;
  }
  EXPECT_GT(runs, 30);
  EXPECT_GE(shortest, 0.015f);
}

TEST(Scene, SunCastsShadowsOfTheRelief) {
  const ProceduralScene s = build_scene(SceneKind::facade);
  auto rays = RayScene::build(s.geometry);
  ASSERT_TRUE(rays.is_ok()) << rays.message();
  EXPECT_NEAR(glm::length(s.to_sun), 1.f, 1e-5f);
  EXPECT_LT(s.to_sun.y, -0.3f) << "the sun lights the façade";
  EXPECT_GT(s.to_sun.z, 0.3f) << "and stands well above the horizon";
  auto shadowed = [&](const glm::vec3& p, const glm::vec3& n) {
    return rays->occluded(p + 1e-3f * n, s.to_sun, 0.f, 1e30f);
  };
  // Open wall in the middle of a bay is lit; the wall just below the cornice is not.
  EXPECT_FALSE(shadowed({-3.875f, 0.f, 3.9f}, {0, -1, 0}));
  EXPECT_TRUE(shadowed({-3.875f, 0.f, 6.95f}, {0, -1, 0}));
  // The glass next to the left reveal and under the head of a recess is in shadow.
  EXPECT_TRUE(shadowed({-4.53f, 0.25f, 1.8f}, {0, -1, 0}));
  EXPECT_TRUE(shadowed({-3.5f, 0.25f, 2.55f}, {0, -1, 0}));
  // The ground behind the lamp post, along the sun direction, is in its shadow.
  const glm::vec3 foot = s.dimensions.lamp_post;
  const glm::vec3 behind = foot - s.to_sun * (1.5f / s.to_sun.z);  // its sun ray meets the post at 1.5 m
  EXPECT_TRUE(shadowed({behind.x, behind.y, 0.f}, {0, 0, 1}));
  // Under the balcony the wall is shadowed.
  EXPECT_TRUE(shadowed({0.3f, 0.f, 3.2f}, {0, -1, 0}));
}

TEST(Scene, VariantsShareTheFacadeAndDifferOnlyInWhatTheyName) {
  const ProceduralScene plain = build_scene(SceneKind::facade);
  for (SceneKind k : kFacadeVariants) {
    const ProceduralScene s = build_scene(k);
    SCOPED_TRACE(s.name);
    EXPECT_EQ(s.geometry.positions, plain.geometry.positions);
    EXPECT_EQ(s.geometry.normals, plain.geometry.normals);
    EXPECT_EQ(s.geometry.indices, plain.geometry.indices);
    EXPECT_EQ(s.geometry.materials, plain.geometry.materials);
    EXPECT_EQ(s.proxy.positions, plain.proxy.positions);
    EXPECT_EQ(s.proxy.uvs, plain.proxy.uvs);
    EXPECT_EQ(s.proxy.indices, plain.proxy.indices);
    EXPECT_EQ(s.to_sun, plain.to_sun);
    EXPECT_EQ(s.sun_radiance, plain.sun_radiance);
    EXPECT_EQ(s.ambient, plain.ambient);
    EXPECT_EQ(s.look_target, plain.look_target);
    for (float x = -5.9f; x < 6.f; x += 0.83f)
      for (float z = 0.1f; z < 8.f; z += 0.71f)
        for (uint32_t m : {uint32_t(kMaterialWall), uint32_t(kMaterialReveal), uint32_t(kMaterialTrim)})
          EXPECT_EQ(scene_albedo(s, m, {x, 0.f, z}), scene_albedo(plain, m, {x, 0.f, z}));
    EXPECT_EQ(s.photo_layout == PhotoLayout::street_and_upper_floors, k == SceneKind::facade_levels);
    EXPECT_EQ(s.specular_strength > 0.f, k == SceneKind::facade_specular);
    EXPECT_EQ(!s.photo_sun_scales.empty(), k == SceneKind::facade_light);
  }
  // The original scenes keep the plain model: street arc, Lambertian, one light.
  for (SceneKind k : {SceneKind::facade, SceneKind::facade_brick, SceneKind::flat}) {
    const ProceduralScene s = build_scene(k);
    EXPECT_EQ(s.photo_layout, PhotoLayout::street_arc);
    EXPECT_EQ(s.specular_strength, 0.f);
    EXPECT_TRUE(s.photo_sun_scales.empty());
    for (int i = 0; i < 20; ++i) EXPECT_EQ(photo_sun_scale(s, i), 1.f);
  }
}

// The unit direction from p to an eye.
glm::vec3 towards(const glm::vec3& p, const glm::vec3& eye) { return glm::normalize(eye - p); }

TEST(Scene, SpecularLobeIsViewDependentSmallAndOnlyWhereNamed) {
  const ProceduralScene shiny = build_scene(SceneKind::facade_specular);
  const glm::vec3 n(0, -1, 0), p(-3.875f, 0.f, 3.9f);
  // Two street views of the same wall point: one to the right (towards the sun's mirror
  // direction, which leaves the wall down and to the right), one far to the left.
  const glm::vec3 right{4.f, -8.f, 1.7f}, left{-10.f, -8.f, 1.7f};
  const float near_mirror = scene_specular(shiny, kMaterialWall, n, towards(p, right));
  const float away = scene_specular(shiny, kMaterialWall, n, towards(p, left));
  EXPECT_GT(near_mirror, 0.02f) << "a visible sheen";
  EXPECT_GT(near_mirror, 3.f * away) << "that depends on the viewpoint";
  // Exactly the Blinn-Phong of the header, and never above its strength (n.h <= 1).
  const glm::vec3 h = glm::normalize(shiny.to_sun + towards(p, right));
  EXPECT_NEAR(near_mirror, shiny.specular_strength * std::pow(glm::dot(n, h), shiny.specular_exponent), 1e-6f);
  // Not dominant: under half of lit plaster's diffuse reflection even in the mirror direction.
  const glm::vec3 mirror = 2.f * glm::dot(n, shiny.to_sun) * n - shiny.to_sun;
  const float peak = scene_specular(shiny, kMaterialWall, n, mirror);
  EXPECT_NEAR(peak, shiny.specular_strength, 1e-5f);
  EXPECT_LT(peak, 0.5f * scene_albedo(shiny, kMaterialWall, p).g * glm::dot(n, shiny.to_sun));
  // Plaster and trim carry it; glass, frames, the street do not.
  EXPECT_GT(scene_specular(shiny, kMaterialTrim, n, towards(p, right)), 0.f);
  EXPECT_GT(scene_specular(shiny, kMaterialReveal, n, towards(p, right)), 0.f);
  for (uint32_t m : {kMaterialGlass, kMaterialFrame, kMaterialGround, kMaterialDoor, kMaterialLampPost})
    EXPECT_EQ(scene_specular(shiny, m, n, towards(p, right)), 0.f) << m;
  EXPECT_EQ(scene_specular(shiny, 1000u, n, towards(p, right)), 0.f) << "unknown material";
  // Facing away from the half vector: no lobe, no negative light.
  EXPECT_EQ(scene_specular(shiny, kMaterialWall, -n, towards(p, right)), 0.f);
  // Every other scene is Lambertian from every viewpoint.
  for (SceneKind k : kAllKinds) {
    if (k == SceneKind::facade_specular) continue;
    const ProceduralScene s = build_scene(k);
    for (const glm::vec3& eye : {right, left, glm::vec3(0.f, -15.f, 8.f)})
      EXPECT_EQ(scene_specular(s, kMaterialWall, n, towards(p, eye)), 0.f) << s.name;
  }
}

TEST(Scene, LightChangesByAFixedCycleWithinTwentyPercent) {
  const ProceduralScene s = build_scene(SceneKind::facade_light);
  const size_t n = s.photo_sun_scales.size();
  ASSERT_GE(n, 4u);
  for (size_t i = 0; i < n; ++i) {
    const float f = photo_sun_scale(s, int(i));
    EXPECT_EQ(f, s.photo_sun_scales[i]);
    EXPECT_GE(f, 0.8f - 1e-6f);
    EXPECT_LE(f, 1.2f + 1e-6f);
    // Neighbouring photographs differ clearly (cyclically too).
    EXPECT_GE(std::abs(f - photo_sun_scale(s, int(i + 1))), 0.1f - 1e-6f) << i;
    EXPECT_EQ(photo_sun_scale(s, int(i + n)), f) << "the cycle repeats";
  }
  EXPECT_NEAR(std::accumulate(s.photo_sun_scales.begin(), s.photo_sun_scales.end(), 0.f) / float(n), 1.f, 1e-5f)
      << "the nominal light on average";
  const auto [lo, hi] = std::minmax_element(s.photo_sun_scales.begin(), s.photo_sun_scales.end());
  EXPECT_GE(*hi - *lo, 0.3f) << "a real change of light";
  EXPECT_EQ(photo_sun_scale(s, -1), 1.f);
}

}  // namespace
}  // namespace machtex
