#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "atlas/atlas.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"

namespace machtex {
namespace {

// A w x h metre plane in y = 0 facing -y, uv (0,0) at the top-left (x = 0, z = h).
Mesh plane(float w, float h, bool uvs = true) {
  Mesh m;
  m.positions = {{0, 0, h}, {w, 0, h}, {w, 0, 0}, {0, 0, 0}};
  if (uvs) m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  // Counter-clockwise seen from -y: (0,0,h) -> (0,0,0) -> (w,0,0) has normal -y.
  m.indices = {0, 3, 2, 0, 2, 1};
  return m;
}

Mesh box() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
  m.indices = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
               2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  return m;
}

void expect_no_overlap(const Atlas& a) {
  std::set<uint32_t> seen;
  for (const TexelSample& s : a.texels) EXPECT_TRUE(seen.insert(s.texel).second) << "texel " << s.texel << " twice";
  size_t overlaps = 1;
  rasterize_texels(a.mesh, a.width, a.height, &overlaps);
  EXPECT_EQ(overlaps, 0u);
}

TEST(Atlas, ResolutionFollowsTheTexelSizeOnEachAxis) {
  int w = 0, h = 0;
  resolution_for_uvs(plane(12, 8), 0.1f, &w, &h);
  EXPECT_EQ(w, 120);
  EXPECT_EQ(h, 80);
}

TEST(Atlas, KeepsValidMeshUvsAndCoversEveryTexel) {
  AtlasOptions o;
  o.texel_size = 0.1f;
  auto a = build_atlas(plane(12, 8), o);
  ASSERT_TRUE(a) << a.message();
  EXPECT_FALSE(a->generated_uvs);
  EXPECT_EQ(a->width, 120);
  EXPECT_EQ(a->height, 80);
  EXPECT_EQ(a->texels.size(), 120u * 80u);  // the plane covers the whole UV square
  expect_no_overlap(*a);
}

TEST(Atlas, TexelCentresMapToTheirSurfacePoints) {
  AtlasOptions o;
  o.texel_size = 0.5f;
  auto a = build_atlas(plane(12, 8), o);
  ASSERT_TRUE(a);
  for (const TexelSample& s : a->texels) {
    const int x = int(s.texel % uint32_t(a->width)), y = int(s.texel / uint32_t(a->width));
    // uv ((x+0.5)/W, (y+0.5)/H) -> world x = 12 u, z = 8 (1 - v)
    EXPECT_NEAR(s.position.x, 12.f * (x + 0.5f) / a->width, 1e-4f);
    EXPECT_NEAR(s.position.z, 8.f * (1.f - (y + 0.5f) / a->height), 1e-4f);
    EXPECT_NEAR(s.position.y, 0.f, 1e-6f);
    EXPECT_NEAR(s.normal.y, -1.f, 1e-6f);
    EXPECT_NEAR(s.barycentric.x + s.barycentric.y + s.barycentric.z, 1.f, 1e-5f);
  }
}

TEST(Atlas, ATexelOnASharedEdgeBelongsToOneTriangle) {
  // A square texture whose diagonal passes exactly through texel centres.
  Mesh m = plane(4, 4);
  std::vector<TexelSample> t = rasterize_texels(m, 8, 8);
  EXPECT_EQ(t.size(), 64u);
  size_t overlaps = 1;
  rasterize_texels(m, 8, 8, &overlaps);
  EXPECT_EQ(overlaps, 0u);
}

// The rasteriser finds each row's texel centres as one run per triangle; on random triangles,
// many with corners on texel centres (edges through them), overlapping and partly outside the
// image, it must claim exactly the centres the per-centre test (edge functions, top-left rule)
// accepts, each for the lowest-numbered triangle, and count the same overlaps.
TEST(Atlas, RasterisationMatchesThePerCentreTestOnRandomTriangles) {
  const int w = 37, h = 29;
  uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  auto edge = [](const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  };
  auto top_left = [](const glm::dvec2& a, const glm::dvec2& b) { return (b.y == a.y && b.x < a.x) || b.y > a.y; };
  for (int round = 0; round < 20; ++round) {
    Mesh m;
    for (int t = 0; t < 60; ++t) {
      const uint32_t base = uint32_t(m.positions.size());
      for (int k = 0; k < 3; ++k) {
        float u = float(next() % 4096) / 4096.f * 1.2f - 0.1f, v = float(next() % 4096) / 4096.f * 1.2f - 0.1f;
        if (next() % 2) u = (float(next() % w) + 0.5f) / w, v = (float(next() % h) + 0.5f) / h;
        m.uvs.push_back({u, v});
        m.positions.push_back({u, v, float(k)});
      }
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
    }
    std::vector<uint32_t> owner(size_t(w) * h, UINT32_MAX);
    size_t claims = 0;
    for (uint32_t t = 0; t < m.triangle_count(); ++t) {
      if (!(m.area(t) > 0)) continue;
      glm::dvec2 p[3];
      for (int k = 0; k < 3; ++k) {
        const glm::vec2& uv = m.uvs[m.indices[3 * t + size_t(k)]];
        p[k] = {double(uv.x) * w, double(uv.y) * h};
      }
      const double area = edge(p[0], p[1], p[2]);
      if (area == 0) continue;
      if (area < 0) std::swap(p[1], p[2]);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const glm::dvec2 c(x + 0.5, y + 0.5);
          bool in = true;
          for (int k = 0; k < 3; ++k) {
            const glm::dvec2 &a = p[(k + 1) % 3], &b = p[(k + 2) % 3];
            const double e = edge(a, b, c);
            in = in && e >= 0 && !(e == 0 && !top_left(a, b));
          }
          if (!in) continue;
          ++claims;
          uint32_t& o = owner[size_t(y) * w + size_t(x)];
          o = std::min(o, t);
        }
    }
    size_t claimed = 0;
    for (uint32_t o : owner) claimed += o != UINT32_MAX;
    ASSERT_GT(claims, claimed);  // the triangles overlap
    size_t overlaps = 0;
    const std::vector<TexelSample> samples = rasterize_texels(m, w, h, &overlaps);
    ASSERT_EQ(samples.size(), claimed) << "round " << round;
    for (const TexelSample& s : samples) ASSERT_EQ(s.triangle, owner[s.texel]) << "round " << round << " texel " << s.texel;
    EXPECT_EQ(overlaps, claims - claimed) << "round " << round;
    EXPECT_EQ(overlapping_texels(m, w, h), claims - claimed) << "round " << round;
  }
}

