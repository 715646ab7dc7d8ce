// machtex-play end to end: a good run writes one frame and one coverage mask per camera and a
// summary; every bad input is one line on stderr, a non-zero exit and no output.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "common/test_util.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

struct PlayerFixture {
  std::string dir, asset, cameras;
  std::vector<Camera> views;
};

PlayerFixture make_fixture() {
  PlayerFixture f;
  f.dir = test::scratch_dir();
  test::PlaneAssetSpec spec;
  spec.width = 32;
  spec.height = 32;
  spec.sees = [](int i, int j, int) { return !(i < 4 && j < 4); };
  spec.sample = test::random_samples(3);
  f.asset = f.dir + "/plane.mtex";
  EXPECT_TRUE(write_asset(f.asset, test::make_plane_asset(spec)).is_ok());
  for (int i = 0; i < 3; ++i)
    f.views.push_back(look_at_camera("view_" + std::to_string(i), 48, 36, 50.0,
                                     glm::dvec3(0.5 * i - 0.5, -3.5, 0.2), glm::dvec3(0),
                                     glm::dvec3(0, 0, 1)));
  f.cameras = f.dir + "/path.json";
  EXPECT_TRUE(write_camera_json(f.cameras, f.views).is_ok());
  return f;
}

std::string player() { return std::string("'") + MACHTEX_PLAYER + "'"; }
std::string quoted(const std::string& s) { return "'" + s + "'"; }

