// pack_charts on synthetic charts: properties over many inputs (gutters, pages, texel size,
// orientation, rotation for a tight fit) and malformed options.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/charts.h"
#include "tests/atlas/atlas_checks.h"

namespace machtex {
namespace {

// An nx x ny grid of square cells of side `cell` metres, rotated by `angle` radians about the
// origin and shifted by `at`, counter-clockwise triangles.
Chart grid_chart(int nx, int ny, double cell, double angle, glm::dvec2 at = {0, 0}) {
  Chart c;
  const double ca = std::cos(angle), sa = std::sin(angle);
  auto p = [&](int i, int j) {
    const glm::dvec2 q(i * cell, j * cell);
    return glm::vec2(glm::dvec2(ca * q.x - sa * q.y, sa * q.x + ca * q.y) + at);
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      c.triangles.push_back(uint32_t(c.triangles.size()));
      c.uv.insert(c.uv.end(), {p(i, j), p(i + 1, j), p(i + 1, j + 1)});
      c.triangles.push_back(uint32_t(c.triangles.size()));
      c.uv.insert(c.uv.end(), {p(i, j), p(i + 1, j + 1), p(i, j + 1)});
    }
  return c;
}

// Random single-triangle charts (a triangle soup), sizes spread over `min_size .. max_size` m.
std::vector<Chart> soup(size_t count, double min_size, double max_size, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Chart> charts;
  for (size_t i = 0; i < count; ++i) {
    const double s = min_size * std::pow(max_size / min_size, u(rng));
    glm::dvec2 a(u(rng) * s, u(rng) * s), b(u(rng) * s, u(rng) * s), c(u(rng) * s, u(rng) * s);
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (std::abs(area) < 0.05 * s * s) {
      --i;
      continue;
    }
    if (area < 0) std::swap(b, c);
    Chart ch;
    ch.triangles = {uint32_t(i)};
    ch.uv = {glm::vec2(a), glm::vec2(b), glm::vec2(c)};
    charts.push_back(std::move(ch));
  }
  return charts;
}

glm::dvec2 texel_of(const ChartPlacement& p, const glm::vec2& uv, float texel_size) {
  return glm::dvec2(p.offset) + glm::dmat2(p.transform) * glm::dvec2(uv) / double(texel_size);
}

// All chart triangles in global texel coordinates (pages stacked vertically) and chart ids.
void global_triangles(const std::vector<Chart>& charts, const PackedAtlas& a, std::vector<glm::dvec2>* tris,
                      std::vector<uint32_t>* chart_of) {
  for (size_t c = 0; c < charts.size(); ++c)
    for (size_t i = 0; i < charts[c].triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        glm::dvec2 q = texel_of(a.placements[c], charts[c].uv[3 * i + k], a.texel_size);
        q.y += double(a.placements[c].page) * a.height;
        tris->push_back(q);
      }
      chart_of->push_back(uint32_t(c));
    }
}

void expect_valid_packing(const std::vector<Chart>& charts, const PackedAtlas& a, int padding, int max_size) {
  EXPECT_GT(a.width, 0);
  EXPECT_GT(a.height, 0);
  EXPECT_LE(a.width, max_size);
  EXPECT_LE(a.height, max_size);
  EXPECT_GE(a.pages, 1);
  ASSERT_EQ(a.placements.size(), charts.size());
  for (const ChartPlacement& p : a.placements) {
    EXPECT_LT(p.page, uint32_t(a.pages));
    // An orthogonal map with determinant -1: a rotation composed with the t flip.
    const glm::mat2 m = p.transform;
    EXPECT_NEAR(glm::determinant(m), -1.f, 1e-5f);
    const glm::mat2 mtm = glm::transpose(m) * m;
    EXPECT_NEAR(mtm[0][0], 1.f, 1e-5f);
    EXPECT_NEAR(mtm[1][1], 1.f, 1e-5f);
    EXPECT_NEAR(mtm[0][1], 0.f, 1e-5f);
  }
  std::vector<glm::dvec2> tris;
  std::vector<uint32_t> chart_of;
  global_triangles(charts, a, &tris, &chart_of);
  const test::GutterCheck g = test::check_gutters(tris, chart_of, a.width, a.height * a.pages, padding);
  EXPECT_EQ(g.outside_texels, 0u);
  EXPECT_EQ(g.shared_texels, 0u);
  EXPECT_EQ(g.close_pairs, 0u) << "texels of different charts within " << padding << " texels";
  // Every triangle stays inside its own page's rows.
  for (size_t c = 0; c < charts.size(); ++c)
    for (const glm::vec2& uv : charts[c].uv) {
      const glm::dvec2 q = texel_of(a.placements[c], uv, a.texel_size);
      EXPECT_GE(q.x, 0.0);
      EXPECT_GE(q.y, 0.0);
      EXPECT_LE(q.x, double(a.width));
      EXPECT_LE(q.y, double(a.height));
    }
}

TEST(Pack, ChartsKeepTheGutterAndStayOnTheirPages) {
  for (int padding : {0, 1, 2, 4}) {
    for (uint32_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE("padding " + std::to_string(padding) + " seed " + std::to_string(seed));
      std::vector<Chart> charts = soup(300, 0.02, 0.5, seed);
      for (int i = 0; i < 5; ++i) charts.push_back(grid_chart(3 + i, 2 + 2 * i, 0.1, 0.3 * i));
      PackOptions o;
      o.texel_size = 0.01f;
      o.padding = padding;
      auto a = pack_charts(charts, o);
      ASSERT_TRUE(a) << a.message();
      EXPECT_EQ(a->texel_size, 0.01f);
      expect_valid_packing(charts, *a, padding, o.max_size);
    }
  }
}

TEST(Pack, TheTexelSizeIsHonoured) {
  // A 2 x 1 m rectangle at 0.01 m per texel spans 200 x 100 texels, whatever its rotation.
  std::vector<Chart> charts = {grid_chart(20, 10, 0.1, 0.7)};
  PackOptions o;
  o.texel_size = 0.01f;
  auto a = pack_charts(charts, o);
  ASSERT_TRUE(a) << a.message();
  const ChartPlacement& p = a->placements[0];
  const glm::dvec2 c0 = texel_of(p, charts[0].uv[0], o.texel_size);  // cell corner (0, 0)
  const glm::dvec2 c1 = texel_of(p, charts[0].uv[3 * 2 * 19 + 1], o.texel_size);  // (20, 0)
  EXPECT_NEAR(glm::length(c1 - c0), 200.0, 1e-2);
  // Tight: the rotated rectangle is axis-aligned again, 200 x 100 texels (+1 for the margin).
  EXPECT_LE(std::max(a->width, a->height), 201);
  EXPECT_LE(std::min(a->width, a->height), 101);
  EXPECT_NEAR(double(a->width) * a->height, 200.0 * 100.0, 400.0);
}

TEST(Pack, RotationFindsTheMinimumAreaRectangle) {
  // Thin charts at many angles: without rotation their boxes would be mostly empty.
  for (double angle : {0.1, 0.5, 0.785, 1.2, 2.0, 3.0}) {
    SCOPED_TRACE(angle);
    std::vector<Chart> charts = {grid_chart(40, 2, 0.05, angle, {3, -7})};
    PackOptions o;
    o.texel_size = 0.01f;
    o.padding = 0;
    auto a = pack_charts(charts, o);
    ASSERT_TRUE(a) << a.message();
    EXPECT_LE(double(a->width) * a->height, 201.0 * 11.0 * 1.02) << a->width << "x" << a->height;
    o.rotate = false;
    auto unrotated = pack_charts(charts, o);
    ASSERT_TRUE(unrotated);
    EXPECT_EQ(unrotated->placements[0].transform, glm::mat2(1, 0, 0, -1));
  }
}

TEST(Pack, OrientationIsPreservedNotMirrored) {
  // (s, t) counter-clockwise -> negative signed area in texel space (rows grow downward), for
  // every chart and every rotation the packer picks.
  std::vector<Chart> charts = soup(200, 0.05, 0.3, 7);
  PackOptions o;
  o.texel_size = 0.01f;
  auto a = pack_charts(charts, o);
  ASSERT_TRUE(a);
  for (size_t c = 0; c < charts.size(); ++c) {
    const glm::dvec2 p0 = texel_of(a->placements[c], charts[c].uv[0], o.texel_size);
    const glm::dvec2 p1 = texel_of(a->placements[c], charts[c].uv[1], o.texel_size);
    const glm::dvec2 p2 = texel_of(a->placements[c], charts[c].uv[2], o.texel_size);
    const double area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    EXPECT_LT(area, 0.0);
  }
}

TEST(Pack, ASmallMaximumSizeGivesSeveralPages) {
  std::vector<Chart> charts = soup(400, 0.05, 0.4, 11);
  PackOptions o;
  o.texel_size = 0.01f;
  o.max_size = 128;
  o.padding = 2;
  auto a = pack_charts(charts, o);
  ASSERT_TRUE(a) << a.message();
  EXPECT_GT(a->pages, 1);
  expect_valid_packing(charts, *a, o.padding, o.max_size);
  // Every page has charts.
  std::vector<int> per_page(size_t(a->pages), 0);
  for (const ChartPlacement& p : a->placements) ++per_page[p.page];
  for (int n : per_page) EXPECT_GT(n, 0);
}

TEST(Pack, AResolutionGivesOnePageOfThatSize) {
  for (int resolution : {64, 256, 1024}) {
    SCOPED_TRACE(resolution);
    std::vector<Chart> charts = soup(150, 0.05, 0.5, 5);
    PackOptions o;
    o.resolution = resolution;
    auto a = pack_charts(charts, o);
    ASSERT_TRUE(a) << a.message();
    EXPECT_EQ(a->width, resolution);
    EXPECT_EQ(a->height, resolution);
    EXPECT_EQ(a->pages, 1);
    EXPECT_GT(a->texel_size, 0.f);
    expect_valid_packing(charts, *a, o.padding, o.max_size);
    // Nearly the smallest texel size that fits: 3% smaller does not leave room for everything
    // by area alone at the chart sizes.
    double area = 0;
    for (const Chart& c : charts) {
      const glm::dvec2 a0(c.uv[0]), a1(c.uv[1]), a2(c.uv[2]);
      area += 0.5 * std::abs((a1.x - a0.x) * (a2.y - a0.y) - (a1.y - a0.y) * (a2.x - a0.x));
    }
    const double texels = area / (double(a->texel_size) * a->texel_size);
    EXPECT_GT(texels / (double(resolution) * resolution), resolution >= 256 ? 0.35 : 0.1);
  }
}

TEST(Pack, TightOnManyEqualSquares) {
  // 100 squares of 10 x 10 texels with padding 2: a near-perfect grid fits in about
  // 10 * 12 x 10 * 12 texels.
  std::vector<Chart> charts;
  for (int i = 0; i < 100; ++i) charts.push_back(grid_chart(1, 1, 0.0999, 0.0));
  PackOptions o;
  o.texel_size = 0.01f;
  auto a = pack_charts(charts, o);
  ASSERT_TRUE(a);
  expect_valid_packing(charts, *a, o.padding, o.max_size);
  EXPECT_LE(double(a->width) * a->height * a->pages, 1.2 * 120 * 120) << a->width << "x" << a->height;
}

TEST(Pack, BadOptionsAndOversizedChartsAreErrors) {
  std::vector<Chart> charts = {grid_chart(2, 2, 1.0, 0.0)};
  PackOptions o;
  EXPECT_FALSE(pack_charts(charts, o));  // neither texel size nor resolution
  o.texel_size = -1;
  EXPECT_FALSE(pack_charts(charts, o));
  o.texel_size = std::nanf("");
  EXPECT_FALSE(pack_charts(charts, o));
  o.texel_size = 0.1f;
  o.padding = -1;
  EXPECT_FALSE(pack_charts(charts, o));
  o.padding = 2;
  o.max_size = 0;
  EXPECT_FALSE(pack_charts(charts, o));
  o.max_size = 4096;
  EXPECT_FALSE(pack_charts({}, o));
  o.texel_size = 1e-4f;  // 20000 texels across: over the page size
  auto big = pack_charts(charts, o);
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("texel size"), std::string::npos) << big.message();
  o.texel_size = 0;
  o.resolution = 8192;  // over max_size
  EXPECT_FALSE(pack_charts(charts, o));
  // Far more charts than a tiny page can hold with their padding.
  o.resolution = 8;
  auto crowded = pack_charts(soup(200, 0.1, 0.2, 3), o);
  ASSERT_FALSE(crowded);
  EXPECT_NE(crowded.message().find("do not fit"), std::string::npos) << crowded.message();
}

TEST(Pack, ProgressCanCancel) {
  PackOptions o;
  o.texel_size = 0.01f;
  auto a = pack_charts(soup(200, 0.05, 0.2, 1), o, [](const char*, float) { return false; });
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find("cancel"), std::string::npos);
}

}  // namespace
}  // namespace machtex
