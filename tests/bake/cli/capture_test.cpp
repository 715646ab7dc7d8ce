// `machtex capture`: the layout on disk, cameras that read back, the variants, bad input.

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "bake/synth/capture.h"
#include "common/test_util.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

TEST(CaptureCommand, WritesTheLayoutAndCamerasReadBack) {
  const std::string dir = test::scratch_dir() + "/cap";
  const auto r = test::run_command(std::string(MACHTEX_TOOL) + " capture --scene facade-brick --out " + dir +
                                   " --photos 3 --frames 4 --orbit 5 --photo-size 48x36 --frame-size 40x24 --spp 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rays/s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 frames and 5 orbit frames 40x24"), std::string::npos) << r.out;

  auto photos = read_camera_json(dir + "/cameras.json");
  ASSERT_TRUE(photos.is_ok()) << photos.message();
  ASSERT_EQ(photos->cameras.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const Camera& c = photos->cameras[i];
    EXPECT_EQ(c.name, "photo_0" + std::to_string(i));
    EXPECT_EQ(fs::path(c.image).lexically_normal(), (fs::path(dir) / "photos" / (c.name + ".png")).lexically_normal());
    int w = 0, h = 0;
    ASSERT_TRUE(read_image_size(c.image, &w, &h).is_ok()) << c.image;
    EXPECT_EQ(w, 48);
    EXPECT_EQ(h, 36);
  }
  auto path = read_camera_json(dir + "/path/cameras.json");
  ASSERT_TRUE(path.is_ok()) << path.message();
  ASSERT_EQ(path->cameras.size(), 4u);
  EXPECT_EQ(path->cameras[3].name, "path_003");
  int w = 0, h = 0;
  ASSERT_TRUE(read_image_size(path->cameras[3].image, &w, &h).is_ok()) << path->cameras[3].image;
  EXPECT_EQ(w, 40);
  EXPECT_EQ(h, 24);
  auto orbit = read_camera_json(dir + "/orbit/cameras.json");
  ASSERT_TRUE(orbit.is_ok()) << orbit.message();
  ASSERT_EQ(orbit->cameras.size(), 5u);
  EXPECT_EQ(orbit->cameras[4].name, "orbit_004");
  ASSERT_TRUE(read_image_size(orbit->cameras[4].image, &w, &h).is_ok()) << orbit->cameras[4].image;
  EXPECT_EQ(w, 40);
  EXPECT_TRUE(fs::exists(dir + "/proxy.obj"));
  auto scene = read_text_file(dir + "/scene.json");
  ASSERT_TRUE(scene.is_ok());
  EXPECT_NE(scene->find("\"facade-brick\""), std::string::npos);
  // What only the façade variants (camera layouts, specular, per-photo sun) write is absent (WritesWhatTheyVary checks that they do).
  for (const char* key : {"photo_sun_scales", "photo_layout", "specular", "sun_scale"})
    EXPECT_EQ(scene->find(std::string("\"") + key + "\""), std::string::npos) << key;
  // No temporary files are left behind.
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();

  // The written photo is the in-memory render, up to 8-bit sRGB quantisation.
  CaptureOptions o;
  o.scene = SceneKind::facade_brick;
  o.photo_count = 3;
  o.photo_width = 48;
  o.photo_height = 36;
  o.frame_count = 0;
  auto cap = capture_scene(o);
  ASSERT_TRUE(cap.is_ok());
  auto disk = read_image_linear(photos->cameras[1].image, 3);
  ASSERT_TRUE(disk.is_ok()) << disk.message();
  for (size_t i = 0; i < disk->pixels.size(); ++i)
    ASSERT_NEAR(linear_to_srgb(disk->pixels[i]), linear_to_srgb(cap->photos[1].pixels[i]), 1.f / 255.f);
}

