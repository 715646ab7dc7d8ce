// The whole bake over a proxy with a generated, many-chart atlas: the asset carries the atlas's
// pages, its gutter and its seam map, the runtime fills the gutters after blending (so bilinear
// sampling at a chart border reads only that chart), and an atlas split over several pages
// renders the same picture as one page.

#include <gtest/gtest.h>

#include <cmath>

#include "bake/pipeline.h"
#include "common/mesh_generators.h"
#include "runtime/blend.h"
#include "runtime/rasterizer.h"

namespace machtex {
namespace {

// A unit box at the origin, photographed from eight directions around and above it; the
// photographs are smooth colour ramps, so every texel gets a distinct, predictable colour.
struct BoxScene {
  Mesh proxy = test::box(1.f);
  std::vector<Camera> cameras;
  std::vector<Image> photos;
  BoxScene() {
    const glm::dvec3 centre(0.5);
    for (int i = 0; i < 8; ++i) {
      const double a = 2.0 * M_PI * i / 8.0;
      const double h = i % 2 ? 2.2 : -1.2;
      const glm::dvec3 eye = centre + glm::dvec3(3.0 * std::cos(a), h, 3.0 * std::sin(a));
      cameras.push_back(look_at_camera("cam_" + std::to_string(i), 96, 72, 40.0, eye, centre, {0, 1, 0}));
      Image photo(96, 72, 3, 0.f);
      for (int y = 0; y < 72; ++y)
        for (int x = 0; x < 96; ++x)
          photo.set_rgb(x, y, glm::vec3(0.1f + 0.8f * x / 95.f, 0.1f + 0.8f * y / 71.f, 0.5f));
      photos.push_back(std::move(photo));
    }
  }
};

Result<AssetData> bake_box(const BoxScene& s, int max_size, Atlas* atlas) {
  PipelineOptions o;
  o.texel_size = 0.025f;
  o.atlas.max_size = max_size;
  PipelineReport report;
  return bake_proxy_in_memory(s.proxy, s.cameras, s.photos, o, {}, &report, atlas);
}

TEST(Pipeline, TheAssetCarriesTheAtlasPagesGutterAndSeamMap) {
  BoxScene s;
  Atlas atlas;
  auto asset = bake_box(s, 4096, &atlas);
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_TRUE(atlas.generated_uvs);
  EXPECT_GE(atlas.chart_count, 2u);
  EXPECT_EQ(asset->pages, uint32_t(atlas.pages));
  ASSERT_FALSE(asset->gutter.empty());
  ASSERT_EQ(asset->gutter.size(), atlas.gutter.size());
  for (size_t i = 0; i < atlas.gutter.size(); ++i) {
    EXPECT_EQ(asset->gutter[i].texel, atlas.gutter[i].texel);
    EXPECT_EQ(asset->texels[asset->gutter[i].source].texel, atlas.gutter[i].source);
  }
  EXPECT_EQ(asset->texel_charts.size(), asset->texels.size());
  EXPECT_FALSE(asset->seam_crossings.empty());
  auto bytes = serialize_asset(*asset);
  ASSERT_TRUE(bytes) << bytes.message();
  auto parsed = Asset::parse(std::move(*bytes));
  ASSERT_TRUE(parsed) << parsed.message();
  EXPECT_EQ(parsed->view().gutter.size, asset->gutter.size());
}

// Points all over every triangle of the asset, up to its edges: how many of them have a plain
// bilinear footprint (four texels) in `tex` that reads another chart or a texel without colour.
size_t bleeding_footprints(const AssetView& v, const ViewTexture& tex, size_t* points) {
  const uint32_t none = 0xffffffffu;
  std::vector<uint32_t> chart(size_t(v.atlas_width) * v.atlas_height, none);
  for (size_t k = 0; k < v.texels.size; ++k) chart[v.texels[k].texel] = v.texel_charts[k];
  for (const GutterRecord& g : v.gutter) chart[g.texel] = v.texel_charts[g.source];
  const int w = int(v.atlas_width), h = int(v.atlas_height);
  size_t bleeding = 0;
  *points = 0;
  for (size_t t = 0; t + 2 < v.indices.size; t += 3) {
    const glm::vec2 a = v.uvs[v.indices[t]], b = v.uvs[v.indices[t + 1]], c = v.uvs[v.indices[t + 2]];
    const int n = 64;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const glm::vec2 uv = a + (float(i) / n) * (b - a) + (float(j) / n) * (c - a);
        const int x0 = int(std::floor(uv.x * w - 0.5f)), y0 = int(std::floor(uv.y * h - 0.5f));
        uint32_t first = none;
        bool bad = false;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int x = std::clamp(x0 + dx, 0, w - 1), y = std::clamp(y0 + dy, 0, h - 1);
            const size_t i = size_t(y) * w + x;
            const uint32_t ch = ViewTexture::has_colour(tex.state[i]) ? chart[i] : none;
            if (ch == none) bad = true;
            if (first == none) first = ch;
            if (ch != first) bad = true;
          }
        ++*points;
        bleeding += bad;
      }
  }
  return bleeding;
}

