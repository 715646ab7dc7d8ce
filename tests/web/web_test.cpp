// The browser player (runtime/web/) against the C++ runtime, on the demo's façade asset exported
// by `machtex export`. The Node driver runtime/web/tests/dump.mjs (the CTest fixture web_dump)
// has rendered a path camera in headless Chromium (WebGL2 on SwiftShader) and dumped, per blend
// variant, the blended atlas after the gutter pass (float32 RGBA, alpha = texel state) and the
// frame (sRGB RGBA8, alpha = coverage) into MACHTEX_WEB_DUMP; these tests compare them with blend_view and with
// `machtex render` of the same camera, with the project's own code.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bake/eval/metrics.h"
#include "common/test_util.h"
#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/check.h"
#include "runtime/image.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCamera = "path_024";
const std::string kAsset = std::string(MACHTEX_DEMO_DIR) + "/facade.mtex";
const std::string kCameraFile = "capture/path/cameras.json";  // relative to the demo folder

// A blend the player was asked for and the same for blend_view: MACHTEX_WEB_VARIANTS, the list
// that tests/CMakeLists.txt also hands the driver, NAME:MODE:WEIGHTS:K:WIDTH separated by commas.
struct Variant {
  std::string name;
  BlendOptions options;
};

std::vector<Variant> variants() {
  std::vector<Variant> out;
  std::stringstream list(MACHTEX_WEB_VARIANTS);
  std::string item;
  while (std::getline(list, item, ',')) {
    std::stringstream fields(item);
    std::string name, mode, weights, k, width;
    std::getline(fields, name, ':');
    std::getline(fields, mode, ':');
    std::getline(fields, weights, ':');
    std::getline(fields, k, ':');
    std::getline(fields, width, ':');
    Variant v{name, {}};
    const bool ok = parse_blend_mode(mode, &v.options.mode) && parse_weighting(weights, &v.options.weighting);
    MACHTEX_CHECK(ok);
    v.options.k = std::stoi(k);
    v.options.fdi_width = std::stof(width);
    out.push_back(v);
  }
  return out;
}

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The driver's output (the CTest fixture web_dump), the asset and the camera.
class WebPlayer : public ::testing::Test {
 protected:
  static std::string out() { return MACHTEX_WEB_DUMP; }
  static const Asset& asset() {
    static Asset a = [] {
      auto r = Asset::read(kAsset);
      MACHTEX_CHECK(bool(r));
      return std::move(*r);
    }();
    return a;
  }
  static Camera camera() {
    auto set = read_camera_json(std::string(MACHTEX_DEMO_DIR) + "/" + kCameraFile);
    MACHTEX_CHECK(bool(set));
    const int i = find_camera(set->cameras, kCamera);
    MACHTEX_CHECK(i >= 0);
    return set->cameras[size_t(i)];
  }
};

class WebBlend : public WebPlayer, public ::testing::WithParamInterface<Variant> {};

// Over the texels blend_view sees, the player's sRGB-encoded colour is within 2/255 of the C++
// runtime's (every channel) for at least 99.9% of them, and every texel has the same state
// (seen, hole, off the proxy; gutters as their sources).
TEST_P(WebBlend, MatchesBlendView) {
  const Variant& v = GetParam();
  const AssetView& view = asset().view();
  ViewTexture cpp;
  blend_view(view, glm::vec3(camera().center()), v.options, &cpp);

  const std::vector<uint8_t> bytes = slurp(out() + "/blend_" + v.name + ".f32");
  const size_t texels = size_t(view.atlas_width) * view.atlas_height;
  ASSERT_EQ(bytes.size(), texels * 16) << "blend_" << v.name << ".f32";
  std::vector<float> web(texels * 4);
  std::memcpy(web.data(), bytes.data(), bytes.size());

  size_t seen = 0, within = 0, state_mismatch = 0;
  double worst = 0;
  for (size_t i = 0; i < texels; ++i) {
    const uint8_t s = cpp.state[i];
    const float expected_state = ViewTexture::shows_seen(s) ? 1.f : (ViewTexture::has_colour(s) ? 2.f : 0.f);
    if (web[4 * i + 3] != expected_state) ++state_mismatch;
    if (s != ViewTexture::kSeen) continue;
    ++seen;
    double diff = 0;
    for (int c = 0; c < 3; ++c)
      diff = std::max(diff, double(std::abs(linear_to_srgb(web[4 * i + c]) - linear_to_srgb(cpp.rgb[3 * i + c]))));
    worst = std::max(worst, diff);
    if (diff <= 2.0 / 255.0) ++within;
  }
  ASSERT_GT(seen, texels / 2) << "the façade should be mostly seen";
  EXPECT_EQ(state_mismatch, 0u);
  const double fraction = double(within) / double(seen);
  std::printf("%s: %zu seen texels, %.5f%% within 2/255, worst %.2f/255\n", v.name.c_str(), seen, 100 * fraction, 255 * worst);
  EXPECT_GE(fraction, 0.999) << v.name << ": worst difference " << 255 * worst << "/255";
}

