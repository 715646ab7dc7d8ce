// machtex cameras convert: a chain through every format comes back to the same cameras, and
// what a format cannot hold or read is one clear line and a non-zero exit.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "bake/cameras/import.h"
#include "common/test_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using test::expect_clean_failure;

std::string tool() { return MACHTEX_TOOL; }

// Three cameras every format can hold: square pixels, centred principal points, no skew or
// distortion; their photos exist (Bundler and Middlebury read sizes from the images).
std::vector<Camera> make_cameras(const std::string& dir) {
  fs::create_directories(dir + "/images");
  std::vector<Camera> cams;
  for (int i = 0; i < 3; ++i) {
    Camera c = look_at_camera("view_" + std::to_string(i), 64 + 16 * i, 48, 50.0 + 5 * i,
                              {3.0 * std::cos(i), 0.4 * i, 3.0 * std::sin(i)}, {0, 0.1, 0}, {0, 1, 0});
    c.image = dir + "/images/view_" + std::to_string(i) + ".png";
    EXPECT_TRUE(write_image_linear(c.image, Image(c.width, c.height, 3, 0.25f)));
    cams.push_back(c);
  }
  return cams;
}

void expect_same(const std::vector<Camera>& a, const std::vector<Camera>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].name);
    EXPECT_EQ(a[i].width, b[i].width);
    EXPECT_EQ(a[i].height, b[i].height);
    EXPECT_NEAR(a[i].fx, b[i].fx, 1e-9);
    EXPECT_NEAR(a[i].fy, b[i].fy, 1e-9);
    EXPECT_NEAR(a[i].cx, b[i].cx, 1e-9);
    EXPECT_NEAR(a[i].cy, b[i].cy, 1e-9);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[i].R[c][r], b[i].R[c][r], 1e-12);
      EXPECT_NEAR(a[i].t[r], b[i].t[r], 1e-12);
    }
    EXPECT_EQ(fs::weakly_canonical(a[i].image), fs::weakly_canonical(b[i].image));
  }
}

TEST(CamerasConvert, AChainThroughEveryFormatKeepsTheCameras) {
  const std::string dir = test::scratch_dir();
  const std::vector<Camera> cams = make_cameras(dir);
  ASSERT_TRUE(write_camera_json(dir + "/cameras.json", cams));
  const std::vector<std::string> chain = {dir + "/cameras.json", dir + "/colmap", dir + "/nerf/transforms.json",
                                          dir + "/bundle/bundle.out", dir + "/mb/scene_par.txt", dir + "/back.json"};
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    auto r = test::run_command(tool() + " cameras convert " + chain[i] + " " + chain[i + 1]);
    ASSERT_EQ(r.exit_code, 0) << chain[i] << " -> " << chain[i + 1] << ": " << r.err;
    EXPECT_NE(r.out.find("converted 3 cameras"), std::string::npos) << r.out;
    auto read = read_cameras(chain[i + 1]);
    ASSERT_TRUE(read) << read.message();
    expect_same(cams, *read);
  }
  const std::vector<CameraFormat> formats = {CameraFormat::json, CameraFormat::colmap, CameraFormat::nerf,
                                             CameraFormat::bundler, CameraFormat::middlebury, CameraFormat::json};
  for (size_t i = 0; i < chain.size(); ++i) {
    auto f = detect_camera_format(chain[i]);
    ASSERT_TRUE(f) << f.message();
    EXPECT_EQ(*f, formats[i]) << chain[i];
  }
}

TEST(CamerasConvert, WhatAFormatCannotHoldOrReadFailsCleanly) {
  const std::string dir = test::scratch_dir();
  std::vector<Camera> cams = make_cameras(dir);
  cams[1].skew = 0.5;
  cams[2].distortion.k3 = 0.01;
  ASSERT_TRUE(write_camera_json(dir + "/odd.json", cams));
  const std::string in = dir + "/odd.json";
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/colmap"), "skew",
                       dir + "/colmap/cameras.txt");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/transforms.json"),
                       "k3..k6", dir + "/transforms.json");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/b.out"),
                       "Bundler cannot store", dir + "/b.out");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/m_par.txt"),
                       "lens distortion", dir + "/m_par.txt");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/out.xyz"),
                       "cannot tell the camera format", dir + "/out.xyz");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + in + " " + dir + "/o.json --to polaroid"),
                       "unknown camera format 'polaroid'", dir + "/o.json");
  expect_clean_failure(test::run_command(tool() + " cameras convert " + dir + "/none.json " + dir + "/o.json"),
                       "no such file", dir + "/o.json");
  fs::create_directories(dir + "/junk");
  std::ofstream(dir + "/junk/notes.txt") << "these are not cameras\n";
  expect_clean_failure(test::run_command(tool() + " cameras convert " + dir + "/junk/notes.txt " + dir + "/o.json"),
                       "unknown camera file format", dir + "/o.json");
}

}  // namespace
}  // namespace machtex
