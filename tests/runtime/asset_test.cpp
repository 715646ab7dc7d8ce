// The .mtex asset (runtime/asset.h): exact round trips, and a clear error (never a crash) for
// every kind of damaged file.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>

#include "common/test_util.h"
#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

using Bytes = std::vector<uint8_t>;

AssetData sample_data(SampleEncoding encoding) {
  test::PlaneAssetSpec spec;
  spec.width = 9;
  spec.height = 7;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(3);
  spec.cameras[1].skew = 0.5;
  spec.cameras[1].distortion.k1 = -0.1;
  spec.cameras[1].distortion.p2 = 1e-3;
  spec.cameras[2].image = "photos/cam_2.png";
  spec.on_proxy = [](int i, int j) { return (i + j) % 4 != 1; };
  spec.sees = [](int i, int j, int c) { return (i * 3 + j + c) % 3 != 0 && (i + j) % 7 != 2; };
  spec.sample = test::random_samples(5);
  AssetData d = test::make_plane_asset(spec);
  d.bake_options.push_back({"sigma_e", "1.5"});
  return d;
}

// The reader's view copied back into writer-side data.
AssetData to_data(const AssetView& v) {
  AssetData d;
  d.atlas_width = v.atlas_width;
  d.atlas_height = v.atlas_height;
  d.texel_size = v.texel_size;
  d.encoding = v.encoding;
  d.cameras = v.cameras;
  d.bake_options = v.bake_options;
  d.positions.assign(v.positions.begin(), v.positions.end());
  d.uvs.assign(v.uvs.begin(), v.uvs.end());
  d.indices.assign(v.indices.begin(), v.indices.end());
  d.texels.assign(v.texels.begin(), v.texels.end());
  d.sample_offsets.assign(v.sample_offsets.begin(), v.sample_offsets.end());
  d.samples8.assign(v.samples8.begin(), v.samples8.end());
  d.samples_half.assign(v.samples_half.begin(), v.samples_half.end());
  return d;
}

Bytes serialized(const AssetData& d) {
  auto bytes = serialize_asset(d);
  EXPECT_TRUE(bytes.is_ok()) << bytes.message();
  return bytes.is_ok() ? *bytes : Bytes();
}

// --- raw layout helpers (ASSET_FORMAT: 64-byte header, 32-byte chunk entries) ---
template <class T>
T get(const Bytes& b, size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}
template <class T>
void put(Bytes& b, size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}
struct Chunk {
  size_t entry;   // byte offset of its table entry
  size_t offset;  // of its data
  size_t bytes;
};
Chunk find_chunk(const Bytes& b, const char* tag) {
  const uint64_t table = get<uint64_t>(b, 24);
  const uint32_t count = get<uint32_t>(b, 32);
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = size_t(table) + 32 * i;
    if (std::memcmp(b.data() + e, tag, 4) == 0)
      return {e, size_t(get<uint64_t>(b, e + 8)), size_t(get<uint64_t>(b, e + 16))};
  }
  ADD_FAILURE() << "no chunk " << tag;
  return {0, 0, 0};
}
// Recomputes every checksum, so that a semantic error is what the reader must find.
void fix_checksums(Bytes& b) {
  const uint64_t table = get<uint64_t>(b, 24);
  const uint32_t count = get<uint32_t>(b, 32);
  if (b.size() < 64 || table + 32ull * count > b.size()) return;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = size_t(table) + 32 * i;
    const uint64_t off = get<uint64_t>(b, e + 8), len = get<uint64_t>(b, e + 16);
    if (off <= b.size() && len <= b.size() - off) put<uint32_t>(b, e + 4, crc32(b.data() + off, len));
  }
  put<uint32_t>(b, 36, crc32(b.data() + table, 32 * count));
  put<uint32_t>(b, 60, crc32(b.data(), 60));
}

std::string parse_error(Bytes b) {
  auto r = Asset::parse(std::move(b), "bad.mtex");
  return r.is_ok() ? std::string() : r.message();
}