INSTANTIATE_TEST_SUITE_P(Variants, WebBlend, ::testing::ValuesIn(variants()),
                         [](const ::testing::TestParamInfo<Variant>& info) {
                           std::string name = info.param.name;
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

// The player's frame against `machtex render` of the same camera in the same mode: PSNR over
// the pixels both cover (both show a seen texel there) at least 40 dB, over most of the frame.
class WebFrame : public WebPlayer, public ::testing::WithParamInterface<const char*> {};

TEST_P(WebFrame, MatchesMachtexRender) {
  const std::string mode = GetParam();
  const Camera cam = camera();
  const std::string dir = test::scratch_dir();
  const test::CommandResult r = test::run_command(std::string("'") + MACHTEX_TOOL + "' render '" + kAsset +
                                                  "' --cameras '" + MACHTEX_DEMO_DIR + "/" + kCameraFile +
                                                  "' --camera " + kCamera + " --mode " + mode + " --out '" + dir + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto render = read_image_linear(dir + "/" + kCamera + ".png", 3);
  ASSERT_TRUE(bool(render)) << render.message();
  auto coverage = read_image_linear(dir + "/" + kCamera + "_coverage.png", 1);
  ASSERT_TRUE(bool(coverage)) << coverage.message();
  ASSERT_EQ(render->width, cam.width);
  ASSERT_EQ(render->height, cam.height);

  const std::vector<uint8_t> rgba = slurp(out() + "/frame_" + mode + ".rgba");
  const size_t pixels = size_t(cam.width) * cam.height;
  ASSERT_EQ(rgba.size(), pixels * 4) << "the player's frame is not " << cam.width << "x" << cam.height;
  Image web(cam.width, cam.height, 3), cpp(cam.width, cam.height, 3);
  std::vector<uint8_t> mask(pixels, 0);
  size_t both = 0, web_covered = 0, cpp_covered = 0;
  for (size_t i = 0; i < pixels; ++i) {
    for (int c = 0; c < 3; ++c) {
      web.pixels[3 * i + c] = rgba[4 * i + c] / 255.f;
      cpp.pixels[3 * i + c] = linear_to_srgb(render->pixels[3 * i + c]);
    }
    const bool w = rgba[4 * i + 3] == 255, k = coverage->pixels[i] > 0.5f;
    web_covered += w;
    cpp_covered += k;
    mask[i] = w && k;
    both += mask[i];
  }
  const double p = psnr_srgb(web, cpp, mask);
  std::printf("%s: PSNR %.2f dB over %zu pixels both cover (player %zu, render %zu of %zu)\n", mode.c_str(), p, both,
              web_covered, cpp_covered, pixels);
  EXPECT_GT(both, pixels / 4) << "too few pixels to compare";
  EXPECT_GE(double(both), 0.99 * double(std::max(web_covered, cpp_covered))) << "the two cover different pixels";
  EXPECT_GE(p, 40.0);
}

INSTANTIATE_TEST_SUITE_P(Modes, WebFrame, ::testing::Values("nearest", "linear", "fdi"));

// The screenshots (test artefacts, in build/test-scratch/web/player/): the page in fdi mode with
// its controls, and the bare frame; both decode and are not blank.
TEST_F(WebPlayer, ScreenshotsSaved) {
  for (const char* name : {"player_fdi.png", "frame_fdi.png"}) {
    auto image = read_image_linear(out() + "/" + name, 3);
    ASSERT_TRUE(bool(image)) << image.message();
    double sum = 0, sum2 = 0;
    for (float v : image->pixels) {
      sum += v;
      sum2 += double(v) * v;
    }
    const double n = double(image->pixels.size()), mean = sum / n;
    EXPECT_GT(sum2 / n - mean * mean, 1e-3) << name << " is (nearly) uniform";
    std::printf("%s: %dx%d, mean %.3f (linear)\n", name, image->width, image->height, mean);
  }
}

}  // namespace
}  // namespace machtex
