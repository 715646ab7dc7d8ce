// The metrics of docs/method.md "The Mach band metric": the Mach band count, spurious / missing bands
// and F1 on synthetic edges (single, shifted and doubled), PSNR, SSIM against a brute force,
// popping and percentiles.

#include "bake/eval/metrics.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "bake/image_filters.h"

namespace machtex {
namespace {

// Linear-light grey image with a vertical step between columns at-1 and at.
Image step(int w, int h, int at, float left = 0.1f, float right = 0.8f) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.set_rgb(x, y, glm::vec3(x < at ? left : right));
  return img;
}

Image average(const Image& a, const Image& b) {
  Image out = a;
  for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = 0.5f * (a.pixels[i] + b.pixels[i]);
  return out;
}

MachBands bands_of(const Image& linear, const std::vector<uint8_t>& mask = {}) {
  return mach_bands(srgb_luma(linear), mask);
}

TEST(MachBands, FrozenDefaults) {
  const MachBandOptions o;
  EXPECT_EQ(o.sigma, 1.5f);
  EXPECT_EQ(o.threshold, 0.02f);
  EXPECT_EQ(o.match_radius, 2.f);
  EXPECT_EQ(mach_erosion_radius(o), 6);
}

TEST(MachBands, NoneOnFlatOrRampImages) {
  EXPECT_EQ(bands_of(Image(64, 48, 3, 0.5f)).count, 0u);
  EXPECT_EQ(bands_of(Image(64, 48, 3, 0.f)).count, 0u);
  Image linear_ramp(96, 48, 3), srgb_ramp(96, 48, 3);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 96; ++x) {
      linear_ramp.set_rgb(x, y, glm::vec3(x / 95.f));
      srgb_ramp.set_rgb(x, y, glm::vec3(srgb_to_linear(0.05f + 0.9f * (x + y) / 142.f)));
    }
  EXPECT_EQ(bands_of(linear_ramp).count, 0u);
  EXPECT_EQ(bands_of(srgb_ramp).count, 0u);
  const MachBands flat = bands_of(Image(64, 48, 3, 0.5f));
  EXPECT_EQ(flat.edge_energy, 0.0);
}

TEST(MachBands, OnePixelPerLineAlongAStep) {
  const int w = 80, h = 60, at = 40;
  const MachBands m = bands_of(step(w, h, at));
  const int r = mach_erosion_radius({});
  // Every line inside the eroded frame crosses the step once, and a pixel counts once.
  EXPECT_EQ(m.count, size_t(h - 2 * r));
  EXPECT_EQ(m.eroded_count, size_t(w - 2 * r) * size_t(h - 2 * r));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (m.bands[size_t(y) * w + x]) {
        EXPECT_TRUE(x == at - 1 || x == at) << x;
        EXPECT_TRUE(y >= r && y < h - r) << y;
      }
  EXPECT_GT(m.edge_energy, 0.0);
}

TEST(MachBands, CountedOnlyInsideTheErodedMask) {
  const int w = 80, h = 60;
  const Image img = step(w, h, 40);
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  // A mask that covers the step only within the erosion radius: nothing counts.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 44; ++x) mask[size_t(y) * w + x] = 255;
  EXPECT_EQ(bands_of(img, mask).count, 0u);
  // Wide enough on both sides: the rows of the eroded mask count.
  for (int y = 10; y < 30; ++y)
    for (int x = 0; x < 60; ++x) mask[size_t(y) * w + x] = 1;
  const MachBands m = bands_of(img, mask);
  EXPECT_EQ(m.count, size_t(20 - 2 * mach_erosion_radius({})));
}

TEST(CompareMachBands, AnImageAgainstItself) {
  const Image img = step(80, 60, 37);
  const MachBands a = bands_of(img);
  const MachComparison c = compare_mach_bands(a, a);
  EXPECT_GT(c.count, 0u);
  EXPECT_EQ(c.spurious, 0u);
  EXPECT_EQ(c.missing, 0u);
  EXPECT_EQ(c.f1, 1.0);
  EXPECT_EQ(c.edge_fidelity, 1.0);
  EXPECT_TRUE(std::isinf(psnr(img, img, {})));
  EXPECT_NEAR(ssim(srgb_luma(img), srgb_luma(img), a.eroded), 1.0, 1e-12);
}

