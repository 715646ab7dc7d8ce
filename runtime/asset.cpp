// The .mtex reader, writer and validation. Layout: runtime/ASSET_FORMAT.md.

#include "runtime/asset.h"

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>

#include "runtime/file_util.h"
#include "runtime/voxel_index.h"

namespace machtex {

const char* to_string(SampleEncoding e) {
  switch (e) {
    case SampleEncoding::srgb8: return "srgb8";
    case SampleEncoding::half: return "half";
  }
  return "unknown";
}

bool parse_sample_encoding(const std::string& text, SampleEncoding* out) {
  for (SampleEncoding e : {SampleEncoding::srgb8, SampleEncoding::half})
    if (text == to_string(e)) {
      *out = e;
      return true;
    }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Small encodings

namespace {
float sign_not_zero(float v) { return v >= 0.f ? 1.f : -1.f; }
int16_t to_snorm16(float v) {
  return int16_t(std::lround(std::clamp(v, -1.f, 1.f) * 32767.f));
}
}  // namespace

void encode_normal_oct(const glm::vec3& n_in, int16_t out[2]) {
  glm::vec3 n = n_in;
  float l1 = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
  if (!(l1 > 0.f)) {
    out[0] = out[1] = 0;
    return;
  }
  n /= l1;
  glm::vec2 p(n.x, n.y);
  if (n.z < 0.f) {
    p = glm::vec2((1.f - std::abs(n.y)) * sign_not_zero(n.x),
                  (1.f - std::abs(n.x)) * sign_not_zero(n.y));
  }
  out[0] = to_snorm16(p.x);
  out[1] = to_snorm16(p.y);
}

glm::vec3 decode_normal_oct(const int16_t in[2]) {
  glm::vec2 p(std::max(in[0] / 32767.f, -1.f), std::max(in[1] / 32767.f, -1.f));
  glm::vec3 n(p.x, p.y, 1.f - std::abs(p.x) - std::abs(p.y));
  if (n.z < 0.f) {
    n.x = (1.f - std::abs(p.y)) * sign_not_zero(p.x);
    n.y = (1.f - std::abs(p.x)) * sign_not_zero(p.y);
  }
  float len = glm::length(n);
  return len > 0.f ? n / len : glm::vec3(0, 0, 1);
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u) return uint16_t(sign | (abs > 0x7f800000u ? 0x7e00u : 0x7c00u));
  if (abs >= 0x477ff000u) return uint16_t(sign | 0x7c00u);  // overflow -> inf
  if (abs < 0x38800000u) {                                  // subnormal or zero
    if (abs < 0x33000000u) return uint16_t(sign);
    const uint32_t e = abs >> 23;
    uint32_t m = (abs & 0x7fffffu) | 0x800000u;
    const uint32_t shift = 126 - e;  // 14..24
    uint32_t h = m >> shift;
    const uint32_t rem = m & ((1u << shift) - 1), half_way = 1u << (shift - 1);
    if (rem > half_way || (rem == half_way && (h & 1u))) ++h;
    return uint16_t(sign | h);
  }
  uint32_t h = ((abs - 0x38000000u) >> 13);
  const uint32_t rem = abs & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;
  return uint16_t(sign | h);
}

float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16;
  uint32_t e = (h >> 10) & 0x1fu, m = h & 0x3ffu, x;
  if (e == 0) {
    if (m == 0) {
      x = sign;
    } else {  // subnormal
      e = 113;
      while (!(m & 0x400u)) { m <<= 1; --e; }
      x = sign | (e << 23) | ((m & 0x3ffu) << 13);
    }
  } else if (e == 31) {
    x = sign | 0x7f800000u | (m << 13);
  } else {
    x = sign | ((e + 112) << 23) | (m << 13);
  }
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

// Slicing-by-8 CRC-32.
uint32_t crc32(const void* data, size_t bytes, uint32_t crc) {
  static const auto tables = [] {
    std::array<std::array<uint32_t, 256>, 8> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xff];
    return t;
  }();
  const uint8_t* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  while (bytes >= 8) {
    uint32_t a, b;
    std::memcpy(&a, p, 4);
    std::memcpy(&b, p + 4, 4);
    a ^= crc;
    crc = tables[7][a & 0xff] ^ tables[6][(a >> 8) & 0xff] ^ tables[5][(a >> 16) & 0xff] ^
          tables[4][a >> 24] ^ tables[3][b & 0xff] ^ tables[2][(b >> 8) & 0xff] ^
          tables[1][(b >> 16) & 0xff] ^ tables[0][b >> 24];
    p += 8;
    bytes -= 8;
  }
  while (bytes--) crc = tables[0][(crc ^ *p++) & 0xff] ^ (crc >> 8);
  return ~crc;
}

namespace {

// Drops the pages of a read-only file mapping that a sequential pass has read, so that validating
// an asset does not make the whole file resident: the kernel reads a page back from its page cache
// when it is used again, so releasing one that is still needed is only slower, never wrong. Off
// (every call a no-op) for a file image in memory.
class PageRelease {
 public:
  static constexpr size_t kWindow = 256u << 10;  // bytes of each array read before they are dropped

  PageRelease() = default;
  PageRelease(const uint8_t* begin, size_t bytes) : begin_(begin), end_(begin + bytes) {}

  // Elements [0, i) of `span` have been read: drops their whole pages once more than a window of
  // them is still resident.
  template <class T>
  void read_up_to(const Span<T>& span, size_t i) {
    if (!begin_ || span.empty()) return;
    const uint8_t* start = reinterpret_cast<const uint8_t*>(span.data);
    const uint8_t* upto = start + std::min(i, span.size) * sizeof(T);
    const uint8_t*& done = released_[start];
    if (!done) done = start;
    if (size_t(upto - done) < kWindow && i < span.size) return;
    drop(done, upto);
    done = upto;
  }
  // All of `span` has been read.
  template <class T>
  void read_all(const Span<T>& span) {
    read_up_to(span, span.size);
  }
  // Bytes [from, to) of the file have been read.
  void drop(const uint8_t* from, const uint8_t* to) {
    if (!begin_) return;
    from = std::max(from, begin_);
    to = std::min(to, end_);
    const uintptr_t page = page_size();
    const uintptr_t a = (reinterpret_cast<uintptr_t>(from) + page - 1) / page * page;
    const uintptr_t b = reinterpret_cast<uintptr_t>(to) / page * page;
    if (b > a) release_pages(reinterpret_cast<void*>(a), b - a);
  }

