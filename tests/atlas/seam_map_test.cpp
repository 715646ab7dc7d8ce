// The seam map: a blur run through it over the texture of a smooth function matches that
// function's blur on the surface on both sides of every seam, and a blur that stops at
// chart borders does not.

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "atlas/atlas.h"
#include "atlas/seam_map.h"
#include "runtime/asset.h"
#include "runtime/seam_filter.h"

namespace machtex {
namespace {

// A 4 m x 4 m square in y = 0 facing -y, as four 2 m quads, each its own chart placed in a
// 128 x 128 atlas at 0.05 m per texel with rotations of 0, 90, 180 and 270 degrees.
Mesh four_rotated_charts() {
  Mesh m;
  const float texel = 0.05f, side = 2.f / texel;  // 40 texels
  const glm::vec2 offsets[4] = {{6, 6}, {70, 6}, {6, 70}, {70, 70}};
  for (int q = 0; q < 4; ++q) {
    const float x0 = 2.f * float(q % 2), z0 = 2.f * float(q / 2);
    const glm::vec3 p[4] = {{x0, 0, z0 + 2}, {x0 + 2, 0, z0 + 2}, {x0 + 2, 0, z0}, {x0, 0, z0}};
    const uint32_t base = uint32_t(m.positions.size());
    for (int i = 0; i < 4; ++i) {
      // Chart coordinates (s right, t down in the atlas) of the corner, then rotated by q * 90.
      glm::vec2 st((p[i].x - x0) / texel, (z0 + 2 - p[i].z) / texel);
      glm::vec2 r = st;
      for (int k = 0; k < q; ++k) r = glm::vec2(side - r.y, r.x);
      const glm::vec2 texel_xy = offsets[q] + r;
      m.positions.push_back(p[i]);
      m.uvs.push_back(texel_xy / 128.f);
    }
    for (uint32_t i : {0u, 3u, 2u, 0u, 2u, 1u}) m.indices.push_back(base + i);
  }
  return m;
}

struct Fixture {
  Mesh mesh;
  int w = 0, h = 0;
  std::vector<TexelSample> texels;
  SeamMapData seams;
  AssetData data;
  std::optional<Asset> asset;         // with the seam map
  std::optional<Asset> asset_plain;   // without: filters stop at chart borders
  std::vector<float> image;
  std::vector<uint8_t> valid;

