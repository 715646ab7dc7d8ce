#pragma once
// PNG as a lossless container of texture data (the glTF export's data images,
// runtime/web/EXTENSION.md): grey, RGB or RGBA, 8 or 16 bits per sample, written and read byte
// for byte with no colour management (no gAMA, cHRM, sRGB or iCCP chunk is written, and the
// reader ignores them). PNG (ISO/IEC 15948) is deflate over rows that each carry one of five
// predictive filters; the encoder picks a filter per row by the usual heuristic (the smallest sum
// of the filtered bytes taken as signed), which suits smooth data such as positions and sample
// offsets as well as pictures.
//
// Samples in memory are row-major, channel-interleaved; 16-bit samples are native uint16 (PNG
// stores them big-endian; the codec swaps). Cost: one filter pass and zlib's deflate, linear in
// the bytes (level 6 deflates some tens of MB per second per core); the decoder inflates and
// unfilters in one pass.

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/status.h"

namespace machtex {

struct PngData {
  int width = 0;
  int height = 0;
  int channels = 0;    // 1 grey, 3 RGB, 4 RGBA
  int bit_depth = 8;   // 8 or 16
  std::vector<uint8_t> bytes;  // width * height * channels * bit_depth / 8, native byte order

  size_t row_bytes() const { return size_t(width) * size_t(channels) * size_t(bit_depth / 8); }
};

// `level`: zlib's 0 (store) to 9 (smallest); 6 is zlib's default trade-off. Errors for a shape
// PNG cannot hold (sizes 1..2^31 - 1, channels 1, 3, 4, depth 8, 16) or bytes of the wrong size.
Result<std::vector<uint8_t>> encode_png(const PngData& image, int level = 6);

// Decodes grey, RGB and RGBA at 8 and 16 bits, non-interlaced (what encode_png writes, and what
// most writers give for data); anything else, a bad signature, a bad CRC, a truncated or corrupt
// stream, is an error naming what is wrong. `name` is used in the messages.
Result<PngData> decode_png(const uint8_t* data, size_t bytes, const std::string& name = "PNG");

}  // namespace machtex
