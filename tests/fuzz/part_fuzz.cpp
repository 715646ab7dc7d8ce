// Fuzz target: the part-file reader of the sharded bake (bake/part_file.h: read_part, then
// read_chunk_into for every chunk it lists), on the bytes of a whole part.
//
// The JSON header is checksummed in the footer, so nearly every mutation of the header would
// stop at that checksum. The target therefore recomputes it when the footer locates a header
// inside the input (stale checksums, and the chunks' own CRCs, are part_file_test's business).
// A part that reads must list chunks inside the file, and each chunk must read or fail with a
// message, never more bytes than the file holds.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "bake/part_file.h"
#include "runtime/asset.h"
#include "runtime/check.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

constexpr size_t kFooterBytes = 32;

void fix_header_crc(std::vector<uint8_t>& b) {
  if (b.size() < 16 + kFooterBytes) return;
  uint8_t* footer = b.data() + b.size() - kFooterBytes;
  uint64_t offset, bytes;
  std::memcpy(&offset, footer, 8);
  std::memcpy(&bytes, footer + 8, 8);
  if (offset < 16 || offset > b.size() - kFooterBytes || bytes != b.size() - kFooterBytes - offset) return;
  const uint32_t crc = machtex::crc32(b.data() + offset, size_t(bytes));
  std::memcpy(footer + 16, &crc, 4);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  fix_header_crc(bytes);
  const std::string path = machtex::fuzz::ScratchFolder::write(
      "input.part", std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  auto part = machtex::read_part(path);
  machtex::fuzz::report(part.is_ok() ? "read a part of " + std::to_string(part->chunks.size()) + " chunks"
                                     : part.message());
  if (!part.is_ok()) {
    MACHTEX_CHECK(!part.message().empty());
    return 0;
  }
  MACHTEX_CHECK(part->file_bytes == size);
  std::vector<uint8_t> chunk;
  for (const machtex::PartChunk& c : part->chunks) {
    MACHTEX_CHECK(c.offset >= 16 && c.offset <= size && c.bytes <= size - c.offset);
    MACHTEX_CHECK(part->find(c.name) != nullptr);
    chunk.assign(size_t(c.bytes), 0);
    const machtex::Status read = machtex::read_chunk_into(*part, c, chunk.data());
    machtex::fuzz::report("  chunk '" + c.name + "': " + (read ? std::string("ok") : read.message()));
    if (!read) MACHTEX_CHECK(!read.message().empty());
    else MACHTEX_CHECK(std::memcmp(chunk.data(), bytes.data() + c.offset, size_t(c.bytes)) == 0);
  }
  return 0;
}
