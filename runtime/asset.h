#pragma once
// The .mtex asset: the one contract between the offline baker and every runtime.
// Byte layout and validation rules: runtime/ASSET_FORMAT.md (keep the two in step).
//
// Writer side: fill an AssetData (owning vectors) and call write_asset. Reader side:
// Asset::read validates everything (sizes, offsets, indices, checksums, versions) and returns a
// clear error for a truncated, corrupt or newer-version file; on success, view() exposes the
// chunks in place, without copying them.

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

constexpr uint32_t kAssetFormatVersion = 3;  // 2: atlas pages, the seam map (relief: optional chunks);
                                             // 3: volume assets (atlas assets are still written as 2)

enum class SampleEncoding : uint32_t {
  srgb8 = 1,  // Sample8: t_n as sRGB code values, t_m as a signed sRGB code difference
  half = 2,   // SampleHalf: t_n and t_m as linear-light IEEE half floats (HDR photos)
};
const char* to_string(SampleEncoding encoding);
// "srgb8" or "half" (to_string's names) -> the encoding; false for anything else.
bool parse_sample_encoding(const std::string& text, SampleEncoding* out);

// Per valid atlas texel (a texel centre on the proxy surface). 24 bytes.
struct TexelRecord {
  uint32_t texel;        // y * atlas_width + x
  float position[3];     // world-space surface point, metres
  int16_t normal[2];     // unit surface normal, octahedral encoding, snorm16
  uint16_t flags;        // TexelFlags
  uint16_t reserved;     // 0
};
static_assert(sizeof(TexelRecord) == 24, "TexelRecord layout");

enum TexelFlags : uint16_t {
  kTexelUnseen = 1u << 0,  // no camera sees this texel (it has no samples)
};

// One (texel, visible camera) sample in srgb8 encoding. 10 bytes.
// Reconstruction: t (sRGB code) = t_n[c] + t_m[c], always in 0..255 by construction, so
// t_m in linear light = lin(t_n + t_m) - lin(t_n).
struct Sample8 {
  uint16_t camera;  // index into the asset's cameras
  uint8_t t_n[3];   // sRGB-encoded t_n, code values 0..255
  int8_t t_m[3];    // t - t_n in sRGB code values (scale 1/255 of the encoded range)
  uint8_t weight;   // the photo's feathered border weight (alpha projector), 0..255 -> 0..1
  uint8_t reserved; // 0
};
static_assert(sizeof(Sample8) == 10, "Sample8 layout");

// One sample in half encoding. 16 bytes.
struct SampleHalf {
  uint16_t camera;
  uint16_t weight;  // unorm16
  uint16_t t_n[3];  // IEEE 754 binary16, linear light
  uint16_t t_m[3];  // IEEE 754 binary16, linear light, signed
};
static_assert(sizeof(SampleHalf) == 16, "SampleHalf layout");