 private:
  static uintptr_t page_size();
  static void release_pages(void* begin, size_t bytes);
  const uint8_t* begin_ = nullptr;
  const uint8_t* end_ = nullptr;
  std::map<const uint8_t*, const uint8_t*> released_;  // per array read: released up to
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// On-disk records (little-endian; this implementation requires a little-endian host).

namespace {

static_assert(std::numeric_limits<float>::is_iec559, "IEEE floats required");

constexpr char kMagic[8] = {'\x89', 'M', 'T', 'X', '\r', '\n', '\x1a', '\n'};
constexpr size_t kAlign = 64;

struct FileHeader {  // 64 bytes
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  uint64_t file_bytes;
  uint64_t table_offset;
  uint32_t chunk_count;
  uint32_t table_crc;
  uint8_t reserved[20];
  uint32_t header_crc;  // crc32 of bytes [0, 60)
};
static_assert(sizeof(FileHeader) == 64, "FileHeader layout");

struct ChunkEntry {  // 32 bytes
  char tag[4];
  uint32_t crc;
  uint64_t offset;
  uint64_t bytes;
  uint64_t count;
};
static_assert(sizeof(ChunkEntry) == 32, "ChunkEntry layout");

struct InfoRecord {  // 64 bytes
  uint32_t atlas_width;
  uint32_t atlas_height;
  uint32_t encoding;
  uint32_t sample_bytes;
  uint64_t texel_count;
  uint64_t sample_count;
  uint32_t camera_count;
  uint32_t vertex_count;
  uint32_t index_count;
  float texel_size;
  uint32_t pages;      // version 2; 0 (version 1 files) means 1
  float seam_radius;   // version 2; texels
  uint8_t reserved[8];
};
static_assert(sizeof(InfoRecord) == 64, "InfoRecord layout");

struct CameraRecord {  // 232 bytes
  uint32_t name_offset, name_bytes;
  uint32_t image_offset, image_bytes;
  uint32_t width, height;
  uint32_t reserved[2];
  double k[5];     // fx, fy, cx, cy, skew
  double r[9];     // row-major world-to-camera rotation
  double t[3];
  double dist[8];  // k1 k2 p1 p2 k3 k4 k5 k6
};
static_assert(sizeof(CameraRecord) == 232, "CameraRecord layout");

struct OptionRecord {  // 16 bytes
  uint32_t key_offset, key_bytes, value_offset, value_bytes;
};

uint32_t tag_value(const char t[4]) {
  uint32_t v;
  std::memcpy(&v, t, 4);
  return v;
}
std::string tag_string(const char t[4]) {
  std::string s(t, 4);
  for (char& c : s)
    if (c < 32 || c > 126) c = '?';
  return s;
}

size_t align_up(size_t v) { return (v + kAlign - 1) / kAlign * kAlign; }

// A chunk that holds exactly `count` records of `record` bytes. Divides rather than multiplies:
// a count near 2^64 times the record size would wrap around to the chunk's true size.
bool holds_records(const ChunkEntry& e, uint64_t count, size_t record) {
  return e.count == count && count <= e.bytes / record && e.bytes == count * record;
}

size_t sample_bytes_for(SampleEncoding e) {
  return e == SampleEncoding::srgb8 ? sizeof(Sample8) : sizeof(SampleHalf);
}

bool finite3(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// One sample's rules (index s, of texel record k; `previous` is the camera of the record's sample
// before it, -1 for its first): for validate_tables and for write_asset_streamed's sink.
Status check_sample(uint64_t s, size_t k, int cam, size_t camera_count, int previous) {
  if (size_t(cam) >= camera_count)
    return Status::error("sample " + std::to_string(s) + " names camera " + std::to_string(cam) + " of " +
                         std::to_string(camera_count));
  if (cam <= previous)
    return Status::error("samples of texel record " + std::to_string(k) + " are not in strictly ascending camera order");
  return Status::ok();
}
Status check_sample(uint64_t s, size_t k, const Sample8& q, size_t camera_count, int previous) {
  MACHTEX_RETURN_IF_ERROR(check_sample(s, k, int(q.camera), camera_count, previous));
  for (int c = 0; c < 3; ++c) {
    const int full = int(q.t_n[c]) + int(q.t_m[c]);
    if (full < 0 || full > 255) return Status::error("sample " + std::to_string(s) + ": t_n + t_m leaves 0..255");
  }
  return Status::ok();
}
Status check_sample(uint64_t s, size_t k, const SampleHalf& q, size_t camera_count, int previous) {
  MACHTEX_RETURN_IF_ERROR(check_sample(s, k, int(q.camera), camera_count, previous));
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(half_to_float(q.t_n[c])) || !std::isfinite(half_to_float(q.t_m[c])))
      return Status::error("sample " + std::to_string(s) + " is not finite");
  return Status::ok();
}

// Shared validation of the per-texel tables, for both the reader and validate_asset_data.
// `streamed_samples` (write_asset_streamed): the samples are not given (s8 and sh are empty) but
// will be this many, and are checked as they arrive.
Status validate_tables(uint32_t width, uint32_t height, size_t camera_count, size_t vertex_count,
                       Span<glm::vec3> positions, Span<glm::vec2> uvs, Span<uint32_t> indices,
                       Span<TexelRecord> texels, Span<uint64_t> offsets, SampleEncoding encoding,
                       Span<Sample8> s8, Span<SampleHalf> sh, PageRelease* release = nullptr,
                       const uint64_t* streamed_samples = nullptr) {
  PageRelease none;
  PageRelease& rel = release ? *release : none;
  if (width == 0 || height == 0 || width > 65536 || height > 65536)
    return Status::error("atlas size " + std::to_string(width) + "x" + std::to_string(height) +
                         " is out of range (1..65536)");
  if (indices.size % 3 != 0) return Status::error("index count is not a multiple of 3");
  if (positions.size != vertex_count || uvs.size != vertex_count)
    return Status::error("positions and uvs must have one entry per vertex");
  for (size_t i = 0; i < vertex_count; ++i) {
    if (!finite3(&positions[i].x)) return Status::error("vertex " + std::to_string(i) + " is not finite");
    if (!std::isfinite(uvs[i].x) || !std::isfinite(uvs[i].y))
      return Status::error("uv " + std::to_string(i) + " is not finite");
  }
  for (size_t i = 0; i < indices.size; ++i)
    if (indices[i] >= vertex_count)
      return Status::error("index " + std::to_string(i) + " = " + std::to_string(indices[i]) +
                           " is out of range (" + std::to_string(vertex_count) + " vertices)");
  rel.read_all(positions);
  rel.read_all(uvs);
  rel.read_all(indices);
  const uint64_t texel_limit = uint64_t(width) * height;
  if (texels.size > texel_limit) return Status::error("more texel records than atlas texels");
  if (offsets.size != texels.size + 1)
    return Status::error("sample offsets must have texel_count + 1 entries");
  const size_t sample_count =
      streamed_samples ? size_t(*streamed_samples) : encoding == SampleEncoding::srgb8 ? s8.size : sh.size;
  if (offsets[0] != 0) return Status::error("first sample offset is not 0");
  if (offsets[texels.size] != sample_count)
    return Status::error("last sample offset " + std::to_string(offsets[texels.size]) +
                         " does not match the sample count " + std::to_string(sample_count));
  for (size_t k = 0; k < texels.size; ++k) {
    if ((k & 4095) == 0) {
      rel.read_up_to(texels, k);
      rel.read_up_to(offsets, k);
      if (encoding == SampleEncoding::srgb8) rel.read_up_to(s8, offsets[k]);
      else rel.read_up_to(sh, offsets[k]);
    }
    const TexelRecord& t = texels[k];
    if (t.texel >= texel_limit)
      return Status::error("texel record " + std::to_string(k) + " lies outside the atlas");
    if (k > 0 && t.texel <= texels[k - 1].texel)
      return Status::error("texel records are not strictly ascending at record " + std::to_string(k));
    if (!finite3(t.position)) return Status::error("texel record " + std::to_string(k) + " position is not finite");
    const uint64_t b = offsets[k], e = offsets[k + 1];
    if (e < b || e > sample_count)
      return Status::error("sample range of texel record " + std::to_string(k) + " is invalid");
    if (((t.flags & kTexelUnseen) != 0) != (b == e))
      return Status::error("texel record " + std::to_string(k) +
                           ": the unseen flag disagrees with its sample count");
    if (streamed_samples) continue;
    int previous = -1;
    for (uint64_t s = b; s < e; ++s) {
      if (encoding == SampleEncoding::srgb8) {
        MACHTEX_RETURN_IF_ERROR(check_sample(s, k, s8[s], camera_count, previous));
        previous = s8[s].camera;
      } else {
        MACHTEX_RETURN_IF_ERROR(check_sample(s, k, sh[s], camera_count, previous));
        previous = sh[s].camera;
      }
    }
  }
  rel.read_all(texels);
  rel.read_all(offsets);
  rel.read_all(s8);
  rel.read_all(sh);
  return Status::ok();
}

// The atlas pages and the seam map (format version 2).
Status validate_seams(uint32_t width, uint32_t height, uint32_t pages, size_t texel_count,
                      Span<uint32_t> texel_charts, Span<SeamCrossing> crossings, float seam_radius,
                      PageRelease* release = nullptr) {
  PageRelease none;
  PageRelease& rel = release ? *release : none;
  if (pages == 0 || height % pages != 0)
    return Status::error("page count " + std::to_string(pages) + " does not divide the atlas height " +
                         std::to_string(height));
  if (texel_charts.empty()) {
    if (!crossings.empty()) return Status::error("seam crossings without texel charts");
    return Status::ok();
  }
  if (texel_charts.size != texel_count) return Status::error("texel charts must have one entry per texel record");
  uint32_t chart_count = 0;
  for (size_t k = 0; k < texel_charts.size; ++k) {
    chart_count = std::max(chart_count, texel_charts[k] + 1);
    if ((k & 4095) == 0) rel.read_up_to(texel_charts, k);
  }
  rel.read_all(texel_charts);
  if (!(seam_radius >= 0) || !std::isfinite(seam_radius)) return Status::error("seam radius is not a finite number >= 0");
  // In double: a finite radius up to FLT_MAX does not fit any integer type.
  const double reach = std::ceil(double(seam_radius)) + 1;
  for (size_t i = 0; i < crossings.size; ++i) {
    const SeamCrossing& g = crossings[i];
    if (g.x < -reach || g.y < -reach || g.x >= double(width) + reach || g.y >= double(height) + reach)
      return Status::error("seam crossing " + std::to_string(i) + " lies farther outside the atlas than the seam radius");
    if (g.chart >= chart_count || g.target_chart >= chart_count)
      return Status::error("seam crossing " + std::to_string(i) + " names a chart that has no texel");
    if (i > 0 && !seam_crossing_less(crossings[i - 1], g))
      return Status::error("seam crossings are not strictly ascending by (chart, y, x) at " + std::to_string(i));
    if (!std::isfinite(g.target[0]) || !std::isfinite(g.target[1]) || g.target[0] < 0 || g.target[1] < 0 ||
        g.target[0] > float(width) || g.target[1] > float(height))
      return Status::error("seam crossing " + std::to_string(i) + " targets a point outside the atlas");
    const float r2 = g.rotation[0] * g.rotation[0] + g.rotation[1] * g.rotation[1];
    if (!(std::abs(r2 - 1.f) < 1e-3f)) return Status::error("seam crossing " + std::to_string(i) + " rotation is not a unit vector");
    if ((i & 4095) == 0) rel.read_up_to(crossings, i);
  }
  rel.read_all(crossings);
  return Status::ok();
}

// The gutter texels: inside the atlas, strictly ascending, not valid texels, sources in range.
Status validate_gutter(uint32_t width, uint32_t height, Span<TexelRecord> texels, Span<GutterRecord> gutter,
                       PageRelease* release = nullptr) {
  PageRelease none;
  PageRelease& rel = release ? *release : none;
  const uint64_t texel_count = uint64_t(width) * height;
  size_t k = 0;  // first texel record with texel >= the current gutter texel
  for (size_t i = 0; i < gutter.size; ++i) {
    const GutterRecord& g = gutter[i];
    if (g.texel >= texel_count) return Status::error("gutter texel " + std::to_string(i) + " lies outside the atlas");
    if (i > 0 && gutter[i - 1].texel >= g.texel)
      return Status::error("gutter texels are not strictly ascending at " + std::to_string(i));
    if (g.source >= texels.size)
      return Status::error("gutter texel " + std::to_string(i) + " names a texel record that does not exist");
    while (k < texels.size && texels[k].texel < g.texel) ++k;
    if (k < texels.size && texels[k].texel == g.texel)
      return Status::error("gutter texel " + std::to_string(i) + " is a valid texel");
    if ((i & 4095) == 0) {
      rel.read_up_to(gutter, i);
      rel.read_up_to(texels, k);
    }
  }
  rel.read_all(gutter);
  rel.read_all(texels);
  return Status::ok();
}

// The relief bounds per page (ReliefPage) of the heights of the texel records.
std::vector<ReliefPage> relief_pages_of(uint32_t width, uint32_t height, uint32_t pages, Span<TexelRecord> texels,
                                        Span<float> heights, float range, PageRelease* release = nullptr) {
  const uint32_t np = pages == 0 ? 1 : pages;
  std::vector<ReliefPage> out(np, ReliefPage{0.f, 0.f, range, 0u});
  std::vector<bool> seen(np, false);
  const uint64_t page_texels = uint64_t(width) * (height / np);
  for (size_t k = 0; k < texels.size && k < heights.size; ++k) {
    if (release && (k & 4095) == 0) {
      release->read_up_to(texels, k);
      release->read_up_to(heights, k);
    }
    const uint32_t p = uint32_t(std::min<uint64_t>(texels[k].texel / std::max<uint64_t>(page_texels, 1), np - 1));
    const float h = heights[k];
    if (!seen[p]) {
      out[p].h_min = out[p].h_max = h;
      seen[p] = true;
    } else {
      out[p].h_min = std::min(out[p].h_min, h);
      out[p].h_max = std::max(out[p].h_max, h);
    }
  }
  return out;
}

// The relief chunks: one finite height per texel record within the range, a positive finite
// range, and page bounds that are exactly the heights' bounds.
Status validate_relief(uint32_t width, uint32_t height, uint32_t pages, Span<TexelRecord> texels,
                       Span<float> heights, Span<ReliefPage> relief_pages, float range, PageRelease* release = nullptr) {
  PageRelease none;
  PageRelease& rel = release ? *release : none;
  if (heights.empty() && relief_pages.empty()) return Status::ok();
  if (heights.size != texels.size)
    return Status::error("relief: " + std::to_string(heights.size) + " heights for " + std::to_string(texels.size) +
                         " texel records");
  if (!(range > 0.f) || !std::isfinite(range))
    return Status::error("relief: the height range must be a positive number of metres");
  for (size_t k = 0; k < heights.size; ++k) {
    if (!std::isfinite(heights[k]) || std::abs(heights[k]) > range)
      return Status::error("relief: height " + std::to_string(k) + " is not a finite number within the range +-" +
                           std::to_string(range) + " m");
    if ((k & 4095) == 0) rel.read_up_to(heights, k);
  }
  if (relief_pages.empty()) return Status::ok();  // writer side: derived on writing
  const std::vector<ReliefPage> expect = relief_pages_of(width, height, pages, texels, heights, range, &rel);
  rel.read_all(heights);
  rel.read_all(texels);
  if (relief_pages.size != expect.size())
    return Status::error("relief: " + std::to_string(relief_pages.size) + " page bounds for " +
                         std::to_string(expect.size()) + " pages");
  for (size_t p = 0; p < expect.size(); ++p) {
    const ReliefPage& a = relief_pages[p];
    if (a.h_min != expect[p].h_min || a.h_max != expect[p].h_max || a.range != range || a.reserved != 0)
      return Status::error("relief: the bounds of page " + std::to_string(p) + " disagree with its heights");
  }
  return Status::ok();
}

struct StringTable {
  std::string bytes;
  std::pair<uint32_t, uint32_t> add(const std::string& s) {
    auto r = std::make_pair(uint32_t(bytes.size()), uint32_t(s.size()));
    bytes += s;
    return r;
  }
};

}  // namespace

// A volume asset's layout (ASSET_FORMAT.md "Volume assets"): the grid, the records' texels (record
// r at texel r, rows of kVolumeRowTexels, one page), no seam map or gutter, and the brick table.
// An atlas asset (no bricks) passes.
Status validate_volume(uint32_t width, uint32_t height, uint32_t pages, Span<TexelRecord> texels,
                       Span<uint32_t> texel_charts, Span<GutterRecord> gutter, const VoxelGrid& grid,
                       Span<VoxelBrick> bricks, PageRelease* release = nullptr) {
  if (bricks.empty()) return Status::ok();
  PageRelease none;
  PageRelease& rel = release ? *release : none;
  if (!(std::isfinite(grid.origin[0]) && std::isfinite(grid.origin[1]) && std::isfinite(grid.origin[2])))
    return Status::error("volume: the grid's origin is not finite");
  if (!(grid.voxel_size > 0.f) || !std::isfinite(grid.voxel_size))
    return Status::error("volume: the voxel size must be a positive number of metres");
  const uint64_t rows = std::max<uint64_t>(1, (uint64_t(texels.size) + kVolumeRowTexels - 1) / kVolumeRowTexels);
  if (width != kVolumeRowTexels || height != rows || pages != 1)
    return Status::error("volume: " + std::to_string(texels.size) + " records are laid out in a " +
                         std::to_string(kVolumeRowTexels) + "x" + std::to_string(rows) + " texel grid of one page, not " +
                         std::to_string(width) + "x" + std::to_string(height) + " in " + std::to_string(pages));
  if (!texel_charts.empty()) return Status::error("volume: a volume asset has no charts or seam map");
  if (!gutter.empty()) return Status::error("volume: a volume asset has no gutter");
  for (size_t r = 0; r < texels.size; ++r) {
    if (texels[r].texel != r)
      return Status::error("volume: texel record " + std::to_string(r) + " is at texel " + std::to_string(texels[r].texel) +
                           ", not at its own index");
    if ((r & 65535u) == 0) rel.read_up_to(texels, r);
  }
  rel.read_all(texels);
  MACHTEX_RETURN_IF_ERROR(validate_voxel_bricks(bricks, texels.size));
  rel.read_all(bricks);
  return Status::ok();
}

namespace {

// validate_asset_data, or (streamed_samples given: write_asset_streamed) of a frame whose samples
// are to come.
Status validate_data(const AssetData& d, const uint64_t* streamed_samples) {
  if (d.encoding != SampleEncoding::srgb8 && d.encoding != SampleEncoding::half)
    return Status::error("unknown sample encoding");
  if (d.cameras.size() > 65535) return Status::error("more than 65535 cameras");
  for (const Camera& c : d.cameras) MACHTEX_RETURN_IF_ERROR(validate(c));
  if (d.encoding == SampleEncoding::srgb8 && !d.samples_half.empty())
    return Status::error("half samples given for an srgb8 asset");
  if (d.encoding == SampleEncoding::half && !d.samples8.empty())
    return Status::error("srgb8 samples given for a half asset");
  MACHTEX_RETURN_IF_ERROR(validate_tables(d.atlas_width, d.atlas_height, d.cameras.size(), d.positions.size(),
                                          {d.positions.data(), d.positions.size()}, {d.uvs.data(), d.uvs.size()},
                                          {d.indices.data(), d.indices.size()}, {d.texels.data(), d.texels.size()},
                                          {d.sample_offsets.data(), d.sample_offsets.size()}, d.encoding,
                                          {d.samples8.data(), d.samples8.size()},
                                          {d.samples_half.data(), d.samples_half.size()}, nullptr,
                                          streamed_samples));
  MACHTEX_RETURN_IF_ERROR(validate_seams(d.atlas_width, d.atlas_height, d.pages, d.texels.size(),
                                         {d.texel_charts.data(), d.texel_charts.size()},
                                         {d.seam_crossings.data(), d.seam_crossings.size()}, d.seam_radius));
  MACHTEX_RETURN_IF_ERROR(validate_gutter(d.atlas_width, d.atlas_height, {d.texels.data(), d.texels.size()},
                                          {d.gutter.data(), d.gutter.size()}));
  MACHTEX_RETURN_IF_ERROR(validate_relief(d.atlas_width, d.atlas_height, d.pages, {d.texels.data(), d.texels.size()},
                                          {d.heights.data(), d.heights.size()}, {},
                                          d.heights.empty() ? 1.f : d.relief_range));
  return validate_volume(d.atlas_width, d.atlas_height, d.pages, {d.texels.data(), d.texels.size()},
                         {d.texel_charts.data(), d.texel_charts.size()}, {d.gutter.data(), d.gutter.size()},
                         d.voxel_grid, {d.voxel_bricks.data(), d.voxel_bricks.size()});
}

}  // namespace

Status validate_asset_data(const AssetData& d) { return validate_data(d, nullptr); }

Status require_atlas_asset(const AssetView& asset, const std::string& name) {
  if (!asset.is_volume()) return Status::ok();
  return Status::error(name + ": a volume asset (" + std::to_string(asset.texels.size) +
                       " voxels): this command takes atlas assets only for now");
}

namespace {

// A file image's layout: header, chunk table and the pieces that go at the table's offsets (some
// point into the layout's own records, so it is filled in place and never moved).
struct AssetLayout {
  struct Piece {
    const char* tag;
    const void* data;
    size_t bytes;
    size_t count;
  };
  StringTable strings;
  std::vector<CameraRecord> cams;
  std::vector<OptionRecord> opts;
  InfoRecord info;
  std::vector<ReliefPage> relief_pages;
  std::vector<Piece> pieces;
  std::vector<ChunkEntry> table;
  FileHeader header;
  size_t file_bytes = 0;
};

// `streamed` (write_asset_streamed): d's samples are to come, sample_offsets.back() of them; the
// SMPL piece has no data and its CRC is left to the writer.
Status layout_asset(const AssetData& d, AssetLayout* layout, bool streamed = false) {
  const uint64_t streamed_count = d.sample_offsets.empty() ? 0 : d.sample_offsets.back();
  if (streamed && d.sample_count() != 0) return Status::error("a streamed asset's frame holds samples");
  MACHTEX_RETURN_IF_ERROR(validate_data(d, streamed ? &streamed_count : nullptr));
  const size_t sample_count = streamed ? size_t(streamed_count) : d.sample_count();

  StringTable& strings = layout->strings;
  std::vector<CameraRecord>& cams = layout->cams;
  cams.resize(d.cameras.size());
  for (size_t i = 0; i < d.cameras.size(); ++i) {
    const Camera& c = d.cameras[i];
    CameraRecord& r = cams[i];
    std::memset(&r, 0, sizeof(r));
    std::tie(r.name_offset, r.name_bytes) = strings.add(c.name);
    std::tie(r.image_offset, r.image_bytes) = strings.add(c.image);
    r.width = uint32_t(c.width);
    r.height = uint32_t(c.height);
    const double k[5] = {c.fx, c.fy, c.cx, c.cy, c.skew};
    std::memcpy(r.k, k, sizeof(k));
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) r.r[row * 3 + col] = c.R[col][row];
    for (int j = 0; j < 3; ++j) r.t[j] = c.t[j];
    const Distortion& q = c.distortion;
    const double dist[8] = {q.k1, q.k2, q.p1, q.p2, q.k3, q.k4, q.k5, q.k6};
    std::memcpy(r.dist, dist, sizeof(dist));
  }
  std::vector<OptionRecord>& opts = layout->opts;
  opts.resize(d.bake_options.size());
  for (size_t i = 0; i < d.bake_options.size(); ++i) {
    std::tie(opts[i].key_offset, opts[i].key_bytes) = strings.add(d.bake_options[i].first);
    std::tie(opts[i].value_offset, opts[i].value_bytes) = strings.add(d.bake_options[i].second);
  }