void expect_same_view(const AssetData& d, const AssetView& v) {
  EXPECT_EQ(v.atlas_width, d.atlas_width);
  EXPECT_EQ(v.atlas_height, d.atlas_height);
  EXPECT_EQ(v.texel_size, d.texel_size);
  EXPECT_EQ(v.encoding, d.encoding);
  EXPECT_EQ(v.bake_options, d.bake_options);
  ASSERT_EQ(v.cameras.size(), d.cameras.size());
  for (size_t i = 0; i < d.cameras.size(); ++i) {
    const Camera &a = v.cameras[i], &b = d.cameras[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.image, b.image);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.fx, b.fx);
    EXPECT_EQ(a.fy, b.fy);
    EXPECT_EQ(a.cx, b.cx);
    EXPECT_EQ(a.cy, b.cy);
    EXPECT_EQ(a.skew, b.skew);
    EXPECT_EQ(a.R, b.R);
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.distortion.k1, b.distortion.k1);
    EXPECT_EQ(a.distortion.p2, b.distortion.p2);
  }
  ASSERT_EQ(v.texels.size, d.texels.size());
  EXPECT_EQ(0, std::memcmp(v.texels.data, d.texels.data(), d.texels.size() * sizeof(TexelRecord)));
  ASSERT_EQ(v.sample_offsets.size, d.sample_offsets.size());
  EXPECT_EQ(0, std::memcmp(v.sample_offsets.data, d.sample_offsets.data(), d.sample_offsets.size() * 8));
  ASSERT_EQ(v.samples8.size, d.samples8.size());
  ASSERT_EQ(v.samples_half.size, d.samples_half.size());
  if (!d.samples8.empty()) {
    EXPECT_EQ(0, std::memcmp(v.samples8.data, d.samples8.data(), d.samples8.size() * sizeof(Sample8)));
  }
  if (!d.samples_half.empty()) {
    EXPECT_EQ(0, std::memcmp(v.samples_half.data, d.samples_half.data(), d.samples_half.size() * sizeof(SampleHalf)));
  }
  ASSERT_EQ(v.positions.size, d.positions.size());
  for (size_t i = 0; i < d.positions.size(); ++i) EXPECT_EQ(v.positions[i], d.positions[i]);
  for (size_t i = 0; i < d.uvs.size(); ++i) EXPECT_EQ(v.uvs[i], d.uvs[i]);
  ASSERT_EQ(v.indices.size, d.indices.size());
  for (size_t i = 0; i < d.indices.size(); ++i) EXPECT_EQ(v.indices[i], d.indices[i]);
}

class AssetEncodings : public ::testing::TestWithParam<SampleEncoding> {};

TEST_P(AssetEncodings, WriteThenReadIsExact) {
  const AssetData d = sample_data(GetParam());
  const std::string path = test::scratch_dir() + "/a.mtex";
  ASSERT_TRUE(write_asset(path, d).is_ok());
  auto asset = Asset::read(path);
  ASSERT_TRUE(asset.is_ok()) << asset.message();
  expect_same_view(d, asset->view());
  const Bytes original = serialized(d);
  EXPECT_EQ(asset->file_bytes(), original.size());
  // Reading and writing again gives the same bytes.
  EXPECT_EQ(serialized(to_data(asset->view())), original);
  // Chunks are 64-byte aligned in the file.
  for (const char* tag : {"TEXL", "TOFF", "SMPL", "MPOS"}) EXPECT_EQ(find_chunk(original, tag).offset % 64, 0u);
  // from_data exposes the same view.
  expect_same_view(d, Asset::from_data(d).view());
}

Bytes file_bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The asset without its samples, and a writer that hands them over in pieces of `piece` samples.
template <class S>
std::function<Status(SampleSink&)> pieces_of(const std::vector<S>& samples, size_t piece) {
  return [&samples, piece](SampleSink& sink) {
    for (size_t at = 0; at < samples.size(); at += piece)
      MACHTEX_RETURN_IF_ERROR(sink.put(samples.data() + at, std::min(piece, samples.size() - at)));
    return Status::ok();
  };
}
AssetData frame_of(AssetData d) {
  d.samples8.clear();
  d.samples_half.clear();
  return d;
}

