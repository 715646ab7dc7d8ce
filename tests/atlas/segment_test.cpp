// segment_charts: a partition into edge-connected, manifold, consistently oriented charts that
// prefers planar regions and does not over-segment.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <tuple>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "atlas/charts.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"

namespace machtex {
namespace {

struct Segmented {
  CleanMesh mesh;
  std::vector<uint32_t> chart_of;
  uint32_t count = 0;
};

Segmented segment(const Mesh& m, const SegmentOptions& options = {}) {
  Segmented s;
  auto cm = clean_mesh(m);
  EXPECT_TRUE(cm) << cm.message();
  if (!cm) return s;
  s.mesh = std::move(*cm);
  s.chart_of = segment_charts(s.mesh, options, &s.count);
  return s;
}

// Brute-force checks that do not use the adjacency the segmenter used: edges are found again
// from the indices.
void expect_valid_partition(const Segmented& s) {
  const size_t n = s.mesh.mesh.triangle_count();
  ASSERT_EQ(s.chart_of.size(), n);
  std::vector<size_t> size(s.count, 0);
  for (uint32_t c : s.chart_of) {
    ASSERT_LT(c, s.count);
    ++size[c];
  }
  for (uint32_t c = 0; c < s.count; ++c) EXPECT_GT(size[c], 0u) << "chart " << c << " is empty";

  const auto& idx = s.mesh.mesh.indices;
  // Per chart and undirected edge: the chart's triangles on it, with their directions.
  std::map<std::tuple<uint32_t, uint32_t, uint32_t>, std::vector<std::pair<uint32_t, bool>>> chart_edges;
  std::map<std::tuple<uint32_t, uint32_t, uint32_t, uint32_t>, int> triples;
  for (uint32_t t = 0; t < n; ++t) {
    std::array<uint32_t, 3> v{idx[3 * t], idx[3 * t + 1], idx[3 * t + 2]};
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = v[k], b = v[(k + 1) % 3];
      chart_edges[{s.chart_of[t], std::min(a, b), std::max(a, b)}].push_back({t, a < b});
    }
    std::sort(v.begin(), v.end());
    const int copies = ++triples[std::make_tuple(s.chart_of[t], v[0], v[1], v[2])];
    EXPECT_EQ(copies, 1) << "duplicate faces in chart " << s.chart_of[t];
  }
  // Union-find over chart-internal edges: one component per chart.
  std::vector<uint32_t> parent(n);
  for (uint32_t t = 0; t < n; ++t) parent[t] = t;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& [key, faces] : chart_edges) {
    EXPECT_LE(faces.size(), 2u) << "chart " << std::get<0>(key) << " is not a manifold";
    if (faces.size() == 2) {
      EXPECT_NE(faces[0].second, faces[1].second) << "chart " << std::get<0>(key) << " is inconsistently oriented";
      parent[find(faces[0].first)] = find(faces[1].first);
    }
  }
  std::vector<uint32_t> root_of_chart(s.count, UINT32_MAX);
  for (uint32_t t = 0; t < n; ++t) {
    uint32_t& r = root_of_chart[s.chart_of[t]];
    if (r == UINT32_MAX) r = find(t);
    EXPECT_EQ(find(t), r) << "chart " << s.chart_of[t] << " is not edge-connected";
  }
}

TEST(Segment, CorpusChartsPartitionTheMeshIntoConnectedManifolds) {
  for (const test::NamedMesh& nm : test::generated_corpus()) {
    SCOPED_TRACE(nm.name);
    expect_valid_partition(segment(nm.mesh));
  }
}

TEST(Segment, MeshFilesPartitionIntoConnectedManifolds) {
  size_t partitioned = 0;
  for (const std::string& path : test::mesh_files(test::scratch_dir() + "/meshes")) {
    if (std::filesystem::path(path).filename() == "zero_area_face.obj") continue;  // nothing to segment
    SCOPED_TRACE(path);
    auto m = read_obj(path);
    ASSERT_TRUE(m) << m.message();
    expect_valid_partition(segment(*m));
    ++partitioned;
  }
  EXPECT_GE(partitioned, test::shared_data().empty() ? 6u : 12u);
}

