// The playback object (runtime/playback.h): state kept between views, no per-view allocation,
// the same pictures as the stateless path; and the flat-scene correctness check in miniature:
// rendering a capture camera from the asset reproduces what that camera saw.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "runtime/playback.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

using test::PlaneAssetSpec;
using test::SampleValue;

AssetData demo_asset(SampleEncoding encoding = SampleEncoding::srgb8) {
  PlaneAssetSpec spec;
  spec.width = 48;
  spec.height = 48;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(5, 4.0, 40.0, 96, 72);
  spec.sees = [](int i, int j, int) { return !(i > 40 && j > 40); };
  spec.sample = test::random_samples(21);
  return test::make_plane_asset(spec);
}

std::vector<Camera> path_cameras(int count) {
  std::vector<Camera> views;
  for (int i = 0; i < count; ++i) {
    const double a = (-30.0 + 60.0 * i / std::max(1, count - 1)) * M_PI / 180.0;
    views.push_back(look_at_camera("view_" + std::to_string(i), 80, 60, 55.0,
                                   glm::dvec3(3.5 * std::sin(a), -3.5 * std::cos(a), 0.2),
                                   glm::dvec3(0), glm::dvec3(0, 0, 1)));
  }
  return views;
}

bool same_frame(const Frame& a, const Frame& b) {
  return a.width == b.width && a.height == b.height && a.proxy == b.proxy && a.coverage == b.coverage &&
         a.color.pixels.size() == b.color.pixels.size() &&
         std::memcmp(a.color.pixels.data(), b.color.pixels.data(), a.color.pixels.size() * sizeof(float)) == 0 &&
         std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

TEST(Playback, PlaysViewsLikeTheStatelessPathAndKeepsItsBuffers) {
  const Asset asset = Asset::from_data(demo_asset());
  PlaybackOptions options;
  options.blend.mode = BlendMode::fdi;
  Playback playback(asset.view(), options);
  EXPECT_EQ(playback.views_played(), 0);
  const std::vector<Camera> views = path_cameras(6);
  const float* rgb = nullptr;
  const float* color = nullptr;
  for (size_t i = 0; i < views.size(); ++i) {
    const Frame& frame = playback.render(views[i]);
    EXPECT_EQ(playback.views_played(), int(i) + 1);
    if (i == 0) {
      rgb = playback.texture().rgb.data();
      color = frame.color.pixels.data();
    } else {
      EXPECT_EQ(playback.texture().rgb.data(), rgb) << "texture reallocated at view " << i;
      EXPECT_EQ(frame.color.pixels.data(), color) << "frame reallocated at view " << i;
    }
    ViewTexture single_texture;
    const Frame single = render_single_view(asset.view(), views[i], options, &single_texture);
    EXPECT_TRUE(same_frame(frame, single)) << "view " << i;
    EXPECT_EQ(single_texture.rgb, playback.texture().rgb);
    EXPECT_EQ(&frame, &playback.frame());
  }
  EXPECT_EQ(playback.timings().blends, 6);
  EXPECT_EQ(playback.timings().renders, 6);
  EXPECT_GT(playback.timings().blend_seconds, 0.0);
  playback.blend(views[0]);
  EXPECT_EQ(playback.views_played(), 7);
  EXPECT_EQ(playback.timings().renders, 6);
  playback.reset();
  EXPECT_EQ(playback.views_played(), 0);
  EXPECT_EQ(playback.timings().blends, 0);
}

TEST(RankCache, ReusedRankingsGiveTheFullBlendBitForBit) {
  // Twelve cameras around the plane, viewers 0.5 degrees apart: most texels keep their ranking
  // from view to view; every texture equals the full blend's; a change of k or of asset forgets.
  PlaneAssetSpec spec;
  spec.width = 40;
  spec.height = 40;
  spec.cameras = test::arc_cameras(12, 4.0, 70.0, 96, 72);
  spec.sample = test::random_samples(3);
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  for (int k : {1, 2, 4}) {
    BlendOptions o;
    o.k = k;
    RankCache ranks;
    ViewTexture a, b;
    size_t reused = 0;
    for (int i = 0; i < 40; ++i) {
      const double t = (-10.0 + 0.5 * i) * M_PI / 180.0;
      const glm::vec3 viewer(float(3.5 * std::sin(t)), float(-3.5 * std::cos(t)), 0.3f);
      blend_view(asset.view(), viewer, o, &a, glm::vec3(1, 0, 1), nullptr, &ranks);
      blend_view(asset.view(), viewer, o, &b);
      ASSERT_EQ(0, std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float))) << "k " << k << " view " << i;
      ASSERT_EQ(a.t_m_camera, b.t_m_camera);
      EXPECT_EQ(ranks.reused() + ranks.reranked(), asset.view().texels.size);
      if (i == 0) {
        EXPECT_EQ(ranks.reused(), 0u);
      }
      reused += ranks.reused();
    }
    EXPECT_GT(double(reused), 0.5 * 39 * double(asset.view().texels.size)) << "k " << k;
    o.k = k + 1;  // another k: every texel ranked afresh
    blend_view(asset.view(), glm::vec3(0, -3.5f, 0.3f), o, &a, glm::vec3(1, 0, 1), nullptr, &ranks);
    EXPECT_EQ(ranks.reused(), 0u);
  }
}

