// `bake --relief`, `render --relief`, `machtex-play --relief` and `relief-mesh` end to end on a tiny
// on-disk capture, and their bad inputs: one line on stderr naming the flag or file, a non-zero
// exit, no output.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "bake/bake_fixture.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/asset.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
namespace fs = std::filesystem;

struct Capture {
  std::string dir, cameras, proxy, bake;
};

// The stepped wall of the bake fixture (test::photograph_step_wall): heights the self-check keeps.
Capture make_capture() {
  Capture f;
  f.dir = test::scratch_dir();
  std::vector<Camera> cams = test::step_wall_cameras(5, 160, 120);
  fs::create_directories(f.dir + "/photos");
  for (Camera& c : cams) {
    c.image = f.dir + "/photos/" + c.name + ".png";
    EXPECT_TRUE(write_image_linear(c.image, test::photograph_step_wall(c, true)));
  }
  f.cameras = f.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(f.cameras, cams));
  f.proxy = f.dir + "/proxy.obj";
  EXPECT_TRUE(write_obj(f.proxy, test::textured_plane(0.f, 2.f, 1.5f)));
  f.bake = std::string(MACHTEX_TOOL) + " bake --proxy " + f.proxy + " --cameras " + f.cameras + " --texel-size 0.01";
  return f;
}

TEST(ReliefCommands, BakeRenderPlayAndMesh) {
  Capture f = make_capture();
  const std::string asset = f.dir + "/relief.mtex", json = f.dir + "/relief.json";
  auto r = test::run_command(f.bake + " --relief auto --relief-range 0.15 --out " + asset + " --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("relief: heights within +-0.15 m"), std::string::npos) << r.out;
  auto a = Asset::read(asset);
  ASSERT_TRUE(a) << a.message();
  EXPECT_TRUE(a->view().has_relief());
  std::ifstream js(json);
  const nlohmann::json report = nlohmann::json::parse(js);
  EXPECT_FLOAT_EQ(report["relief"]["range"].get<float>(), 0.15f);

  // The wall stands 6 cm proud left of x = 1 and 4 cm recessed right of it (the accuracy itself is
  // tested in test_bake, on larger photos): the signs are those of the truth for most texels.
  size_t right_sign = 0, far_from_step = 0;
  for (size_t r = 0; r < a->view().texels.size; ++r) {
    const float x = a->view().texels[r].position[0], h = a->view().heights[r];
    if (std::abs(x - 1.f) < 0.2f || x < 0.1f || x > 1.9f) continue;
    ++far_from_step;
    right_sign += x < 1.f ? h > 0.02f : h < -0.015f;
  }
  EXPECT_GT(double(right_sign), 0.6 * double(far_from_step));
  EXPECT_GT(report["relief"]["kept_texel_share"].get<double>(), 0.5);
  EXPECT_LT(report["relief"]["heldout_rms"]["kept"].get<double>(), report["relief"]["heldout_rms"]["proxy"].get<double>());
  r = test::run_command(std::string(MACHTEX_TOOL) + " info " + asset);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("relief: heights stored;"), std::string::npos) << r.out;

  const std::string render = std::string(MACHTEX_TOOL) + " render " + asset + " --cameras " + f.cameras;
  r = test::run_command(render + " --out " + f.dir + "/on");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("relief on"), std::string::npos) << r.out;
  r = test::run_command(render + " --relief off --mode nearest --out " + f.dir + "/off");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("relief off"), std::string::npos) << r.out;
  r = test::run_command(std::string(MACHTEX_PLAYER) + " " + asset + " --cameras " + f.cameras + " --mode fdi --seams smooth --out " +
                        f.dir + "/play");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("relief on"), std::string::npos) << r.out;

  const std::string obj = f.dir + "/relief.obj", png = f.dir + "/heights.png";
  r = test::run_command(std::string(MACHTEX_TOOL) + " relief-mesh " + asset + " --out " + obj + " --step 2 --heights-png " + png);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto mesh = read_obj(obj);
  ASSERT_TRUE(mesh) << mesh.message();
  EXPECT_GT(mesh->indices.size(), 3000u);
  EXPECT_EQ(mesh->uvs.size(), mesh->positions.size());
  EXPECT_TRUE(fs::exists(png));
}

TEST(ReliefCommands, BadInputs) {
  Capture f = make_capture();
  const std::string out = f.dir + "/bad.mtex";
  expect_clean_failure(test::run_command(f.bake + " --relief maybe --out " + out), "--relief must be auto or off", out);
  expect_clean_failure(test::run_command(f.bake + " --relief auto --relief-range -1 --out " + out), "--relief-range", out);
  expect_clean_failure(test::run_command(f.bake + " --relief auto --relief-range nan --out " + out), "--relief-range", out);
  expect_clean_failure(test::run_command(f.bake + " --relief auto --relief-range inf --out " + out), "--relief-range", out);
  expect_clean_failure(test::run_command(f.bake + " --relief auto --relief-window 0 --out " + out), "--relief-window", out);
  expect_clean_failure(test::run_command(f.bake + " --relief auto --relief-window 9 --out " + out), "--relief-window", out);

  const std::string plain = f.dir + "/plain.mtex";
  ASSERT_EQ(test::run_command(f.bake + " --out " + plain).exit_code, 0);
  auto a = Asset::read(plain);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->view().has_relief());  // --relief defaults to off
  const std::string mesh = f.dir + "/plain.obj";
  expect_clean_failure(test::run_command(std::string(MACHTEX_TOOL) + " relief-mesh " + plain + " --out " + mesh),
                       "has no relief heights (bake it with --relief auto)", mesh);
  expect_clean_failure(test::run_command(std::string(MACHTEX_TOOL) + " relief-mesh " + plain + " --out " + mesh + " --step 0"),
                       "--step", mesh);
  const std::string view = f.dir + "/view";
  expect_clean_failure(test::run_command(std::string(MACHTEX_TOOL) + " render " + plain + " --cameras " + f.cameras +
                                         " --relief sometimes --out " + view),
                       "--relief must be on or off", view);
  expect_clean_failure(test::run_command(std::string(MACHTEX_PLAYER) + " " + plain + " --cameras " + f.cameras +
                                         " --mode fdi --relief 1 --out " + view),
                       "--relief must be on or off", view);
}

}  // namespace
}  // namespace machtex
