// The frequency split (docs/method.md "The frequency split"): storage round trip, t_m's support, the
// edge map on synthetic steps and ramps, and that t_n carries no Mach bands at the metric's scale.

#include "bake/frequency_split.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "bake/eval/metrics.h"
#include "bake/image_filters.h"
#include "common/test_util.h"
#include "runtime/io/image_io.h"
#include "runtime/sample_codec.h"

namespace machtex {
namespace {

// Supersampled (4x4) rendering of a scene function (x, y) -> linear RGB, so edges are
// anti-aliased like a rendered or photographed edge.
Image render(int w, int h, const std::function<glm::vec3(float, float)>& f, int ss = 4) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      glm::vec3 acc(0.f);
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) acc += f(x + (i + 0.5f) / ss, y + (j + 0.5f) / ss);
      img.set_rgb(x, y, acc / float(ss * ss));
    }
  return img;
}

struct Rect {
  float x0, y0, x1, y1;
  glm::vec3 colour;
};
struct Disc {
  float cx, cy, r;
  glm::vec3 colour;
};
struct Scene {
  std::vector<Rect> rects;
  std::vector<Disc> discs;
  glm::vec3 operator()(float x, float y) const {
    // Smooth background: gentle gradients, no edge.
    glm::vec3 c(0.25f + 0.002f * x, 0.3f + 0.0015f * y, 0.35f + 0.1f * std::sin(x * 0.02f));
    for (const Rect& r : rects)
      if (x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1) c = r.colour;
    for (const Disc& d : discs)
      if ((x - d.cx) * (x - d.cx) + (y - d.cy) * (y - d.cy) < d.r * d.r) c = d.colour;
    return c;
  }
  // Euclidean distance from a pixel centre to the nearest true boundary.
  float boundary_distance(float x, float y) const {
    float best = std::numeric_limits<float>::infinity();
    for (const Rect& r : rects) {
      const float dx = std::max({r.x0 - x, 0.f, x - r.x1}), dy = std::max({r.y0 - y, 0.f, y - r.y1});
      const bool inside = dx == 0 && dy == 0;
      const float d = inside ? std::min({x - r.x0, r.x1 - x, y - r.y0, r.y1 - y}) : std::hypot(dx, dy);
      best = std::min(best, d);
    }
    for (const Disc& d : discs) best = std::min(best, std::fabs(std::hypot(x - d.cx, y - d.cy) - d.r));
    return best;
  }
};

Scene test_scene() {
  Scene s;
  s.rects = {{20, 15, 70, 50, {0.8f, 0.75f, 0.6f}},
             {90, 20, 150, 40, {0.05f, 0.05f, 0.08f}},
             {100.3f, 60.7f, 140.6f, 105.2f, {0.6f, 0.1f, 0.1f}}};
  s.discs = {{45, 85, 18, {0.9f, 0.9f, 0.9f}}};
  return s;
}

// The scene with fine texture and noise: a "realistic" image with edges.
Image realistic_image() {
  const Scene s = test_scene();
  Image img = render(160, 120, s);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.f, 0.008f);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) {
        float& v = img.at(x, y, c);
        v += 0.03f * std::sin(0.9f * x + 0.4f * y) * std::sin(0.5f * y) + noise(rng);
        v = std::clamp(v, 0.f, 1.f);
      }
  return img;
}

