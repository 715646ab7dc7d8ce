// parameterize_charts: every chart valid (checked here by brute force, not by the library's own
// grid and predicates), orthographic charts exact, LSCM isometric on developable surfaces, the
// atlas-wide quality (area-weighted distortion and texel-density spread) within bounds, failing charts split, thread-count independence.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <vector>

#include "atlas/charts.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"

namespace machtex {
namespace {

struct Charted {
  CleanMesh mesh;
  std::vector<uint32_t> chart_of;
  uint32_t count = 0;
  std::vector<Chart> charts;
  ParameterizeReport report;
};

Charted build(const Mesh& m, const ParameterizeOptions& po = {}, const SegmentOptions& so = {}) {
  Charted a;
  auto cm = clean_mesh(m);
  EXPECT_TRUE(cm) << cm.message();
  if (!cm) return a;
  a.mesh = std::move(*cm);
  a.chart_of = segment_charts(a.mesh, so, &a.count);
  auto charts = parameterize_charts(a.mesh, a.chart_of, a.count, po, &a.report);
  EXPECT_TRUE(charts) << charts.message();
  if (charts) a.charts = std::move(*charts);
  return a;
}

// Area of the intersection of two triangles (Sutherland-Hodgman clipping of one by the other,
// double precision), the brute-force overlap measure.
double intersection_area(const glm::dvec2* a, const glm::dvec2* b) {
  std::vector<glm::dvec2> poly(a, a + 3);
  for (int e = 0; e < 3 && !poly.empty(); ++e) {
    const glm::dvec2 p = b[e], q = b[(e + 1) % 3];
    auto side = [&](const glm::dvec2& x) { return (q.x - p.x) * (x.y - p.y) - (q.y - p.y) * (x.x - p.x); };
    std::vector<glm::dvec2> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      const glm::dvec2 &s = poly[i], &t = poly[(i + 1) % poly.size()];
      const double ss = side(s), st = side(t);
      if (ss >= 0) out.push_back(s);
      if ((ss >= 0) != (st >= 0)) out.push_back(s + (t - s) * (ss / (ss - st)));
    }
    poly = std::move(out);
  }
  double area = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 &s = poly[i], &t = poly[(i + 1) % poly.size()];
    area += s.x * t.y - t.x * s.y;
  }
  return 0.5 * std::abs(area);
}

double signed_area(const glm::vec2* q) {
  const glm::dvec2 a(q[0]), b(q[1]), c(q[2]);
  return 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
}

// Per triangle: sigma_max / sigma_min and the texel-density factor sqrt(uv area / surface area),
// from the Gram matrix of the uv -> surface Jacobian (a different route than the library's).
void triangle_quality(const Mesh& mesh, uint32_t t, const glm::vec2* q, double* distortion, double* density) {
  const glm::dvec3 e1 = glm::dvec3(mesh.vertex(t, 1)) - glm::dvec3(mesh.vertex(t, 0));
  const glm::dvec3 e2 = glm::dvec3(mesh.vertex(t, 2)) - glm::dvec3(mesh.vertex(t, 0));
  const glm::dvec2 u1 = glm::dvec2(q[1]) - glm::dvec2(q[0]), u2 = glm::dvec2(q[2]) - glm::dvec2(q[0]);
  const double det = u1.x * u2.y - u2.x * u1.y;
  // [dP/du dP/dv] = [e1 e2] * inverse([u1 u2])
  const glm::dvec3 pu = (e1 * u2.y - e2 * u1.y) / det, pv = (e2 * u1.x - e1 * u2.x) / det;
  const double g11 = glm::dot(pu, pu), g12 = glm::dot(pu, pv), g22 = glm::dot(pv, pv);
  const double tr = g11 + g22, disc = std::sqrt(std::max(0.0, (g11 - g22) * (g11 - g22) + 4 * g12 * g12));
  const double l1 = (tr + disc) / 2, l2 = (tr - disc) / 2;
  *distortion = std::sqrt(l1 / l2);
  *density = std::sqrt(std::abs(det) / 2 / (0.5 * glm::length(glm::cross(e1, e2))));
}

struct Quality {
  double distortion = 1, spread = 0;
};
Quality atlas_quality(const Charted& a) {
  double w = 0, d = 0, l = 0, l2 = 0;
  for (const Chart& c : a.charts)
    for (size_t i = 0; i < c.triangles.size(); ++i) {
      double dist = 0, dens = 0;
      triangle_quality(a.mesh.mesh, c.triangles[i], &c.uv[3 * i], &dist, &dens);
      const double area = a.mesh.mesh.area(c.triangles[i]);
      w += area;
      d += area * dist;
      l += area * std::log(dens);
      l2 += area * std::log(dens) * std::log(dens);
    }
  Quality q;
  q.distortion = d / w;
  q.spread = std::sqrt(std::max(0.0, l2 / w - (l / w) * (l / w)));
  return q;
}