TEST(CompareMachBands, AShiftedCopyHasSpuriousAndMissingBands) {
  const MachBands truth = bands_of(step(80, 60, 40));
  const MachComparison far = compare_mach_bands(bands_of(step(80, 60, 45)), truth);
  EXPECT_EQ(far.spurious, far.count);
  EXPECT_EQ(far.missing, far.truth_count);
  EXPECT_EQ(far.f1, 0.0);
  // Within the match radius (2 px Chebyshev) a shift is no error.
  const MachComparison near = compare_mach_bands(bands_of(step(80, 60, 41)), truth);
  EXPECT_EQ(near.spurious, 0u);
  EXPECT_EQ(near.missing, 0u);
  EXPECT_EQ(near.f1, 1.0);
}

TEST(CompareMachBands, ADoubledEdgeIsSpurious) {
  // What linear blending of two misregistered photos does: each edge twice at half contrast.
  const Image truth_img = step(96, 60, 48);
  const Image doubled = average(step(96, 60, 44), step(96, 60, 52));
  const MachBands truth = bands_of(truth_img);
  const MachBands render = bands_of(doubled);
  const MachComparison c = compare_mach_bands(render, truth);
  EXPECT_GT(c.count, 0u);
  EXPECT_GT(c.spurious, 0u);
  EXPECT_LT(c.precision, 1.0);
  EXPECT_LT(c.f1, 1.0);
  // A ghost keeps the edge energy near the truth's while a blur loses it.
  Image blurred = gaussian_blur(truth_img, 3.f);
  const MachComparison b = compare_mach_bands(bands_of(blurred), truth);
  EXPECT_LT(b.edge_fidelity, 0.6);
  EXPECT_GT(c.edge_fidelity, b.edge_fidelity);
}

TEST(CompareMachBands, EmptySetConventions) {
  const MachBands flat = bands_of(Image(80, 60, 3, 0.4f));
  const MachBands edge = bands_of(step(80, 60, 40));
  const MachComparison both_flat = compare_mach_bands(flat, flat);
  EXPECT_EQ(both_flat.precision, 1.0);
  EXPECT_EQ(both_flat.recall, 1.0);
  EXPECT_EQ(both_flat.f1, 1.0);
  EXPECT_EQ(both_flat.edge_fidelity, 1.0);
  const MachComparison blurred_away = compare_mach_bands(flat, edge);
  EXPECT_EQ(blurred_away.precision, 1.0);
  EXPECT_EQ(blurred_away.recall, 0.0);
  EXPECT_EQ(blurred_away.f1, 0.0);
  EXPECT_EQ(blurred_away.missing, edge.count);
  EXPECT_EQ(blurred_away.edge_fidelity, 0.0);
  const MachComparison invented = compare_mach_bands(edge, flat);
  EXPECT_EQ(invented.precision, 0.0);
  EXPECT_EQ(invented.recall, 1.0);
  EXPECT_EQ(invented.f1, 0.0);
  EXPECT_TRUE(std::isinf(invented.edge_fidelity));
}

TEST(Psnr, HandValues) {
  // Constant sRGB difference 0.1 in every channel: MSE 0.01, 20 dB.
  Image a(32, 16, 3, srgb_to_linear(0.5f)), b(32, 16, 3, srgb_to_linear(0.6f));
  EXPECT_NEAR(psnr(a, b, {}), 20.0, 1e-3);
  EXPECT_NEAR(psnr(b, a, {}), 20.0, 1e-3);
  // Differences outside the mask do not count; half the pixels differ by 0.1 -> MSE 0.005.
  Image c = a;
  std::vector<uint8_t> mask(32 * 16, 0);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      c.set_rgb(x, y, glm::vec3(srgb_to_linear(0.6f)));
      mask[size_t(y) * 32 + x + 16] = 1;
    }
  EXPECT_TRUE(std::isinf(psnr(a, c, mask)));
  EXPECT_NEAR(psnr(a, c, {}), 10 * std::log10(1 / 0.005), 1e-3);
  // Grey images; and a mask with no pixel.
  Image ga(8, 8, 1, srgb_to_linear(0.2f)), gb(8, 8, 1, srgb_to_linear(0.25f));
  EXPECT_NEAR(psnr(ga, gb, {}), 10 * std::log10(1 / 0.0025), 1e-3);
  EXPECT_TRUE(std::isnan(psnr(ga, gb, std::vector<uint8_t>(64, 0))));
  // On pre-encoded images: the same figure.
  EXPECT_NEAR(psnr_srgb(fast_srgb_encode(a), fast_srgb_encode(c), {}), psnr(a, c, {}), 1e-9);
  EXPECT_TRUE(std::isinf(psnr_srgb(fast_srgb_encode(a), fast_srgb_encode(c), mask)));
}

