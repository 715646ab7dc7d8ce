// Camera importers: known 3D points project to hand-computed pixels in every format and
// camera model, write-then-read round trips, and bad input with a clear message.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "bake/cameras/formats.h"
#include "common/test_util.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

glm::dvec2 project(const Camera& c, const glm::dvec3& X) {
  const glm::dvec3 x = c.R * X + c.t;
  const glm::dvec2 d = c.distortion.apply({x.x / x.z, x.y / x.z});
  return {c.fx * d.x + c.skew * d.y + c.cx, c.fy * d.y + c.cy};
}

void expect_pixel(const Camera& c, const glm::dvec3& X, double u, double v) {
  const glm::dvec2 p = project(c, X);
  EXPECT_NEAR(p.x, u, 1e-9) << c.name;
  EXPECT_NEAR(p.y, v, 1e-9) << c.name;
}

void expect_same(const Camera& a, const Camera& b, double tol = 1e-12) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_NEAR(a.fx, b.fx, tol);
  EXPECT_NEAR(a.fy, b.fy, tol);
  EXPECT_NEAR(a.cx, b.cx, tol);
  EXPECT_NEAR(a.cy, b.cy, tol);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(a.R[i][j], b.R[i][j], tol);
    EXPECT_NEAR(a.t[i], b.t[i], tol);
  }
  EXPECT_NEAR(a.distortion.k1, b.distortion.k1, tol);
  EXPECT_NEAR(a.distortion.k2, b.distortion.k2, tol);
  EXPECT_NEAR(a.distortion.p1, b.distortion.p1, tol);
  EXPECT_NEAR(a.distortion.p2, b.distortion.p2, tol);
  EXPECT_NEAR(a.distortion.k3, b.distortion.k3, tol);
  EXPECT_NEAR(a.distortion.k6, b.distortion.k6, tol);
}

