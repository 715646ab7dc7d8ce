// Blending (runtime/blend.h): fitness weights, the three modes, both encodings, unseen texels,
// thread-count independence. docs/method.md "Blending"; paper §3 and §7.3.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>

#include "runtime/blend.h"
#include "runtime/parallel.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

using test::DecodedSample;
using test::PlaneAssetSpec;
using test::SampleValue;

constexpr float kInf = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------------------------
// fitness_weights

std::vector<float> weights_of(const std::vector<float>& penalties, const std::vector<float>& border,
                              int k, Weighting weighting) {
  BlendOptions o;
  o.k = k;
  o.weighting = weighting;
  std::vector<float> w(penalties.size(), -1.f);
  fitness_weights(penalties.data(), border.empty() ? nullptr : border.data(), int(penalties.size()),
                  o, w.data());
  return w;
}

TEST(FitnessWeights, HandComputedUlrAndAngular) {
  // p = {0.2, 0.1, 0.4}, k = 2: p_t = 0.4.
  // ULR: (1 - 0.25)/0.1 = 7.5 and (1 - 0.5)/0.2 = 2.5 -> 0.75, 0.25.
  const auto ulr = weights_of({0.2f, 0.1f, 0.4f}, {}, 2, Weighting::ulr);
  EXPECT_NEAR(ulr[0], 0.25f, 1e-6f);
  EXPECT_NEAR(ulr[1], 0.75f, 1e-6f);
  EXPECT_EQ(ulr[2], 0.f);
  // Angular: 0.75 and 0.5 -> 0.6, 0.4.
  const auto ang = weights_of({0.2f, 0.1f, 0.4f}, {}, 2, Weighting::angular);
  EXPECT_NEAR(ang[0], 0.4f, 1e-6f);
  EXPECT_NEAR(ang[1], 0.6f, 1e-6f);
  EXPECT_EQ(ang[2], 0.f);
  // Border weights multiply before normalising: angular 0.5 * 0.75 vs 1 * 0.5.
  const auto fe = weights_of({0.1f, 0.2f, 0.4f}, {0.5f, 1.f, 1.f}, 2, Weighting::angular);
  EXPECT_NEAR(fe[0], 0.375f / 0.875f, 1e-6f);
  EXPECT_NEAR(fe[1], 0.5f / 0.875f, 1e-6f);
}

TEST(FitnessWeights, PropertiesOverRandomInputs) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pen(0.f, 0.5f), bw(0.f, 1.f), coin(0.f, 1.f);
  for (int trial = 0; trial < 4000; ++trial) {
    const int count = 1 + int(rng() % 12);
    const int k = 1 + int(rng() % 6);
    const Weighting weighting = trial % 2 ? Weighting::ulr : Weighting::angular;
    const bool unit_border = trial % 3 == 0;
    std::vector<float> p(count), b(count);
    for (int i = 0; i < count; ++i) {
      p[i] = coin(rng) < 0.05f ? 0.f : pen(rng);
      b[i] = unit_border ? 1.f : (coin(rng) < 0.1f ? 0.f : bw(rng));
    }
    const auto w = weights_of(p, b, k, weighting);
    float sum = 0.f;
    int nonzero = 0;
    std::vector<float> sorted = p;
    std::sort(sorted.begin(), sorted.end());
    const float kth = sorted[std::min(k, count) - 1];
    for (int i = 0; i < count; ++i) {
      ASSERT_GE(w[i], 0.f);
      ASSERT_TRUE(std::isfinite(w[i]));
      sum += w[i];
      if (w[i] > 0.f) {
        ++nonzero;
        ASSERT_LE(p[i], kth) << "a camera outside the k best got weight";
      }
    }
    ASSERT_NEAR(sum, 1.f, 1e-5f);
    ASSERT_LE(nonzero, k);
    if (!unit_border) continue;
    for (int i = 0; i < count; ++i)
      for (int j = 0; j < count; ++j) {
        if (p[i] < p[j] && w[j] > 0.f) {
          ASSERT_GE(w[i], w[j]) << "weights not monotone in the penalty";
        }
      }
  }
}

