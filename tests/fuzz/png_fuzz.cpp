// Fuzz target: the PNG decoder of the glTF export's data images (runtime/io/png_data.h,
// decode_png), on the bytes of a whole file.
//
// Every PNG chunk carries a CRC, so nearly every mutation would stop at the first one and the
// header, inflate and unfilter checks behind it would never run. The target therefore recomputes
// the CRC of every chunk it can walk (as a writer would) before decoding; stale CRCs are
// png_data_test's business. A decoded image must hold what its header says, and encoding it
// again must decode to the same samples (the codec's promise, byte for byte).

#include <cstdint>
#include <cstring>
#include <vector>

#include "runtime/asset.h"
#include "runtime/check.h"
#include "runtime/io/png_data.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

uint32_t get_u32_be(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

void fix_crcs(std::vector<uint8_t>& b) {
  size_t at = 8;
  while (at + 12 <= b.size()) {
    const uint32_t len = get_u32_be(b.data() + at);
    if (len > b.size() - at - 12) return;
    const uint32_t crc = machtex::crc32(b.data() + at + 4, size_t(len) + 4);  // PNG's CRC-32 (zlib's)
    uint8_t* out = b.data() + at + 8 + len;
    for (int i = 0; i < 4; ++i) out[i] = uint8_t(crc >> (24 - 8 * i));
    at += 12 + size_t(len);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  fix_crcs(bytes);
  auto image = machtex::decode_png(bytes.data(), bytes.size(), "fuzz.png");
  machtex::fuzz::report(image.is_ok() ? "decoded " + std::to_string(image->width) + "x" + std::to_string(image->height) +
                                            "x" + std::to_string(image->channels) + " at " +
                                            std::to_string(image->bit_depth) + " bits"
                                      : image.message());
  if (!image.is_ok()) {
    MACHTEX_CHECK(!image.message().empty());
    return 0;
  }
  const machtex::PngData& img = *image;
  MACHTEX_CHECK(img.width > 0 && img.height > 0);
  MACHTEX_CHECK(img.channels == 1 || img.channels == 3 || img.channels == 4);
  MACHTEX_CHECK(img.bit_depth == 8 || img.bit_depth == 16);
  MACHTEX_CHECK(img.bytes.size() == img.row_bytes() * size_t(img.height));
  auto again = machtex::encode_png(img, 1);
  MACHTEX_CHECK(again.is_ok());
  auto back = machtex::decode_png(again->data(), again->size(), "again.png");
  MACHTEX_CHECK(back.is_ok());
  MACHTEX_CHECK(back->width == img.width && back->height == img.height && back->channels == img.channels &&
                back->bit_depth == img.bit_depth && back->bytes == img.bytes);
  return 0;
}