// Fraction of pixels whose sRGB value, after t_n and t_m go through the 8-bit sample codec and
// are added back, is within 1/255 of t's in every channel.
double stored_reconstruction_fraction(const Image& t, const SplitResult& s) {
  size_t good = 0;
  for (size_t p = 0; p < t.pixel_count(); ++p) {
    float tn[3], tm[3];
    for (int c = 0; c < 3; ++c) {
      tn[c] = s.t_n.pixels[p * t.channels + c];
      tm[c] = s.t_m.pixels[p * t.channels + c];
    }
    Sample8 sample{};
    encode_srgb8(tn, tm, sample.t_n, sample.t_m);
    glm::vec3 dn, dm;
    decode_srgb8(sample, &dn, &dm);
    bool ok = true;
    for (int c = 0; c < 3; ++c) {
      const float stored = linear_to_srgb(std::clamp(dn[c] + dm[c], 0.f, 1.f));
      const float truth = linear_to_srgb(std::clamp(t.pixels[p * t.channels + c], 0.f, 1.f));
      ok = ok && std::fabs(stored - truth) <= 1.f / 255.f + 1e-6f;
    }
    good += ok;
  }
  return double(good) / double(t.pixel_count());
}

TEST(FrequencySplit, StoredSamplesReconstructThePhoto) {
  const Image t = realistic_image();
  auto s = frequency_split(t);
  ASSERT_TRUE(s) << s.message();
  // The split is an exact decomposition in float...
  for (size_t i = 0; i < t.pixels.size(); ++i) ASSERT_NEAR(s->t_n.pixels[i] + s->t_m.pixels[i], t.pixels[i], 1e-6f);
  // ...and non-trivial on this image.
  size_t edges = 0;
  for (uint8_t e : s->edges) edges += e;
  EXPECT_GT(edges, 300u);
  // As stored (8-bit sRGB t_n, t_m as a code difference).
  EXPECT_GE(stored_reconstruction_fraction(t, *s), 0.99);
}

TEST(FrequencySplit, StoredSamplesReconstructARealPhoto) {
  const std::string data = test::shared_data();
  if (data.empty()) GTEST_SKIP() << "no shared data folder";
  auto photo = read_image_linear(data + "/dinoSparseRing/dinoSR0001.png", 3);
  if (!photo) GTEST_SKIP() << photo.message();
  auto s = frequency_split(*photo);
  ASSERT_TRUE(s) << s.message();
  EXPECT_GE(stored_reconstruction_fraction(*photo, *s), 0.99);
}

TEST(FrequencySplit, TmIsZeroFarFromEdges) {
  const Scene scene = test_scene();
  const Image t = render(160, 120, scene);
  auto s = frequency_split(t);
  ASSERT_TRUE(s) << s.message();
  const float reach = s->region_radius + s->feather;
  const auto d = distance_transform(s->edges, t.width, t.height);
  size_t far_from_detected = 0, far_from_true = 0, nonzero_near = 0;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      const size_t p = size_t(y) * t.width + x;
      const bool zero = s->t_m.pixels[p * 3] == 0.f && s->t_m.pixels[p * 3 + 1] == 0.f && s->t_m.pixels[p * 3 + 2] == 0.f;
      // Beyond region + feather from every detected edge: exactly zero, t_n exactly t.
      if (d[p] >= reach) {
        ++far_from_detected;
        ASSERT_TRUE(zero) << x << "," << y;
        ASSERT_EQ(s->alpha.pixels[p], 0.f);
        for (int c = 0; c < 3; ++c) ASSERT_EQ(s->t_n.pixels[p * 3 + c], t.pixels[p * 3 + c]);
      }
      // And the detected edges are the true ones: nothing is split far from a real boundary.
      if (scene.boundary_distance(x + 0.5f, y + 0.5f) > reach + 1.5f) {
        ++far_from_true;
        ASSERT_TRUE(zero) << "t_m nonzero far from any true edge at " << x << "," << y;
      } else if (!zero) {
        ++nonzero_near;
      }
    }
  EXPECT_GT(far_from_detected, 1000u);
  EXPECT_GT(far_from_true, 1000u);
  EXPECT_GT(nonzero_near, 1000u);
}