// Direct SSIM: per pixel, the 11x11 Gaussian window (clamped borders), Wang et al.'s formula.
double brute_force_ssim(const Image& a, const Image& b, const std::vector<uint8_t>& mask) {
  double k[11], sum = 0;
  for (int i = -5; i <= 5; ++i) sum += k[i + 5] = std::exp(-i * i / (2 * 1.5 * 1.5));
  for (double& v : k) v /= sum;
  const double C1 = 1e-4, C2 = 9e-4;
  double total = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (!mask.empty() && !mask[size_t(y) * a.width + x]) continue;
      double ma = 0, mb = 0, aa = 0, bb = 0, ab = 0;
      for (int j = -5; j <= 5; ++j)
        for (int i = -5; i <= 5; ++i) {
          const int X = std::clamp(x + i, 0, a.width - 1), Y = std::clamp(y + j, 0, a.height - 1);
          const double w = k[i + 5] * k[j + 5], va = a.at(X, Y), vb = b.at(X, Y);
          ma += w * va;
          mb += w * vb;
          aa += w * va * va;
          bb += w * vb * vb;
          ab += w * va * vb;
        }
      const double sa = aa - ma * ma, sb = bb - mb * mb, sab = ab - ma * mb;
      total += (2 * ma * mb + C1) * (2 * sab + C2) / ((ma * ma + mb * mb + C1) * (sa + sb + C2));
      ++n;
    }
  return total / n;
}

TEST(Ssim, MatchesBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int trial = 0; trial < 4; ++trial) {
    const int w = 37 + trial * 5, h = 29 + trial * 3;
    Image a(w, h, 1), b(w, h, 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        a.at(x, y) = (x > w / 2 ? 0.7f : 0.2f) + 0.1f * u(rng);
        b.at(x, y) = std::clamp(a.at(x, y) + 0.15f * (u(rng) - 0.5f) + (trial == 3 ? 0.1f : 0.f), 0.f, 1.f);
      }
    std::vector<uint8_t> mask(size_t(w) * h);
    for (auto& m : mask) m = u(rng) < 0.6f;
    if (trial == 0) mask.clear();
    EXPECT_NEAR(ssim(a, b, mask), brute_force_ssim(a, b, mask), 1e-5);
    EXPECT_NEAR(ssim(a, b, mask), ssim(b, a, mask), 1e-12);
    EXPECT_LT(ssim(a, b, mask), 0.99);
    EXPECT_NEAR(ssim(a, a, mask), 1.0, 1e-12);
  }
  EXPECT_TRUE(std::isnan(ssim(Image(4, 4, 1), Image(4, 4, 1), std::vector<uint8_t>(16, 0))));
}

TEST(Popping, ZeroForIdenticalTexturesAndTheRightFractionForAKnownChange) {
  const size_t n = 1000;
  std::vector<float> a(n, 0.5f);
  std::vector<uint8_t> seen(n, 0);
  for (size_t i = 0; i < 800; ++i) seen[i] = 1;
  PoppingMeter meter;
  meter.add_view(a, seen);
  meter.add_view(a, seen);
  std::vector<float> b = a;
  for (size_t i = 0; i < 200; ++i) b[i] += 0.2f;        // seen, popped
  for (size_t i = 200; i < 300; ++i) b[i] += 0.05f;     // seen, a small change
  for (size_t i = 300; i < 400; ++i) b[i] -= 0.09f;     // seen, just under the threshold
  for (size_t i = 800; i < 900; ++i) b[i] += 0.5f;      // never seen
  meter.add_view(b, seen);
  const Popping p = meter.result();
  ASSERT_EQ(p.fractions.size(), 2u);
  EXPECT_EQ(p.fractions[0], 0.0);
  EXPECT_NEAR(p.fractions[1], 200.0 / 800.0, 1e-12);
  EXPECT_NEAR(p.mean, 0.125, 1e-12);
  EXPECT_NEAR(p.percentile_95, percentile({0.0, 0.25}, 95), 1e-12);
  // An empty `seen` means every texel.
  PoppingMeter all;
  all.add_view(a, {});
  all.add_view(b, {});
  EXPECT_NEAR(all.result().fractions[0], 300.0 / 1000.0, 1e-12);
  // Fewer than two views: nothing to report.
  PoppingMeter one;
  one.add_view(a, seen);
  EXPECT_TRUE(one.result().fractions.empty());
  EXPECT_EQ(one.result().percentile_95, 0.0);
}