  Fixture(Mesh m, int width, int height, float radius, float (*f)(const glm::vec3&)) : mesh(std::move(m)), w(width), h(height) {
    texels = rasterize_texels(mesh, w, h);
    SeamMapOptions o;
    o.radius = radius;
    seams = build_seam_map(mesh, w, h, texels, o);
    data.atlas_width = uint32_t(w);
    data.atlas_height = uint32_t(h);
    for (const TexelSample& s : texels) {
      TexelRecord r{};
      r.texel = s.texel;
      r.flags = kTexelUnseen;  // no cameras: only the seam map matters here
      r.position[0] = s.position.x;
      r.position[1] = s.position.y;
      r.position[2] = s.position.z;
      data.texels.push_back(r);
    }
    data.sample_offsets.assign(data.texels.size() + 1, 0);
    AssetData plain = data;
    data.texel_charts = seams.texel_chart;
    data.seam_crossings = seams.crossings;
    data.seam_radius = seams.radius;
    asset.emplace(Asset::from_data(data));
    asset_plain.emplace(Asset::from_data(plain));
    image.assign(size_t(w) * h, 0.f);
    valid.assign(size_t(w) * h, 0);
    for (const TexelSample& s : texels) {
      image[s.texel] = f(s.position);
      valid[s.texel] = 1;
    }
  }
};

float linear_function(const glm::vec3& p) { return 0.3f * p.x - 0.7f * p.z + 2.f; }

TEST(SeamMap, FindsTheChartsAndTheirSeams) {
  Fixture fx(four_rotated_charts(), 128, 128, 6.f, linear_function);
  EXPECT_EQ(fx.seams.chart_count, 4u);
  // Four inner seams of 2 m, each met from both sides: 8 border edges with a twin; the outer
  // boundary has 8 edges without.
  EXPECT_EQ(fx.seams.seam_edges, 8u);
  EXPECT_EQ(fx.seams.boundary_edges, 8u);
  EXPECT_FALSE(fx.seams.crossings.empty());
  ASSERT_TRUE(validate_asset_data(fx.data)) << validate_asset_data(fx.data).message();
  // Every crossing's rotation is one of the quarter turns between the charts.
  for (const SeamCrossing& g : fx.seams.crossings) {
    const float c = g.rotation[0], s = g.rotation[1];
    EXPECT_NEAR(std::abs(c) + std::abs(s), 1.f, 1e-4f);
    EXPECT_NE(g.chart, g.target_chart);
  }
}

TEST(SeamMap, CrossingTargetsAreTheSurfacePointsBeyondTheBorder) {
  Fixture fx(four_rotated_charts(), 128, 128, 6.f, linear_function);
  // A crossing of chart A at texel centre c lies on A's extended parameterisation; the target in B
  // must be the same surface point. On this flat, isometric layout that is exact: extrapolate A's
  // texel->world map to c and interpolate B's at the target.
  std::vector<glm::mat3> to_world(4);  // affine texel (x, y, 1) -> world (x, z)
  for (size_t t = 0; t < fx.mesh.triangle_count(); t += 2) {
    const uint32_t chart = fx.seams.triangle_chart[t];
    glm::mat3 uvs, world;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = fx.mesh.indices[3 * t + k];
      uvs[k] = glm::vec3(fx.mesh.uvs[v] * 128.f, 1.f);
      world[k] = glm::vec3(fx.mesh.positions[v].x, fx.mesh.positions[v].z, 1.f);
    }
    to_world[chart] = world * glm::inverse(uvs);
  }
  size_t checked = 0;
  for (const SeamCrossing& g : fx.seams.crossings) {
    const glm::vec3 c(float(g.x) + 0.5f, float(g.y) + 0.5f, 1.f);
    const glm::vec3 from_a = to_world[g.chart] * c;
    const glm::vec3 from_b = to_world[g.target_chart] * glm::vec3(g.target[0], g.target[1], 1.f);
    EXPECT_NEAR(from_a.x, from_b.x, 1e-3f);
    EXPECT_NEAR(from_a.y, from_b.y, 1e-3f);
    ++checked;
  }
  EXPECT_GT(checked, 500u);
}

TEST(SeamMap, BlurThroughTheSeamMapMatchesTheSurfaceBlurOnBothSides) {
  Fixture fx(four_rotated_charts(), 128, 128, 6.f, linear_function);
  SeamNeighbourhood seams(fx.asset->view()), plain(fx.asset_plain->view());
  ASSERT_TRUE(seams.has_seam_map());
  std::vector<float> blurred(fx.image.size()), stopped(fx.image.size());
  seam_gaussian_blur(seams, fx.image.data(), fx.valid.data(), 1, 1.5f, blurred.data());
  seam_gaussian_blur(plain, fx.image.data(), fx.valid.data(), 1, 1.5f, stopped.data());
  // On a plane a symmetric blur of a linear function is the function itself, wherever the kernel
  // stays on the surface (away from the square's outer boundary).
  double worst_seam = 0, worst_plain = 0;
  size_t near_seams = 0;
  for (const TexelSample& s : fx.texels) {
    const glm::vec3 p = s.position;
    const float to_outer = std::min({p.x, 4.f - p.x, p.z, 4.f - p.z});
    if (to_outer < 0.35f) continue;
    const float to_seam = std::min(std::abs(p.x - 2.f), std::abs(p.z - 2.f));
    const double expect = linear_function(p);
    worst_seam = std::max(worst_seam, std::abs(blurred[s.texel] - expect));
    if (to_seam < 0.2f) {
      ++near_seams;
      worst_plain = std::max(worst_plain, std::abs(stopped[s.texel] - expect));
    }
  }
  EXPECT_GT(near_seams, 800u);
  EXPECT_LT(worst_seam, 2e-3) << "the seam-aware blur departs from the surface blur";
  EXPECT_GT(worst_plain, 0.02) << "a blur that stops at chart borders should show the seams";
}

// On a sphere, the geodesic blur of f = z is lambda * z with lambda within 1e-3 of 1 at this
// scale (Funk-Hecke: 1 - sigma^2 / R^2 to first order), so the blur must return f.
float height_function(const glm::vec3& p) { return p.z; }

Mesh uv_sphere(int rings, int segments) {
  Mesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) {
      const float th = float(M_PI) * float(i) / float(rings), ph = 2.f * float(M_PI) * float(j % segments) / float(segments);
      m.positions.push_back({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const uint32_t a = uint32_t(i * (segments + 1) + j), b = a + 1, c = a + uint32_t(segments + 1), d = c + 1;
      if (i > 0) { m.indices.insert(m.indices.end(), {a, c, b}); }
      if (i < rings - 1) { m.indices.insert(m.indices.end(), {b, c, d}); }
    }
  // The column j = segments repeats j = 0 exactly: the atlas welds them by position.
  return m;
}

TEST(SeamMap, BlurOnACurvedChartedSurfaceFollowsTheSurface) {
  AtlasOptions o;
  o.texel_size = 0.01f;
  o.uv = UvPolicy::generate;
  auto atlas = build_atlas(uv_sphere(24, 48), o);
  ASSERT_TRUE(atlas) << atlas.message();
  Fixture fx(atlas->mesh, atlas->width, atlas->height, 10.f, height_function);
  ASSERT_GT(fx.seams.chart_count, 4u);
  SeamNeighbourhood seams(fx.asset->view()), plain(fx.asset_plain->view());
  std::vector<float> blurred(fx.image.size()), stopped(fx.image.size());
  seam_gaussian_blur(seams, fx.image.data(), fx.valid.data(), 1, 3.f, blurred.data());
  seam_gaussian_blur(plain, fx.image.data(), fx.valid.data(), 1, 3.f, stopped.data());
  // The blur's own second-order term is below 1e-3 here (sigma 0.03 m on the unit sphere:
  // sigma^2 |Laplacian z| / 2 <= 9e-4); count texels that miss f by more than 3e-3.
  double worst_seam = 0, worst_plain = 0;
  size_t off_seam = 0, off_plain = 0;
  for (const TexelSample& s : fx.texels) {
    const double es = std::abs(blurred[s.texel] - s.position.z), ep = std::abs(stopped[s.texel] - s.position.z);
    worst_seam = std::max(worst_seam, es);
    worst_plain = std::max(worst_plain, ep);
    off_seam += es > 3e-3;
    off_plain += ep > 3e-3;
  }
  const double n = double(fx.texels.size());
  // Without the seam map a fifth of the texels (those near chart borders) are off; with it only
  // a few, at vertices where several charts meet (the seam map follows at most two crossings).
  EXPECT_GT(double(off_plain) / n, 0.05);
  EXPECT_LT(double(off_seam) / n, 0.002) << off_seam << " of " << n;
  EXPECT_LT(worst_seam, 0.05 * worst_plain) << worst_seam << " vs " << worst_plain;
  EXPECT_LT(worst_seam, 1e-2);
}

}  // namespace
}  // namespace machtex
