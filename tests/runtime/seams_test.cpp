// Seam strategies (runtime/seams.h): t_n over k cameras, single-sourced t_m with a spatial
// cross-fade that continues through the seam map, structure votes (cut), hysteresis and fades in
// time, and no state in a single render.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "runtime/blend.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"
#include "runtime/runtime_fixtures.h"
#include "runtime/seams.h"

namespace machtex {
namespace {

using test::PlaneAssetSpec;
using test::SampleValue;

constexpr float kTnValue = 0.3f;   // every sample's t_n (linear)
constexpr float kTmCamera0 = 0.2f; // camera 0's t_m; camera 1's is 0

// A W x 8 plane seen by two cameras whose border weights make camera 0 the best left of column
// `boundary` and camera 1 from there on (10 : 1), whatever the viewer. Half floats: exact values.
AssetData split_asset(int width, int boundary, std::function<float(int i, int j, int camera)> t_m = {}) {
  PlaneAssetSpec spec;
  spec.width = width;
  spec.height = 8;
  spec.encoding = SampleEncoding::half;
  spec.cameras = test::arc_cameras(2);
  spec.sample = [=](int i, int j, int c) {
    SampleValue v;
    v.t_n = glm::vec3(kTnValue);
    v.t_m = glm::vec3(t_m ? t_m(i, j, c) : (c == 0 ? kTmCamera0 : 0.f));
    v.border = (c == 0) == (i < boundary) ? 1.f : 0.1f;
    return v;
  };
  return test::make_plane_asset(spec);
}

PlaybackOptions strategy(SeamStrategy s, float radius, int t_n_cameras = 2, bool temporal = false) {
  PlaybackOptions o;
  o.blend.mode = BlendMode::fdi;
  o.blend.k = 2;
  o.seams.strategy = s;
  o.seams.radius = radius;
  o.seams.t_n_cameras = t_n_cameras;
  o.temporal.enabled = temporal;
  return o;
}

ViewTexture seam_blend(const AssetView& a, const PlaybackOptions& o, const glm::vec3& viewer) {
  SeamBlender b(a, o.blend, o.seams);
  ViewTexture t;
  b.blend(viewer, &t, glm::vec3(1, 0, 1));
  return t;
}

// Camera 0's share of t_m at texel (i, j) in a split asset.
float share0(const ViewTexture& t, int i, int j) {
  return (t.rgb[3 * size_t(j * t.width + i)] - kTnValue) / kTmCamera0;
}

const glm::vec3 kCentre(0.f, -3.f, 0.3f);

TEST(SeamNames, RoundTripAndReportNames) {
  for (SeamStrategy s : {SeamStrategy::none, SeamStrategy::smooth, SeamStrategy::cut}) {
    SeamStrategy back = SeamStrategy::none;
    ASSERT_TRUE(parse_seam_strategy(to_string(s), &back));
    EXPECT_EQ(back, s);
  }
  SeamStrategy untouched = SeamStrategy::cut;
  EXPECT_FALSE(parse_seam_strategy("smoothest", &untouched));
  EXPECT_EQ(untouched, SeamStrategy::cut);
  EXPECT_EQ(seam_strategy_names(), "none, smooth, cut");
  EXPECT_EQ(mode_name(BlendMode::fdi, SeamStrategy::smooth), "fdi+smooth");
  EXPECT_EQ(mode_name(BlendMode::fdi, SeamStrategy::none), "fdi");
  EXPECT_EQ(mode_name(BlendMode::fdi_paper, SeamStrategy::none), "fdi-paper");
}

TEST(SeamSmooth, WithoutRadiusItIsFdiAtZeroWidth) {
  // One label per texel, no neighbourhood: t_m from the best camera alone, t_n over the two best,
  // which is fdi at W = 0 for k = 2 (ties aside, which random samples do not produce).
  PlaneAssetSpec spec;
  spec.width = 12;
  spec.height = 10;
  spec.sample = test::random_samples(3);
  spec.sees = [](int i, int j, int c) { return (i + j + c) % 5 != 0; };
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  const glm::vec3 viewer(0.4f, -3.f, 0.2f);
  BlendOptions fdi0;
  fdi0.k = 2;
  fdi0.fdi_width = 0.f;
  ViewTexture expected;
  blend_view(asset.view(), viewer, fdi0, &expected);
  const ViewTexture got = seam_blend(asset.view(), strategy(SeamStrategy::smooth, 0.f), viewer);
  ASSERT_EQ(got.rgb.size(), expected.rgb.size());
  for (size_t i = 0; i < got.rgb.size(); ++i) EXPECT_NEAR(got.rgb[i], expected.rgb[i], 2e-5f) << i;
  EXPECT_EQ(got.t_m_camera, expected.t_m_camera);
  EXPECT_EQ(got.state, expected.state);
}

TEST(SeamSmooth, TnIsBlendedOverTheStrategysCameraCount) {
  // With t_m = 0 everywhere, a strategy's texture is its t_n blend: linear over t_n_cameras.
  for (int k : {2, 3, 5}) {
    PlaneAssetSpec spec;
    spec.width = 10;
    spec.height = 6;
    spec.cameras = test::arc_cameras(6);
    spec.sample = [](int i, int j, int c) {
      SampleValue v = test::random_samples(11)(i, j, c);
      v.t_m = glm::vec3(0.f);
      return v;
    };
    const Asset asset = Asset::from_data(test::make_plane_asset(spec));
    BlendOptions linear;
    linear.mode = BlendMode::linear;
    linear.k = k;
    ViewTexture expected;
    blend_view(asset.view(), kCentre, linear, &expected);
    const ViewTexture got = seam_blend(asset.view(), strategy(SeamStrategy::smooth, 3.f, k), kCentre);
    for (size_t i = 0; i < got.rgb.size(); ++i) ASSERT_NEAR(got.rgb[i], expected.rgb[i], 1e-5f) << "k " << k;
  }
}

TEST(SeamSmooth, LabelsChangeAsAShortSpatialCrossFade) {
  const int width = 24, boundary = 12;
  const Asset asset = Asset::from_data(split_asset(width, boundary));
  const ViewTexture step = seam_blend(asset.view(), strategy(SeamStrategy::smooth, 0.f), kCentre);
  const ViewTexture fade = seam_blend(asset.view(), strategy(SeamStrategy::smooth, 3.f), kCentre);
  for (int j = 0; j < 8; ++j) {
    float previous = 2.f;
    for (int i = 0; i < width; ++i) {
      // Without a radius: a step at the boundary, single-sourced.
      EXPECT_NEAR(share0(step, i, j), i < boundary ? 1.f : 0.f, 1e-3f) << i << "," << j;
      EXPECT_EQ(step.t_m_camera[size_t(j * width + i)], i < boundary ? 0 : 1);
      // With radius 3: pure beyond 3 texels of the boundary, a monotone fade within.
      const float s = share0(fade, i, j);
      if (i < boundary - 3) { EXPECT_NEAR(s, 1.f, 1e-3f) << i << "," << j; }
      if (i >= boundary + 3) { EXPECT_NEAR(s, 0.f, 1e-3f) << i << "," << j; }
      if (i == boundary - 1 || i == boundary) {
        EXPECT_GT(s, 0.05f) << i << "," << j;
        EXPECT_LT(s, 0.95f) << i << "," << j;
      }
      EXPECT_LE(s, previous + 1e-4f) << i << "," << j;
      previous = s;
    }
  }
}

TEST(SeamSmooth, TheCrossFadeFollowsTheSeamMapAcrossChartBorders) {
  // Two charts, the left and right halves of an 8 x 8 atlas. Chart 0's surface continues at
  // column 7 (its right neighbour on the surface), not at the adjacent column 4; only column 7
  // has camera 1 as its best camera.
  AssetData d = split_asset(8, 8, {});
  for (size_t r = 0; r < d.texels.size(); ++r) {
    const int i = int(d.texels[r].texel % 8);
    for (uint64_t s = d.sample_offsets[r]; s < d.sample_offsets[r + 1]; ++s) {
      SampleHalf& x = d.samples_half[s];
      x.weight = uint16_t((x.camera == 1) == (i == 7) ? 65535 : 6554);
    }
  }
  test::cut_into_cylinder(&d);
  const Asset with_map = Asset::from_data(d);
  AssetData plain = d;
  plain.texel_charts.clear();
  plain.seam_crossings.clear();
  plain.seam_radius = 0.f;
  const Asset without_map = Asset::from_data(plain);
  const ViewTexture across = seam_blend(with_map.view(), strategy(SeamStrategy::smooth, 1.f), kCentre);
  const ViewTexture adjacent = seam_blend(without_map.view(), strategy(SeamStrategy::smooth, 1.f), kCentre);
  for (int j = 0; j < 8; ++j) {
    // Column 3's neighbour across the seam is column 7 (camera 1): its t_m is a mix.
    EXPECT_LT(share0(across, 3, j), 0.95f) << j;
    EXPECT_GT(share0(across, 3, j), 0.05f) << j;
    // Read as one chart, column 3's neighbours are columns 2 and 4 (camera 0): no mix.
    EXPECT_NEAR(share0(adjacent, 3, j), 1.f, 1e-3f) << j;
    // Column 6 sits next to column 7 in both.
    EXPECT_LT(share0(across, 6, j), 0.95f) << j;
  }
}

TEST(SeamCut, AnEdgeStructureTakesOneCameraAcrossTheLabelBoundary) {
  // Row 4 is an edge (strong t_m in both cameras, camera 0's brighter) that crosses the label
  // boundary at column 15 of 24: camera 0 carries more weight over it, so under `cut` the whole
  // row takes camera 0, while `smooth` breaks it at the boundary.
  const int width = 24, boundary = 15;
  auto t_m = [](int, int j, int c) { return j == 4 ? (c == 0 ? 0.2f : 0.1f) : 0.f; };
  const Asset asset = Asset::from_data(split_asset(width, boundary, t_m));
  const ViewTexture smooth = seam_blend(asset.view(), strategy(SeamStrategy::smooth, 0.f), kCentre);
  PlaybackOptions o = strategy(SeamStrategy::cut, 0.f);
  SeamBlender cut(asset.view(), o.blend, o.seams);
  EXPECT_EQ(cut.structure_count(), 1u);
  ViewTexture t;
  cut.blend(kCentre, &t, glm::vec3(1, 0, 1));
  for (int i = 0; i < width; ++i) {
    const size_t texel = size_t(4 * width + i);
    EXPECT_EQ(smooth.t_m_camera[texel], i < boundary ? 0 : 1) << i;
    EXPECT_EQ(t.t_m_camera[texel], 0) << i;
    EXPECT_NEAR(t.rgb[3 * texel], kTnValue + 0.2f, 1e-3f) << i;
    // Off the edge the label is the best camera's, as in smooth.
    EXPECT_EQ(t.t_m_camera[size_t(2 * width + i)], i < boundary ? 0 : 1) << i;
  }
  // Tiles bound a structure: 8-texel tiles cut the row into three.
  o.seams.cut_tile = 8;
  SeamBlender tiled(asset.view(), o.blend, o.seams);
  EXPECT_EQ(tiled.structure_count(), 3u);
  tiled.blend(kCentre, &t, glm::vec3(1, 0, 1));
  EXPECT_EQ(t.t_m_camera[size_t(4 * width + 20)], 1);  // the last tile lies beyond the boundary
}

// Two cameras on an arc, t_m 0.2 for camera 0 and 0 for camera 1 everywhere, plain weights.
Asset arc_asset() {
  PlaneAssetSpec spec;
  spec.width = 16;
  spec.height = 8;
  spec.encoding = SampleEncoding::half;
  spec.cameras = test::arc_cameras(2);
  spec.sample = [](int, int, int c) {
    SampleValue v;
    v.t_n = glm::vec3(kTnValue);
    v.t_m = glm::vec3(c == 0 ? kTmCamera0 : 0.f);
    return v;
  };
  return Asset::from_data(test::make_plane_asset(spec));
}

TEST(SeamTemporal, ALabelChangeIsCrossFadedOverFadeViews) {
  const Asset asset = arc_asset();
  const AssetView& a = asset.view();
  const glm::vec3 at0(a.cameras[0].center()), at1(a.cameras[1].center());
  PlaybackOptions o = strategy(SeamStrategy::smooth, 0.f, 2, true);
  o.temporal.hysteresis = 0.f;
  o.temporal.fade_views = 4;
  SeamBlender b(a, o.blend, o.seams);
  ViewTexture t;
  b.blend(at0, &t, glm::vec3(1, 0, 1), &o.temporal);  // every texel: camera 0 (the epipole)
  for (int i = 0; i < 16; ++i) ASSERT_NEAR(share0(t, i, 3), 1.f, 1e-3f);
  for (int view = 1; view <= 5; ++view) {
    b.blend(at1, &t, glm::vec3(1, 0, 1), &o.temporal);  // every texel now prefers camera 1
    const float expected = std::max(0.f, 1.f - float(view) / 4.f);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 16; ++i) ASSERT_NEAR(share0(t, i, j), expected, 1e-3f) << "view " << view;
  }
  // Stateless, the same view switches at once.
  ViewTexture once;
  SeamBlender fresh(a, o.blend, o.seams);
  fresh.blend(at0, &once, glm::vec3(1, 0, 1));
  fresh.blend(at1, &once, glm::vec3(1, 0, 1));
  EXPECT_NEAR(share0(once, 5, 5), 0.f, 1e-3f);
  // reset() forgets: the next view is the stateless one.
  b.blend(at0, &t, glm::vec3(1, 0, 1), &o.temporal);
  b.reset();
  b.blend(at1, &t, glm::vec3(1, 0, 1), &o.temporal);
  EXPECT_EQ(t.rgb, once.rgb);
}

TEST(SeamTemporal, HysteresisKeepsTheLabelUntilTheNewCameraWinsClearly) {
  const Asset asset = arc_asset();
  const AssetView& a = asset.view();
  const glm::vec3 at0(a.cameras[0].center());
  const glm::vec3 slightly_right(0.15f, -4.f, 0.3f);  // just past the middle of the arc
  PlaybackOptions o = strategy(SeamStrategy::smooth, 0.f, 2, true);
  o.temporal.fade_views = 1;
  auto label_count = [](const ViewTexture& t, uint16_t camera) {
    return std::count(t.t_m_camera.begin(), t.t_m_camera.end(), camera);
  };
  ViewTexture stateless;
  SeamBlender plain(a, o.blend, o.seams);
  plain.blend(slightly_right, &stateless, glm::vec3(1, 0, 1));
  ASSERT_GT(label_count(stateless, 1), 0);  // some texels prefer camera 1 from there
  for (float h : {0.f, 0.15f, 2.f}) {
    o.temporal.hysteresis = h;
    SeamBlender b(a, o.blend, o.seams);
    ViewTexture t;
    b.blend(at0, &t, glm::vec3(1, 0, 1), &o.temporal);
    b.blend(slightly_right, &t, glm::vec3(1, 0, 1), &o.temporal);
    if (h == 0.f) { EXPECT_EQ(t.t_m_camera, stateless.t_m_camera); }
    if (h > 0.f) { EXPECT_LT(label_count(t, 1), label_count(stateless, 1)) << h; }
    if (h > 1.f) { EXPECT_EQ(label_count(t, 1), 0); }  // weights differ by at most 1
    // Back to camera 0: nothing has to change, nothing pops.
    b.blend(at0, &t, glm::vec3(1, 0, 1), &o.temporal);
    EXPECT_EQ(label_count(t, 1), 0);
  }
}

TEST(SeamPlayback, PlaybackKeepsStateAndASingleRenderHasNone) {
  const Asset asset = arc_asset();
  const AssetView& a = asset.view();
  PlaybackOptions o = strategy(SeamStrategy::smooth, 2.f, 2, true);
  o.temporal.hysteresis = 0.f;
  o.temporal.fade_views = 3;
  Camera view0 = a.cameras[0], view1 = a.cameras[1];
  Playback playback(a, o);
  playback.blend(view0);
  const ViewTexture fading = playback.blend(view1);
  ViewTexture single;
  render_single_view(a, view1, o, &single);
  EXPECT_NE(fading.rgb, single.rgb);  // mid-fade
  Playback fresh(a, o);
  EXPECT_EQ(fresh.blend(view1).rgb, single.rgb);
  playback.reset();
  EXPECT_EQ(playback.blend(view1).rgb, single.rgb);
  EXPECT_EQ(mode_name(o), "fdi+smooth");
}

TEST(SeamBlend, ResultIsIndependentOfTheThreadCountAndEncoding) {
  for (SampleEncoding e : {SampleEncoding::srgb8, SampleEncoding::half}) {
    PlaneAssetSpec spec;
    spec.width = 40;
    spec.height = 30;
    spec.encoding = e;
    spec.cameras = test::arc_cameras(5);
    spec.sample = test::random_samples(17);
    spec.sees = [](int i, int j, int c) { return (i * 3 + j + c) % 7 != 0; };
    spec.on_proxy = [](int i, int j) { return (i - 20) * (i - 20) + (j - 15) * (j - 15) < 260; };
    const Asset asset = Asset::from_data(test::make_plane_asset(spec));
    for (SeamStrategy s : {SeamStrategy::smooth, SeamStrategy::cut}) {
      PlaybackOptions o = strategy(s, 3.f, 4, true);
      std::vector<std::vector<float>> results;
      for (int threads : {1, 2, 3}) {
        set_runtime_threads(threads);
        SeamBlender b(asset.view(), o.blend, o.seams);
        ViewTexture t;
        b.blend(glm::vec3(-0.5f, -3.f, 0.3f), &t, glm::vec3(1, 0, 1), &o.temporal);
        b.blend(glm::vec3(0.6f, -3.f, 0.3f), &t, glm::vec3(1, 0, 1), &o.temporal);
        for (float v : t.rgb) ASSERT_TRUE(std::isfinite(v));
        results.push_back(t.rgb);
      }
      set_runtime_threads(0);
      EXPECT_EQ(results[0], results[1]);
      EXPECT_EQ(results[0], results[2]);
    }
  }
}

}  // namespace
}  // namespace machtex
