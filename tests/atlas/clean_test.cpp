// clean_mesh: welding, degenerate and invalid triangles, adjacency that keeps non-manifold edges.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <map>
#include <set>

#include "atlas/charts.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"

namespace machtex {
namespace {

size_t count_degenerate_by_hand(const Mesh& m) {
  // Independent of clean_mesh: a triangle is degenerate when two corners share a position or
  // its double-precision cross product vanishes.
  size_t n = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const glm::dvec3 a(m.vertex(t, 0)), b(m.vertex(t, 1)), c(m.vertex(t, 2));
    if (a == b || b == c || c == a || glm::length(glm::cross(b - a, c - a)) == 0) ++n;
  }
  return n;
}

// Adjacency properties: neighbours really share the welded edge, the relation is symmetric, a
// triangle is never its own neighbour, and every pair of faces on an edge is listed.
void expect_adjacency_consistent(const CleanMesh& cm) {
  const auto& idx = cm.mesh.indices;
  const size_t n = cm.mesh.triangle_count();
  ASSERT_EQ(cm.edge_offsets.size(), 3 * n + 1);
  std::map<std::pair<uint32_t, uint32_t>, std::set<uint32_t>> faces_of_edge;
  for (uint32_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) faces_of_edge[std::minmax(idx[3 * t + k], idx[3 * t + (k + 1) % 3])].insert(t);
  for (uint32_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const auto edge = std::minmax(idx[3 * t + k], idx[3 * t + (k + 1) % 3]);
      std::set<uint32_t> listed(cm.edge_neighbours.begin() + cm.edge_offsets[3 * t + k],
                                cm.edge_neighbours.begin() + cm.edge_offsets[3 * t + k + 1]);
      EXPECT_EQ(listed.count(t), 0u);
      std::set<uint32_t> expected = faces_of_edge[edge];
      expected.erase(t);
      if (expected.size() + 1 <= kMaxEdgeFan) EXPECT_EQ(listed, expected) << "triangle " << t << " edge " << k;
      else EXPECT_TRUE(listed.empty());
    }
}

TEST(Clean, WeldsDuplicateVerticesAndKeepsEveryTriangle) {
  const Mesh s = test::sphere(2);
  auto cm = clean_mesh(test::unwelded(s));
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.welded_vertices, s.positions.size());
  EXPECT_EQ(cm->mesh.triangle_count(), s.triangle_count());
  EXPECT_EQ(cm->report.boundary_edges, 0u);  // welded shut
  EXPECT_EQ(cm->report.non_manifold_edges, 0u);
  EXPECT_EQ(cm->report.degenerate_triangles, 0u);
  expect_adjacency_consistent(*cm);
  // Every kept triangle maps back to the same corner positions in the input.
  const Mesh u = test::unwelded(s);
  for (size_t t = 0; t < cm->mesh.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(cm->mesh.vertex(t, k), u.vertex(cm->source_triangle[t], k));
}

TEST(Clean, NegativeZeroWeldsWithPositiveZero) {
  Mesh m;
  m.positions = {{0.f, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.f, -0.f, 0}, {0, -1, 0}};
  m.indices = {0, 1, 2, 3, 4, 1};
  auto cm = clean_mesh(m);
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.welded_vertices, 4u);
  EXPECT_EQ(cm->report.boundary_edges, 4u);  // the two triangles share edge 0-1
}

TEST(Clean, DropsAndCountsDegenerateTriangles) {
  const Mesh base = test::torus(24, 12);
  const Mesh m = test::with_zero_area_faces(base, 30);
  auto cm = clean_mesh(m);
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.degenerate_triangles, 30u);
  EXPECT_EQ(cm->report.degenerate_triangles, count_degenerate_by_hand(m));
  EXPECT_EQ(cm->mesh.triangle_count(), base.triangle_count());
  EXPECT_EQ(cm->report.kept_triangles(), base.triangle_count());
  for (size_t t = 0; t < cm->mesh.triangle_count(); ++t) EXPECT_GT(cm->mesh.area(t), 0.f);
  expect_adjacency_consistent(*cm);
}

TEST(Clean, InvalidIndicesAndNonFinitePositionsAreDroppedNotFatal) {
  Mesh m = test::plane_grid(2, 2);
  const size_t good = m.triangle_count();
  m.positions.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0});
  m.indices.insert(m.indices.end(), {0, 1, uint32_t(m.positions.size() - 1)});  // NaN corner
  m.indices.insert(m.indices.end(), {0, 1, 1000});                              // out of range
  auto cm = clean_mesh(m);
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.invalid_triangles, 2u);
  EXPECT_EQ(cm->mesh.triangle_count(), good);
}

TEST(Clean, EmptyAndAllDegenerateInputGiveClearErrors) {
  auto empty = clean_mesh(Mesh{});
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.message().find("no triangles"), std::string::npos) << empty.message();

  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {5, 5, 5}};
  flat.indices = {0, 1, 2, 3, 3, 3, 0, 0, 1};
  auto degenerate = clean_mesh(flat);
  ASSERT_FALSE(degenerate);
  EXPECT_NE(degenerate.message().find("degenerate"), std::string::npos) << degenerate.message();

  Mesh broken;
  broken.positions = {{0, 0, 0}};
  broken.indices = {0, 5, 7};
  auto invalid = clean_mesh(broken);
  ASSERT_FALSE(invalid);
  EXPECT_NE(invalid.message().find("missing or non-finite"), std::string::npos) << invalid.message();
}

