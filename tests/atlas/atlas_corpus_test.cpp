// The whole automatic atlas (clean -> segment -> parameterise -> pack -> texels, gutters) over a
// corpus of inputs: generated meshes and the mesh files (generated, and the shared data's when
// present). Properties that must hold on every input: no texel centre claimed twice, no flipped
// triangle, charts at least `padding` texels apart (checked by brute force, independently of the
// packer), pages within max_size, the texel size honoured, gutter sources valid texels of the
// right chart.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "atlas/atlas.h"
#include "atlas/atlas_stats.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/log.h"
#include "tests/atlas/atlas_checks.h"

namespace machtex {
namespace {

struct Input {
  std::string name;
  Mesh mesh;
};

std::vector<Input> generated_corpus() {
  return {
      {"sphere", test::sphere(3)},
      {"torus", test::torus()},
      {"bumpy blob", test::bumpy_blob()},
      {"triangle soup", test::triangle_soup(1000)},
      {"cut-open cylinder", test::open_cylinder()},
      {"non-manifold fan", test::nonmanifold_fan()},
      {"unwelded torus", test::unwelded(test::torus(24, 12))},
      {"sphere with zero-area and duplicate faces", test::with_duplicate_faces(test::with_zero_area_faces(test::sphere(2)))},
  };
}

// The mesh files (common/test_util.h mesh_files): generated, and the shared data's when present.
std::vector<Input> file_corpus(const std::string& dir) {
  std::vector<Input> inputs;
  for (const std::string& path : test::mesh_files(dir)) {
    auto mesh = read_obj(path);
    EXPECT_TRUE(mesh) << mesh.message();
    if (mesh) inputs.push_back({path, *mesh});
  }
  return inputs;
}

double surface_area(const Mesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) a += m.area(t);
  return a;
}

// A texel size that gives about `texels` chart texels (meshes without area: from the bounds).
float texel_size_for(const Mesh& m, double texels) {
  const double area = surface_area(m);
  if (area > 0) return float(std::sqrt(area / texels));
  return std::max(1e-6f, glm::length(bounds(m).extent()) / float(std::sqrt(texels)));
}

glm::dvec2 texel_of(const Atlas& a, uint32_t vertex) {
  const glm::vec2& uv = a.mesh.uvs[vertex];
  return {double(uv.x) * a.width, double(uv.y) * a.height};
}

// Every property of a generated atlas the corpus asserts.
void expect_sound_atlas(const Atlas& a, const AtlasOptions& o) {
  ASSERT_TRUE(a.mesh.has_uvs());
  EXPECT_TRUE(a.generated_uvs);
  EXPECT_GE(a.pages, 1);
  EXPECT_EQ(a.height, a.page_height * a.pages);
  EXPECT_LE(a.width, o.max_size);
  EXPECT_LE(a.page_height, o.max_size);
  ASSERT_EQ(a.triangle_chart.size(), a.mesh.triangle_count());
  ASSERT_EQ(a.source_triangle.size(), a.mesh.triangle_count());

  const AtlasStats s = atlas_stats(a);
  EXPECT_EQ(s.overlapping_texels, 0u);
  EXPECT_EQ(s.flipped_triangles, 0u);
  EXPECT_GT(s.utilization, 0.0);
  EXPECT_LE(s.utilization, 1.0);

  // Texel centres claimed once, each sample inside its triangle.
  size_t overlaps = 1;
  rasterize_texels(a.mesh, a.width, a.height, &overlaps);
  EXPECT_EQ(overlaps, 0u);
  for (const TexelSample& t : a.texels) {
    EXPECT_GE(std::min({t.barycentric.x, t.barycentric.y, t.barycentric.z}), -1e-4f);
    EXPECT_EQ(a.valid[t.texel], 1);
  }

  // Charts stay on one page each.
  std::vector<int> chart_page(a.chart_count, -1);
  for (size_t t = 0; t < a.mesh.triangle_count(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2 q = texel_of(a, a.mesh.indices[3 * t + size_t(k)]);
      const int page = std::min(a.pages - 1, int(std::floor(q.y / a.page_height)));
      int& p = chart_page[a.triangle_chart[t]];
      if (p < 0) p = page;
      EXPECT_EQ(p, page) << "chart " << a.triangle_chart[t] << " crosses a page border";
      EXPECT_GE(q.x, 0.0);
      EXPECT_LE(q.x, double(a.width));
    }
  }

  // Gutters between charts, by brute force over the whole stacked grid.
  std::vector<glm::dvec2> tris;
  for (uint32_t i : a.mesh.indices) tris.push_back(texel_of(a, i));
  const test::GutterCheck g = test::check_gutters(tris, a.triangle_chart, a.width, a.height, o.padding);
  EXPECT_EQ(g.outside_texels, 0u);
  EXPECT_EQ(g.shared_texels, 0u);
  EXPECT_EQ(g.close_pairs, 0u) << "texels of different charts closer than " << o.padding << " texels";

  // Gutter map: sources are valid texels of the chart nearest to the gutter texel; every texel
  // next to a valid one is valid or in the gutter (what bilinear sampling reads).
  std::vector<int64_t> chart_of_texel(size_t(a.width) * a.height, -1);
  for (const TexelSample& t : a.texels) chart_of_texel[t.texel] = a.triangle_chart[t.triangle];
  std::vector<uint8_t> in_gutter(a.valid.size(), 0);
  uint32_t previous = 0;
  for (size_t i = 0; i < a.gutter.size(); ++i) {
    const GutterTexel& gt = a.gutter[i];
    ASSERT_LT(gt.texel, a.valid.size());
    ASSERT_LT(gt.source, a.valid.size());
    EXPECT_EQ(a.valid[gt.texel], 0);
    EXPECT_EQ(a.valid[gt.source], 1);
    if (i) {
      EXPECT_GT(gt.texel, previous);
    }
    previous = gt.texel;
    in_gutter[gt.texel] = 1;
    const int dx = int(gt.texel % uint32_t(a.width)) - int(gt.source % uint32_t(a.width));
    const int dy = int(gt.texel / uint32_t(a.width)) - int(gt.source / uint32_t(a.width));
    // Slivers with few valid texels can have their nearest valid texel some way off.
    EXPECT_LE(std::max(std::abs(dx), std::abs(dy)), o.padding + 64) << "gutter source far away";
  }
  size_t missing = 0;
  for (const TexelSample& t : a.texels) {
    const int x = int(t.texel % uint32_t(a.width)), y = int(t.texel / uint32_t(a.width));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int u = x + dx, v = y + dy;
        if (u < 0 || v < 0 || u >= a.width || v >= a.height) continue;
        const size_t k = size_t(v) * a.width + size_t(u);
        missing += !a.valid[k] && !in_gutter[k];
      }
  }
  EXPECT_EQ(missing, 0u) << "neighbours of valid texels missing from the gutter";
  // The neighbour of a valid texel of chart A repeats chart A (the gutter keeps charts apart).
  size_t foreign = 0;
  for (const GutterTexel& gt : a.gutter) {
    const int x = int(gt.texel % uint32_t(a.width)), y = int(gt.texel / uint32_t(a.width));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int u = x + dx, v = y + dy;
        if (u < 0 || v < 0 || u >= a.width || v >= a.height) continue;
        const int64_t c = chart_of_texel[size_t(v) * a.width + size_t(u)];
        foreign += c >= 0 && c != chart_of_texel[gt.source];
      }
  }
  if (o.padding >= 2) {
    EXPECT_EQ(foreign, 0u) << "gutter texels next to one chart repeat another";
  }
}

