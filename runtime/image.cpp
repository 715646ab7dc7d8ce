#include "runtime/image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "runtime/check.h"

namespace machtex {

float srgb_to_linear(float e) {
  if (e <= 0.04045f) return e / 12.92f;
  return std::pow((e + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float l) {
  if (l <= 0.0031308f) return 12.92f * l;
  return 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

namespace {
// The power segment of the sRGB curve tabulated on a uniform grid over [0, 1] (also below the
// knee, where it is not used, so no cell straddles the change of formula) and interpolated
// linearly: |error| < 2e-6, largest just above the knee where the curvature is. The linear
// segment is computed directly.
constexpr int kSrgbTableSize = 16384;
constexpr float kSrgbKnee = 0.0031308f;
const float* srgb_power_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(kSrgbTableSize + 2);
    for (int i = 0; i <= kSrgbTableSize; ++i)
      t[size_t(i)] = float(1.055 * std::pow(double(i) / kSrgbTableSize, 1.0 / 2.4) - 0.055);
    t[kSrgbTableSize + 1] = t[kSrgbTableSize];  // v == 1 reads one past the last cell
    return t;
  }();
  return table.data();
}
}  // namespace

float linear_to_srgb_fast(float linear) {
  static const float* table = srgb_power_table();
  const float v = linear > 0.f ? (linear < 1.f ? linear : 1.f) : 0.f;  // NaN -> 0
  const float pos = v * float(kSrgbTableSize);
  const int i = int(pos);
  const float f = pos - float(i);
  const float power = table[i] + f * (table[i + 1] - table[i]);
  return v <= kSrgbKnee ? 12.92f * v : power;
}

void linear_to_srgb_fast(const float* linear, float* encoded, size_t count) {
  for (size_t i = 0; i < count; ++i) encoded[i] = linear_to_srgb_fast(linear[i]);
}

Image mask_image(const std::vector<uint8_t>& mask, int width, int height) {
  MACHTEX_CHECK(mask.size() == size_t(width) * size_t(height));
  Image image(width, height, 1);
  for (size_t i = 0; i < mask.size(); ++i) image.pixels[i] = mask[i] ? 1.f : 0.f;
  return image;
}

Image srgb_luma(const Image& linear) {
  Image out(linear.width, linear.height, 1);
  const size_t n = linear.pixel_count();
  const int c = linear.channels;
  for (size_t i = 0; i < n; ++i) {
    const float* p = &linear.pixels[i * c];
    out.pixels[i] = c >= 3 ? luma709(linear_to_srgb_fast(p[0]), linear_to_srgb_fast(p[1]), linear_to_srgb_fast(p[2]))
                           : linear_to_srgb_fast(p[0]);
  }
  return out;
}

const float* srgb8_to_linear_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = srgb_to_linear(i / 255.f);
    return t;
  }();
  return table.data();
}

namespace detail {
// Decision thresholds between consecutive code values, in linear light: code k is chosen for
// linear values in [threshold[k-1], threshold[k]). Exact rounding of linear_to_srgb(l) * 255.
const std::array<float, 256> kSrgb8Thresholds = [] {
  std::array<float, 256> th{};
  for (int k = 0; k < 255; ++k) th[size_t(k)] = srgb_to_linear((k + 0.5f) / 255.f);
  th[255] = 2.f;
  return th;
}();
// Bins of the top 11 mantissa bits per exponent from 2^-13 to 1: each is narrow enough
// (relative width 2^-11) to contain at most one decision threshold, so the code at the bin's
// start plus one comparison is exact.
const std::array<uint8_t, 13u << 11> kSrgb8StartCode = [] {
  std::array<uint8_t, 13u << 11> t{};
  for (uint32_t i = 0; i < t.size(); ++i) {
    const uint32_t b = kSrgb8LowBits + (i << 12);
    float v;
    std::memcpy(&v, &b, 4);
    int k = 0;
    while (k < 255 && v >= kSrgb8Thresholds[size_t(k)]) ++k;
    t[i] = uint8_t(k);
  }
  return t;
}();
}  // namespace detail

}  // namespace machtex
