// `machtex hull`: visual hulls of a sphere from thresholded photos and from masks, bad input,\nand the dino.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bake/silhouette.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
using test::line_count;

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
const glm::dvec3 kCentre(0.0, 0.1, 0.0);
constexpr double kRadius = 0.4;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

// Eight cameras on a ring around a grey sphere on black; photos in DIR/photos, masks in DIR/masks.
struct Capture {
  std::string dir, cameras;
  std::vector<Camera> cams;
};

Capture sphere_capture(bool black = false) {
  Capture c;
  c.dir = test::scratch_dir();
  fs::create_directories(c.dir + "/photos");
  fs::create_directories(c.dir + "/masks");
  for (int i = 0; i < 8; ++i) {
    const double a = 2 * kPi * i / 8;
    const glm::dvec3 eye = kCentre + 2.5 * glm::dvec3(std::cos(a), 0.35, std::sin(a));
    Camera cam = look_at_camera("cam_" + std::to_string(i), 160, 120, 40, eye, kCentre, {0, 1, 0});
    Image photo(cam.width, cam.height, 3, 0.f), mask(cam.width, cam.height, 1, 0.f);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const glm::dvec3 d = cam.pixel_ray({x + 0.5, y + 0.5}), oc = kCentre - cam.center();
        const double along = glm::dot(oc, d);
        if (!black && along > 0 && glm::dot(oc, oc) - along * along < kRadius * kRadius) {
          photo.set_rgb(x, y, glm::vec3(0.3f, 0.25f, 0.2f));
          mask.at(x, y) = 1.f;
        }
      }
    cam.image = c.dir + "/photos/" + cam.name + ".png";
    EXPECT_TRUE(write_image_linear(cam.image, photo));
    EXPECT_TRUE(write_image_raw8(c.dir + "/masks/" + cam.name + ".png", mask));
    c.cams.push_back(cam);
  }
  c.cameras = c.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(c.cameras, c.cams));
  return c;
}

std::string hull_cmd(const std::string& cameras, const std::string& out) {
  return std::string(MACHTEX_TOOL) + " hull --cameras " + cameras + " --out " + out;
}

TEST(HullCommand, SphereFromThresholdedPhotos) {
  Capture c = sphere_capture();
  const std::string out = c.dir + "/hull.obj", json = c.dir + "/hull.json";
  auto r = test::run_command(hull_cmd(c.cameras, out) +
                             " --silhouette-threshold 0.1 --dilate 0 --erode 0 --resolution 64 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mean IoU "), std::string::npos) << r.out;
  auto mesh = read_obj(out);
  ASSERT_TRUE(mesh) << mesh.message();
  EXPECT_GT(mesh->triangle_count(), 500u);
  const nlohmann::json j = read_json(json);
  EXPECT_GE(j["mean_iou"].get<double>(), 0.97) << r.out;
  EXPECT_EQ(j["views"].get<int>(), 8);
  EXPECT_EQ(j["per_view"].size(), 8u);
  EXPECT_EQ(j["triangles"].get<size_t>(), mesh->triangle_count());
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(j["box"]["min"][a].get<double>(), kCentre[a] - kRadius * 0.98);
    EXPECT_GE(j["box"]["max"][a].get<double>(), kCentre[a] + kRadius * 0.98);
  }
  EXPECT_TRUE(fs::exists(c.dir + "/hull_iou/cam_3.png"));
  EXPECT_TRUE(fs::exists(c.dir + "/hull_iou/cam_3_silhouette.png"));
}