TEST(Percentile, HandValues) {
  EXPECT_EQ(percentile({}, 50), 0.0);
  EXPECT_EQ(percentile({7}, 95), 7.0);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 50), 2.5);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 100), 4.0);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 95), 3.85);
  EXPECT_DOUBLE_EQ(percentile({0, 10}, 25), 2.5);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3}, 150), 3.0);
}

TEST(MeasureFrame, EqualsTheSeparateMetrics) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const int w = 120, h = 90;
  Image truth = step(w, h, 60), render = average(step(w, h, 56), step(w, h, 64));
  for (float& v : render.pixels) v = std::clamp(v + 0.03f * (u(rng) - 0.5f), 0.f, 1.f);
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  for (int y = 5; y < h - 3; ++y)
    for (int x = 10; x < w - 4; ++x) mask[size_t(y) * w + x] = 1;
  for (const auto& m : {mask, std::vector<uint8_t>{}}) {
    const TruthFrame t = prepare_truth_frame(truth, m);
    const FrameMetrics f = measure_frame(render, t);
    const Image lr = fast_srgb_luma(render), lt = fast_srgb_luma(truth);
    const MachBands mr = mach_bands(lr, m), mt = mach_bands(lt, m);
    const MachComparison c = compare_mach_bands(mr, mt);
    EXPECT_EQ(t.luma.pixels, lt.pixels);
    EXPECT_EQ(f.render.bands, mr.bands);
    EXPECT_EQ(f.render.count, mr.count);
    EXPECT_EQ(f.mach.spurious, c.spurious);
    EXPECT_EQ(f.mach.missing, c.missing);
    EXPECT_EQ(f.mach.f1, c.f1);
    EXPECT_EQ(f.mach.edge_fidelity, c.edge_fidelity);
    EXPECT_GT(f.mach.spurious, 0u);
    EXPECT_DOUBLE_EQ(f.psnr, psnr(render, truth, m));
    EXPECT_DOUBLE_EQ(f.ssim, ssim(lr, lt, mt.eroded));
    // And a render identical to the truth.
    const FrameMetrics same = measure_frame(truth, t);
    EXPECT_TRUE(std::isinf(same.psnr));
    EXPECT_EQ(same.ssim, 1.0);
    EXPECT_EQ(same.mach.f1, 1.0);
  }
}

TEST(Metrics, SameResultForAnyThreadCount) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Image a = average(step(333, 211, 100), step(333, 211, 180)), b = step(333, 211, 140);
  for (float& v : a.pixels) v = std::clamp(v + 0.02f * u(rng), 0.f, 1.f);
  const Image la = srgb_luma(a), lb = srgb_luma(b);
  MachBands m1;
  MachComparison c1;
  double s1, p1;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    m1 = mach_bands(la, {});
    c1 = compare_mach_bands(m1, mach_bands(lb, {}));
    s1 = ssim(la, lb, m1.eroded);
    p1 = psnr(a, b, {});
  }
  const MachBands m2 = mach_bands(la, {});
  const MachComparison c2 = compare_mach_bands(m2, mach_bands(lb, {}));
  EXPECT_EQ(m1.bands, m2.bands);
  EXPECT_EQ(m1.edge_energy, m2.edge_energy);
  EXPECT_EQ(c1.f1, c2.f1);
  EXPECT_EQ(c1.spurious, c2.spurious);
  EXPECT_EQ(s1, ssim(la, lb, m2.eroded));
  EXPECT_EQ(p1, psnr(a, b, {}));
}

}  // namespace
}  // namespace machtex
