#pragma once
// A plain float image (interleaved channels, row-major, row 0 at the top) and the colour
// conversions the whole project shares. Photos are decoded to linear light; filtering, splitting
// and blending happen in linear light; metrics read sRGB-encoded Rec. 709 luma in [0, 1].

#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <cstring>
#include <cstdint>
#include <vector>

namespace machtex {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;  // width * height * channels

  Image() = default;
  Image(int w, int h, int c, float fill = 0.f)
      : width(w), height(h), channels(c), pixels(size_t(w) * h * c, fill) {}

  bool empty() const { return pixels.empty(); }
  size_t pixel_count() const { return size_t(width) * height; }
  float* row(int y) { return pixels.data() + size_t(y) * width * channels; }
  const float* row(int y) const { return pixels.data() + size_t(y) * width * channels; }
  float& at(int x, int y, int c = 0) { return pixels[(size_t(y) * width + x) * channels + c]; }
  float at(int x, int y, int c = 0) const { return pixels[(size_t(y) * width + x) * channels + c]; }
  glm::vec3 rgb(int x, int y) const {
    const float* p = &pixels[(size_t(y) * width + x) * channels];
    return channels >= 3 ? glm::vec3(p[0], p[1], p[2]) : glm::vec3(p[0]);
  }
  void set_rgb(int x, int y, const glm::vec3& v) {
    float* p = &pixels[(size_t(y) * width + x) * channels];
    p[0] = v.x;
    if (channels >= 3) { p[1] = v.y; p[2] = v.z; }
  }
};

// IEC 61966-2-1 transfer functions, exact (not the 2.2 approximation).
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);
// linear_to_srgb of v clamped to [0, 1] (NaN -> 0): the linear segment exactly, the power
// segment from a 16385-entry table with linear interpolation; |error| < 2e-6.
float linear_to_srgb_fast(float linear);
// The same over `count` values (in place allowed).
void linear_to_srgb_fast(const float* linear, float* encoded, size_t count);
// Rec. 709 luma weights.
inline float luma709(float r, float g, float b) { return 0.2126f * r + 0.7152f * g + 0.0722f * b; }

// A mask (width * height, nonzero = set) as a grey image: 1 where set, 0 elsewhere.
Image mask_image(const std::vector<uint8_t>& mask, int width, int height);

// Linear-light RGB (or grey) image -> sRGB-encoded Rec. 709 luma in [0, 1] (inputs clamped).
Image srgb_luma(const Image& linear);

// sRGB code value (0..255) -> linear light, exact.
const float* srgb8_to_linear_table();  // 256 entries
// Linear light -> the nearest sRGB code value, exactly (values clamped to [0, 1], NaN -> 0).
inline uint8_t linear_to_srgb8(float linear);

namespace detail {
constexpr uint32_t kSrgb8LowBits = 0x39000000u;  // 2^-13: everything below rounds to code 0
extern const std::array<float, 256> kSrgb8Thresholds;
extern const std::array<uint8_t, 13u << 11> kSrgb8StartCode;
}  // namespace detail

inline uint8_t linear_to_srgb8(float l) {
  if (!(l > 0.f)) return 0;
  if (l >= 1.f) return 255;
  uint32_t bits;
  std::memcpy(&bits, &l, 4);
  if (bits < detail::kSrgb8LowBits) return 0;
  const int k = detail::kSrgb8StartCode[(bits - detail::kSrgb8LowBits) >> 12];
  return uint8_t(k + (l >= detail::kSrgb8Thresholds[size_t(k)]));
}

}  // namespace machtex
