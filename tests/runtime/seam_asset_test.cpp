// Format version 2: atlas pages, the seam map and the gutter round-trip through the file, the
// reader rejects broken seam and gutter data with a message, and blending fills the gutter.

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "runtime/blend.h"

#include "runtime/asset.h"
#include "runtime_fixtures.h"

namespace machtex {
namespace {

AssetData with_seams() {
  test::PlaneAssetSpec spec;
  spec.width = 8;
  spec.height = 8;
  AssetData d = test::make_plane_asset(spec);
  // Two charts: the left and right halves; a crossing column on each side of the middle.
  d.texel_charts.resize(d.texels.size());
  for (size_t k = 0; k < d.texels.size(); ++k) d.texel_charts[k] = (d.texels[k].texel % 8) < 4 ? 0u : 1u;
  for (uint32_t chart = 0; chart < 2; ++chart)
    for (uint32_t y = 0; y < 8; ++y) {
      SeamCrossing g{};
      g.x = chart == 0 ? 4 : 3;
      g.y = int32_t(y);
      g.chart = chart;
      g.target_chart = 1 - chart;
      g.target[0] = chart == 0 ? 4.5f : 3.5f;
      g.target[1] = float(y) + 0.5f;
      g.rotation[0] = 1.f;
      d.seam_crossings.push_back(g);
    }
  std::sort(d.seam_crossings.begin(), d.seam_crossings.end(), seam_crossing_less);
  d.seam_radius = 1.f;
  d.pages = 2;
  return d;
}

TEST(AssetSeams, RoundTripExactly) {
  const AssetData d = with_seams();
  ASSERT_TRUE(validate_asset_data(d)) << validate_asset_data(d).message();
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes) << bytes.message();
  auto a = Asset::parse(*bytes);
  ASSERT_TRUE(a) << a.message();
  const AssetView& v = a->view();
  EXPECT_EQ(v.pages, 2u);
  EXPECT_EQ(v.seam_radius, 1.f);
  ASSERT_EQ(v.texel_charts.size, d.texel_charts.size());
  ASSERT_EQ(v.seam_crossings.size, d.seam_crossings.size());
  for (size_t i = 0; i < d.seam_crossings.size(); ++i) {
    EXPECT_EQ(v.seam_crossings[i].x, d.seam_crossings[i].x);
    EXPECT_EQ(v.seam_crossings[i].y, d.seam_crossings[i].y);
    EXPECT_EQ(v.seam_crossings[i].target[0], d.seam_crossings[i].target[0]);
  }
}

TEST(AssetSeams, AnAssetWithoutASeamMapHasOnePageAndNoCharts) {
  test::PlaneAssetSpec spec;
  auto a = Asset::parse(*serialize_asset(test::make_plane_asset(spec)));
  ASSERT_TRUE(a) << a.message();
  EXPECT_EQ(a->view().pages, 1u);
  EXPECT_TRUE(a->view().texel_charts.empty());
  EXPECT_TRUE(a->view().seam_crossings.empty());
}

TEST(AssetSeams, BrokenSeamDataIsRejected) {
  struct Case {
    const char* name;
    std::function<void(AssetData&)> edit;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"charts size", [](AssetData& d) { d.texel_charts.pop_back(); }, "one entry per texel"},
      {"crossing chart", [](AssetData& d) { d.seam_crossings.back().target_chart = 7; }, "names a chart"},
      {"crossing order", [](AssetData& d) { std::swap(d.seam_crossings[0], d.seam_crossings[1]); }, "ascending"},
      {"crossing outside", [](AssetData& d) { d.seam_crossings[0].x = 20; }, "farther outside the atlas"},
      {"target", [](AssetData& d) { d.seam_crossings[0].target[0] = -3.f; }, "outside the atlas"},
      {"rotation", [](AssetData& d) { d.seam_crossings[0].rotation[0] = 0.5f; }, "unit vector"},
      {"pages", [](AssetData& d) { d.pages = 3; }, "does not divide"},
      {"crossings alone", [](AssetData& d) { d.texel_charts.clear(); }, "without texel charts"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    AssetData d = with_seams();
    c.edit(d);
    const Status s = validate_asset_data(d);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find(c.expect), std::string::npos) << s.message();
  }
}