TEST(Atlas, GeneratesChartsWhenTheMeshHasNoUvs) {
  AtlasOptions o;
  o.texel_size = 0.05f;
  auto a = build_atlas(box(), o);
  ASSERT_TRUE(a) << a.message();
  EXPECT_TRUE(a->generated_uvs);
  expect_no_overlap(*a);
  // Six unit faces at 20 texels per metre: about 6 * 400 texels.
  EXPECT_GT(a->texels.size(), 6u * 300u);
  EXPECT_LT(a->texels.size(), 6u * 500u);
  // Every face gets texels, and each texel's position lies on its triangle's face of the box.
  std::set<uint32_t> triangles;
  for (const TexelSample& s : a->texels) {
    triangles.insert(s.triangle);
    const glm::vec3 n = glm::normalize(a->mesh.face_normal(s.triangle));
    EXPECT_NEAR(glm::dot(n, s.normal), 1.f, 1e-4f);
  }
  EXPECT_EQ(triangles.size(), 12u);
}

TEST(Atlas, GeneratedChartsAreNotMirrored) {
  // Looking at the plane from the front (-y), +x is to the right and +z up; in the atlas image
  // that must read right and up (rows grow downward).
  AtlasOptions o;
  o.texel_size = 0.25f;
  o.uv = UvPolicy::generate;
  auto a = build_atlas(plane(4, 2, false), o);
  ASSERT_TRUE(a) << a.message();
  ASSERT_FALSE(a->texels.empty());
  // Texels of the same row: x grows with the column (or, if the chart was rotated by the
  // principal-axis alignment, the orientation is still a rotation: the determinant of the map
  // from (column, -row) to (x, z) is positive).
  const TexelSample& s0 = a->texels.front();
  const TexelSample* right = nullptr;
  const TexelSample* below = nullptr;
  for (const TexelSample& s : a->texels) {
    if (s.texel == s0.texel + 1) right = &s;
    if (s.texel == s0.texel + uint32_t(a->width)) below = &s;
  }
  ASSERT_TRUE(right && below);
  const glm::vec2 dc(right->position.x - s0.position.x, right->position.z - s0.position.z);
  const glm::vec2 dr(below->position.x - s0.position.x, below->position.z - s0.position.z);
  // (column, -row) -> world: columns dc and -dr; positive determinant = not mirrored.
  EXPECT_GT(dc.x * (-dr.y) - dc.y * (-dr.x), 0.f);
}

TEST(Atlas, MeshFilesGiveAnAtlasOrAClearError) {
  size_t atlases = 0;
  for (const std::string& path : test::mesh_files(test::scratch_dir() + "/meshes")) {
    SCOPED_TRACE(path);
    auto mesh = read_obj(path);
    if (!mesh) {
      EXPECT_FALSE(mesh.message().empty());
      continue;
    }
    const Bounds3 b = bounds(*mesh);
    AtlasOptions o;
    o.texel_size = std::max(1e-3f, glm::length(b.extent()) / 200.f);
    auto a = build_atlas(*mesh, o);
    if (!a) {
      EXPECT_FALSE(a.message().empty());
      continue;
    }
    expect_no_overlap(*a);
    EXPECT_FALSE(a->texels.empty());
    EXPECT_LE(a->width, o.max_size);
    ++atlases;
  }
  // All but zero_area_face.obj have something to map.
  EXPECT_GE(atlases, test::shared_data().empty() ? 6u : 12u);
}

TEST(Atlas, BadInputIsAnError) {
  AtlasOptions o;
  o.texel_size = 0;
  EXPECT_FALSE(build_atlas(plane(1, 1), o));
  o.texel_size = 0.1f;
  EXPECT_FALSE(build_atlas(Mesh{}, o));
  Mesh degenerate;
  degenerate.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  degenerate.indices = {0, 1, 2};
  auto a = build_atlas(degenerate, o);
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find("zero area"), std::string::npos) << a.message();
  o.texel_size = 1e-5f;  // far too many texels
  auto big = build_atlas(plane(12, 8), o);
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("texel"), std::string::npos) << big.message();
}

TEST(Atlas, UvChecksNameTheProblem) {
  Mesh m = plane(1, 1);
  m.uvs[1] = {1.5f, 0};
  EXPECT_NE(check_uvs(m, 16, 16).message().find("[0, 1]"), std::string::npos);
  Mesh flipped = plane(1, 1);
  std::swap(flipped.uvs[1], flipped.uvs[3]);  // mirror one triangle's uvs
  flipped.indices = {0, 3, 2, 0, 2, 1, 0, 3, 2};
  EXPECT_FALSE(check_uvs(flipped, 16, 16));
}

}  // namespace
}  // namespace machtex
