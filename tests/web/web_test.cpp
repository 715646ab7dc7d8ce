// The browser player (runtime/web/) against the C++ runtime. Per case (the demo's façade asset,
// and the synthetic plane of write_web_asset.cpp in srgb8 and half, with gutters, holes and 12
// cameras), `machtex export` wrote the GLB and the Node driver runtime/web/tests/dump.mjs (the
// CTest fixture web_dump) rendered one camera in headless Chromium (WebGL2 on SwiftShader) and
// dumped, per blend variant, the blended atlas after the gutter pass (float32 RGBA, alpha =
// texel state) and the frame (sRGB RGBA8, alpha = coverage). These tests compare them with
// blend_view and with `machtex render` of the same camera, with the project's own code.
// The relief cases (assets with heights) are dumped with relief on and off and compared with
// march_relief + blend_view, the plain blend_view and `machtex render --relief on|off`.
// The three.js plugin's view textures and frames (WebThree) are compared the same way.
// Cases and variants: MACHTEX_WEB_CASES and MACHTEX_WEB_VARIANTS, MACHTEX_WEB_RELIEF_CASES and
// MACHTEX_WEB_RELIEF_VARIANTS, MACHTEX_WEB_THREE_CASES (tests/CMakeLists.txt).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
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
#include "runtime/relief.h"

namespace machtex {
namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, separator)) out.push_back(item);
  return out;
}

struct Case {
  std::string name, asset, data, camera_file, camera, dump;
};
std::vector<Case> cases() {
  std::vector<Case> out;
  for (const std::string& item : split(MACHTEX_WEB_CASES, ',')) {
    const auto f = split(item, '|');
    MACHTEX_CHECK_EQ(f.size(), size_t(6));
    out.push_back({f[0], f[1], f[2], f[3], f[4], f[5]});
  }
  return out;
}

struct Variant {
  std::string name;
  BlendOptions options;
  bool relief = true;  // the player's relief switch (matters for assets with heights only)
};
std::vector<Variant> variants(const std::string& list = MACHTEX_WEB_VARIANTS) {
  std::vector<Variant> out;
  for (const std::string& item : split(list, ',')) {
    const auto f = split(item, ':');
    MACHTEX_CHECK(f.size() == 5 || f.size() == 6);
    Variant v{f[0], {}, f.size() < 6 || f[5] == "on"};
    const bool ok = parse_blend_mode(f[1], &v.options.mode) && parse_weighting(f[2], &v.options.weighting);
    MACHTEX_CHECK(ok);
    v.options.k = std::stoi(f[3]);
    v.options.fdi_width = std::stof(f[4]);
    out.push_back(v);
  }
  return out;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }
void PrintTo(const Variant& v, std::ostream* os) { *os << v.name; }

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

const Asset& asset_of(const Case& c) {
  static std::map<std::string, std::unique_ptr<Asset>> assets;
  auto& a = assets[c.asset];
  if (!a) {
    auto r = Asset::read(c.asset);
    MACHTEX_CHECK(bool(r));
    a = std::make_unique<Asset>(std::move(*r));
  }
  return *a;
}

Camera camera_of(const Case& c) {
  auto set = read_camera_json(c.data + "/" + c.camera_file);
  MACHTEX_CHECK(bool(set));
  const int i = find_camera(set->cameras, c.camera);
  MACHTEX_CHECK(i >= 0);
  return set->cameras[size_t(i)];
}

