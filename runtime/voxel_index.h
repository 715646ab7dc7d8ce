#pragma once
// The voxel index of a volume asset (runtime/ASSET_FORMAT.md "Volume assets", chunks VOXG and
// VOXB). A volume asset's texel records are the voxels of a sparse grid that the proxy's surface
// passes through, instead of the texels of an atlas: record r is voxel voxel(r), and its texel is
// r itself (the records laid out in rows of kVolumeRowTexels, so that every per-texel image of the
// runtime, a ViewTexture among them, holds one entry per voxel). The index finds the record of a
// voxel and the records around it (the 26 neighbours that the seam strategies and the hole fill
// read instead of an atlas's neighbours and its seam map) with the standard library alone.
//
// The grid is cut into bricks of 8 x 8 x 8 voxels; the file holds, per brick that holds a voxel,
// its coordinates, the record of its first voxel and a 512-bit occupancy mask, the bricks strictly
// ascending by (z, y, x): 80 bytes per brick, 1.1 bytes per voxel on a sphere of radius 60 voxels (the types:
// runtime/asset.h VoxelGrid, VoxelBrick).

#include <glm/glm.hpp>

#include <cstddef>
#include <climits>
#include <cstdint>
#include <vector>

#include "runtime/asset.h"
#include "runtime/status.h"

namespace machtex {

// A brick table for `records` texel records, checked: no empty brick, strictly ascending by
// (z, y, x), coordinates within kVoxelBrickLimit, each brick's first record the count of the
// voxels before it, and as many voxels as records. One line naming the first problem.
Status validate_voxel_bricks(Span<VoxelBrick> bricks, size_t records);

// True when voxel a comes before voxel b in a volume asset's record order: by brick (z, y, x),
// then within the brick by z, y, x.
bool voxel_record_less(const glm::ivec3& a, const glm::ivec3& b);
// The brick table of `voxels`, given in record order (voxel_record_less, each once): record r is
// voxels[r]. Coordinates must lie within 8 * kVoxelBrickLimit; the result passes
// validate_voxel_bricks.
std::vector<VoxelBrick> build_voxel_bricks(const std::vector<glm::ivec3>& voxels);

// Lookups over a validated brick table (it must outlive the index). Built in O(bricks).
class VoxelIndex {
 public:
  VoxelIndex() = default;
  explicit VoxelIndex(Span<VoxelBrick> bricks);

  // The record of voxel v, or -1 where the grid has none.
  int64_t find(const glm::ivec3& v) const;
  // The voxel of record r (r < voxel_count()).
  glm::ivec3 voxel(size_t record) const;
  // The records of v's 26 neighbours (-1 where none), dz, then dy, then dx ascending over
  // -1..1, (0, 0, 0) left out.
  void neighbours(const glm::ivec3& v, int64_t out[26]) const;
  // The records of the 2 x 2 x 2 voxels lo + (dx, dy, dz), dx, dy, dz in {0, 1}, at out[dx + 2 dy
  // + 4 dz] (-1 where none): what find() gives each, with one hash probe per brick they touch
  // (a trilinear lookup's eight).
  // `cache` (optional, one per thread) remembers the last bricks looked up: coherent lookups, a
  // render's neighbouring pixels, probe the hash once per brick they enter.
  struct BrickCache {
    glm::ivec3 coord[4];
    int64_t brick[4];
    BrickCache() {
      for (int i = 0; i < 4; ++i) coord[i] = glm::ivec3(INT32_MIN), brick[i] = -1;
    }
  };
  void find_cube(const glm::ivec3& lo, int64_t out[8], BrickCache* cache = nullptr) const;

  size_t brick_count() const { return bricks_.size; }
  size_t voxel_count() const { return voxels_; }
  // Bytes the index holds besides the brick table (its hash of the bricks, each brick's word ranks).
  size_t bytes() const { return slots_.size() * sizeof(uint32_t) + word_rank_.size() * sizeof(uint16_t); }

 private:
  int64_t brick_of(const glm::ivec3& b) const;  // index into bricks_, -1 none
  // The record of voxel (x, y, z) & 7 of brick i (-1 when it holds none).
  int64_t record_in(int64_t brick, const glm::ivec3& v) const;
  Span<VoxelBrick> bricks_;
  std::vector<uint16_t> word_rank_;  // per brick, 8: the voxels in its occupancy words before each
  size_t voxels_ = 0;
  std::vector<uint32_t> slots_;  // open addressing over brick coordinates: brick index + 1, 0 empty
};

}  // namespace machtex