TEST(FrequencySplit, AlphaFollowsTheDistanceToTheEdges) {
  const Image t = render(160, 120, test_scene());
  SplitOptions o;
  o.region_radius = 6;
  o.feather = 5;
  auto s = frequency_split(t, o);
  ASSERT_TRUE(s) << s.message();
  const auto d = distance_transform(s->edges, t.width, t.height);
  for (size_t p = 0; p < d.size(); ++p) {
    const float a = s->alpha.pixels[p];
    if (d[p] <= 6.f) {
      ASSERT_EQ(a, 1.f);
    } else if (d[p] >= 11.f) {
      ASSERT_EQ(a, 0.f);
    } else {
      ASSERT_TRUE(a > 0.f && a < 1.f) << d[p] << " " << a;
    }
    if (s->edges[p]) {
      ASSERT_EQ(a, 1.f);
    }
  }
}

Image step_image(int w, int h, float left, float right, bool vertical_edge, int at) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float v = (vertical_edge ? x : y) < at ? left : right;
      img.set_rgb(x, y, glm::vec3(v));
    }
  return img;
}

TEST(MarrHildreth, FindsAStepAlongItsWholeLength) {
  for (bool vertical : {true, false})
    for (auto [left, right] : {std::pair{0.2f, 0.8f}, std::pair{0.9f, 0.05f}, std::pair{0.3f, 0.4f}}) {
      const int w = 64, h = 48, at = vertical ? 32 : 24;
      const Image t = step_image(w, h, left, right, vertical, at);
      auto s = frequency_split(t);
      ASSERT_TRUE(s) << s.message();
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int along = vertical ? x : y;
          const bool on_edge = along == at - 1 || along == at;
          if (!on_edge) {
            ASSERT_EQ(s->edges[size_t(y) * w + x], 0) << x << "," << y;
          }
        }
      // Exactly one edge pixel per line across the step, on one of the two pixels beside it.
      const int lines = vertical ? h : w;
      for (int i = 0; i < lines; ++i) {
        auto e = [&](int along) { return vertical ? s->edges[size_t(i) * w + along] : s->edges[size_t(along) * w + i]; };
        EXPECT_EQ(e(at - 1) + e(at), 1) << "line " << i << " contrast " << left << "->" << right;
      }
    }
}

TEST(MarrHildreth, FindsACurvedEdgeAtItsPlace) {
  const float r = 20;
  const Image t = render(80, 80, [&](float x, float y) {
    return std::hypot(x - 40, y - 40) < r ? glm::vec3(0.85f, 0.8f, 0.7f) : glm::vec3(0.1f);
  });
  auto s = frequency_split(t);
  ASSERT_TRUE(s) << s.message();
  size_t count = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x)
      if (s->edges[size_t(y) * 80 + x]) {
        ++count;
        EXPECT_LT(std::fabs(std::hypot(x + 0.5f - 40, y + 0.5f - 40) - r), 1.f) << x << "," << y;
      }
  // A closed contour: a digital circle blocking every 4-path has at least 4 sqrt(2) r pixels.
  EXPECT_GT(count, size_t(4 * std::sqrt(2.f) * r * 0.95f));
}

TEST(MarrHildreth, NothingOnSmoothImages) {
  const std::vector<std::function<glm::vec3(float, float)>> smooth = {
      [](float x, float) { return glm::vec3(srgb_to_linear(x / 128.f)); },          // full ramp
      [](float x, float) { return glm::vec3(0.1f + 0.8f * x / 128.f); },            // linear light
      [](float x, float y) { return glm::vec3(0.02f + 0.9f * (x + y) / 224.f); },   // diagonal ramp
      [](float x, float y) {                                                         // broad blob
        return glm::vec3(0.1f + 0.8f * std::exp(-((x - 64) * (x - 64) + (y - 48) * (y - 48)) / 800.f));
      },
      [](float x, float y) { return glm::vec3(0.5f + 0.4f * std::sin(x / 12.f) * std::cos(y / 15.f)); },
  };
  for (size_t i = 0; i < smooth.size(); ++i) {
    const Image t = render(128, 96, smooth[i], 1);
    auto s = frequency_split(t);
    ASSERT_TRUE(s) << s.message();
    size_t edges = 0;
    for (uint8_t e : s->edges) edges += e;
    EXPECT_EQ(edges, 0u) << "smooth image " << i;
    for (float v : s->t_m.pixels) ASSERT_EQ(v, 0.f);
  }
}