TEST(Playback, UnseenTexelsAreDrawnInTheFillColourAndLeftOutOfCoverage) {
  const Asset asset = Asset::from_data(demo_asset());
  PlaybackOptions options;
  options.holes = HoleMode::flag;
  options.render.unseen_colour = {0.f, 1.f, 0.5f};
  Playback playback(asset.view(), options);
  const Camera view = look_at_camera("front", 96, 96, 2.0 * std::atan(1.0 / 3.0) * 180.0 / M_PI,
                                     glm::dvec3(0, -3, 0), glm::dvec3(0), glm::dvec3(0, 0, 1));
  const Frame& f = playback.render(view);
  int unseen = 0, covered = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const size_t p = size_t(y) * 96 + x;
      ASSERT_EQ(f.proxy[p], 1);
      // Texels i, j > 40 of 48 are unseen: pixels (2i..2i+1, 2j..2j+1).
      const bool in_hole = x >= 2 * 41 && y >= 2 * 41;
      EXPECT_EQ(f.coverage[p], in_hole ? 0 : 1) << x << "," << y;
      if (x >= 2 * 41 + 2 && y >= 2 * 41 + 2) {
        EXPECT_EQ(f.color.rgb(x, y), options.render.unseen_colour);
        ++unseen;
      }
      covered += f.coverage[p];
    }
  EXPECT_GT(unseen, 0);
  EXPECT_GT(covered, 96 * 96 / 2);
}

TEST(Playback, HolesAreFilledByDefaultFlaggedAndLeftOutOfCoverage) {
  const Asset asset = Asset::from_data(demo_asset());
  PlaybackOptions options;
  options.render.unseen_colour = {0.f, 1.f, 0.5f};
  ASSERT_EQ(options.holes, HoleMode::fill);
  const Camera view = look_at_camera("front", 96, 96, 2.0 * std::atan(1.0 / 3.0) * 180.0 / M_PI,
                                     glm::dvec3(0, -3, 0), glm::dvec3(0), glm::dvec3(0, 0, 1));
  for (bool single : {false, true}) {
    Playback playback(asset.view(), options);
    ViewTexture texture;
    const Frame f = single ? render_single_view(asset.view(), view, options, &texture) : playback.render(view);
    if (!single) texture = playback.texture();
    int filled = 0;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x) {
        const size_t p = size_t(y) * 96 + x;
        const bool in_hole = x >= 2 * 41 && y >= 2 * 41;
        EXPECT_EQ(f.coverage[p], in_hole ? 0 : 1) << x << "," << y;
        EXPECT_EQ(f.filled[p], in_hole ? 1 : 0) << x << "," << y;
        if (in_hole) {
          EXPECT_NE(f.color.rgb(x, y), options.render.unseen_colour) << x << "," << y;
          ++filled;
        }
      }
    EXPECT_GT(filled, 0);
    for (size_t i = 0; i < texture.state.size(); ++i) EXPECT_NE(texture.state[i], ViewTexture::kUnseen) << i;
  }
}

class PlaybackEncodings : public ::testing::TestWithParam<SampleEncoding> {};

TEST_P(PlaybackEncodings, CaptureCameraReproducesItsOwnView) {
  // Every camera saw the plane through a smooth, camera-dependent colour field; rendering the
  // asset from camera c must give camera c's colours (ULR is epipole-consistent).
  PlaneAssetSpec spec;
  spec.width = 64;
  spec.height = 64;
  spec.encoding = GetParam();
  spec.cameras = test::arc_cameras(4, 4.0, 30.0, 80, 60);
  spec.sample = [](int i, int j, int c) {
    SampleValue v;
    v.t_n = glm::vec3(0.2f + 0.5f * i / 63.f, 0.2f + 0.5f * j / 63.f, 0.1f + 0.2f * c);
    v.t_m = glm::vec3(((i / 8 + j / 8) % 2) ? 0.1f : 0.f, 0.f, 0.f);
    return v;
  };
  const AssetData data = test::make_plane_asset(spec);
  const Asset asset = Asset::from_data(data);
  PlaybackOptions options;
  options.blend.mode = BlendMode::fdi;
  options.blend.ulr_epsilon = 1e-6f;
  for (int c = 0; c < 4; ++c) {
    Playback playback(asset.view(), options);
    const Frame& f = playback.render(asset.view().cameras[c]);
    int checked = 0;
    for (size_t p = 0; p < f.coverage.size(); ++p) {
      if (!f.coverage[p]) continue;
      EXPECT_NEAR(f.color.pixels[3 * p + 2], 0.1f + 0.2f * c, 5e-3f) << "camera " << c;
      ++checked;
    }
    EXPECT_GT(checked, 500);
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlaybackEncodings,
                         ::testing::Values(SampleEncoding::srgb8, SampleEncoding::half),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace machtex