// Warnings logged while `fn` runs.
std::vector<std::string> warnings_during(const std::function<void()>& fn) {
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, const std::string& m) {
    if (level == LogLevel::warning) warnings.push_back(m);
  });
  fn();
  set_log_sink(nullptr);
  return warnings;
}

TEST(AtlasCorpus, GeneratedMeshes) {
  for (const Input& in : generated_corpus()) {
    SCOPED_TRACE(in.name);
    AtlasOptions o;
    o.texel_size = texel_size_for(in.mesh, 150e3);
    o.uv = UvPolicy::generate;
    auto a = build_atlas(in.mesh, o);
    ASSERT_TRUE(a) << a.message();
    expect_sound_atlas(*a, o);
  }
}

TEST(AtlasCorpus, MeshFiles) {
  size_t sound = 0;
  for (const Input& in : file_corpus(test::scratch_dir() + "/meshes")) {
    SCOPED_TRACE(in.name);
    AtlasOptions o;
    o.texel_size = texel_size_for(in.mesh, 150e3);
    o.uv = UvPolicy::generate;
    auto a = build_atlas(in.mesh, o);
    if (!a) {
      // Only a mesh with nothing usable may fail, and then with a message saying so.
      EXPECT_NE(a.message().find("no usable triangle"), std::string::npos) << a.message();
      continue;
    }
    expect_sound_atlas(*a, o);
    ++sound;
  }
  EXPECT_GE(sound, test::shared_data().empty() ? 6u : 12u);  // all but zero_area_face.obj
}