TEST(AssetSeams, AHugeFiniteSeamRadiusIsReadWithoutOverflow) {
  // The reader converted ceil(seam_radius) to a 64-bit integer, which a finite float above 2^63
  // does not fit (undefined behaviour; clang's UBSan in tests/fuzz reports it). Any finite
  // radius >= 0 is valid, and every crossing lies within this one.
  AssetData d = with_seams();
  d.seam_radius = 3e38f;
  d.seam_crossings[0].x = -1000000;
  std::sort(d.seam_crossings.begin(), d.seam_crossings.end(), seam_crossing_less);
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes) << bytes.message();
  auto a = Asset::parse(*bytes);
  ASSERT_TRUE(a) << a.message();
  EXPECT_EQ(a->view().seam_radius, 3e38f);
}

// An 8x8 plane whose first six columns are valid; columns 6 and 7 are a gutter repeating
// column 5.
AssetData with_gutter(std::function<bool(int, int, int)> sees = {}) {
  test::PlaneAssetSpec spec;
  spec.sees = std::move(sees);
  spec.on_proxy = [](int i, int) { return i < 6; };
  AssetData d = test::make_plane_asset(spec);
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 6; x < 8; ++x) d.gutter.push_back({y * 8 + x, y * 6 + 5});
  return d;
}

TEST(AssetGutter, RoundTripsExactly) {
  const AssetData d = with_gutter();
  ASSERT_TRUE(validate_asset_data(d)) << validate_asset_data(d).message();
  for (const GutterRecord& g : d.gutter) ASSERT_EQ(d.texels[g.source].texel, g.texel / 8 * 8 + 5);
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes) << bytes.message();
  auto a = Asset::parse(*bytes);
  ASSERT_TRUE(a) << a.message();
  const AssetView& v = a->view();
  ASSERT_EQ(v.gutter.size, d.gutter.size());
  for (size_t i = 0; i < d.gutter.size(); ++i) {
    EXPECT_EQ(v.gutter[i].texel, d.gutter[i].texel);
    EXPECT_EQ(v.gutter[i].source, d.gutter[i].source);
  }
  // Without a gutter there is no GUTR chunk and the view's gutter is empty.
  auto plain = Asset::parse(*serialize_asset(test::make_plane_asset(test::PlaneAssetSpec{})));
  ASSERT_TRUE(plain) << plain.message();
  EXPECT_TRUE(plain->view().gutter.empty());
}

TEST(AssetGutter, BrokenGutterDataIsRejected) {
  struct Case {
    const char* name;
    std::function<void(AssetData&)> edit;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"outside", [](AssetData& d) { d.gutter.back().texel = 64; }, "outside the atlas"},
      {"order", [](AssetData& d) { std::swap(d.gutter[0], d.gutter[1]); }, "strictly ascending"},
      {"duplicate", [](AssetData& d) { d.gutter[1].texel = d.gutter[0].texel; }, "strictly ascending"},
      {"source", [](AssetData& d) { d.gutter[3].source = uint32_t(d.texels.size()); }, "does not exist"},
      {"valid texel", [](AssetData& d) { d.gutter.insert(d.gutter.begin(), GutterRecord{0, 1}); }, "is a valid texel"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    AssetData d = with_gutter();
    c.edit(d);
    const Status s = validate_asset_data(d);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find(c.expect), std::string::npos) << s.message();
    EXPECT_FALSE(serialize_asset(d));
  }
}

TEST(AssetGutter, BlendingFillsTheGutterFromItsSources) {
  // Column 5 is unseen in rows 0..3: its gutter copies are unseen too.
  AssetData d = with_gutter([](int i, int j, int) { return !(i == 5 && j < 4); });
  const Asset a = Asset::from_data(std::move(d));
  const AssetView& v = a.view();
  ViewTexture tex;
  blend_view(v, glm::vec3(0, -3, 0), BlendOptions{}, &tex);
  for (const GutterRecord& g : v.gutter) {
    const size_t from = v.texels[g.source].texel;
    const bool seen = g.texel / 8 >= 4;
    EXPECT_EQ(tex.state[from], seen ? ViewTexture::kSeen : ViewTexture::kUnseen);
    EXPECT_EQ(tex.state[g.texel], seen ? ViewTexture::kGutterSeen : ViewTexture::kGutterUnseen);
    EXPECT_EQ(tex.t_m_camera[g.texel], tex.t_m_camera[from]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(tex.rgb[3 * g.texel + c], tex.rgb[3 * from + c]);
  }
  EXPECT_EQ(size_t(std::count(tex.state.begin(), tex.state.end(), ViewTexture::kSeen)), v.texels.size - 4);
}

}  // namespace
}  // namespace machtex