void write_text(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

// A COLMAP model: camera 1 PINHOLE, camera 2 SIMPLE_RADIAL, camera 3 OPENCV, camera 4 FULL_OPENCV;
// image a at identity pose 5 m in front, image b turned 90 degrees about z.
const char* kColmapCameras =
    "# Camera list\n"
    "1 PINHOLE 100 80 100 110 50 40\n"
    "2 SIMPLE_RADIAL 100 80 100 50 40 0.1\n"
    "3 OPENCV 100 80 100 110 50 40 0.1 0.01 0.001 0.002\n"
    "4 FULL_OPENCV 100 80 100 110 50 40 0.1 0.01 0.001 0.002 0.003 0.01 0.02 0.03\n";
const char* kColmapImages =
    "# Image list\n"
    "1 1 0 0 0 0 0 5 1 a.png\n"
    "0.5 0.5 -1 1\n"
    "2 0.70710678118654752 0 0 0.70710678118654752 0 0 5 1 sub/b.png\n"
    "\n"
    "3 1 0 0 0 0 0 5 2 c.png\n"
    "\n"
    "4 1 0 0 0 0 0 5 3 d.png\n"
    "\n"
    "5 1 0 0 0 0 0 5 4 e.png\n"
    "\n";

void expect_colmap_pixels(const std::vector<Camera>& cams) {
  ASSERT_EQ(cams.size(), 5u);
  EXPECT_EQ(cams[0].name, "a");
  EXPECT_EQ(cams[1].name, "sub_b");
  // PINHOLE: (1, 2, 0) -> x_c (1, 2, 5) -> (100 * 0.2 + 50, 110 * 0.4 + 40).
  expect_pixel(cams[0], {1, 2, 0}, 70, 84);
  // 90 degrees about z maps +x to +y: (1, 0, 0) -> (0, 1, 5).
  expect_pixel(cams[1], {1, 0, 0}, 50, 110 * 0.2 + 40);
  // SIMPLE_RADIAL: r^2 = 0.2, factor 1 + 0.1 * 0.2 = 1.02.
  expect_pixel(cams[2], {1, 2, 0}, 100 * 0.204 + 50, 100 * 0.408 + 40);
  // OPENCV at (x, y) = (0.2, 0.4): radial 1 + 0.1 r^2 + 0.01 r^4, tangential p1 = 0.001, p2 = 0.002.
  const double x = 0.2, y = 0.4, r2 = x * x + y * y;
  const double radial = 1 + 0.1 * r2 + 0.01 * r2 * r2;
  const double xd = x * radial + 2 * 0.001 * x * y + 0.002 * (r2 + 2 * x * x);
  const double yd = y * radial + 0.001 * (r2 + 2 * y * y) + 2 * 0.002 * x * y;
  expect_pixel(cams[3], {1, 2, 0}, 100 * xd + 50, 110 * yd + 40);
  // FULL_OPENCV: rational radial (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
  const double rational = (1 + 0.1 * r2 + 0.01 * r2 * r2 + 0.003 * r2 * r2 * r2) /
                          (1 + 0.01 * r2 + 0.02 * r2 * r2 + 0.03 * r2 * r2 * r2);
  const double xf = x * rational + 2 * 0.001 * x * y + 0.002 * (r2 + 2 * x * x);
  const double yf = y * rational + 0.001 * (r2 + 2 * y * y) + 2 * 0.002 * x * y;
  expect_pixel(cams[4], {1, 2, 0}, 100 * xf + 50, 110 * yf + 40);
}

TEST(ColmapText, ProjectsKnownPointsInEveryModel) {
  const std::string dir = test::scratch_dir() + "/sparse";
  write_text(dir + "/cameras.txt", kColmapCameras);
  write_text(dir + "/images.txt", kColmapImages);
  auto cams = read_colmap(dir);
  ASSERT_TRUE(cams) << cams.message();
  expect_colmap_pixels(*cams);
  EXPECT_EQ(fs::path((*cams)[1].image).filename(), "b.png");
  // The same model named by one of its files.
  auto again = read_colmap(dir + "/images.txt");
  ASSERT_TRUE(again) << again.message();
  EXPECT_EQ(again->size(), 5u);
}

template <class T>
void put(std::string* b, T v) {
  b->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

TEST(ColmapBinary, ReadsTheSameModelAsText) {
  const std::string dir = test::scratch_dir() + "/sparse";
  fs::create_directories(dir);
  std::string cams;
  put<uint64_t>(&cams, 4);
  auto camera = [&](int id, int model, std::vector<double> p) {
    put<int32_t>(&cams, id), put<int32_t>(&cams, model), put<uint64_t>(&cams, 100), put<uint64_t>(&cams, 80);
    for (double v : p) put<double>(&cams, v);
  };
  camera(1, 1, {100, 110, 50, 40});
  camera(2, 2, {100, 50, 40, 0.1});
  camera(3, 4, {100, 110, 50, 40, 0.1, 0.01, 0.001, 0.002});
  camera(4, 6, {100, 110, 50, 40, 0.1, 0.01, 0.001, 0.002, 0.003, 0.01, 0.02, 0.03});
  std::ofstream(dir + "/cameras.bin", std::ios::binary) << cams;
  std::string imgs;
  put<uint64_t>(&imgs, 5);
  const double s = std::sqrt(0.5);
  auto image = [&](uint32_t id, std::array<double, 4> q, uint32_t cam, const std::string& name, int points) {
    put<uint32_t>(&imgs, id);
    for (double v : q) put<double>(&imgs, v);
    put<double>(&imgs, 0), put<double>(&imgs, 0), put<double>(&imgs, 5);
    put<uint32_t>(&imgs, cam);
    imgs += name;
    imgs += '\0';
    put<uint64_t>(&imgs, uint64_t(points));
    for (int k = 0; k < points; ++k) put<double>(&imgs, 1.5), put<double>(&imgs, 2.5), put<int64_t>(&imgs, -1);
  };
  image(1, {1, 0, 0, 0}, 1, "a.png", 2);
  image(2, {s, 0, 0, s}, 1, "sub/b.png", 0);
  image(3, {1, 0, 0, 0}, 2, "c.png", 1);
  image(4, {1, 0, 0, 0}, 3, "d.png", 0);
  image(5, {1, 0, 0, 0}, 4, "e.png", 0);
  std::ofstream(dir + "/images.bin", std::ios::binary) << imgs;
  auto read = read_colmap(dir);
  ASSERT_TRUE(read) << read.message();
  expect_colmap_pixels(*read);

  // Truncated files and an unsupported model id are errors.
  std::ofstream(dir + "/images.bin", std::ios::binary) << imgs.substr(0, imgs.size() - 20);
  auto truncated = read_colmap(dir);
  ASSERT_FALSE(truncated);
  EXPECT_NE(truncated.message().find("images.bin"), std::string::npos) << truncated.message();
  std::ofstream(dir + "/images.bin", std::ios::binary) << imgs;
  std::string fisheye;
  put<uint64_t>(&fisheye, 1);
  put<int32_t>(&fisheye, 1), put<int32_t>(&fisheye, 5), put<uint64_t>(&fisheye, 100), put<uint64_t>(&fisheye, 80);
  for (int k = 0; k < 8; ++k) put<double>(&fisheye, 1.0);
  std::ofstream(dir + "/cameras.bin", std::ios::binary) << fisheye;
  auto unsupported = read_colmap(dir);
  ASSERT_FALSE(unsupported);
  EXPECT_NE(unsupported.message().find("not supported"), std::string::npos) << unsupported.message();
}

TEST(ColmapText, WriteThenReadIsExact) {
  const std::string dir = test::scratch_dir() + "/sparse";
  write_text(dir + "/cameras.txt", kColmapCameras);
  write_text(dir + "/images.txt", kColmapImages);
  auto cams = read_colmap(dir);
  ASSERT_TRUE(cams) << cams.message();
  // A general rotation too.
  Camera turned = look_at_camera("turned", 64, 48, 55.0, {3, 1, -2}, {0, 0.2, 0}, {0, 1, 0});
  turned.image = dir + "/turned.png";
  cams->push_back(turned);
  const std::string out = test::scratch_dir() + "/written";
  ASSERT_TRUE(write_colmap_text(out, *cams));
  auto back = read_colmap(out, dir);
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), cams->size());
  for (size_t i = 0; i < cams->size(); ++i) expect_same((*cams)[i], (*back)[i]);
}