// Pairs of triangles of the chart whose interiors overlap: every pair with overlapping boxes
// clipped against each other.
size_t overlapping_pairs(const Chart& c) {
  const size_t m = c.triangles.size();
  std::vector<glm::dvec2> lo(m), hi(m);
  for (size_t i = 0; i < m; ++i) {
    lo[i] = glm::min(glm::dvec2(c.uv[3 * i]), glm::min(glm::dvec2(c.uv[3 * i + 1]), glm::dvec2(c.uv[3 * i + 2])));
    hi[i] = glm::max(glm::dvec2(c.uv[3 * i]), glm::max(glm::dvec2(c.uv[3 * i + 1]), glm::dvec2(c.uv[3 * i + 2])));
  }
  size_t overlaps = 0;
  for (size_t i = 0; i < m; ++i)
    for (size_t j = i + 1; j < m; ++j) {
      if (lo[i].x >= hi[j].x || lo[j].x >= hi[i].x || lo[i].y >= hi[j].y || lo[j].y >= hi[i].y) continue;
      glm::dvec2 ta[3], tb[3];
      for (int k = 0; k < 3; ++k) {
        ta[k] = glm::dvec2(c.uv[3 * i + k]);
        tb[k] = glm::dvec2(c.uv[3 * j + k]);
      }
      const double area = intersection_area(ta, tb);
      const double scale = std::min(std::abs(signed_area(&c.uv[3 * i])), std::abs(signed_area(&c.uv[3 * j])));
      if (area > 1e-6 * scale) ++overlaps;
    }
  return overlaps;
}

// Validity by brute force: every kept triangle in exactly one chart, finite uv, positive area,
// shared vertices sharing uv, no two triangles of a chart overlapping (all pairs with
// overlapping boxes clipped).
void expect_valid(const Charted& a) {
  const size_t n = a.mesh.mesh.triangle_count();
  std::vector<int> seen(n, 0);
  for (size_t ci = 0; ci < a.charts.size(); ++ci) {
    const Chart& c = a.charts[ci];
    ASSERT_EQ(c.uv.size(), 3 * c.triangles.size());
    ASSERT_FALSE(c.triangles.empty());
    std::map<uint32_t, glm::vec2> uv_of_vertex;
    for (size_t i = 0; i < c.triangles.size(); ++i) {
      const uint32_t t = c.triangles[i];
      ASSERT_LT(t, n);
      ++seen[t];
      for (int k = 0; k < 3; ++k) {
        const glm::vec2 q = c.uv[3 * i + k];
        ASSERT_TRUE(std::isfinite(q.x) && std::isfinite(q.y));
        auto [it, inserted] = uv_of_vertex.emplace(a.mesh.mesh.indices[3 * t + k], q);
        EXPECT_EQ(it->second, q) << "chart " << ci << ": a vertex with two uvs";
      }
      EXPECT_GT(signed_area(&c.uv[3 * i]), 0) << "chart " << ci << " triangle " << t << " flipped";
    }
    const size_t overlaps = overlapping_pairs(c);
    EXPECT_EQ(overlaps, 0u) << "chart " << ci << " overlaps itself";
  }
  for (size_t t = 0; t < n; ++t) EXPECT_EQ(seen[t], 1) << "triangle " << t;
}

TEST(Parameterize, TheBruteForceCheckerSeesOverlaps) {
  // The checker itself must be able to fail: a hand-made chart with a triangle inside another,
  // one sharing an edge on the same side, one crossing, and a clean neighbour.
  Chart c;
  c.triangles = {0, 1, 2, 3, 4};
  c.uv = {{0, 0}, {4, 0}, {0, 4},           // big
          {0.5f, 0.5f}, {1, 0.5f}, {0.5f, 1},  // inside it
          {0, 0}, {4, 0}, {2, 1},           // same edge, same side
          {5, 0}, {6, 0}, {5, 1},           // apart
          {4, 0}, {5, 0}, {4, 1}};          // touches the first only at a corner
  EXPECT_EQ(overlapping_pairs(c), 2u);  // big/inside, big/same-side (the rest only touch)
  c.triangles.resize(4);
  c.uv.resize(12);
  c.uv[3] = {5, 1};  // "inside" moved to touch the apart one at a corner only
  c.uv[4] = {6, 1};
  c.uv[5] = {5, 2};
  EXPECT_EQ(overlapping_pairs(c), 1u);  // big/same-side
}