TEST(FitnessWeights, AngularKBestIsEqualWhenKOrFewerCamerasSee) {
  // p_t = inf: every camera of the (at most k) gets 1 - 0 = 1 times its border weight.
  const auto w = weights_of({0.3f, 0.05f}, {}, 2, Weighting::angular);
  EXPECT_NEAR(w[0], 0.5f, 1e-6f);
  EXPECT_NEAR(w[1], 0.5f, 1e-6f);
  const auto w4 = weights_of({0.3f, 0.05f, 0.2f, 0.01f, 0.4f}, {}, 3, Weighting::angular);
  EXPECT_EQ(w4[0], 0.f);  // 4th smallest = p_t
  EXPECT_EQ(w4[4], 0.f);
  EXPECT_GT(w4[3], w4[1]);
  EXPECT_GT(w4[1], w4[2]);
  EXPECT_GT(w4[2], 0.f);
}

TEST(FitnessWeights, AllZeroSumFallsBackToTheBestRankedCamera) {
  // k = 1 with two equal penalties: p_t = p_1, so 1 - p/p_t = 0 for both.
  auto w = weights_of({0.2f, 0.2f}, {}, 1, Weighting::angular);
  EXPECT_EQ(w[0], 1.f);  // ties go to the lower camera index
  EXPECT_EQ(w[1], 0.f);
  // Zero border weights on the k best.
  w = weights_of({0.3f, 0.1f, 0.2f}, {1.f, 0.f, 0.f}, 2, Weighting::ulr);
  EXPECT_EQ(w[1], 1.f);
  EXPECT_EQ(w[0], 0.f);
  EXPECT_EQ(w[2], 0.f);
  // Every penalty zero (p_t = 0).
  w = weights_of({0.f, 0.f, 0.f}, {}, 2, Weighting::ulr);
  EXPECT_EQ(w[0], 1.f);
}

TEST(FitnessWeights, UlrIsEpipoleConsistent) {
  for (float other : {1e-3f, 0.01f, 0.1f}) {
    const auto w = weights_of({other, 0.f, 2 * other, 3 * other}, {}, 3, Weighting::ulr);
    EXPECT_GT(w[1], 0.9f) << other;
  }
  const auto w = weights_of({0.05f, 0.f, 0.1f}, {}, 2, Weighting::ulr);
  EXPECT_GT(w[1], 0.99f);
}

TEST(FdiShare, EdgeCases) {
  EXPECT_EQ(fdi_share(0.6f, 0.4f, 0.f), 1.f);    // W = 0: t_m from the best only
  EXPECT_EQ(fdi_share(0.5f, 0.5f, 0.f), 0.5f);   // exact tie
  EXPECT_EQ(fdi_share(0.4f, 0.6f, 0.f), 0.f);
  EXPECT_EQ(fdi_share(0.6f, 0.4f, -1.f), 1.f);   // negative width = 0
  EXPECT_NEAR(fdi_share(0.6f, 0.4f, 1e9f), 0.5f, 1e-6f);  // W -> inf: the equal mix
  EXPECT_EQ(fdi_share(0.9f, 0.1f, 0.3f), 1.f);   // difference beyond W: clamped
  EXPECT_EQ(fdi_share(0.1f, 0.9f, 0.3f), 0.f);
  EXPECT_NEAR(fdi_share(0.6f, 0.4f, 0.4f), 0.75f, 1e-6f);
  // W = 1 with w_best + w_second = 1 (k = 2) gives s = w_best: the linear t_m of the two.
  for (float wb : {0.5f, 0.6f, 0.8f, 1.f}) EXPECT_NEAR(fdi_share(wb, 1.f - wb, 1.f), wb, 1e-6f);
  for (float wb = 0.f; wb <= 1.f; wb += 0.01f) {
    const float s = fdi_share(wb, 1.f - wb, 0.3f);
    EXPECT_GE(s, 0.f);
    EXPECT_LE(s, 1.f);
  }
}

