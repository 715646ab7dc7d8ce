// Incremental playback (RankCache, runtime/blend.h) on the demo's façade: played along the demo's
// camera path and its orbit, every texture is the full re-blend's, bit for bit, in every mode
// and under a seam strategy, while most texels reuse their ranking between neighbouring frames.

#include <gtest/gtest.h>

#include <cstring>

#include "runtime/asset.h"
#include "runtime/io/camera_json.h"
#include "runtime/playback.h"

namespace machtex {
namespace {

bool same_texture(const ViewTexture& a, const ViewTexture& b) {
  return a.width == b.width && a.height == b.height && a.state == b.state && a.t_m_camera == b.t_m_camera &&
         a.rgb.size() == b.rgb.size() && std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0;
}

struct Case {
  const char* name;
  BlendMode mode;
  Weighting weighting;
  int k;
  SeamStrategy seams;
};

class IncrementalPlayback : public ::testing::TestWithParam<Case> {};

TEST_P(IncrementalPlayback, IsTheFullReblendAlongThePathAndTheOrbit) {
  const Case c = GetParam();
  auto asset = Asset::read(std::string(MACHTEX_DEMO_DIR) + "/facade.mtex");
  ASSERT_TRUE(asset.is_ok()) << asset.message() << " (the fixture demo_run did not write it)";
  PlaybackOptions options;
  options.incremental = true;
  options.blend.mode = c.mode;
  options.blend.weighting = c.weighting;
  options.blend.k = c.k;
  options.seams.strategy = c.seams;
  PlaybackOptions full = options;
  full.incremental = false;
  for (const char* set : {"path", "orbit"}) {
    auto cameras = read_camera_json(std::string(MACHTEX_DEMO_DIR) + "/capture/" + set + "/cameras.json");
    ASSERT_TRUE(cameras.is_ok()) << cameras.message();
    ASSERT_GE(cameras->cameras.size(), 8u);
    Playback incremental(asset->view(), options), reference(asset->view(), full);
    for (const Camera& view : cameras->cameras) {
      const ViewTexture& a = incremental.blend(view);
      const ViewTexture& b = reference.blend(view);
      ASSERT_TRUE(same_texture(a, b)) << c.name << ", " << set << " frame " << view.name;
    }
    const PlaybackTimings& t = incremental.timings();
    EXPECT_EQ(reference.timings().ranks_reused + reference.timings().ranks_computed, 0u);
    EXPECT_EQ(t.ranks_reused + t.ranks_computed, asset->view().texels.size * cameras->cameras.size());
    const double share = double(t.ranks_reused) / double(t.ranks_reused + t.ranks_computed);
    std::printf("%s, %s: %.1f%% of the rankings reused over %zu frames\n", c.name, set, 100 * share,
                cameras->cameras.size());
    // Frames 1.3 degrees apart along the path: most texels keep their two best cameras and the
    // third (the first view ranks them all).
    if (std::strcmp(set, "path") == 0) {
      EXPECT_GT(share, 0.5) << c.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Demo, IncrementalPlayback,
    ::testing::Values(Case{"fdi", BlendMode::fdi, Weighting::ulr, 2, SeamStrategy::none},
                      Case{"nearest_angular_k3", BlendMode::nearest, Weighting::angular, 3, SeamStrategy::none},
                      Case{"fdi_smooth", BlendMode::fdi, Weighting::ulr, 2, SeamStrategy::smooth}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace machtex
