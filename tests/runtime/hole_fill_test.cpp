// Hole filling (runtime/hole_fill.h): linear functions are reproduced inside enclosed holes,
// filled values stay within the range of the seen ones, a whole unseen chart is filled from across
// the seam map, nothing connected to a seen texel stays unseen, gutters follow, nothing is filled
// from nothing, and the fill does not depend on the thread count.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "runtime/blend.h"
#include "runtime/hole_fill.h"
#include "runtime/parallel.h"
#include "runtime/rasterizer.h"
#include "runtime/sample_codec.h"
#include "runtime_fixtures.h"

namespace machtex {
namespace {

using ColourFn = std::function<glm::vec3(const glm::vec3& position)>;

// A smooth colour: linear in the surface position, inside (0, 1) on the fixtures' surfaces.
glm::vec3 linear_colour(const glm::vec3& p) {
  return {0.45f + 0.2f * p.x - 0.1f * p.z, 0.5f - 0.15f * p.x + 0.2f * p.z, 0.3f + 0.05f * p.x + 0.1f * p.z};
}
// Its gradient's largest magnitude over the channels, per metre.
const float kLinearGradient = std::sqrt(0.15f * 0.15f + 0.2f * 0.2f);

// Every texel seen (where `seen`) by two cameras with the same sample, t_n = colour(position): any
// blend returns that colour (to the encoding's precision).
test::PlaneAssetSpec plane_spec(int size, std::function<bool(int, int)> seen, ColourFn colour,
                                SampleEncoding encoding = SampleEncoding::half) {
  test::PlaneAssetSpec spec;
  spec.width = spec.height = size;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(2);
  spec.sees = [seen](int i, int j, int) { return seen(i, j); };
  spec.sample = [size, colour](int i, int j, int) {
    test::SampleValue v;
    v.t_n = colour(test::plane_point(i, j, size, size));
    return v;
  };
  return spec;
}

ViewTexture blended(const AssetView& a) {
  ViewTexture tex;
  blend_view(a, glm::vec3(0, -3, 0.2f), BlendOptions{}, &tex);
  return tex;
}

glm::vec3 rgb_at(const ViewTexture& t, size_t texel) { return test::texture_rgb(t, uint32_t(texel)); }

float max_abs(const glm::vec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

// Distance in texels from (i, j) to the nearest texel with seen(i', j') (brute force).
float distance_to_seen(int i, int j, int size, const std::function<bool(int, int)>& seen) {
  float best = 1e30f;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (seen(x, y)) best = std::min(best, std::hypot(float(x - i), float(y - j)));
  return best;
}

TEST(HoleFill, HoleModesParseTheirOwnNamesOnly) {
  for (HoleMode m : {HoleMode::fill, HoleMode::flag}) {
    HoleMode parsed = m == HoleMode::fill ? HoleMode::flag : HoleMode::fill;
    EXPECT_TRUE(parse_hole_mode(to_string(m), &parsed));
    EXPECT_EQ(parsed, m);
  }
  HoleMode untouched = HoleMode::flag;
  for (const char* bad : {"", "Fill", "fill ", "none", "diffuse"}) {
    EXPECT_FALSE(parse_hole_mode(bad, &untouched)) << bad;
    EXPECT_EQ(untouched, HoleMode::flag);
  }
}

TEST(HoleFill, CountsTheAssetsUnseenTexels) {
  const auto seen = [](int i, int j) { return (i + 2 * j) % 5 != 0; };
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(16, seen, linear_colour)));
  size_t flagged = 0;
  for (const TexelRecord& t : a.view().texels) flagged += (t.flags & kTexelUnseen) != 0;
  EXPECT_GT(flagged, 0u);
  EXPECT_EQ(unseen_texel_count(a.view()), flagged);
  const HoleFill fill(a.view());
  EXPECT_EQ(fill.hole_count(), flagged);
  EXPECT_EQ(fill.fillable_count(), flagged);
}

TEST(HoleFill, ReproducesALinearFunctionInsideEnclosedHoles) {
  // Discs and a bar of holes away from the plane's open border: the weights are maximum-entropy
  // coordinates, exact for linear functions wherever the seen texels surround the hole.
  const int n = 64;
  const auto seen = [](int i, int j) {
    const bool disc_a = std::hypot(i - 20.f, j - 22.f) < 9.f;
    const bool disc_b = std::hypot(i - 44.f, j - 40.f) < 5.5f;
    const bool bar = i >= 10 && i < 54 && j >= 52 && j < 56;
    const bool dots = (i % 7 == 3) && (j % 5 == 1) && i > 2 && j > 2 && i < 61 && j < 61;
    return !(disc_a || disc_b || bar || dots);
  };
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(n, seen, linear_colour)));
  const AssetView& v = a.view();
  ViewTexture tex = blended(v);
  const HoleFill fill(v);
  ASSERT_GT(fill.hole_count(), 300u);
  fill.apply(&tex);
  // The seen texels carry the function to half precision; the fill may add float rounding.
  float seen_error = 0, fill_error = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const size_t t = size_t(j) * n + i;
      const float e = max_abs(rgb_at(tex, t) - linear_colour(test::plane_point(i, j, n, n)));
      if (seen(i, j)) {
        seen_error = std::max(seen_error, e);
      } else {
        ASSERT_EQ(tex.state[t], ViewTexture::kFilled) << i << "," << j;
        ASSERT_EQ(tex.t_m_camera[t], kNoCamera);
        fill_error = std::max(fill_error, e);
      }
    }
  EXPECT_LT(seen_error, 1e-3f);
  EXPECT_LE(fill_error, seen_error + 1e-4f) << "seen texels within " << seen_error;
}