TEST(ColmapText, BadModelsAreClearErrors) {
  const std::string dir = test::scratch_dir() + "/sparse";
  write_text(dir + "/images.txt", "1 1 0 0 0 0 0 5 1 a.png\n\n");
  auto fails_with = [&](const std::string& cameras, const std::string& needle) {
    write_text(dir + "/cameras.txt", cameras);
    auto r = read_colmap(dir);
    ASSERT_FALSE(r) << cameras;
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("cameras.txt:1"), std::string::npos) << r.message();
  };
  fails_with("1 OPENCV_FISHEYE 100 80 100 100 50 40 0 0 0 0\n", "OPENCV_FISHEYE is not supported");
  fails_with("1 WARP_DRIVE 100 80 1 2 3\n", "unknown camera model");
  fails_with("1 PINHOLE 100 80 100 110 50\n", "needs 4 parameters");
  fails_with("1 PINHOLE 100 80 100 110 50 40 7\n", "got more");
  write_text(dir + "/cameras.txt", "2 PINHOLE 100 80 100 110 50 40\n");
  auto missing = read_colmap(dir);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("names camera 1"), std::string::npos) << missing.message();
  auto nothing = read_colmap(test::scratch_dir() + "/empty");
  ASSERT_FALSE(nothing);
  EXPECT_NE(nothing.message().find("no COLMAP model"), std::string::npos) << nothing.message();
}

TEST(NerfTransforms, OpenGlCameraToWorldBecomesMachtexCameras) {
  const std::string dir = test::scratch_dir();
  // Frame 0: at (0, 0, 5) looking down -z (identity rotation in OpenGL axes), intrinsics from
  // camera_angle_x; frame 1: per-frame fl_x, cx and k1 overrides.
  write_text(dir + "/transforms.json", R"({
    "camera_angle_x": 1.0, "w": 200, "h": 100,
    "frames": [
      {"file_path": "./images/r_0.png",
       "transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]]},
      {"file_path": "images/r_1", "fl_x": 120, "cx": 90, "k1": 0.05,
       "transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]]}
    ]})");
  auto cams = read_nerf_transforms(dir + "/transforms.json");
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 2u);
  const Camera& a = (*cams)[0];
  const double f = 100.0 / std::tan(0.5);
  EXPECT_NEAR(a.fx, f, 1e-9);
  EXPECT_NEAR(a.fy, f, 1e-9);
  EXPECT_NEAR(glm::length(a.center() - glm::dvec3(0, 0, 5)), 0.0, 1e-12);
  expect_pixel(a, {0, 0, 0}, 100, 50);
  expect_pixel(a, {1, 0, 0}, 100 + f / 5, 50);  // +x is to the right
  expect_pixel(a, {0, 1, 0}, 100, 50 - f / 5);  // OpenGL +y up: above the centre
  const Camera& b = (*cams)[1];
  EXPECT_EQ(b.fx, 120);
  EXPECT_EQ(b.fy, 120);
  EXPECT_EQ(b.cx, 90);
  EXPECT_EQ(b.distortion.k1, 0.05);
  EXPECT_EQ(b.name, "images_r_1");

  // Write, read back: the same cameras.
  ASSERT_TRUE(write_nerf_transforms(dir + "/out/transforms.json", *cams));
  auto back = read_nerf_transforms(dir + "/out/transforms.json");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), 2u);
  for (size_t i = 0; i < 2; ++i) expect_same((*cams)[i], (*back)[i]);
}

