#pragma once
// Encoding and decoding of (t_n, t_m) samples in the asset's encodings (runtime/asset.h,
// ASSET_FORMAT.md). srgb8 stores t = t_n + t_m exactly to 8-bit sRGB precision: t_n is stored as
// sRGB code values and t_m as the code difference to the full sample, so that
// code(t) = t_n8 + t_m8. When |code(t) - code(t_n)| exceeds 127 the difference is clamped and
// t_n8 is moved instead, keeping t exact at the cost of t_n (only at the strongest edges).

#include <glm/glm.hpp>

#include <cstdint>

#include "runtime/asset.h"
#include "runtime/image.h"

namespace machtex {

// Linear-light t_n and t_m (t = t_n + t_m) -> Sample8 colour fields.
inline void encode_srgb8(const float t_n[3], const float t_m[3], uint8_t out_t_n[3], int8_t out_t_m[3]) {
  for (int c = 0; c < 3; ++c) {
    const int full = linear_to_srgb8(t_n[c] + t_m[c]);
    const int base = linear_to_srgb8(t_n[c]);
    int diff = full - base;
    diff = diff > 127 ? 127 : (diff < -127 ? -127 : diff);
    out_t_n[c] = uint8_t(full - diff);
    out_t_m[c] = int8_t(diff);
  }
}

// Sample8 -> linear-light t_n and t_m. Valid for every Sample8 the reader accepts
// (t_n + t_m in 0..255).
inline void decode_srgb8(const Sample8& s, glm::vec3* t_n, glm::vec3* t_m) {
  const float* lut = srgb8_to_linear_table();
  for (int c = 0; c < 3; ++c) {
    const float base = lut[s.t_n[c]];
    (*t_n)[c] = base;
    (*t_m)[c] = lut[int(s.t_n[c]) + int(s.t_m[c])] - base;
  }
}

inline void encode_half(const float t_n[3], const float t_m[3], uint16_t out_t_n[3], uint16_t out_t_m[3]) {
  for (int c = 0; c < 3; ++c) {
    out_t_n[c] = float_to_half(t_n[c]);
    out_t_m[c] = float_to_half(t_m[c]);
  }
}

inline void decode_half(const SampleHalf& s, glm::vec3* t_n, glm::vec3* t_m) {
  for (int c = 0; c < 3; ++c) {
    (*t_n)[c] = half_to_float(s.t_n[c]);
    (*t_m)[c] = half_to_float(s.t_m[c]);
  }
}

}  // namespace machtex