TEST(AtlasCorpus, EveryPaddingKeepsChartsApart) {
  const Mesh mesh = test::bumpy_blob(3);
  for (int padding : {0, 1, 3, 6}) {
    SCOPED_TRACE(padding);
    AtlasOptions o;
    o.texel_size = texel_size_for(mesh, 60e3);
    o.padding = padding;
    auto a = build_atlas(mesh, o);
    ASSERT_TRUE(a) << a.message();
    expect_sound_atlas(*a, o);
  }
}

TEST(AtlasCorpus, ASmallMaximumSizeGivesSeveralPagesWithinIt) {
  for (const Input& in : {Input{"sphere", test::sphere(3)}, Input{"triangle soup", test::triangle_soup(1000)}}) {
    SCOPED_TRACE(in.name);
    AtlasOptions o;
    o.texel_size = texel_size_for(in.mesh, 120e3);
    o.max_size = 200;
    auto a = build_atlas(in.mesh, o);
    ASSERT_TRUE(a) << a.message();
    EXPECT_GT(a->pages, 1);
    expect_sound_atlas(*a, o);
    // Every page holds charts.
    std::vector<size_t> per_page(size_t(a->pages), 0);
    for (const TexelSample& t : a->texels) ++per_page[t.texel / uint32_t(a->width) / uint32_t(a->page_height)];
    for (size_t n : per_page) EXPECT_GT(n, 0u);
    // The same mesh with the default maximum fits one page.
    o.max_size = 4096;
    auto one = build_atlas(in.mesh, o);
    ASSERT_TRUE(one);
    EXPECT_EQ(one->pages, 1);
  }
}

TEST(AtlasCorpus, TheTexelSizeIsHonoured) {
  // Charts keep their surface area in uv (isometric or area-preserving conformal maps), so the
  // texel area over the surface area is 1 / texel_size^2, and texel samples of one triangle are
  // texel_size apart on the surface.
  for (const Input& in : generated_corpus()) {
    SCOPED_TRACE(in.name);
    for (float scale : {1.f, 2.5f}) {
      AtlasOptions o;
      o.texel_size = texel_size_for(in.mesh, 80e3) * scale;
      auto a = build_atlas(in.mesh, o);
      ASSERT_TRUE(a) << a.message();
      EXPECT_EQ(a->texel_size, o.texel_size);
      double uv = 0, surface = 0;
      for (size_t t = 0; t < a->mesh.triangle_count(); ++t) {
        const glm::dvec2 p0 = texel_of(*a, a->mesh.indices[3 * t]), p1 = texel_of(*a, a->mesh.indices[3 * t + 1]),
                         p2 = texel_of(*a, a->mesh.indices[3 * t + 2]);
        uv += 0.5 * std::abs((p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x));
        surface += a->mesh.area(t);
      }
      EXPECT_NEAR(uv * double(o.texel_size) * double(o.texel_size) / surface, 1.0, 2e-3);
      // Horizontal neighbours on one triangle are one texel apart: texel_size metres, up to the
      // chart's distortion.
      double sum = 0;
      size_t pairs = 0;
      for (size_t i = 0; i + 1 < a->texels.size(); ++i) {
        const TexelSample &s = a->texels[i], &t = a->texels[i + 1];
        if (t.texel != s.texel + 1 || t.triangle != s.triangle) continue;
        sum += glm::length(t.position - s.position);
        ++pairs;
      }
      ASSERT_GT(pairs, 100u);
      EXPECT_NEAR(sum / double(pairs) / o.texel_size, 1.0, 0.05);
    }
  }
}

