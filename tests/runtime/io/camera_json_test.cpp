// The project's camera file (runtime/io/camera_json.h): exact round trips and an error naming
// the file, the camera and the key for every malformed input.

#include <gtest/gtest.h>

#include <fstream>

#include "common/test_util.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"

namespace machtex {
namespace {

// One camera with every key; `patch` replaces one "key": value pair's text.
std::string camera_text(const std::string& name = "photo_00") {
  return R"({"name": ")" + name + R"(", "image": "photos/p.png", "width": 640, "height": 480,
     "K": [[500.5, 0.25, 320.5], [0, 501, 240.5], [0, 0, 1]],
     "R": [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
     "t": [0.5, 1.5, 8],
     "distortion": {"k1": -0.05, "p2": 0.001}})";
}
std::string file_text(const std::vector<std::string>& cameras) {
  std::string s = R"({"cameras": [)";
  for (size_t i = 0; i < cameras.size(); ++i) s += (i ? ", " : "") + cameras[i];
  return s + "]}";
}
std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}
std::string error_of(const std::string& text) {
  auto r = parse_camera_json(text, "cams.json", "/data");
  return r.is_ok() ? std::string() : r.message();
}

TEST(CameraJson, ParsesEveryField) {
  auto r = parse_camera_json(file_text({camera_text()}), "cams.json", "/data");
  ASSERT_TRUE(r.is_ok()) << r.message();
  ASSERT_EQ(r->cameras.size(), 1u);
  const Camera& c = r->cameras[0];
  EXPECT_EQ(c.name, "photo_00");
  EXPECT_EQ(c.image, "/data/photos/p.png");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.fx, 500.5);
  EXPECT_EQ(c.fy, 501);
  EXPECT_EQ(c.cx, 320.5);
  EXPECT_EQ(c.cy, 240.5);
  EXPECT_EQ(c.skew, 0.25);
  // Rows in the file: R[row][col]; GLM is column-major, R[col][row].
  EXPECT_EQ(c.R[2][1], -1.0);
  EXPECT_EQ(c.R[1][2], 1.0);
  EXPECT_EQ(c.t, glm::dvec3(0.5, 1.5, 8));
  EXPECT_EQ(c.distortion.k1, -0.05);
  EXPECT_EQ(c.distortion.p2, 0.001);
  EXPECT_EQ(c.distortion.k2, 0.0);
}

TEST(CameraJson, WriteThenReadIsExact) {
  const std::string dir = test::scratch_dir();
  std::vector<Camera> cams;
  for (int i = 0; i < 3; ++i) {
    Camera c = look_at_camera("cam " + std::to_string(i), 1024, 768, 47.3 + i,
                              glm::dvec3(0.1 * i - 3.7, -9.123456789, 1.6), glm::dvec3(0.3, 0, 2.1),
                              glm::dvec3(0, 0, 1));
    c.cx += 1.0 / 3.0;
    c.skew = i * 0.1;
    c.image = dir + "/photos/cam_" + std::to_string(i) + ".png";
    if (i == 1) c.distortion.k1 = -0.1234567890123;
    cams.push_back(c);
  }
  const std::string path = dir + "/cameras.json";
  ASSERT_TRUE(write_camera_json(path, cams).is_ok());
  auto text = read_text_file(path);
  ASSERT_TRUE(text.is_ok());
  EXPECT_NE(text->find("\"photos/cam_0.png\""), std::string::npos) << "image paths relative to the file";
  auto back = read_camera_json(path);
  ASSERT_TRUE(back.is_ok()) << back.message();
  ASSERT_EQ(back->cameras.size(), cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    const Camera &a = cams[i], &b = back->cameras[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.image, b.image);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.fx, b.fx);
    EXPECT_EQ(a.fy, b.fy);
    EXPECT_EQ(a.cx, b.cx);
    EXPECT_EQ(a.cy, b.cy);
    EXPECT_EQ(a.skew, b.skew);
    EXPECT_EQ(a.R, b.R) << "bit-exact rotation";
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.distortion.k1, b.distortion.k1);
  }
}

