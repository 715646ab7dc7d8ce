// Middlebury camera files: a hand-computed projection (including the half-pixel shift of the
// principal point), the real dinoSparseRing file, the format dispatch and every malformed input.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bake/cameras/import.h"
#include "common/test_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

// K = [[1000, 2, 320], [0, 1100, 240], [0, 0, 1]], R a quarter turn about z, t = (0.1, -0.2, 2).
const char* kLine =
    "view_a.png 1000 2 320 0 1100 240 0 0 1  0 -1 0 1 0 0 0 0 1  0.1 -0.2 2";

std::string write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// A folder with two small images and a camera file around them.
struct Fixture {
  std::string dir;
  explicit Fixture() : dir(test::scratch_dir()) {
    EXPECT_TRUE(write_image_linear(dir + "/view_a.png", Image(64, 48, 3, 0.2f)));
    EXPECT_TRUE(write_image_linear(dir + "/view_b.png", Image(32, 24, 3, 0.2f)));
  }
  std::string par(const std::string& body) { return write_text(dir + "/set_par.txt", body); }
};

TEST(MiddleburyCameras, HandComputedProjection) {
  Fixture f;
  const std::string path = f.par(std::string("2\n") + kLine +
                                 "\nview_b.png 500 0 16 0 500 12 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n");
  auto cams = read_middlebury_cameras(path);
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 2u);
  const Camera& c = (*cams)[0];
  EXPECT_EQ(c.name, "view_a");
  EXPECT_EQ(fs::path(c.image), fs::path(f.dir) / "view_a.png");
  EXPECT_EQ(c.width, 64);  // from the image header
  EXPECT_EQ(c.height, 48);
  EXPECT_EQ((*cams)[1].width, 32);
  EXPECT_DOUBLE_EQ(c.cx, 320.5);
  EXPECT_DOUBLE_EQ(c.cy, 240.5);
  // X = (0.3, 0.5, 1): R X = (-0.5, 0.3, 1), + t = (-0.4, 0.1, 3).
  // Middlebury pixel: (1000 * -0.4/3 + 2 * 0.1/3 + 320, 1100 * 0.1/3 + 240) = (186.7333.., 276.6666..),
  // with the top-left pixel's centre at (0, 0); machtex's has it at (0.5, 0.5): +0.5 on both.
  glm::dvec2 px;
  double depth = 0;
  ASSERT_TRUE(c.project({0.3, 0.5, 1.0}, &px, &depth));
  EXPECT_NEAR(depth, 3.0, 1e-12);
  EXPECT_NEAR(px.x, 1000 * -0.4 / 3 + 2 * 0.1 / 3 + 320 + 0.5, 1e-9);
  EXPECT_NEAR(px.y, 1100 * 0.1 / 3 + 240 + 0.5, 1e-9);
  EXPECT_NEAR(px.x, 187.2333333333, 1e-6);
  EXPECT_NEAR(px.y, 277.1666666667, 1e-6);
  // The camera centre is -R^T t.
  const glm::dvec3 centre = c.center();
  EXPECT_NEAR(centre.x, 0.2, 1e-12);
  EXPECT_NEAR(centre.y, 0.1, 1e-12);
  EXPECT_NEAR(centre.z, -2.0, 1e-12);

  // The dispatch reads the same file.
  auto again = read_cameras(path);
  ASSERT_TRUE(again) << again.message();
  EXPECT_EQ(again->size(), 2u);
  EXPECT_EQ((*again)[0].cx, c.cx);
}