TEST(HoleFill, ApproximatesALinearFunctionWithinItsVariationOverTheDistanceToTheSeenTexels) {
  // Holes against the plane's open border (no seen texels beyond it): the weights fall back to
  // Gaussian ones there. Each filled value is still a convex combination of seen values whose
  // weighted centroid stays near the texel, so the error is bounded by the function's variation
  // over a few times the distance to the nearest seen texel.
  const int n = 48;
  const auto seen = [](int i, int j) {
    const bool corner = i + j < 14;
    const bool edge = i >= 30 && j >= 40;
    const bool notch = i >= 44 && j >= 10 && j < 18;
    return !(corner || edge || notch);
  };
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(n, seen, linear_colour)));
  ViewTexture tex = blended(a.view());
  HoleFill(a.view()).apply(&tex);
  const float spacing = 2.f / float(n);  // metres per texel
  float worst = 0;  // error / (gradient * (distance + 1 texel))
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (seen(i, j)) continue;
      const size_t t = size_t(j) * n + i;
      ASSERT_EQ(tex.state[t], ViewTexture::kFilled);
      const float distance = distance_to_seen(i, j, n, seen) * spacing;
      const float e = max_abs(rgb_at(tex, t) - linear_colour(test::plane_point(i, j, n, n)));
      worst = std::max(worst, e / (kLinearGradient * (distance + spacing)));
    }
  EXPECT_LE(worst, 3.f);
  EXPECT_GT(worst, 0.01f) << "the open border makes it inexact: the test would not notice a change";
}