TEST(Parameterize, CorpusChartsAreValid) {
  for (const test::NamedMesh& nm : test::generated_corpus()) {
    SCOPED_TRACE(nm.name);
    Charted a = build(nm.mesh);
    expect_valid(a);
    EXPECT_EQ(a.report.charts, a.charts.size());
    EXPECT_EQ(a.report.orthographic + a.report.conformal, a.charts.size());
  }
}

TEST(Parameterize, MeshFilesChartsAreValid) {
  size_t charted = 0;
  for (const std::string& path : test::mesh_files(test::scratch_dir() + "/meshes")) {
    if (std::filesystem::path(path).filename() == "zero_area_face.obj") continue;  // nothing to chart
    SCOPED_TRACE(path);
    auto m = read_obj(path);
    ASSERT_TRUE(m) << m.message();
    Charted a = build(*m);
    expect_valid(a);
    const Quality q = atlas_quality(a);
    EXPECT_LE(q.distortion, 1.05);
    EXPECT_LE(q.spread, 0.25);
    ++charted;
  }
  EXPECT_GE(charted, test::shared_data().empty() ? 6u : 12u);
}

TEST(Parameterize, OrthographicChartsOfAPlaneHaveNoDistortion) {
  // A tilted plane, so the projection is not onto a coordinate plane.
  Mesh plane = test::plane_grid(20, 10, 4.f, 2.f);
  const glm::vec3 x = glm::normalize(glm::vec3(1, 1, 0)), y = glm::normalize(glm::vec3(-1, 1, 1));
  for (glm::vec3& p : plane.positions) p = p.x * x + p.y * glm::normalize(y - glm::dot(y, x) * x) + glm::vec3(3, -2, 7);
  Charted a = build(plane);
  ASSERT_EQ(a.charts.size(), 1u);
  EXPECT_FALSE(a.charts[0].conformal);
  expect_valid(a);
  for (size_t i = 0; i < a.charts[0].triangles.size(); ++i) {
    double distortion = 0, density = 0;
    triangle_quality(a.mesh.mesh, a.charts[0].triangles[i], &a.charts[0].uv[3 * i], &distortion, &density);
    EXPECT_NEAR(distortion, 1.0, 1e-4);
    EXPECT_NEAR(density, 1.0, 1e-4);  // uv area = surface area
  }
  // Its box starts at the origin and spans the plane's sides (principal axis along s).
  glm::vec2 lo(1e9f), hi(-1e9f);
  for (const glm::vec2& q : a.charts[0].uv) lo = glm::min(lo, q), hi = glm::max(hi, q);
  EXPECT_NEAR(lo.x, 0, 1e-5);
  EXPECT_NEAR(lo.y, 0, 1e-5);
  EXPECT_NEAR(hi.x, 4, 1e-3);
  EXPECT_NEAR(hi.y, 2, 1e-3);
}

TEST(Parameterize, LscmOfACutCylinderIsIsometric) {
  const Mesh cyl = test::open_cylinder(48, 16, 1.f, 2.f, 6.0f);
  auto cm = clean_mesh(cyl);
  ASSERT_TRUE(cm);
  // The whole developable sheet as one chart: LSCM must unroll it without distortion.
  std::vector<uint32_t> one(cm->mesh.triangle_count(), 0);
  ParameterizeOptions o;
  o.orthographic_max_deviation = 0;
  ParameterizeReport report;
  auto charts = parameterize_charts(*cm, one, 1, o, &report);
  ASSERT_TRUE(charts) << charts.message();
  ASSERT_EQ(charts->size(), 1u);
  EXPECT_TRUE((*charts)[0].conformal);
  EXPECT_EQ(report.splits, 0u);
  Charted a;
  a.mesh = std::move(*cm);
  a.charts = std::move(*charts);
  expect_valid(a);
  for (size_t i = 0; i < a.charts[0].triangles.size(); ++i) {
    double distortion = 0, density = 0;
    triangle_quality(a.mesh.mesh, a.charts[0].triangles[i], &a.charts[0].uv[3 * i], &distortion, &density);
    EXPECT_NEAR(distortion, 1.0, 1e-3);
    EXPECT_NEAR(density, 1.0, 1e-3);  // isometric once rescaled to the surface's area
  }
}