TEST(BlendNames, RoundTrip) {
  for (BlendMode m : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi, BlendMode::fdi_paper}) {
    BlendMode back;
    ASSERT_TRUE(parse_blend_mode(to_string(m), &back));
    EXPECT_EQ(back, m);
  }
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    Weighting back;
    ASSERT_TRUE(parse_weighting(to_string(w), &back));
    EXPECT_EQ(back, w);
  }
  EXPECT_EQ(blend_mode_names(), "nearest, linear, fdi, fdi-paper");
  EXPECT_EQ(blend_mode_names(" | "), "nearest | linear | fdi | fdi-paper");
  BlendMode m;
  EXPECT_FALSE(parse_blend_mode("fdi2", &m));
  EXPECT_FALSE(parse_blend_mode("", &m));
  Weighting w;
  EXPECT_FALSE(parse_weighting("buehler", &w));
}

// ---------------------------------------------------------------------------------------------
// blend_view against an independent per-texel reference

struct Expected {
  glm::vec3 rgb;
  int t_m_camera;
};

// Penalties computed as 1 - dot of normalised directions (double precision), weights from the
// public fitness_weights, the modes written out from docs/method.md "Blending".
Expected reference_blend(const AssetView& a, size_t record, const glm::vec3& viewer,
                         const BlendOptions& o) {
  const TexelRecord& rec = a.texels[record];
  const glm::dvec3 x(rec.position[0], rec.position[1], rec.position[2]);
  const std::vector<DecodedSample> s = test::decoded_samples(a, record);
  const int n = int(s.size());
  std::vector<float> p(n), b(n), w(n);
  const glm::dvec3 to_viewer = glm::normalize(glm::dvec3(viewer) - x);
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 to_camera = glm::normalize(a.cameras[s[i].camera].center() - x);
    p[i] = float(1.0 - glm::dot(to_viewer, to_camera));
    b[i] = s[i].border;
  }
  fitness_weights(p.data(), b.data(), n, o, w.data());
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (w[i] > w[best] || (w[i] == w[best] && p[i] < p[best])) best = i;
  int second = -1;
  for (int i = 0; i < n; ++i)
    if (i != best && w[i] > 0.f && (second < 0 || w[i] > w[second] || (w[i] == w[second] && p[i] < p[second])))
      second = i;
  Expected e{glm::vec3(0.f), s[best].camera};
  switch (o.mode) {
    case BlendMode::nearest: e.rgb = s[best].t_n + s[best].t_m; break;
    case BlendMode::linear:
      for (int i = 0; i < n; ++i) e.rgb += w[i] * (s[i].t_n + s[i].t_m);
      break;
    case BlendMode::fdi:
      for (int i = 0; i < n; ++i) e.rgb += w[i] * s[i].t_n;
      if (second < 0) {
        e.rgb += s[best].t_m;
      } else {
        const float share = fdi_share(w[best], w[second], o.fdi_width);
        e.rgb += share * s[best].t_m + (1.f - share) * s[second].t_m;
      }
      break;
    case BlendMode::fdi_paper:
      if (second < 0) {
        e.rgb = s[best].t_n + s[best].t_m;
      } else {
        const float sum = w[best] + w[second];
        e.rgb = (w[best] / sum) * s[best].t_n + (w[second] / sum) * s[second].t_n + s[best].t_m;
      }
      break;
  }
  return e;
}

PlaneAssetSpec random_spec(SampleEncoding encoding, uint32_t seed) {
  PlaneAssetSpec spec;
  spec.width = 12;
  spec.height = 10;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(6);
  spec.on_proxy = [](int i, int j) { return (i * 7 + j * 3) % 11 != 0; };  // some empty texels
  // Texels with (i + j) % 9 == 4 unseen; elsewhere every camera but about one in five.
  spec.sees = [seed](int i, int j, int c) {
    return (i + j) % 9 != 4 && (i + 2 * j + c + int(seed)) % 5 != 0;
  };
  spec.sample = test::random_samples(seed);
  return spec;
}

