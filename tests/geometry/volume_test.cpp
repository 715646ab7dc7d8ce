// OpenVDB volumes (geometry/volume.h): level sets and fog grids meshed back closed, outward and
// near the surface they came from; grid choice by name and every error the header lists; and
// remeshing messy meshes (soup, fans, duplicates, unwelded, open sheets, the mesh files:
// broken meshes, cube, pavilion) into watertight, consistently oriented manifolds near the input.

#include <gtest/gtest.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/mesh_io.h"
#include "geometry/volume.h"

namespace machtex {
namespace {

// Every directed edge once and its reverse once: closed, two faces per edge, consistently
// oriented. Returns a description of the first violation, or "".
std::string closed_manifold_problem(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.indices[3 * t + size_t(k)], b = m.indices[3 * t + size_t((k + 1) % 3)];
      if (a == b) return "triangle " + std::to_string(t) + " repeats a vertex";
      ++directed[{a, b}];
    }
  for (const auto& [e, n] : directed) {
    if (n != 1) return "directed edge used " + std::to_string(n) + " times";
    auto r = directed.find({e.second, e.first});
    if (r == directed.end()) return "edge without a twin (open or inconsistently oriented)";
  }
  return "";
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const glm::dvec3 a(m.vertex(t, 0)), b(m.vertex(t, 1)), c(m.vertex(t, 2));
    v += glm::dot(a, glm::cross(b, c)) / 6.0;
  }
  return v;
}

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
float point_triangle_distance(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return glm::length(ap);
  const glm::vec3 bp = p - b;
  const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return glm::length(bp);
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return glm::length(p - (a + ab * (d1 / (d1 - d3))));
  const glm::vec3 cp = p - c;
  const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return glm::length(cp);
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return glm::length(p - (a + ac * (d2 / (d2 - d6))));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return glm::length(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const float denom = 1.f / (va + vb + vc);
  return glm::length(p - (a + ab * (vb * denom) + ac * (vc * denom)));
}

// The largest distance from any vertex of `from` to the surface `to` (brute force).
float max_distance(const Mesh& from, const Mesh& to) {
  float worst = 0;
  for (const glm::vec3& p : from.positions) {
    float best = 1e30f;
    for (size_t t = 0; t < to.triangle_count() && best > 0; ++t)
      best = std::min(best, point_triangle_distance(p, to.vertex(t, 0), to.vertex(t, 1), to.vertex(t, 2)));
    worst = std::max(worst, best);
  }
  return worst;
}

void expect_sphere(const Mesh& m, float radius, float tolerance) {
  ASSERT_GT(m.triangle_count(), 100u);
  EXPECT_EQ(closed_manifold_problem(m), "");
  for (const glm::vec3& p : m.positions) {
    EXPECT_NEAR(glm::length(p), radius, tolerance);
    if (std::abs(glm::length(p) - radius) > tolerance) break;
  }
  const double v = signed_volume(m);
  EXPECT_GT(v, 0) << "outward, counter-clockwise from outside";
  EXPECT_NEAR(v, 4.0 / 3.0 * M_PI * radius * radius * radius, 0.05 * v);
}

// ---- meshing .vdb files -----------------------------------------------------------------------

TEST(Volume, LevelSetOfASphereMeshesBackClosedOutwardAndWithinAVoxel) {
  const std::string path = test::scratch_dir() + "/sphere.vdb";
  const float h = 0.05f;
  ASSERT_TRUE(write_level_set(path, test::sphere(4, 1.f), h).is_ok());
  VolumeReport rep;
  auto m = mesh_volume_file(path, {}, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  expect_sphere(*m, 1.f, h);
  EXPECT_EQ(rep.grid, "surface");
  EXPECT_TRUE(rep.level_set);
  EXPECT_FLOAT_EQ(rep.iso, 0.f);
  EXPECT_NEAR(rep.voxel_size, h, 1e-7);
  EXPECT_GT(rep.active_voxels, 0u);
  EXPECT_EQ(rep.triangles, m->triangle_count());
}

TEST(Volume, AdaptivityKeepsTheSurfaceClosedWithFewerTriangles) {
  const std::string path = test::scratch_dir() + "/sphere.vdb";
  ASSERT_TRUE(write_level_set(path, test::sphere(4, 1.f), 0.04f, "ball").is_ok());
  VolumeMeshOptions o;
  o.grid = "ball";
  auto uniform = mesh_volume_file(path, o);
  o.adaptivity = 0.5f;
  auto adaptive = mesh_volume_file(path, o);
  ASSERT_TRUE(uniform.is_ok() && adaptive.is_ok()) << uniform.message() << adaptive.message();
  EXPECT_LT(adaptive->triangle_count(), uniform->triangle_count());
  EXPECT_GT(signed_volume(*adaptive), 0);
}

// A file with a fog ball ("density", 1 inside a sphere of radius 1 m, ramping to 0 over 0.2 m),
// a level-set sphere ("surface", radius 0.5 m, centre (3, 0, 0)), an int grid and an empty one.
std::string write_test_grids() {
  openvdb::initialize();
  const std::string path = test::scratch_dir() + "/grids.vdb";
  const double h = 0.04;
  auto fog = openvdb::FloatGrid::create(0.f);
  fog->setTransform(openvdb::math::Transform::createLinearTransform(h));
  fog->setName("density");
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  auto acc = fog->getAccessor();
  const int n = int(std::ceil(1.3 / h));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const double r = h * std::sqrt(double(i * i + j * j + k * k));
        const double d = std::clamp((1.1 - r) / 0.2, 0.0, 1.0);  // 0.5 at r = 1
        if (d > 0) acc.setValue(openvdb::Coord(i, j, k), float(d));
      }
  auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.5f, openvdb::Vec3f(3, 0, 0), 0.02f);
  ls->setName("surface");
  auto labels = openvdb::Int32Grid::create(0);
  labels->setName("labels");
  labels->tree().setValue(openvdb::Coord(1, 2, 3), 7);
  auto empty = openvdb::FloatGrid::create(0.f);
  empty->setName("empty");
  openvdb::io::File(path).write({fog, ls, labels, empty});
  return path;
}