// Seen values of random colours, random holes (blobs and single texels): every filled channel
// lies within the range of the seen values of that channel.
TEST(HoleFill, FilledValuesLieWithinTheRangeOfTheSeenValues) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const int n = 40;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> centre(0.f, float(n)), radius(1.f, 7.f);
    struct Disc { float x, y, r; };
    std::vector<Disc> discs;
    for (int d = 0; d < 6; ++d) discs.push_back({centre(rng), centre(rng), radius(rng)});
    const auto seen = [discs, seed](int i, int j) {
      for (const Disc& d : discs)
        if (std::hypot(i - d.x, j - d.y) < d.r) return false;
      return (uint32_t(i * 131 + j * 71) * 2654435761u + seed) % 11u != 0;
    };
    test::PlaneAssetSpec spec = plane_spec(n, seen, linear_colour, SampleEncoding::srgb8);
    spec.sample = test::random_samples(seed);
    const Asset a = Asset::from_data(test::make_plane_asset(spec));
    ViewTexture tex = blended(a.view());
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (size_t t = 0; t < tex.state.size(); ++t)
      if (tex.state[t] == ViewTexture::kSeen) {
        lo = glm::min(lo, rgb_at(tex, t));
        hi = glm::max(hi, rgb_at(tex, t));
      }
    const HoleFill fill(a.view());
    ASSERT_GT(fill.fillable_count(), 50u);
    fill.apply(&tex);
    size_t filled = 0;
    for (size_t t = 0; t < tex.state.size(); ++t) {
      ASSERT_NE(tex.state[t], ViewTexture::kUnseen);
      if (tex.state[t] != ViewTexture::kFilled) continue;
      ++filled;
      const glm::vec3 c = rgb_at(tex, t);
      for (int ch = 0; ch < 3; ++ch) {
        EXPECT_GE(c[ch], lo[ch] - 1e-5f) << t;
        EXPECT_LE(c[ch], hi[ch] + 1e-5f) << t;
      }
    }
    EXPECT_EQ(filled, fill.fillable_count());
  }
}

// Charts side by side along one flat surface strip: chart c covers surface columns
// [c * w, (c + 1) * w) (world x = column * spacing, z = -row * spacing) but sits in the atlas at
// x = c * (w + gap), with `gap` empty columns between charts. With the seam map, the crossings in a
// gap continue the surface into the neighbouring chart (an isometric, unrotated seam).
struct StripSpec {
  int charts = 2;
  int w = 8;
  int h = 8;
  int gap = 2;
  bool seam_map = true;
  std::function<bool(int column, int row)> seen;  // by surface column
  ColourFn colour = linear_colour;
};
constexpr float kStripSpacing = 0.1f;

glm::vec3 strip_point(int column, int row) { return {float(column) * kStripSpacing, 0.f, -float(row) * kStripSpacing}; }
int strip_atlas_x(const StripSpec& s, int column) { return column / s.w * (s.w + s.gap) + column % s.w; }

AssetData make_strip_asset(const StripSpec& s) {
  AssetData d;
  d.atlas_width = uint32_t(s.charts * (s.w + s.gap) - s.gap);
  d.atlas_height = uint32_t(s.h);
  d.texel_size = kStripSpacing;
  d.encoding = SampleEncoding::half;
  d.cameras = test::arc_cameras(2);
  test::append_plane_mesh(&d);
  d.sample_offsets.push_back(0);
  int16_t normal[2];
  encode_normal_oct(glm::vec3(0, -1, 0), normal);
  for (int y = 0; y < s.h; ++y)
    for (int column = 0; column < s.charts * s.w; ++column) {
      // Columns in atlas order: within a row, chart by chart.
      TexelRecord r{};
      r.texel = uint32_t(y) * d.atlas_width + uint32_t(strip_atlas_x(s, column));
      const glm::vec3 p = strip_point(column, y);
      r.position[0] = p.x;
      r.position[1] = p.y;
      r.position[2] = p.z;
      r.normal[0] = normal[0];
      r.normal[1] = normal[1];
      const bool seen = !s.seen || s.seen(column, y);
      r.flags = seen ? 0 : kTexelUnseen;
      if (seen)
        for (uint16_t c = 0; c < 2; ++c) {
          SampleHalf sample{};
          sample.camera = c;
          sample.weight = 65535;
          const glm::vec3 colour = s.colour(p);
          const float t_n[3] = {colour.x, colour.y, colour.z}, t_m[3] = {0, 0, 0};
          encode_half(t_n, t_m, sample.t_n, sample.t_m);
          d.samples_half.push_back(sample);
        }
      d.texels.push_back(r);
      d.sample_offsets.push_back(d.samples_half.size());
      if (s.seam_map) d.texel_charts.push_back(uint32_t(column / s.w));
    }
  if (s.seam_map) {
    for (int c = 0; c < s.charts; ++c)
      for (int y = 0; y < s.h; ++y)
        for (int g = 0; g < s.gap; ++g) {
          SeamCrossing crossing{};
          crossing.chart = uint32_t(c);
          crossing.y = y;
          crossing.rotation[0] = 1.f;
          crossing.target[1] = float(y) + 0.5f;
          if (c + 1 < s.charts) {  // beyond the right border: the next chart's column g
            crossing.x = c * (s.w + s.gap) + s.w + g;
            crossing.target_chart = uint32_t(c + 1);
            crossing.target[0] = float(strip_atlas_x(s, (c + 1) * s.w + g)) + 0.5f;
            d.seam_crossings.push_back(crossing);
          }
          if (c > 0) {  // beyond the left border: the previous chart's column w - 1 - g
            crossing.x = c * (s.w + s.gap) - 1 - g;
            crossing.target_chart = uint32_t(c - 1);
            crossing.target[0] = float(strip_atlas_x(s, c * s.w - 1 - g)) + 0.5f;
            d.seam_crossings.push_back(crossing);
          }
        }
    std::sort(d.seam_crossings.begin(), d.seam_crossings.end(), seam_crossing_less);
    d.seam_radius = float(s.gap);
  }
  return d;
}

