// `machtex eval`: leave-one-out end to end on a plane seen through a distorting lens, views\nwithout coverage, bad input, and the dino with its visual hull.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bake/bake_fixture.h"
#include "bake/eval/eval.h"
#include "bake/silhouette.h"
#include "common/test_util.h"
#include "bake/eval/lens_test_util.h"
#include "geometry/mesh.h"
#include "geometry/obj_io.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
namespace fs = std::filesystem;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

struct LensCapture {
  std::string dir, cameras, proxy;
  std::vector<Camera> cams;
};

Image photograph_plane_through_lens(const Camera& cam) {
  return test::photograph_plane(cam, -1.f, 4.f, 3.f, [&cam](const glm::dvec2& pixel) {
    return glm::normalize(glm::transpose(cam.R) * glm::dvec3(test::undistort_normalised(cam, pixel), 1.0));
  });
}

LensCapture lens_capture(std::vector<Camera> cams, bool distort = true) {
  LensCapture f;
  f.dir = test::scratch_dir();
  fs::create_directories(f.dir + "/photos");
  for (Camera& c : cams) {
    if (distort) c.distortion.k1 = -0.12, c.distortion.k2 = 0.02, c.distortion.p1 = 0.001;
    c.image = f.dir + "/photos/" + c.name + ".png";
    EXPECT_TRUE(write_image_linear(c.image, photograph_plane_through_lens(c)));
  }
  f.cams = cams;
  f.cameras = f.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(f.cameras, f.cams));
  f.proxy = f.dir + "/plane.obj";
  EXPECT_TRUE(write_obj(f.proxy, test::textured_plane(-1.f, 4.f, 3.f)));
  return f;
}

std::string eval_cmd(const std::string& proxy, const std::string& cameras, const std::string& out) {
  return std::string(MACHTEX_TOOL) + " eval --proxy " + proxy + " --cameras " + cameras + " --out " + out;
}

const char* const kModes[] = {"nearest", "linear", "fdi"};
const char* const kKeys[] = {"psnr", "ssim", "mach_bands", "spurious_mach_bands", "missing_mach_bands", "mach_f1",
                             "edge_fidelity"};

// What holds by construction for any measured view's figures.
void expect_consistent_view(const nlohmann::json& v) {
  ASSERT_FALSE(v["skipped"].get<bool>()) << v.dump();
  EXPECT_LE(v["coverage_pixels"].get<size_t>(), v["proxy_pixels"].get<size_t>());
  EXPECT_LE(v["eroded_pixels"].get<size_t>(), v["coverage_pixels"].get<size_t>());
  EXPECT_GT(v["eroded_pixels"].get<size_t>(), 0u);
  for (const char* mode : kModes) {
    const nlohmann::json& m = v["modes"][mode];
    for (const char* key : kKeys) ASSERT_TRUE(m.contains(key)) << mode << " " << key;
    const double f1 = m["mach_f1"].get<double>(), bands = m["mach_bands"].get<double>();
    EXPECT_GE(f1, 0.0);
    EXPECT_LE(f1, 1.0);
    EXPECT_LE(m["spurious_mach_bands"].get<double>(), bands);
    EXPECT_LE(m["missing_mach_bands"].get<double>(), v["photo_mach_bands"].get<double>());
    EXPECT_LE(bands, v["eroded_pixels"].get<double>());
    EXPECT_GE(m["ssim"].get<double>(), -1.0);
    EXPECT_LE(m["ssim"].get<double>(), 1.0);
    EXPECT_TRUE(std::isfinite(m["psnr"].get<double>()));
  }
}

// The means in "modes" are the means of the measured views' values.
void expect_means(const nlohmann::json& j) {
  for (const char* mode : kModes)
    for (const char* key : {"psnr", "ssim", "mach_bands", "spurious_mach_bands", "mach_f1"}) {
      double sum = 0;
      int n = 0;
      for (const auto& v : j["views"])
        if (!v["skipped"].get<bool>()) sum += v["modes"][mode][key].get<double>(), ++n;
      ASSERT_GT(n, 0);
      EXPECT_NEAR(j["modes"][mode][key].get<double>(), sum / n, 1e-9 * (1 + std::abs(sum))) << mode << " " << key;
    }
}