TEST(Volume, FogGridMeshedAtItsIsoValueIsClosedAndOutward) {
  const std::string path = write_test_grids();
  VolumeMeshOptions o;
  o.grid = "density";
  o.iso = 0.5f;
  VolumeReport rep;
  auto m = mesh_volume_file(path, o, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  expect_sphere(*m, 1.f, 0.04f);
  EXPECT_FALSE(rep.level_set);
  EXPECT_FLOAT_EQ(rep.iso, 0.5f);
}

TEST(Volume, GridsAreChosenByNameOrTheFirstLevelSet) {
  const std::string path = write_test_grids();
  VolumeReport rep;
  auto by_default = mesh_volume_file(path, {}, &rep);
  ASSERT_TRUE(by_default.is_ok()) << by_default.message();
  EXPECT_EQ(rep.grid, "surface") << "several float grids: the level set";
  const Bounds3 b = bounds(*by_default);
  EXPECT_NEAR(0.5f * (b.min.x + b.max.x), 3.f, 0.02f);
  EXPECT_NEAR(b.extent().x, 1.f, 0.04f);
  VolumeMeshOptions o;
  o.grid = "surface";
  auto named = mesh_volume_file(path, o, &rep);
  ASSERT_TRUE(named.is_ok()) << named.message();
  EXPECT_EQ(named->positions, by_default->positions);
  EXPECT_GT(signed_volume(*named), 0);
}

void expect_volume_error(const std::string& path, const VolumeMeshOptions& o, std::initializer_list<const char*> parts) {
  auto m = mesh_volume_file(path, o);
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.message().find(path), std::string::npos) << m.message();
  for (const char* p : parts) EXPECT_NE(m.message().find(p), std::string::npos) << m.message();
}

TEST(Volume, Errors) {
  const std::string path = write_test_grids();
  VolumeMeshOptions o;
  o.grid = "density";
  expect_volume_error(path, o, {"grid 'density'", "fog", "iso"});
  o.grid = "nope";
  expect_volume_error(path, o, {"no grid named 'nope'", "'density'", "'surface'", "'labels'"});
  o.grid = "labels";
  expect_volume_error(path, o, {"grid 'labels'", "int32", "not float"});
  o.grid = "empty";
  o.iso = 0.5f;
  expect_volume_error(path, o, {"grid 'empty'", "empty"});
  o.grid = "density";
  o.iso = 5.f;
  expect_volume_error(path, o, {"no surface at iso 5", "range from 0", "to 1"});
  const std::string dir = test::scratch_dir();
  std::ofstream(dir + "/text.vdb") << "this is not a volume\n";
  expect_volume_error(dir + "/text.vdb", {}, {"not a readable VDB file"});
  expect_volume_error(dir + "/absent.vdb", {}, {"no such file"});
}