TEST(HoleFill, StripFixtureIsAValidAsset) {
  const AssetData d = make_strip_asset(StripSpec{});
  EXPECT_TRUE(validate_asset_data(d)) << validate_asset_data(d).message();
}

TEST(HoleFill, AWholeUnseenChartIsFilledFromAcrossTheSeam) {
  // The left chart is seen, the right one not at all (the back of an object). Colours vary with
  // the row only, so the continuation across the seam is the same row's colour.
  StripSpec s;
  s.w = 12;
  s.h = 16;
  s.seen = [&s](int column, int) { return column < s.w; };
  s.colour = [](const glm::vec3& p) { return glm::vec3(0.1f - 0.5f * p.z, 0.8f + 0.4f * p.z, 0.3f); };
  const Asset a = Asset::from_data(make_strip_asset(s));
  ViewTexture tex = blended(a.view());
  const glm::vec3 unseen_colour(1, 0, 1);
  const HoleFill fill(a.view());
  EXPECT_EQ(fill.hole_count(), size_t(s.w * s.h));
  EXPECT_EQ(fill.fillable_count(), fill.hole_count());
  fill.apply(&tex);
  // The seen chart's colours carry on across the seam: the first filled column is close to the
  // last seen one row by row and keeps its ramp; farther on the fill is smooth (it relaxes
  // towards the chart's mean, as a harmonic extension does) and within the seen range.
  const int width = tex.width;
  float previous = -1.f;
  for (int y = 0; y < s.h; ++y) {
    const glm::vec3 across = rgb_at(tex, size_t(y) * width + strip_atlas_x(s, s.w - 1));
    const glm::vec3 first = rgb_at(tex, size_t(y) * width + strip_atlas_x(s, s.w));
    EXPECT_LE(max_abs(first - across), 0.08f) << y;
    EXPECT_GT(first.x, previous) << y;
    previous = first.x;
    for (int column = s.w; column < 2 * s.w; ++column) {
      const size_t t = size_t(y) * width + strip_atlas_x(s, column);
      ASSERT_EQ(tex.state[t], ViewTexture::kFilled) << column << "," << y;
      const glm::vec3 c = rgb_at(tex, t);
      EXPECT_GT(max_abs(c - unseen_colour), 0.3f);
      EXPECT_GE(c.x, 0.1f - 1e-3f);
      EXPECT_LE(c.x, 0.85f + 1e-3f);
      if (column > s.w) {
        const glm::vec3 left = rgb_at(tex, t - 1);
        EXPECT_LE(max_abs(c - left), 0.06f) << column << "," << y;
      }
    }
  }
  // Without the seam map the two charts are islands: the unseen one cannot be filled.
  s.seam_map = false;
  const Asset plain = Asset::from_data(make_strip_asset(s));
  const HoleFill none(plain.view());
  EXPECT_EQ(none.hole_count(), size_t(s.w * s.h));
  EXPECT_EQ(none.fillable_count(), 0u);
  ViewTexture flagged = blended(plain.view());
  const ViewTexture before = flagged;
  none.apply(&flagged);
  EXPECT_EQ(flagged.state, before.state);
  EXPECT_EQ(flagged.rgb, before.rgb);
}