TEST(Player, PlaysEveryCameraOfTheFile) {
  const PlayerFixture f = make_fixture();
  const std::string out = f.dir + "/frames";
  const auto r = test::run_command(player() + " " + quoted(f.asset) + " --cameras " + quoted(f.cameras) +
                                   " --mode fdi --weights angular --k 2 --fdi-width 0.3 --threads 2 --out " +
                                   quoted(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("3 frame(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("blend"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ms/view"), std::string::npos) << r.out;
  for (const Camera& v : f.views) {
    auto image = read_image_linear(out + "/" + v.name + ".png");
    ASSERT_TRUE(image.is_ok()) << image.message();
    EXPECT_EQ(image->width, 48);
    EXPECT_EQ(image->height, 36);
    auto mask = read_image_linear(out + "/" + v.name + "_coverage.png", 1);
    ASSERT_TRUE(mask.is_ok()) << mask.message();
    int covered = 0;
    for (float m : mask->pixels) covered += m > 0.5f;
    EXPECT_GT(covered, 100);
  }
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file();
  EXPECT_EQ(files, 6u) << "no temporary files left behind";
}

TEST(Player, SeamStrategiesPlayWithAndWithoutTemporalState) {
  const PlayerFixture f = make_fixture();
  const std::string base = player() + " " + quoted(f.asset) + " --cameras " + quoted(f.cameras) + " --mode fdi";
  for (const std::string& flags : {std::string(" --seams smooth"), std::string(" --seams cut --temporal off --holes flag")}) {
    const std::string out = f.dir + "/strategy" + std::to_string(flags.size());
    const auto r = test::run_command(base + flags + " --out " + quoted(out));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const bool temporal = flags.find("off") == std::string::npos;
    EXPECT_NE(r.out.find(temporal ? "fdi+smooth with temporal coherence" : "fdi+cut without temporal coherence"),
              std::string::npos) << r.out;
    for (const Camera& v : f.views) EXPECT_TRUE(fs::exists(out + "/" + v.name + ".png")) << v.name;
  }
}

TEST(Player, OneNamedCamera) {
  const PlayerFixture f = make_fixture();
  const std::string out = f.dir + "/one";
  const auto r = test::run_command(player() + " " + quoted(f.asset) + " --cameras " + quoted(f.cameras) +
                                   " --camera view_1 --mode nearest --out " + quoted(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out + "/view_1.png"));
  EXPECT_FALSE(fs::exists(out + "/view_0.png"));
}

TEST(Player, BadInputsGiveOneLineAndNoOutput) {
  const PlayerFixture f = make_fixture();
  // A truncated asset and a camera file with a missing key.
  const std::string truncated = f.dir + "/truncated.mtex";
  {
    auto bytes = read_file(f.asset);
    ASSERT_TRUE(bytes.is_ok());
    std::ofstream(truncated, std::ios::binary).write(reinterpret_cast<const char*>(bytes->data()),
                                                     std::streamsize(bytes->size() / 2));
  }
  const std::string corrupt = f.dir + "/corrupt.mtex";
  {
    auto bytes = read_file(f.asset);
    ASSERT_TRUE(bytes.is_ok());
    (*bytes)[bytes->size() - 200] ^= 0xff;
    std::ofstream(corrupt, std::ios::binary).write(reinterpret_cast<const char*>(bytes->data()),
                                                   std::streamsize(bytes->size()));
  }
  const std::string bad_cameras = f.dir + "/bad.json";
  std::ofstream(bad_cameras) << R"({"cameras": [{"name": "a", "width": 10, "height": 10,
      "K": [[10, 0, 5], [0, 10, 5], [0, 0, 1]], "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]})";
  const std::string not_json = f.dir + "/garbage.json";
  std::ofstream(not_json) << "cameras: yes";

  const std::string A = quoted(f.asset), C = quoted(f.cameras);
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {quoted(f.dir + "/missing.mtex") + " --cameras " + C + " --mode fdi", "no such file"},
      {quoted(truncated) + " --cameras " + C + " --mode fdi", "truncated"},
      {quoted(corrupt) + " --cameras " + C + " --mode fdi", "checksum"},
      {quoted(f.cameras) + " --cameras " + C + " --mode fdi", "bad magic"},
      {A + " --cameras " + quoted(bad_cameras) + " --mode fdi", "missing key 't'"},
      {A + " --cameras " + quoted(not_json) + " --mode fdi", "not valid JSON"},
      {A + " --cameras " + quoted(f.dir + "/none.json") + " --mode fdi", "no such file"},
      {A + " --cameras " + C + " --mode blurry", "--mode must be one of nearest, linear, fdi, fdi-paper, not 'blurry'"},
      {A + " --cameras " + C + " --mode fdi --weights buehler", "--weights must be ulr or angular"},
      {A + " --cameras " + C + " --mode fdi --camera nobody", "no camera named 'nobody'"},
      {A + " --cameras " + C + " --mode fdi --k 0", "--k must be"},
      {A + " --cameras " + C + " --mode fdi --fdi-width -1", "--fdi-width"},
      {A + " --cameras " + C + " --mode fdi --k two", "--k"},
      {A + " --cameras " + C + " --mode fdi --threads -2", "--threads"},
      {A + " --mode fdi", "--cameras"},
      {A + " --cameras " + C, "--mode"},
      {A + " --cameras " + C + " --mode fdi --frobnicate", "frobnicate"},
      {A + " --cameras " + C + " --mode fdi --seams wavy", "--seams must be one of none, smooth, cut, not 'wavy'"},
      {A + " --cameras " + C + " --mode linear --seams smooth", "--seams smooth needs --mode fdi"},
      {A + " --cameras " + C + " --mode fdi --seams smooth --seam-radius -1", "--seam-radius"},
      {A + " --cameras " + C + " --mode fdi --seams cut --cut-tile 0", "--cut-tile"},
      {A + " --cameras " + C + " --mode fdi --seams smooth --t-n-cameras 40", "--t-n-cameras"},
      {A + " --cameras " + C + " --mode fdi --seams smooth --temporal maybe", "--temporal must be on or off"},
      {A + " --cameras " + C + " --mode fdi --seams smooth --fade-views 0", "--fade-views"},
      {A + " --cameras " + C + " --mode fdi --seams smooth --hysteresis -0.1", "--hysteresis"},
      {A + " --cameras " + C + " --mode fdi --holes patch", "--holes must be fill or flag, not 'patch'"},
      {"", "asset"},
  };
  int index = 0;
  for (const Case& c : cases) {
    const std::string out = f.dir + "/out_" + std::to_string(index++);
    const auto r = test::run_command(player() + " " + c.args + " --out " + quoted(out));
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_EQ(r.err.rfind("machtex-play: ", 0), 0u) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(out)) << "partial output for " << c.args;
  }
  // Missing --out.
  const auto r = test::run_command(player() + " " + A + " --cameras " + C + " --mode fdi");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  // --out naming a file.
  const auto file_out = test::run_command(player() + " " + A + " --cameras " + C + " --mode fdi --out " + C);
  EXPECT_NE(file_out.exit_code, 0);
  EXPECT_NE(file_out.err.find("not a folder"), std::string::npos) << file_out.err;
}

TEST(Player, HelpExitsZero) {
  const auto r = test::run_command(player() + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--cameras"), std::string::npos);
}

}  // namespace
}  // namespace machtex