// ---- remeshing ----------------------------------------------------------------------------------

void expect_watertight_near(const Mesh& input, const Mesh& out, float h, float near_voxels) {
  ASSERT_GT(out.triangle_count(), 0u);
  EXPECT_EQ(closed_manifold_problem(out), "");
  EXPECT_GT(signed_volume(out), 0);
  EXPECT_LE(max_distance(out, input), near_voxels * h) << "output near the input";
  EXPECT_LE(max_distance(input, out), near_voxels * h) << "input covered by the output";
}

TEST(Remesh, SphereComesBackWithinOneAndAHalfVoxels) {
  const float h = 0.05f;
  RemeshOptions o;
  o.voxel_size = h;
  RemeshReport rep;
  auto m = remesh(test::sphere(3, 1.f), o, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  expect_sphere(*m, 1.f, 1.5f * h);
  EXPECT_EQ(rep.input_triangles, 1280u);
  EXPECT_EQ(rep.triangles, m->triangle_count());
  EXPECT_GT(rep.active_voxels, 0u);
}

TEST(Remesh, DuplicatedAndUnweldedClosedMeshesStayOnTheirSurface) {
  const float h = 0.05f;
  RemeshOptions o;
  o.voxel_size = h;
  for (const Mesh& messy : {test::with_duplicate_faces(test::sphere(3), 3), test::unwelded(test::sphere(3)),
                            test::with_zero_area_faces(test::sphere(3))}) {
    auto m = remesh(messy, o);
    ASSERT_TRUE(m.is_ok()) << m.message();
    expect_sphere(*m, 1.f, 1.5f * h);
  }
}

TEST(Remesh, MessyMeshesBecomeWatertightManifolds) {
  struct Case {
    const char* name;
    Mesh mesh;
    float h;
  };
  const Case cases[] = {
      {"soup", test::triangle_soup(150), 0.08f},
      {"fan", test::nonmanifold_fan(5), 0.04f},
      {"open cylinder", test::open_cylinder(), 0.05f},
      {"unwelded torus", test::unwelded(test::torus()), 0.04f},
      {"bumpy blob with duplicates", test::with_duplicate_faces(test::bumpy_blob(3)), 0.04f},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    RemeshOptions o;
    o.voxel_size = c.h;
    auto m = remesh(c.mesh, o);
    ASSERT_TRUE(m.is_ok()) << m.message();
    // Open sheets come back as a shell about a voxel thick on each side.
    expect_watertight_near(c.mesh, *m, c.h, 2.5f);
  }
}

TEST(Remesh, SmoothingKeepsItWatertight) {
  RemeshOptions o;
  o.voxel_size = 0.04f;
  o.smooth_iterations = 4;
  auto m = remesh(test::bumpy_blob(3), o);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_EQ(closed_manifold_problem(*m), "");
  EXPECT_GT(signed_volume(*m), 0);
}

// A unit box of 10 x 10 quads per side with a 0.2 m square hole in its top.
Mesh box_with_hole() {
  Mesh m;
  const int n = 10;
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {a, b, c, d});
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          if (axis == 2 && side == 1 && (i == 4 || i == 5) && (j == 4 || j == 5)) continue;
          auto p = [&](int u, int v) {
            glm::vec3 q;
            q[axis] = float(side);
            q[(axis + 1) % 3] = float(u) / n;
            q[(axis + 2) % 3] = float(v) / n;
            return q;
          };
          if (side) quad(p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
          else quad(p(i, j), p(i, j + 1), p(i + 1, j + 1), p(i + 1, j));
        }
  return m;
}