TEST_P(AssetEncodings, StreamedSamplesGiveWriteAssetsBytes) {
  const AssetData d = sample_data(GetParam());
  const std::string path = test::scratch_dir() + "/streamed.mtex";
  const Bytes original = serialized(d);
  for (size_t piece : {size_t(1), size_t(7), size_t(1) << 20}) {
    size_t bytes = 0;
    const Status s = GetParam() == SampleEncoding::srgb8
                         ? write_asset_streamed(path, frame_of(d), pieces_of(d.samples8, piece), &bytes)
                         : write_asset_streamed(path, frame_of(d), pieces_of(d.samples_half, piece), &bytes);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(bytes, original.size());
    EXPECT_EQ(file_bytes_of(path), original) << "pieces of " << piece;
  }
}

TEST(AssetWriter, StreamedSamplesAreCheckedAndAFailureLeavesNothing) {
  const AssetData d = sample_data(SampleEncoding::srgb8);
  ASSERT_GT(d.samples8.size(), 2u);
  const std::string path = test::scratch_dir() + "/bad-streamed.mtex";
  auto expect_refused = [&](const AssetData& frame, const std::function<Status(SampleSink&)>& writer, const char* needle) {
    std::remove(path.c_str());
    const Status s = write_asset_streamed(path, frame, writer);
    ASSERT_FALSE(s.is_ok()) << needle;
    EXPECT_EQ(s.message().rfind(path + ": ", 0), 0u) << s.message();
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
    EXPECT_FALSE(std::filesystem::exists(path)) << needle;
    for (const auto& e : std::filesystem::directory_iterator(test::scratch_dir()))
      EXPECT_EQ(e.path().filename().string().find("bad-streamed.mtex."), std::string::npos) << e.path();
  };
  const std::vector<Sample8> fewer(d.samples8.begin(), d.samples8.end() - 1);
  expect_refused(frame_of(d), pieces_of(fewer, 5), "the sample writer gave");
  std::vector<Sample8> more = d.samples8;
  more.push_back(d.samples8.back());
  expect_refused(frame_of(d), pieces_of(more, 5), "more samples than the sample offsets hold");
  std::vector<Sample8> bad_camera = d.samples8;
  bad_camera[1].camera = uint16_t(d.cameras.size());
  expect_refused(frame_of(d), pieces_of(bad_camera, 5), "names camera");
  const std::vector<SampleHalf> half(d.samples8.size());
  expect_refused(frame_of(d), pieces_of(half, 5), "another encoding");
  expect_refused(frame_of(d), [](SampleSink&) { return Status::error("the parts ran dry"); }, "the parts ran dry");
  expect_refused(d, pieces_of(d.samples8, 5), "holds samples");
}

TEST_P(AssetEncodings, MeetsTheSizeBudget) {
  // The asset format: 8-bit mode at most 10 bytes per sample plus 32 bytes per valid texel (plus the
  // small header, cameras and mesh).
  const AssetData d = sample_data(GetParam());
  const size_t per_sample = GetParam() == SampleEncoding::srgb8 ? 10 : 16;
  const size_t budget = per_sample * d.sample_count() + 32 * d.texels.size() + 64 * 1024;
  EXPECT_LE(serialized(d).size(), budget);
}

INSTANTIATE_TEST_SUITE_P(Encodings, AssetEncodings,
                         ::testing::Values(SampleEncoding::srgb8, SampleEncoding::half),
                         [](const auto& info) { return std::string(to_string(info.param)); });

#if defined(__linux__)
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kUnderAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kUnderAddressSanitizer = true;
#else
constexpr bool kUnderAddressSanitizer = false;
#endif
#else
constexpr bool kUnderAddressSanitizer = false;
#endif

