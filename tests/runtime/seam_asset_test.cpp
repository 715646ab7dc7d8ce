// Format version 2: atlas pages and the seam map round-trip through the file, and the reader
// rejects broken seam data with a message.

#include <gtest/gtest.h>

#include "runtime/asset.h"
#include "runtime_fixtures.h"

namespace machtex {
namespace {

AssetData with_seams() {
  test::PlaneAssetSpec spec;
  spec.width = 8;
  spec.height = 8;
  AssetData d = test::make_plane_asset(spec);
  // Two charts: the left and right halves; a ghost column on each side of the middle.
  d.texel_charts.resize(d.texels.size());
  for (size_t k = 0; k < d.texels.size(); ++k) d.texel_charts[k] = (d.texels[k].texel % 8) < 4 ? 0u : 1u;
  for (uint32_t chart = 0; chart < 2; ++chart)
    for (uint32_t y = 0; y < 8; ++y) {
      SeamGhost g{};
      g.x = chart == 0 ? 4 : 3;
      g.y = int32_t(y);
      g.chart = chart;
      g.target_chart = 1 - chart;
      g.target[0] = chart == 0 ? 4.5f : 3.5f;
      g.target[1] = float(y) + 0.5f;
      g.rotation[0] = 1.f;
      d.seam_ghosts.push_back(g);
    }
  std::sort(d.seam_ghosts.begin(), d.seam_ghosts.end(), seam_ghost_less);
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
  ASSERT_EQ(v.seam_ghosts.size, d.seam_ghosts.size());
  for (size_t i = 0; i < d.seam_ghosts.size(); ++i) {
    EXPECT_EQ(v.seam_ghosts[i].x, d.seam_ghosts[i].x);
    EXPECT_EQ(v.seam_ghosts[i].y, d.seam_ghosts[i].y);
    EXPECT_EQ(v.seam_ghosts[i].target[0], d.seam_ghosts[i].target[0]);
  }
}

TEST(AssetSeams, AnAssetWithoutASeamMapHasOnePageAndNoCharts) {
  test::PlaneAssetSpec spec;
  auto a = Asset::parse(*serialize_asset(test::make_plane_asset(spec)));
  ASSERT_TRUE(a) << a.message();
  EXPECT_EQ(a->view().pages, 1u);
  EXPECT_TRUE(a->view().texel_charts.empty());
  EXPECT_TRUE(a->view().seam_ghosts.empty());
}

TEST(AssetSeams, BrokenSeamDataIsRejected) {
  struct Case {
    const char* name;
    std::function<void(AssetData&)> edit;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"charts size", [](AssetData& d) { d.texel_charts.pop_back(); }, "one entry per texel"},
      {"ghost chart", [](AssetData& d) { d.seam_ghosts.back().target_chart = 7; }, "names a chart"},
      {"ghost order", [](AssetData& d) { std::swap(d.seam_ghosts[0], d.seam_ghosts[1]); }, "ascending"},
      {"ghost outside", [](AssetData& d) { d.seam_ghosts[0].x = 20; }, "farther outside the atlas"},
      {"target", [](AssetData& d) { d.seam_ghosts[0].target[0] = -3.f; }, "outside the atlas"},
      {"rotation", [](AssetData& d) { d.seam_ghosts[0].rotation[0] = 0.5f; }, "unit vector"},
      {"pages", [](AssetData& d) { d.pages = 3; }, "does not divide"},
      {"ghosts alone", [](AssetData& d) { d.texel_charts.clear(); }, "without texel charts"},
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

}  // namespace
}  // namespace machtex