// DISABLED, open issue: the close works as far as the dilation goes, but the enclosed cavity of
// the shell does not become solid (fill_cavities flips voxels, yet the meshed volume stays ~0.4
// instead of ~1.16). See the hand-over note; enable once fill_cavities is fixed.
TEST(Remesh, CloseRadiusFillsAHoleThatTheVoxelSizeAloneDoesNot) {
  const Mesh box = box_with_hole();
  RemeshOptions o;
  o.voxel_size = 0.025f;  // the hole is 8 voxels wide
  auto open = remesh(box, o);
  ASSERT_TRUE(open.is_ok()) << open.message();
  EXPECT_EQ(closed_manifold_problem(*open), "");
  // Through the hole, the inside of the box is outside: only a thin shell of volume remains.
  EXPECT_LT(signed_volume(*open), 0.5);
  o.close_radius = 0.15f;
  auto closed = remesh(box, o);
  ASSERT_TRUE(closed.is_ok()) << closed.message();
  EXPECT_EQ(closed_manifold_problem(*closed), "");
  // Hole closed, the enclosed cavity filled: a solid box a shell's thickness larger.
  EXPECT_NEAR(signed_volume(*closed), 1.0, 0.25);
}

TEST(Remesh, MeshFilesBecomeClosedManifoldsNearTheInput) {
  const std::vector<std::string> files = test::mesh_files(test::scratch_dir() + "/meshes");
  size_t meshed = 0, unusable = 0;
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    auto in = read_mesh(path);
    ASSERT_TRUE(in.is_ok()) << in.message();
    const Bounds3 b = bounds(*in);
    RemeshOptions o;
    o.voxel_size = glm::length(b.extent()) / 64.f;
    auto m = remesh(*in, o);
    if (std::filesystem::path(path).filename() == "zero_area_face.obj") {  // nothing but collinear corners
      ASSERT_FALSE(m.is_ok());
      EXPECT_NE(m.message().find("no usable triangle"), std::string::npos) << m.message();
      ++unusable;
      continue;
    }
    ASSERT_TRUE(m.is_ok()) << m.message();
    EXPECT_GT(m->triangle_count(), 0u);
    EXPECT_EQ(closed_manifold_problem(*m), "");
    EXPECT_GT(signed_volume(*m), 0);
    EXPECT_LE(max_distance(*m, *in), 2.5f * o.voxel_size);
    ++meshed;
  }
  EXPECT_EQ(unusable, test::shared_data().empty() ? 1u : 2u);
  EXPECT_GE(meshed, 6u);
}

TEST(Remesh, Errors) {
  RemeshOptions o;
  auto zero = remesh(test::sphere(2), o);
  ASSERT_FALSE(zero.is_ok());
  EXPECT_NE(zero.message().find("voxel size must be > 0"), std::string::npos) << zero.message();
  o.voxel_size = 0.1f;
  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.indices = {0, 1, 2, 0, 0, 1};
  auto degenerate = remesh(flat, o);
  ASSERT_FALSE(degenerate.is_ok());
  EXPECT_NE(degenerate.message().find("no usable triangle"), std::string::npos) << degenerate.message();
  o.voxel_size = 1e-4f;  // a 1 m sphere at 0.1 mm: billions of band voxels
  auto huge = remesh(test::sphere(2), o);
  ASSERT_FALSE(huge.is_ok());
  EXPECT_NE(huge.message().find("narrow-band voxels"), std::string::npos) << huge.message();
  EXPECT_NE(huge.message().find("use a voxel size of at least"), std::string::npos) << huge.message();
  EXPECT_FALSE(write_level_set(test::scratch_dir() + "/x.vdb", flat, 0.1f).is_ok());
}

// surface_voxels: a plane through voxel centres gives exactly one layer; on a sphere every voxel
// holds its surface point, that point is on the mesh, and no point of the surface is far from a
// voxel; an oblique plane's voxels are those within h / (2 n_z) of it; bad input is refused.
TEST(SurfaceVoxels, APlaneThroughTheCentresIsOneLayer) {
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.indices = {0, 1, 2, 0, 2, 3};
  auto v = surface_voxels(m, 0.1f);
  ASSERT_TRUE(v) << v.message();
  ASSERT_EQ(v->size(), 21u * 21u);  // centres -1.0, -0.9, ..., 1.0 on x and y, z = 0
  for (const SurfaceVoxel& s : *v) {
    EXPECT_EQ(s.z, 0);
    EXPECT_LE(std::abs(s.x), 10);
    EXPECT_NEAR(s.point.x, 0.1f * float(s.x), 1e-5f);
    EXPECT_EQ(s.point.z, 0.f);
  }
  for (size_t i = 1; i < v->size(); ++i)
    EXPECT_LT(std::make_tuple((*v)[i - 1].z, (*v)[i - 1].y, (*v)[i - 1].x), std::make_tuple((*v)[i].z, (*v)[i].y, (*v)[i].x));
}