void expect_matches_reference(const AssetView& a, const glm::vec3& viewer, const BlendOptions& o) {
  ViewTexture tex;
  blend_view(a, viewer, o, &tex, glm::vec3(1, 0, 1));
  ASSERT_EQ(tex.width, int(a.atlas_width));
  ASSERT_EQ(tex.height, int(a.atlas_height));
  size_t seen = 0;
  for (size_t r = 0; r < a.texels.size; ++r) {
    const uint32_t texel = a.texels[r].texel;
    if (a.sample_offsets[r] == a.sample_offsets[r + 1]) continue;
    ++seen;
    const Expected e = reference_blend(a, r, viewer, o);
    const glm::vec3 got = test::texture_rgb(tex, texel);
    ASSERT_EQ(tex.state[texel], ViewTexture::kSeen);
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(got[c], e.rgb[c], 2e-4f) << "texel " << texel << " channel " << c << " mode "
                                           << to_string(o.mode) << " " << to_string(o.weighting);
    ASSERT_EQ(tex.t_m_camera[texel], e.t_m_camera) << "texel " << texel;
  }
  ASSERT_GT(seen, a.texels.size / 2);
}

// The paper's scheme is fdi at W = 0 when two cameras are blended; with more, it keeps only the
// two best for t_n (so it differs from fdi, whose t_n spans all k).
TEST(BlendFdiPaper, IsFdiAtZeroWidthForTwoCamerasAndDropsTheRest) {
  const AssetData d = test::make_plane_asset(random_spec(SampleEncoding::srgb8, 5));
  const Asset asset = Asset::from_data(d);
  const glm::vec3 viewer(0.3f, -3.f, 0.4f);
  auto run = [&](BlendMode mode, int k, float width) {
    BlendOptions o;
    o.mode = mode;
    o.k = k;
    o.fdi_width = width;
    ViewTexture t;
    blend_view(asset.view(), viewer, o, &t);
    return t;
  };
  const ViewTexture paper2 = run(BlendMode::fdi_paper, 2, 0.3f), fdi2 = run(BlendMode::fdi, 2, 0.f);
  ASSERT_EQ(paper2.rgb.size(), fdi2.rgb.size());
  for (size_t i = 0; i < paper2.rgb.size(); ++i) ASSERT_NEAR(paper2.rgb[i], fdi2.rgb[i], 1e-5f) << i;
  EXPECT_EQ(paper2.t_m_camera, fdi2.t_m_camera);
  const ViewTexture paper4 = run(BlendMode::fdi_paper, 4, 0.f), fdi4 = run(BlendMode::fdi, 4, 0.f);
  size_t differ = 0;
  for (size_t i = 0; i < paper4.rgb.size(); ++i) differ += std::abs(paper4.rgb[i] - fdi4.rgb[i]) > 1e-3f;
  EXPECT_GT(differ, paper4.rgb.size() / 20) << "k = 4: the paper's t_n ignores the third and fourth camera";
}

class BlendReference
    : public ::testing::TestWithParam<std::tuple<SampleEncoding, BlendMode, Weighting>> {};

TEST_P(BlendReference, MatchesIndependentReference) {
  const auto [encoding, mode, weighting] = GetParam();
  const AssetData d = test::make_plane_asset(random_spec(encoding, 3));
  const Asset asset = Asset::from_data(d);
  const glm::vec3 viewers[] = {{0.5f, -3.5f, 0.2f}, {-2.f, -2.5f, 1.f}, {0.f, -6.f, -0.5f}};
  for (const glm::vec3& viewer : viewers)
    for (int k : {1, 2, 3, 5})
      for (float width : {0.f, 0.1f, 0.3f, 1.f, 1e6f}) {
        BlendOptions o;
        o.mode = mode;
        o.weighting = weighting;
        o.k = k;
        o.fdi_width = width;
        expect_matches_reference(asset.view(), viewer, o);
        if (mode != BlendMode::fdi) break;  // the width only matters to fdi
      }
}

INSTANTIATE_TEST_SUITE_P(
    AllModes, BlendReference,
    ::testing::Combine(::testing::Values(SampleEncoding::srgb8, SampleEncoding::half),
                       ::testing::Values(BlendMode::nearest, BlendMode::linear, BlendMode::fdi,
                                         BlendMode::fdi_paper),
                       ::testing::Values(Weighting::ulr, Weighting::angular)),
    [](const auto& info) {
      std::string name = std::string(to_string(std::get<0>(info.param))) + "_" +
                         to_string(std::get<1>(info.param)) + "_" + to_string(std::get<2>(info.param));
      std::replace(name.begin(), name.end(), '-', '_');  // test names are identifiers
      return name;
    });