  InfoRecord& info = layout->info;
  std::memset(&info, 0, sizeof(info));
  info.atlas_width = d.atlas_width;
  info.atlas_height = d.atlas_height;
  info.encoding = uint32_t(d.encoding);
  info.sample_bytes = uint32_t(sample_bytes_for(d.encoding));
  info.texel_count = d.texels.size();
  info.sample_count = sample_count;
  info.camera_count = uint32_t(d.cameras.size());
  info.vertex_count = uint32_t(d.positions.size());
  info.index_count = uint32_t(d.indices.size());
  info.texel_size = d.texel_size;
  info.pages = d.pages;
  info.seam_radius = d.seam_radius;

  const void* samples = d.encoding == SampleEncoding::srgb8 ? static_cast<const void*>(d.samples8.data())
                                                           : static_cast<const void*>(d.samples_half.data());
  std::vector<AssetLayout::Piece>& all = layout->pieces;
  all = {
      {"INFO", &info, sizeof(info), 1},
      {"STRS", strings.bytes.data(), strings.bytes.size(), strings.bytes.size()},
      {"CAMS", cams.data(), cams.size() * sizeof(CameraRecord), cams.size()},
      {"OPTS", opts.data(), opts.size() * sizeof(OptionRecord), opts.size()},
      {"MPOS", d.positions.data(), d.positions.size() * sizeof(glm::vec3), d.positions.size()},
      {"MUV0", d.uvs.data(), d.uvs.size() * sizeof(glm::vec2), d.uvs.size()},
      {"MIDX", d.indices.data(), d.indices.size() * sizeof(uint32_t), d.indices.size()},
      {"TEXL", d.texels.data(), d.texels.size() * sizeof(TexelRecord), d.texels.size()},
      {"TOFF", d.sample_offsets.data(), d.sample_offsets.size() * sizeof(uint64_t), d.sample_offsets.size()},
      {"SMPL", streamed ? nullptr : samples, sample_count * sample_bytes_for(d.encoding), sample_count},
  };
  if (!d.texel_charts.empty()) {
    all.push_back({"CHRT", d.texel_charts.data(), d.texel_charts.size() * sizeof(uint32_t), d.texel_charts.size()});
    all.push_back({"SEAM", d.seam_crossings.data(), d.seam_crossings.size() * sizeof(SeamCrossing), d.seam_crossings.size()});
  }
  if (!d.gutter.empty())
    all.push_back({"GUTR", d.gutter.data(), d.gutter.size() * sizeof(GutterRecord), d.gutter.size()});
  if (!d.heights.empty()) {
    layout->relief_pages = relief_pages_of(d.atlas_width, d.atlas_height, d.pages, {d.texels.data(), d.texels.size()},
                                           {d.heights.data(), d.heights.size()}, d.relief_range);
    all.push_back({"HGHT", d.heights.data(), d.heights.size() * sizeof(float), d.heights.size()});
    all.push_back({"HPAG", layout->relief_pages.data(), layout->relief_pages.size() * sizeof(ReliefPage),
                   layout->relief_pages.size()});
  }