// A surface voxel's point lies in its cube (centred on h * (x, y, z), half-open).
void expect_point_in_its_voxel(const SurfaceVoxel& s, float h) {
  const glm::vec3 c = h * glm::vec3(s.x, s.y, s.z);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(s.point[k] - c[k], -0.5f * h - 1e-6f) << s.x << "," << s.y << "," << s.z;
    EXPECT_LT(s.point[k] - c[k], 0.5f * h + 1e-6f) << s.x << "," << s.y << "," << s.z;
  }
}

TEST(SurfaceVoxels, OnASphereEachVoxelHoldsItsSurfacePoint) {
  const float h = 0.05f;
  const Mesh m = test::sphere(4, 1.f);
  auto v = surface_voxels(m, h);
  ASSERT_TRUE(v) << v.message();
  std::set<std::tuple<int, int, int>> cells;
  for (const SurfaceVoxel& s : *v) {
    expect_point_in_its_voxel(s, h);
    EXPECT_NEAR(glm::length(s.point), 1.f, 0.02f);  // on the polygonal sphere
    ASSERT_LT(s.triangle, m.triangle_count());
    cells.insert({s.x, s.y, s.z});
  }
  EXPECT_EQ(cells.size(), v->size());
  const double per_area = double(v->size()) * h * h / (4.0 * M_PI);
  std::printf("sphere r = 1 m at %.2f m: %zu voxels, %.2f per voxel_size^2 of surface\n", h, v->size(), per_area);
  EXPECT_GT(per_area, 1.0);
  EXPECT_LT(per_area, 1.8);
  // No hole: every vertex of the mesh is within one voxel diagonal of a voxel's centre.
  for (const glm::vec3& p : m.positions) {
    const glm::ivec3 c(glm::round(p / h));
    bool near = false;
    for (int dz = -1; dz <= 1 && !near; ++dz)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dx = -1; dx <= 1 && !near; ++dx) near = cells.count({c.x + dx, c.y + dy, c.z + dz}) > 0;
    EXPECT_TRUE(near) << p.x << "," << p.y << "," << p.z;
  }
}

TEST(SurfaceVoxels, AnObliquePlaneHoldsItsCentresWithinHalfAVoxelOverNz) {
  // z = a x + b y + 0.013 (slopes whose multiples of the voxel size do not repeat, so that the
  // plane crosses the columns at every phase): a voxel holds its foot point when its centre lies
  // within h / (2 n_z) of the plane (n_z the dominant component of the unit normal), so a column
  // of voxels along z holds one or two, 1 / n_z^2 = 1 + a^2 + b^2 on average.
  Mesh m;
  for (glm::vec2 p : {glm::vec2(-1, -1), glm::vec2(1, -1), glm::vec2(1, 1), glm::vec2(-1, 1)})
    m.positions.push_back({p.x, p.y, 0.31415f * p.x + 0.21828f * p.y + 0.013f});
  m.indices = {0, 1, 2, 0, 2, 3};
  const float h = 0.02f;
  auto v = surface_voxels(m, h);
  ASSERT_TRUE(v) << v.message();
  const glm::vec3 n = glm::normalize(glm::vec3(-0.31415f, -0.21828f, 1.f));
  std::map<std::pair<int, int>, int> per_column;
  for (const SurfaceVoxel& s : *v) {
    if (std::abs(s.x) > 40 || std::abs(s.y) > 40) continue;  // away from the edges
    ++per_column[{s.x, s.y}];
    const glm::vec3 c = h * glm::vec3(s.x, s.y, s.z);
    EXPECT_LT(std::abs(glm::dot(c - glm::vec3(0, 0, 0.013f), n)), 0.5f * h / n.z + 1e-5f);
  }
  EXPECT_EQ(per_column.size(), 81u * 81u);
  double total = 0;
  for (const auto& [column, count] : per_column) {
    EXPECT_TRUE(count == 1 || count == 2) << column.first << "," << column.second << ": " << count;
    total += count;
  }
  EXPECT_NEAR(total / double(per_column.size()), 1.0 / double(n.z * n.z), 0.02);
}

