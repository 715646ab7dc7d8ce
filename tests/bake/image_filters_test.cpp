// Properties of the shared image filters: Gaussian, scale-normalised LoG, zero crossings, exact
// EDT, square erosion / dilation and the fast sRGB encoding, each against a definition or a brute
// force over many random inputs.

#include "bake/image_filters.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace machtex {
namespace {

Image random_image(int w, int h, int c, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Image img(w, h, c);
  for (float& v : img.pixels) v = u(rng);
  return img;
}

std::vector<uint8_t> random_mask(int w, int h, float density, uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution b(density);
  std::vector<uint8_t> m(size_t(w) * h);
  for (auto& v : m) v = b(rng) ? uint8_t(1 + rng() % 200) : 0;  // any nonzero value means set
  return m;
}

// Direct 2D convolution with the same normalised sampled kernel and clamped borders.
Image brute_force_blur(const Image& in, float sigma, int radius) {
  std::vector<double> k(2 * radius + 1);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) sum += k[i + radius] = std::exp(-double(i) * i / (2.0 * sigma * sigma));
  for (double& v : k) v /= sum;
  Image out(in.width, in.height, in.channels);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x)
      for (int c = 0; c < in.channels; ++c) {
        double acc = 0;
        for (int j = -radius; j <= radius; ++j)
          for (int i = -radius; i <= radius; ++i)
            acc += k[i + radius] * k[j + radius] *
                   in.at(std::clamp(x + i, 0, in.width - 1), std::clamp(y + j, 0, in.height - 1), c);
        out.at(x, y, c) = float(acc);
      }
  return out;
}

TEST(GaussianBlur, MatchesDirectConvolution) {
  for (int c : {1, 3, 4}) {
    const Image in = random_image(23, 17, c, 7 + c);
    for (float sigma : {0.7f, 1.5f, 3.f}) {
      const int radius = int(std::ceil(4 * sigma));
      const Image fast = gaussian_blur(in, sigma);
      const Image slow = brute_force_blur(in, sigma, radius);
      ASSERT_EQ(fast.pixels.size(), slow.pixels.size());
      for (size_t i = 0; i < fast.pixels.size(); ++i)
        ASSERT_NEAR(fast.pixels[i], slow.pixels[i], 2e-6f) << "c=" << c << " sigma=" << sigma << " i=" << i;
    }
  }
}

TEST(GaussianBlur, PreservesConstantsExactly) {
  for (float value : {0.f, 0.25f, 0.7310585f, 3.f}) {
    Image in(31, 9, 3, value);
    for (float sigma : {0.5f, 1.5f, 4.5f, 20.f}) {
      const Image out = gaussian_blur(in, sigma);
      for (float v : out.pixels) ASSERT_EQ(v, value) << "sigma " << sigma;
    }
  }
}

TEST(GaussianBlur, PreservesTheMeanAwayFromTheBorder) {
  // Random content inside a constant frame wider than the kernel: clamping then adds nothing.
  const float sigma = 2.f;
  const int pad = 12;
  Image in(64, 48, 1, 0.4f);
  const Image noise = random_image(64, 48, 1, 3);
  for (int y = pad; y < in.height - pad; ++y)
    for (int x = pad; x < in.width - pad; ++x) in.at(x, y) = noise.at(x, y);
  const Image out = gaussian_blur(in, sigma);
  double a = 0, b = 0;
  for (size_t i = 0; i < in.pixels.size(); ++i) {
    a += in.pixels[i];
    b += out.pixels[i];
  }
  EXPECT_NEAR(a / in.pixels.size(), b / out.pixels.size(), 1e-6);
}

TEST(GaussianBlur, NonPositiveSigmaIsACopy) {
  const Image in = random_image(5, 4, 3, 1);
  EXPECT_EQ(gaussian_blur(in, 0.f).pixels, in.pixels);
  EXPECT_EQ(gaussian_blur(in, -1.f).pixels, in.pixels);
  EXPECT_EQ(gaussian_blur(in, 1.f, 0).pixels, in.pixels);
}