TEST(HoleFill, AHoleAcrossASeamIsFilledAsIfTheSeamWereNotThere) {
  // A disc of holes straddling the border of two charts (and one in the middle of the third):
  // through the seam map the linear function is reproduced as on one chart.
  StripSpec s;
  s.charts = 3;
  s.w = 16;
  s.h = 20;
  s.seen = [](int column, int row) {
    return std::hypot(column - 15.5f, row - 9.5f) >= 5.f && std::hypot(column - 40.f, row - 10.f) >= 3.f;
  };
  const Asset a = Asset::from_data(make_strip_asset(s));
  ViewTexture tex = blended(a.view());
  const HoleFill fill(a.view());
  EXPECT_EQ(fill.fillable_count(), fill.hole_count());
  fill.apply(&tex);
  float seen_error = 0, fill_error = 0;
  for (int y = 0; y < s.h; ++y)
    for (int column = 0; column < s.charts * s.w; ++column) {
      const size_t t = size_t(y) * tex.width + strip_atlas_x(s, column);
      const float e = max_abs(rgb_at(tex, t) - linear_colour(strip_point(column, y)));
      if (s.seen(column, y)) {
        seen_error = std::max(seen_error, e);
      } else {
        ASSERT_EQ(tex.state[t], ViewTexture::kFilled);
        fill_error = std::max(fill_error, e);
      }
    }
  EXPECT_LE(fill_error, seen_error + 1e-4f) << "seen texels within " << seen_error;
}

TEST(HoleFill, NoHoleConnectedToASeenTexelStaysUnseen) {
  // Large and small holes, a hole that covers most of the plane, and holes touching the border.
  const std::vector<std::function<bool(int, int)>> patterns = {
      [](int i, int j) { return i > 28 || j > 28; },
      [](int i, int j) { return (i * 7 + j * 3) % 4 != 0; },
      [](int i, int j) { return i == 5 && j == 5; },
      [](int i, int j) { return i < 2 || std::hypot(i - 16.f, j - 16.f) < 3.f; },
  };
  for (size_t p = 0; p < patterns.size(); ++p) {
    SCOPED_TRACE(p);
    const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(32, patterns[p], linear_colour)));
    ViewTexture tex = blended(a.view());
    const HoleFill fill(a.view());
    EXPECT_EQ(fill.fillable_count(), fill.hole_count());
    fill.apply(&tex);
    EXPECT_EQ(std::count(tex.state.begin(), tex.state.end(), uint8_t(ViewTexture::kUnseen)), 0);
    EXPECT_EQ(size_t(std::count(tex.state.begin(), tex.state.end(), uint8_t(ViewTexture::kFilled))), fill.hole_count());
    for (size_t t = 0; t < tex.state.size(); ++t) {
      if (tex.state[t] == ViewTexture::kFilled) {
        ASSERT_TRUE(std::isfinite(tex.rgb[3 * t]));
      }
    }
  }
}