TEST(SurfaceVoxels, BadInputIsRefusedWithOneLine) {
  const Mesh m = test::sphere(2, 1.f);
  for (float h : {0.f, -1.f, std::nanf("")}) {
    auto v = surface_voxels(m, h);
    ASSERT_FALSE(v);
    EXPECT_NE(v.message().find("voxel size"), std::string::npos) << v.message();
  }
  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.indices = {0, 1, 2};
  auto none = surface_voxels(flat, 0.1f);
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("no usable triangle"), std::string::npos) << none.message();
  auto big = surface_voxels(m, 1e-4f, 1'000'000);
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("would fit"), std::string::npos) << big.message();
  EXPECT_EQ(big.message().find('\n'), std::string::npos);
}

// An analytic sphere's level set read without a mesh (level_set_surface_voxels): each voxel holds
// its surface point on the sphere, with the radial normal, and the voxels are those a fine mesh of
// the same sphere gives.
TEST(SurfaceVoxels, ALevelSetGivesItsSurfacesVoxelsWithoutAMesh) {
  openvdb::initialize();
  const std::string path = test::scratch_dir() + "/ball.vdb";
  const openvdb::Vec3f centre(0.13f, -0.07f, 0.02f);
  auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.5f, centre, 0.01f);  // band +-3 voxels
  ls->setName("ball");
  openvdb::io::File(path).write({ls});
  const float h = 0.012f;
  auto v = level_set_surface_voxels(path, {}, h);
  ASSERT_TRUE(v) << v.message();
  const glm::vec3 o(centre.x(), centre.y(), centre.z());
  std::set<std::tuple<int, int, int>> cells;
  for (const SurfaceVoxel& s : *v) {
    expect_point_in_its_voxel(s, h);
    EXPECT_NEAR(glm::length(s.point - o), 0.5f, 0.001f);
    EXPECT_GT(glm::dot(s.normal, glm::normalize(s.point - o)), 0.999f);
    cells.insert({s.x, s.y, s.z});
  }
  EXPECT_EQ(cells.size(), v->size());
  for (size_t i = 1; i < v->size(); ++i)
    ASSERT_LT(std::make_tuple((*v)[i - 1].z, (*v)[i - 1].y, (*v)[i - 1].x), std::make_tuple((*v)[i].z, (*v)[i].y, (*v)[i].x));
  // The same voxels as a fine mesh of the sphere (its polygons within 0.3 mm of it), but where
  // the two surfaces put a voxel's nearest point either side of its border.
  Mesh ball = test::sphere(6, 0.5f);
  for (glm::vec3& p : ball.positions) p += o;
  auto from_mesh = surface_voxels(ball, h);
  ASSERT_TRUE(from_mesh) << from_mesh.message();
  size_t both = 0;
  for (const SurfaceVoxel& s : *from_mesh) both += cells.count({s.x, s.y, s.z});
  const double jaccard = double(both) / double(v->size() + from_mesh->size() - both);
  std::printf("sphere r = 0.5 m at %.3f m: level set %zu voxels, mesh %zu, Jaccard %.3f\n", h, v->size(),
              from_mesh->size(), jaccard);
  EXPECT_GT(jaccard, 0.9);
}

TEST(SurfaceVoxels, LevelSetErrorsAreOneLine) {
  const std::string grids = write_test_grids();  // "surface": level set at 0.02 m, band +-0.06 m
  auto expect_error = [](const Result<std::vector<SurfaceVoxel>>& r, const std::string& needle) {
    ASSERT_FALSE(r);
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
    EXPECT_EQ(r.message().find('\n'), std::string::npos);
  };
  VolumeMeshOptions fog;
  fog.grid = "density";
  expect_error(level_set_surface_voxels(grids, fog, 0.02f), "is not a level set");
  VolumeMeshOptions surface;
  surface.grid = "surface";
  expect_error(level_set_surface_voxels(grids, surface, 0.1f), "narrow band");
  expect_error(level_set_surface_voxels(grids, surface, 0.f), "voxel size must be > 0");
  expect_error(level_set_surface_voxels(grids, surface, 0.02f, 100), "exceed the budget");
  expect_error(level_set_surface_voxels(grids + ".missing.vdb", surface, 0.02f), "no such file");
  VolumeMeshOptions missing;
  missing.grid = "nope";
  expect_error(level_set_surface_voxels(grids, missing, 0.02f), "no grid named 'nope'");
  auto ok = level_set_surface_voxels(grids, surface, 0.02f);
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_GT(ok->size(), 1000u);
}

}  // namespace
}  // namespace machtex