TEST(Clean, NonManifoldEdgesKeepEveryPairOfFaces) {
  const int blades = 5;
  auto cm = clean_mesh(test::nonmanifold_fan(blades));
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.non_manifold_edges, 1u);
  expect_adjacency_consistent(*cm);
  // The fan edge: each of its triangles lists the blades - 1 others.
  size_t on_fan = 0;
  for (size_t c = 0; c < 3 * cm->mesh.triangle_count(); ++c)
    if (cm->edge_offsets[c + 1] - cm->edge_offsets[c] == uint32_t(blades - 1)) ++on_fan;
  EXPECT_EQ(on_fan, size_t(blades));
}

TEST(Clean, HugeFansAreCutInsteadOfQuadratic) {
  Mesh m;
  m.positions = {{0, 0, 0}, {0, 0, 1}};
  const int blades = 200;
  for (int b = 0; b < blades; ++b) {
    const float a = 6.2831853f * b / blades;
    m.positions.push_back({std::cos(a), std::sin(a), 0.5f});
    m.indices.insert(m.indices.end(), {0, uint32_t(2 + b), 1});
  }
  auto cm = clean_mesh(m);
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.non_manifold_edges, 1u);
  expect_adjacency_consistent(*cm);
}

TEST(Clean, CountsBoundaryAndDuplicates) {
  const int segments = 12, rings = 5;
  auto cyl = clean_mesh(test::open_cylinder(segments, rings));
  ASSERT_TRUE(cyl);
  EXPECT_EQ(cyl->report.boundary_edges, size_t(2 * segments + 2 * rings));

  const Mesh s = test::sphere(2);
  const Mesh d = test::with_duplicate_faces(s, 7);
  auto dup = clean_mesh(d);
  ASSERT_TRUE(dup);
  EXPECT_EQ(dup->report.duplicate_triangles, d.triangle_count() - s.triangle_count());
  EXPECT_EQ(dup->mesh.triangle_count(), d.triangle_count());  // kept
  expect_adjacency_consistent(*dup);
}

TEST(Clean, CorpusProperties) {
  for (const test::NamedMesh& nm : test::generated_corpus()) {
    SCOPED_TRACE(nm.name);
    auto cm = clean_mesh(nm.mesh);
    ASSERT_TRUE(cm) << cm.message();
    EXPECT_EQ(cm->report.input_triangles, nm.mesh.triangle_count());
    EXPECT_EQ(cm->report.degenerate_triangles, count_degenerate_by_hand(nm.mesh));
    EXPECT_EQ(cm->source_triangle.size(), cm->mesh.triangle_count());
    EXPECT_TRUE(std::is_sorted(cm->source_triangle.begin(), cm->source_triangle.end()));
    if (cm->mesh.triangle_count() < 20000) expect_adjacency_consistent(*cm);
  }
}

// What cleaning must find in each mesh file, generated or shared (common/test_util.h mesh_files).
struct FileCase {
  const char* file;
  size_t degenerate;
  bool usable;
  size_t boundary_edges;  // after welding
};
constexpr FileCase kFileCases[] = {
    {"degenerate_edge.obj", 1, true, 3},   // the good triangle alone
    {"zero_length_edge.obj", 1, true, 3},  // likewise
    {"zero_area_face.obj", 1, false, 0},
    {"duplicate_edge.obj", 0, true, 4},    // two triangles joined once welded
    {"double_sided.obj", 0, true, 0},      // each rim edge has a triangle of either side
    {"cube.obj", 0, true, 0},
    {"pavilion.obj", 0, true, 8},          // the roof's eaves
    {"gazebo.obj", 0, true, 8},            // likewise
};

// Reads `path` and cleans it: its degenerate triangles and boundary edges counted, or refused.
void expect_cleaned(const std::string& path, const FileCase& c) {
  SCOPED_TRACE(path);
  auto mesh = read_obj(path);
  ASSERT_TRUE(mesh) << mesh.message();
  auto cm = clean_mesh(*mesh);
  if (!c.usable) {
    ASSERT_FALSE(cm);
    EXPECT_NE(cm.message().find("degenerate"), std::string::npos) << cm.message();
    return;
  }
  ASSERT_TRUE(cm) << cm.message();
  EXPECT_EQ(cm->report.degenerate_triangles, c.degenerate);
  EXPECT_EQ(cm->report.boundary_edges, c.boundary_edges);
  expect_adjacency_consistent(*cm);
}

TEST(Clean, MeshFilesHaveTheirDefectsCounted) {
  size_t cleaned = 0;
  for (const std::string& path : test::mesh_files(test::scratch_dir() + "/meshes")) {
    const std::string name = std::filesystem::path(path).filename().string();
    const FileCase* c = std::find_if(std::begin(kFileCases), std::end(kFileCases),
                                     [&](const FileCase& f) { return name == f.file; });
    if (c == std::end(kFileCases)) continue;
    expect_cleaned(path, *c);
    ++cleaned;
  }
  // Every case generated (gazebo.obj stands for pavilion.obj), and each again from the shared data.
  const size_t cases = std::size(kFileCases) - 1;
  EXPECT_EQ(cleaned, test::shared_data().empty() ? cases : 2 * cases);
}

}  // namespace
}  // namespace machtex