TEST(NerfTransforms, BadFilesAreClearErrors) {
  const std::string dir = test::scratch_dir();
  auto fails_with = [&](const std::string& text, const std::string& needle) {
    write_text(dir + "/transforms.json", text);
    auto r = read_nerf_transforms(dir + "/transforms.json");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  const std::string m = R"("transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]])";
  fails_with(R"({"w": 10, "h": 10, "frames": [{"file_path": "a.png", )" + m + "}]}", "no intrinsics");
  fails_with(R"({"w": 10, "h": 10, "fl_x": "wide", "frames": [{"file_path": "a.png", )" + m + "}]}", "'fl_x'");
  fails_with(R"({"w": 10, "h": 10, "fl_x": 5, "frames": [{"file_path": "a.png"}]})", "transform_matrix");
  fails_with(R"({"fl_x": 5, "frames": [{"file_path": "missing.png", )" + m + "}]}", "missing");
  fails_with(R"({"frames": 3})", "'frames'");
  fails_with("{not json", "not valid JSON");
}

// Intrinsics are in pixels of one size: photos of different sizes sharing them (a COLMAP camera,
// a transforms.json's top-level size) are an error naming both; their own sizes are not.
TEST(SharedIntrinsics, MixedImageSizesAreAnError) {
  const std::string dir = test::scratch_dir();
  ASSERT_TRUE(write_image_linear(dir + "/a.png", Image(100, 80, 3, 0.5f)));
  ASSERT_TRUE(write_image_linear(dir + "/b.png", Image(80, 100, 3, 0.5f)));
  write_text(dir + "/sparse/cameras.txt", "1 PINHOLE 100 80 100 110 50 40\n2 PINHOLE 80 100 100 110 40 50\n");
  write_text(dir + "/sparse/images.txt", "1 1 0 0 0 0 0 5 1 a.png\n\n2 1 0 0 0 0 0 5 1 b.png\n\n");
  auto shared = read_colmap(dir + "/sparse", dir);
  ASSERT_FALSE(shared);
  EXPECT_NE(shared.message().find("mixed image sizes under camera 1: a.png is 100x80 but b.png is 80x100"),
            std::string::npos) << shared.message();
  write_text(dir + "/sparse/images.txt", "1 1 0 0 0 0 0 5 1 a.png\n\n2 1 0 0 0 0 0 5 2 b.png\n\n");
  EXPECT_TRUE(read_colmap(dir + "/sparse", dir)) << "one camera per size is fine";

  const std::string m = R"("transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]])";
  write_text(dir + "/transforms.json", R"({"w": 100, "h": 80, "fl_x": 90, "frames": [{"file_path": "a.png", )" + m +
                                           R"(}, {"file_path": "b.png", )" + m + "}]}");
  auto nerf = read_nerf_transforms(dir + "/transforms.json");
  ASSERT_FALSE(nerf);
  EXPECT_NE(nerf.message().find("mixed image sizes under the file's 'w' and 'h'"), std::string::npos) << nerf.message();
  write_text(dir + "/transforms.json", R"({"w": 100, "h": 80, "fl_x": 90, "frames": [{"file_path": "a.png", )" + m +
                                           R"(}, {"file_path": "b.png", "w": 80, "h": 100, )" + m + "}]}");
  EXPECT_TRUE(read_nerf_transforms(dir + "/transforms.json")) << "a frame with its own size is fine";
}