TEST(HoleFill, GuttersOfFilledTexelsAreFilledWithTheirColour) {
  // An 8x8 plane whose first six columns are valid; columns 6 and 7 are a gutter repeating
  // column 5, which is unseen in rows 0..3.
  test::PlaneAssetSpec spec = plane_spec(8, [](int i, int j) { return !(i == 5 && j < 4); }, linear_colour);
  spec.on_proxy = [](int i, int) { return i < 6; };
  AssetData d = test::make_plane_asset(spec);
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 6; x < 8; ++x) d.gutter.push_back({y * 8 + x, y * 6 + 5});
  ASSERT_TRUE(validate_asset_data(d)) << validate_asset_data(d).message();
  const Asset a = Asset::from_data(std::move(d));
  const AssetView& v = a.view();
  ViewTexture tex = blended(v);
  HoleFill(v).apply(&tex);
  for (const GutterRecord& g : v.gutter) {
    const size_t from = v.texels[g.source].texel;
    const bool hole = g.texel / 8 < 4;
    EXPECT_EQ(tex.state[from], hole ? ViewTexture::kFilled : ViewTexture::kSeen);
    EXPECT_EQ(tex.state[g.texel], hole ? ViewTexture::kGutterFilled : ViewTexture::kGutterSeen);
    EXPECT_EQ(rgb_at(tex, g.texel), rgb_at(tex, from));
    EXPECT_EQ(tex.t_m_camera[g.texel], tex.t_m_camera[from]);
  }
}

TEST(HoleFill, NothingIsFilledWhenNothingIsSeen) {
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(16, [](int, int) { return false; }, linear_colour)));
  const HoleFill fill(a.view());
  EXPECT_EQ(fill.hole_count(), 256u);
  EXPECT_EQ(fill.fillable_count(), 0u);
  ViewTexture tex = blended(a.view());
  const ViewTexture before = tex;
  fill.apply(&tex);
  EXPECT_EQ(tex.state, before.state);
  EXPECT_EQ(tex.rgb, before.rgb);
  EXPECT_EQ(std::count(tex.state.begin(), tex.state.end(), uint8_t(ViewTexture::kUnseen)), 256);
}

TEST(HoleFill, AnAssetWithoutHolesHasAnEmptyPlan) {
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(16, [](int, int) { return true; }, linear_colour)));
  const HoleFill fill(a.view());
  EXPECT_EQ(fill.hole_count(), 0u);
  EXPECT_EQ(fill.tap_count(), 0u);
  ViewTexture tex = blended(a.view());
  const ViewTexture before = tex;
  fill.apply(&tex);
  EXPECT_EQ(tex.rgb, before.rgb);
}

// A 128 x 128 plane with random seen values and a third of it in holes of all sizes (enough rows
// for many parallel chunks).
Asset large_random_asset() {
  const int n = 128;
  const auto seen = [](int i, int j) {
    if (std::hypot(i - 40.f, j - 80.f) < 30.f) return false;
    if (i > 100 && j < 60) return false;
    return (uint32_t(i * 977 + j * 131) * 2654435761u >> 7) % 5u != 0;
  };
  test::PlaneAssetSpec spec = plane_spec(n, seen, linear_colour, SampleEncoding::srgb8);
  spec.sample = test::random_samples(7);
  return Asset::from_data(test::make_plane_asset(spec));
}

TEST(HoleFill, TheFillDoesNotDependOnTheThreadCount) {
  const Asset a = large_random_asset();
  const HoleFill fill(a.view());
  ASSERT_GT(fill.fillable_count(), 4096u);  // several parallel chunks per stage
  std::vector<ViewTexture> results;
  for (int threads : {1, 2, 3, 8}) {
    set_runtime_threads(threads);
    ViewTexture tex = blended(a.view());
    fill.apply(&tex);
    results.push_back(std::move(tex));
  }
  set_runtime_threads(0);
  for (size_t r = 1; r < results.size(); ++r) {
    EXPECT_EQ(results[r].rgb, results[0].rgb) << r;
    EXPECT_EQ(results[r].state, results[0].state) << r;
  }
  // And plans built with other thread counts are the same plan.
  for (int threads : {1, 3}) {
    set_runtime_threads(threads);
    const HoleFill again(a.view());
    set_runtime_threads(0);
    EXPECT_EQ(again.tap_count(), fill.tap_count());
    EXPECT_EQ(again.plan_bytes(), fill.plan_bytes());
    ViewTexture tex = blended(a.view());
    again.apply(&tex);
    EXPECT_EQ(tex.rgb, results[0].rgb) << threads;
  }
}