// A camera that looks away from the plane: held out, its render covers nothing, so it is
// reported and skipped; when it is the only view evaluated, that is an error.

// The real-data test: dinoSparseRing (16 photos 640x480, Middlebury cameras) with its visual hull
// as the proxy, two held-out views.

TEST(EvalCommand, PlaneThroughADistortingLens) {
  const LensCapture f = lens_capture(test::plane_cameras(5, 128, 96));
  const std::string out = f.dir + "/eval", json = f.dir + "/eval.json";
  auto r = test::run_command(eval_cmd(f.proxy, f.cameras, out) + " --every 2 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::cout << r.out;
  EXPECT_NE(r.out.find("mean over 3 views"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["cameras"].get<int>(), 5);
  EXPECT_EQ(j["evaluated_views"].get<int>(), 3);
  ASSERT_EQ(j["views"].size(), 3u);
  const int expected_cameras[] = {0, 2, 4};
  for (size_t i = 0; i < 3; ++i) {
    const nlohmann::json& v = j["views"][i];
    EXPECT_EQ(v["camera"].get<int>(), expected_cameras[i]);
    EXPECT_EQ(v["name"].get<std::string>(), "cam_" + std::to_string(expected_cameras[i]));
    expect_consistent_view(v);
    // The plane fills most of the frame.
    EXPECT_GT(v["coverage_pixels"].get<double>(), 0.5 * 128 * 96);
  }
  expect_means(j);
  // The proxy is exact, so every held-out view is reconstructed well in every mode: measured
  // 35.7-37.5 dB; with the comparison frame half a pixel off (the photo resampled at s + (0.5, 0))
  // it was 31.7-33.4 dB, and without the undistortion the corners are off by ~2.5 px.
  for (const auto& v : j["views"])
    for (const char* mode : kModes) EXPECT_GT(v["modes"][mode]["psnr"].get<double>(), 34.5) << v["name"] << " " << mode;
  for (const int c : expected_cameras)
    for (const char* mode : kModes)
      EXPECT_TRUE(fs::exists(out + "/cam_" + std::to_string(c) + "_" + mode + ".png")) << c << " " << mode;
  auto side = read_image_linear(out + "/cam_2_fdi.png", 3);
  ASSERT_TRUE(side) << side.message();
  EXPECT_EQ(side->width, 3 * 128);
  EXPECT_EQ(side->height, 96);

  // With --masks, the held-out photo's mask leaves its masked pixels out of the comparison.
  fs::create_directories(f.dir + "/masks");
  for (const Camera& c : f.cams) {
    Image mask(c.width, c.height, 1, 1.f);
    if (c.name == "cam_2")
      for (int y = 30; y < 60; ++y)
        for (int x = 40; x < 80; ++x) mask.at(x, y) = 0.f;
    ASSERT_TRUE(write_image_raw8(f.dir + "/masks/" + c.name + ".png", mask));
  }
  const std::string json_masked = f.dir + "/eval_masked.json";
  r = test::run_command(eval_cmd(f.proxy, f.cameras, f.dir + "/eval_masked") + " --every 2 --masks " + f.dir +
                        "/masks --json " + json_masked);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json jm = read_json(json_masked);
  EXPECT_TRUE(jm["masks"]["from_folder"].get<bool>());
  const double before = j["views"][1]["coverage_pixels"].get<double>();
  const double after = jm["views"][1]["coverage_pixels"].get<double>();
  EXPECT_LE(after, before - 0.9 * 40 * 30) << "cam_2";
  EXPECT_GE(after, before - 1.2 * 40 * 30) << "cam_2";
  expect_consistent_view(jm["views"][1]);
}

TEST(EvalCommand, ViewWithoutCoverageIsSkippedOrFails) {
  std::vector<Camera> cams = test::plane_cameras(3, 96, 72);
  cams.insert(cams.begin(), look_at_camera("away", 96, 72, 50.0, {1.0, -5.0, 1.6}, {1.0, -10.0, 1.6}, {0, 0, 1}));
  const LensCapture f = lens_capture(cams, false);
  const std::string out = f.dir + "/eval", json = f.dir + "/eval.json";
  auto r = test::run_command(eval_cmd(f.proxy, f.cameras, out) + " --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("skipped: the proxy is not in view"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["evaluated_views"].get<int>(), 4);
  EXPECT_EQ(j["measured_views"].get<int>(), 3);
  EXPECT_TRUE(j["views"][0]["skipped"].get<bool>());
  EXPECT_EQ(j["views"][0]["skip_reason"].get<std::string>(), "the proxy is not in view");
  EXPECT_FALSE(j["views"][0].contains("modes"));
  EXPECT_FALSE(fs::exists(out + "/away_fdi.png"));
  for (size_t i = 1; i < 4; ++i) expect_consistent_view(j["views"][i]);
  expect_means(j);

  const std::string out2 = f.dir + "/eval2", json2 = f.dir + "/eval2.json";
  auto r2 = test::run_command(eval_cmd(f.proxy, f.cameras, out2) + " --every 4 --json " + json2);
  expect_clean_failure(r2, "no evaluated view could be measured (away: the proxy is not in view)", json2, out2);
}

TEST(EvalCommand, BadInputs) {
  const LensCapture f = lens_capture(test::plane_cameras(3, 64, 48), false);
  const std::string out = f.dir + "/eval", json = f.dir + "/eval.json";
  auto cmd = [&](const std::string& proxy, const std::string& cameras) {
    return eval_cmd(proxy, cameras, out) + " --json " + json;
  };

  // Fewer than two cameras.
  const std::string one = f.dir + "/one.json";
  ASSERT_TRUE(write_camera_json(one, {f.cams[0]}));
  expect_clean_failure(test::run_command(cmd(f.proxy, one)), "leave-one-out needs at least 2 cameras, the file has 1",
                       json, out);
  // --every below 1.
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --every 0"), "--every must be at least 1", json,
                       out);
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --every -3"), "--every must be at least 1", json,
                       out);
  // A missing image.
  std::vector<Camera> missing = f.cams;
  missing[1].image = f.dir + "/photos/nowhere.png";
  const std::string missing_json = f.dir + "/missing.json";
  ASSERT_TRUE(write_camera_json(missing_json, missing));
  expect_clean_failure(test::run_command(cmd(f.proxy, missing_json)), "nowhere.png", json, out);
  // --images pointing at a folder without the photos.
  fs::create_directories(f.dir + "/empty");
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --images " + f.dir + "/empty"), "cam_0.png", json,
                       out);
  // Bad proxies: missing, and not a mesh.
  expect_clean_failure(test::run_command(cmd(f.dir + "/no_proxy.obj", f.cameras)), "no_proxy.obj", json, out);
  std::ofstream(f.dir + "/garbage.ply") << "this is not a mesh\n";
  expect_clean_failure(test::run_command(cmd(f.dir + "/garbage.ply", f.cameras)), "garbage.ply", json, out);
  // Bad bake and blend options are the bake's and the render's messages.
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --exposure maybe"), "--exposure must be auto or off",
                       json, out);
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --k 0"), "--k must be between 1 and", json, out);
  // A missing mask folder.
  expect_clean_failure(test::run_command(cmd(f.proxy, f.cameras) + " --masks " + f.dir + "/no_masks"), "no_masks", json,
                       out);
}