TEST(MiddleburyCameras, Errors) {
  Fixture f;
  auto expect_error = [&](const std::string& body, const std::vector<std::string>& needles) {
    auto r = read_middlebury_cameras(f.par(body));
    ASSERT_FALSE(r) << body;
    for (const std::string& n : needles) EXPECT_NE(r.message().find(n), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("set_par.txt"), std::string::npos) << r.message();
  };
  expect_error("", {"empty"});
  expect_error("two\n" + std::string(kLine) + "\n", {"line 1", "count"});
  expect_error("0\n", {"count is 0"});
  expect_error("3\n" + std::string(kLine) + "\n", {"3 cameras", "1 camera lines"});
  expect_error("1\n" + std::string(kLine) + "\n" + kLine + "\n", {"1 cameras", "2 camera lines"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0\n", {"line 2", "found 20"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 x 0 0 1\n", {"line 2", "'x'"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 nan\n", {"line 2", "finite"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1 7\n", {"line 2", "more than 21"});
  // Non-rotations: a scaled matrix and a reflection.
  expect_error("1\n\nview_a.png 1000 0 320 0 1000 240 0 0 1 2 0 0 0 2 0 0 0 2 0 0 1\n", {"line 3", "not a rotation"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 1 -1 0 0 0 1 0 0 0 1 0 0 1\n", {"line 2", "not a rotation"});
  expect_error("1\nview_a.png 1000 0 320 0 1000 240 0 0 2 1 0 0 0 1 0 0 0 1 0 0 1\n", {"line 2", "0 0 1"});
  expect_error("1\nview_a.png -1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n", {"line 2", "focal"});
  expect_error("1\nmissing.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n",
               {"line 2", "missing.png", "does not exist"});
  write_text(f.dir + "/broken.png", "not a png");
  expect_error("1\nbroken.png 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n", {"line 2", "broken.png"});
  expect_error("2\n" + std::string(kLine) + "\n" + kLine + "\n", {"line 3", "twice"});

  auto missing = read_middlebury_cameras(f.dir + "/nothing_par.txt");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("nothing_par.txt"), std::string::npos);
}

// Inputs the fuzz target found (tests/fuzz/middlebury_fuzz.cpp; the corpus holds each as found).

TEST(MiddleburyCameras, ACountTooLargeForALongIsAnErrorNotAnException) {
  // corpus/middlebury/crash-47922786...: std::stol threw std::out_of_range on the count, and
  // nothing caught it. The format detection read the same line and threw too.
  Fixture f;
  const std::string path = f.par("55555555555555555555555555555555555555\r\n" + std::string(kLine) + "\n");
  auto r = read_middlebury_cameras(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("line 1: expected the camera count"), std::string::npos) << r.message();
  auto detected = detect_camera_format(path);
  ASSERT_FALSE(detected);
  EXPECT_NE(detected.message().find("unknown camera file format"), std::string::npos) << detected.message();
  EXPECT_FALSE(read_cameras(path));
}

TEST(MiddleburyCameras, AnImageNameWithANulByteIsAnError) {
  // corpus/middlebury/timeout-0e452ce1...: the image name starts with a NUL byte, so the system
  // saw the file's folder: it "exists", and OpenImageIO handed the folder to every image reader
  // it has (libheif's allocates and clears a buffer of a bogus size: a timeout in the fuzz build).
  Fixture f;
  const std::string line = std::string("\0b.png", 6) + " 1000 0 320 0 1000 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1";
  auto r = read_middlebury_cameras(f.par("1\n" + line + "\n"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("line 2"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("the image path contains a NUL byte"), std::string::npos) << r.message();
  // A folder is not an image either.
  int w = 0, h = 0;
  const Status folder = read_image_size(f.dir, &w, &h);
  ASSERT_FALSE(folder);
  EXPECT_NE(folder.message().find("not an image file"), std::string::npos) << folder.message();
}

TEST(ReadCameras, DispatchesOnContent) {
  Fixture f;
  Camera c = look_at_camera("cam", 64, 48, 50, {0, 0, -3}, {0, 0, 0}, {0, 1, 0});
  c.image = f.dir + "/view_a.png";
  ASSERT_TRUE(write_camera_json(f.dir + "/cams.json", {c}));
  auto j = read_cameras(f.dir + "/cams.json");
  ASSERT_TRUE(j) << j.message();
  ASSERT_EQ(j->size(), 1u);
  EXPECT_EQ((*j)[0].name, "cam");
  // JSON under another name is recognised by its content.
  fs::copy_file(f.dir + "/cams.json", f.dir + "/cams.cfg");
  EXPECT_TRUE(read_cameras(f.dir + "/cams.cfg"));
  // Middlebury under another name, too.
  write_text(f.dir + "/cams.par", std::string("1\n") + kLine + "\n");
  EXPECT_TRUE(read_cameras(f.dir + "/cams.par"));

  auto unknown = read_cameras(write_text(f.dir + "/cams.yaml", "cameras:\n  - name: a\n"));
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.message().find("cams.yaml"), std::string::npos);
  EXPECT_NE(unknown.message().find("unknown camera file format"), std::string::npos);
  auto bad_json = read_cameras(write_text(f.dir + "/bad.json", "{\"cameras\": [}"));
  ASSERT_FALSE(bad_json);
  EXPECT_NE(bad_json.message().find("bad.json"), std::string::npos);
  EXPECT_FALSE(read_cameras(f.dir + "/absent.json"));
}

TEST(MiddleburyCameras, DinoSparseRing) {
  const std::string data = test::shared_data();
  if (data.empty()) GTEST_SKIP() << "shared data folder not found";
  const std::string par = data + "/dinoSparseRing/dinoSR_par.txt";
  if (!fs::exists(par)) GTEST_SKIP() << par << " not found";
  auto cams = read_cameras(par);
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 16u);
  // The object's box (README) is in front of every camera and its centre on every image.
  const glm::dvec3 centre(0.5 * (-0.061897 + 0.010897), 0.5 * (-0.018874 + 0.068227), 0.5 * (-0.057845 + 0.015495));
  for (const Camera& c : *cams) {
    EXPECT_EQ(c.width, 640);
    EXPECT_EQ(c.height, 480);
    EXPECT_DOUBLE_EQ(c.cx, 316.73 + 0.5);
    glm::dvec2 px;
    ASSERT_TRUE(c.project(centre, &px)) << c.name;
    EXPECT_GT(px.x, 0);
    EXPECT_LT(px.x, 640);
    EXPECT_GT(px.y, 0);
    EXPECT_LT(px.y, 480);
  }
}

}  // namespace
}  // namespace machtex