TEST(HoleFill, ApplyingTwiceChangesNothing) {
  const Asset a = large_random_asset();
  const HoleFill fill(a.view());
  ViewTexture tex = blended(a.view());
  fill.apply(&tex);
  const ViewTexture once = tex;
  fill.apply(&tex);
  EXPECT_EQ(tex.rgb, once.rgb);
  EXPECT_EQ(tex.state, once.state);
}

TEST(HoleFill, SmoothingPassesOnlyRefineThePullPush) {
  // Without smoothing the fill is the pull-push alone, still complete and within range; the
  // passes bring a smooth function closer on average (never farther than the range allows).
  const int n = 48;
  const auto seen = [](int i, int j) { return std::hypot(i - 24.f, j - 24.f) >= 12.f; };
  const ColourFn wave = [](const glm::vec3& p) {
    return glm::vec3(0.5f + 0.3f * std::sin(2.f * p.x) * std::cos(1.5f * p.z));
  };
  const Asset a = Asset::from_data(test::make_plane_asset(plane_spec(n, seen, wave)));
  double error[2] = {0, 0};
  for (int passes : {0, 4}) {
    HoleFillOptions o;
    o.smoothing_passes = passes;
    const HoleFill fill(a.view(), o);
    ViewTexture tex = blended(a.view());
    fill.apply(&tex);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if (!seen(i, j)) {
          const size_t t = size_t(j) * n + i;
          ASSERT_EQ(tex.state[t], ViewTexture::kFilled);
          error[passes > 0] += max_abs(rgb_at(tex, t) - wave(test::plane_point(i, j, n, n)));
        }
  }
  EXPECT_LT(error[1], error[0]);
}

TEST(HoleFill, FilledTexelsAreDrawnInTheirColourAndMaskedAsFilled) {
  // Left half seen in one colour, right half holes filled from it: the rasteriser draws the filled
  // colour there (not the unseen colour), covers the seen half only and marks the filled half.
  const int n = 32;
  const auto seen = [](int i, int) { return i < 16; };
  const Asset a = Asset::from_data(test::make_plane_asset(
      plane_spec(n, seen, [](const glm::vec3&) { return glm::vec3(0.2f, 0.6f, 0.3f); })));
  ViewTexture tex = blended(a.view());
  HoleFill(a.view()).apply(&tex);
  const Camera cam = look_at_camera("head_on", n, n, 2.0 * std::atan(1.0 / 3.0) * 180.0 / M_PI,
                                    glm::dvec3(0, -3, 0), glm::dvec3(0), glm::dvec3(0, 0, 1));
  RenderOptions o;
  o.unseen_colour = glm::vec3(1, 0, 1);
  Frame f;
  render_view(mesh_view(a.view()), tex, cam, o, &f);
  size_t filled = 0, covered = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const size_t p = size_t(y) * n + x;
      ASSERT_EQ(f.proxy[p], 1);
      EXPECT_EQ(f.coverage[p], x < 16 ? 1 : 0) << x << "," << y;
      EXPECT_EQ(f.filled[p], x < 16 ? 0 : 1) << x << "," << y;
      EXPECT_NEAR(f.color.at(x, y, 1), 0.6f, 1e-3f) << x << "," << y;
      filled += f.filled[p];
      covered += f.coverage[p];
    }
  EXPECT_EQ(filled + covered, size_t(n) * n);
}

}  // namespace
}  // namespace machtex