// The reason for sigma_g's default: the blurred edges left in t_n are no Mach bands at the
// metric's scale, even for the strongest steps, while t's edges are.
TEST(FrequencySplit, TnHasNoMachBandsAtTheMetricScale) {
  struct Case {
    float a, b;
    bool vertical;
  };
  for (const Case& c : {Case{0.f, 1.f, true}, Case{1.f, 0.f, false}, Case{0.01f, 0.9f, true},
                        Case{0.2f, 0.6f, false}, Case{0.003f, 0.05f, true}}) {
    const Image t = step_image(96, 96, c.a, c.b, c.vertical, 47);
    auto s = frequency_split(t);
    ASSERT_TRUE(s) << s.message();
    EXPECT_GT(mach_bands(srgb_luma(t), {}).count, 0u) << c.a << "->" << c.b;
    EXPECT_EQ(mach_bands(srgb_luma(s->t_n), {}).count, 0u) << c.a << "->" << c.b;
  }
  // The property is not automatic: with sigma_g = sigma_e the blurred step still registers
  // (the strongest steps need sigma_g >= 3 with the default region; the default is 4.5).
  {
    SplitOptions narrow;
    narrow.sigma_g = 1.5f;
    auto s = frequency_split(step_image(96, 96, 0.01f, 0.9f, true, 47), narrow);
    ASSERT_TRUE(s) << s.message();
    EXPECT_GT(mach_bands(srgb_luma(s->t_n), {}).count, 0u);
  }
  // Also for curved strong edges and the realistic image.
  const Image disc = render(96, 96, [&](float x, float y) {
    return std::hypot(x - 48, y - 48) < 25 ? glm::vec3(1.f) : glm::vec3(0.f);
  });
  auto sd = frequency_split(disc);
  ASSERT_TRUE(sd) << sd.message();
  EXPECT_GT(mach_bands(srgb_luma(disc), {}).count, 0u);
  EXPECT_EQ(mach_bands(srgb_luma(sd->t_n), {}).count, 0u);
  const Image t = render(160, 120, test_scene());
  auto st = frequency_split(t);
  ASSERT_TRUE(st) << st.message();
  EXPECT_GT(mach_bands(srgb_luma(t), {}).count, 100u);
  EXPECT_EQ(mach_bands(srgb_luma(st->t_n), {}).count, 0u);
}

TEST(FrequencySplit, GreyAndRgbaInputs) {
  const Image rgb = render(64, 48, test_scene());
  Image grey(64, 48, 1), rgba(64, 48, 4);
  for (size_t p = 0; p < grey.pixel_count(); ++p) {
    grey.pixels[p] = rgb.pixels[p * 3 + 1];
    for (int c = 0; c < 3; ++c) rgba.pixels[p * 4 + c] = rgb.pixels[p * 3 + c];
    rgba.pixels[p * 4 + 3] = 0.25f + 0.5f * float(p % 2);
  }
  auto g = frequency_split(grey);
  ASSERT_TRUE(g) << g.message();
  EXPECT_EQ(g->t_n.channels, 1);
  auto a = frequency_split(rgba);
  ASSERT_TRUE(a) << a.message();
  auto r = frequency_split(rgb);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(a->t_n.channels, 4);
  EXPECT_EQ(a->edges, r->edges);
  for (size_t p = 0; p < rgba.pixel_count(); ++p) {
    EXPECT_EQ(a->t_n.pixels[p * 4 + 3], rgba.pixels[p * 4 + 3]);
    EXPECT_EQ(a->t_m.pixels[p * 4 + 3], 0.f);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a->t_n.pixels[p * 4 + c], r->t_n.pixels[p * 3 + c]);
  }
  EXPECT_FALSE(frequency_split(Image(8, 8, 2)));
  EXPECT_FALSE(frequency_split(Image()));
}