  if (!d.voxel_bricks.empty()) {
    all.push_back({"VOXG", &d.voxel_grid, sizeof(VoxelGrid), 1});
    all.push_back({"VOXB", d.voxel_bricks.data(), d.voxel_bricks.size() * sizeof(VoxelBrick), d.voxel_bricks.size()});
  }

  std::vector<ChunkEntry>& table = layout->table;
  table.resize(all.size());
  size_t offset = align_up(sizeof(FileHeader) + table.size() * sizeof(ChunkEntry));
  for (size_t i = 0; i < all.size(); ++i) {
    ChunkEntry& e = table[i];
    std::memcpy(e.tag, all[i].tag, 4);
    e.offset = offset;
    e.bytes = all[i].bytes;
    e.count = all[i].count;
    e.crc = all[i].data ? crc32(all[i].data, all[i].bytes) : 0;  // streamed samples: the writer's
    offset = align_up(offset + all[i].bytes);
  }
  layout->file_bytes = offset;

  FileHeader& h = layout->header;
  std::memset(&h, 0, sizeof(h));
  std::memcpy(h.magic, kMagic, 8);
  h.version = d.voxel_bricks.empty() ? 2u : kAssetFormatVersion;  // atlas assets stay readable by version-2 readers
  h.header_bytes = sizeof(FileHeader);
  h.file_bytes = layout->file_bytes;
  h.table_offset = sizeof(FileHeader);
  h.chunk_count = uint32_t(table.size());
  h.table_crc = crc32(table.data(), table.size() * sizeof(ChunkEntry));
  h.header_crc = crc32(&h, offsetof(FileHeader, header_crc));
  return Status::ok();
}

}  // namespace

Result<std::vector<uint8_t>> serialize_asset(const AssetData& d) {
  AssetLayout layout;
  MACHTEX_RETURN_IF_ERROR(layout_asset(d, &layout));
  std::vector<uint8_t> out(layout.file_bytes, 0);
  std::memcpy(out.data(), &layout.header, sizeof(FileHeader));
  std::memcpy(out.data() + sizeof(FileHeader), layout.table.data(), layout.table.size() * sizeof(ChunkEntry));
  for (size_t i = 0; i < layout.pieces.size(); ++i)
    if (layout.pieces[i].bytes)
      std::memcpy(out.data() + layout.table[i].offset, layout.pieces[i].data, layout.pieces[i].bytes);
  return out;
}

namespace {

// write_asset_streamed's sink: checks each sample as validate_asset_data would (check_sample, the
// record each belongs to from the frame's offsets), writes it and keeps the chunk's CRC.
class StreamSink final : public SampleSink {
 public:
  StreamSink(std::ofstream& out, const AssetData& frame, size_t* at)
      : out_(out), frame_(frame), at_(at), expected_(frame.sample_offsets.back()) {}
  Status put(const Sample8* samples, size_t count) override { return take(samples, count, SampleEncoding::srgb8); }
  Status put(const SampleHalf* samples, size_t count) override { return take(samples, count, SampleEncoding::half); }
  uint64_t count() const { return count_; }
  uint32_t crc() const { return crc_; }