// The seam map: where a chart's surface continues beyond its border. For a texel
// position (x, y) outside chart `chart` but within the seam radius of it (possibly beyond the
// atlas's edge, so x and y are signed), the surface reached by stepping from the chart's texels
// onto (x, y) lies in chart `target_chart` at continuous texel coordinates `target` (texel (x, y)
// has its centre at (x + 0.5, y + 0.5)); `rotation` is the (cos, sin) of the rotation from
// `chart`'s texel axes to `target_chart`'s, so a filter can turn directions as it crosses.
// 32 bytes. Crossings are sorted by (chart, y, x), each once.
struct SeamCrossing {
  int32_t x;
  int32_t y;
  uint32_t chart;
  uint32_t target_chart;
  float target[2];
  float rotation[2];
};
static_assert(sizeof(SeamCrossing) == 32, "SeamCrossing layout");
inline bool seam_crossing_less(const SeamCrossing& a, const SeamCrossing& b) {
  if (a.chart != b.chart) return a.chart < b.chart;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// A gutter texel: an atlas texel that is not valid but lies next to a chart, and the
// texel record whose data it repeats (the nearest texel of that chart). A runtime fills it from
// its source after blending (dilation), so that bilinear sampling of the blended texture near a
// chart border never reads another chart or empty space. 8 bytes, strictly ascending by texel.
struct GutterRecord {
  uint32_t texel;   // y * atlas_width + x; not a TEXL texel
  uint32_t source;  // index into the texel records
};
static_assert(sizeof(GutterRecord) == 8, "GutterRecord layout");

// Relief (optional, runtime/relief.h): per atlas page, the range of the texels' heights, so that
// a runtime knows where along a viewer's ray the displaced surface can be. 16 bytes.
struct ReliefPage {
  float h_min;     // smallest height of the page's texel records, metres (0 for an empty page)
  float h_max;     // largest
  float range;     // the bake's bound: every |height| <= range (the same on every page)
  uint32_t reserved;  // 0
};
static_assert(sizeof(ReliefPage) == 16, "ReliefPage layout");

// ---- Volume assets (ASSET_FORMAT.md "Volume assets"; the index: runtime/voxel_index.h) ----
// Records per row of a volume asset's texel layout (its atlas_width).
constexpr uint32_t kVolumeRowTexels = 2048;
// Brick coordinates lie in (-kVoxelBrickLimit, kVoxelBrickLimit), so that every voxel coordinate,
// 8 * brick + 7, and every neighbour's fits an int32.
constexpr int32_t kVoxelBrickLimit = 1 << 27;

// Chunk VOXG (32 bytes): the grid. Voxel (i, j, k) is the cube origin + voxel_size * [i, i + 1) x
// [j, j + 1) x [k, k + 1), world metres.
struct VoxelGrid {
  float origin[3];
  float voxel_size;        // metres, > 0
  uint32_t reserved[4];    // 0
};
static_assert(sizeof(VoxelGrid) == 32, "VoxelGrid layout");

// Chunk VOXB, one per brick that holds a voxel (80 bytes). Voxel (8x + a, 8y + b, 8z + c), a, b, c
// in 0..7, is in the brick when bit a + 8 b of occupancy[c] is set; the brick's voxels are the
// records first, first + 1, ... in the order of those bits (c, then b, then a ascending).
struct VoxelBrick {
  int32_t x, y, z;
  uint32_t first;
  uint64_t occupancy[8];
};
static_assert(sizeof(VoxelBrick) == 80, "VoxelBrick layout");

// Octahedral normal encoding (Cigolle et al. 2014, "A Survey of Efficient Representations for
// Independent Unit Vectors").
void encode_normal_oct(const glm::vec3& n, int16_t out[2]);
glm::vec3 decode_normal_oct(const int16_t in[2]);

uint16_t float_to_half(float f);
float half_to_float(uint16_t h);

// Owning, writer-side contents of an asset.
struct AssetData {
  uint32_t atlas_width = 0;
  uint32_t atlas_height = 0;
  float texel_size = 0;  // metres per texel (informative)
  SampleEncoding encoding = SampleEncoding::srgb8;
  std::vector<Camera> cameras;
  std::vector<std::pair<std::string, std::string>> bake_options;  // key, value (informative)
  // The proxy mesh with its atlas UVs (uv origin top-left, docs/method.md "Conventions"), triangles.
  std::vector<glm::vec3> positions;
  std::vector<glm::vec2> uvs;
  std::vector<uint32_t> indices;
  // Texels sorted by `texel`, each once; samples of texel k are
  // [sample_offsets[k], sample_offsets[k+1]), in ascending camera order.
  std::vector<TexelRecord> texels;
  std::vector<uint64_t> sample_offsets;  // texels.size() + 1 entries, first 0
  std::vector<Sample8> samples8;         // encoding == srgb8
  std::vector<SampleHalf> samples_half;  // encoding == half
  // Atlas pages, stacked vertically: page p is rows [p * atlas_height / pages, (p + 1) * ...).
  uint32_t pages = 1;
  // The seam map (optional: both empty when the atlas has none).
  std::vector<uint32_t> texel_charts;  // chart id per texel record
  std::vector<SeamCrossing> seam_crossings;
  float seam_radius = 0;               // texels: crossings exist within this distance of a chart
  // The gutters around the charts (optional: empty = no dilation).
  std::vector<GutterRecord> gutter;
  // Relief (optional: empty = the proxy as it is). Per texel record, the height of the surface
  // above the proxy along the record's normal, metres (|h| <= relief_range); the samples of a
  // record with a height were taken where the cameras see position + h * normal. The writer
  // derives the per-page bounds (ReliefPage) itself.
  std::vector<float> heights;
  float relief_range = 0;  // metres, > 0 when heights are given
  // A volume asset (optional: no bricks = an atlas asset): texel record r is voxel r of the brick
  // table, its texel r itself, in rows of kVolumeRowTexels (atlas_width; atlas_height the rows
  // the records fill; one page, no seam map, no gutter).
  VoxelGrid voxel_grid{};
  std::vector<VoxelBrick> voxel_bricks;

  size_t sample_count() const {
    return encoding == SampleEncoding::srgb8 ? samples8.size() : samples_half.size();
  }
};

template <class T>
struct Span {
  const T* data = nullptr;
  size_t size = 0;
  const T* begin() const { return data; }
  const T* end() const { return data + size; }
  const T& operator[](size_t i) const { return data[i]; }
  bool empty() const { return size == 0; }
};

// Non-owning view of an asset's contents (into a loaded file or an AssetData).
struct AssetView {
  uint32_t atlas_width = 0;
  uint32_t atlas_height = 0;
  float texel_size = 0;
  SampleEncoding encoding = SampleEncoding::srgb8;
  std::vector<Camera> cameras;  // decoded (small)
  std::vector<std::pair<std::string, std::string>> bake_options;
  Span<glm::vec3> positions;
  Span<glm::vec2> uvs;
  Span<uint32_t> indices;
  Span<TexelRecord> texels;
  Span<uint64_t> sample_offsets;
  Span<Sample8> samples8;
  Span<SampleHalf> samples_half;
  uint32_t pages = 1;
  Span<uint32_t> texel_charts;
  Span<SeamCrossing> seam_crossings;
  float seam_radius = 0;
  Span<GutterRecord> gutter;
  Span<float> heights;             // empty = no relief
  Span<ReliefPage> relief_pages;   // one per page when heights are present
  bool has_relief() const { return !heights.empty(); }
  VoxelGrid voxel_grid{};          // a volume asset's grid (all 0 for an atlas asset)
  Span<VoxelBrick> voxel_bricks;   // empty = an atlas asset
  bool is_volume() const { return !voxel_bricks.empty(); }

  size_t sample_count() const {
    return encoding == SampleEncoding::srgb8 ? samples8.size : samples_half.size;
  }
};

// An asset in memory: owns its storage; view() points into it. Movable, not copyable.
class Asset {
 public:
  // Reads and fully validates a .mtex file. Errors name the file and the problem. The file is
  // mapped read-only rather than copied (the views point into the mapping; opening it keeps a
  // few MiB of it resident, not the file): it must not be changed in place while the asset is
  // open (machtex's writers replace a file by renaming a new one over it, which is safe).
  static Result<Asset> read(const std::string& path);
  // Parses and validates an in-memory file image (as read() does after loading the bytes).
  static Result<Asset> parse(std::vector<uint8_t> bytes, const std::string& name = "<memory>");
  // Wraps writer-side data without serialising it (tests, the demo's in-process playback).
  static Asset from_data(AssetData data);

  const AssetView& view() const { return view_; }
  size_t file_bytes() const { return file_bytes_; }

  Asset(Asset&&) = default;
  Asset& operator=(Asset&&) = default;

 private:
  Asset() = default;
  struct Storage;
  static Result<Asset> parse_storage(std::shared_ptr<Storage> storage, const std::string& name);
  std::shared_ptr<Storage> storage_;
  AssetView view_;
  size_t file_bytes_ = 0;
};

// Serialises `data` (which must satisfy the rules above; violations are reported, not written)
// into a file image.
Result<std::vector<uint8_t>> serialize_asset(const AssetData& data);
// Writes the asset to `path` through a temporary file renamed into place: the bytes of
// serialize_asset, streamed chunk by chunk (no second copy in memory). `file_bytes`, when given,
// receives the file's size.
Status write_asset(const std::string& path, const AssetData& data, size_t* file_bytes = nullptr);

// Ok for an atlas asset. For a volume asset (AssetView::is_volume), the one line that a tool which
// takes atlas assets only gives, naming `name` (the file): `machtex export`, `crossfade` and
// `relief-mesh` for now (render_asset_view and Playback draw volume assets).
Status require_atlas_asset(const AssetView& asset, const std::string& name);

// Where write_asset_streamed's sample writer puts the samples: texel record by record in order
// (the frame's sample_offsets), in pieces of any size, of the asset's encoding. Each sample is
// checked as validate_asset_data checks samples; the first error is returned (and should be
// returned by the writer, which write_asset_streamed then reports).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual Status put(const Sample8* samples, size_t count) = 0;
  virtual Status put(const SampleHalf* samples, size_t count) = 0;
};
// write_asset with the samples streamed instead of held: `frame` is the asset without its samples
// (samples8 and samples_half empty; sample_offsets, texel flags and everything else complete), and
// `write_samples` is called once to hand the sink all sample_offsets.back() samples. The same
// bytes as write_asset of the whole data; on any error (the frame's, the writer's, too few
// samples) nothing is left at `path`.
Status write_asset_streamed(const std::string& path, const AssetData& frame,
                            const std::function<Status(SampleSink&)>& write_samples, size_t* file_bytes = nullptr);

// Checks the AssetData invariants the reader enforces (sizes, sorting, indices, finiteness).
Status validate_asset_data(const AssetData& data);

// CRC-32 (ISO-HDLC / zlib polynomial 0xEDB88320), as used for every chunk.
uint32_t crc32(const void* data, size_t bytes, uint32_t crc = 0);

}  // namespace machtex