TEST(Pipeline, BilinearSamplingOfTheBlendedTextureNeverLeavesItsChart) {
  BoxScene s;
  Atlas atlas;
  auto data = bake_box(s, 4096, &atlas);
  ASSERT_TRUE(data) << data.message();
  AssetData no_gutter = *data;
  no_gutter.gutter.clear();
  const Asset asset = Asset::from_data(std::move(*data));
  const AssetView& v = asset.view();
  ViewTexture tex;
  blend_view(v, glm::vec3(3, 2, 3), BlendOptions{}, &tex);

  // Gutter texels repeat their sources.
  for (const GutterRecord& g : v.gutter) {
    const size_t from = v.texels[g.source].texel;
    ASSERT_TRUE(tex.state[g.texel] == ViewTexture::kGutterSeen || tex.state[g.texel] == ViewTexture::kGutterUnseen);
    EXPECT_EQ(ViewTexture::shows_seen(tex.state[g.texel]), ViewTexture::shows_seen(tex.state[from]));
    for (int c = 0; c < 3; ++c) EXPECT_EQ(tex.rgb[3 * g.texel + c], tex.rgb[3 * from + c]);
    EXPECT_EQ(tex.t_m_camera[g.texel], tex.t_m_camera[from]);
  }
  size_t points = 0;
  EXPECT_EQ(bleeding_footprints(v, tex, &points), 0u) << "of " << points << " points";
  EXPECT_GT(points, 20000u);

  // Without the gutter, footprints at chart borders read empty texels.
  const Asset bare = Asset::from_data(std::move(no_gutter));
  ViewTexture bare_tex;
  blend_view(bare.view(), glm::vec3(3, 2, 3), BlendOptions{}, &bare_tex);
  EXPECT_GT(bleeding_footprints(bare.view(), bare_tex, &points), points / 50);
}

TEST(Pipeline, AnAtlasOnSeveralPagesRendersLikeOnePage) {
  BoxScene s;
  Atlas one_atlas, many_atlas;
  auto one = bake_box(s, 4096, &one_atlas);
  auto many = bake_box(s, 64, &many_atlas);
  ASSERT_TRUE(one) << one.message();
  ASSERT_TRUE(many) << many.message();
  EXPECT_EQ(one->pages, 1u);
  EXPECT_GE(many->pages, 2u);
  EXPECT_EQ(many->pages, uint32_t(many_atlas.pages));
  EXPECT_EQ(many->atlas_height, uint32_t(many_atlas.page_height * many_atlas.pages));
  EXPECT_LE(many->atlas_width, 64u);
  EXPECT_LE(many->atlas_height / many->pages, 64u);

  const Asset a = Asset::from_data(std::move(*one)), b = Asset::from_data(std::move(*many));
  const Camera view = look_at_camera("view", 160, 120, 40.0, {2.6, 1.9, -1.7}, glm::dvec3(0.5), {0, 1, 0});
  const glm::vec3 eye(view.center());
  ViewTexture ta, tb;
  blend_view(a.view(), eye, BlendOptions{}, &ta);
  blend_view(b.view(), eye, BlendOptions{}, &tb);
  Frame fa, fb;
  render_view(mesh_view(a.view()), ta, view, RenderOptions{}, &fa);
  render_view(mesh_view(b.view()), tb, view, RenderOptions{}, &fb);
  size_t both = 0, covered_a = 0, covered_b = 0;
  double diff = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const size_t i = size_t(y) * 160 + x;
      covered_a += fa.coverage[i];
      covered_b += fb.coverage[i];
      if (!fa.coverage[i] || !fb.coverage[i]) continue;
      ++both;
      diff += glm::length(fa.color.rgb(x, y) - fb.color.rgb(x, y));
    }
  ASSERT_GT(covered_a, 2000u);
  EXPECT_NEAR(double(covered_b), double(covered_a), 0.02 * covered_a);
  // Both are the same smooth photographs sampled on differently placed texel grids.
  EXPECT_LT(diff / double(both), 0.02);
}

}  // namespace
}  // namespace machtex
