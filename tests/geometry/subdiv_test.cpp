// Subdivision cages (geometry/subdiv.h): Catmull-Clark and Loop refinement, creases and
// corners from tags and from the crease angle, face-varying UVs that follow the surface from
// level to level, the OBJ cage reader, and every bad input giving one clear message.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "geometry/subdiv.h"

namespace machtex {
namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// UV layouts for the cube cage [-0.5, 0.5]^3.
enum CubeFace { kNegX, kPosX, kNegY, kPosY, kNegZ, kPosZ };
enum class CubeUvs {
  none,
  // The cross unfolding: a strip -Y, +X, +Y, -X around the z axis (s = 0..4, t = z + 0.5),
  // with +Z above and -Z below the -Y face, cells 1/4 of the atlas. The UVs are one affine map
  // of the unfolded plane, and every interior UV vertex is regular.
  cross,
  // Two hexagonal charts, each the three faces around one cube corner ((+,+,+) and (-,-,-)) as
  // three 120-degree rhombi around that corner: the corner is an interior UV vertex of valence
  // 3, so the refined UVs are not affine and face-varying smoothing matters.
  hexagons,
};
glm::vec2 cross_uv(CubeFace face, const glm::vec3& q) {
  const glm::vec3 p = q + glm::vec3(0.5f);  // 0..1
  float s = 0, t = 0;
  switch (face) {
    case kNegY: s = p.x; t = p.z; break;
    case kPosX: s = 1 + p.y; t = p.z; break;
    case kPosY: s = 2 + (1 - p.x); t = p.z; break;
    case kNegX: s = 3 + (1 - p.y); t = p.z; break;
    case kPosZ: s = p.x; t = 1 + p.y; break;
    case kNegZ: s = p.x; t = -p.y; break;
  }
  return {s / 4.f, (2.f - t) / 4.f};  // top-left origin, v grows downward
}
glm::vec2 hexagon_uv(CubeFace face, const glm::vec3& q) {
  const bool positive = face == kPosX || face == kPosY || face == kPosZ;
  const glm::vec2 centre(positive ? 0.25f : 0.75f, 0.5f);
  const float r = 0.24f;
  // Directions of the three cube edges leaving the chart's corner: 0, 120 and 240 degrees.
  const glm::vec2 h[3] = {{r, 0.f}, {-0.5f * r, 0.8660254f * r}, {-0.5f * r, -0.8660254f * r}};
  // Distance from the chart's corner along x, y, z (0..1).
  const glm::vec3 d = positive ? glm::vec3(0.5f) - q : q + glm::vec3(0.5f);
  switch (face) {
    case kPosX: case kNegX: return centre + d.y * h[1] + d.z * h[2];
    case kPosY: case kNegY: return centre + d.x * h[0] + d.z * h[2];
    default: return centre + d.x * h[0] + d.y * h[1];
  }
}

// A cube cage of side 1 around the origin, each face an n x n grid of quads, counter-clockwise
// seen from outside; vertices welded.
SubdivCage cube_cage(int n = 1, CubeUvs uvs = CubeUvs::none) {
  SubdivCage cage;
  std::map<std::tuple<int, int, int>, int> vertex_of;
  std::map<std::tuple<int, float, float>, int> uv_of;  // (vertex, uv) -> face-varying value
  auto vertex = [&](const glm::vec3& p) {
    const auto key = std::make_tuple(int(std::lround(p.x * 1000)), int(std::lround(p.y * 1000)), int(std::lround(p.z * 1000)));
    auto it = vertex_of.find(key);
    if (it != vertex_of.end()) return it->second;
    cage.positions.push_back(p);
    return vertex_of[key] = int(cage.positions.size()) - 1;
  };
  struct Frame { CubeFace face; glm::vec3 origin, du, dv; };  // du x dv points outward
  const Frame frames[6] = {
      {kNegZ, {-0.5f, -0.5f, -0.5f}, {0, 1, 0}, {1, 0, 0}}, {kPosZ, {-0.5f, -0.5f, 0.5f}, {1, 0, 0}, {0, 1, 0}},
      {kNegY, {-0.5f, -0.5f, -0.5f}, {1, 0, 0}, {0, 0, 1}}, {kPosY, {-0.5f, 0.5f, -0.5f}, {0, 0, 1}, {1, 0, 0}},
      {kNegX, {-0.5f, -0.5f, -0.5f}, {0, 0, 1}, {0, 1, 0}}, {kPosX, {0.5f, -0.5f, -0.5f}, {0, 1, 0}, {0, 0, 1}},
  };
  for (const Frame& fr : frames)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int ci[4] = {i, i + 1, i + 1, i}, cj[4] = {j, j, j + 1, j + 1};
        cage.face_sizes.push_back(4);
        for (int k = 0; k < 4; ++k) {
          const glm::vec3 p = fr.origin + fr.du * (float(ci[k]) / float(n)) + fr.dv * (float(cj[k]) / float(n));
          const int v = vertex(p);
          cage.face_vertices.push_back(v);
          if (uvs != CubeUvs::none) {
            const glm::vec2 t = uvs == CubeUvs::cross ? cross_uv(fr.face, p) : hexagon_uv(fr.face, p);
            const auto key = std::make_tuple(v, t.x, t.y);
            auto it = uv_of.find(key);
            if (it == uv_of.end()) {
              cage.uvs.push_back(t);
              it = uv_of.emplace(key, int(cage.uvs.size()) - 1).first;
            }
            cage.face_uvs.push_back(it->second);
          }
        }
      }
  return cage;
}

SubdivCage tetrahedron() {
  SubdivCage c;
  c.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  c.face_sizes = {3, 3, 3, 3};
  c.face_vertices = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  return c;
}

SubdivCage octahedron() {
  SubdivCage c;
  c.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  c.face_sizes.assign(8, 3);
  c.face_vertices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  return c;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    v += glm::dot(glm::dvec3(m.vertex(t, 0)), glm::cross(glm::dvec3(m.vertex(t, 1)), glm::dvec3(m.vertex(t, 2)))) / 6.0;
  return v;
}

