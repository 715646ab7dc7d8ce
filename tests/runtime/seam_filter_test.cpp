// Kernels over texel images through the seam map (runtime/seam_filter.h seam_filter): taps past a
// chart border read where the surface continues, missing taps are renormalised or read at the
// centre, and a Gaussian kernel is seam_gaussian_blur.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "runtime/runtime_fixtures.h"
#include "runtime/seam_filter.h"

namespace machtex {
namespace {

// An 8 x 8 plane cut into two charts, columns 0..3 and 4..7, whose surface continues from column
// 3 into column 7 and from column 4 into column 0 (a cylinder cut open twice). With
// `with_map` false it is one chart without a seam map.
Asset cylinder(bool with_map) {
  test::PlaneAssetSpec spec;
  AssetData d = test::make_plane_asset(spec);
  if (!with_map) return Asset::from_data(d);
  test::cut_into_cylinder(&d);
  return Asset::from_data(d);
}

// Texel (i, j) holds i (one channel) or (i, j, i + j).
std::vector<float> columns(int channels) {
  std::vector<float> image(64 * size_t(channels));
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      float* p = &image[size_t(j * 8 + i) * channels];
      p[0] = float(i);
      if (channels == 3) {
        p[1] = float(j);
        p[2] = float(i + j);
      }
    }
  return image;
}

TEST(SeamFilter, TapsPastAChartBorderReadWhereTheSurfaceContinues) {
  const Asset with = cylinder(true), without = cylinder(false);
  const SeamNeighbourhood across(with.view()), plain(without.view());
  const std::vector<float> image = columns(1);
  const float box[9] = {0, 0, 0, 1.f / 3, 1.f / 3, 1.f / 3, 0, 0, 0};  // horizontal 3-tap box
  std::vector<float> a(64), p(64);
  seam_filter(across, image.data(), nullptr, 1, box, 1, MissingTaps::renormalise, a.data());
  seam_filter(plain, image.data(), nullptr, 1, box, 1, MissingTaps::renormalise, p.data());
  for (int j = 0; j < 8; ++j) {
    EXPECT_NEAR(a[size_t(j * 8 + 3)], (2.f + 3.f + 7.f) / 3.f, 1e-5f);  // column 3 reads column 7
    EXPECT_NEAR(a[size_t(j * 8 + 4)], (0.f + 4.f + 5.f) / 3.f, 1e-5f);  // column 4 reads column 0
    EXPECT_NEAR(p[size_t(j * 8 + 3)], 3.f, 1e-5f);                      // as one chart: 2, 3, 4
    EXPECT_NEAR(a[size_t(j * 8 + 1)], 1.f, 1e-5f);                      // inside a chart: as one
    // Column 0 has no crossing to its left: the two taps that exist, renormalised.
    EXPECT_NEAR(a[size_t(j * 8 + 0)], 0.5f, 1e-5f);
  }
}

TEST(SeamFilter, MissingTapsReadTheCentreForDerivativeKernels) {
  const Asset with = cylinder(true);
  const SeamNeighbourhood nb(with.view());
  std::vector<float> constant(64 * 3, 0.25f), out(64 * 3, -1.f);
  const float laplacian[9] = {0, 1, 0, 1, -4, 1, 0, 1, 0};
  seam_filter(nb, constant.data(), nullptr, 3, laplacian, 1, MissingTaps::centre, out.data());
  for (float v : out) EXPECT_NEAR(v, 0.f, 1e-6f);
  // Renormalising a zero-sum kernel scales by zero: the smoothing rule is not for derivatives.
  seam_filter(nb, constant.data(), nullptr, 3, laplacian, 1, MissingTaps::renormalise, out.data());
  for (float v : out) EXPECT_NEAR(v, 0.f, 1e-6f);
}

TEST(SeamFilter, AnIdentityKernelCopiesAndInvalidTexelsPassThrough) {
  const Asset with = cylinder(true);
  const SeamNeighbourhood nb(with.view());
  const std::vector<float> image = columns(3);
  std::vector<uint8_t> valid(64, 1);
  valid[10] = 0;
  const float one[1] = {1.f};
  std::vector<float> out(image.size());
  seam_filter(nb, image.data(), valid.data(), 3, one, 0, MissingTaps::renormalise, out.data());
  EXPECT_EQ(out, image);
  // A 5 x 5 box: the invalid texel keeps its value and is never read by its neighbours.
  std::vector<float> box(25, 1.f / 25.f), blurred(image.size());
  std::vector<float> poisoned = image;
  for (int c = 0; c < 3; ++c) poisoned[10 * 3 + c] = 1e6f;
  seam_filter(nb, poisoned.data(), valid.data(), 3, box.data(), 2, MissingTaps::renormalise, blurred.data());
  for (int c = 0; c < 3; ++c) EXPECT_EQ(blurred[10 * 3 + c], 1e6f);
  for (size_t i = 0; i < blurred.size(); ++i)
    if (i / 3 != 10) {
      EXPECT_LT(blurred[i], 100.f) << i;
    }
}

TEST(SeamFilter, AGaussianKernelIsTheSeamGaussianBlur) {
  const Asset with = cylinder(true);
  const SeamNeighbourhood nb(with.view());
  const std::vector<float> image = columns(3);
  for (float sigma : {0.7f, 1.5f}) {
    const int r = std::max(1, int(std::ceil(3.f * sigma)));
    std::vector<float> kernel(size_t(2 * r + 1) * (2 * r + 1));
    double sum = 0;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const float k = dx * dx + dy * dy <= r * r ? std::exp(-0.5f * float(dx * dx + dy * dy) / (sigma * sigma)) : 0.f;
        kernel[size_t(dy + r) * (2 * r + 1) + (dx + r)] = k;
        sum += k;
      }
    for (float& k : kernel) k = float(k / sum);
    std::vector<float> a(image.size()), b(image.size());
    seam_filter(nb, image.data(), nullptr, 3, kernel.data(), r, MissingTaps::renormalise, a.data());
    seam_gaussian_blur(nb, image.data(), nullptr, 3, sigma, b.data());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-4f) << sigma << " " << i;
  }
}

}  // namespace
}  // namespace machtex