// ---------------------------------------------------------------------------------------------
// Properties of blend_view

ViewTexture blend(const AssetView& a, const glm::vec3& viewer, BlendMode mode, Weighting weighting,
                  int k = 2, float width = 0.3f) {
  BlendOptions o;
  o.mode = mode;
  o.weighting = weighting;
  o.k = k;
  o.fdi_width = width;
  ViewTexture t;
  blend_view(a, viewer, o, &t);
  return t;
}

float max_difference(const ViewTexture& a, const ViewTexture& b) {
  EXPECT_EQ(a.rgb.size(), b.rgb.size());
  float worst = 0.f;
  for (size_t i = 0; i < a.rgb.size(); ++i) worst = std::max(worst, std::abs(a.rgb[i] - b.rgb[i]));
  return worst;
}

class BlendEncodings : public ::testing::TestWithParam<SampleEncoding> {};

TEST_P(BlendEncodings, UlrAtACaptureCameraReturnsItsPhoto) {
  PlaneAssetSpec spec;
  spec.encoding = GetParam();
  spec.cameras = test::arc_cameras(5);
  const auto base = test::random_samples(11);
  spec.sample = [base](int i, int j, int c) {
    SampleValue v = base(i, j, c);
    v.border = 1.f;
    return v;
  };
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  const AssetView& a = asset.view();
  // The other cameras keep a weight of order eps / p_j: the error shrinks with ULR's epsilon.
  for (float eps : {1e-4f, 1e-6f}) {
    const float tolerance = eps > 1e-5f ? 5e-3f : 1e-4f;
    for (int cam = 0; cam < 5; ++cam) {
      const glm::vec3 eye(a.cameras[cam].center());
      for (BlendMode mode : {BlendMode::linear, BlendMode::fdi}) {
        BlendOptions o;
        o.mode = mode;
        o.weighting = Weighting::ulr;
        o.k = 3;
        o.ulr_epsilon = eps;
        ViewTexture t;
        blend_view(a, eye, o, &t);
        for (size_t r = 0; r < a.texels.size; ++r) {
          const auto s = test::decoded_samples(a, r);
          const glm::vec3 photo = s[cam].t_n + s[cam].t_m;
          const glm::vec3 got = test::texture_rgb(t, a.texels[r].texel);
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[c], photo[c], tolerance) << "camera " << cam;
          ASSERT_EQ(t.t_m_camera[a.texels[r].texel], cam);
        }
      }
    }
  }
}

TEST_P(BlendEncodings, KOneIsNearestForEveryMode) {
  const Asset asset = Asset::from_data(test::make_plane_asset(random_spec(GetParam(), 5)));
  const glm::vec3 viewer(0.7f, -3.f, 0.4f);
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    const ViewTexture nearest = blend(asset.view(), viewer, BlendMode::nearest, w, 1);
    for (BlendMode mode : {BlendMode::linear, BlendMode::fdi}) {
      const ViewTexture t = blend(asset.view(), viewer, mode, w, 1, 0.5f);
      EXPECT_LT(max_difference(t, nearest), 1e-6f) << to_string(mode);
      EXPECT_EQ(t.t_m_camera, nearest.t_m_camera);
    }
  }
}

TEST_P(BlendEncodings, FdiWidthZeroTakesTmFromTheBestCameraOnly) {
  // Equal t_n everywhere, so sum w t_n = t_n whatever the weights; t_m differs per camera.
  PlaneAssetSpec spec;
  spec.encoding = GetParam();
  spec.cameras = test::arc_cameras(6);
  spec.sample = [](int i, int j, int c) {
    SampleValue v;
    v.t_n = glm::vec3(0.25f);
    v.t_m = glm::vec3(0.02f * c, 0.03f * ((c + i) % 4), -0.01f * ((c + j) % 3));
    v.border = 0.6f + 0.05f * float((i + c) % 5);
    return v;
  };
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  const glm::vec3 viewer(-0.4f, -3.2f, 0.6f);
  for (Weighting w : {Weighting::ulr, Weighting::angular})
    for (int k : {2, 3, 4}) {
      const ViewTexture nearest = blend(asset.view(), viewer, BlendMode::nearest, w, k);
      const ViewTexture fdi = blend(asset.view(), viewer, BlendMode::fdi, w, k, 0.f);
      EXPECT_LT(max_difference(fdi, nearest), 2e-6f);
      EXPECT_EQ(fdi.t_m_camera, nearest.t_m_camera);
      // And it is not linear: the two best cameras' t_m differ, so a blend would show.
      const ViewTexture linear = blend(asset.view(), viewer, BlendMode::linear, w, k);
      EXPECT_GT(max_difference(fdi, linear), 1e-3f);
    }
}

