// The seam strategy interface (runtime/tm_strategy.h): a third-party strategy plugs into
// SeamBlender and Playback without any change to the runtime; its answers (t_m or shares) land in
// the texture; its errors become the driver's status, never a crash; the built-in strategies
// answer the same into per-record arrays as into the texture.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "runtime/blend.h"
#include "runtime/playback.h"
#include "runtime/runtime_fixtures.h"
#include "runtime/seams.h"
#include "runtime/tm_strategy.h"

namespace machtex {
namespace {

using test::PlaneAssetSpec;

// A plane seen by five cameras, some texels by fewer, one corner by none, random samples.
Asset test_asset(SampleEncoding encoding = SampleEncoding::srgb8) {
  PlaneAssetSpec spec;
  spec.width = 40;
  spec.height = 30;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(5);
  spec.sample = test::random_samples(5);
  spec.sees = [](int i, int j, int c) { return !(i < 4 && j < 4) && (i * 3 + j + c) % 7 != 0; };
  return Asset::from_data(test::make_plane_asset(spec));
}

const glm::vec3 kViewer(0.3f, -3.f, 0.2f);
const glm::vec3 kUnseen(1, 0, 1);

// A third-party strategy: every seen texel takes a fixed share of its best candidate, and it
// records what the driver handed it.
class FixedShare : public TmStrategy {
 public:
  explicit FixedShare(float share, int t_n_cameras = 0) : share_(share), t_n_cameras_(t_n_cameras) {}
  std::string name() const override { return "fixed"; }
  int t_n_cameras() const override { return t_n_cameras_; }
  Status prepare(const AssetView& asset, const SeamNeighbourhood& neighbourhood) override {
    ++prepares;
    prepared_texels = asset.texels.size;
    atlas_width = neighbourhood.width();
    return fail_prepare ? Status::error("fixed: cannot prepare") : Status::ok();
  }
  Status choose(const TmView& view, TmOutput* out) override {
    ++views;
    last_temporal = view.temporal;
    last_viewer = view.viewer;
    EXPECT_EQ(view.candidates.size(), view.asset.texels.size);
    EXPECT_EQ(view.t_n.width, int(view.asset.atlas_width));
    if (fail_choose) return Status::error("fixed: gave up on view " + std::to_string(views));
    for (size_t r = 0; r < view.candidates.size(); ++r)
      if (view.candidates[r].sample[0] != kNoSample) out->set_share(r, share_);
    return Status::ok();
  }
  void reset() override { ++resets; }

  int prepares = 0, views = 0, resets = 0;
  size_t prepared_texels = 0;
  int atlas_width = 0;
  const TemporalOptions* last_temporal = nullptr;
  glm::vec3 last_viewer{0.f};
  bool fail_prepare = false, fail_choose = false;