 private:
  template <class S>
  Status take(const S* samples, size_t count, SampleEncoding encoding) {
    if (encoding != frame_.encoding)
      return Status::error(std::string("samples of another encoding than the asset's (") + to_string(frame_.encoding) + ")");
    if (count > expected_ - count_)
      return Status::error("more samples than the sample offsets hold (" + std::to_string(expected_) + ")");
    const std::vector<uint64_t>& offsets = frame_.sample_offsets;
    for (size_t i = 0; i < count; ++i) {
      const uint64_t s = count_ + i;
      while (offsets[record_ + 1] <= s) ++record_, previous_ = -1;
      MACHTEX_RETURN_IF_ERROR(check_sample(s, record_, samples[i], frame_.cameras.size(), previous_));
      previous_ = int(samples[i].camera);
    }
    out_.write(reinterpret_cast<const char*>(samples), std::streamsize(count * sizeof(S)));
    crc_ = crc32(samples, count * sizeof(S), crc_);
    count_ += count;
    *at_ += count * sizeof(S);
    return Status::ok();
  }
  std::ofstream& out_;
  const AssetData& frame_;
  size_t* at_;
  const uint64_t expected_;
  uint64_t count_ = 0;
  uint32_t crc_ = 0;
  size_t record_ = 0;
  int previous_ = -1;
};

// Writes a laid-out asset through a temporary file renamed into place, piece by piece (no second
// copy in memory). With `samples` (write_asset_streamed) the SMPL piece comes from it, and the
// header and table are written again at the end with its CRC.
Status write_layout(const std::string& path, AssetLayout& layout, const AssetData& data,
                    const std::function<Status(SampleSink&)>* samples, size_t* file_bytes) {
  const std::string tmp = temporary_path_for(path);
  track_temporary(tmp);
  auto fail = [&](const std::string& what) {
    untrack_temporary(tmp);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return Status::error(path + ": " + what);
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      untrack_temporary(tmp);
      return Status::error(path + ": cannot create (" + std::strerror(errno) + ")");
    }
    size_t at = 0;
    auto put = [&](const void* bytes, size_t n) {
      out.write(static_cast<const char*>(bytes), std::streamsize(n));
      at += n;
    };
    static const char zeros[kAlign] = {};
    auto pad_to = [&](size_t offset) {
      while (at < offset) put(zeros, std::min(kAlign, offset - at));
    };
    put(&layout.header, sizeof(FileHeader));
    put(layout.table.data(), layout.table.size() * sizeof(ChunkEntry));
    for (size_t i = 0; i < layout.pieces.size() && out; ++i) {
      pad_to(layout.table[i].offset);
      if (samples && std::strncmp(layout.pieces[i].tag, "SMPL", 4) == 0) {
        StreamSink sink(out, data, &at);
        Status s = (*samples)(sink);
        if (!s) {
          out.close();
          return fail(s.message());
        }
        if (sink.count() != layout.table[i].count) {
          out.close();
          return fail("the sample writer gave " + std::to_string(sink.count()) + " samples of the " +
                      std::to_string(layout.table[i].count) + " the sample offsets hold");
        }
        layout.table[i].crc = sink.crc();
      } else {
        put(layout.pieces[i].data, layout.pieces[i].bytes);
      }
    }
    pad_to(layout.file_bytes);
    if (samples) {  // the table and header again, with the samples' CRC
      FileHeader& h = layout.header;
      h.table_crc = crc32(layout.table.data(), layout.table.size() * sizeof(ChunkEntry));
      h.header_crc = crc32(&h, offsetof(FileHeader, header_crc));
      out.seekp(0);
      out.write(reinterpret_cast<const char*>(&h), sizeof(FileHeader));
      out.write(reinterpret_cast<const char*>(layout.table.data()), std::streamsize(layout.table.size() * sizeof(ChunkEntry)));
    }
    out.flush();
    if (!out) {
      out.close();
      return fail("write failed (disk full?)");
    }
  }
  if (file_bytes) *file_bytes = layout.file_bytes;
  return commit_temporary(tmp, path);
}

}  // namespace