TEST_P(BlendEncodings, FdiAtWidthOneWithKTwoEqualsLinear) {
  const Asset asset = Asset::from_data(test::make_plane_asset(random_spec(GetParam(), 9)));
  const glm::vec3 viewer(0.2f, -3.8f, -0.3f);
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    const ViewTexture linear = blend(asset.view(), viewer, BlendMode::linear, w, 2);
    const ViewTexture fdi = blend(asset.view(), viewer, BlendMode::fdi, w, 2, 1.f);
    EXPECT_LT(max_difference(fdi, linear), 2e-6f);
    // A huge width is the equal mix of the two t_m, which is not linear in general.
    const ViewTexture wide = blend(asset.view(), viewer, BlendMode::fdi, w, 2, 1e6f);
    EXPECT_GT(max_difference(wide, linear), 1e-4f);
  }
}

TEST_P(BlendEncodings, TnOnlySamplesMakeFdiEqualLinear) {
  PlaneAssetSpec spec = random_spec(GetParam(), 13);
  const auto base = spec.sample;
  spec.sample = [base](int i, int j, int c) {
    SampleValue v = base(i, j, c);
    v.t_m = glm::vec3(0.f);
    return v;
  };
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  for (Weighting w : {Weighting::ulr, Weighting::angular})
    for (int k : {2, 4})
      for (float width : {0.f, 0.3f, 5.f}) {
        const glm::vec3 viewer(1.f, -3.f, 0.f);
        const ViewTexture linear = blend(asset.view(), viewer, BlendMode::linear, w, k);
        const ViewTexture fdi = blend(asset.view(), viewer, BlendMode::fdi, w, k, width);
        EXPECT_LT(max_difference(fdi, linear), 1e-6f);
      }
}

TEST_P(BlendEncodings, AngularBlendsOnlyTheKBestCameras) {
  // Cameras 0 and 4 lie far off the viewer's direction; their samples carry blue, the others none.
  PlaneAssetSpec spec;
  spec.encoding = GetParam();
  spec.cameras = test::arc_cameras(5, 4.0, 60.0);
  spec.sample = [](int, int, int c) {
    SampleValue v;
    v.t_n = glm::vec3(0.3f, 0.2f, (c == 0 || c == 4) ? 0.8f : 0.f);
    return v;
  };
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  const glm::vec3 viewer(0.3f, -4.f, 0.5f);  // near camera 2, between cameras 1 and 3
  for (Weighting w : {Weighting::ulr, Weighting::angular})
    for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi}) {
      const ViewTexture t = blend(asset.view(), viewer, mode, w, 3);
      for (size_t i = 0; i < t.state.size(); ++i) {
        ASSERT_EQ(t.state[i], ViewTexture::kSeen);
        ASSERT_EQ(t.rgb[3 * i + 2], 0.f);
        ASSERT_NEAR(t.rgb[3 * i], 0.3f, 4e-3f);
      }
      // With k = 5, the outer cameras take part (they have p_i < p_t = inf).
      const ViewTexture all = blend(asset.view(), viewer, BlendMode::linear, w, 5);
      EXPECT_GT(all.rgb[2], 1e-3f);
    }
}

