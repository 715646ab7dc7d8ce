// The voxel index (runtime/voxel_index.h).

#include "runtime/voxel_index.h"

#include <algorithm>
#include <string>

namespace machtex {

namespace {

// The runtime builds for plain x86-64, where __builtin_popcountll is a call into libgcc: the SWAR
// count inlines (a few instructions; the hardware's where the target has it).
inline int popcount64(uint64_t v) {
#if defined(__POPCNT__) || !defined(__x86_64__)
  return __builtin_popcountll(v);
#else
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return int((v * 0x0101010101010101ull) >> 56);
#endif
}

// (z, y, x) lexicographic order of brick coordinates.
bool brick_less(const VoxelBrick& a, const VoxelBrick& b) {
  if (a.z != b.z) return a.z < b.z;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

uint64_t brick_hash(int32_t x, int32_t y, int32_t z) {
  uint64_t h = uint64_t(uint32_t(x)) * 0x9E3779B97F4A7C15ull;
  h ^= uint64_t(uint32_t(y)) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
  h ^= uint64_t(uint32_t(z)) * 0x165667B19E3779F9ull + (h >> 32);
  return h ^ (h >> 31);
}

}  // namespace

Status validate_voxel_bricks(Span<VoxelBrick> bricks, size_t records) {
  uint64_t voxels = 0;
  for (size_t i = 0; i < bricks.size; ++i) {
    const VoxelBrick& b = bricks[i];
    const std::string at = "voxel brick " + std::to_string(i);
    for (int32_t c : {b.x, b.y, b.z})
      if (c <= -kVoxelBrickLimit || c >= kVoxelBrickLimit)
        return Status::error(at + " lies outside the grid's range (brick coordinates within +-2^27)");
    if (i > 0 && !brick_less(bricks[i - 1], b))
      return Status::error("voxel bricks are not strictly ascending by (z, y, x) at " + std::to_string(i));
    int count = 0;
    for (uint64_t word : b.occupancy) count += popcount64(word);
    if (count == 0) return Status::error(at + " holds no voxel");
    if (b.first != voxels)
      return Status::error(at + " starts at record " + std::to_string(b.first) + ", after " + std::to_string(voxels) +
                           " voxels");
    voxels += uint64_t(count);
    if (voxels > records) break;  // reported below, before any first could wrap
  }
  if (voxels != records)
    return Status::error("voxel bricks hold " + std::string(voxels > records ? "more than " : "") + std::to_string(voxels) +
                         " voxels for " + std::to_string(records) + " texel records");
  return Status::ok();
}

bool voxel_record_less(const glm::ivec3& a, const glm::ivec3& b) {
  const glm::ivec3 ba(a.x >> 3, a.y >> 3, a.z >> 3), bb(b.x >> 3, b.y >> 3, b.z >> 3);
  if (ba.z != bb.z) return ba.z < bb.z;
  if (ba.y != bb.y) return ba.y < bb.y;
  if (ba.x != bb.x) return ba.x < bb.x;
  if ((a.z & 7) != (b.z & 7)) return (a.z & 7) < (b.z & 7);
  if ((a.y & 7) != (b.y & 7)) return (a.y & 7) < (b.y & 7);
  return (a.x & 7) < (b.x & 7);
}

std::vector<VoxelBrick> build_voxel_bricks(const std::vector<glm::ivec3>& voxels) {
  std::vector<VoxelBrick> bricks;
  for (size_t r = 0; r < voxels.size(); ++r) {
    const glm::ivec3 v = voxels[r];
    const int32_t bx = v.x >> 3, by = v.y >> 3, bz = v.z >> 3;
    if (bricks.empty() || bricks.back().x != bx || bricks.back().y != by || bricks.back().z != bz) {
      VoxelBrick b{};
      b.x = bx, b.y = by, b.z = bz;
      b.first = uint32_t(r);
      bricks.push_back(b);
    }
    bricks.back().occupancy[v.z & 7] |= uint64_t(1) << ((v.x & 7) + 8 * (v.y & 7));
  }
  return bricks;
}

VoxelIndex::VoxelIndex(Span<VoxelBrick> bricks) : bricks_(bricks) {
  size_t size = 1;
  while (size < 2 * bricks.size) size <<= 1;
  slots_.assign(size, 0u);
  for (size_t i = 0; i < bricks.size; ++i) {
    const VoxelBrick& b = bricks[i];
    size_t s = size_t(brick_hash(b.x, b.y, b.z)) & (size - 1);
    while (slots_[s] != 0u) s = (s + 1) & (size - 1);
    slots_[s] = uint32_t(i + 1);
  }
  word_rank_.resize(8 * bricks.size);
  for (size_t i = 0; i < bricks.size; ++i) {
    uint16_t before = 0;
    for (int w = 0; w < 8; ++w) {
      word_rank_[8 * i + size_t(w)] = before;
      before = uint16_t(before + popcount64(bricks[i].occupancy[w]));
    }
  }
  if (bricks.size) {
    const VoxelBrick& last = bricks[bricks.size - 1];
    voxels_ = last.first;
    for (uint64_t word : last.occupancy) voxels_ += size_t(popcount64(word));
  }
}

int64_t VoxelIndex::brick_of(const glm::ivec3& b) const {
  if (slots_.empty()) return -1;
  const size_t mask = slots_.size() - 1;
  for (size_t s = size_t(brick_hash(b.x, b.y, b.z)) & mask;; s = (s + 1) & mask) {
    const uint32_t slot = slots_[s];
    if (slot == 0u) return -1;
    const VoxelBrick& k = bricks_[slot - 1];
    if (k.x == b.x && k.y == b.y && k.z == b.z) return int64_t(slot - 1);
  }
}

inline int64_t VoxelIndex::record_in(int64_t brick, const glm::ivec3& v) const {
  if (brick < 0) return -1;
  const VoxelBrick& b = bricks_[size_t(brick)];
  const int word = v.z & 7, bit = (v.x & 7) + 8 * (v.y & 7);
  const uint64_t bits = b.occupancy[word];
  if (!((bits >> bit) & 1u)) return -1;
  return int64_t(b.first) + word_rank_[8 * size_t(brick) + size_t(word)] +
         popcount64(bits & ((uint64_t(1) << bit) - 1));
}

int64_t VoxelIndex::find(const glm::ivec3& v) const {
  return record_in(brick_of(glm::ivec3(v.x >> 3, v.y >> 3, v.z >> 3)), v);  // arithmetic shifts: floor
}

void VoxelIndex::find_cube(const glm::ivec3& lo, int64_t out[8], BrickCache* cache) const {
  const glm::ivec3 b0(lo.x >> 3, lo.y >> 3, lo.z >> 3), b1((lo.x + 1) >> 3, (lo.y + 1) >> 3, (lo.z + 1) >> 3);
  // Per (sx, sy, sz) in {0, 1}^3, the brick at b0 or b1 on each axis: looked up once per
  // distinct brick (an axis where b1 is b0 takes the entry with that bit clear, already found).
  const int differs = int(b1.x != b0.x) | int(b1.y != b0.y) << 1 | int(b1.z != b0.z) << 2;
  auto lookup = [&](const glm::ivec3& b) {  // through the cache when there is one
    if (!cache) return brick_of(b);
    const uint32_t slot = (uint32_t(b.x) ^ (uint32_t(b.y) << 1) ^ (uint32_t(b.z) << 2)) & 3u;
    if (cache->coord[slot] != b) cache->coord[slot] = b, cache->brick[slot] = brick_of(b);
    return cache->brick[slot];
  };
  if (differs == 0) {  // all eight in one brick (7 in 8 per axis): two of its occupancy words
    const int64_t i = lookup(b0);
    if (i < 0) {
      for (int k = 0; k < 8; ++k) out[k] = -1;
      return;
    }
    const VoxelBrick& b = bricks_[size_t(i)];
    const int bit = (lo.x & 7) + 8 * (lo.y & 7);
    for (int dz = 0; dz < 2; ++dz) {
      const int word = (lo.z & 7) + dz;
      const uint64_t bits = b.occupancy[word];
      const int64_t first = int64_t(b.first) + word_rank_[8 * size_t(i) + size_t(word)];
      for (int k = 0; k < 4; ++k) {
        const int at = bit + (k & 1) + 8 * (k >> 1);
        out[4 * dz + k] = (bits >> at) & 1u ? first + popcount64(bits & ((uint64_t(1) << at) - 1)) : -1;
      }
    }
    return;
  }
  int64_t brick[8];
  for (int k = 0; k < 8; ++k) {
    if ((k & differs) != k) {
      brick[k] = brick[k & differs];
      continue;
    }
    brick[k] = lookup(glm::ivec3(k & 1 ? b1.x : b0.x, k & 2 ? b1.y : b0.y, k & 4 ? b1.z : b0.z));
  }
  for (int k = 0; k < 8; ++k) {
    const glm::ivec3 v = lo + glm::ivec3(k & 1, (k >> 1) & 1, k >> 2);
    const int sx = (v.x >> 3) != b0.x, sy = (v.y >> 3) != b0.y, sz = (v.z >> 3) != b0.z;
    out[k] = record_in(brick[sx + 2 * sy + 4 * sz], v);
  }
}

glm::ivec3 VoxelIndex::voxel(size_t record) const {
  // The last brick whose first record is at or before the record.
  const VoxelBrick* b = std::upper_bound(bricks_.begin(), bricks_.end(), record,
                                         [](size_t r, const VoxelBrick& k) { return r < k.first; }) - 1;
  size_t rank = record - b->first;
  int word = 0;
  for (; word < 8; ++word) {
    const size_t n = size_t(popcount64(b->occupancy[word]));
    if (rank < n) break;
    rank -= n;
  }
  uint64_t bits = b->occupancy[word];
  for (; rank > 0; --rank) bits &= bits - 1;  // drop the lower set bits
  const int bit = __builtin_ctzll(bits);
  return glm::ivec3(8 * b->x + (bit & 7), 8 * b->y + (bit >> 3), 8 * b->z + word);
}

void VoxelIndex::neighbours(const glm::ivec3& v, int64_t out[26]) const {
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) out[n++] = find(v + glm::ivec3(dx, dy, dz));
}

}  // namespace machtex