std::string safe_name(std::string name) {
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

// Over the texels blend_view shows as seen (chart texels and the gutter texels that repeat
// them), the player's sRGB-encoded colour is within 2/255 of the C++ runtime's in every channel
// for at least `min_fraction` of them; and every texel has the same state (seen, hole, off the
// proxy; gutters as their sources). `relief`: the C++ blend takes this remap.
void expect_blend_matches(const Case& c, const Variant& v, const ReliefRemap* relief, double min_fraction) {
  const AssetView& view = asset_of(c).view();
  ViewTexture cpp;
  blend_view(view, glm::vec3(camera_of(c).center()), v.options, &cpp, glm::vec3(1, 0, 1), relief);

  const std::string file = c.dump + "/blend_" + v.name + ".f32";
  const std::vector<uint8_t> bytes = slurp(file);
  const size_t texels = size_t(view.atlas_width) * view.atlas_height;
  ASSERT_EQ(bytes.size(), texels * 16) << file << " (the web_" << c.name << "_dump fixture writes it)";
  std::vector<float> web(texels * 4);
  std::memcpy(web.data(), bytes.data(), bytes.size());

  size_t seen = 0, gutter = 0, within = 0, state_mismatch = 0;
  double worst = 0;
  for (size_t i = 0; i < texels; ++i) {
    const uint8_t s = cpp.state[i];
    const float expected_state = ViewTexture::shows_seen(s) ? 1.f : (ViewTexture::has_colour(s) ? 2.f : 0.f);
    if (web[4 * i + 3] != expected_state) ++state_mismatch;
    if (!ViewTexture::shows_seen(s)) continue;
    ++seen;
    gutter += s == ViewTexture::kGutterSeen;
    double diff = 0;
    for (int ch = 0; ch < 3; ++ch)
      diff = std::max(diff, double(std::abs(linear_to_srgb(web[4 * i + ch]) - linear_to_srgb(cpp.rgb[3 * i + ch]))));
    worst = std::max(worst, diff);
    if (diff <= 2.0 / 255.0) ++within;
  }
  ASSERT_GT(seen, texels / 2) << "the asset should be mostly seen";
  EXPECT_EQ(state_mismatch, 0u);
  const double fraction = double(within) / double(seen);
  std::printf("%s %s: %zu texels shown seen (%zu in gutters), %.4f%% within 2/255, worst %.3f/255\n", c.name.c_str(),
              v.name.c_str(), seen, gutter, 100 * fraction, 255 * worst);
  EXPECT_GE(fraction, min_fraction) << "worst difference " << 255 * worst << "/255";
}

class WebBlend : public ::testing::TestWithParam<std::tuple<Case, Variant>> {};

TEST_P(WebBlend, MatchesBlendView) {
  expect_blend_matches(std::get<0>(GetParam()), std::get<1>(GetParam()), nullptr, 0.999);
}

INSTANTIATE_TEST_SUITE_P(Web, WebBlend, ::testing::Combine(::testing::ValuesIn(cases()), ::testing::ValuesIn(variants())),
                         [](const ::testing::TestParamInfo<std::tuple<Case, Variant>>& info) {
                           return safe_name(std::get<0>(info.param).name + "_" + std::get<1>(info.param).name);
                         });

// The player's frame against `machtex render` of the same camera in the same mode (holes filled,
// as the export's fallback fills them): PSNR over the pixels both cover (both show a seen texel
// there) at least 40 dB, the two covering the same pixels to 1%.
// `relief_flag`: "" or the render's --relief argument; `variant`: the dump's frame (default: the mode).
// `drawn_alpha`: the frame's alpha is 255 wherever the proxy is drawn (a three.js frame), not only
// where it shows a seen texel: then it must cover 99% of the render's covered pixels, and may draw
// more (holes, texels no camera sees).
void expect_frame_matches(const Case& c, const std::string& mode, const std::string& relief_flag,
                          const std::string& variant = "", bool drawn_alpha = false) {
  const Camera cam = camera_of(c);
  const std::string dir = test::scratch_dir();
  const test::CommandResult r =
      test::run_command(std::string("'") + MACHTEX_TOOL + "' render '" + c.asset + "' --cameras '" + c.data + "/" +
                        c.camera_file + "' --camera " + c.camera + " --mode " + mode +
                        (relief_flag.empty() ? "" : " --relief " + relief_flag) + " --out '" + dir + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto render = read_image_linear(dir + "/" + c.camera + ".png", 3);
  ASSERT_TRUE(bool(render)) << render.message();
  auto coverage = read_image_linear(dir + "/" + c.camera + "_coverage.png", 1);
  ASSERT_TRUE(bool(coverage)) << coverage.message();
  ASSERT_EQ(render->width, cam.width);
  ASSERT_EQ(render->height, cam.height);

  const std::vector<uint8_t> rgba = slurp(c.dump + "/frame_" + (variant.empty() ? mode : variant) + ".rgba");
  const size_t pixels = size_t(cam.width) * cam.height;
  ASSERT_EQ(rgba.size(), pixels * 4) << "the player's frame is not " << cam.width << "x" << cam.height;
  Image web(cam.width, cam.height, 3), cpp(cam.width, cam.height, 3);
  std::vector<uint8_t> mask(pixels, 0);
  size_t both = 0, web_covered = 0, cpp_covered = 0;
  for (size_t i = 0; i < pixels; ++i) {
    for (int ch = 0; ch < 3; ++ch) {
      web.pixels[3 * i + ch] = rgba[4 * i + ch] / 255.f;
      cpp.pixels[3 * i + ch] = linear_to_srgb(render->pixels[3 * i + ch]);
    }
    const bool w = rgba[4 * i + 3] == 255, k = coverage->pixels[i] > 0.5f;
    web_covered += w;
    cpp_covered += k;
    mask[i] = w && k;
    both += mask[i];
  }
  const double p = psnr_srgb(web, cpp, mask);
  std::printf("%s %s%s: PSNR %.2f dB over %zu pixels both cover (player %zu, render %zu of %zu)\n", c.name.c_str(),
              mode.c_str(), relief_flag.empty() ? "" : (" relief " + relief_flag).c_str(), p, both, web_covered, cpp_covered, pixels);
  EXPECT_GT(both, pixels / 4) << "too few pixels to compare";
  EXPECT_GE(double(both), 0.99 * double(drawn_alpha ? cpp_covered : std::max(web_covered, cpp_covered)))
      << "the two cover different pixels";
  EXPECT_GE(p, 40.0);
}

class WebFrame : public ::testing::TestWithParam<std::tuple<Case, std::string>> {};

TEST_P(WebFrame, MatchesMachtexRender) { expect_frame_matches(std::get<0>(GetParam()), std::get<1>(GetParam()), ""); }

INSTANTIATE_TEST_SUITE_P(Web, WebFrame,
                         ::testing::Combine(::testing::ValuesIn(cases()), ::testing::Values("nearest", "linear", "fdi")),
                         [](const ::testing::TestParamInfo<std::tuple<Case, std::string>>& info) {
                           return safe_name(std::get<0>(info.param).name + "_" + std::get<1>(info.param));
                         });

// The screenshots (test artefacts, in build/test-scratch/web/CASE/player/): the page in fdi
// mode with its controls and the capture cameras' frusta, and the bare frame (ui=off); both
// decode and are not blank.
void expect_screenshots_not_blank(const Case& c) {
  for (const char* name : {"player_fdi.png", "frame_fdi.png"}) {
    auto image = read_image_linear(c.dump + "/" + name, 3);
    ASSERT_TRUE(bool(image)) << image.message();
    double sum = 0, sum2 = 0;
    for (float v : image->pixels) {
      sum += v;
      sum2 += double(v) * v;
    }
    const double n = double(image->pixels.size()), mean = sum / n;
    EXPECT_GT(sum2 / n - mean * mean, 1e-3) << name << " is (nearly) uniform";
    std::printf("%s/%s: %dx%d, mean %.3f (linear)\n", c.dump.c_str(), name, image->width, image->height, mean);
  }
}

class WebScreenshot : public ::testing::TestWithParam<Case> {};

TEST_P(WebScreenshot, SavedAndNotBlank) { expect_screenshots_not_blank(GetParam()); }

INSTANTIATE_TEST_SUITE_P(Web, WebScreenshot, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return safe_name(info.param.name); });

// Relief (runtime/web/EXTENSION.md "Relief"): the plane with heights of write_web_asset --relief,
// and the quick full demo's façade baked with relief, from a path frame and from an orbit frame
// beyond the photos' directions (where the march turns toward the cameras).
std::vector<Case> relief_cases() {
  std::vector<Case> out;
  for (const std::string& item : split(MACHTEX_WEB_RELIEF_CASES, ',')) {
    const auto f = split(item, '|');
    MACHTEX_CHECK_EQ(f.size(), size_t(6));
    out.push_back({f[0], f[1], f[2], f[3], f[4], f[5]});
  }
  return out;
}

class WebReliefAsset : public ::testing::TestWithParam<Case> {};

TEST_P(WebReliefAsset, HasHeightsTheMarchMoves) {
  const Case& c = GetParam();
  const AssetView& view = asset_of(c).view();
  ASSERT_TRUE(view.has_relief());
  const ReliefField field(view);
  ReliefRemap remap;
  march_relief(field, glm::vec3(camera_of(c).center()), ReliefOptions{}, &remap);
  std::printf("%s: the march moves %zu of %zu records for camera '%s' (%zu can move; mean fade %.3f)\n", c.name.c_str(),
              remap.moved, remap.source.size(), c.camera.c_str(), field.active_count(), remap.mean_fade);
  EXPECT_GT(remap.moved, view.texels.size / 50) << "the relief case should move many texels";
  // These assets are one chart (the two-chart plane is WebReliefSeams's).
  EXPECT_FALSE(field.crosses_seams());
}

INSTANTIATE_TEST_SUITE_P(Web, WebReliefAsset, ::testing::ValuesIn(relief_cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return safe_name(info.param.name); });

class WebRelief : public ::testing::TestWithParam<std::tuple<Case, Variant>> {};

// Relief on: the player's relief + blend passes against march_relief + blend_view, with the same
// tolerance as the plain blend (2/255 for 99.9% of the texels shown seen).
// Relief off: the plain blend_view, exactly as the cases without heights.
TEST_P(WebRelief, MatchesMarchReliefAndBlendView) {
  const Case& c = std::get<0>(GetParam());
  const Variant& v = std::get<1>(GetParam());
  const ReliefField field(asset_of(c).view());
  ReliefRemap remap;
  march_relief(field, glm::vec3(camera_of(c).center()), ReliefOptions{}, &remap);
  expect_blend_matches(c, v, v.relief ? &remap : nullptr, 0.999);
}

INSTANTIATE_TEST_SUITE_P(Web, WebRelief,
                         ::testing::Combine(::testing::ValuesIn(relief_cases()),
                                            ::testing::ValuesIn(variants(MACHTEX_WEB_RELIEF_VARIANTS))),
                         [](const ::testing::TestParamInfo<std::tuple<Case, Variant>>& info) {
                           return safe_name(std::get<0>(info.param).name + "_" + std::get<1>(info.param).name);
                         });

// The player's relief frame against `machtex render --relief on` (and relief off against
// --relief off), as WebFrame.
class WebReliefFrame : public ::testing::TestWithParam<std::tuple<Case, std::string>> {};

TEST_P(WebReliefFrame, MatchesMachtexRender) {
  const Case& c = std::get<0>(GetParam());
  const std::string& variant = std::get<1>(GetParam());
  const bool off = variant.rfind("off_", 0) == 0;
  expect_frame_matches(c, off ? variant.substr(4) : variant, off ? "off" : "on", variant);
}

INSTANTIATE_TEST_SUITE_P(Web, WebReliefFrame,
                         ::testing::Combine(::testing::ValuesIn(relief_cases()),
                                            ::testing::Values("nearest", "linear", "fdi", "off_fdi")),
                         [](const ::testing::TestParamInfo<std::tuple<Case, std::string>>& info) {
                           return safe_name(std::get<0>(info.param).name + "_" + std::get<1>(info.param));
                         });

class WebReliefScreenshot : public ::testing::TestWithParam<Case> {};

TEST_P(WebReliefScreenshot, SavedAndNotBlank) { expect_screenshots_not_blank(GetParam()); }

// Where the asset has a seam map (EXTENSION.md "Relief"), the march continues across chart
// borders through it, in the player as in the C++ runtime. On the two-chart relief plane the
// player matches march_relief with its seam crossings within 2/255 for 99.9% of the seen texels
// (the figure); and the crossings matter there: the C++ march on the same asset without
// them (which stops at the split) shows other texels.
TEST(WebReliefSeams, CrossesChartBordersAsCppDoes) {
  const auto f = split(MACHTEX_WEB_RELIEF_SEAMS_CASE, '|');
  MACHTEX_CHECK_EQ(f.size(), size_t(6));
  const Case crossing{f[0], f[1], f[2], f[3], f[4], f[5]};
  Case stopping = crossing;
  stopping.asset = f[2] + "/plane-stop.mtex";
  const glm::vec3 viewer(camera_of(crossing).center());
  const ReliefField cross_field(asset_of(crossing).view()), stop_field(asset_of(stopping).view());
  ASSERT_TRUE(cross_field.crosses_seams());
  ASSERT_TRUE(stop_field.has_relief());
  ReliefRemap cross_remap, stop_remap;
  march_relief(cross_field, viewer, ReliefOptions{}, &cross_remap);
  march_relief(stop_field, viewer, ReliefOptions{}, &stop_remap);
  size_t differ = 0;
  for (size_t r = 0; r < cross_remap.source.size(); ++r) differ += cross_remap.source[r] != stop_remap.source[r];
  std::printf("relief_seams: crossing the seam map changes the source of %zu of %zu texels (%.2f%%); mean fade %.3f\n",
              differ, cross_remap.source.size(), 100.0 * double(differ) / double(cross_remap.source.size()),
              cross_remap.mean_fade);
  EXPECT_GT(differ, 0u) << "the case should march across the split";
  for (const std::string mode : {"nearest", "fdi"}) {
    Variant v{mode, {}, true};
    MACHTEX_CHECK(parse_blend_mode(mode, &v.options.mode));
    v.options.k = 2;
    v.options.fdi_width = 0.3f;
    expect_blend_matches(crossing, v, &cross_remap, 0.999);
  }
}

INSTANTIATE_TEST_SUITE_P(Web, WebReliefScreenshot, ::testing::ValuesIn(relief_cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return safe_name(info.param.name); });

// The three.js plugin (runtime/web/three/MachtexViewDependent.js): an asset played in a three.js
// scene, rendered from one camera (runtime/web/tests/three_plugin.mjs --dump). Its view texture
// against blend_view (march_relief + blend_view where the asset has heights, relief on), within
// 2/255 for 99.9% of the seen texels as the player; its frame against `machtex render` at 40 dB
// over the pixels both cover. Cases: MACHTEX_WEB_THREE_CASES (tests/CMakeLists.txt).
std::vector<Case> three_cases() {
  std::vector<Case> out;
  for (const std::string& item : split(MACHTEX_WEB_THREE_CASES, ',')) {
    const auto f = split(item, '|');
    MACHTEX_CHECK_EQ(f.size(), size_t(6));
    out.push_back({f[0], f[1], f[2], f[3], f[4], f[5]});
  }
  return out;
}

class WebThree : public ::testing::TestWithParam<Case> {};

TEST_P(WebThree, ViewMatchesBlendView) {
  const Case& c = GetParam();
  const Variant v = variants("three:fdi:ulr:2:0.3:on")[0];
  const AssetView& view = asset_of(c).view();
  ReliefRemap remap;
  if (view.has_relief()) march_relief(ReliefField(view), glm::vec3(camera_of(c).center()), ReliefOptions{}, &remap);
  expect_blend_matches(c, v, view.has_relief() ? &remap : nullptr, 0.999);
}

TEST_P(WebThree, FrameMatchesMachtexRender) {
  const Case& c = GetParam();
  expect_frame_matches(c, "fdi", asset_of(c).view().has_relief() ? "on" : "", "three", true);
}

INSTANTIATE_TEST_SUITE_P(Web, WebThree, ::testing::ValuesIn(three_cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return safe_name(info.param.name); });

}  // namespace
}  // namespace machtex