// Every directed edge appears once and its reverse once, after welding vertices by position:
// closed and consistently oriented.
::testing::AssertionResult closed_and_oriented(const Mesh& m) {
  std::map<std::tuple<int, int, int>, int> weld;
  std::vector<int> id(m.vertex_count());
  for (size_t i = 0; i < m.vertex_count(); ++i) {
    const glm::vec3& p = m.positions[i];
    const auto key = std::make_tuple(int(std::lround(p.x * 1e5)), int(std::lround(p.y * 1e5)), int(std::lround(p.z * 1e5)));
    id[i] = weld.emplace(key, int(weld.size())).first->second;
  }
  std::map<std::pair<int, int>, int> directed;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) ++directed[{id[m.indices[3 * t + k]], id[m.indices[3 * t + (k + 1) % 3]]}];
  for (const auto& [e, count] : directed) {
    if (count != 1) return ::testing::AssertionFailure() << "edge " << e.first << "-" << e.second << " used " << count << " times";
    auto r = directed.find({e.second, e.first});
    if (r == directed.end() || r->second != 1)
      return ::testing::AssertionFailure() << "edge " << e.first << "-" << e.second << " has no opposite";
  }
  return ::testing::AssertionSuccess();
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = test::scratch_dir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kCubeObj =
    "# unit cube cage, faces counter-clockwise seen from outside\n"
    "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv -0.5 0.5 -0.5\nv 0.5 0.5 -0.5\n"
    "v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv -0.5 0.5 0.5\nv 0.5 0.5 0.5\n"
    "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";

// ---------------------------------------------------------------------------------------------

TEST(Subdiv, CatmullClarkCubeCountsClosedOutwardAndConverging) {
  const SubdivCage cage = cube_cage();
  double previous_limit = 0, previous_control = 1e9;
  for (int level = 0; level <= 5; ++level) {
    SubdivOptions o;
    o.level = level;
    SubdivReport rep;
    auto limit = refine_cage(cage, o, &rep);
    ASSERT_TRUE(limit.is_ok()) << limit.message();
    EXPECT_EQ(limit->triangle_count(), size_t(6 * std::pow(4, level) * 2)) << "level " << level;
    EXPECT_EQ(rep.triangles, limit->triangle_count());
    EXPECT_EQ(rep.cage_faces, 6u);
    EXPECT_TRUE(validate(*limit, "cube").is_ok());
    EXPECT_TRUE(closed_and_oriented(*limit)) << "level " << level;
    o.limit = false;
    auto control = refine_cage(cage, o);
    ASSERT_TRUE(control.is_ok()) << control.message();
    EXPECT_TRUE(closed_and_oriented(*control));
    // Vertices on the (convex) limit surface: inscribed polyhedra grow with the level; the
    // refined control meshes cut corners and shrink toward it. Both are outward facing.
    const double vl = signed_volume(*limit), vc = signed_volume(*control);
    EXPECT_GT(vl, 0.0);
    EXPECT_GT(vl, previous_limit) << "level " << level;
    EXPECT_LT(vc, previous_control) << "level " << level;
    EXPECT_LT(vl, vc + 1e-6);
    previous_limit = vl;
    previous_control = vc;
  }
  EXPECT_LT(previous_control - previous_limit, 0.01 * previous_limit) << "levels converge to one volume";
}

TEST(Subdiv, CubeLimitMatchesTheClosedFormLimitPoints) {
  // Independent values from the Catmull-Clark rules (one step by hand, then the limit mask
  // (n^2 v + 4 sum(e) + sum(f)) / (n (n + 5)) of Halstead et al. 1993): a cube corner's limit
  // point is (±1/4, ±1/4, ±1/4), radius 0.4330; a face centre's is at 0.41975 (= 15.111/36)
  // from the centre. Everything else lies between the inscribed and the cage's bounds.
  SubdivOptions o;
  o.level = 4;
  auto m = refine_cage(cube_cage(), o);
  ASSERT_TRUE(m.is_ok()) << m.message();
  int corners = 0, centres = 0;
  float rmin = 1e9f, rmax = 0;
  for (const glm::vec3& p : m->positions) {
    const float r = glm::length(p);
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    const glm::vec3 a = glm::abs(p);
    if (glm::all(glm::lessThan(glm::abs(a - glm::vec3(0.25f)), glm::vec3(1e-5f)))) ++corners;
    for (int axis = 0; axis < 3; ++axis)
      if (std::abs(a[axis] - 15.1111111f / 36.f) < 1e-5f && std::abs(a[(axis + 1) % 3]) < 1e-6f &&
          std::abs(a[(axis + 2) % 3]) < 1e-6f)
        ++centres;
  }
  EXPECT_EQ(corners, 8);
  EXPECT_EQ(centres, 6);
  EXPECT_GE(rmin, 0.4197f - 1e-4f);
  EXPECT_LE(rmax, 0.4331f + 1e-4f);
  // Limit normals point away from the centre on this convex shape.
  ASSERT_TRUE(m->has_normals());
  for (size_t i = 0; i < m->vertex_count(); ++i) EXPECT_GT(glm::dot(m->normals[i], m->positions[i]), 0.9f * glm::length(m->positions[i]));
}

TEST(Subdiv, LimitNormalsAreTheSurfaceNormals) {
  // Level-2 limit points are also level-7 vertices (same (face, u, v), same limit point); the
  // level-7 mesh's area-weighted facet normals there approximate the true normal closely, and
  // the level-2 normals (the limit tangents' cross product) must agree with them. Cage: the cube with one sharp corner, so nothing is symmetric.
  SubdivCage c = cube_cage();
  c.corners.push_back({0, 10.f});
  c.creases.push_back({6, 7, 1.5f});
  SubdivOptions o;
  o.level = 2;
  auto coarse = refine_cage(c, o);
  o.level = 7;
  auto fine = refine_cage(c, o);
  ASSERT_TRUE(coarse.is_ok() && fine.is_ok());
  // Area-weighted facet normals of the level-7 mesh, computed here, per position.
  std::map<std::tuple<long, long, long>, glm::vec3> normal_at;
  auto key = [](const glm::vec3& p) { return std::make_tuple(std::lround(p.x * 1e5), std::lround(p.y * 1e5), std::lround(p.z * 1e5)); };
  for (size_t t = 0; t < fine->triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) normal_at[key(fine->vertex(t, k))] += fine->face_normal(t);
  for (auto& [p, n] : normal_at) n = glm::normalize(n);
  size_t compared = 0;
  float worst = 0;
  for (size_t i = 0; i < coarse->vertex_count(); ++i) {
    auto it = normal_at.find(key(coarse->positions[i]));
    ASSERT_NE(it, normal_at.end()) << "level-2 limit points are level-7 limit points";
    if (glm::distance(coarse->positions[i], c.positions[0]) < 1e-4f) continue;  // the sharp corner has no one normal
    worst = std::max(worst, glm::length(coarse->normals[i] - it->second));
    ++compared;
  }
  // The level-2 mesh's own facet normals, for comparison: the limit normals must beat them.
  std::map<std::tuple<long, long, long>, glm::vec3> facet_at;
  for (size_t t = 0; t < coarse->triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) facet_at[key(coarse->vertex(t, k))] += coarse->face_normal(t);
  float worst_facet = 0;
  for (size_t i = 0; i < coarse->vertex_count(); ++i) {
    if (glm::distance(coarse->positions[i], c.positions[0]) < 1e-4f) continue;
    const glm::vec3 p = coarse->positions[i];
    worst_facet = std::max(worst_facet, glm::length(glm::normalize(facet_at[key(p)]) - normal_at[key(p)]));
  }
  std::printf("normal error at level 2: limit normals %.4f, facet averages %.4f\n", worst, worst_facet);
  EXPECT_EQ(compared, coarse->vertex_count() - 1);
  EXPECT_LT(worst, 0.02f);
  EXPECT_LT(worst, 0.5f * worst_facet);
}