TEST(ScaleNormalizedLog, ExactlyZeroOnConstants) {
  for (float value : {0.f, 0.3f, 0.9999f})
    for (float sigma : {0.8f, 1.5f, 4.f}) {
      const Image out = scale_normalized_log(Image(40, 30, 1, value), sigma);
      for (float v : out.pixels) ASSERT_EQ(v, 0.f);
    }
}

TEST(ScaleNormalizedLog, ZeroOnLinearRamps) {
  Image in(48, 40, 1);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x) in.at(x, y) = 0.1f + 0.013f * x - 0.007f * y;
  const float sigma = 1.5f;
  const int r = int(std::ceil(4 * sigma));
  const Image out = scale_normalized_log(in, sigma);
  for (int y = r; y < in.height - r; ++y)
    for (int x = r; x < in.width - r; ++x) ASSERT_NEAR(out.at(x, y), 0.f, 1e-6f) << x << "," << y;
}

TEST(ScaleNormalizedLog, AnalyticValueOnQuadratics) {
  // sigma^2 Laplacian(G * q) = sigma^2 (2a + 2b) for q = a x^2 + b y^2 + c xy + d x + e y + f.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int trial = 0; trial < 6; ++trial) {
    const float a = 0.01f * u(rng), b = 0.01f * u(rng), c = 0.01f * u(rng), d = 0.1f * u(rng);
    for (float sigma : {1.f, 1.5f, 2.5f}) {
      const int r = int(std::ceil(4 * sigma));
      Image in(2 * r + 21, 2 * r + 15, 1);
      for (int y = 0; y < in.height; ++y)
        for (int x = 0; x < in.width; ++x) {
          const float X = float(x - in.width / 2), Y = float(y - in.height / 2);
          in.at(x, y) = a * X * X + b * Y * Y + c * X * Y + d * X + 0.5f;
        }
      const Image out = scale_normalized_log(in, sigma);
      const float expected = sigma * sigma * (2 * a + 2 * b);
      for (int y = r; y < in.height - r; ++y)
        for (int x = r; x < in.width - r; ++x)
          ASSERT_NEAR(out.at(x, y), expected, 1e-5f + 1e-4f * std::fabs(expected))
              << "sigma " << sigma << " at " << x << "," << y;
    }
  }
}

TEST(ScaleNormalizedLog, StepGivesAnAntisymmetricResponse) {
  // A step between columns 15 and 16: L > 0 on the dark side, < 0 on the bright side, and
  // L(15 - k) = -L(16 + k).
  Image in(32, 8, 1);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 32; ++x) in.at(x, y) = x < 16 ? 0.2f : 0.8f;
  const Image L = scale_normalized_log(in, 1.5f);
  for (int k = 0; k < 6; ++k) {
    EXPECT_GT(L.at(15 - k, 4), -1e-7f);
    EXPECT_NEAR(L.at(15 - k, 4), -L.at(16 + k, 4), 1e-6f);
  }
  EXPECT_GT(L.at(15, 4), 0.05f);
}