 private:
  float share_;
  int t_n_cameras_;
};

bool same_bytes(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(TmStrategy, AThirdPartyStrategyPlugsIntoTheBlenderAndGivesWhatItChose) {
  // Share 1 of the best candidate with t_n over the two best is fdi at W = 0 with k = 2.
  for (SampleEncoding e : {SampleEncoding::srgb8, SampleEncoding::half}) {
    const Asset asset = test_asset(e);
    auto strategy = std::make_shared<FixedShare>(1.f, 2);
    BlendOptions blend;
    blend.k = 5;  // the strategy's t_n_cameras wins
    SeamBlender blender(asset.view(), blend, strategy);
    EXPECT_EQ(strategy->prepares, 1);
    EXPECT_EQ(strategy->prepared_texels, asset.view().texels.size);
    EXPECT_EQ(strategy->atlas_width, 40);
    EXPECT_EQ(blender.blend_options().k, 2);
    ViewTexture got;
    blender.blend(kViewer, &got, kUnseen);
    ASSERT_TRUE(blender.status()) << blender.status().message();
    EXPECT_EQ(strategy->views, 1);
    EXPECT_EQ(strategy->last_temporal, nullptr);
    EXPECT_EQ(strategy->last_viewer, kViewer);
    BlendOptions fdi0;
    fdi0.k = 2;
    fdi0.fdi_width = 0.f;
    ViewTexture expected;
    blend_view(asset.view(), kViewer, fdi0, &expected, kUnseen);
    for (size_t i = 0; i < got.rgb.size(); ++i) ASSERT_NEAR(got.rgb[i], expected.rgb[i], 2e-5f) << i;
    EXPECT_EQ(got.t_m_camera, expected.t_m_camera);
    EXPECT_EQ(got.state, expected.state);
    // It is the built-in smooth strategy without a radius, byte for byte.
    SeamOptions smooth;
    smooth.strategy = SeamStrategy::smooth;
    smooth.radius = 0.f;
    smooth.t_n_cameras = 2;
    SeamBlender builtin(asset.view(), blend, smooth);
    ViewTexture reference;
    builtin.blend(kViewer, &reference, kUnseen);
    EXPECT_TRUE(same_bytes(got.rgb, reference.rgb));
    EXPECT_EQ(got.t_m_camera, reference.t_m_camera);
  }
}

TEST(TmStrategy, SharesBetweenTheCandidatesMixTheirTm) {
  const Asset asset = test_asset();
  BlendOptions blend;
  ViewTexture t_n;
  std::vector<TmCandidate> candidates;
  blend_t_n(asset.view(), kViewer, blend, &t_n, &candidates, kUnseen);
  for (float s : {0.f, 0.25f, 1.f}) {
    SeamBlender blender(asset.view(), blend, std::make_shared<FixedShare>(s));
    ViewTexture got;
    blender.blend(kViewer, &got, kUnseen);
    for (size_t r = 0; r < candidates.size(); ++r) {
      const TmCandidate& c = candidates[r];
      const uint32_t t = asset.view().texels[r].texel;
      if (c.sample[0] == kNoSample) {
        EXPECT_EQ(got.state[t], ViewTexture::kUnseen);
        continue;
      }
      const float s_eff = c.sample[1] == kNoSample ? 1.f : s;
      for (int ch = 0; ch < 3; ++ch) {
        const float expected = t_n.rgb[3 * t + ch] + s_eff * c.t_m[0][ch] + (1.f - s_eff) * c.t_m[1][ch];
        ASSERT_NEAR(got.rgb[3 * t + ch], expected, 1e-6f) << r;
      }
      EXPECT_EQ(got.t_m_camera[t], s_eff >= 0.5f ? c.camera[0] : c.camera[1]);
    }
  }
}

TEST(TmStrategy, PlaybackDrivesAThirdPartyStrategyWithItsTemporalStateAndName) {
  const Asset asset = test_asset();
  auto strategy = std::make_shared<FixedShare>(0.5f);
  PlaybackOptions options;
  options.temporal.enabled = true;
  Playback playback(asset.view(), options, strategy);
  EXPECT_EQ(playback.mode_name(), "fdi+fixed");
  EXPECT_EQ(playback.strategy(), strategy.get());
  const Camera view = asset.view().cameras[2];
  playback.render(view);
  playback.render(view);
  EXPECT_TRUE(playback.status());
  EXPECT_EQ(strategy->views, 2);
  ASSERT_NE(strategy->last_temporal, nullptr);
  EXPECT_TRUE(strategy->last_temporal->enabled);
  EXPECT_EQ(strategy->last_viewer, glm::vec3(view.center()));
  playback.reset();
  EXPECT_EQ(strategy->resets, 1);
  // Without temporal coherence the strategy is told to keep no state.
  options.temporal.enabled = false;
  Playback stateless(asset.view(), options, strategy);
  stateless.blend(view);
  EXPECT_EQ(strategy->last_temporal, nullptr);
  // The built-in strategies are reported under their own names as before.
  PlaybackOptions smooth;
  smooth.seams.strategy = SeamStrategy::smooth;
  EXPECT_EQ(Playback(asset.view(), smooth).mode_name(), "fdi+smooth");
  EXPECT_EQ(Playback(asset.view(), PlaybackOptions{}).mode_name(), "fdi");
}

TEST(TmStrategy, AFailingStrategyIsAStatusAndTheViewShowsTnAlone) {
  const Asset asset = test_asset();
  const AssetView& a = asset.view();
  BlendOptions blend;
  ViewTexture t_n;
  std::vector<TmCandidate> candidates;
  blend_t_n(a, kViewer, blend, &t_n, &candidates, kUnseen);
  fill_gutter(a, &t_n);

  auto failing = std::make_shared<FixedShare>(1.f);
  failing->fail_choose = true;
  SeamBlender blender(a, blend, failing);
  ViewTexture got;
  blender.blend(kViewer, &got, kUnseen);
  EXPECT_FALSE(blender.status());
  EXPECT_EQ(blender.status().message(), "fixed: gave up on view 1");
  EXPECT_TRUE(same_bytes(got.rgb, t_n.rgb));
  failing->fail_choose = false;
  blender.blend(kViewer, &got, kUnseen);
  EXPECT_TRUE(blender.status());  // the status is the last view's

  auto unprepared = std::make_shared<FixedShare>(1.f);
  unprepared->fail_prepare = true;
  PlaybackOptions options;
  options.holes = HoleMode::flag;  // the corner no camera sees stays unseen, as in blend_t_n
  Playback playback(a, options, unprepared);
  EXPECT_EQ(playback.status().message(), "fixed: cannot prepare");
  const ViewTexture& view = playback.blend(a.cameras[0]);
  EXPECT_EQ(unprepared->views, 0);  // never asked to choose
  ViewTexture expected;
  blend_t_n(a, glm::vec3(a.cameras[0].center()), blend, &expected, &candidates, options.render.unseen_colour);
  fill_gutter(a, &expected);
  EXPECT_TRUE(same_bytes(view.rgb, expected.rgb));
  EXPECT_FALSE(playback.status());
}

// The built-in strategies answer into per-record arrays exactly what they add to the texture
// (the Python module's SmoothSeams.choose returns those arrays).
TEST(TmStrategy, BuiltinStrategiesAnswerTheSameIntoRecordArrays) {
  for (SampleEncoding e : {SampleEncoding::srgb8, SampleEncoding::half})
    for (SeamStrategy kind : {SeamStrategy::smooth, SeamStrategy::cut}) {
      const Asset asset = test_asset(e);
      const AssetView& a = asset.view();
      SeamOptions seams;
      seams.strategy = kind;
      seams.edge_threshold = 0.02f;
      TemporalOptions temporal;
      SeamBlender blender(a, BlendOptions{}, seams);
      // The same strategy kind, driven by hand into record arrays.
      BuiltinSeams by_hand(seams);
      SeamNeighbourhood neighbourhood(a);
      ASSERT_TRUE(by_hand.prepare(a, neighbourhood));
      for (const glm::vec3& viewer : {kViewer, glm::vec3(-0.8f, -3.f, 0.4f), glm::vec3(0.9f, -2.5f, 0.f)}) {
        ViewTexture expected;
        blender.blend(viewer, &expected, kUnseen, &temporal);
        ViewTexture t_n;
        std::vector<TmCandidate> candidates;
        blend_t_n(a, viewer, blender.blend_options(), &t_n, &candidates, kUnseen);
        std::vector<float> t_m(3 * a.texels.size, std::numeric_limits<float>::quiet_NaN());
        std::vector<uint16_t> cameras(a.texels.size, 7);
        TmOutput records(a, candidates, t_m.data(), cameras.data());
        const TmView view{a, neighbourhood, viewer, t_n, candidates, &temporal};
        ASSERT_TRUE(by_hand.choose(view, &records));
        EXPECT_EQ(first_bad_t_m(candidates, t_m.data()), candidates.size());
        TmOutput into(a, candidates, &t_n);
        into.set_all(t_m.data(), cameras.data());
        fill_gutter(a, &t_n);
        EXPECT_TRUE(same_bytes(t_n.rgb, expected.rgb)) << to_string(kind);
        EXPECT_EQ(t_n.t_m_camera, expected.t_m_camera) << to_string(kind);
      }
    }
}

// A built-in strategy asked to choose before prepare() (or for another asset) is a status, not an
// abort: the Python module lets a script call choose() directly.
TEST(TmStrategy, AnUnpreparedBuiltinStrategyIsAStatus) {
  const Asset asset = test_asset();
  const AssetView& a = asset.view();
  ViewTexture t_n;
  std::vector<TmCandidate> candidates;
  blend_t_n(a, kViewer, BlendOptions{}, &t_n, &candidates, kUnseen);
  SeamNeighbourhood neighbourhood(a);
  std::vector<float> t_m(3 * a.texels.size, 0.f);
  std::vector<uint16_t> cameras(a.texels.size, 0);
  TmOutput records(a, candidates, t_m.data(), cameras.data());
  const TmView view{a, neighbourhood, kViewer, t_n, candidates, nullptr};
  for (SeamStrategy kind : {SeamStrategy::smooth, SeamStrategy::cut}) {
    SeamOptions seams;
    seams.strategy = kind;
    BuiltinSeams unprepared(seams);
    const Status status = unprepared.choose(view, &records);
    ASSERT_FALSE(status);
    EXPECT_NE(status.message().find("prepare() it for this asset"), std::string::npos) << status.message();
    const Asset other = test_asset();
    ASSERT_TRUE(unprepared.prepare(other.view(), neighbourhood));
    EXPECT_FALSE(unprepared.choose(view, &records));  // prepared for another asset
    ASSERT_TRUE(unprepared.prepare(a, neighbourhood));
    EXPECT_TRUE(unprepared.choose(view, &records));
  }
}

TEST(TmStrategy, BadAnswersAreFound) {
  const Asset asset = test_asset();
  const AssetView& a = asset.view();
  ViewTexture t_n;
  std::vector<TmCandidate> candidates;
  blend_t_n(a, kViewer, BlendOptions{}, &t_n, &candidates, kUnseen);
  const size_t n = candidates.size();
  std::vector<float> t_m(3 * n, 0.f), shares(n, 0.5f);
  EXPECT_EQ(first_bad_t_m(candidates, t_m.data()), n);
  EXPECT_EQ(first_bad_share(candidates, shares.data()), n);
  // Unseen records (the corner) are never read.
  ASSERT_EQ(candidates[0].sample[0], kNoSample);
  t_m[0] = std::numeric_limits<float>::quiet_NaN();
  shares[0] = 3.f;
  EXPECT_EQ(first_bad_t_m(candidates, t_m.data()), n);
  EXPECT_EQ(first_bad_share(candidates, shares.data()), n);
  for (size_t bad : {n - 1, n / 2, size_t(200)}) {
    ASSERT_NE(candidates[bad].sample[0], kNoSample);
    t_m[3 * bad + 2] = std::numeric_limits<float>::infinity();
    shares[bad] = -0.1f;
    EXPECT_EQ(first_bad_t_m(candidates, t_m.data()), bad);
    EXPECT_EQ(first_bad_share(candidates, shares.data()), bad);
  }
}

}  // namespace
}  // namespace machtex