// Peak resident bytes of this process since the last reset_peak_rss() (Linux /proc).
size_t peak_rss() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return size_t(std::stoull(line.substr(6))) * 1024;
  return 0;
}
bool reset_peak_rss() { return bool(std::ofstream("/proc/self/clear_refs") << "5"); }

TEST(AssetReader, OpeningAFileAddsLittleToPeakResidentMemory) {
  // The reader maps the file and checks it in one streaming pass that drops what it has read:
  // opening a 150 MiB asset adds at most a tenth of it to the peak, and the views still read every
  // byte exactly. (What a pass holds is a constant, not a share: the kernel maps the page cache's
  // large folios whole, a few MiB ahead of each of the arrays checked side by side.)
  test::PlaneAssetSpec spec;
  spec.width = 1024;
  spec.height = 1024;
  spec.cameras = test::arc_cameras(12);
  spec.sample = [](int i, int j, int c) {  // cheap, and every byte differs from its neighbours
    test::SampleValue v;
    v.t_n = {float((i * 7 + c) % 200) / 255.f, float((j * 5) % 200) / 255.f, 0.2f};
    v.t_m = {0.f, 0.01f, float((i + j + c) % 50) / 255.f};
    return v;
  };
  const std::string path = test::scratch_dir() + "/big.mtex";
  uint64_t expect_sum = 0;
  {
    const AssetData d = test::make_plane_asset(spec);
    for (const Sample8& s : d.samples8) expect_sum += s.t_n[0] + uint8_t(s.t_m[2]);
    ASSERT_TRUE(write_asset(path, d).is_ok());
  }
  std::ifstream probe(path, std::ios::binary | std::ios::ate);
  const size_t file_bytes = size_t(probe.tellg());
  ASSERT_GT(file_bytes, size_t(140) << 20);
  if (!reset_peak_rss() || peak_rss() == 0) GTEST_SKIP() << "this kernel does not reset the peak RSS";
  if (kUnderAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's shadow and quarantine are in the peak RSS";
  const size_t before = peak_rss();
  auto asset = Asset::read(path);
  ASSERT_TRUE(asset.is_ok()) << asset.message();
  const size_t opened = peak_rss();
  EXPECT_LE(opened - before, file_bytes / 10) << "file " << file_bytes << " bytes";
  uint64_t sum = 0;
  for (const Sample8& s : asset->view().samples8) sum += s.t_n[0] + uint8_t(s.t_m[2]);
  EXPECT_EQ(sum, expect_sum);
}
#endif

TEST(AssetReader, EmptyAndMissingFiles) {
  const std::string dir = test::scratch_dir();
  const std::string empty = dir + "/empty.mtex";
  std::ofstream(empty).close();
  auto r = Asset::read(empty);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.message().find("empty.mtex"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("truncated"), std::string::npos) << r.message();
  r = Asset::read(dir + "/missing.mtex");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.message().find("no such file"), std::string::npos) << r.message();
  r = Asset::read(dir);
  ASSERT_FALSE(r.is_ok());
}