// --texture-space volume with --mesh: one bake per held-out view, measured on another mesh of the
// surface (the plane cut 8 times finer gives the proxy's own figures); --mesh alone is refused.
TEST(EvalCommand, AVolumeBakeIsMeasuredOnAnotherMesh) {
  const LensCapture f = lens_capture(test::plane_cameras(3, 64, 48), false);
  auto proxy = read_obj(f.proxy);
  ASSERT_TRUE(proxy) << proxy.message();
  const std::string fine = f.dir + "/fine.obj";
  ASSERT_TRUE(write_obj(fine, refine_uniform(*proxy, 8)));
  const std::string base = eval_cmd(f.proxy, f.cameras, f.dir + "/eval") + " --every 2 --texture-space volume";
  auto own = test::run_command(base + " --json " + f.dir + "/own.json");
  ASSERT_EQ(own.exit_code, 0) << own.err;
  auto other = test::run_command(base + " --mesh " + fine + " --json " + f.dir + "/fine.json");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_NE(other.out.find("played on " + fine), std::string::npos) << other.out;
  const nlohmann::json a = read_json(f.dir + "/own.json"), b = read_json(f.dir + "/fine.json");
  EXPECT_EQ(a["texture_space"], "volume");
  EXPECT_TRUE(a["mesh"].is_null());
  EXPECT_EQ(b["mesh"], fine);
  EXPECT_GT(b["voxels"].get<size_t>(), 0u);
  for (const char* mode : kModes)
    EXPECT_NEAR(b["modes"][mode]["psnr"].get<double>(), a["modes"][mode]["psnr"].get<double>(), 0.01) << mode;
  expect_clean_failure(test::run_command(eval_cmd(f.proxy, f.cameras, f.dir + "/x") + " --mesh " + fine + " --json " +
                                         f.dir + "/x.json"),
                       "--mesh needs --texture-space volume", f.dir + "/x.json", f.dir + "/x");
}

