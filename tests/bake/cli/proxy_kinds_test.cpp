// Every kind of proxy end to end through the command line: a mesh file (PLY), a
// subdivision cage (OBJ with --subdiv), a volume the test writes itself (.vdb), and a visual hull
// carved by `machtex hull` from the photographs' silhouettes; each bakes a valid asset and
// renders a view. Bad proxy input: one clear line and a non-zero exit.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/mesh_io.h"
#include "geometry/volume.h"
#include "runtime/asset.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

constexpr double kRadius = 0.5;  // the photographed object: a sphere at the origin

// Eight cameras on a ring around the sphere, alternately above and below it; photographs of a
// bright sphere with a smooth colour ramp on a black background (so silhouettes threshold
// cleanly).
struct Capture {
  std::string dir, cameras;
  std::vector<Camera> cams;
};

Capture make_capture() {
  Capture c;
  c.dir = test::scratch_dir();
  fs::create_directories(c.dir + "/photos");
  for (int i = 0; i < 8; ++i) {
    const double a = 2.0 * M_PI * i / 8.0;
    const glm::dvec3 eye(3.0 * std::cos(a), i % 2 ? 1.2 : -0.8, 3.0 * std::sin(a));
    Camera cam = look_at_camera("cam_" + std::to_string(i), 128, 96, 40.0, eye, glm::dvec3(0), {0, 1, 0});
    Image photo(cam.width, cam.height, 3, 0.f);
    const glm::dvec3 o = cam.center();
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        // Ray through the pixel centre; inside the sphere's silhouette when it hits the sphere.
        const glm::dvec3 d_cam((x + 0.5 - cam.cx) / cam.fx, (y + 0.5 - cam.cy) / cam.fy, 1.0);
        const glm::dvec3 d = glm::normalize(glm::transpose(cam.R) * d_cam);
        const double b = glm::dot(o, d), disc = b * b - (glm::dot(o, o) - kRadius * kRadius);
        if (disc < 0 || -b - std::sqrt(disc) < 0) continue;
        const glm::dvec3 p = o + (-b - std::sqrt(disc)) * d;
        photo.set_rgb(x, y, glm::vec3(0.5f + 0.4f * float(p.x), 0.5f + 0.4f * float(p.y), 0.6f));
      }
    cam.image = c.dir + "/photos/" + cam.name + ".png";
    EXPECT_TRUE(write_image_linear(cam.image, photo));
    c.cams.push_back(cam);
  }
  c.cameras = c.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(c.cameras, c.cams));
  return c;
}

// Bakes `proxy` (with extra flags), checks the asset and renders cam_2 back: the sphere covers
// a good part of the frame.
void bake_and_render(const Capture& c, const std::string& proxy, const std::string& flags) {
  const std::string out = c.dir + "/asset.mtex";
  auto r = test::run_command(std::string(MACHTEX_TOOL) + " bake --proxy " + proxy + " --cameras " + c.cameras +
                             " --out " + out + " --texel-size 0.01 " + flags);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("proxy: "), std::string::npos) << r.out;
  auto asset = Asset::read(out);
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_GT(asset->view().texels.size, 5000u);
  EXPECT_GT(asset->view().sample_count(), asset->view().texels.size);
  auto rr = test::run_command(std::string(MACHTEX_TOOL) + " render " + out + " --cameras " + c.cameras +
                              " --camera cam_2 --mode fdi --out " + c.dir + "/render");
  ASSERT_EQ(rr.exit_code, 0) << rr.err;
  auto coverage = read_image_linear(c.dir + "/render/cam_2_coverage.png", 1);
  ASSERT_TRUE(coverage) << coverage.message();
  size_t covered = 0;
  for (float v : coverage->pixels) covered += v > 0.5f;
  // The sphere's silhouette covers about pi (0.5 f / 3)^2 pixels.
  const double expected = M_PI * std::pow(kRadius * c.cams[2].fx / 3.0, 2);
  EXPECT_GT(double(covered), 0.6 * expected) << covered;
  EXPECT_LT(double(covered), 1.4 * expected) << covered;
}

TEST(ProxyKinds, AMeshFile) {
  const Capture c = make_capture();
  const std::string proxy = c.dir + "/sphere.ply";
  ASSERT_TRUE(write_mesh(proxy, test::sphere(3, float(kRadius))));
  bake_and_render(c, proxy, "");
}

TEST(ProxyKinds, ASubdivisionCage) {
  const Capture c = make_capture();
  // A cube cage; its Catmull-Clark limit is a rounded box a little inside the cube.
  const std::string proxy = c.dir + "/cage.obj";
  std::ofstream(proxy) << "v -0.55 -0.55 -0.55\nv 0.55 -0.55 -0.55\nv -0.55 0.55 -0.55\nv 0.55 0.55 -0.55\n"
                          "v -0.55 -0.55 0.55\nv 0.55 -0.55 0.55\nv -0.55 0.55 0.55\nv 0.55 0.55 0.55\n"
                          "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  bake_and_render(c, proxy, "--subdiv catmull-clark --level 3");
}

TEST(ProxyKinds, AVolume) {
  const Capture c = make_capture();
  const std::string proxy = c.dir + "/sphere.vdb";
  ASSERT_TRUE(write_level_set(proxy, test::sphere(3, float(kRadius)), 0.02f));
  bake_and_render(c, proxy, "");
}

TEST(ProxyKinds, AVisualHull) {
  const Capture c = make_capture();
  const std::string hull = c.dir + "/hull.obj";
  auto r = test::run_command(std::string(MACHTEX_TOOL) + " hull --cameras " + c.cameras + " --images " + c.dir +
                             "/photos --silhouette-threshold 0.1 --dilate 0 --erode 0 --resolution 96 --out " + hull);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mean IoU"), std::string::npos) << r.out;
  bake_and_render(c, hull, "");
}

TEST(ProxyKinds, BadProxyInputFailsCleanly) {
  const Capture c = make_capture();
  auto expect_failure = [&](const std::string& proxy, const std::string& flags, const std::string& needle) {
    const std::string out = c.dir + "/bad.mtex";
    auto r = test::run_command(std::string(MACHTEX_TOOL) + " bake --proxy " + proxy + " --cameras " + c.cameras +
                               " --out " + out + " " + flags);
    EXPECT_NE(r.exit_code, 0) << proxy << " " << flags;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  };
  std::ofstream(c.dir + "/mesh.xyz") << "1 2 3\n";
  expect_failure(c.dir + "/mesh.xyz", "", "unknown mesh format");
  const std::string sphere = c.dir + "/sphere.vdb";
  ASSERT_TRUE(write_level_set(sphere, test::sphere(2, float(kRadius)), 0.05f));
  expect_failure(sphere, "--subdiv loop", "not a volume");
  expect_failure(sphere, "--grid nothing", "nothing");
  expect_failure(sphere, "--adaptivity 2", "--adaptivity");
  std::ofstream(c.dir + "/tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n";
  expect_failure(c.dir + "/tri.obj", "--subdiv loop", "Loop");
  expect_failure(c.dir + "/tri.obj", "--subdiv butterfly", "--subdiv");
  expect_failure(c.dir + "/tri.obj", "--remesh -1", "--remesh");
  expect_failure(c.dir + "/tri.obj", "--remesh-close 0.1", "--remesh");
}

}  // namespace
}  // namespace machtex