TEST(AssetReader, TruncatedFiles) {
  const Bytes good = serialized(sample_data(SampleEncoding::srgb8));
  for (size_t size : {size_t(1), size_t(7), size_t(8), size_t(63), size_t(64), size_t(100),
                      good.size() / 2, good.size() - 1}) {
    Bytes b(good.begin(), good.begin() + long(size));
    const std::string e = parse_error(b);
    ASSERT_FALSE(e.empty()) << size;
    EXPECT_NE(e.find("truncated"), std::string::npos) << size << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_NE(parse_error(longer).find("unexpected bytes"), std::string::npos);
}

TEST(AssetReader, BadMagicAndNewerVersion) {
  Bytes b = serialized(sample_data(SampleEncoding::srgb8));
  Bytes bad = b;
  bad[1] = 'X';
  EXPECT_NE(parse_error(bad).find("bad magic"), std::string::npos);
  Bytes text(100, 'a');
  EXPECT_NE(parse_error(text).find("bad magic"), std::string::npos);
  Bytes newer = b;
  put<uint32_t>(newer, 8, kAssetFormatVersion + 1);
  put<uint32_t>(newer, 60, crc32(newer.data(), 60));
  const std::string e = parse_error(newer);
  EXPECT_NE(e.find("newer"), std::string::npos) << e;
  EXPECT_NE(e.find(std::to_string(kAssetFormatVersion + 1)), std::string::npos) << e;
}

TEST(AssetReader, FlippedByteInEveryChunkFailsItsChecksum) {
  const Bytes good = serialized(sample_data(SampleEncoding::srgb8));
  for (const char* tag : {"INFO", "STRS", "CAMS", "OPTS", "MPOS", "MUV0", "MIDX", "TEXL", "TOFF", "SMPL"}) {
    const Chunk c = find_chunk(good, tag);
    ASSERT_GT(c.bytes, 0u) << tag;
    for (size_t at : {c.offset, c.offset + c.bytes / 2, c.offset + c.bytes - 1}) {
      Bytes b = good;
      b[at] ^= 0x10;
      const std::string e = parse_error(b);
      EXPECT_NE(e.find(std::string("chunk ") + tag + " checksum mismatch"), std::string::npos) << e;
    }
  }
  Bytes table = good;
  table[64 + 5] ^= 1;
  EXPECT_NE(parse_error(table).find("chunk table checksum"), std::string::npos);
  Bytes header = good;
  header[20] ^= 1;
  EXPECT_NE(parse_error(header).find("header checksum"), std::string::npos);
}

TEST(AssetReader, SemanticErrorsBehindValidChecksums) {
  const AssetData d = sample_data(SampleEncoding::srgb8);
  const Bytes good = serialized(d);
  {  // last sample offset beyond the sample array
    Bytes b = good;
    const Chunk c = find_chunk(b, "TOFF");
    put<uint64_t>(b, c.offset + c.bytes - 8, uint64_t(1) << 40);
    fix_checksums(b);
    const std::string e = parse_error(b);
    EXPECT_NE(e.find("sample offset"), std::string::npos) << e;
  }
  {  // a middle offset going backwards
    Bytes b = good;
    const Chunk c = find_chunk(b, "TOFF");
    put<uint64_t>(b, c.offset + 8 * 3, uint64_t(d.sample_count()) + 5);
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("sample range"), std::string::npos) << parse_error(b);
  }
  {  // a sample naming a camera that does not exist
    Bytes b = good;
    const Chunk c = find_chunk(b, "SMPL");
    put<uint16_t>(b, c.offset + 10 * 2, uint16_t(99));
    fix_checksums(b);
    const std::string e = parse_error(b);
    EXPECT_NE(e.find("camera 99"), std::string::npos) << e;
  }
  {  // a mesh index out of range
    Bytes b = good;
    const Chunk c = find_chunk(b, "MIDX");
    put<uint32_t>(b, c.offset, 1000u);
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("out of range"), std::string::npos) << parse_error(b);
  }
  {  // a chunk pointing outside the file
    Bytes b = good;
    const Chunk c = find_chunk(b, "SMPL");
    put<uint64_t>(b, c.entry + 8, uint64_t(b.size()) + 64 * 10);
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("outside the file"), std::string::npos) << parse_error(b);
  }
  {  // a texel outside the atlas
    Bytes b = good;
    const Chunk c = find_chunk(b, "TEXL");
    put<uint32_t>(b, c.offset + c.bytes - 24, 9u * 7u);
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("outside the atlas"), std::string::npos) << parse_error(b);
  }
  {  // the unseen flag disagreeing with the samples
    Bytes b = good;
    const Chunk c = find_chunk(b, "TEXL");
    put<uint16_t>(b, c.offset + 20, uint16_t(get<uint16_t>(b, c.offset + 20) ^ kTexelUnseen));
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("unseen flag"), std::string::npos) << parse_error(b);
  }
  {  // an unknown encoding
    Bytes b = good;
    const Chunk c = find_chunk(b, "INFO");
    put<uint32_t>(b, c.offset + 8, 7u);
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("encoding"), std::string::npos) << parse_error(b);
  }
  {  // a camera with a non-orthonormal rotation
    Bytes b = good;
    const Chunk c = find_chunk(b, "CAMS");
    put<double>(b, c.offset + 32 + 40, 3.0);  // r[0]
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("orthonormal"), std::string::npos) << parse_error(b);
  }
}

