// Golden images: one small render of the built-in façade per blend mode and seam strategy,
// compared with committed references (tests/golden/*.png) with a tolerance, so that a change
// that alters what the runtime draws fails here even when every property test still holds.
//
// The scene is captured and baked in memory at a small size (deterministic for any thread
// count), then one novel view is rendered per mode. A reference that is missing, or every
// reference when MACHTEX_UPDATE_GOLDEN=1 is set, is (re)written into the source tree: look at
// the images and commit them with the change that explains them.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>

#include "bake/pipeline.h"
#include "bake/synth/capture.h"
#include "runtime/io/image_io.h"
#include "runtime/playback.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

// A render matches its reference when at most kMaxOffPixels of its pixels differ by more than
// kPixelTolerance sRGB code values in some channel (PNG stores 8 bits: a float rounding
// difference moves a value by one code), and no pixel by more than kMaxTolerance. Changes of
// method (weights, t_m selection, a half-texel shift) move thousands of pixels by far more.
constexpr int kPixelTolerance = 2;
constexpr double kMaxOffPixels = 0.002;  // fraction of the frame
constexpr int kMaxTolerance = 24;

const char* const kModes[] = {"nearest", "linear", "fdi", "fdi-paper", "fdi+smooth", "fdi+cut"};

struct Scene {
  Capture capture;
  std::optional<Asset> asset;
};

const Scene& scene() {
  static const Scene s = [] {
    CaptureOptions co;
    co.scene = SceneKind::facade;
    co.photo_count = 4;
    co.photo_width = 256;
    co.photo_height = 192;
    co.frame_count = 3;
    co.orbit_count = 0;
    co.frame_width = 160;
    co.frame_height = 90;
    co.samples_per_pixel = 2;
    Scene out{std::move(capture_scene(co).value()), std::nullopt};
    PipelineReport report;
    auto data = bake_proxy_in_memory(out.capture.scene.proxy, out.capture.photo_cameras, out.capture.photos,
                                     PipelineOptions{}, {}, &report);
    out.asset.emplace(Asset::from_data(std::move(data.value())));
    return out;
  }();
  return s;
}

PlaybackOptions options_for(const std::string& mode) {
  PlaybackOptions po;
  const size_t plus = mode.find('+');
  EXPECT_TRUE(parse_blend_mode(mode.substr(0, plus), &po.blend.mode)) << mode;
  if (plus != std::string::npos) {
    EXPECT_TRUE(parse_seam_strategy(mode.substr(plus + 1), &po.seams.strategy)) << mode;
  }
  return po;
}

Image render(const std::string& mode) {
  const Scene& s = scene();
  return render_single_view(s.asset->view(), s.capture.path_cameras[1], options_for(mode)).color;
}

int code(float linear) { return int(linear_to_srgb8(linear)); }

struct Comparison {
  double off_fraction = 0;  // pixels beyond kPixelTolerance
  int max_difference = 0;   // sRGB code values
};
Comparison compare(const Image& a, const Image& b) {
  Comparison c;
  size_t off = 0;
  for (size_t p = 0; p < a.pixel_count(); ++p) {
    int worst = 0;
    for (int ch = 0; ch < 3; ++ch)
      worst = std::max(worst, std::abs(code(a.pixels[p * a.channels + ch]) - code(b.pixels[p * b.channels + ch])));
    off += worst > kPixelTolerance;
    c.max_difference = std::max(c.max_difference, worst);
  }
  c.off_fraction = double(off) / double(std::max<size_t>(1, a.pixel_count()));
  return c;
}

std::string golden_path(const std::string& mode) {
  std::string name = mode;
  std::replace(name.begin(), name.end(), '+', '_');
  return std::string(MACHTEX_SOURCE_DIR) + "/tests/golden/facade_" + name + ".png";
}

TEST(Golden, EveryModeMatchesItsReference) {
  const bool update = std::getenv("MACHTEX_UPDATE_GOLDEN") != nullptr;
  for (const char* mode : kModes) {
    const Image got = render(mode);
    ASSERT_EQ(got.width, 160);
    ASSERT_EQ(got.height, 90);
    const std::string path = golden_path(mode);
    if (update || !fs::exists(path)) {
      fs::create_directories(fs::path(path).parent_path());
      ASSERT_TRUE(write_image_linear(path, got));
      ADD_FAILURE() << "wrote the reference " << path << ": look at it and commit it";
      continue;
    }
    auto want = read_image_linear(path, 3);
    ASSERT_TRUE(want) << want.message();
    ASSERT_EQ(want->width, got.width) << path;
    ASSERT_EQ(want->height, got.height) << path;
    const Comparison c = compare(got, *want);
    EXPECT_LE(c.off_fraction, kMaxOffPixels) << mode << ": " << c.off_fraction * 100 << "% of the pixels differ from " << path;
    EXPECT_LE(c.max_difference, kMaxTolerance) << mode << " against " << path;
  }
}

// The tolerance tells the modes apart: a comparison that every mode passed against any other
// mode's reference could not catch a change of method.
TEST(Golden, TheToleranceTellsTheModesApart) {
  const Image nearest = render("nearest"), linear = render("linear"), fdi = render("fdi"), smooth = render("fdi+smooth");
  EXPECT_GT(compare(nearest, linear).off_fraction, 10 * kMaxOffPixels);
  EXPECT_GT(compare(linear, fdi).off_fraction, 10 * kMaxOffPixels);
  EXPECT_GT(compare(fdi, smooth).off_fraction, kMaxOffPixels);
  // And the same render twice is the same, bit for bit.
  EXPECT_EQ(compare(fdi, render("fdi")).max_difference, 0);
}

}  // namespace
}  // namespace machtex