TEST(CaptureCommand, VariantsWriteWhatTheyVary) {
  const std::string base = test::scratch_dir();
  const std::string tool = MACHTEX_TOOL;
  auto capture = [&](const std::string& scene) -> nlohmann::json {
    const std::string dir = base + "/" + scene;
    const auto r = test::run_command(tool + " capture --scene " + scene + " --out " + dir +
                                     " --photos 9 --frames 1 --photo-size 16x12 --frame-size 16x9 --spp 1");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("captured " + scene), std::string::npos) << r.out;
    auto text = read_text_file(dir + "/scene.json");
    EXPECT_TRUE(text.is_ok()) << text.message();
    return text.is_ok() ? nlohmann::json::parse(*text) : nlohmann::json();
  };
  // facade-light: every photo's factor, by camera name, and the cycle it comes from.
  const nlohmann::json light = capture("facade-light");
  EXPECT_EQ(light["scene"], "facade-light");
  const ProceduralScene light_scene = build_scene(SceneKind::facade_light);
  ASSERT_TRUE(light["photo_sun_scales"].is_array());
  ASSERT_EQ(light["photo_sun_scales"].size(), 9u);
  for (int i = 0; i < 9; ++i) {
    const nlohmann::json& e = light["photo_sun_scales"][size_t(i)];
    EXPECT_EQ(e["camera"], "photo_0" + std::to_string(i));
    EXPECT_EQ(e["sun_scale"].get<float>(), photo_sun_scale(light_scene, i));
  }
  EXPECT_EQ(light["light"]["sun_scale"]["cycle"].get<std::vector<float>>(), light_scene.photo_sun_scales);
  EXPECT_FALSE(light["light"].contains("specular"));

  // facade-specular: the lobe's parameters and the materials that carry it.
  const nlohmann::json shiny = capture("facade-specular");
  const ProceduralScene shiny_scene = build_scene(SceneKind::facade_specular);
  EXPECT_EQ(shiny["light"]["specular"]["strength"].get<float>(), shiny_scene.specular_strength);
  EXPECT_EQ(shiny["light"]["specular"]["exponent"].get<float>(), shiny_scene.specular_exponent);
  EXPECT_EQ(shiny["light"]["specular"]["materials"], nlohmann::json({"wall", "trim", "reveal"}));
  EXPECT_NE(shiny["light"]["model"].get<std::string>().find("Blinn-Phong"), std::string::npos);
  EXPECT_FALSE(shiny.contains("photo_sun_scales"));

  // facade-levels: the layout, and the cameras on disk at two heights.
  const nlohmann::json levels = capture("facade-levels");
  EXPECT_EQ(levels["photo_layout"], "street_and_upper_floors");
  auto cams = read_camera_json(base + "/facade-levels/cameras.json");
  ASSERT_TRUE(cams.is_ok()) << cams.message();
  ASSERT_EQ(cams->cameras.size(), 9u);
  for (size_t i = 0; i < 9; ++i) EXPECT_EQ(cams->cameras[i].center().z > 5.0, i % 2 == 1) << i;
}

TEST(CaptureCommand, BadInputGivesOneLineAndNoOutput) {
  const std::string base = test::scratch_dir();
  const std::string tool = MACHTEX_TOOL;
  struct Case {
    std::string args;
    std::string says;
  };
  const Case cases[] = {
      {"--scene castle --out " + base + "/a", std::string("unknown scene 'castle' (expected ") + scene_kind_names() + ")"},
      {"--scene flat --out " + base + "/b --photo-size 64by48", "'64by48'"},
      {"--scene flat --out " + base + "/c --frame-size 0x10", "'0x10'"},
      {"--scene flat --out " + base + "/d --spp 0", "--spp: samples per pixel must be between 1 and 1024"},
      {"--scene flat --out " + base + "/e --photos 0", "--photos: photo count must be"},
      {"--scene flat --out " + base + "/f --orbit -1", "--orbit: orbit frame count must be"},
  };
  for (const Case& c : cases) {
    const auto r = test::run_command(tool + " capture " + c.args);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_TRUE(fs::is_empty(base)) << "no partial output";

  // An output "folder" that is a file, and one below it, cannot be written.
  const std::string file = base + "/file";
  ASSERT_TRUE(write_file_atomically(file, "x").is_ok());
  for (const std::string& out : {file, file + "/sub"}) {
    const auto r = test::run_command(tool + " capture --scene flat --photos 1 --frames 1 --photo-size 8x8 "
                                     "--frame-size 8x8 --out " + out);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find("machtex capture: "), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(base), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace machtex