TEST(FrequencySplit, SameResultForAnyThreadCount) {
  const Image t = realistic_image();
  SplitResult one;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = *frequency_split(t);
  }
  const SplitResult all = *frequency_split(t);
  EXPECT_EQ(one.edges, all.edges);
  EXPECT_EQ(one.t_n.pixels, all.t_n.pixels);
  EXPECT_EQ(one.t_m.pixels, all.t_m.pixels);
  EXPECT_EQ(one.alpha.pixels, all.alpha.pixels);
}

TEST(SplitOptions, DefaultsAreValidAndResolve) {
  const SplitOptions o;
  EXPECT_TRUE(validate(o));
  EXPECT_EQ(effective_sigma_e(o), 1.5f);
  EXPECT_EQ(effective_region_radius(o), 2.5f * o.sigma_g);
  EXPECT_EQ(effective_feather(o), o.sigma_g);
}

TEST(SplitOptions, ViewingConditionGivesHalfResponseAtTheCutoff) {
  for (auto [ppd, cpd] : {std::pair{60.f, 30.f}, std::pair{120.f, 8.f}, std::pair{40.f, 4.f}}) {
    SplitOptions o;
    o.pixels_per_degree = ppd;
    o.cutoff_cycles_per_degree = cpd;
    ASSERT_TRUE(validate(o));
    const double sigma = effective_sigma_e(o), f = cpd / ppd;
    EXPECT_NEAR(std::exp(-2 * M_PI * M_PI * sigma * sigma * f * f), 0.5, 1e-5);
  }
  SplitOptions o;
  o.pixels_per_degree = 60;
  o.cutoff_cycles_per_degree = 30;
  EXPECT_NEAR(effective_sigma_e(o), 0.3747f, 1e-3f);
}

TEST(SplitOptions, RejectsBadParameters) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  struct Bad {
    std::function<void(SplitOptions&)> set;
    const char* name;
  };
  const std::vector<Bad> bad = {
      {[](SplitOptions& o) { o.sigma_e = 0; }, "sigma_e"},
      {[](SplitOptions& o) { o.sigma_e = -1; }, "sigma_e"},
      {[&](SplitOptions& o) { o.sigma_e = nan; }, "sigma_e"},
      {[](SplitOptions& o) { o.edge_threshold = 0; }, "edge_threshold"},
      {[&](SplitOptions& o) { o.edge_threshold = inf; }, "edge_threshold"},
      {[](SplitOptions& o) { o.sigma_g = 0; }, "sigma_g"},
      {[&](SplitOptions& o) { o.sigma_g = -inf; }, "sigma_g"},
      {[](SplitOptions& o) { o.region_radius = -1; }, "region_radius"},
      {[&](SplitOptions& o) { o.region_radius = inf; }, "region_radius"},
      {[&](SplitOptions& o) { o.feather = nan; }, "feather"},
      {[](SplitOptions& o) { o.feather = -0.5f; }, "feather"},
      {[](SplitOptions& o) { o.pixels_per_degree = 60; }, "cutoff_cycles_per_degree"},
      {[](SplitOptions& o) { o.cutoff_cycles_per_degree = 10; }, "pixels_per_degree"},
      {[](SplitOptions& o) { o.pixels_per_degree = -60; o.cutoff_cycles_per_degree = 10; }, "pixels_per_degree"},
  };
  for (const Bad& b : bad) {
    SplitOptions o;
    b.set(o);
    const Status s = validate(o);
    ASSERT_FALSE(s) << b.name;
    EXPECT_NE(s.message().find(b.name), std::string::npos) << s.message();
    EXPECT_FALSE(frequency_split(Image(4, 4, 3, 0.5f), o));
  }
}

}  // namespace
}  // namespace machtex
