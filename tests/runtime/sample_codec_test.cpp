// The sample codecs (runtime/sample_codec.h): srgb8 keeps t = t_n + t_m exact to 8-bit sRGB,
// half keeps both to binary16 precision.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "runtime/image.h"
#include "runtime/sample_codec.h"

namespace machtex {
namespace {

TEST(SampleCodec, Srgb8ReconstructsTheFullSampleExactly) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  int tn_exact = 0, total = 0;
  for (int i = 0; i < 20000; ++i) {
    float t_n[3], t_m[3];
    for (int c = 0; c < 3; ++c) {
      const float t = u(rng);
      // Mostly small t_m (near edges), sometimes a full-contrast edge.
      t_n[c] = i % 10 == 0 ? u(rng) : std::clamp(t + 0.1f * (u(rng) - 0.5f), 0.f, 1.f);
      t_m[c] = t - t_n[c];
    }
    Sample8 s{};
    encode_srgb8(t_n, t_m, s.t_n, s.t_m);
    glm::vec3 dn, dm;
    decode_srgb8(s, &dn, &dm);
    for (int c = 0; c < 3; ++c) {
      const int code = int(s.t_n[c]) + s.t_m[c];
      ASSERT_GE(code, 0);
      ASSERT_LE(code, 255);
      // t is the nearest code to the true t: within half a code in sRGB.
      ASSERT_EQ(code, linear_to_srgb8(t_n[c] + t_m[c]));
      ASSERT_NEAR(linear_to_srgb(dn[c] + dm[c]), linear_to_srgb(t_n[c] + t_m[c]), 0.5f / 255.f + 1e-4f);
      ++total;
      if (s.t_n[c] == linear_to_srgb8(t_n[c])) ++tn_exact;
    }
  }
  // t_n is only moved when |code(t) - code(t_n)| > 127, i.e. at the strongest edges.
  EXPECT_GT(tn_exact, total * 9 / 10);
}

TEST(SampleCodec, Srgb8ClampsLargeDifferencesByMovingTn) {
  const float t_n[3] = {0.f, 1.f, 0.5f}, t_m[3] = {1.f, -1.f, 0.f};
  Sample8 s{};
  encode_srgb8(t_n, t_m, s.t_n, s.t_m);
  EXPECT_EQ(s.t_m[0], 127);
  EXPECT_EQ(int(s.t_n[0]) + s.t_m[0], 255);
  EXPECT_EQ(s.t_m[1], -127);
  EXPECT_EQ(int(s.t_n[1]) + s.t_m[1], 0);
  EXPECT_EQ(s.t_m[2], 0);
}

TEST(SampleCodec, HalfKeepsBothPartsToBinary16Precision) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-4.f, 4.f);
  for (int i = 0; i < 10000; ++i) {
    const float t_n[3] = {std::abs(u(rng)), std::abs(u(rng)), std::abs(u(rng))};
    const float t_m[3] = {u(rng) * 0.1f, u(rng) * 1e-3f, 0.f};
    SampleHalf s{};
    encode_half(t_n, t_m, s.t_n, s.t_m);
    glm::vec3 dn, dm;
    decode_half(s, &dn, &dm);
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(dn[c], t_n[c], std::abs(t_n[c]) * (1.f / 2048.f) + 1e-7f);
      ASSERT_NEAR(dm[c], t_m[c], std::abs(t_m[c]) * (1.f / 2048.f) + 1e-7f);
    }
  }
}

TEST(SrgbTables, AgreeWithTheExactTransferFunctions) {
  const float* lut = srgb8_to_linear_table();
  for (int k = 0; k < 256; ++k) {
    EXPECT_FLOAT_EQ(lut[k], srgb_to_linear(k / 255.f));
    EXPECT_EQ(linear_to_srgb8(lut[k]), k);
  }
  for (float l = 0.f; l <= 1.f; l += 1e-4f)
    ASSERT_EQ(linear_to_srgb8(l), int(std::lround(linear_to_srgb(l) * 255.f))) << l;
  EXPECT_EQ(linear_to_srgb8(-1.f), 0);
  EXPECT_EQ(linear_to_srgb8(2.f), 255);
  EXPECT_EQ(linear_to_srgb8(std::nanf("")), 0);
}

}  // namespace
}  // namespace machtex