TEST(Segment, PlanarRegionsBecomeSingleCharts) {
  Segmented plane = segment(test::plane_grid(30, 20, 3.f, 2.f));
  EXPECT_EQ(plane.count, 1u);
  Segmented box = segment(test::box());
  EXPECT_EQ(box.count, 6u);
  // Each box chart is one face: its two triangles share a normal.
  for (uint32_t t = 0; t < 12; ++t)
    for (uint32_t u = 0; u < 12; ++u) {
      if (box.chart_of[t] != box.chart_of[u]) continue;
      EXPECT_GT(glm::dot(glm::normalize(box.mesh.mesh.face_normal(t)), glm::normalize(box.mesh.mesh.face_normal(u))),
                0.999f);
    }
}

TEST(Segment, DisjointPiecesAreSeparateCharts) {
  Segmented soup = segment(test::triangle_soup(1000));
  EXPECT_EQ(soup.count, 1000u);
  // Double-sided faces (opposite normals on the same vertices) never share a chart.
  Segmented dup = segment(test::with_duplicate_faces(test::sphere(2), 3));
  expect_valid_partition(dup);
}

TEST(Segment, ChartNormalsStayNearTheChartAxis) {
  SegmentOptions o;
  for (const test::NamedMesh& nm : test::generated_corpus()) {
    SCOPED_TRACE(nm.name);
    Segmented s = segment(nm.mesh, o);
    std::vector<glm::dvec3> axis(s.count, glm::dvec3(0));
    for (size_t t = 0; t < s.chart_of.size(); ++t) axis[s.chart_of[t]] += glm::dvec3(s.mesh.mesh.face_normal(t));
    double worst = 0;
    for (size_t t = 0; t < s.chart_of.size(); ++t) {
      const double c = glm::dot(glm::normalize(glm::dvec3(s.mesh.mesh.face_normal(t))), glm::normalize(axis[s.chart_of[t]]));
      worst = std::max(worst, std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI);
    }
    // Growth keeps the (smoothed) normals within the limit; notch filling and enclosed bumps
    // may widen it, never past a right angle (every chart stays a height field over its plane).
    EXPECT_LT(worst, 90.0);
  }
}

TEST(Segment, DoesNotOverSegment) {
  // A sphere: a few caps of about the cone's size.
  Segmented sphere = segment(test::sphere(4));
  EXPECT_GE(sphere.count, 6u);
  EXPECT_LE(sphere.count, 40u);
  // A noisy scan-like surface: hundreds of triangles per chart on average.
  Segmented noisy = segment(test::noisy_closed_surface(50000));
  EXPECT_LE(noisy.count, noisy.chart_of.size() / 150);
  // A pavilion of planar facets: at most one chart per facet, 51 boxes of 6, the floor slab and
  // the lantern of 10 each, the roof's 17 (measured: 327, some roof facets merged; capping charts
  // at 2 m^2, which splits only the slab's caps and the roof's larger facets, gives 359).
  Segmented pavilion = segment(test::pavilion());
  EXPECT_LE(pavilion.count, 51u * 6 + 2 * 10 + 17);  // 343
  const std::string dir = test::shared_data();
  if (!dir.empty()) {
    auto m = read_obj(dir + "/meshes/gazebo.obj");
    ASSERT_TRUE(m);
    Segmented gazebo = segment(*m);
    EXPECT_LE(gazebo.count, 340u);  // xatlas: 304; measured: 324
  }
}

TEST(Segment, IsDeterministic) {
  const Mesh m = test::noisy_closed_surface(20000, 3);
  Segmented a = segment(m), b = segment(m);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.chart_of, b.chart_of);
}

TEST(Segment, HonoursChartSizeLimits) {
  SegmentOptions o;
  o.max_chart_triangles = 100;
  Segmented s = segment(test::plane_grid(40, 40), o);
  expect_valid_partition(s);
  std::vector<size_t> size(s.count, 0);
  for (uint32_t c : s.chart_of) ++size[c];
  for (size_t z : size) EXPECT_LE(z, 100u);
  EXPECT_GE(s.count, 32u);
}

}  // namespace
}  // namespace machtex