TEST(HullCommand, SphereFromMasksAsAVolume) {
  Capture c = sphere_capture();
  const std::string out = c.dir + "/hull.vdb", json = c.dir + "/hull.json";
  // Four views, listed by image file name and by camera name.
  std::ofstream(c.dir + "/views.txt") << "# the good ones\ncam_0.png\n\ncam_2\ncam_4.png\ncam_6\n";
  auto r = test::run_command(hull_cmd(c.cameras, out) + " --masks " + c.dir + "/masks --views " + c.dir +
                             "/views.txt --resolution 48 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out));
  EXPECT_GT(fs::file_size(out), 1000u);
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["views"].get<int>(), 4);
  EXPECT_EQ(j["silhouettes"]["source"], "masks");
  EXPECT_GE(j["mean_iou"].get<double>(), 0.97) << r.out;
}

TEST(HullCommand, BadInputs) {
  Capture c = sphere_capture(/*black=*/true);
  const std::string out = c.dir + "/hull.obj";
  // All-black photos: the silhouettes carve everything away.
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --resolution 32"), "carve everything away",
                       out);
  // A missing photo.
  fs::remove(c.cams[2].image);
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out)), "cam_2.png", out);
  // Masks folder without the mask.
  fs::remove(c.dir + "/masks/cam_5.png");
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --masks " + c.dir + "/masks"), "cam_5.png",
                       out);
  // Unreadable and unknown camera files.
  std::ofstream(c.dir + "/garbage.txt") << "these are not cameras\n";
  expect_clean_failure(test::run_command(hull_cmd(c.dir + "/garbage.txt", out)), "garbage.txt", out);
  expect_clean_failure(test::run_command(hull_cmd(c.dir + "/absent.json", out)), "absent.json", out);
  // A views list naming an unknown image; bad options.
  std::ofstream(c.dir + "/views.txt") << "cam_1.png\nnope.png\n";
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --views " + c.dir + "/views.txt"), "nope.png",
                       out);
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, c.dir + "/hull.ply")), "--out", c.dir + "/hull.ply");
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --resolution 2"), "--resolution", out);
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --box 1 1 1 0 0 0"), "--box", out);
  expect_clean_failure(test::run_command(hull_cmd(c.cameras, out) + " --silhouette-channel hue"),
                       "--silhouette-channel", out);
}

TEST(HullCommand, DinoSparseRing) {
  const std::string data = test::shared_data();
  if (data.empty()) GTEST_SKIP() << "shared data folder not found";
  const std::string dino = data + "/dinoSparseRing";
  if (!fs::exists(dino + "/dinoSR_par.txt")) GTEST_SKIP() << dino << " not found";
  const std::string dir = test::scratch_dir(), out = dir + "/dino_hull.obj", json = dir + "/dino_hull.json";
  auto r = test::run_command(std::string(MACHTEX_TOOL) + " hull --cameras " + dino + "/dinoSR_par.txt --images " +
                             dino + " --silhouette-threshold 0.19 --dilate 10 --erode 7 --views " + dino +
                             "/dinoSR_good_silhouette_images.txt --resolution 160 --out " + out + " --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::cout << r.out;
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["views"].get<int>(), 15);
  const double mean = j["mean_iou"].get<double>();
  EXPECT_GE(mean, 0.95) << r.out;
  // The README's tight box, shrunk by 5% of its size on each side, lies inside the hull's box.
  const glm::dvec3 lo(-0.061897, -0.018874, -0.057845), hi(0.010897, 0.068227, 0.015495);
  const glm::dvec3 shrink = 0.05 * (hi - lo);
  const char* axis = "xyz";
  for (int a = 0; a < 3; ++a) {
    const double h0 = j["box"]["min"][a].get<double>(), h1 = j["box"]["max"][a].get<double>();
    std::cout << "hull box " << axis[a] << ": " << h0 << " .. " << h1 << "  (README " << lo[a] << " .. " << hi[a]
              << ")\n";
    EXPECT_LE(h0, lo[a] + shrink[a]) << axis[a];
    EXPECT_GE(h1, hi[a] - shrink[a]) << axis[a];
  }
  RecordProperty("mean_iou", std::to_string(mean));
  EXPECT_TRUE(fs::exists(dir + "/dino_hull_iou/dinoSR0001.png"));
}

}  // namespace
}  // namespace machtex
