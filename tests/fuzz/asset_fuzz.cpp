// Fuzz target: the .mtex reader (runtime/asset.h, Asset::parse), on the bytes of a whole file.
//
// Every chunk is checksummed, so nearly every mutation would stop at the first checksum and the
// structure checks behind it would never run. The target therefore recomputes the checksums
// that the header and chunk table locate (as tests/runtime/asset_test.cpp's fix_checksums does)
// before parsing; stale checksums are that test's business. Layout: runtime/ASSET_FORMAT.md.
// An asset that passes is read from end to end, so that a view pointing outside its storage is
// an AddressSanitizer report rather than a silent pass; a volume asset's index must map every
// record to its voxel and back.

#include <cstdint>
#include <cstring>
#include <vector>

#include "runtime/asset.h"
#include "runtime/check.h"
#include "runtime/voxel_index.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

template <class T>
T get(const std::vector<uint8_t>& b, size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}
template <class T>
void put(std::vector<uint8_t>& b, size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}

constexpr size_t kHeaderBytes = 64, kEntryBytes = 32;

void fix_checksums(std::vector<uint8_t>& b) {
  if (b.size() < kHeaderBytes) return;
  const uint64_t table = get<uint64_t>(b, 24);
  const uint64_t count = get<uint32_t>(b, 32);
  if (table >= kHeaderBytes && table <= b.size() && count <= (b.size() - table) / kEntryBytes) {
    for (uint64_t i = 0; i < count; ++i) {
      const size_t e = size_t(table + kEntryBytes * i);
      const uint64_t offset = get<uint64_t>(b, e + 8), bytes = get<uint64_t>(b, e + 16);
      if (offset <= b.size() && bytes <= b.size() - offset)
        put<uint32_t>(b, e + 4, machtex::crc32(b.data() + offset, size_t(bytes)));
    }
    put<uint32_t>(b, 36, machtex::crc32(b.data() + table, size_t(kEntryBytes * count)));
  }
  put<uint32_t>(b, 60, machtex::crc32(b.data(), 60));
}

template <class T>
uint32_t sum_bytes(machtex::Span<T> span) {
  uint32_t sum = 0;
  const uint8_t* p = reinterpret_cast<const uint8_t*>(span.data);
  for (size_t i = 0; i < span.size * sizeof(T); ++i) sum += p[i];
  return sum;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  fix_checksums(bytes);
  auto asset = machtex::Asset::parse(std::move(bytes), "fuzz.mtex");
  machtex::fuzz::report(asset.is_ok() ? "read " + std::to_string(asset->view().texels.size) + " texels"
                                      : asset.message());
  if (!asset.is_ok()) {
    MACHTEX_CHECK(!asset.message().empty());
    return 0;
  }
  const machtex::AssetView& v = asset->view();
  volatile uint32_t sum = sum_bytes(v.positions) + sum_bytes(v.uvs) + sum_bytes(v.indices) +
                          sum_bytes(v.texels) + sum_bytes(v.sample_offsets) + sum_bytes(v.samples8) +
                          sum_bytes(v.samples_half) + sum_bytes(v.texel_charts) +
                          sum_bytes(v.seam_crossings) + sum_bytes(v.gutter) + sum_bytes(v.heights) +
                          sum_bytes(v.relief_pages) + sum_bytes(v.voxel_bricks);
  (void)sum;
  // A volume asset that passes: every record's voxel leads back to it through the index.
  if (v.is_volume()) {
    const machtex::VoxelIndex index(v.voxel_bricks);
    MACHTEX_CHECK(index.voxel_count() == v.texels.size);
    for (size_t r = 0; r < v.texels.size; ++r) MACHTEX_CHECK(index.find(index.voxel(r)) == int64_t(r));
  }
  return 0;
}