Status write_asset(const std::string& path, const AssetData& data, size_t* file_bytes) {
  AssetLayout layout;
  Status valid = layout_asset(data, &layout);
  if (!valid) return Status::error(path + ": " + valid.message());
  return write_layout(path, layout, data, nullptr, file_bytes);
}

Status write_asset_streamed(const std::string& path, const AssetData& frame,
                            const std::function<Status(SampleSink&)>& write_samples, size_t* file_bytes) {
  AssetLayout layout;
  Status valid = layout_asset(frame, &layout, true);
  if (!valid) return Status::error(path + ": " + valid.message());
  return write_layout(path, layout, frame, &write_samples, file_bytes);
}

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

// A regular file mapped read-only and private (POSIX); false (nothing mapped) for anything else,
// an empty file included, which the caller then reads for its error.
bool map_file(const std::string& path, const uint8_t** data, size_t* bytes) {
#if defined(__unix__) || defined(__APPLE__)
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st;
  void* p = MAP_FAILED;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
    p = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (p == MAP_FAILED) return false;
  *data = static_cast<const uint8_t*>(p);
  *bytes = size_t(st.st_size);
  return true;
#else
  (void)path, (void)data, (void)bytes;
  return false;
#endif
}

void unmap_file(const uint8_t* data, size_t bytes) {
#if defined(__unix__) || defined(__APPLE__)
  if (data) ::munmap(const_cast<uint8_t*>(data), bytes);
#else
  (void)data, (void)bytes;
#endif
}

uintptr_t PageRelease::page_size() {
#if defined(__unix__) || defined(__APPLE__)
  static const uintptr_t size = uintptr_t(::sysconf(_SC_PAGESIZE));
  return size;
#else
  return 4096;
#endif
}

void PageRelease::release_pages(void* begin, size_t bytes) {
#if defined(__unix__) || defined(__APPLE__)
  ::madvise(begin, bytes, MADV_DONTNEED);
#else
  (void)begin, (void)bytes;
#endif
}

}  // namespace

struct Asset::Storage {
  std::vector<uint8_t> bytes;  // a file image in memory (parse)
  const uint8_t* mapped = nullptr;  // or the file mapped read-only (read)
  size_t mapped_bytes = 0;
  AssetData data;              // from_data contents
  std::vector<ReliefPage> relief_pages;  // from_data: derived from data.heights
  Storage() = default;
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;
  ~Storage() { unmap_file(mapped, mapped_bytes); }
};

Asset Asset::from_data(AssetData data) {
  Asset a;
  a.storage_ = std::make_shared<Storage>();
  a.storage_->data = std::move(data);
  const AssetData& d = a.storage_->data;
  AssetView& v = a.view_;
  v.atlas_width = d.atlas_width;
  v.atlas_height = d.atlas_height;
  v.texel_size = d.texel_size;
  v.encoding = d.encoding;
  v.cameras = d.cameras;
  v.bake_options = d.bake_options;
  v.positions = {d.positions.data(), d.positions.size()};
  v.uvs = {d.uvs.data(), d.uvs.size()};
  v.indices = {d.indices.data(), d.indices.size()};
  v.texels = {d.texels.data(), d.texels.size()};
  v.sample_offsets = {d.sample_offsets.data(), d.sample_offsets.size()};
  v.samples8 = {d.samples8.data(), d.samples8.size()};
  v.samples_half = {d.samples_half.data(), d.samples_half.size()};
  v.pages = d.pages;
  v.texel_charts = {d.texel_charts.data(), d.texel_charts.size()};
  v.seam_crossings = {d.seam_crossings.data(), d.seam_crossings.size()};
  v.seam_radius = d.seam_radius;
  v.gutter = {d.gutter.data(), d.gutter.size()};
  if (!d.heights.empty()) {
    v.heights = {d.heights.data(), d.heights.size()};
    a.storage_->relief_pages = relief_pages_of(d.atlas_width, d.atlas_height, d.pages, v.texels, v.heights, d.relief_range);
    v.relief_pages = {a.storage_->relief_pages.data(), a.storage_->relief_pages.size()};
  }
  v.voxel_grid = d.voxel_grid;
  v.voxel_bricks = {d.voxel_bricks.data(), d.voxel_bricks.size()};
  return a;
}

Result<Asset> Asset::read(const std::string& path) {
  // Mapped read-only, so that opening the file costs no copy of it: the validation reads it
  // sequentially and drops what it has read (PageRelease); what the views are then used for is
  // read back from the page cache as it is touched. A file that cannot be mapped is read.
  auto storage = std::make_shared<Storage>();
  if (map_file(path, &storage->mapped, &storage->mapped_bytes)) return parse_storage(std::move(storage), path);
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  return parse(std::move(*bytes), path);
}

namespace {

// Counts past these are corruption, not something to allocate for.
constexpr uint32_t kMaxChunkCount = 4096;      // chunks in one file: far more than there are kinds
constexpr uint32_t kMaxCameraCount = 65535;    // samples name their camera in 16 bits
constexpr uint32_t kMaxCameraSide = 1u << 20;  // pixels, either side of a camera's image

// A file image: bytes in memory or mapped.
struct FileImage {
  const uint8_t* base = nullptr;
  size_t bytes = 0;
  const uint8_t* data() const { return base; }
  size_t size() const { return bytes; }
};

// crc32 of [data, data + bytes) in windows, each dropped from a mapping once read.
uint32_t checksum(const uint8_t* data, uint64_t bytes, PageRelease* release) {
  uint32_t crc = 0;
  for (uint64_t at = 0; at < bytes;) {
    const uint64_t n = std::min<uint64_t>(bytes - at, PageRelease::kWindow);
    crc = crc32(data + at, size_t(n), crc);
    if (release) release->drop(data + at, data + at + n);
    at += n;
  }
  return crc;
}

// The header of a file image, checked: magic number, checksum, version, and the file's size
// against the bytes there are.
Status read_header(const FileImage& bytes, FileHeader* out) {
  if (bytes.size() < sizeof(FileHeader)) {
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) != 0)
      return Status::error("not a machtex asset (bad magic number)");
    return Status::error("truncated: " + std::to_string(bytes.size()) + " bytes is shorter than the header");
  }
  FileHeader& h = *out;
  std::memcpy(&h, bytes.data(), sizeof(h));
  if (std::memcmp(h.magic, kMagic, 8) != 0) return Status::error("not a machtex asset (bad magic number)");
  if (h.header_crc != crc32(&h, offsetof(FileHeader, header_crc)))
    return Status::error("corrupt: header checksum mismatch");
  if (h.version > kAssetFormatVersion)
    return Status::error("format version " + std::to_string(h.version) + " is newer than this reader (" +
                         std::to_string(kAssetFormatVersion) + "); update machtex");
  if (h.version == 0) return Status::error("corrupt: format version 0");
  if (h.file_bytes != bytes.size()) {
    if (h.file_bytes > bytes.size())
      return Status::error("truncated: " + std::to_string(bytes.size()) + " of " +
                           std::to_string(h.file_bytes) + " bytes");
    return Status::error("corrupt: " + std::to_string(bytes.size() - h.file_bytes) +
                         " unexpected bytes after the end of the asset");
  }
  return Status::ok();
}