TEST(AssetReader, NoByteFlipCrashesTheReader) {
  // Every byte flipped once, with the checksums left stale (must fail or, for padding, pass)
  // and recomputed (the structure checks must catch it). Run under the sanitizers for the
  // strongest form of "never a crash".
  AssetData d = sample_data(SampleEncoding::srgb8);
  const Bytes good = serialized(d);
  std::mt19937 rng(1);
  for (size_t at = 0; at < good.size(); ++at) {
    Bytes b = good;
    b[at] ^= uint8_t(1u << (rng() % 8));
    auto stale = Asset::parse(b, "x");
    if (stale.is_ok()) {
      EXPECT_EQ(stale->view().texels.size, d.texels.size());
    }
    fix_checksums(b);
    auto fixed = Asset::parse(std::move(b), "x");
    if (!fixed.is_ok()) {
      EXPECT_FALSE(fixed.message().empty());
    }
  }
}

// Inputs the fuzz target found (tests/fuzz/asset_fuzz.cpp; the corpus holds each as found), and
// the overflow its harness brought to light.

TEST(AssetReader, AChunkTableOffsetNear2To64IsOutsideTheFile) {
  // corpus/asset/crash-eeaad59d...: table_offset + chunk_count * 32 wrapped around to a small
  // number, passed the bounds check, and the table was copied from before the file's bytes.
  Bytes b = serialized(sample_data(SampleEncoding::srgb8));
  put<uint64_t>(b, 24, ~uint64_t(0) - 31);
  put<uint32_t>(b, 60, crc32(b.data(), 60));  // a valid header checksum: the bounds must catch it
  EXPECT_NE(parse_error(b).find("corrupt: chunk table outside the file"), std::string::npos) << parse_error(b);
}

TEST(AssetReader, AnEmptyChunkTableIsCorrupt) {
  // corpus/asset/crash-d4e583f1...: a chunk count of 0 handed memcpy a null pointer (UBSan).
  Bytes b = serialized(sample_data(SampleEncoding::srgb8));
  put<uint32_t>(b, 32, 0u);
  fix_checksums(b);
  EXPECT_NE(parse_error(b).find("corrupt: missing chunk INFO"), std::string::npos) << parse_error(b);
}

TEST(AssetReader, RecordCountsThatWrapAroundAreCorrupt) {
  // A record count near 2^64 times the record size wraps around to the chunk's true byte size:
  // the size checks passed, and the spans over the file ran 2^63 records past its end.
  const AssetData d = sample_data(SampleEncoding::srgb8);
  const Bytes good = serialized(d);
  const uint64_t wrap = uint64_t(1) << 63;  // 10 * 2^63 and 16 * 2^63 are 0 modulo 2^64
  {
    Bytes b = good;
    const Chunk smpl = find_chunk(b, "SMPL"), info = find_chunk(b, "INFO"), toff = find_chunk(b, "TOFF");
    const uint64_t count = get<uint64_t>(b, smpl.entry + 24) + wrap;
    put<uint64_t>(b, smpl.entry + 24, count);
    put<uint64_t>(b, info.offset + 24, count);               // InfoRecord::sample_count
    put<uint64_t>(b, toff.offset + toff.bytes - 8, count);   // the last texel's samples run to it
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("corrupt: chunk SMPL has"), std::string::npos) << parse_error(b);
  }
  {
    Bytes b = good;
    const Chunk opts = find_chunk(b, "OPTS");
    put<uint64_t>(b, opts.entry + 24, get<uint64_t>(b, opts.entry + 24) + (uint64_t(1) << 60));  // 16 * 2^60
    fix_checksums(b);
    EXPECT_NE(parse_error(b).find("corrupt: chunk OPTS size mismatch"), std::string::npos) << parse_error(b);
  }
}