TEST_P(BlendEncodings, UnseenTexelsAreFlaggedAndFilled) {
  PlaneAssetSpec spec;
  spec.encoding = GetParam();
  spec.on_proxy = [](int i, int) { return i != 0; };         // column 0: not on the proxy
  spec.sees = [](int i, int j, int) { return !(i == 3 && j >= 2); };  // column 3 from row 2: unseen
  spec.sample = test::random_samples(2);
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  const glm::vec3 fill(0.9f, 0.1f, 0.7f);
  for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi}) {
    BlendOptions o;
    o.mode = mode;
    ViewTexture t;
    // Pre-fill the output with garbage: every texel must be written.
    t.width = 8;
    t.height = 8;
    t.rgb.assign(8 * 8 * 3, 42.f);
    t.state.assign(64, 77);
    t.t_m_camera.assign(64, 5);
    blend_view(asset.view(), glm::vec3(0, -3, 0), o, &t, fill);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const uint32_t texel = uint32_t(j * 8 + i);
        const glm::vec3 c = test::texture_rgb(t, texel);
        if (i == 0) {
          EXPECT_EQ(t.state[texel], ViewTexture::kEmpty);
          EXPECT_EQ(c, glm::vec3(0.f));
          EXPECT_EQ(t.t_m_camera[texel], kNoCamera);
        } else if (i == 3 && j >= 2) {
          EXPECT_EQ(t.state[texel], ViewTexture::kUnseen);
          EXPECT_EQ(c, fill);
          EXPECT_EQ(t.t_m_camera[texel], kNoCamera);
        } else {
          EXPECT_EQ(t.state[texel], ViewTexture::kSeen);
          EXPECT_LT(t.t_m_camera[texel], 4);
          EXPECT_GT(c.x + c.y + c.z, 0.f);
        }
      }
  }
}

