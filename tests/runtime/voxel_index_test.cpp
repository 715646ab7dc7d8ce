// The voxel index of volume assets (runtime/voxel_index.h) and their chunks VOXG and VOXB
// (ASSET_FORMAT.md "Volume assets"): on a sphere shell of voxels the index finds every voxel's
// record and back, answers the 26 neighbours as a brute-force search does and holds a few bytes
// per voxel; a volume asset round-trips through the file; every corrupt brick table or
// layout is refused with one line.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <set>
#include <tuple>
#include <vector>

#include "runtime/asset.h"
#include "runtime/voxel_index.h"
#include "runtime_fixtures.h"

namespace machtex {
namespace {

using Voxel = std::tuple<int, int, int>;  // (z, y, x)
using test::bricks_of;
using test::sphere_shell;
using test::volume_asset;

TEST(VoxelIndex, FindsEveryVoxelsRecordAndBack) {
  std::vector<glm::ivec3> order;
  const std::vector<VoxelBrick> bricks = bricks_of(sphere_shell(20.f, glm::vec3(-3.f, 5.f, 11.f)), &order);
  ASSERT_TRUE(validate_voxel_bricks({bricks.data(), bricks.size()}, order.size()));
  const VoxelIndex index({bricks.data(), bricks.size()});
  ASSERT_EQ(index.voxel_count(), order.size());
  ASSERT_GT(order.size(), 4000u);
  for (size_t r = 0; r < order.size(); ++r) {
    ASSERT_EQ(index.voxel(r), order[r]) << r;
    ASSERT_EQ(index.find(order[r]), int64_t(r)) << r;
  }
  EXPECT_EQ(index.find(glm::ivec3(-3, 5, 11)), -1);          // the centre: inside, not on the surface
  EXPECT_EQ(index.find(glm::ivec3(1000, -1000, 7)), -1);     // no brick there
  EXPECT_EQ(index.find(order[0] - glm::ivec3(0, 0, 40)), -1);
}

TEST(VoxelIndex, TheNeighboursAreABruteForceSearchs) {
  std::vector<glm::ivec3> order;
  const std::vector<VoxelBrick> bricks = bricks_of(sphere_shell(9.5f, glm::vec3(0.3f, -0.2f, 0.1f)), &order);
  const VoxelIndex index({bricks.data(), bricks.size()});
  std::set<Voxel> members;
  for (const glm::ivec3& v : order) members.insert({v.z, v.y, v.x});
  size_t found = 0;
  for (size_t r = 0; r < order.size(); r += 3) {
    int64_t got[26];
    index.neighbours(order[r], got);
    int n = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          const glm::ivec3 q = order[r] + glm::ivec3(dx, dy, dz);
          const bool member = members.count({q.z, q.y, q.x}) > 0;
          ASSERT_EQ(got[n] >= 0, member) << r << " " << n;
          if (member) {
            EXPECT_EQ(order[size_t(got[n])], q);
            ++found;
          }
          ++n;
        }
  }
  EXPECT_GT(found, order.size());  // a surface voxel has several neighbours on the surface
}

TEST(VoxelIndex, ACubesLookupIsItsEightFinds) {
  const std::vector<glm::ivec3> shell = test::sphere_shell(13.f, glm::vec3(-3.7f, 5.2f, -9.1f));
  std::vector<glm::ivec3> order;
  const std::vector<VoxelBrick> bricks = test::bricks_of(shell, &order);
  const VoxelIndex index({bricks.data(), bricks.size()});
  size_t found = 0;
  for (int z = -26; z <= 8; ++z)
    for (int y = -12; y <= 22; ++y)
      for (int x = -20; x <= 14; ++x) {  // every corner, across brick borders and negative coordinates
        int64_t cube[8];
        index.find_cube({x, y, z}, cube);
        for (int k = 0; k < 8; ++k) {
          ASSERT_EQ(cube[k], index.find(glm::ivec3(x, y, z) + glm::ivec3(k & 1, (k >> 1) & 1, k >> 2)))
              << x << "," << y << "," << z << " corner " << k;
          found += cube[k] >= 0;
        }
      }
  EXPECT_GT(found, 8 * shell.size() / 2);
}

TEST(VoxelIndex, HoldsFewBytesPerVoxelOnASurface) {
  std::vector<glm::ivec3> order;
  const std::vector<VoxelBrick> bricks = bricks_of(sphere_shell(60.f, glm::vec3(0.f)), &order);
  const VoxelIndex index({bricks.data(), bricks.size()});
  const double file_bytes = double(bricks.size() * sizeof(VoxelBrick)) / double(order.size());
  const double all_bytes = double(bricks.size() * sizeof(VoxelBrick) + index.bytes()) / double(order.size());
  std::printf("sphere shell r = 60: %zu voxels in %zu bricks, %.2f bytes per voxel in the file, %.2f with the hash\n",
              order.size(), bricks.size(), file_bytes, all_bytes);
  EXPECT_LT(all_bytes, 8.0);  // the bound on index bytes per voxel (issue 25)
}

TEST(VolumeAsset, RoundTripsThroughTheFileAsVersion3) {
  const AssetData d = volume_asset(sphere_shell(12.f, glm::vec3(2.f, 3.f, -4.f)));
  ASSERT_TRUE(validate_asset_data(d)) << validate_asset_data(d).message();
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes) << bytes.message();
  uint32_t version;
  std::memcpy(&version, bytes->data() + 8, 4);
  EXPECT_EQ(version, 3u);
  auto a = Asset::parse(*bytes, "volume.mtex");
  ASSERT_TRUE(a) << a.message();
  const AssetView& v = a->view();
  ASSERT_TRUE(v.is_volume());
  ASSERT_EQ(v.voxel_bricks.size, d.voxel_bricks.size());
  EXPECT_EQ(std::memcmp(v.voxel_bricks.data, d.voxel_bricks.data(), d.voxel_bricks.size() * sizeof(VoxelBrick)), 0);
  EXPECT_EQ(v.voxel_grid.voxel_size, 0.01f);
  EXPECT_EQ(v.voxel_grid.origin[1], -2.f);
  const VoxelIndex index(v.voxel_bricks);
  for (size_t r = 0; r < v.texels.size; r += 17) EXPECT_EQ(index.find(index.voxel(r)), int64_t(r));
  // An atlas asset is still written as version 2.
  auto plain = serialize_asset(test::make_plane_asset(test::PlaneAssetSpec{}));
  ASSERT_TRUE(plain);
  std::memcpy(&version, plain->data() + 8, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_FALSE(Asset::parse(*plain, "plane.mtex")->view().is_volume());
}

// The first line of `bytes`' parse error, which must be the only line.
std::string parse_error(const std::vector<uint8_t>& bytes) {
  auto a = Asset::parse(bytes, "volume.mtex");
  if (a) return "parsed";
  EXPECT_EQ(a.message().find('\n'), std::string::npos) << a.message();
  return a.message();
}

TEST(VolumeAsset, CorruptBrickTablesAreRefusedWithOneLine) {
  const AssetData d = volume_asset(sphere_shell(10.f, glm::vec3(0.f)));
  auto good = serialize_asset(d);
  ASSERT_TRUE(good);
  auto bricks = [&](const std::function<void(VoxelBrick* b, size_t n, uint64_t* count)>& edit) {
    return parse_error(test::edit_chunk(*good, "VOXB", [&](uint8_t* data, size_t size, uint64_t* count) {
      edit(reinterpret_cast<VoxelBrick*>(data), size / sizeof(VoxelBrick), count);
    }));
  };
  auto expect = [](const std::string& message, const char* part) {
    EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_NE(message.find("volume.mtex"), std::string::npos) << message;
  };
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) {  // two bricks' places swapped, their records kept
           std::swap(b[0].x, b[1].x);
           std::swap(b[0].y, b[1].y);
           std::swap(b[0].z, b[1].z);
         }),
         "not strictly ascending");
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) { b[1] = b[0]; }), "not strictly ascending");  // a duplicate
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) { std::memset(b[2].occupancy, 0, 64); }), "holds no voxel");
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) { b[3].first += 1; }), "starts at record");
  expect(bricks([](VoxelBrick* b, size_t n, uint64_t*) { b[n - 1].occupancy[0] ^= 1u; }), "voxels for");
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) { b[0].x = kVoxelBrickLimit; }), "outside the grid");
  expect(bricks([](VoxelBrick* b, size_t, uint64_t*) { b[0].z = -kVoxelBrickLimit - 5; }), "outside the grid");
  expect(bricks([](VoxelBrick*, size_t, uint64_t* count) { *count -= 1; }), "VOXB size mismatch");
  expect(bricks([](VoxelBrick*, size_t, uint64_t* count) { *count = 0; }), "VOXB size mismatch");
  auto grid = [&](const std::function<void(VoxelGrid*)>& edit) {
    return parse_error(test::edit_chunk(*good, "VOXG", [&](uint8_t* data, size_t, uint64_t*) {
      edit(reinterpret_cast<VoxelGrid*>(data));
    }));
  };
  expect(grid([](VoxelGrid* g) { g->voxel_size = 0.f; }), "voxel size");
  expect(grid([](VoxelGrid* g) { g->voxel_size = std::nanf(""); }), "voxel size");
  expect(grid([](VoxelGrid* g) { g->origin[2] = INFINITY; }), "origin");
  // The records' layout.
  ASSERT_NE(d.texels.size() % kVolumeRowTexels, 0u);
  expect(parse_error(test::edit_chunk(*good, "TEXL", [](uint8_t* data, size_t size, uint64_t*) {
           reinterpret_cast<TexelRecord*>(data)[size / sizeof(TexelRecord) - 1].texel += 1;  // still ascending
         })),
         "not at its own index");
  // Volume chunks in a version-2 file, and VOXB without VOXG.
  std::vector<uint8_t> v2 = *good;
  const uint32_t two = 2;
  std::memcpy(v2.data() + 8, &two, 4);
  expect(parse_error(test::edit_chunk(v2, "INFO", [](uint8_t*, size_t, uint64_t*) {})), "version 2 file");
  EXPECT_EQ(parse_error(test::edit_chunk(*good, "VOXG", [](uint8_t*, size_t, uint64_t*) {})), "parsed");  // control
  std::vector<uint8_t> renamed = *good;
  for (size_t i = 64; i + 4 <= renamed.size() && i < 64 + 32 * 16; i += 32)
    if (std::memcmp(renamed.data() + i, "VOXG", 4) == 0) std::memcpy(renamed.data() + i, "XOXG", 4);
  expect(parse_error(test::edit_chunk(renamed, "INFO", [](uint8_t*, size_t, uint64_t*) {})), "come together");
}

TEST(VolumeAsset, TheWriterRefusesAVolumeWithAnAtlasLayout) {
  AssetData d = volume_asset(sphere_shell(6.f, glm::vec3(0.f)));
  AssetData wide = d;
  wide.atlas_width = 4096;
  EXPECT_NE(validate_asset_data(wide).message().find("texel grid of one page"), std::string::npos)
      << validate_asset_data(wide).message();
  AssetData charts = d;
  charts.texel_charts.assign(d.texels.size(), 0u);
  EXPECT_FALSE(validate_asset_data(charts));
  AssetData gutter = d;
  gutter.gutter.push_back({uint32_t(d.texels.size()), 0u});
  EXPECT_FALSE(validate_asset_data(gutter));
  EXPECT_FALSE(serialize_asset(wide));
}

}  // namespace
}  // namespace machtex