TEST(AssetData, ValidationRejectsBrokenInvariants) {
  const AssetData good = sample_data(SampleEncoding::srgb8);
  ASSERT_TRUE(validate_asset_data(good).is_ok());
  auto rejects = [](AssetData d, const char* what) {
    const Status s = validate_asset_data(d);
    EXPECT_FALSE(s.is_ok()) << what;
    EXPECT_FALSE(serialize_asset(d).is_ok()) << what;
  };
  AssetData d = good;
  std::swap(d.texels[1], d.texels[2]);
  rejects(d, "unsorted texels");
  d = good;
  d.sample_offsets.pop_back();
  rejects(d, "offsets count");
  d = good;
  d.indices.push_back(0);
  rejects(d, "indices not a multiple of 3");
  d = good;
  d.texels[0].position[1] = std::numeric_limits<float>::quiet_NaN();
  rejects(d, "NaN position");
  d = good;
  d.cameras[0].R[0][0] = 2;
  rejects(d, "bad camera");
  d = good;
  d.samples_half.push_back(SampleHalf{});
  rejects(d, "samples of the wrong encoding");
  d = good;
  for (size_t k = 0; k < d.texels.size(); ++k)
    if (d.sample_offsets[k + 1] - d.sample_offsets[k] >= 2) {
      std::swap(d.samples8[d.sample_offsets[k]], d.samples8[d.sample_offsets[k] + 1]);
      break;
    }
  rejects(d, "cameras not ascending");
  d = good;
  d.samples8[0].t_n[0] = 250;
  d.samples8[0].t_m[0] = 20;
  rejects(d, "t_n + t_m beyond 255");
  d = good;
  d.atlas_width = 0;
  rejects(d, "zero atlas");
}

TEST(AssetEncodingHelpers, SampleEncodingNamesParseBack) {
  for (SampleEncoding e : {SampleEncoding::srgb8, SampleEncoding::half}) {
    SampleEncoding parsed = e == SampleEncoding::srgb8 ? SampleEncoding::half : SampleEncoding::srgb8;
    EXPECT_TRUE(parse_sample_encoding(to_string(e), &parsed));
    EXPECT_EQ(parsed, e);
  }
  SampleEncoding untouched = SampleEncoding::half;
  for (const char* bad : {"", "SRGB8", "float", "half "}) {
    EXPECT_FALSE(parse_sample_encoding(bad, &untouched)) << bad;
    EXPECT_EQ(untouched, SampleEncoding::half);
  }
}

TEST(AssetEncodingHelpers, HalfRoundTripsEveryFiniteCode) {
  for (uint32_t code = 0; code < 65536; ++code) {
    if ((code & 0x7c00u) == 0x7c00u) continue;
    const float f = half_to_float(uint16_t(code));
    ASSERT_EQ(float_to_half(f), uint16_t(code)) << code;
  }
  EXPECT_EQ(half_to_float(float_to_half(1.f)), 1.f);
  EXPECT_EQ(float_to_half(1e6f), 0x7c00u);  // overflow -> inf
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::numeric_limits<float>::quiet_NaN()))));
}

TEST(AssetEncodingHelpers, OctahedralNormalsAndCrc) {
  std::mt19937 rng(2);
  std::normal_distribution<float> g;
  for (int i = 0; i < 2000; ++i) {
    const glm::vec3 n = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
    int16_t e[2];
    encode_normal_oct(n, e);
    EXPECT_GT(glm::dot(decode_normal_oct(e), n), 1.f - 1e-6f);
  }
  const char* check = "123456789";
  EXPECT_EQ(crc32(check, 9), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(crc32(check + 4, 5, crc32(check, 4)), 0xCBF43926u);
}

}  // namespace
}  // namespace machtex
