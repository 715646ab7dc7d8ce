#pragma once
// Hashes for the geometry module's welding and duplicate detection (internal).

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <cstring>

namespace machtex::detail {

// Three 32-bit keys mixed by large primes (Teschner et al.'s spatial hash).
inline size_t hash3(uint32_t a, uint32_t b, uint32_t c) {
  return size_t(a) * 73856093u ^ size_t(b) * 19349663u ^ size_t(c) * 83492791u;
}

// A position by its exact bits (welding identical vertices; -0 and +0 differ).
struct Vec3BitsHash {
  size_t operator()(const glm::vec3& p) const {
    uint32_t b[3];
    std::memcpy(b, &p, sizeof b);
    return hash3(b[0], b[1], b[2]);
  }
};

// A triangle by its three vertex indices.
struct Index3Hash {
  size_t operator()(const std::array<uint32_t, 3>& t) const { return hash3(t[0], t[1], t[2]); }
};

}  // namespace machtex::detail