TEST(AtlasCorpus, AResolutionGivesOnePageOfThatSize) {
  for (const Input& in : generated_corpus()) {
    SCOPED_TRACE(in.name);
    AtlasOptions o;
    o.resolution = 384;
    auto a = build_atlas(in.mesh, o);
    ASSERT_TRUE(a) << a.message();
    EXPECT_EQ(a->width, 384);
    EXPECT_EQ(a->height, 384);
    EXPECT_EQ(a->pages, 1);
    EXPECT_GT(a->texel_size, 0.f);
    expect_sound_atlas(*a, o);
  }
}

TEST(AtlasCorpus, OverlappingMeshUvsKeepIsAnErrorAutoReplacesThemWithOneWarning) {
  // The generated cube.obj (its six faces on one UV square), and the shared one when present.
  std::vector<Input> cubes;
  for (Input& in : file_corpus(test::scratch_dir() + "/meshes"))
    if (std::filesystem::path(in.name).filename() == "cube.obj") cubes.push_back(std::move(in));
  ASSERT_EQ(cubes.size(), test::shared_data().empty() ? 1u : 2u);
  for (const Input& cube : cubes) {
    SCOPED_TRACE(cube.name);
    ASSERT_TRUE(cube.mesh.has_uvs());
    AtlasOptions o;
    o.texel_size = 0.02f;
    o.uv = UvPolicy::keep;
    auto kept = build_atlas(cube.mesh, o);
    ASSERT_FALSE(kept);
    EXPECT_NE(kept.message().find("cannot keep"), std::string::npos) << kept.message();
    EXPECT_NE(kept.message().find("more than one triangle"), std::string::npos) << kept.message();

    o.uv = UvPolicy::automatic;
    Result<Atlas> a = Status::error("not run");
    const std::vector<std::string> warnings = warnings_during([&] { a = build_atlas(cube.mesh, o); });
    ASSERT_TRUE(a) << a.message();
    EXPECT_TRUE(a->generated_uvs);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("more than one triangle"), std::string::npos) << warnings[0];
    EXPECT_EQ(a->uv_note.empty(), false);
    expect_sound_atlas(*a, o);
  }
}

TEST(AtlasCorpus, AMeshWithoutUvsGeneratesWithoutAWarning) {
  AtlasOptions o;
  o.texel_size = 0.02f;
  Result<Atlas> a = Status::error("not run");
  const std::vector<std::string> warnings = warnings_during([&] { a = build_atlas(test::sphere(2), o); });
  ASSERT_TRUE(a) << a.message();
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  // Dropped degenerate triangles are counted in one warning.
  const std::vector<std::string> dropped =
      warnings_during([&] { a = build_atlas(test::with_zero_area_faces(test::sphere(2), 12), o); });
  ASSERT_TRUE(a) << a.message();
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_NE(dropped[0].find("12"), std::string::npos) << dropped[0];
}

TEST(AtlasCorpus, OversizedChartsAndBadOptionsAreErrors) {
  const Mesh mesh = test::sphere(2);
  AtlasOptions o;
  o.texel_size = 1e-5f;  // the sphere's charts are far larger than a page
  auto big = build_atlas(mesh, o);
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("texel size"), std::string::npos) << big.message();
  o.texel_size = 0;
  o.resolution = 0;
  EXPECT_FALSE(build_atlas(mesh, o));
  o.resolution = 8192;  // over max_size
  EXPECT_FALSE(build_atlas(mesh, o));
  o.resolution = 256;
  o.padding = -1;
  EXPECT_FALSE(build_atlas(mesh, o));
  o.padding = 2;
  o.max_size = 0;
  EXPECT_FALSE(build_atlas(mesh, o));
}

}  // namespace
}  // namespace machtex