TEST(CameraJson, ErrorsNameTheFileTheCameraAndTheKey) {
  const std::string good = camera_text();
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {file_text({replace(good, R"("width": 640, )", "")}), "missing key 'width'"},
      {file_text({replace(good, R"("t": [0.5, 1.5, 8],)", "")}), "missing key 't'"},
      {file_text({replace(good, R"("K": [[500.5, 0.25, 320.5], [0, 501, 240.5], [0, 0, 1]],)", "")}), "missing key 'K'"},
      {file_text({replace(good, R"("height": 480)", R"("height": "480")")}), "'height' must be an integer"},
      {file_text({replace(good, R"("width": 640)", R"("width": 640.5)")}), "'width' must be an integer"},
      {file_text({replace(good, R"("t": [0.5, 1.5, 8])", R"("t": [0.5, "x", 8])")}), "'t[1]' must be a number"},
      {file_text({replace(good, R"("t": [0.5, 1.5, 8])", R"("t": [0.5, 1.5])")}), "'t' must be an array of 3"},
      {file_text({replace(good, "[0, 501, 240.5]", "[0, null, 240.5]")}), "'K[1][1]' must be a number"},
      {file_text({replace(good, R"("R": [[1, 0, 0])", R"("R": [[1, 0])")}), "'R' must be a 3x3"},
      {file_text({replace(good, R"("R": [[1, 0, 0])", R"("R": [[1.2, 0, 0])")}), "R is not orthonormal"},
      {file_text({replace(good, R"("R": [[1, 0, 0])", R"("R": [[-1, 0, 0])")}), "reflection"},
      {file_text({replace(good, "[0, 501, 240.5]", "[0.5, 501, 240.5]")}), "K must be upper triangular"},
      {file_text({replace(good, "[0, 0, 1]]", "[0, 0, 2]]")}), "K must be upper triangular"},
      {file_text({replace(good, R"("k1": -0.05)", R"("k9": -0.05)")}), "unknown distortion coefficient 'k9'"},
      {file_text({replace(good, R"("k1": -0.05)", R"("k1": "a")")}), "'distortion.k1' must be a number"},
      {file_text({replace(good, R"("width": 640)", R"("width": -640)")}), "width and height must be positive"},
      {file_text({replace(good, R"("width": 640)", R"("width": 99999999999)")}), "'width' is out of range"},
      {file_text({replace(good, "[0, 501, 240.5]", "[0, -501, 240.5]")}), "focal lengths must be positive"},
      {file_text({good, camera_text("photo_01"), camera_text()}), "duplicate camera name"},
      {file_text({replace(good, R"("name": "photo_00")", R"("name": 3)")}), "missing string key 'name'"},
      {file_text({}), "'cameras' array is empty"},
      {R"({"cams": []})", "expected an object with a 'cameras' array"},
      {"[1, 2]", "expected an object"},
      {"{\"cameras\": [", "not valid JSON"},
      {file_text({replace(good, "[0.5, 1.5, 8]", "[0.5, NaN, 8]")}), "not valid JSON"},
      {file_text({replace(good, "[0.5, 1.5, 8]", "[0.5, 1e999, 8]")}), "not valid JSON"},
      {"", "not valid JSON"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    ASSERT_FALSE(e.empty()) << "accepted: " << c.text;
    EXPECT_NE(e.find(c.expect), std::string::npos) << "got: " << e << "\nwanted: " << c.expect;
    EXPECT_EQ(e.rfind("cams.json: ", 0), 0u) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // Errors inside a camera name it.
  EXPECT_NE(error_of(file_text({replace(good, R"("width": 640, )", "")})).find("camera 'photo_00'"),
            std::string::npos);
}

TEST(CameraJson, MissingFileAndLookup) {
  auto r = read_camera_json(test::scratch_dir() + "/none.json");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.message().find("none.json"), std::string::npos);
  auto ok = parse_camera_json(file_text({camera_text("a"), camera_text("b")}), "x", ".");
  ASSERT_TRUE(ok.is_ok());
  EXPECT_EQ(find_camera(ok->cameras, "b"), 1);
  EXPECT_EQ(find_camera(ok->cameras, "c"), -1);
}

}  // namespace
}  // namespace machtex