TEST(ZeroCrossings, MarksTheSmallerMagnitudeOfASignChange) {
  Image L(5, 1, 1);
  L.pixels = {0.3f, 0.1f, -0.2f, -0.25f, -0.3f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 1, 0, 0, 0}));
  L.pixels = {0.3f, 0.25f, -0.05f, -0.3f, -0.3f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 0, 1, 0, 0}));
  // Slope below the threshold: nothing.
  EXPECT_EQ(zero_crossings(L, 0.5f), (std::vector<uint8_t>(5, 0)));
  // A crossing exactly on a pixel (L = 0) is found on that pixel.
  L.pixels = {0.2f, 0.1f, 0.f, -0.1f, -0.2f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 0, 1, 0, 0}));
  // Ties go to the first pixel in raster order; a pixel is counted once.
  L.pixels = {0.3f, 0.1f, -0.1f, 0.1f, 0.3f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 1, 1, 0, 0}));
  L.pixels = {0.3f, -0.05f, 0.3f, 0.3f, 0.3f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 1, 0, 0, 0}));
  // Polarity does not matter.
  for (float& v : L.pixels) v = -v;
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 1, 0, 0, 0}));
  // The mask drops pairs with a pixel outside.
  L.pixels = {0.3f, 0.1f, -0.2f, -0.25f, -0.3f};
  EXPECT_EQ(zero_crossings(L, 0.05f, {1, 1, 0, 1, 1}), (std::vector<uint8_t>(5, 0)));
}

TEST(ZeroCrossings, VerticalPairsCount) {
  Image L(1, 4, 1);
  L.pixels = {0.4f, 0.3f, -0.1f, -0.4f};
  EXPECT_EQ(zero_crossings(L, 0.05f), (std::vector<uint8_t>{0, 0, 1, 0}));
}

std::vector<float> brute_force_edt(const std::vector<uint8_t>& seeds, int w, int h) {
  std::vector<float> d(seeds.size(), std::numeric_limits<float>::infinity());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int sy = 0; sy < h; ++sy)
        for (int sx = 0; sx < w; ++sx)
          if (seeds[size_t(sy) * w + sx]) {
            const float dd = std::sqrt(float((x - sx) * (x - sx) + (y - sy) * (y - sy)));
            d[size_t(y) * w + x] = std::min(d[size_t(y) * w + x], dd);
          }
  return d;
}

TEST(DistanceTransform, MatchesBruteForceOnRandomSeeds) {
  int trial = 0;
  for (float density : {0.001f, 0.01f, 0.05f, 0.3f, 0.9f})
    for (auto [w, h] : {std::pair{37, 29}, std::pair{1, 17}, std::pair{19, 1}, std::pair{64, 5}}) {
      auto seeds = random_mask(w, h, density, 100 + trial++);
      if (trial % 3 == 0) seeds[size_t(w) * h / 2] = 1;
      const auto fast = distance_transform(seeds, w, h);
      const auto slow = brute_force_edt(seeds, w, h);
      for (size_t i = 0; i < fast.size(); ++i) {
        if (std::isinf(slow[i])) {
          ASSERT_TRUE(std::isinf(fast[i]));
        } else {
          ASSERT_NEAR(fast[i], slow[i], 1e-4f) << w << "x" << h << " density " << density << " i " << i;
        }
      }
    }
}

TEST(DistanceTransform, NoSeedIsInfinite) {
  const auto d = distance_transform(std::vector<uint8_t>(12, 0), 4, 3);
  for (float v : d) EXPECT_TRUE(std::isinf(v) && v > 0);
}

std::vector<uint8_t> brute_force_morph(const std::vector<uint8_t>& m, int w, int h, int r, bool erode_op) {
  std::vector<uint8_t> out(m.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool all = true, any = false;
      for (int j = -r; j <= r; ++j)
        for (int i = -r; i <= r; ++i) {
          const int X = x + i, Y = y + j;
          const bool v = X >= 0 && X < w && Y >= 0 && Y < h && m[size_t(Y) * w + X];
          all = all && v;
          any = any || v;
        }
      out[size_t(y) * w + x] = erode_op ? all : any;
    }
  return out;
}

TEST(Morphology, ErodeAndDilateMatchBruteForce) {
  int trial = 0;
  for (float density : {0.02f, 0.5f, 0.97f})
    for (auto [w, h] : {std::pair{33, 21}, std::pair{1, 9}, std::pair{8, 1}, std::pair{70, 130}})
      for (int r : {0, 1, 2, 3, 7}) {
        const auto m = random_mask(w, h, density, 500 + trial++);
        ASSERT_EQ(erode(m, w, h, r), brute_force_morph(m, w, h, r, true)) << w << "x" << h << " r " << r;
        ASSERT_EQ(dilate(m, w, h, r), brute_force_morph(m, w, h, r, false)) << w << "x" << h << " r " << r;
      }
}

