#include "runtime/io/png_data.h"

#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

namespace machtex {

namespace {

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
// IDAT chunks are cut at this many bytes (any size is valid; moderate chunks keep readers that
// buffer a whole chunk happy).
constexpr size_t kIdatChunk = size_t(1) << 20;
constexpr uint32_t kMaxDimension = 0x7fffffffu;  // PNG's limit, 2^31 - 1

void put_u32_be(std::vector<uint8_t>* out, uint32_t v) {
  out->push_back(uint8_t(v >> 24));
  out->push_back(uint8_t(v >> 16));
  out->push_back(uint8_t(v >> 8));
  out->push_back(uint8_t(v));
}
uint32_t get_u32_be(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

void put_chunk(std::vector<uint8_t>* out, const char type[4], const uint8_t* data, size_t bytes) {
  put_u32_be(out, uint32_t(bytes));
  const size_t start = out->size();
  out->insert(out->end(), type, type + 4);
  if (bytes) out->insert(out->end(), data, data + bytes);
  const uLong crc = ::crc32(0L, out->data() + start, uInt(4 + bytes));
  put_u32_be(out, uint32_t(crc));
}

int color_type_of(int channels) { return channels == 1 ? 0 : channels == 3 ? 2 : 6; }
int channels_of(int color_type) { return color_type == 0 ? 1 : color_type == 2 ? 3 : color_type == 6 ? 4 : 0; }

uint8_t paeth(uint8_t a, uint8_t b, uint8_t c) {
  const int p = int(a) + int(b) - int(c);
  const int pa = std::abs(p - int(a)), pb = std::abs(p - int(b)), pc = std::abs(p - int(c));
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// PNG's prediction of a byte by filter f (0 none, 1 sub, 2 up, 3 average, 4 Paeth) from the
// byte to its left (a), above (b) and above-left (c).
uint8_t predict(int f, uint8_t a, uint8_t b, uint8_t c) {
  switch (f) {
    case 1: return a;
    case 2: return b;
    case 3: return uint8_t((int(a) + int(b)) / 2);
    case 4: return paeth(a, b, c);
    default: return 0;
  }
}

// Filters one row (PNG byte order) with filter `f` into out; prev is the previous row (zeros for
// the first). bpp: bytes per pixel, at least 1.
void filter_row(int f, const uint8_t* row, const uint8_t* prev, size_t n, size_t bpp, uint8_t* out) {
  for (size_t i = 0; i < n; ++i) {
    const uint8_t a = i >= bpp ? row[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
    out[i] = uint8_t(row[i] - predict(f, a, b, c));
  }
}

// The row in PNG byte order: 16-bit samples big-endian.
void to_png_order(const uint8_t* row, size_t n, int bit_depth, uint8_t* out) {
  if (bit_depth == 8) {
    std::memcpy(out, row, n);
    return;
  }
  for (size_t i = 0; i + 1 < n; i += 2) {
    uint16_t v;
    std::memcpy(&v, row + i, 2);
    out[i] = uint8_t(v >> 8);
    out[i + 1] = uint8_t(v & 0xff);
  }
}

}  // namespace

Result<std::vector<uint8_t>> encode_png(const PngData& image, int level) {
  if (image.width < 1 || image.height < 1 || uint32_t(image.width) > kMaxDimension ||
      uint32_t(image.height) > kMaxDimension)
    return Status::error("PNG: size " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                         " is out of range");
  if (image.channels != 1 && image.channels != 3 && image.channels != 4)
    return Status::error("PNG: " + std::to_string(image.channels) + " channels (1, 3 or 4 can be written)");
  if (image.bit_depth != 8 && image.bit_depth != 16)
    return Status::error("PNG: bit depth " + std::to_string(image.bit_depth) + " (8 or 16 can be written)");
  const size_t row = image.row_bytes();
  if (image.bytes.size() != row * size_t(image.height))
    return Status::error("PNG: " + std::to_string(image.bytes.size()) + " bytes for a " + std::to_string(image.width) +
                         "x" + std::to_string(image.height) + " image of " + std::to_string(row) + " bytes per row");
  level = std::clamp(level, 0, 9);
  const size_t bpp = size_t(image.channels) * size_t(image.bit_depth / 8);

  // Filter every row, choosing the filter of the smallest sum of |signed byte|.
  std::vector<uint8_t> filtered(size_t(image.height) * (row + 1));
  std::vector<uint8_t> prev(row, 0), cur(row), trial(row);
  for (int y = 0; y < image.height; ++y) {
    to_png_order(image.bytes.data() + size_t(y) * row, row, image.bit_depth, cur.data());
    uint8_t* dst = filtered.data() + size_t(y) * (row + 1);
    uint64_t best_cost = std::numeric_limits<uint64_t>::max();
    for (int f = 0; f < 5; ++f) {
      filter_row(f, cur.data(), prev.data(), row, bpp, trial.data());
      uint64_t cost = 0;
      for (size_t i = 0; i < row; ++i) cost += uint64_t(std::abs(int(int8_t(trial[i]))));
      if (cost < best_cost) {
        best_cost = cost;
        dst[0] = uint8_t(f);
        std::memcpy(dst + 1, trial.data(), row);
      }
    }
    std::swap(prev, cur);
  }

  // Deflate in one zlib stream.
  z_stream zs{};
  if (deflateInit(&zs, level) != Z_OK) return Status::error("PNG: zlib's deflateInit failed");
  std::vector<uint8_t> compressed(deflateBound(&zs, uLong(filtered.size())));
  zs.next_in = filtered.data();
  zs.avail_in = uInt(0);
  zs.next_out = compressed.data();
  size_t in_left = filtered.size(), out_left = compressed.size();
  int rc = Z_OK;
  // zlib counts in uInt: feed at most 1 GiB per call.
  constexpr size_t kStep = size_t(1) << 30;
  while (rc != Z_STREAM_END) {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = uInt(std::min(in_left, kStep));
      in_left -= zs.avail_in;
    }
    if (zs.avail_out == 0) {
      zs.avail_out = uInt(std::min(out_left, kStep));
      out_left -= zs.avail_out;
    }
    rc = deflate(&zs, in_left == 0 ? Z_FINISH : Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
      deflateEnd(&zs);
      return Status::error("PNG: zlib's deflate failed");
    }
    if (rc == Z_BUF_ERROR && zs.avail_out == 0 && out_left == 0) {
      deflateEnd(&zs);
      return Status::error("PNG: deflate output exceeded its bound");
    }
  }
  compressed.resize(zs.total_out);
  deflateEnd(&zs);

  std::vector<uint8_t> out(kSignature, kSignature + 8);
  out.reserve(compressed.size() + 64 + compressed.size() / kIdatChunk * 12);
  uint8_t ihdr[13];
  const uint32_t w = uint32_t(image.width), h = uint32_t(image.height);
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = uint8_t(w >> (24 - 8 * i));
    ihdr[4 + i] = uint8_t(h >> (24 - 8 * i));
  }
  ihdr[8] = uint8_t(image.bit_depth);
  ihdr[9] = uint8_t(color_type_of(image.channels));
  ihdr[10] = ihdr[11] = ihdr[12] = 0;  // deflate, adaptive filtering, no interlace
  put_chunk(&out, "IHDR", ihdr, 13);
  for (size_t at = 0; at < compressed.size(); at += kIdatChunk)
    put_chunk(&out, "IDAT", compressed.data() + at, std::min(kIdatChunk, compressed.size() - at));
  put_chunk(&out, "IEND", nullptr, 0);
  return out;
}

Result<PngData> decode_png(const uint8_t* data, size_t bytes, const std::string& name) {
  auto fail = [&](const std::string& what) { return Status::error(name + ": " + what); };
  if (bytes < 8 || std::memcmp(data, kSignature, 8) != 0) return fail("not a PNG file (bad signature)");
  PngData img;
  std::vector<uint8_t> idat;
  bool have_header = false, have_end = false;
  int color_type = 0;
  size_t at = 8;
  while (at < bytes && !have_end) {
    if (bytes - at < 12) return fail("truncated chunk at byte " + std::to_string(at));
    const uint32_t len = get_u32_be(data + at);
    if (len > bytes - at - 12) return fail("chunk at byte " + std::to_string(at) + " runs past the end of the file");
    const uint8_t* type = data + at + 4;
    const uint8_t* body = data + at + 8;
    const uint32_t crc = get_u32_be(body + len);
    if (uint32_t(::crc32(0L, type, uInt(len + 4))) != crc)
      return fail("CRC mismatch in chunk '" + std::string(reinterpret_cast<const char*>(type), 4) + "'");
    if (std::memcmp(type, "IHDR", 4) == 0) {
      if (have_header || len != 13) return fail("bad IHDR chunk");
      const uint32_t w = get_u32_be(body), h = get_u32_be(body + 4);
      if (w == 0 || h == 0 || w > kMaxDimension || h > kMaxDimension) return fail("bad image size");
      img.width = int(w);
      img.height = int(h);
      img.bit_depth = body[8];
      color_type = body[9];
      img.channels = channels_of(color_type);
      if (img.channels == 0) return fail("colour type " + std::to_string(color_type) + " is not grey, RGB or RGBA");
      if (img.bit_depth != 8 && img.bit_depth != 16) return fail("bit depth " + std::to_string(img.bit_depth) + " (8 or 16 are read)");
      if (body[10] != 0 || body[11] != 0) return fail("unknown compression or filter method");
      if (body[12] != 0) return fail("interlaced images are not read");
      have_header = true;
    } else if (std::memcmp(type, "IDAT", 4) == 0) {
      if (!have_header) return fail("IDAT before IHDR");
      idat.insert(idat.end(), body, body + len);
    } else if (std::memcmp(type, "IEND", 4) == 0) {
      have_end = true;
    } else if (!(type[0] & 0x20)) {
      return fail("unknown critical chunk '" + std::string(reinterpret_cast<const char*>(type), 4) + "'");
    }
    at += 12 + size_t(len);
  }
  if (!have_header) return fail("no IHDR chunk");
  if (!have_end) return fail("truncated: no IEND chunk");

  const size_t row = img.row_bytes();
  const size_t bpp = size_t(img.channels) * size_t(img.bit_depth / 8);
  if (row > (std::numeric_limits<size_t>::max() / 2) / size_t(img.height)) return fail("image too large");
  const size_t raw_size = (row + 1) * size_t(img.height);
  // Deflate expands at most 1032:1 (a 258-byte match in 2 bits), so a header larger than its data
  // can hold is refused before its rows are allocated.
  constexpr size_t kMaxInflation = 1032;
  if (raw_size / kMaxInflation > idat.size())
    return fail("image data of " + std::to_string(idat.size()) + " bytes is too short for a " + std::to_string(img.width) +
                " x " + std::to_string(img.height) + " image");
  std::vector<uint8_t> raw(raw_size);
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) return fail("zlib's inflateInit failed");
  zs.next_in = idat.data();
  zs.avail_in = uInt(idat.size());
  zs.next_out = raw.data();
  zs.avail_out = uInt(raw.size());
  const int rc = inflate(&zs, Z_FINISH);
  const size_t produced = zs.total_out;
  inflateEnd(&zs);
  if (rc != Z_STREAM_END || produced != raw_size)
    return fail(rc == Z_STREAM_END || rc == Z_BUF_ERROR ? "image data of the wrong size for its header"
                                                        : "corrupt image data (deflate stream)");

  img.bytes.resize(row * size_t(img.height));
  std::vector<uint8_t> prev(row, 0);
  for (int y = 0; y < img.height; ++y) {
    const uint8_t* src = raw.data() + size_t(y) * (row + 1);
    const int f = src[0];
    if (f > 4) return fail("bad filter type " + std::to_string(f) + " in row " + std::to_string(y));
    uint8_t* dst = img.bytes.data() + size_t(y) * row;
    for (size_t i = 0; i < row; ++i) {
      const uint8_t a = i >= bpp ? dst[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      dst[i] = uint8_t(src[1 + i] + predict(f, a, b, c));
    }
    std::memcpy(prev.data(), dst, row);
  }
  if (img.bit_depth == 16)  // PNG order -> native
    for (size_t i = 0; i + 1 < img.bytes.size(); i += 2) {
      const uint16_t v = uint16_t((uint16_t(img.bytes[i]) << 8) | img.bytes[i + 1]);
      std::memcpy(&img.bytes[i], &v, 2);
    }
  return img;
}

}  // namespace machtex