// The chunk table of a file image by tag: every chunk aligned, inside the file after the table,
// its checksum right and its tag once; the chunks every asset has present.
class ChunkIndex {
 public:
  Status read(const FileImage& bytes, const FileHeader& h, PageRelease* release) {
    if (h.chunk_count > kMaxChunkCount) return Status::error("corrupt: implausible chunk count");
    // Compared without adding to the offset first: an offset near 2^64 would wrap the sum around.
    if (h.table_offset < sizeof(FileHeader) || h.table_offset > bytes.size() ||
        uint64_t(h.chunk_count) * sizeof(ChunkEntry) > bytes.size() - h.table_offset)
      return Status::error("corrupt: chunk table outside the file");
    const uint64_t table_end = h.table_offset + uint64_t(h.chunk_count) * sizeof(ChunkEntry);
    table_.resize(h.chunk_count);
    if (!table_.empty())  // memcpy's pointers must not be null, even for 0 bytes
      std::memcpy(table_.data(), bytes.data() + h.table_offset, table_.size() * sizeof(ChunkEntry));
    if (h.table_crc != crc32(table_.data(), table_.size() * sizeof(ChunkEntry)))
      return Status::error("corrupt: chunk table checksum mismatch");
    for (size_t i = 0; i < table_.size(); ++i) {
      const ChunkEntry& e = table_[i];
      const std::string tag = tag_string(e.tag);
      if (e.offset % kAlign != 0) return Status::error("corrupt: chunk " + tag + " is not 64-byte aligned");
      if (e.offset < table_end || e.offset > bytes.size() || e.bytes > bytes.size() - e.offset)
        return Status::error("corrupt: chunk " + tag + " lies outside the file");
      if (checksum(bytes.data() + e.offset, e.bytes, release) != e.crc)
        return Status::error("corrupt: chunk " + tag + " checksum mismatch");
      if (!by_tag_.emplace(tag_value(e.tag), i).second) return Status::error("corrupt: duplicate chunk " + tag);
    }
    for (const char* tag : {"INFO", "STRS", "CAMS", "MPOS", "MUV0", "MIDX", "TEXL", "TOFF", "SMPL"})
      if (!find(tag)) return Status::error(std::string("corrupt: missing chunk ") + tag);
    return Status::ok();
  }

  // The chunk with this tag, or null.
  const ChunkEntry* find(const char* tag) const {
    auto it = by_tag_.find(tag_value(tag));
    return it == by_tag_.end() ? nullptr : &table_[it->second];
  }

  // The chunk with this tag (present) holds `count` records of `record` bytes.
  Status expect(const char* tag, uint64_t count, size_t record) const {
    const ChunkEntry* e = find(tag);
    if (!holds_records(*e, count, record))
      return Status::error(std::string("corrupt: chunk ") + tag + " has " + std::to_string(e->bytes) +
                           " bytes for " + std::to_string(e->count) + " records, expected " +
                           std::to_string(count) + " records of " + std::to_string(record) + " bytes");
    return Status::ok();
  }

 private:
  std::vector<ChunkEntry> table_;
  std::map<uint32_t, size_t> by_tag_;  // into table_
};

// The INFO record, checked, and the sizes of the chunks it counts.
Status read_info(const FileImage& bytes, const ChunkIndex& chunks, InfoRecord* out) {
  MACHTEX_RETURN_IF_ERROR(chunks.expect("INFO", 1, sizeof(InfoRecord)));
  InfoRecord& info = *out;
  std::memcpy(&info, bytes.data() + chunks.find("INFO")->offset, sizeof(info));
  if (info.encoding != uint32_t(SampleEncoding::srgb8) && info.encoding != uint32_t(SampleEncoding::half))
    return Status::error("unsupported sample encoding " + std::to_string(info.encoding));
  const SampleEncoding encoding = SampleEncoding(info.encoding);
  if (info.sample_bytes != sample_bytes_for(encoding)) return Status::error("corrupt: sample size mismatch");
  if (info.camera_count > kMaxCameraCount) return Status::error("corrupt: implausible camera count");

  MACHTEX_RETURN_IF_ERROR(chunks.expect("CAMS", info.camera_count, sizeof(CameraRecord)));
  MACHTEX_RETURN_IF_ERROR(chunks.expect("MPOS", info.vertex_count, sizeof(glm::vec3)));
  MACHTEX_RETURN_IF_ERROR(chunks.expect("MUV0", info.vertex_count, sizeof(glm::vec2)));
  MACHTEX_RETURN_IF_ERROR(chunks.expect("MIDX", info.index_count, sizeof(uint32_t)));
  MACHTEX_RETURN_IF_ERROR(chunks.expect("TEXL", info.texel_count, sizeof(TexelRecord)));
  if (info.texel_count > uint64_t(std::numeric_limits<uint32_t>::max()))
    return Status::error("corrupt: implausible texel count");
  MACHTEX_RETURN_IF_ERROR(chunks.expect("TOFF", info.texel_count + 1, sizeof(uint64_t)));
  MACHTEX_RETURN_IF_ERROR(chunks.expect("SMPL", info.sample_count, info.sample_bytes));
  const ChunkEntry* strs = chunks.find("STRS");
  if (strs->count != strs->bytes) return Status::error("corrupt: chunk STRS size mismatch");
  return Status::ok();
}

// The STRS chunk: strings are (offset, length) ranges of it.
struct StringChunk {
  const char* base;
  uint64_t bytes;
  bool get(uint32_t off, uint32_t len, std::string* out) const {
    if (uint64_t(off) + len > bytes) return false;
    out->assign(base + off, len);
    return true;
  }
};

// The cameras of the CAMS chunk, each checked (runtime/camera.h validate).
Status read_cameras(const uint8_t* base, const ChunkIndex& chunks, const StringChunk& strings, uint32_t count,
                    std::vector<Camera>* out) {
  out->resize(count);
  for (uint32_t i = 0; i < count; ++i) {
    CameraRecord r;
    std::memcpy(&r, base + chunks.find("CAMS")->offset + i * sizeof(CameraRecord), sizeof(r));
    Camera& c = (*out)[i];
    if (!strings.get(r.name_offset, r.name_bytes, &c.name) || !strings.get(r.image_offset, r.image_bytes, &c.image))
      return Status::error("corrupt: camera " + std::to_string(i) + " string outside the string table");
    if (r.width > kMaxCameraSide || r.height > kMaxCameraSide)
      return Status::error("corrupt: camera " + std::to_string(i) + " has an implausible size");
    c.width = int(r.width);
    c.height = int(r.height);
    c.fx = r.k[0]; c.fy = r.k[1]; c.cx = r.k[2]; c.cy = r.k[3]; c.skew = r.k[4];
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) c.R[col][row] = r.r[row * 3 + col];
    c.t = {r.t[0], r.t[1], r.t[2]};
    Distortion& q = c.distortion;
    q.k1 = r.dist[0]; q.k2 = r.dist[1]; q.p1 = r.dist[2]; q.p2 = r.dist[3];
    q.k3 = r.dist[4]; q.k4 = r.dist[5]; q.k5 = r.dist[6]; q.k6 = r.dist[7];
    Status s = validate(c);
    if (!s) return Status::error("corrupt: " + s.message());
  }
  return Status::ok();
}

