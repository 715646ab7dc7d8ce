// The visual hull on analytic silhouettes of a sphere: the hull holds the sphere, its volume
// matches the exact hull of the same cones (computed here point by point), views that see part
// of the object carve nothing beyond their frame, and bad inputs are errors.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

#include "common/test_util.h"
#include "geometry/visual_hull.h"
#include "geometry/volume.h"

namespace machtex {
// Weak, so that this suite links while geometry/volume.cpp is still missing; the round trip
// through it is checked when it is there.
Result<Mesh> mesh_volume_file(const std::string& path, const VolumeMeshOptions& options, VolumeReport* report)
    __attribute__((weak));
namespace {

constexpr double kPi = 3.14159265358979323846;
const glm::dvec3 kCentre(0.1, -0.2, 0.3);
constexpr double kRadius = 0.5;

// The sphere's silhouette: pixels whose centre ray passes within kRadius of kCentre.
SilhouetteView sphere_view(const Camera& c) {
  SilhouetteView v;
  v.camera = c;
  v.inside.assign(size_t(c.width) * c.height, 0);
  const glm::dvec3 o = c.center();
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const glm::dvec3 d = c.pixel_ray({x + 0.5, y + 0.5});
      const glm::dvec3 oc = kCentre - o;
      const double along = glm::dot(oc, d);
      const double dist2 = glm::dot(oc, oc) - along * along;
      v.inside[size_t(y) * c.width + x] = along > 0 && dist2 < kRadius * kRadius;
    }
  return v;
}

// `count` cameras on a ring of radius `distance` around the sphere, `elevation` degrees above its
// equator, looking at its centre.
std::vector<SilhouetteView> ring(int count, double distance, double elevation, int width = 320, int height = 240,
                                 double hfov = 40) {
  std::vector<SilhouetteView> views;
  const double e = elevation * kPi / 180;
  for (int i = 0; i < count; ++i) {
    const double a = 2 * kPi * i / count;
    const glm::dvec3 eye = kCentre + distance * glm::dvec3(std::cos(e) * std::cos(a), std::sin(e), std::cos(e) * std::sin(a));
    views.push_back(sphere_view(
        look_at_camera("ring_" + std::to_string(i), width, height, hfov, eye, kCentre, {0, 1, 0})));
  }
  return views;
}

// The exact hull of the same cones, by the same rule (a view carves only what it sees; points
// seen by fewer than min_views views are carved), at one point.
bool in_exact_hull(const std::vector<SilhouetteView>& views, const glm::dvec3& p, int min_views) {
  int seen = 0;
  for (const SilhouetteView& v : views) {
    glm::dvec2 px;
    if (!v.camera.project(p, &px)) continue;
    if (px.x < 0 || px.y < 0 || px.x >= v.camera.width || px.y >= v.camera.height) continue;
    ++seen;
    const glm::dvec3 o = v.camera.center();
    const glm::dvec3 d = glm::normalize(p - o), oc = kCentre - o;
    const double along = glm::dot(oc, d);
    if (!(along > 0 && glm::dot(oc, oc) - along * along < kRadius * kRadius)) return false;
  }
  return seen >= min_views;
}

double exact_hull_volume(const std::vector<SilhouetteView>& views, int min_views) {
  const int n = 120;
  const double half = 2.0 * kRadius, step = 2 * half / n;
  size_t inside = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        inside += in_exact_hull(views, kCentre + glm::dvec3(-half + (i + 0.5) * step, -half + (j + 0.5) * step,
                                                               -half + (k + 0.5) * step), min_views);
  return double(inside) * step * step * step;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    v += glm::dot(glm::dvec3(m.vertex(t, 0)), glm::cross(glm::dvec3(m.vertex(t, 1)), glm::dvec3(m.vertex(t, 2))));
  return v / 6;
}

// Every directed edge once and its reverse once: closed and consistently oriented.
bool closed_and_oriented(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) ++directed[{m.indices[3 * t + c], m.indices[3 * t + (c + 1) % 3]}];
  size_t repeated = 0, unmatched = 0;
  for (const auto& [e, n] : directed) {
    repeated += n != 1;
    auto it = directed.find({e.second, e.first});
    unmatched += it == directed.end() || it->second != 1;
  }
  if (repeated || unmatched)
    ADD_FAILURE() << repeated << " directed edges used more than once, " << unmatched << " without their reverse, of "
                  << directed.size();
  return repeated == 0 && unmatched == 0;
}

// The hull holds the sphere: no hull vertex lies inside it by more than `tolerance`.
double deepest_vertex(const Mesh& m) {
  double r = 1e30;
  for (const glm::vec3& p : m.positions) r = std::min(r, glm::length(glm::dvec3(p) - kCentre));
  return r;
}