TEST(Parameterize, QualityTargetsOnGeneratedMeshes) {
  struct Case {
    const char* name;
    Mesh mesh;
  };
  for (const Case& c : {Case{"sphere", test::sphere(4)}, Case{"torus", test::torus(96, 48)},
                        Case{"bumpy_blob", test::bumpy_blob(5)}, Case{"open_cylinder", test::open_cylinder()},
                        Case{"terrain", test::terrain_with_holes(30000)},
                        Case{"noisy_surface", test::noisy_closed_surface(30000)}}) {
    SCOPED_TRACE(c.name);
    Charted a = build(c.mesh);
    const Quality q = atlas_quality(a);
    EXPECT_LE(q.distortion, 1.05);
    EXPECT_LE(q.spread, 0.25);
    // The library's own figures agree with the independent ones.
    EXPECT_NEAR(a.report.conformal_distortion, q.distortion, 1e-3);
    EXPECT_NEAR(a.report.density_spread, q.spread, 1e-3);
  }
}

TEST(Parameterize, ChartsThatCannotBeFlattenedAreSplitUntilValid) {
  // Closed surfaces given as a single chart: no valid flattening exists, the chart must be split
  // (recursively) and every piece be valid.
  for (const Mesh& m : {test::sphere(3), test::torus(32, 16), test::with_duplicate_faces(test::sphere(2), 2)}) {
    auto cm = clean_mesh(m);
    ASSERT_TRUE(cm);
    std::vector<uint32_t> one(cm->mesh.triangle_count(), 0);
    ParameterizeReport report;
    auto charts = parameterize_charts(*cm, one, 1, {}, &report);
    ASSERT_TRUE(charts) << charts.message();
    EXPECT_GT(report.splits, 0u);
    EXPECT_GT(charts->size(), 1u);
    Charted a;
    a.mesh = std::move(*cm);
    a.charts = std::move(*charts);
    expect_valid(a);
  }
}

TEST(Parameterize, DisconnectedChartsAreParameterisedPerPiece) {
  auto cm = clean_mesh(test::triangle_soup(50));
  ASSERT_TRUE(cm);
  std::vector<uint32_t> two(cm->mesh.triangle_count());
  for (size_t t = 0; t < two.size(); ++t) two[t] = uint32_t(t % 2);
  auto charts = parameterize_charts(*cm, two, 3, {});  // chart 2 empty
  ASSERT_TRUE(charts) << charts.message();
  EXPECT_EQ(charts->size(), 50u);
}

TEST(Parameterize, ResultDoesNotDependOnTheThreadCount) {
  const Mesh m = test::noisy_closed_surface(20000, 5);
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return build(m);
  };
  const Charted one = run(1), two = run(2), four = run(4);
  ASSERT_EQ(one.charts.size(), two.charts.size());
  ASSERT_EQ(one.charts.size(), four.charts.size());
  for (size_t i = 0; i < one.charts.size(); ++i) {
    EXPECT_EQ(one.charts[i].triangles, two.charts[i].triangles);
    EXPECT_EQ(one.charts[i].uv, two.charts[i].uv);
    EXPECT_EQ(one.charts[i].uv, four.charts[i].uv);
  }
}

TEST(Parameterize, InconsistentInputGivesErrors) {
  auto cm = clean_mesh(test::box());
  ASSERT_TRUE(cm);
  EXPECT_FALSE(parameterize_charts(*cm, std::vector<uint32_t>(5, 0), 1, {}));
  EXPECT_FALSE(parameterize_charts(*cm, std::vector<uint32_t>(12, 3), 2, {}));
  CleanMesh no_adjacency;
  no_adjacency.mesh = cm->mesh;
  auto r = parameterize_charts(no_adjacency, std::vector<uint32_t>(12, 0), 1, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("adjacency"), std::string::npos);
}

TEST(Parameterize, ConformalChartsKeepTheSurfaceArea) {
  Charted a = build(test::bumpy_blob(4));
  size_t conformal = 0;
  for (const Chart& c : a.charts) {
    double uv = 0, surface = 0;
    for (size_t i = 0; i < c.triangles.size(); ++i) {
      uv += signed_area(&c.uv[3 * i]);
      surface += a.mesh.mesh.area(c.triangles[i]);
    }
    EXPECT_NEAR(uv / surface, 1.0, 1e-4);
    conformal += c.conformal;
  }
  EXPECT_GT(conformal, 0u);
}

}  // namespace
}  // namespace machtex