TEST_P(BlendEncodings, ResultIsIndependentOfTheThreadCount) {
  PlaneAssetSpec spec = random_spec(GetParam(), 17);
  spec.width = 200;  // several parallel chunks
  spec.height = 150;
  const Asset asset = Asset::from_data(test::make_plane_asset(spec));
  for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi}) {
    BlendOptions o;
    o.mode = mode;
    ViewTexture one, two;
    set_runtime_threads(1);
    blend_view(asset.view(), glm::vec3(0.3f, -3.f, 0.2f), o, &one);
    set_runtime_threads(2);
    blend_view(asset.view(), glm::vec3(0.3f, -3.f, 0.2f), o, &two);
    set_runtime_threads(0);
    ASSERT_EQ(one.rgb.size(), two.rgb.size());
    EXPECT_EQ(0, std::memcmp(one.rgb.data(), two.rgb.data(), one.rgb.size() * sizeof(float)));
    EXPECT_EQ(one.state, two.state);
    EXPECT_EQ(one.t_m_camera, two.t_m_camera);
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, BlendEncodings,
                         ::testing::Values(SampleEncoding::srgb8, SampleEncoding::half),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(BlendView, NearestReproducesTheSamplesExactlyInBothEncodings) {
  // srgb8: nearest returns lin(t_n + t_m) from the LUT; half: every finite binary16 code
  // decodes exactly as half_to_float does.
  PlaneAssetSpec spec;
  spec.width = 256;
  spec.height = 256;
  spec.encoding = SampleEncoding::half;
  spec.cameras = test::arc_cameras(1);
  AssetData d = test::make_plane_asset(spec);
  for (size_t k = 0; k < d.samples_half.size(); ++k) {
    const uint16_t code = uint16_t(k);
    const bool finite = (code & 0x7c00u) != 0x7c00u;
    for (int c = 0; c < 3; ++c) {
      d.samples_half[k].t_n[c] = finite ? code : 0;
      d.samples_half[k].t_m[c] = 0;
    }
  }
  const Asset asset = Asset::from_data(std::move(d));
  const ViewTexture t = blend(asset.view(), glm::vec3(0, -3, 0), BlendMode::nearest, Weighting::ulr);
  for (uint32_t k = 0; k < 65536; ++k) {
    const uint16_t code = uint16_t(k);
    const bool finite = (code & 0x7c00u) != 0x7c00u;
    ASSERT_EQ(t.rgb[3 * k], finite ? half_to_float(code) : 0.f) << "code " << k;
  }

  PlaneAssetSpec spec8;
  spec8.width = 16;
  spec8.height = 16;
  spec8.cameras = test::arc_cameras(1);
  AssetData d8 = test::make_plane_asset(spec8);
  for (size_t k = 0; k < d8.samples8.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      d8.samples8[k].t_n[c] = uint8_t(255 - k);
      d8.samples8[k].t_m[c] = int8_t(k >= 128 ? 127 - int(k % 128) : -int(k % 128));
      const int full = int(d8.samples8[k].t_n[c]) + d8.samples8[k].t_m[c];
      if (full < 0 || full > 255) d8.samples8[k].t_m[c] = 0;
    }
  const Asset asset8 = Asset::from_data(d8);
  const ViewTexture t8 = blend(asset8.view(), glm::vec3(0, -3, 0), BlendMode::nearest, Weighting::ulr);
  const float* lut = srgb8_to_linear_table();
  for (size_t k = 0; k < d8.samples8.size(); ++k)
    ASSERT_EQ(t8.rgb[3 * k], lut[int(d8.samples8[k].t_n[0]) + d8.samples8[k].t_m[0]]);
}

TEST(BlendView, ReusesItsBuffersAndRewritesEveryTexel) {
  const Asset big = Asset::from_data(test::make_plane_asset(random_spec(SampleEncoding::srgb8, 1)));
  PlaneAssetSpec sparse = random_spec(SampleEncoding::srgb8, 1);
  sparse.on_proxy = [](int i, int j) { return i == 5 && j == 4; };
  const Asset small = Asset::from_data(test::make_plane_asset(sparse));
  BlendOptions o;
  ViewTexture t;
  blend_view(big.view(), glm::vec3(0, -3, 0), o, &t);
  const float* data = t.rgb.data();
  blend_view(big.view(), glm::vec3(1, -3, 0), o, &t);
  EXPECT_EQ(t.rgb.data(), data) << "same atlas size: no reallocation";
  // The sparse asset has the same atlas size: all but one texel must become empty.
  blend_view(small.view(), glm::vec3(1, -3, 0), o, &t);
  EXPECT_EQ(t.rgb.data(), data);
  int seen = 0;
  for (size_t i = 0; i < t.state.size(); ++i) {
    if (t.state[i] == ViewTexture::kEmpty) {
      EXPECT_EQ(t.rgb[3 * i], 0.f);
    } else {
      ++seen;
      EXPECT_EQ(i, size_t(4 * 12 + 5));
    }
  }
  EXPECT_EQ(seen, 1);
  // An asset with no texel records at all.
  AssetData empty = test::make_plane_asset(sparse);
  empty.texels.clear();
  empty.sample_offsets = {0};
  empty.samples8.clear();
  const Asset none = Asset::from_data(empty);
  blend_view(none.view(), glm::vec3(1, -3, 0), o, &t);
  EXPECT_TRUE(std::all_of(t.state.begin(), t.state.end(), [](uint8_t s) { return s == ViewTexture::kEmpty; }));
}

TEST(BlendView, ViewerOnTheSurfaceDoesNotProduceNaN) {
  const Asset asset = Asset::from_data(test::make_plane_asset(random_spec(SampleEncoding::srgb8, 4)));
  const glm::vec3 on_texel = test::plane_point(1, 1, 12, 10);
  for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi}) {
    const ViewTexture t = blend(asset.view(), on_texel, mode, Weighting::ulr);
    for (float v : t.rgb) ASSERT_TRUE(std::isfinite(v));
  }
}

TEST(BlendView, BytesReadCountsTheStreamedTables) {
  const AssetData d = test::make_plane_asset(random_spec(SampleEncoding::srgb8, 1));
  const Asset asset = Asset::from_data(d);
  EXPECT_EQ(blend_bytes_read(asset.view()),
            d.texels.size() * 24 + d.sample_offsets.size() * 8 + d.samples8.size() * 10);
  const AssetData h = test::make_plane_asset(random_spec(SampleEncoding::half, 1));
  EXPECT_EQ(blend_bytes_read(Asset::from_data(h).view()),
            h.texels.size() * 24 + h.sample_offsets.size() * 8 + h.samples_half.size() * 16);
}

}  // namespace
}  // namespace machtex