TEST(EvalCommand, DinoSparseRingWithItsVisualHull) {
  const std::string data = test::shared_data();
  if (data.empty()) GTEST_SKIP() << "shared data folder not found";
  const std::string dino = data + "/dinoSparseRing";
  if (!fs::exists(dino + "/dinoSR_par.txt")) GTEST_SKIP() << dino << " not found";
  const std::string dir = test::scratch_dir(), hull = dir + "/hull.obj";
  auto h = test::run_command(std::string(MACHTEX_TOOL) + " hull --cameras " + dino + "/dinoSR_par.txt --images " +
                             dino + " --silhouette-threshold 0.19 --dilate 10 --erode 7 --views " + dino +
                             "/dinoSR_good_silhouette_images.txt --resolution 160 --out " + hull);
  ASSERT_EQ(h.exit_code, 0) << h.err;
  const std::string out = dir + "/eval", json = dir + "/eval.json";
  auto r = test::run_command(eval_cmd(hull, dino + "/dinoSR_par.txt", out) + " --images " + dino +
                             " --every 8 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::cout << r.out;
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["cameras"].get<int>(), 16);
  ASSERT_EQ(j["views"].size(), 2u);
  EXPECT_EQ(j["measured_views"].get<int>(), 2);
  for (const char* mode : kModes)
    for (const char* key : kKeys) ASSERT_TRUE(j["modes"][mode].contains(key)) << mode << " " << key;
  SilhouetteOptions so;  // the README's recipe
  so.dilate = 10;
  so.erode = 7;
  for (const auto& v : j["views"]) {
    expect_consistent_view(v);
    const std::string name = v["name"].get<std::string>();
    for (const char* mode : kModes) {
      const double p = v["modes"][mode]["psnr"].get<double>();
      // Measured 17.0-21.5 dB (the hull is fatter than the dino, and the photos' shading differs);
      // with the held-out photo kept in the bake the same code gave ~39 dB.
      EXPECT_GT(p, 14.0) << name << " " << mode;
      EXPECT_LT(p, 35.0) << name << " " << mode;
      EXPECT_GT(v["modes"][mode]["ssim"].get<double>(), 0.5) << name << " " << mode;
      EXPECT_GT(v["modes"][mode]["mach_bands"].get<double>(), 0.0) << name << " " << mode;
    }
    // The hull covers most of the dino's silhouette in the held-out photo.
    auto photo = read_image_linear(dino + "/" + name + ".png", 3);
    ASSERT_TRUE(photo) << photo.message();
    const auto silhouette = threshold_silhouette(*photo, so);
    const double object = double(std::count(silhouette.begin(), silhouette.end(), 1));
    EXPECT_GT(v["coverage_pixels"].get<double>(), 0.8 * object) << name;
    EXPECT_LT(v["coverage_pixels"].get<double>(), 1.3 * object) << name;
    EXPECT_GT(v["photo_mach_bands"].get<double>(), 0.0) << name;
  }
  expect_means(j);
  EXPECT_TRUE(fs::exists(out + "/dinoSR0001_fdi.png"));
  EXPECT_TRUE(fs::exists(out + "/dinoSR0009_nearest.png"));
}

}  // namespace
}  // namespace machtex