TEST(Subdiv, NonQuadCageRefinesToQuads) {
  // A square pyramid: 4 triangles and a quad; Catmull-Clark makes an n-gon into n quads.
  SubdivCage c;
  c.positions = {{0, 0, 1}, {-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  c.face_sizes = {3, 3, 3, 3, 4};
  c.face_vertices = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1, 1, 4, 3, 2};
  for (int level = 1; level <= 3; ++level) {
    SubdivOptions o;
    o.level = level;
    auto m = refine_cage(c, o);
    ASSERT_TRUE(m.is_ok()) << m.message();
    EXPECT_EQ(m->triangle_count(), size_t(16 * std::pow(4, level - 1) * 2));
    EXPECT_TRUE(closed_and_oriented(*m));
    EXPECT_GT(signed_volume(*m), 0.0);
  }
}

TEST(Subdiv, LoopOnTetrahedronAndOctahedron) {
  for (const SubdivCage& cage : {tetrahedron(), octahedron()}) {
    double previous = 0;
    for (int level = 0; level <= 4; ++level) {
      SubdivOptions o;
      o.scheme = SubdivScheme::loop;
      o.level = level;
      auto m = refine_cage(cage, o);
      ASSERT_TRUE(m.is_ok()) << m.message();
      EXPECT_EQ(m->triangle_count(), cage.face_sizes.size() * size_t(std::pow(4, level)));
      EXPECT_TRUE(closed_and_oriented(*m));
      const double v = signed_volume(*m);
      EXPECT_GT(v, previous) << "inscribed in a convex limit surface: grows with the level";
      previous = v;
      // Limit points are convex combinations of cage points: inside the cage's hull.
      for (const glm::vec3& p : m->positions) {
        if (cage.positions.size() == 6) {
          EXPECT_LE(std::abs(p.x) + std::abs(p.y) + std::abs(p.z), 1.f + 1e-5f);
        }
        EXPECT_LT(glm::length(p), glm::length(cage.positions[0]));
      }
    }
  }
  // The octahedron's limit is symmetric: every cage vertex's limit point is at the same radius.
  SubdivOptions o;
  o.scheme = SubdivScheme::loop;
  o.level = 3;
  auto m = refine_cage(octahedron(), o);
  ASSERT_TRUE(m.is_ok());
  std::vector<float> axis_radius;
  for (const glm::vec3& p : m->positions)
    if (std::abs(p.y) < 1e-6f && std::abs(p.z) < 1e-6f) axis_radius.push_back(std::abs(p.x));
  ASSERT_EQ(axis_radius.size(), 2u);
  EXPECT_NEAR(axis_radius[0], axis_radius[1], 1e-6f);
}

TEST(Subdiv, LoopOnAQuadCageIsAClearError) {
  SubdivOptions o;
  o.scheme = SubdivScheme::loop;
  auto m = refine_cage(cube_cage(), o);
  ASSERT_FALSE(m.is_ok());
  EXPECT_TRUE(contains(m.message(), "Loop")) << m.message();
  EXPECT_TRUE(contains(m.message(), "face 0 has 4 corners")) << m.message();
}

// ---------------------------------------------------------------------------------------------
// Creases and corners

SubdivCage cube_with_sharp_edges() {
  SubdivCage c = cube_cage();
  std::set<std::pair<int, int>> edges;
  size_t first = 0;
  for (int n : c.face_sizes) {
    for (int k = 0; k < n; ++k) {
      int a = c.face_vertices[first + k], b = c.face_vertices[first + (k + 1) % n];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
    first += size_t(n);
  }
  for (const auto& [a, b] : edges) c.creases.push_back({a, b, 10.f});
  return c;
}

TEST(Subdiv, InfinitelySharpCubeEdgesKeepTheCube) {
  const SubdivCage c = cube_with_sharp_edges();
  ASSERT_EQ(c.creases.size(), 12u);
  for (int level = 1; level <= 4; ++level) {
    SubdivOptions o;
    o.level = level;
    SubdivReport rep;
    auto m = refine_cage(c, o, &rep);
    ASSERT_TRUE(m.is_ok()) << m.message();
    EXPECT_EQ(rep.creases, 12u);
    std::set<std::tuple<float, float, float>> on_edges;
    for (const glm::vec3& p : m->positions) {
      const glm::vec3 a = glm::abs(p);
      // On the cube's surface: the faces stay flat.
      EXPECT_NEAR(std::max({a.x, a.y, a.z}), 0.5f, 1e-6f);
      int at_half = 0;
      for (int i = 0; i < 3; ++i) at_half += std::abs(a[i] - 0.5f) < 1e-6f;
      if (at_half >= 2) on_edges.insert({p.x, p.y, p.z});
    }
    // 8 corners and 2^level - 1 points along each of the 12 edges, all exactly on them.
    EXPECT_EQ(on_edges.size(), size_t(8 + 12 * ((1 << level) - 1))) << "level " << level;
    for (int i = 0; i < 8; ++i) EXPECT_TRUE(on_edges.count({c.positions[i].x, c.positions[i].y, c.positions[i].z})) << i;
  }
}

TEST(Subdiv, CreaseAngleMatchesTaggedEdges) {
  SubdivOptions o;
  o.level = 3;
  auto tagged = refine_cage(cube_with_sharp_edges(), o);
  o.crease_angle = 60.f;
  SubdivReport rep;
  auto by_angle = refine_cage(cube_cage(), o, &rep);
  ASSERT_TRUE(tagged.is_ok() && by_angle.is_ok());
  EXPECT_EQ(rep.creases, 12u);
  EXPECT_EQ(by_angle->indices, tagged->indices);
  EXPECT_EQ(by_angle->positions, tagged->positions);
  // Cube edges are 90 degrees: a larger crease angle tags nothing and the cube rounds off.
  o.crease_angle = 100.f;
  auto smooth = refine_cage(cube_cage(), o, &rep);
  ASSERT_TRUE(smooth.is_ok());
  EXPECT_EQ(rep.creases, 0u);
  EXPECT_NE(smooth->positions, tagged->positions);
}

TEST(Subdiv, SharpCornerTagKeepsItsVertex) {
  SubdivCage c = cube_cage();
  c.corners.push_back({0, 10.f});
  SubdivOptions o;
  o.level = 3;
  SubdivReport rep;
  auto m = refine_cage(c, o, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_EQ(rep.corners, 1u);
  for (int v = 0; v < 8; ++v) {
    float nearest = 1e9f;
    for (const glm::vec3& p : m->positions) nearest = std::min(nearest, glm::length(p - c.positions[size_t(v)]));
    if (v == 0) {
      EXPECT_LT(nearest, 1e-6f) << "the tagged corner stays at its cage position";
    } else {
      EXPECT_GT(nearest, 0.1f) << "untagged corner " << v << " moves to the rounded limit";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Face-varying UVs

// Locates parameter point (face, u, v) in a refined mesh through SubdivSurfaceParams: the
// triangle of that cage face whose parameter-space triangle contains (u, v), and the
// barycentric interpolation of the mesh's positions and UVs there.
struct SurfaceSample {
  glm::vec3 position;
  glm::vec2 uv;
};
class ParamLocator {
 public:
  ParamLocator(const Mesh& mesh, const SubdivSurfaceParams& params) : mesh_(mesh), params_(params) {
    for (size_t t = 0; t < params.cage_face.size(); ++t) by_face_[params.cage_face[t]].push_back(t);
  }
  bool sample(uint32_t face, glm::vec2 q, SurfaceSample* out) const {
    auto it = by_face_.find(face);
    if (it == by_face_.end()) return false;
    for (size_t t : it->second) {
      const glm::vec2 a = params_.corner_uv[3 * t], b = params_.corner_uv[3 * t + 1], c = params_.corner_uv[3 * t + 2];
      const float d = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      const float wb = ((q.x - a.x) * (c.y - a.y) - (q.y - a.y) * (c.x - a.x)) / d;
      const float wc = ((b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x)) / d;
      const float wa = 1.f - wb - wc;
      if (wa < -1e-5f || wb < -1e-5f || wc < -1e-5f) continue;
      const uint32_t* i = &mesh_.indices[3 * t];
      out->position = wa * mesh_.positions[i[0]] + wb * mesh_.positions[i[1]] + wc * mesh_.positions[i[2]];
      out->uv = wa * mesh_.uvs[i[0]] + wb * mesh_.uvs[i[1]] + wc * mesh_.uvs[i[2]];
      return true;
    }
    return false;
  }

 private:
  const Mesh& mesh_;
  const SubdivSurfaceParams& params_;
  std::map<uint32_t, std::vector<size_t>> by_face_;
};

// The first hit of the ray from `origin` along `dir` (Moller-Trumbore, brute force): its
// triangle and interpolated UV. False when the ray misses.
bool cast_ray(const Mesh& m, const glm::vec3& origin, const glm::vec3& dir, size_t* triangle, glm::vec2* uv) {
  float best = 1e30f;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const glm::vec3 a = m.vertex(t, 0), e1 = m.vertex(t, 1) - a, e2 = m.vertex(t, 2) - a;
    const glm::vec3 p = glm::cross(dir, e2);
    const float det = glm::dot(e1, p);
    if (std::abs(det) < 1e-12f) continue;
    const glm::vec3 s = origin - a;
    const float u = glm::dot(s, p) / det;
    if (u < 0.f || u > 1.f) continue;
    const glm::vec3 q = glm::cross(s, e1);
    const float v = glm::dot(dir, q) / det;
    if (v < 0.f || u + v > 1.f) continue;
    const float h = glm::dot(e2, q) / det;
    if (h <= 0.f || h >= best) continue;
    best = h;
    *triangle = t;
    const uint32_t* i = &m.indices[3 * t];
    *uv = (1.f - u - v) * m.uvs[i[0]] + u * m.uvs[i[1]] + v * m.uvs[i[2]];
  }
  return best < 1e30f;
}

constexpr float kLevelTexels = 512.f;  // the atlas the claim is made for

// The cage refined at levels 1 to 4 with `rule`, each with its parametric structure.
void refine_levels(const SubdivCage& cage, SubdivUvInterpolation rule, std::vector<Mesh>* meshes,
                   std::vector<SubdivSurfaceParams>* params) {
  for (int level = 1; level <= 4; ++level) {
    SubdivOptions o;
    o.level = level;
    o.uv_interpolation = rule;
    SubdivReport rep;
    SubdivSurfaceParams p;
    auto m = refine_cage(cage, o, &rep, &p);
    ASSERT_TRUE(m.is_ok()) << m.message();
    ASSERT_TRUE(rep.uvs);
    ASSERT_TRUE(m->has_uvs());
    ASSERT_EQ(p.cage_face.size(), m->triangle_count());
    ASSERT_EQ(p.corner_uv.size(), m->indices.size());
    meshes->push_back(std::move(*m));
    params->push_back(std::move(p));
  }
}

// Over 17 x 17 points per cage face, corners and edges (chart borders and seams) included, plus
// an offset grid whose points fall inside triangles at every level: the worst UV difference (in
// texels) between every two levels, of level 4 from the cage's bilinear UVs, and of positions.
struct LevelDifferences {
  float uv[4][4] = {};
  float bilinear = 0, position = 0;
  size_t points = 0;
  float worst() const {
    float w = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) w = std::max(w, uv[a][b]);
    return w;
  }
};
void measure_levels(const SubdivCage& cage, const std::vector<ParamLocator>& locators, LevelDifferences* out) {
  LevelDifferences& r = *out;
  for (uint32_t f = 0; f < cage.face_sizes.size(); ++f) {
    const glm::vec2* c = &cage.uvs[0];
    const int* fu = &cage.face_uvs[4 * f];
    for (int pass = 0; pass < 2; ++pass)
      for (int j = 0; j <= 16; ++j)
        for (int i = 0; i <= 16; ++i) {
          glm::vec2 q(i / 16.f, j / 16.f);
          if (pass == 1) q = glm::fract(q * 0.937f + glm::vec2(0.0618f, 0.0314f));
          SurfaceSample s[4];
          for (int l = 0; l < 4; ++l) ASSERT_TRUE(locators[size_t(l)].sample(f, q, &s[l])) << f << " " << q.x << "," << q.y;
          for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) {
              const glm::vec2 d = glm::abs(s[a].uv - s[b].uv) * kLevelTexels;
              r.uv[a][b] = std::max({r.uv[a][b], d.x, d.y});
              r.position = std::max(r.position, glm::length(s[a].position - s[b].position));
            }
          // How far the refined UVs are from the cage's own bilinear UVs: zero for the affine
          // cross and for the linear rule, not where smoothing around an irregular vertex works.
          const glm::vec2 bilinear = (1 - q.x) * (1 - q.y) * c[fu[0]] + q.x * (1 - q.y) * c[fu[1]] +
                                     q.x * q.y * c[fu[2]] + (1 - q.x) * q.y * c[fu[3]];
          const glm::vec2 d = glm::abs(s[3].uv - bilinear) * kLevelTexels;
          r.bilinear = std::max({r.bilinear, d.x, d.y});
          ++r.points;
        }
  }
}

// For reference, points identified by rays from the centre (2000 directions, a Fibonacci sphere),
// compared where every level's hit lies in the same cage face: the worst UV difference of levels
// 1, 2, 3 from level 4.
void measure_along_rays(const std::vector<Mesh>& meshes, const std::vector<SubdivSurfaceParams>& params,
                        float ray_worst[3]) {
  for (int l = 0; l < 3; ++l) ray_worst[l] = 0;
  for (int k = 0; k < 2000; ++k) {
    const float z = 1.f - 2.f * (float(k) + 0.5f) / 2000.f, r = std::sqrt(1.f - z * z);
    const float phi = 2.39996323f * float(k);
    const glm::vec3 dir(r * std::cos(phi), r * std::sin(phi), z);
    size_t tri[4];
    glm::vec2 uv[4];
    for (int l = 0; l < 4; ++l)
      ASSERT_TRUE(cast_ray(meshes[size_t(l)], glm::vec3(0.f), dir, &tri[l], &uv[l])) << "closed around the centre";
    bool same_face = true;
    for (int l = 1; l < 4; ++l) same_face = same_face && params[size_t(l)].cage_face[tri[l]] == params[0].cage_face[tri[0]];
    if (!same_face) continue;
    for (int l = 0; l < 3; ++l) {
      const glm::vec2 d = glm::abs(uv[l] - uv[3]) * kLevelTexels;
      ray_worst[l] = std::max({ray_worst[l], d.x, d.y});
    }
  }
}

// Chart borders are linear (both rules): at every level, cage vertices on a chart's border keep
// their cage UVs exactly, so charts stay where the atlas put them.
void expect_chart_borders_kept(const SubdivCage& cage, const std::vector<ParamLocator>& locators) {
  std::map<std::pair<int, int>, int> uv_edge_faces;
  for (size_t f = 0; f < cage.face_sizes.size(); ++f)
    for (int k = 0; k < 4; ++k) {
      const int a = cage.face_uvs[4 * f + size_t(k)], b = cage.face_uvs[4 * f + size_t((k + 1) % 4)];
      ++uv_edge_faces[{std::min(a, b), std::max(a, b)}];
    }
  std::set<int> border;
  for (const auto& [e, count] : uv_edge_faces)
    if (count == 1) border.insert({e.first, e.second});
  size_t checked = 0;
  for (size_t l = 0; l < locators.size(); ++l)
    for (uint32_t f = 0; f < cage.face_sizes.size(); ++f)
      for (int k = 0; k < 4; ++k) {
        const int value = cage.face_uvs[4 * f + size_t(k)];
        if (!border.count(value)) continue;
        const glm::vec2 corner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        SurfaceSample s;
        ASSERT_TRUE(locators[l].sample(f, corner[k], &s));
        EXPECT_NEAR(s.uv.x, cage.uvs[size_t(value)].x, 1e-5f);
        EXPECT_NEAR(s.uv.y, cage.uvs[size_t(value)].y, 1e-5f);
        ++checked;
      }
  EXPECT_GT(checked, 0u);
}

TEST(Subdiv, SameSurfacePointMapsToTheSameTexelAtLevels1To4) {
  // The issue's claim: "the same surface point maps to the same texel, within one texel, at
  // levels 1 to 4" (atlas 512^2).
  //
  // "The same surface point" is defined by OpenSubdiv's parametric structure, not by the
  // tessellation: a point is (cage face, u, v) in that face's parameter domain. Uniform
  // refinement splits every face's domain the same way at every level (child vertices at the
  // parent vertices, edge midpoints and face centroids), so (face, u, v) names one point of the
  // surface whatever the level. refine_cage reports each triangle's cage face and its corners'
  // (u, v) (SubdivSurfaceParams); the test finds the level-L triangle containing (u, v) and
  // interpolates that level's UVs there, which is what a renderer of the level-L proxy samples
  // at that point. This measures the UV mapping alone. (Rays from the centre would identify
  // points by direction instead; the flat level-1 triangles sit up to 6 cm off the limit
  // surface of this 1 m cube and slide along it, which moves a ray's hit by several texels
  // whatever the UVs do: that is the geometry's error, printed below for reference.)
  //
  // Layouts: the cross unfolding (affine, regular interior UV vertices) and two hexagonal
  // charts around opposite cube corners (an interior UV vertex of valence 3), on cages of 1x1
  // and 2x2 quads per cube face, with both UV rules. Measured (worst over 3468 / 13872 points,
  // texels of 512): cross, either rule: 0.00 between all levels; hexagons, linear: 0.00;
  // hexagons, smooth inside charts: 1x1 cage 5.7 (levels 1-2), 2.6 (2-3), 1.3 (3-4); 2x2 cage
  // 2.5, 1.3, 0.64. So the claim holds at levels 1..4 for the linear rule and for affine
  // layouts; around irregular interior UV vertices the smooth rule converges (halving per
  // level) but is within one texel only from level 3 on, on a cage of 2x2 quads per face.
  struct Layout {
    const char* name;
    int grid;
    CubeUvs uvs;
    SubdivUvInterpolation rule;
  };
  const Layout layouts[] = {
      {"cross 1x1, smooth inside charts", 1, CubeUvs::cross, SubdivUvInterpolation::smooth_inside_charts},
      {"cross 2x2, smooth inside charts", 2, CubeUvs::cross, SubdivUvInterpolation::smooth_inside_charts},
      {"hexagons 1x1, smooth inside charts", 1, CubeUvs::hexagons, SubdivUvInterpolation::smooth_inside_charts},
      {"hexagons 2x2, smooth inside charts", 2, CubeUvs::hexagons, SubdivUvInterpolation::smooth_inside_charts},
      {"hexagons 1x1, linear", 1, CubeUvs::hexagons, SubdivUvInterpolation::linear},
      {"hexagons 2x2, linear", 2, CubeUvs::hexagons, SubdivUvInterpolation::linear},
      {"hexagons 1x1, default options", 1, CubeUvs::hexagons, SubdivOptions{}.uv_interpolation},
  };
  for (const Layout& layout : layouts) {
    SCOPED_TRACE(layout.name);
    const SubdivCage cage = cube_cage(layout.grid, layout.uvs);
    std::vector<Mesh> meshes;
    std::vector<SubdivSurfaceParams> params;
    ASSERT_NO_FATAL_FAILURE(refine_levels(cage, layout.rule, &meshes, &params));
    std::vector<ParamLocator> locators;
    for (size_t i = 0; i < meshes.size(); ++i) locators.emplace_back(meshes[i], params[i]);

    LevelDifferences d;
    ASSERT_NO_FATAL_FAILURE(measure_levels(cage, locators, &d));
    std::printf("%s: %zu points, worst UV difference (texels of 512) levels 1-2 %.3f, 2-3 %.3f, 3-4 %.3f, "
                "any two of 1..4 %.3f; level 4 from the cage's bilinear UVs %.2f\n",
                layout.name, d.points, d.uv[0][1], d.uv[1][2], d.uv[2][3], d.worst(), d.bilinear);
    const bool affine = layout.uvs == CubeUvs::cross || layout.rule == SubdivUvInterpolation::linear;
    if (affine) {
      EXPECT_LE(d.worst(), 1.f) << "the issue's claim";
      EXPECT_LT(d.bilinear, 0.01f);
    } else {
      EXPECT_GT(d.bilinear, 2.f) << "the hexagons exercise face-varying smoothing";
      // Converging: each level at most 0.6 times the previous difference ...
      EXPECT_LT(d.uv[1][2], 0.6f * d.uv[0][1]);
      EXPECT_LT(d.uv[2][3], 0.6f * d.uv[1][2]);
      // ... and within one texel from level 3 on the finer cage.
      if (layout.grid == 2) {
        EXPECT_LE(d.uv[2][3], 1.f);
      }
    }
    // The same point of the surface, so positions agree up to the coarse levels' error: level-1
    // vertices are on the limit surface, but between them the flat triangles sag and their
    // linear parameterisation drifts along the surface (0.06 m on the 1x1 cage).
    EXPECT_LT(d.position, 0.08f / float(layout.grid));

    if (layout.grid == 2 && layout.rule == SubdivUvInterpolation::linear) {
      float ray_worst[3];
      ASSERT_NO_FATAL_FAILURE(measure_along_rays(meshes, params, ray_worst));
      std::printf("  along rays from the centre instead: levels 1, 2, 3 from level 4: %.2f, %.2f, %.2f texels\n",
                  ray_worst[0], ray_worst[1], ray_worst[2]);
      EXPECT_LT(ray_worst[2], ray_worst[0]) << "the geometry converges too";
    }
    expect_chart_borders_kept(cage, locators);
  }
}

TEST(Subdiv, VerticesSplitWhereUvsDiffer) {
  SubdivOptions o;
  o.level = 2;
  auto plain = refine_cage(cube_cage(1), o);
  auto textured = refine_cage(cube_cage(1, CubeUvs::cross), o);
  ASSERT_TRUE(plain.is_ok() && textured.is_ok());
  EXPECT_EQ(plain->indices.size(), textured->indices.size());
  EXPECT_FALSE(plain->has_uvs());
  // 6 * 16 quads: 98 vertices on the closed surface; the cross has seams, so more with UVs,
  // and no two output vertices share both position and UV.
  EXPECT_EQ(plain->vertex_count(), 98u);
  EXPECT_GT(textured->vertex_count(), plain->vertex_count());
  std::set<std::tuple<float, float, float, float, float>> seen;
  for (size_t i = 0; i < textured->vertex_count(); ++i) {
    const glm::vec3& p = textured->positions[i];
    const glm::vec2& t = textured->uvs[i];
    EXPECT_TRUE(seen.insert({p.x, p.y, p.z, t.x, t.y}).second) << "duplicate vertex " << i;
    EXPECT_TRUE(t.x >= 0.f && t.x <= 1.f && t.y >= 0.f && t.y <= 1.f);
  }
  // Seams aside the surface is the same.
  EXPECT_TRUE(closed_and_oriented(*textured));
  EXPECT_NEAR(signed_volume(*plain), signed_volume(*textured), 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Reading cages

TEST(Subdiv, ReadCageKeepsPolygonsUvsAndTags) {
  const std::string path = write_file("cage.obj",
                                      "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nv 0 0 1\n"
                                      "vt 0 0\nvt 1 0\nvt 1 0.75\nvt 0 1\nvt 0.5 0.5\n"
                                      "vn 0 0 1\n"
                                      "g cage\ns off\n"
                                      "f 1/1/1 2/2/1 3/3/1 4/4/1 5/5/1\n"
                                      "f -5/-4 -6/-5 -1/-1\n"
                                      "t crease 2/1/0 0 1 2.5\n"
                                      "t crease 3/1/0 1 2 3 10\n"
                                      "t corner 1/1/0 4 3.0\n"
                                      "t corner 1/0/1 5 7.5\n"
                                      "t interpolateboundary 1/0/0 1\n");
  auto c = read_cage(path);
  ASSERT_TRUE(c.is_ok()) << c.message();
  EXPECT_EQ(c->positions.size(), 6u);
  EXPECT_EQ(c->face_sizes, (std::vector<int>{5, 3}));
  EXPECT_EQ(c->face_vertices, (std::vector<int>{0, 1, 2, 3, 4, 1, 0, 5}));
  ASSERT_EQ(c->uvs.size(), 5u);
  EXPECT_EQ(c->face_uvs, (std::vector<int>{0, 1, 2, 3, 4, 1, 0, 4}));
  EXPECT_FLOAT_EQ(c->uvs[2].y, 0.25f) << "OBJ's v is flipped";
  ASSERT_EQ(c->creases.size(), 3u);  // one edge, then a chain of two
  EXPECT_EQ(c->creases[1].a, 1);
  EXPECT_EQ(c->creases[2].b, 3);
  EXPECT_FLOAT_EQ(c->creases[2].sharpness, 10.f);
  ASSERT_EQ(c->corners.size(), 2u);
  EXPECT_EQ(c->corners[0].vertex, 4);
  EXPECT_FLOAT_EQ(c->corners[1].sharpness, 7.5f);
}

TEST(Subdiv, ReadCageThenRefineMatchesTheInMemoryCage) {
  std::string text = kCubeObj;
  text += "t crease 2/1/0 0 1 10\n";
  auto c = read_cage(write_file("cube.obj", text));
  ASSERT_TRUE(c.is_ok()) << c.message();
  SubdivCage expected;
  for (int i = 0; i < 8; ++i) expected.positions.push_back({i & 1 ? 0.5f : -0.5f, i & 2 ? 0.5f : -0.5f, i & 4 ? 0.5f : -0.5f});
  expected.face_sizes.assign(6, 4);
  expected.face_vertices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  ASSERT_EQ(c->positions, expected.positions);
  ASSERT_EQ(c->face_vertices, expected.face_vertices);
  EXPECT_TRUE(c->uvs.empty());
  expected.creases.push_back({0, 1, 10.f});
  SubdivOptions o;
  o.level = 3;
  auto a = refine_cage(*c, o), b = refine_cage(expected, o);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_EQ(a->positions, b->positions);
  // read_obj, sharing the tokeniser, still fan-triangulates the same file.
  auto tri = read_obj(write_file("cube2.obj", text));
  ASSERT_TRUE(tri.is_ok()) << tri.message();
  EXPECT_EQ(tri->triangle_count(), 12u);
}

// ---------------------------------------------------------------------------------------------
// Bad input: one clear message each, never a crash

TEST(Subdiv, BadCageFilesNameTheLine) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 9\n", "bad.obj:5: face names a vertex that does not exist"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n", "bad.obj:5: face has 2 corners; a cage face needs at least 3"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt crease 2/1/0 0 3 1.0\n", "bad.obj:5: crease names a vertex that does not exist"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt corner 1/1/0 -1 1.0\n", "bad.obj:5: corner names a vertex"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt crease 2/1/0 0 1\n", "bad.obj:5: tag 'crease': expected 1 numbers"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt crease 2/1/0 0 1 -2\n", "bad.obj:5: tag 'crease': sharpness must be"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt crease 2-1-0 0 1 2\n", "bad.obj:5: tag 'crease': counts must read"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "bad.obj: no faces"},
      {"# nothing\n", "bad.obj: no vertices"},
  };
  for (const Case& c : cases) {
    const std::string path = write_file("bad.obj", c.text);
    auto cage = read_cage(path);
    ASSERT_FALSE(cage.is_ok()) << c.text;
    EXPECT_TRUE(contains(cage.message(), c.expected)) << cage.message();
    EXPECT_EQ(cage.message().find('\n'), std::string::npos) << "one line";
  }
  EXPECT_FALSE(read_cage(test::scratch_dir() + "/missing.obj").is_ok());
}

TEST(Subdiv, BadCagesAndOptionsGiveOneClearMessage) {
  struct Case {
    std::string what;
    SubdivCage cage;
    SubdivOptions options;
    std::string expected;
  };
  std::vector<Case> cases;
  {
    Case c{"index out of range", cube_cage(), {}, "cage face 2 names vertex 8, but the cage has 8 vertices"};
    c.cage.face_vertices[9] = 8;
    cases.push_back(c);
  }
  {
    Case c{"two corners", tetrahedron(), {}, "cage face 1 has 2 corners; a face needs at least 3"};
    c.cage.face_sizes = {3, 2, 3, 3, 1};
    cases.push_back(c);
  }
  {
    Case c{"sizes disagree", tetrahedron(), {}, "face sizes add up to 13 corners, but it lists 12"};
    c.cage.face_sizes[3] = 4;
    cases.push_back(c);
  }
  {
    Case c{"crease not an edge", cube_cage(), {}, "crease 0 (0-7) is not an edge of the cage"};
    c.cage.creases.push_back({0, 7, 2.f});
    cases.push_back(c);
  }
  {
    Case c{"negative sharpness", cube_cage(), {}, "corner 0 (vertex 3) has sharpness"};
    c.cage.corners.push_back({3, -1.f});
    cases.push_back(c);
  }
  {
    Case c{"uv index", cube_cage(1, CubeUvs::cross), {}, "names UV 99"};
    c.cage.face_uvs[5] = 99;
    cases.push_back(c);
  }
  {
    Case c{"non-finite", cube_cage(), {}, "cage vertex 4 is not finite"};
    c.cage.positions[4].y = std::nanf("");
    cases.push_back(c);
  }
  for (int level : {-1, 9}) {
    Case c{"level", cube_cage(), {}, "subdivision level " + std::to_string(level) + " is out of range 0..8"};
    c.options.level = level;
    cases.push_back(c);
  }
  {
    Case c{"memory", cube_cage(), {}, "MB; the limit is 10 MB (lower the level)"};
    c.options.level = 8;
    c.options.memory_limit_mb = 10;
    cases.push_back(c);
  }
  {
    Case c{"unknown scheme", cube_cage(), {}, "unknown subdivision scheme 7"};
    c.options.scheme = SubdivScheme(7);
    cases.push_back(c);
  }
  for (const Case& c : cases) {
    auto m = refine_cage(c.cage, c.options);
    ASSERT_FALSE(m.is_ok()) << c.what;
    EXPECT_TRUE(contains(m.message(), c.expected)) << c.what << ": " << m.message();
    EXPECT_EQ(m.message().find('\n'), std::string::npos) << "one line";
  }
  SubdivScheme s = SubdivScheme::loop;
  EXPECT_FALSE(parse_subdiv_scheme("butterfly", &s));
  EXPECT_FALSE(parse_subdiv_scheme("", &s));
  EXPECT_FALSE(parse_subdiv_scheme("Loop ", &s));
  ASSERT_TRUE(parse_subdiv_scheme("catmull-clark", &s));
  EXPECT_EQ(s, SubdivScheme::catmull_clark);
  ASSERT_TRUE(parse_subdiv_scheme("loop", &s));
  EXPECT_EQ(s, SubdivScheme::loop);
}

// refine_cage refuses `cage` at level 1, with the limit and without, with `message`.
void expect_refused_at_level_1(const SubdivCage& cage, const std::string& message) {
  for (bool limit : {true, false}) {
    SubdivOptions o;
    o.level = 1;
    o.limit = limit;
    auto m = refine_cage(cage, o);
    ASSERT_FALSE(m.is_ok());
    EXPECT_TRUE(contains(m.message(), message)) << m.message();
  }
}

TEST(Subdiv, AFaceThatUsesAVertexTwiceIsAnError) {
  // cage_fuzz, corpus/cage/crash-f38bf269...: faces with a repeated corner ("f 4 1 1") next to
  // a fan of faces on one edge. OpenSubdiv refined the cage, and its limit masks then wrote past
  // their buffers (AddressSanitizer: heap- and stack-buffer-overflow in Far::PrimvarRefiner).
  std::string text = "v 1 -1 1\nv 1 1 1\nv 1 1 2\nv 4 8 7\nv 4 8 1\nf 4 1 1\nf 4 4 1\n";
  for (int i = 0; i < 10; ++i) text += "f 4 1 5\n";
  auto cage = read_cage(write_file("repeated.obj", text));
  ASSERT_TRUE(cage.is_ok()) << cage.message();
  expect_refused_at_level_1(*cage, "cage face 0 uses vertex 0 more than once");
}

TEST(Subdiv, AFaceRepeatingAnotherIsAnError) {
  // cage_fuzz, corpus/cage/crash-c81b3bd8...: triangles stacked three and four deep on the edges
  // around one vertex. OpenSubdiv refined the cage, and its limit masks then corrupted the heap
  // (AddressSanitizer: SEGV freeing a Vtr StackBuffer in Far::PrimvarRefiner::Limit).
  const std::string text =
      "v 1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv 1 1 -1\nv 1 -1 1\nv 1 1 1\nv 1 1 8\n"
      "f 2 6 5\nf 2 7 6\nf 2 6 5\nf 2 7 6\nf 1 2 6\nf 1 2 6\nf 2 3 6\nf 1 2 6\nf 2 7 6\nf 2 6 5\nf 2 7 6\n";
  auto cage = read_cage(write_file("stacked.obj", text));
  ASSERT_TRUE(cage.is_ok()) << cage.message();
  expect_refused_at_level_1(*cage, "cage face 2 has the corners of face 0; remove the duplicate face");
  // The same corners in the other orientation are a duplicate too.
  SubdivCage sheet;
  sheet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  sheet.face_sizes = {3, 3};
  sheet.face_vertices = {0, 1, 2, 2, 1, 0};
  auto m = refine_cage(sheet, SubdivOptions{});
  ASSERT_FALSE(m.is_ok());
  EXPECT_TRUE(contains(m.message(), "cage face 1 has the corners of face 0")) << m.message();
}

TEST(Subdiv, LimitOnAnEdgeOfManyFaces) {
  // cage_fuzz (CI, stop 30): twelve triangles on one edge, a "book". At level 1 the vertex in the
  // middle of that edge has 24 faces but 14 edges, more faces than OpenSubdiv's limit masks hold:
  // PrimvarRefiner::Limit with tangents corrupted the heap (AddressSanitizer: SEGV freeing a Vtr
  // StackBuffer). refine_cage moves the vertices to the limit without tangents there, and the
  // normals are the triangles' averages.
  SubdivCage book;
  book.positions = {{0, 0, 0}, {0, 0, 1}};
  for (int i = 0; i < 12; ++i) {
    const float a = 6.2831853f * float(i) / 12.f;
    book.positions.push_back({std::cos(a), std::sin(a), 0.5f});
    book.face_sizes.push_back(3);
    book.face_vertices.insert(book.face_vertices.end(), {0, 1, 2 + i});
  }
  for (int level : {0, 1, 3}) {
    SubdivOptions o;
    o.level = level;
    SubdivReport report;
    auto m = refine_cage(book, o, &report);
    ASSERT_TRUE(m.is_ok()) << m.message();
    // On the cage itself the edge's ends have 13 edges and 12 faces: that fits.
    EXPECT_EQ(report.limit_normals, level == 0) << level;
    ASSERT_EQ(m->normals.size(), m->positions.size());
    for (const glm::vec3& n : m->normals) EXPECT_NEAR(glm::length(n), 1.f, 1e-4f);
    // The limit positions do not depend on the normals: at level 0, where the tangents fit, the
    // refinement with tangents gives the positions of the one without.
    if (level == 0) {
      o.normals = false;
      auto plain = refine_cage(book, o);
      ASSERT_TRUE(plain.is_ok()) << plain.message();
      ASSERT_EQ(plain->positions.size(), m->positions.size());
      for (size_t i = 0; i < m->positions.size(); ++i) EXPECT_EQ(plain->positions[i], m->positions[i]) << i;
    }
  }
  // Loop's limit tangents weigh no faces: a triangle book keeps its limit normals.
  {
    SubdivOptions o;
    o.scheme = SubdivScheme::loop;
    o.level = 2;
    SubdivReport report;
    ASSERT_TRUE(refine_cage(book, o, &report).is_ok());
    EXPECT_TRUE(report.limit_normals);
  }
  // The book edge is an infinitely sharp crease: its vertices' limit stays on the edge's line.
  SubdivOptions o;
  o.level = 2;
  auto m = refine_cage(book, o);
  ASSERT_TRUE(m.is_ok()) << m.message();
  size_t on_edge = 0;
  for (const glm::vec3& p : m->positions)
    if (std::abs(p.x) < 1e-6f && std::abs(p.y) < 1e-6f) ++on_edge;
  EXPECT_GE(on_edge, 5u);  // the two ends and three points between them, at level 2

  // A manifold cage keeps the limit surface's normals.
  SubdivCage quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.face_sizes = {4};
  quad.face_vertices = {0, 1, 2, 3};
  SubdivReport report;
  ASSERT_TRUE(refine_cage(quad, o, &report).is_ok());
  EXPECT_TRUE(report.limit_normals);
}

TEST(Subdiv, NonManifoldCages) {
  // OpenSubdiv 3.5 accepts the usual non-manifold cages (fins of three faces on an edge,
  // bow-tie vertices) and refines them; so does refine_cage. (Duplicate faces it takes too, but
  // its limit masks break on them: refine_cage refuses them, AFaceRepeatingAnotherIsAnError.)
  SubdivCage fin;
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {1, -1, 0}, {0, -1, 0}, {1, 0, 1}, {0, 0, 1}};
  fin.face_sizes = {4, 4, 4};
  fin.face_vertices = {0, 1, 2, 3, 1, 0, 5, 4, 0, 1, 6, 7};
  SubdivOptions o;
  o.level = 2;
  SubdivReport report;
  auto m = refine_cage(fin, o, &report);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_EQ(m->triangle_count(), 3u * 16u * 2u);
  // Along the fin's edge OpenSubdiv has no limit tangents (see LimitOnAnEdgeOfManyFaces).
  EXPECT_FALSE(report.limit_normals);

  // What it refuses is a vertex with more than 65535 incident edges or faces (Vtr's valence
  // limit): here 40000 separate triangles sharing one vertex, a non-manifold "hedgehog".
  SubdivCage hedgehog;
  hedgehog.positions.push_back({0, 0, 0});
  for (int i = 0; i < 40000; ++i) {
    const float a = 0.0001f * float(i);
    hedgehog.positions.push_back({std::cos(a), std::sin(a), 0.f});
    hedgehog.positions.push_back({std::cos(a), std::sin(a), 0.1f});
    hedgehog.face_sizes.push_back(3);
    hedgehog.face_vertices.insert(hedgehog.face_vertices.end(), {0, 1 + 2 * i, 2 + 2 * i});
  }
  o.level = 1;
  m = refine_cage(hedgehog, o);
  ASSERT_FALSE(m.is_ok());
  EXPECT_TRUE(contains(m.message(), "cage vertex 0 has 80000 edges and 40000 faces (non-manifold)")) << m.message();
  EXPECT_TRUE(contains(m.message(), "at most 65535")) << m.message();

  // A face with more corners than OpenSubdiv allows is left to OpenSubdiv: its own error text
  // comes back through the error callback.
  SubdivCage huge;
  for (int i = 0; i < 70000; ++i) {
    const float a = 6.2831853f * float(i) / 70000.f;
    huge.positions.push_back({std::cos(a), std::sin(a), 0.f});
    huge.face_vertices.push_back(i);
  }
  huge.face_sizes = {70000};
  o.level = 0;
  m = refine_cage(huge, o);
  ASSERT_FALSE(m.is_ok());
  EXPECT_TRUE(contains(m.message(), "OpenSubdiv rejected the cage")) << m.message();
  EXPECT_TRUE(contains(m.message(), "face with 70000 vertices > 65535 max")) << m.message();
  EXPECT_EQ(m.message().find('\n'), std::string::npos);
}

}  // namespace
}  // namespace machtex