// A pixel at the ring's distance plus one voxel: how far inside the sphere a correct hull's
// surface may dip through sampling alone.
double tolerance(const HullReport& r, const std::vector<SilhouetteView>& views) {
  const Camera& c = views.front().camera;
  return r.voxel_size + glm::length(c.center() - kCentre) / c.fx;
}

TEST(VisualHull, SphereFromARingHoldsTheSphereAndMatchesTheExactHull) {
  const auto views = ring(12, 3.0, 15.0);
  HullOptions o;
  o.resolution = 96;
  auto hull = carve_visual_hull(views, o);
  ASSERT_TRUE(hull) << hull.message();
  const Mesh& m = hull->mesh;
  ASSERT_GT(m.triangle_count(), 1000u);
  EXPECT_EQ(hull->report.triangles, m.triangle_count());
  EXPECT_TRUE(closed_and_oriented(m));
  const double volume = signed_volume(m);
  EXPECT_GT(volume, 0) << "the mesh faces inward";

  const double tol = tolerance(hull->report, views);
  EXPECT_GE(deepest_vertex(m), kRadius - tol);
  const Bounds3 b = bounds(m);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(b.min[a], kCentre[a] - kRadius + tol) << a;
    EXPECT_GE(b.max[a], kCentre[a] + kRadius - tol) << a;
  }
  // The automatic box holds the hull and is not much larger (a ring of cameras looking down
  // leaves the bottom under-constrained: the hull reaches below the sphere).
  const float slack = 0.25f * std::max({b.extent().x, b.extent().y, b.extent().z});
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(hull->report.box.min[a], b.min[a]) << a;
    EXPECT_GE(hull->report.box.max[a], b.max[a]) << a;
    EXPECT_GE(hull->report.box.min[a], b.min[a] - slack) << a;
    EXPECT_LE(hull->report.box.max[a], b.max[a] + slack) << a;
  }
  EXPECT_EQ(std::max({hull->report.dims.x, hull->report.dims.y, hull->report.dims.z}), 96);

  const double sphere = 4.0 / 3.0 * kPi * kRadius * kRadius * kRadius;
  const double exact = exact_hull_volume(views, o.min_views);
  EXPECT_GT(exact, sphere);
  EXPECT_LT(exact, 1.25 * sphere);  // 12 views: the cones' polygonal intersection
  EXPECT_NEAR(volume / exact, 1.0, 0.03) << "volume " << volume << ", exact hull " << exact << ", sphere " << sphere;
  // Occupied voxels agree with the mesh's volume.
  const double voxel3 = std::pow(hull->report.voxel_size, 3);
  EXPECT_NEAR(double(hull->report.occupied_voxels) * voxel3 / volume, 1.0, 0.03);
}

TEST(VisualHull, MoreViewsCarveTighter) {
  HullOptions o;
  o.resolution = 64;
  auto few = carve_visual_hull(ring(6, 3.0, 15.0), o);
  auto many = carve_visual_hull(ring(16, 3.0, 15.0), o);
  ASSERT_TRUE(few) << few.message();
  ASSERT_TRUE(many) << many.message();
  EXPECT_LT(signed_volume(many->mesh), signed_volume(few->mesh));
}

TEST(VisualHull, AViewCarvesOnlyWhatItSees) {
  auto views = ring(12, 3.0, 15.0);
  HullOptions o;
  o.resolution = 96;
  auto base = carve_visual_hull(views, o);
  ASSERT_TRUE(base) << base.message();
  // A camera so close that the sphere fills its frame and more (every pixel is object), and one
  // whose frame cuts the sphere off on one side: neither may carve what lies beyond its frame.
  views.push_back(sphere_view(look_at_camera("close", 160, 120, 40, kCentre + glm::dvec3(0, 0.2, 0.8), kCentre,
                                             {0, 1, 0})));
  views.push_back(sphere_view(look_at_camera("cut", 160, 120, 40, kCentre + glm::dvec3(1.8, 0.3, 0.2),
                                             kCentre + glm::dvec3(0, 0, 0.45), {0, 1, 0})));
  size_t border_pixels = 0, inside = 0;
  const SilhouetteView& cut = views.back();
  for (int y = 0; y < cut.camera.height; ++y)
    for (int x = 0; x < cut.camera.width; ++x)
      if (cut.inside[size_t(y) * cut.camera.width + x]) {
        ++inside;
        border_pixels += x == 0 || y == 0 || x == cut.camera.width - 1 || y == cut.camera.height - 1;
      }
  ASSERT_GT(border_pixels, 0u) << "the 'cut' view must lose part of the sphere at its frame";
  ASSERT_LT(inside, size_t(cut.camera.width) * cut.camera.height);
  for (uint8_t b : views[views.size() - 2].inside) ASSERT_EQ(b, 1) << "the 'close' view must be all object";

  auto hull = carve_visual_hull(views, o);
  ASSERT_TRUE(hull) << hull.message();
  EXPECT_TRUE(closed_and_oriented(hull->mesh));
  EXPECT_GE(deepest_vertex(hull->mesh), kRadius - tolerance(hull->report, views));
  EXPECT_NEAR(signed_volume(hull->mesh) / signed_volume(base->mesh), 1.0, 0.03);
}