// The bake options of the optional OPTS chunk.
Status read_bake_options(const uint8_t* base, const ChunkIndex& chunks, const StringChunk& strings,
                         std::vector<std::pair<std::string, std::string>>* out) {
  const ChunkEntry* opts = chunks.find("OPTS");
  if (!opts) return Status::ok();
  if (!holds_records(*opts, opts->count, sizeof(OptionRecord))) return Status::error("corrupt: chunk OPTS size mismatch");
  for (uint64_t i = 0; i < opts->count; ++i) {
    OptionRecord r;
    std::memcpy(&r, base + opts->offset + i * sizeof(OptionRecord), sizeof(r));
    std::pair<std::string, std::string> kv;
    if (!strings.get(r.key_offset, r.key_bytes, &kv.first) || !strings.get(r.value_offset, r.value_bytes, &kv.second))
      return Status::error("corrupt: bake option string outside the string table");
    out->push_back(std::move(kv));
  }
  return Status::ok();
}

// Points the view's tables into the file image (no copy): mesh, texels, samples, and the
// optional seam map and gutter, whose chunk sizes are checked.
Status map_tables(const uint8_t* base, const ChunkIndex& chunks, const InfoRecord& info, uint32_t version,
                  AssetView* view) {
  AssetView& v = *view;
  v.positions = {reinterpret_cast<const glm::vec3*>(base + chunks.find("MPOS")->offset), info.vertex_count};
  v.uvs = {reinterpret_cast<const glm::vec2*>(base + chunks.find("MUV0")->offset), info.vertex_count};
  v.indices = {reinterpret_cast<const uint32_t*>(base + chunks.find("MIDX")->offset), info.index_count};
  v.texels = {reinterpret_cast<const TexelRecord*>(base + chunks.find("TEXL")->offset), size_t(info.texel_count)};
  v.sample_offsets = {reinterpret_cast<const uint64_t*>(base + chunks.find("TOFF")->offset),
                      size_t(info.texel_count + 1)};
  const uint8_t* smpl = base + chunks.find("SMPL")->offset;
  if (v.encoding == SampleEncoding::srgb8)
    v.samples8 = {reinterpret_cast<const Sample8*>(smpl), size_t(info.sample_count)};
  else
    v.samples_half = {reinterpret_cast<const SampleHalf*>(smpl), size_t(info.sample_count)};
  v.pages = info.pages == 0 ? 1 : info.pages;
  v.seam_radius = info.seam_radius;
  const ChunkEntry* chrt = chunks.find("CHRT");
  const ChunkEntry* seam = chunks.find("SEAM");
  if ((chrt == nullptr) != (seam == nullptr)) return Status::error("corrupt: CHRT and SEAM chunks come together");
  if (chrt) {
    if (!holds_records(*chrt, info.texel_count, sizeof(uint32_t)))
      return Status::error("corrupt: chunk CHRT size mismatch");
    if (!holds_records(*seam, seam->count, sizeof(SeamCrossing))) return Status::error("corrupt: chunk SEAM size mismatch");
    v.texel_charts = {reinterpret_cast<const uint32_t*>(base + chrt->offset), size_t(chrt->count)};
    v.seam_crossings = {reinterpret_cast<const SeamCrossing*>(base + seam->offset), size_t(seam->count)};
  }
  if (const ChunkEntry* gutr = chunks.find("GUTR")) {
    if (!holds_records(*gutr, gutr->count, sizeof(GutterRecord))) return Status::error("corrupt: chunk GUTR size mismatch");
    v.gutter = {reinterpret_cast<const GutterRecord*>(base + gutr->offset), size_t(gutr->count)};
  }
  const ChunkEntry* hght = chunks.find("HGHT");
  const ChunkEntry* hpag = chunks.find("HPAG");
  if ((hght == nullptr) != (hpag == nullptr)) return Status::error("corrupt: relief: HGHT and HPAG chunks come together");
  if (hght) {
    if (!holds_records(*hght, info.texel_count, sizeof(float)))
      return Status::error("corrupt: relief: chunk HGHT holds " + std::to_string(hght->count) + " heights for " +
                           std::to_string(info.texel_count) + " texel records");
    if (!holds_records(*hpag, hpag->count, sizeof(ReliefPage)))
      return Status::error("corrupt: relief: chunk HPAG size mismatch");
    v.heights = {reinterpret_cast<const float*>(base + hght->offset), size_t(hght->count)};
    v.relief_pages = {reinterpret_cast<const ReliefPage*>(base + hpag->offset), size_t(hpag->count)};
  }
  const ChunkEntry* voxg = chunks.find("VOXG");
  const ChunkEntry* voxb = chunks.find("VOXB");
  if ((voxg == nullptr) != (voxb == nullptr)) return Status::error("corrupt: volume: VOXG and VOXB chunks come together");
  if (voxb) {
    if (version < 3) return Status::error("corrupt: volume chunks in a version " + std::to_string(version) + " file");
    if (!holds_records(*voxg, 1, sizeof(VoxelGrid))) return Status::error("corrupt: volume: chunk VOXG size mismatch");
    if (!holds_records(*voxb, voxb->count, sizeof(VoxelBrick)) || voxb->count == 0)
      return Status::error("corrupt: volume: chunk VOXB size mismatch");
    std::memcpy(&v.voxel_grid, base + voxg->offset, sizeof(VoxelGrid));
    v.voxel_bricks = {reinterpret_cast<const VoxelBrick*>(base + voxb->offset), size_t(voxb->count)};
  }
  return Status::ok();
}

}  // namespace

Result<Asset> Asset::parse(std::vector<uint8_t> bytes, const std::string& name) {
  auto storage = std::make_shared<Storage>();
  storage->bytes = std::move(bytes);
  return parse_storage(std::move(storage), name);
}

Result<Asset> Asset::parse_storage(std::shared_ptr<Storage> storage, const std::string& name) {
  auto fail = [&](const Status& s) { return Status::error(name + ": " + s.message()); };
  const FileImage image = storage->mapped ? FileImage{storage->mapped, storage->mapped_bytes}
                                          : FileImage{storage->bytes.data(), storage->bytes.size()};
  PageRelease release = storage->mapped ? PageRelease(image.base, image.bytes) : PageRelease();
  FileHeader h;
  ChunkIndex chunks;
  InfoRecord info;
  Status s = read_header(image, &h);
  if (s) s = chunks.read(image, h, &release);
  if (s) s = read_info(image, chunks, &info);
  if (!s) return fail(s);

  Asset a;
  a.storage_ = std::move(storage);
  a.file_bytes_ = image.size();
  const uint8_t* base = image.data();
  const ChunkEntry* strs = chunks.find("STRS");
  const StringChunk strings{reinterpret_cast<const char*>(base + strs->offset), strs->bytes};

  AssetView& v = a.view_;
  v.atlas_width = info.atlas_width;
  v.atlas_height = info.atlas_height;
  v.texel_size = info.texel_size;
  v.encoding = SampleEncoding(info.encoding);
  s = read_cameras(base, chunks, strings, info.camera_count, &v.cameras);
  if (s) s = read_bake_options(base, chunks, strings, &v.bake_options);
  if (s) s = map_tables(base, chunks, info, h.version, &v);
  if (!s) return fail(s);

  s = validate_tables(v.atlas_width, v.atlas_height, v.cameras.size(), info.vertex_count,
                      v.positions, v.uvs, v.indices, v.texels, v.sample_offsets, v.encoding,
                      v.samples8, v.samples_half, &release);
  if (s) s = validate_seams(v.atlas_width, v.atlas_height, v.pages, v.texels.size, v.texel_charts,
                            v.seam_crossings, v.seam_radius, &release);
  if (s) s = validate_gutter(v.atlas_width, v.atlas_height, v.texels, v.gutter, &release);
  if (s && v.has_relief())
    s = validate_relief(v.atlas_width, v.atlas_height, v.pages, v.texels, v.heights, v.relief_pages,
                        v.relief_pages.empty() ? 0.f : v.relief_pages[0].range, &release);
  if (s) s = validate_volume(v.atlas_width, v.atlas_height, v.pages, v.texels, v.texel_charts, v.gutter, v.voxel_grid,
                             v.voxel_bricks, &release);
  if (!s) return fail(Status::error("corrupt: " + s.message()));
  return a;
}

}  // namespace machtex