TEST(Bundler, ProjectsKnownPointsAndSkipsUnregisteredCameras) {
  const std::string dir = test::scratch_dir();
  fs::create_directories(dir + "/images");
  ASSERT_TRUE(write_image_linear(dir + "/images/p0.png", Image(120, 80, 3, 0.5f)));
  ASSERT_TRUE(write_image_linear(dir + "/images/p1.png", Image(120, 80, 3, 0.5f)));
  write_text(dir + "/list.txt", "images/p0.png 0 100\nimages/p1.png\n");
  // Camera 0: f 100, k1 0.1, identity rotation, 5 m in front (Bundler looks down -z); camera 1
  // was not registered (f = 0).
  write_text(dir + "/bundle/bundle.out",
             "# Bundle file v0.3\n2 0\n100 0.1 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -5\n"
             "0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n");
  size_t skipped = 0;
  auto cams = read_bundler(dir + "/bundle/bundle.out", "", &skipped);
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 1u);
  EXPECT_EQ(skipped, 1u);
  const Camera& c = (*cams)[0];
  EXPECT_EQ(c.width, 120);
  EXPECT_EQ(c.height, 80);
  expect_pixel(c, {0, 0, 0}, 60, 40);
  // (1, 0, 0): p = (0.2, 0), r^2 = 0.04, factor 1.004; (0, 1, 0) lies above the centre.
  expect_pixel(c, {1, 0, 0}, 60 + 100 * 0.2 * 1.004, 40);
  expect_pixel(c, {0, 1, 0}, 60, 40 - 100 * 0.2 * 1.004);

  ASSERT_TRUE(write_bundler(dir + "/out/bundle.out", *cams));
  // The written list names the images relative to the output folder.
  auto back = read_bundler(dir + "/out/bundle.out");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), 1u);
  expect_same(c, (*back)[0]);
}

TEST(Bundler, BadFilesAreClearErrors) {
  const std::string dir = test::scratch_dir();
  write_text(dir + "/list.txt", "missing.png\n");
  write_text(dir + "/bundle.out", "# Bundle file v0.3\n1 0\n100 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -5\n");
  auto missing = read_bundler(dir + "/bundle.out");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("missing.png: no such file"), std::string::npos) << missing.message();
  write_text(dir + "/bundle.out", "# Bundle file v0.2\n");
  auto version = read_bundler(dir + "/bundle.out");
  ASSERT_FALSE(version);
  EXPECT_NE(version.message().find("v0.3"), std::string::npos) << version.message();
  write_text(dir + "/bundle.out", "# Bundle file v0.3\n2 0\n100 0 0\n");
  auto count = read_bundler(dir + "/bundle.out");
  ASSERT_FALSE(count);
  EXPECT_NE(count.message().find("lists 1"), std::string::npos) << count.message();
  // A camera Bundler cannot store.
  Camera c = look_at_camera("c", 64, 48, 50.0, {0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  c.fy *= 1.1;
  auto bad = write_bundler(dir + "/w/bundle.out", {c});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("fx = fy"), std::string::npos) << bad.message();
}

TEST(ColmapText, AnImageNamingAFolderIsNoPhoto) {
  // colmap_text_fuzz, corpus/colmap_text/timeout-05752bae...: the name "." made the image the
  // model's folder; the size check of shared intrinsics handed it to OpenImageIO, which tries
  // every image reader on a folder (libheif's allocates and clears a buffer of a bogus size: a
  // timeout in the fuzz build). The folder is now refused as an image before OpenImageIO sees
  // it, so the size check passes over it (a missing or unreadable photo is the photo loader's
  // error).
  const std::string dir = test::scratch_dir();
  ASSERT_TRUE(write_image_linear(dir + "/a.png", Image(4, 3, 3, 0.5f)));
  write_text(dir + "/cameras.txt", "1 PINHOLE 4 3 2 2 2 1.5\n");
  write_text(dir + "/images.txt", "1 1 0 0 0 0 0 5 1 a.png\n\n2 1 0 0 0 0 0 5 1 .\n\n");
  auto cams = read_colmap(dir);
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 2u);
  int w = 0, h = 0;
  const Status s = read_image_size((*cams)[1].image, &w, &h);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("not an image file"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace machtex