TEST(VisualHull, GivenBoxIsCarvedAsItIsAndTheCutIsClosed) {
  const auto views = ring(12, 3.0, 15.0);
  HullOptions o;
  o.resolution = 64;
  o.box.min = glm::vec3(kCentre - glm::dvec3(0.7));
  o.box.max = glm::vec3(kCentre + glm::dvec3(0.7, 0.0, 0.7));  // the upper half is cut off
  auto hull = carve_visual_hull(views, o);
  ASSERT_TRUE(hull) << hull.message();
  EXPECT_TRUE(closed_and_oriented(hull->mesh));
  EXPECT_GT(signed_volume(hull->mesh), 0);
  const Bounds3 b = bounds(hull->mesh);
  EXPECT_LE(b.max.y, float(kCentre.y) + 1e-3f);
  EXPECT_NEAR(hull->report.voxel_size, 1.4 / 64, 1e-6);
}

TEST(VisualHull, SilhouettesThatCarveEverythingAreAnError) {
  auto views = ring(8, 3.0, 15.0);
  for (auto& v : views) std::fill(v.inside.begin(), v.inside.end(), uint8_t(0));
  auto hull = carve_visual_hull(views, HullOptions{});
  ASSERT_FALSE(hull);
  EXPECT_NE(hull.message().find("carve everything away"), std::string::npos) << hull.message();

  // One empty silhouette among good ones carves everything too, and is named.
  views = ring(8, 3.0, 15.0);
  std::fill(views[3].inside.begin(), views[3].inside.end(), uint8_t(0));
  HullOptions o;
  o.resolution = 32;
  hull = carve_visual_hull(views, o);
  ASSERT_FALSE(hull);
  EXPECT_NE(hull.message().find("carve everything away"), std::string::npos) << hull.message();
  EXPECT_NE(hull.message().find("ring_3"), std::string::npos) << hull.message();

}

TEST(VisualHull, BadInputsAreErrors) {
  auto views = ring(8, 3.0, 15.0, 64, 48);
  HullOptions o;
  EXPECT_FALSE(carve_visual_hull({}, o));

  auto bad = views;
  bad[2].inside.resize(10);
  auto r = carve_visual_hull(bad, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("ring_2"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("mask"), std::string::npos) << r.message();

  bad = views;
  bad[1].camera.fx = std::nan("");
  EXPECT_FALSE(carve_visual_hull(bad, o));

  HullOptions res = o;
  res.resolution = 4;
  r = carve_visual_hull(views, res);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("resolution"), std::string::npos);
  HullOptions mv = o;
  mv.min_views = 0;
  EXPECT_FALSE(carve_visual_hull(views, mv));
  mv.min_views = 9;
  r = carve_visual_hull(views, mv);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("min_views"), std::string::npos);
  HullOptions ad = o;
  ad.adaptivity = 2.f;
  EXPECT_FALSE(carve_visual_hull(views, ad));

  // A box behind every camera.
  HullOptions box = o;
  box.box.min = glm::vec3(20, 20, 20);
  box.box.max = glm::vec3(21, 21, 21);
  r = carve_visual_hull(views, box);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("no view sees the box"), std::string::npos) << r.message();
}

TEST(VisualHull, WritesALevelSetNamedHull) {
  HullOptions o;
  o.resolution = 48;
  auto hull = carve_visual_hull(ring(8, 3.0, 15.0), o);
  ASSERT_TRUE(hull) << hull.message();
  const std::string path = test::scratch_dir() + "/hull.vdb";
  ASSERT_TRUE(write_hull_vdb(path, *hull));
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  ASSERT_GT(bytes.size(), 1000u);
  int64_t magic = 0;
  std::memcpy(&magic, bytes.data(), 8);
  EXPECT_EQ(magic, 0x56444220) << "not an OpenVDB file";
  EXPECT_NE(bytes.find("hull"), std::string::npos);
  EXPECT_NE(bytes.find("level set"), std::string::npos) << "grid class metadata";

  Status bad = write_hull_vdb("/nonexistent-dir/x/hull.vdb", *hull);
  EXPECT_FALSE(bad);
  EXPECT_NE(bad.message().find("hull.vdb"), std::string::npos);

  VolumeMeshOptions vo;
  vo.grid = "hull";
  VolumeReport vr;
  auto again = mesh_volume_file(path, vo, &vr);
  ASSERT_TRUE(again) << again.message();
  EXPECT_TRUE(vr.level_set);
  EXPECT_NEAR(vr.voxel_size, hull->report.voxel_size, 1e-9);
  EXPECT_NEAR(signed_volume(*again) / signed_volume(hull->mesh), 1.0, 1e-3);
}

}  // namespace
}  // namespace machtex