TEST(Morphology, FullMaskErodesFromTheBorder) {
  const int w = 20, h = 12, r = 3;
  const auto e = erode(std::vector<uint8_t>(size_t(w) * h, 1), w, h, r);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      EXPECT_EQ(e[size_t(y) * w + x], x >= r && x < w - r && y >= r && y < h - r);
}

TEST(FastSrgb, MatchesTheExactTransferFunction) {
  float worst = 0;
  for (int i = -100; i <= 1100000; ++i) {
    const float l = float(i) / 1000000.f;
    worst = std::max(worst, std::fabs(linear_to_srgb_fast(l) - linear_to_srgb(std::clamp(l, 0.f, 1.f))));
  }
  EXPECT_LT(worst, 2e-6f);
  EXPECT_EQ(linear_to_srgb_fast(std::numeric_limits<float>::quiet_NaN()), 0.f);
  EXPECT_EQ(linear_to_srgb_fast(0.f), 0.f);
  EXPECT_NEAR(linear_to_srgb_fast(1.f), 1.f, 1e-7f);
}

TEST(FastSrgb, LumaMatchesSrgbLuma) {
  for (int c : {1, 3, 4}) {
    Image in = random_image(40, 30, c, 9 + c);
    in.pixels[0] = -0.5f;
    in.pixels[1] = 1.5f;
    const Image a = fast_srgb_luma(in), b = srgb_luma(in);
    ASSERT_EQ(a.channels, 1);
    for (size_t i = 0; i < a.pixels.size(); ++i) ASSERT_NEAR(a.pixels[i], b.pixels[i], 3e-6f);
  }
}

TEST(FastSrgb, EncodeThenLumaIsTheFastLuma) {
  for (int c : {1, 3, 4}) {
    const Image in = random_image(33, 21, c, 20 + c);
    const Image encoded = fast_srgb_encode(in);
    ASSERT_EQ(encoded.channels, c);
    for (size_t i = 0; i < in.pixels.size(); ++i) {
      if (c == 4 && i % 4 == 3) {
        ASSERT_EQ(encoded.pixels[i], in.pixels[i]);  // alpha is not encoded
      } else {
        ASSERT_NEAR(encoded.pixels[i], linear_to_srgb_fast(in.pixels[i]), 1e-6f);
      }
    }
    const Image a = rec709_luma(encoded), b = fast_srgb_luma(in);
    for (size_t i = 0; i < a.pixels.size(); ++i) ASSERT_NEAR(a.pixels[i], b.pixels[i], 1e-6f);
  }
}

TEST(Filters, SameResultForAnyThreadCount) {
  const Image in = random_image(301, 203, 3, 4);
  const Image luma = fast_srgb_luma(in);
  const auto seeds = random_mask(301, 203, 0.01f, 5);
  Image blur1, log1;
  std::vector<float> edt1;
  std::vector<uint8_t> ero1;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    blur1 = gaussian_blur(in, 4.5f);
    log1 = scale_normalized_log(luma, 1.5f);
    edt1 = distance_transform(seeds, 301, 203);
    ero1 = erode(random_mask(301, 203, 0.9f, 6), 301, 203, 4);
  }
  EXPECT_EQ(gaussian_blur(in, 4.5f).pixels, blur1.pixels);
  EXPECT_EQ(scale_normalized_log(luma, 1.5f).pixels, log1.pixels);
  EXPECT_EQ(distance_transform(seeds, 301, 203), edt1);
  EXPECT_EQ(erode(random_mask(301, 203, 0.9f, 6), 301, 203, 4), ero1);
}

}  // namespace
}  // namespace machtex
