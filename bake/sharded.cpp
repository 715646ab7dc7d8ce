// Sharded bakes (sharded.h): the streamed bake's passes (detail/streamed.h) over one shard's
// cameras, their outputs in part files (part_file.h), and the reduce and the merge over every
// shard's parts.

#include "bake/sharded.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "bake/detail/photo_files.h"
#include "bake/detail/streamed.h"
#include "bake/part_file.h"
#include "bake/photos.h"
#include "runtime/check.h"
#include "runtime/file_util.h"
#include "runtime/timing.h"

namespace machtex {

using detail::CameraSamples;
using detail::ExposureObservation;
using json = nlohmann::json;

namespace {


uint32_t float_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float bits_float(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// ---- Origins: what a part is made from (sharded.h) ------------------------------------------

// The relief estimate's figures in an atlas part (its heights are a chunk of their own).
json relief_json(const ReliefEstimate& e) {
  return {{"range_bits", float_bits(e.range)},     {"confident_texels", e.confident_texels},
          {"filled_texels", e.filled_texels},      {"folded_texels", e.folded_texels},
          {"regions", e.regions},                  {"kept_regions", e.kept_regions},
          {"kept_texels", e.kept_texels},          {"checked_samples", e.checked_samples},
          {"heldout_rms_proxy", e.heldout_rms_proxy}, {"heldout_rms_relief", e.heldout_rms_relief},
          {"heldout_rms_kept", e.heldout_rms_kept}, {"seconds", e.seconds}};
}
ReliefEstimate relief_from(const json& j) {
  ReliefEstimate e;
  e.range = bits_float(j.at("range_bits").get<uint32_t>());
  e.confident_texels = j.at("confident_texels").get<size_t>();
  e.filled_texels = j.at("filled_texels").get<size_t>();
  e.folded_texels = j.at("folded_texels").get<size_t>();
  e.regions = j.at("regions").get<size_t>();
  e.kept_regions = j.at("kept_regions").get<size_t>();
  e.kept_texels = j.at("kept_texels").get<size_t>();
  e.checked_samples = j.at("checked_samples").get<size_t>();
  e.heldout_rms_proxy = j.at("heldout_rms_proxy").get<double>();
  e.heldout_rms_relief = j.at("heldout_rms_relief").get<double>();
  e.heldout_rms_kept = j.at("heldout_rms_kept").get<double>();
  e.seconds = j.at("seconds").get<double>();
  return e;
}

json identity_json(const BakeIdentity& id) {
  json fields = json::array();
  for (const auto& [k, v] : id.fields) fields.push_back({k, v});
  return {{"key", id.key()}, {"fields", std::move(fields)}};
}

BakeIdentity identity_from(const json& j) {
  BakeIdentity id;
  if (j.is_object() && j.contains("fields") && j["fields"].is_array())
    for (const json& f : j["fields"])
      if (f.is_array() && f.size() == 2 && f[0].is_string() && f[1].is_string())
        id.fields.emplace_back(f[0].get<std::string>(), f[1].get<std::string>());
  return id;
}

json stamp_json(const FileStamp& s) { return {s.path, s.bytes, s.mtime_ns}; }

struct PartRef {
  std::string role;  // "atlas", "gains", "exposure"
  std::string path;
  std::string digest;
};

json origin_json(const std::string& kind, const BakeIdentity& bake, ShardId shard, const std::vector<FileStamp>& files,
                 const std::vector<PartRef>& parts) {
  json f = json::array(), p = json::array();
  for (const FileStamp& s : files) f.push_back(stamp_json(s));
  for (const PartRef& r : parts) p.push_back({{"role", r.role}, {"path", r.path}, {"digest", r.digest}});
  return {{"kind", kind},  {"machtex", machtex_version()},  {"bake", identity_json(bake)},
          {"shard", {shard.index, shard.count}}, {"files", std::move(f)}, {"parts", std::move(p)}};
}

// A part read back: its header parsed, its digest, its origin's pieces.
struct Part {
  PartFile file;
  json header;
  std::string digest;
  std::string kind;
  ShardId shard;
  BakeIdentity identity;
  std::string key;
  std::vector<PartRef> parts;
  const json& content() const { return header["content"]; }
  const json& origin() const { return header["origin"]; }
};

std::string digest_of(const json& header) {
  json h = header;
  h.erase("stats");
  return fnv1a_hex(h.dump());
}

Result<Part> open_part(const std::string& path) {
  auto file = read_part(path);
  if (!file) return file.status();
  Part p;
  p.header = json::parse(file->header, nullptr, false);
  p.file = std::move(*file);
  const json& o = p.header.contains("origin") ? p.header["origin"] : json();
  if (!o.is_object() || !o.contains("kind") || !o["kind"].is_string() || !o.contains("machtex") ||
      !o["machtex"].is_string() || !o.contains("bake") || !o.contains("shard") || !o["shard"].is_array() ||
      o["shard"].size() != 2 || !o["shard"][0].is_number_unsigned() || !o["shard"][1].is_number_unsigned() ||
      !p.header.contains("content") || !p.header["content"].is_object() || !o["bake"].is_object())
    return Status::error(path + ": not a machtex part file (no origin)");
  const uint64_t index = o["shard"][0].get<uint64_t>(), count = o["shard"][1].get<uint64_t>();
  if (count < 1 || count > kMaxShards || index < 1 || index > count)
    return Status::error(path + ": not a machtex part file (shard " + std::to_string(index) + "/" +
                         std::to_string(count) + ")");
  if (o["machtex"].get<std::string>() != machtex_version())
    return Status::error(path + ": made by machtex " + o["machtex"].get<std::string>() + ", this is machtex " +
                         machtex_version() + " (bake it again)");
  p.kind = o["kind"].get<std::string>();
  p.shard = {uint32_t(index), uint32_t(count)};
  p.identity = identity_from(o["bake"]);
  p.key = o["bake"].contains("key") && o["bake"]["key"].is_string() ? o["bake"]["key"].get<std::string>() : "";
  if (o.contains("parts") && o["parts"].is_array())
    for (const json& r : o["parts"])
      if (r.is_object() && r.contains("role") && r["role"].is_string() && r.contains("path") && r["path"].is_string() &&
          r.contains("digest") && r["digest"].is_string())
        p.parts.push_back({r["role"].get<std::string>(), r["path"].get<std::string>(), r["digest"].get<std::string>()});
  p.digest = digest_of(p.header);
  return p;
}

// Whether `path` is a part whose origin is exactly `expected`.
bool is_current(const std::string& path, const json& expected) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;
  auto p = open_part(path);
  return p && p->origin() == expected;
}

// Whether a step's output at `path` is already what it would make from `origin`: then the step
// is reported skipped (`rep` into `report`) and makes nothing.
bool skip_if_current(const std::string& path, const json& origin, StepReport* rep, StepReport* report) {
  if (!is_current(path, origin)) return false;
  rep->skipped = true;
  if (report) *report = *rep;
  return true;
}

const PartRef* find_ref(const std::vector<PartRef>& refs, const std::string& role) {
  for (const PartRef& r : refs)
    if (r.role == role) return &r;
  return nullptr;
}

// The part of another step that a step reads, for its origin: its path and digest.
Result<PartRef> part_ref(const std::string& role, const std::string& path) {
  auto d = part_digest(path);
  if (!d) return d.status();
  return PartRef{role, path, *d};
}

// The photo and mask files of cameras [begin, end), in camera order.
Result<std::vector<FileStamp>> shard_files(const ShardedBake& bake, CameraRange range) {
  std::vector<FileStamp> files;
  for (size_t i = range.begin; i < range.end; ++i) {
    const Camera& c = bake.cameras[i];
    if (c.image.empty()) return Status::error("camera '" + c.name + "' names no image");
    auto s = stamp_file(c.image);
    if (!s) return Status::error(s.message() + " (camera '" + c.name + "')");
    files.push_back(*s);
    if (!bake.files.mask_folder.empty()) {
      const std::string mask = mask_path_for(c, bake.files.mask_folder);
      auto m = stamp_file(mask);
      if (!m) return Status::error(mask + ": no such file (mask of camera '" + c.name + "')");
      files.push_back(*m);
    }
  }
  return files;
}

Result<json> shard_origin(const std::string& kind, const ShardedBake& bake, ShardId shard,
                          const std::string& atlas_part, const std::string& gains_part) {
  auto range = shard_cameras(bake.cameras, shard);
  if (!range) return range.status();
  auto files = shard_files(bake, *range);
  if (!files) return files.status();
  std::vector<PartRef> refs;
  if (!atlas_part.empty()) {
    auto r = part_ref("atlas", atlas_part);
    if (!r) return r.status();
    refs.push_back(*r);
  }
  if (!gains_part.empty()) {
    auto r = part_ref("gains", gains_part);
    if (!r) return r.status();
    refs.push_back(*r);
  }
  return origin_json(kind, bake.identity, shard, *files, refs);
}

uint64_t stamped_bytes(const json& origin) {
  uint64_t b = 0;
  for (const json& f : origin["files"]) b += f[1].get<uint64_t>();
  return b;
}

// ---- The frame: the asset without samples, embedded in parts as an .mtex image -------------

Result<std::vector<uint8_t>> frame_bytes(const BakePlan& plan) {
  AssetData f = plan.frame;
  const size_t ntex = plan.atlas.texels.size();
  f.texels.resize(ntex);
  for (size_t k = 0; k < ntex; ++k) f.texels[k] = detail::texel_record(plan.atlas.texels[k], 0);
  f.sample_offsets.assign(ntex + 1, 0);
  return serialize_asset(f);
}

// The frame back, texel records included (flags as stored: unseen), without sample offsets.
Result<AssetData> frame_from(std::vector<uint8_t> bytes, const std::string& part_path) {
  auto asset = Asset::parse(std::move(bytes), part_path + " (frame)");
  if (!asset) return asset.status();
  const AssetView& v = asset->view();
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
  d.pages = v.pages;
  d.texel_charts.assign(v.texel_charts.begin(), v.texel_charts.end());
  d.seam_crossings.assign(v.seam_crossings.begin(), v.seam_crossings.end());
  d.seam_radius = v.seam_radius;
  d.gutter.assign(v.gutter.begin(), v.gutter.end());
  d.voxel_grid = v.voxel_grid;
  d.voxel_bricks.assign(v.voxel_bricks.begin(), v.voxel_bricks.end());
  return d;
}

// ---- Exposure observations on disk: packed, so the bytes (and digests) are deterministic ----

struct PackedObservation {
  uint32_t texel;
  uint16_t camera;
  uint16_t zero;
  float value[3];
};
static_assert(sizeof(PackedObservation) == 20, "PackedObservation layout");

std::string sample_chunk(size_t camera) { return "c" + std::to_string(camera) + ".samples"; }
std::string seen_chunk(size_t camera) { return "c" + std::to_string(camera) + ".seen"; }

// The parts of one merge or reduce: every one of `kind`, of one bake and one shard count, each
// shard once. Returns them in shard order.
Result<std::vector<Part>> open_shard_set(const std::vector<std::string>& paths, const std::string& kind,
                                         const std::string& what) {
  if (paths.empty()) return Status::error("no parts given");
  std::vector<Part> parts;
  for (const std::string& path : paths) {
    auto p = open_part(path);
    if (!p) return p.status();
    if (p->kind != kind)
      return Status::error(path + " is " + (p->kind == "atlas" || p->kind == "exposure" ? "an " : "a ") + p->kind +
                           " part, not " + (kind == "exposure" ? "an " : "a ") + kind + " part (" + what + ")");
    parts.push_back(std::move(*p));
  }
  const Part& first = parts.front();
  std::vector<const Part*> by_shard(first.shard.count, nullptr);
  for (const Part& p : parts) {
    if (p.key != first.key) {
      const std::string diff = identity_difference(first.identity, "shard " + to_string(first.shard), p.identity,
                                                   "shard " + to_string(p.shard));
      return Status::error(p.file.path + " is from a different bake than " + first.file.path +
                           (diff.empty() ? "" : " (" + diff + ")"));
    }
    if (p.shard.count != first.shard.count)
      return Status::error(p.file.path + " is shard " + to_string(p.shard) + " but " + first.file.path + " is shard " +
                           to_string(first.shard) + ": parts of bakes cut into different shard counts");
    if (p.shard.index < 1 || p.shard.index > p.shard.count)
      return Status::error(p.file.path + ": shard " + to_string(p.shard) + " is out of range");
    const Part*& slot = by_shard[p.shard.index - 1];
    if (slot)
      return Status::error(p.file.path + " duplicates shard " + to_string(p.shard) + " (also " + slot->file.path + ")");
    slot = &p;
  }
  for (uint32_t i = 0; i < first.shard.count; ++i)
    if (!by_shard[i])
      return Status::error("shard " + to_string(ShardId{i + 1, first.shard.count}) + " is missing (" +
                           std::to_string(parts.size()) + " of " + std::to_string(first.shard.count) +
                           " parts given)");
  // Every shard read the same atlas and gains parts.
  for (const char* role : {"atlas", "gains"}) {
    const PartRef* a = find_ref(first.parts, role);
    for (const Part& p : parts) {
      const PartRef* b = find_ref(p.parts, role);
      if ((a == nullptr) != (b == nullptr) || (a && a->digest != b->digest))
        return Status::error(p.file.path + " was made from " + (b ? "another " : "no ") + role + " part" +
                             (b ? " (" + b->path + ")" : "") + " than " + first.file.path +
                             (a ? " (" + a->path + ")" : " (none)"));
    }
  }
  std::vector<Part> ordered;
  ordered.reserve(parts.size());
  for (const Part* p : by_shard) ordered.push_back(*p);
  return ordered;
}

Status content_error(const Part& p, const std::string& what) {
  return Status::error(p.file.path + ": " + what + " (corrupt part?)");
}

template <class S>
Status sample_shard(PartWriter& writer, const ShardedBake& bake, const BakePlan& plan, CameraRange range,
                    const std::vector<glm::vec3>& gains, detail::PhotoFiles& photos, StepReport* rep,
                    std::vector<uint64_t>* counts) {
  const std::vector<Camera>& cameras = bake.cameras;
  auto relief = detail::ReliefSurface::build(plan.atlas, plan.relief_heights);
  if (!relief) return relief.status();
  SplitPhoto photo;
  CameraSamples<S> cs;
  size_t reserve = 0;
  for (size_t c = range.begin; c < range.end; ++c) {
    auto t = Clock::now();
    MACHTEX_RETURN_IF_ERROR(photos.read_split(c, &photo));
    if (bake.options.equalize_exposure) apply_exposure(gains[c], &photo);
    rep->photo_seconds += seconds_since(t);
    t = Clock::now();
    const detail::CameraF cam(cameras[c], bake.options.bake.border_feather);
    rep->rays += detail::sample_camera(plan.atlas, *plan.scene, cam, uint16_t(c), photo, plan.ray_offset, *relief, reserve, &cs);
    reserve = cs.samples.size() + cs.samples.size() / 16 + 16;
    rep->sampling_seconds += seconds_since(t);
    MACHTEX_RETURN_IF_ERROR(writer.add_chunk(seen_chunk(c), cs.seen));
    MACHTEX_RETURN_IF_ERROR(writer.add_chunk(sample_chunk(c), cs.samples));
    counts->push_back(cs.samples.size());
    rep->samples += cs.samples.size();
  }
  return Status::ok();
}

// ---- The merge's streams ----------------------------------------------------------------------
// The merge never holds the samples: a first pass counts each texel's samples from every
// camera's visibility bits (one camera's bits at a time), which gives the asset's offsets and
// flags; a second walks the texels in blocks of a bounded sample count, reading each camera's
// bits and samples for the block from its part and scattering them, cameras ascending, into the
// block's texel-major order, which goes straight to the asset file (write_asset_streamed). Memory:
// the frame, 4 bytes per texel while counting, and one block (MergeOptions::block_samples samples
// and the cameras' bits for it), whatever the number of photos.

// Where camera c's chunks lie in its part, and how far the second pass has read them.
struct CameraStream {
  size_t part = 0;  // index into the parts and their open files
  PartChunk seen, samples;
  uint64_t sample_count = 0;
  uint64_t read = 0;  // samples consumed
  uint32_t crc = 0;   // of the samples consumed
};

Status read_at(std::ifstream& in, const Part& p, const PartChunk& chunk, uint64_t at, void* out, size_t bytes) {
  in.clear();
  in.seekg(std::streamoff(chunk.offset + at));
  if (bytes > 0 && !in.read(static_cast<char*>(out), std::streamsize(bytes)))
    return Status::error(p.file.path + ": chunk '" + chunk.name + "' cannot be read (truncated?)");
  return Status::ok();
}

// Pass 1: every camera's chunks located and checked (the bits' size and CRC, a sample per bit),
// and each texel's sample count.
template <class S>
Status count_samples(const std::vector<Part>& parts, const std::vector<CameraRange>& ranges, size_t ntex,
                     std::vector<CameraStream>* streams, std::vector<uint32_t>* counts, uint64_t* bytes_read) {
  const size_t words = detail::seen_words(ntex);
  counts->assign(ntex, 0);
  std::vector<uint64_t> seen;
  for (size_t i = 0; i < parts.size(); ++i) {
    const Part& p = parts[i];
    for (size_t c = ranges[i].begin; c < ranges[i].end; ++c) {
      CameraStream& cs = (*streams)[c];
      cs.part = i;
      const PartChunk* bits = p.file.find(seen_chunk(c));
      const PartChunk* samples = p.file.find(sample_chunk(c));
      if (!bits || !samples) return Status::error(p.file.path + ": no chunk '" + (bits ? sample_chunk(c) : seen_chunk(c)) + "'");
      cs.seen = *bits;
      cs.samples = *samples;
      if (cs.samples.bytes % sizeof(S) != 0)
        return content_error(p, "camera " + std::to_string(c) + "'s samples are not whole records");
      cs.sample_count = cs.samples.bytes / sizeof(S);
      MACHTEX_RETURN_IF_ERROR(read_chunk(p.file, seen_chunk(c), &seen));
      if (seen.size() != words) return content_error(p, "camera " + std::to_string(c) + "'s visibility has the wrong size");
      uint64_t set = 0;
      for (size_t w = 0; w < words; ++w)
        for (uint64_t b = seen[w]; b; b &= b - 1) {
          const size_t k = w * 64 + size_t(__builtin_ctzll(b));
          if (k >= ntex) return content_error(p, "camera " + std::to_string(c) + " sees a texel beyond the atlas");
          ++(*counts)[k];
          ++set;
        }
      if (set != cs.sample_count)
        return content_error(p, "camera " + std::to_string(c) + " has " + std::to_string(cs.sample_count) +
                                    " samples for " + std::to_string(set) + " visible texels");
      *bytes_read += seen.size() * sizeof(uint64_t);
    }
  }
  return Status::ok();
}

// Pass 2: the samples of texels [k0, k1) (k0 a multiple of 64), cameras ascending within a texel,
// into `out`; each camera's stream advanced past them.
template <class S>
Status scatter_block(const std::vector<Part>& parts, std::vector<std::ifstream>& files, const AssetData& frame,
                     size_t k0, size_t k1, std::vector<CameraStream>* streams, std::vector<S>* out,
                     std::vector<uint64_t>* fill, std::vector<uint64_t>* bits, std::vector<S>* taken) {
  const std::vector<uint64_t>& offsets = frame.sample_offsets;
  const size_t w0 = k0 / 64, w1 = (k1 + 63) / 64;
  out->resize(size_t(offsets[k1] - offsets[k0]));
  fill->resize(k1 - k0);
  for (size_t k = k0; k < k1; ++k) (*fill)[k - k0] = offsets[k] - offsets[k0];
  bits->resize(w1 - w0);
  for (size_t c = 0; c < streams->size(); ++c) {
    CameraStream& cs = (*streams)[c];
    const Part& p = parts[cs.part];
    std::ifstream& in = files[cs.part];
    MACHTEX_RETURN_IF_ERROR(read_at(in, p, cs.seen, w0 * sizeof(uint64_t), bits->data(), bits->size() * sizeof(uint64_t)));
    uint64_t n = 0;
    for (uint64_t w : *bits) n += uint64_t(__builtin_popcountll(w));
    if (n > cs.sample_count - cs.read) return content_error(p, "camera " + std::to_string(c) + " changed while merging");
    taken->resize(size_t(n));
    MACHTEX_RETURN_IF_ERROR(read_at(in, p, cs.samples, cs.read * sizeof(S), taken->data(), size_t(n) * sizeof(S)));
    cs.crc = crc32(taken->data(), size_t(n) * sizeof(S), cs.crc);
    cs.read += n;
    size_t j = 0;
    for (size_t w = w0; w < w1; ++w)
      for (uint64_t b = (*bits)[w - w0]; b; b &= b - 1) {
        const size_t k = w * 64 + size_t(__builtin_ctzll(b));
        const S& q = (*taken)[j++];
        if (q.camera != c) return content_error(p, "a sample of camera " + std::to_string(c) + " names another camera");
        if (k >= k1 || (*fill)[k - k0] >= offsets[k + 1] - offsets[k0])
          return content_error(p, "camera " + std::to_string(c) + " changed while merging");
        (*out)[size_t((*fill)[k - k0]++)] = q;
      }
  }
  return Status::ok();
}

// Pass 2 over the whole atlas, block by block into the sink; then every stream must be consumed
// whole and match its CRC.
template <class S>
Status stream_samples(const std::vector<Part>& parts, const AssetData& frame, uint64_t block_samples,
                      std::vector<CameraStream>* streams, SampleSink& sink, uint64_t* bytes_read) {
  std::vector<std::ifstream> files;
  for (const Part& p : parts) {
    files.emplace_back(p.file.path, std::ios::binary);
    if (!files.back()) return Status::error(p.file.path + ": cannot open (" + std::strerror(errno) + ")");
  }
  const size_t ntex = frame.texels.size();
  const std::vector<uint64_t>& offsets = frame.sample_offsets;
  std::vector<S> out, taken;
  std::vector<uint64_t> fill, bits;
  for (size_t k0 = 0; k0 < ntex;) {
    size_t k1 = std::min(ntex, k0 + 64);  // at least one word of texels, then as many as the budget allows
    while (k1 < ntex && offsets[std::min(ntex, k1 + 64)] - offsets[k0] <= block_samples) k1 = std::min(ntex, k1 + 64);
    MACHTEX_RETURN_IF_ERROR(scatter_block(parts, files, frame, k0, k1, streams, &out, &fill, &bits, &taken));
    MACHTEX_RETURN_IF_ERROR(sink.put(out.data(), out.size()));
    *bytes_read += out.size() * sizeof(S);
    k0 = k1;
  }
  for (size_t c = 0; c < streams->size(); ++c) {
    const CameraStream& cs = (*streams)[c];
    if (cs.read != cs.sample_count || cs.crc != cs.samples.crc32)
      return Status::error(parts[cs.part].file.path + ": chunk '" + cs.samples.name + "' checksum mismatch (corrupt)");
  }
  return Status::ok();
}

}  // namespace

// ---- Public ---------------------------------------------------------------------------------

const char* machtex_version() { return MACHTEX_VERSION; }

Result<ShardId> parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  auto bad = [&] { return Status::error("a shard is I/N with 1 <= I <= N (like 2/8), not '" + text + "'"); };
  if (slash == std::string::npos || slash == 0 || slash + 1 >= text.size()) return bad();
  auto number = [](const std::string& s, uint32_t* out) {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return false;
    *out = uint32_t(std::stoul(s));
    return true;
  };
  ShardId id;
  if (!number(text.substr(0, slash), &id.index) || !number(text.substr(slash + 1), &id.count)) return bad();
  if (id.count < 1 || id.index < 1 || id.index > id.count) return bad();
  if (id.count > kMaxShards)
    return Status::error("shard " + text + ": at most " + std::to_string(kMaxShards) + " shards");
  return id;
}

std::string to_string(ShardId shard) { return std::to_string(shard.index) + "/" + std::to_string(shard.count); }

Result<CameraRange> shard_cameras(const std::vector<Camera>& cameras, ShardId shard) {
  const size_t n = cameras.size(), count = shard.count;
  if (shard.index < 1 || shard.index > shard.count) return Status::error("shard " + to_string(shard) + " is out of range");
  if (count > n)
    return Status::error(std::to_string(count) + " shards but only " + std::to_string(n) + " photo" +
                         (n == 1 ? "" : "s") + ": at most one shard per photo");
  std::vector<double> prefix(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + double(cameras[i].width) * double(cameras[i].height);
  // cut(i): the first camera of shard i + 1 (0-based i in 0..count); each shard keeps at least one.
  auto cut = [&](size_t i) {
    if (i == 0) return size_t(0);
    if (i == count) return n;
    const double target = prefix[n] * double(i) / double(count);
    size_t k = size_t(std::lower_bound(prefix.begin(), prefix.end(), target) - prefix.begin());
    return k;
  };
  std::vector<size_t> cuts(count + 1);
  for (size_t i = 0; i <= count; ++i) cuts[i] = cut(i);
  for (size_t i = 1; i < count; ++i) cuts[i] = std::max(cuts[i], cuts[i - 1] + 1);
  for (size_t i = count - 1; i >= 1; --i) cuts[i] = std::min(cuts[i], cuts[i + 1] - 1);
  return CameraRange{cuts[shard.index - 1], cuts[shard.index]};
}

bool operator==(const FileStamp& a, const FileStamp& b) {
  return a.path == b.path && a.bytes == b.bytes && a.mtime_ns == b.mtime_ns;
}

Result<FileStamp> stamp_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return Status::error(path + ": no such file");
  if (!std::filesystem::is_regular_file(status)) return Status::error(path + ": not a file");
  FileStamp s;
  s.path = path;
  s.bytes = std::filesystem::file_size(path, ec);
  if (ec) return Status::error(path + ": cannot read its size");
  const auto t = std::filesystem::last_write_time(path, ec);
  if (ec) return Status::error(path + ": cannot read its modification time");
  s.mtime_ns = int64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
  return s;
}

std::string BakeIdentity::key() const {
  std::string text;
  for (const auto& [k, v] : fields) text += k + "\x1f" + v + "\x1e";
  return fnv1a_hex(text);
}

std::string identity_difference(const BakeIdentity& a, const std::string& a_name, const BakeIdentity& b,
                                const std::string& b_name) {
  std::map<std::string, std::string> in_a(a.fields.begin(), a.fields.end()), in_b(b.fields.begin(), b.fields.end());
  auto shown = [](const std::string& v) { return v.empty() ? std::string("''") : v; };
  for (const auto& [k, v] : in_b) {
    auto it = in_a.find(k);
    if (it == in_a.end()) return k + " is " + shown(v) + " in " + b_name + ", not recorded in " + a_name;
    if (it->second != v) return k + " is " + shown(it->second) + " in " + a_name + ", " + shown(v) + " in " + b_name;
  }
  for (const auto& [k, v] : in_a)
    if (!in_b.count(k)) return k + " is " + shown(v) + " in " + a_name + ", not recorded in " + b_name;
  return "";
}

Result<std::string> part_kind(const std::string& path) {
  auto p = open_part(path);
  if (!p) return p.status();
  return p->kind;
}

Result<std::string> part_digest(const std::string& path) {
  auto p = open_part(path);
  if (!p) return p.status();
  return p->digest;
}

Status check_shard_files(const ShardedBake& bake, ShardId shard) {
  auto range = shard_cameras(bake.cameras, shard);
  if (!range) return range.status();
  auto files = shard_files(bake, *range);
  return files ? Status::ok() : files.status();
}

// ---- Atlas step -----------------------------------------------------------------------------

// The atlas part's origin: with relief, the heights come from every photo, so their stamps too.
Result<json> atlas_origin(const ShardedBake& bake) {
  std::vector<FileStamp> files;
  if (bake.options.relief.enabled) {
    auto stamps = shard_files(bake, CameraRange{0, bake.cameras.size()});
    if (!stamps) return stamps.status();
    files = std::move(*stamps);
  }
  return origin_json("atlas", bake.identity, {}, files, {});
}

bool atlas_part_is_current(const std::string& path, const ShardedBake& bake) {
  auto origin = atlas_origin(bake);
  return origin && is_current(path, *origin);
}

Status write_atlas_part(const std::string& path, const ShardedBake& bake, const Mesh& proxy, const BakePlan& plan,
                        StepReport* report) {
  const auto t0 = Clock::now();
  StepReport rep;
  rep.output = path;
  auto made_from = atlas_origin(bake);
  if (!made_from) return made_from.status();
  const json& origin = *made_from;
  if (skip_if_current(path, origin, &rep, report)) return Status::ok();
  auto frame = frame_bytes(plan);
  if (!frame) return frame.status();
  auto writer = PartWriter::create(path);
  if (!writer) return writer.status();
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("proxy.positions", proxy.positions));
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("proxy.indices", proxy.indices));
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("texels", plan.atlas.texels));
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("triangle_chart", plan.atlas.triangle_chart));
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("frame", *frame));
  if (!plan.relief_heights.empty()) MACHTEX_RETURN_IF_ERROR(writer->add_chunk("relief.heights", plan.relief_heights));
  const Atlas& a = plan.atlas;
  const PipelineReport& r = plan.report;
  json header;
  header["origin"] = origin;
  header["content"] = {{"width", a.width},
                       {"height", a.height},
                       {"page_height", a.page_height},
                       {"pages", a.pages},
                       {"texel_size_bits", float_bits(a.texel_size)},
                       {"padding", a.padding},
                       {"chart_count", a.chart_count},
                       {"generated_uvs", a.generated_uvs},
                       {"uv_note", a.uv_note},
                       {"ray_offset_bits", float_bits(plan.ray_offset)},
                       {"texel_size", r.texel_size},
                       {"texel_size_derived", r.texel_size_derived},
                       {"valid_texels", r.valid_texels},
                       {"charts", r.charts},
                       {"seam_edges", r.seam_edges},
                       {"seam_crossings", r.seam_crossings},
                       {"relief_range_bits", float_bits(plan.relief_range)}};
  if (r.relief) header["content"]["relief"] = relief_json(r.relief_estimate);
  header["stats"] = {{"scene_seconds", r.scene_seconds}, {"texel_size_seconds", r.texel_size_seconds},
                     {"atlas_seconds", r.atlas_seconds}, {"seam_seconds", r.seam_seconds},
                     {"plan_seconds", r.total_seconds}, {"seconds", seconds_since(t0)}};
  MACHTEX_RETURN_IF_ERROR(writer->finish(header.dump(), &rep.bytes_written));
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return Status::ok();
}

Result<BakePlan> read_atlas_part(const std::string& path, const ShardedBake& bake, StepReport* report) {
  auto part = open_part(path);
  if (!part) return part.status();
  if (part->kind != "atlas") return Status::error(path + " is a " + part->kind + " part, not an atlas part");
  if (part->key != bake.identity.key()) {
    const std::string diff = identity_difference(part->identity, "the atlas part", bake.identity, "this bake");
    return Status::error(path + " was made for a different bake" + (diff.empty() ? "" : " (" + diff + ")"));
  }
  const json& c = part->content();
  BakePlan plan;
  Mesh proxy;
  MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "proxy.positions", &proxy.positions));
  MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "proxy.indices", &proxy.indices));
  MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "texels", &plan.atlas.texels));
  MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "triangle_chart", &plan.atlas.triangle_chart));
  if (part->file.find("relief.heights"))
    MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "relief.heights", &plan.relief_heights));
  std::vector<uint8_t> frame;
  MACHTEX_RETURN_IF_ERROR(read_chunk(part->file, "frame", &frame));
  auto scene = RayScene::build(proxy);
  if (!scene) return Status::error(path + ": proxy: " + scene.message());
  plan.scene.emplace(std::move(*scene));
  auto f = frame_from(std::move(frame), path);
  if (!f) return f.status();
  try {
    Atlas& a = plan.atlas;
    a.width = c.at("width").get<int>();
    a.height = c.at("height").get<int>();
    a.page_height = c.at("page_height").get<int>();
    a.pages = c.at("pages").get<int>();
    a.texel_size = bits_float(c.at("texel_size_bits").get<uint32_t>());
    a.padding = c.at("padding").get<int>();
    a.chart_count = c.at("chart_count").get<uint32_t>();
    a.generated_uvs = c.at("generated_uvs").get<bool>();
    a.uv_note = c.at("uv_note").get<std::string>();
    a.mesh.positions = f->positions;
    a.mesh.uvs = f->uvs;
    a.mesh.indices = f->indices;
    a.voxel_grid = f->voxel_grid;  // a volume texture space's grid and index (none for an atlas)
    a.voxel_bricks = f->voxel_bricks;
    plan.ray_offset = bits_float(c.at("ray_offset_bits").get<uint32_t>());
    PipelineReport& r = plan.report;
    r.texel_size = c.at("texel_size").get<float>();
    r.texel_size_derived = c.at("texel_size_derived").get<bool>();
    r.atlas_width = a.width;
    r.atlas_height = a.height;
    r.valid_texels = c.at("valid_texels").get<size_t>();
    r.generated_uvs = a.generated_uvs;
    r.uv_note = a.uv_note;
    r.charts = c.at("charts").get<uint32_t>();
    r.seam_edges = c.at("seam_edges").get<size_t>();
    r.seam_crossings = c.at("seam_crossings").get<size_t>();
    plan.relief_range = bits_float(c.at("relief_range_bits").get<uint32_t>());
    if (c.contains("relief")) {
      r.relief = true;
      r.relief_estimate = relief_from(c.at("relief"));
    }
  } catch (const json::exception&) {
    return Status::error(path + ": the atlas part's header is incomplete (corrupt part?)");
  }
  if (plan.atlas.texels.size() != f->texels.size() || plan.atlas.texels.size() != plan.report.valid_texels)
    return Status::error(path + ": the atlas's texels and its frame disagree (corrupt part?)");
  for (const TexelSample& t : plan.atlas.texels)
    if (t.triangle >= plan.atlas.triangle_chart.size())
      return Status::error(path + ": a texel's triangle has no chart (corrupt part?)");
  if (!plan.relief_heights.empty()) {
    if (plan.relief_heights.size() != plan.atlas.texels.size() || !(plan.relief_range > 0.f))
      return Status::error(path + ": the relief heights do not match the atlas (corrupt part?)");
    for (float h : plan.relief_heights)
      if (!std::isfinite(h) || std::abs(h) > plan.relief_range)
        return Status::error(path + ": a relief height is not within the relief range (corrupt part?)");
  }
  if (bake.options.relief.enabled != plan.report.relief)
    return Status::error(path + ": the atlas part was made " + (plan.report.relief ? "with" : "without") +
                         " relief, this bake is " + (bake.options.relief.enabled ? "with" : "without") + " it");
  f->texels.clear();
  f->texels.shrink_to_fit();
  plan.frame = std::move(*f);
  if (report) report->bytes_read += part->file.file_bytes;
  return plan;
}

// ---- Exposure step and reduce ---------------------------------------------------------------

bool shard_part_is_current(const std::string& path, const std::string& kind, const ShardedBake& bake, ShardId shard,
                           const std::string& atlas_part, const std::string& gains_part) {
  auto origin = shard_origin(kind, bake, shard, atlas_part, gains_part);
  return origin && is_current(path, *origin);
}

Status bake_exposure_part(const std::string& path, const ShardedBake& bake, ShardId shard, const BakePlan& plan,
                          const std::string& atlas_part, StepReport* report) {
  const auto t0 = Clock::now();
  StepReport rep;
  rep.output = path;
  rep.shard = shard;
  auto range = shard_cameras(bake.cameras, shard);
  if (!range) return range.status();
  rep.cameras = *range;
  auto origin = shard_origin("exposure", bake, shard, atlas_part, "");
  if (!origin) return origin.status();
  if (skip_if_current(path, *origin, &rep, report)) return Status::ok();
  MACHTEX_RETURN_IF_ERROR(detail::check_bake_inputs(plan.atlas, bake.cameras, bake.options.bake));
  auto photos = detail::PhotoFiles::open(bake.cameras, range->begin, range->end, bake.files, bake.options.bake);
  if (!photos) return photos.status();
  std::vector<PackedObservation> packed;
  // As bake_atlas_streamed: a single photo shares no texel with another.
  if (bake.cameras.size() >= 2) {
    SplitPhoto photo;
    for (size_t c = range->begin; c < range->end; ++c) {
      auto t = Clock::now();
      MACHTEX_RETURN_IF_ERROR((*photos)->read_split(c, &photo));
      rep.photo_seconds += seconds_since(t);
      const detail::CameraF cam(bake.cameras[c], bake.options.bake.border_feather);
      for (const ExposureObservation& o :
           detail::observe_camera(plan.atlas, *plan.scene, cam, uint16_t(c), photo, plan.ray_offset))
        packed.push_back({o.texel, o.camera, 0, {o.value.x, o.value.y, o.value.z}});
    }
  }
  rep.observations = packed.size();
  rep.bytes_read = stamped_bytes(*origin);
  auto writer = PartWriter::create(path);
  if (!writer) return writer.status();
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("observations", packed));
  json header;
  header["origin"] = *origin;
  header["content"] = {{"cameras", {range->begin, range->end}},
                       {"camera_count", bake.cameras.size()},
                       {"texel_count", plan.atlas.texels.size()},
                       {"observations", packed.size()}};
  header["stats"] = {{"photo_seconds", rep.photo_seconds}, {"seconds", seconds_since(t0)}};
  MACHTEX_RETURN_IF_ERROR(writer->finish(header.dump(), &rep.bytes_written));
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return Status::ok();
}

namespace {

Result<json> gains_origin(const std::vector<Part>& parts) {
  std::vector<PartRef> refs;
  for (const Part& p : parts) refs.push_back({"exposure", p.file.path, p.digest});
  return origin_json("gains", parts.front().identity, {}, {}, refs);
}

}  // namespace

bool gains_part_is_current(const std::string& path, const std::vector<std::string>& exposure_parts) {
  auto parts = open_shard_set(exposure_parts, "exposure", "the reduce of the exposure statistics");
  if (!parts) return false;
  auto origin = gains_origin(*parts);
  return origin && is_current(path, *origin);
}

Status reduce_exposure_parts(const std::vector<std::string>& paths, const std::string& path, StepReport* report) {
  const auto t0 = Clock::now();
  StepReport rep;
  rep.output = path;
  auto parts = open_shard_set(paths, "exposure", "the reduce takes the exposure parts of every shard");
  if (!parts) return parts.status();
  auto origin = gains_origin(*parts);
  if (!origin) return origin.status();
  if (skip_if_current(path, *origin, &rep, report)) return Status::ok();
  size_t camera_count = 0, texel_count = 0;
  std::vector<ExposureObservation> obs;
  for (const Part& p : *parts) {
    const json& c = p.content();
    if (!c.contains("camera_count") || !c.contains("texel_count")) return content_error(p, "no camera or texel count");
    const size_t nc = c["camera_count"].get<size_t>(), nt = c["texel_count"].get<size_t>();
    if (&p != &parts->front() && (nc != camera_count || nt != texel_count))
      return content_error(p, "its camera or texel count differs from shard 1's");
    camera_count = nc;
    texel_count = nt;
    std::vector<PackedObservation> packed;
    MACHTEX_RETURN_IF_ERROR(read_chunk(p.file, "observations", &packed));
    rep.bytes_read += p.file.file_bytes;
    for (const PackedObservation& o : packed) {
      if (o.camera >= camera_count) return content_error(p, "an observation names camera " + std::to_string(o.camera));
      obs.push_back({o.texel, o.camera, glm::vec3(o.value[0], o.value[1], o.value[2])});
    }
  }
  rep.observations = obs.size();
  const ExposureReport gains = detail::reduce_exposure(std::move(obs), camera_count);
  auto writer = PartWriter::create(path);
  if (!writer) return writer.status();
  MACHTEX_RETURN_IF_ERROR(writer->add_chunk("gains", gains.gains));
  json header;
  header["origin"] = *origin;
  header["content"] = {{"camera_count", camera_count},
                       {"texels_used", gains.texels_used},
                       {"unmatched_photos", gains.unmatched_photos}};
  header["stats"] = {{"seconds", seconds_since(t0)}};
  MACHTEX_RETURN_IF_ERROR(writer->finish(header.dump(), &rep.bytes_written));
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return Status::ok();
}

// ---- Samples step ---------------------------------------------------------------------------

Status bake_samples_part(const std::string& path, const ShardedBake& bake, ShardId shard, const BakePlan& plan,
                         const std::string& atlas_part, const std::string& gains_part, StepReport* report) {
  const auto t0 = Clock::now();
  StepReport rep;
  rep.output = path;
  rep.shard = shard;
  if (bake.options.equalize_exposure && gains_part.empty())
    return Status::error("with exposure equalised, a shard is sampled with the gains of the exposure pass's reduce");
  if (!bake.options.equalize_exposure && !gains_part.empty())
    return Status::error("exposure gains given for a bake without exposure equalisation");
  auto range = shard_cameras(bake.cameras, shard);
  if (!range) return range.status();
  rep.cameras = *range;
  auto origin = shard_origin("samples", bake, shard, atlas_part, gains_part);
  if (!origin) return origin.status();
  if (skip_if_current(path, *origin, &rep, report)) return Status::ok();
  MACHTEX_RETURN_IF_ERROR(detail::check_bake_inputs(plan.atlas, bake.cameras, bake.options.bake));
  const size_t ncam = bake.cameras.size();
  std::vector<glm::vec3> gains(ncam, glm::vec3(1.f));
  size_t gains_texels = 0;
  if (!gains_part.empty()) {
    auto g = open_part(gains_part);
    if (!g) return g.status();
    if (g->kind != "gains") return Status::error(gains_part + " is a " + g->kind + " part, not a gains part");
    if (g->key != bake.identity.key()) {
      const std::string diff = identity_difference(g->identity, "the gains part", bake.identity, "this bake");
      return Status::error(gains_part + " was made for a different bake" + (diff.empty() ? "" : " (" + diff + ")"));
    }
    MACHTEX_RETURN_IF_ERROR(read_chunk(g->file, "gains", &gains));
    if (gains.size() != ncam) return content_error(*g, "gains for " + std::to_string(gains.size()) + " cameras");
    gains_texels = g->content().value("texels_used", size_t(0));
    rep.bytes_read += g->file.file_bytes;
  }
  if (!bake.options.disk.folder.empty()) {
    std::vector<Camera> mine(bake.cameras.begin() + std::ptrdiff_t(range->begin),
                             bake.cameras.begin() + std::ptrdiff_t(range->end));
    const uint64_t needed = estimate_asset_bytes(plan.atlas, mine, bake.options.bake);
    std::error_code ec;
    const auto space = std::filesystem::space(bake.options.disk.folder, ec);
    if (!ec && needed + bake.options.disk.keep_free_bytes > space.available)
      return Status::error("needs about " + std::to_string(needed / 1000000 + 1) + " MB in " + bake.options.disk.folder +
                           ", only " + std::to_string(space.available / 1000000) + " MB free");
  }
  auto photos = detail::PhotoFiles::open(bake.cameras, range->begin, range->end, bake.files, bake.options.bake);
  if (!photos) return photos.status();
  auto writer = PartWriter::create(path);
  if (!writer) return writer.status();
  std::vector<uint64_t> counts;
  Status sampled = bake.options.bake.encoding == SampleEncoding::srgb8
                       ? sample_shard<Sample8>(*writer, bake, plan, *range, gains, **photos, &rep, &counts)
                       : sample_shard<SampleHalf>(*writer, bake, plan, *range, gains, **photos, &rep, &counts);
  MACHTEX_RETURN_IF_ERROR(sampled);
  if (shard.index == 1) {
    auto frame = frame_bytes(plan);
    if (!frame) return frame.status();
    MACHTEX_RETURN_IF_ERROR(writer->add_chunk("frame", *frame));
    MACHTEX_RETURN_IF_ERROR(writer->add_chunk("gains", gains));
    if (!plan.relief_heights.empty()) MACHTEX_RETURN_IF_ERROR(writer->add_chunk("relief.heights", plan.relief_heights));
  }
  rep.bytes_read += stamped_bytes(*origin);
  json header;
  header["origin"] = *origin;
  header["content"] = {{"cameras", {range->begin, range->end}},
                       {"camera_count", ncam},
                       {"texel_count", plan.atlas.texels.size()},
                       {"encoding", to_string(bake.options.bake.encoding)},
                       {"sample_counts", counts},
                       {"alpha_masks", (*photos)->alpha_masks()},
                       {"rays", rep.rays},
                       {"exposure_texels", gains_texels},
                       {"relief_range_bits", float_bits(plan.relief_range)}};
  header["stats"] = {{"photo_seconds", rep.photo_seconds},
                     {"sampling_seconds", rep.sampling_seconds},
                     {"seconds", seconds_since(t0)}};
  MACHTEX_RETURN_IF_ERROR(writer->finish(header.dump(), &rep.bytes_written));
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return Status::ok();
}

// ---- Merge ----------------------------------------------------------------------------------

namespace {

// The merge's first half: the parts opened and checked against shard 1's frame, the frame with
// its gains and heights, the report's origin and counts.
Result<AssetData> open_merge(const std::vector<std::string>& paths, std::vector<Part>* parts_out,
                             std::vector<CameraRange>* ranges, MergeReport* rep) {
  auto parts = open_shard_set(paths, "samples", "merge takes the samples parts of every shard");
  if (!parts) return parts.status();
  const Part& first = parts->front();
  std::vector<uint8_t> frame_data;
  MACHTEX_RETURN_IF_ERROR(read_chunk(first.file, "frame", &frame_data));
  rep->bytes_read += frame_data.size();
  auto frame = frame_from(std::move(frame_data), first.file.path);
  if (!frame) return frame.status();
  AssetData asset = std::move(*frame);
  const size_t ncam = asset.cameras.size(), ntex = asset.texels.size();
  MACHTEX_RETURN_IF_ERROR(read_chunk(first.file, "gains", &rep->exposure_gains));
  if (rep->exposure_gains.size() != ncam) return content_error(first, "gains for another camera count");
  if (first.file.find("relief.heights")) {
    MACHTEX_RETURN_IF_ERROR(read_chunk(first.file, "relief.heights", &asset.heights));
    asset.relief_range = bits_float(first.content().value("relief_range_bits", 0u));
    if (asset.heights.size() != ntex) return content_error(first, "relief heights for another texel count");
  }
  const std::string encoding = to_string(asset.encoding);

  rep->origin.identity = first.identity;
  for (const Part& p : *parts) {
    const json& c = p.content();
    auto range = shard_cameras(asset.cameras, p.shard);
    if (!range) return Status::error(p.file.path + ": " + range.message());
    ranges->push_back(*range);
    try {
      if (c.at("camera_count").get<size_t>() != ncam || c.at("texel_count").get<size_t>() != ntex ||
          c.at("encoding").get<std::string>() != encoding)
        return content_error(p, "its cameras, texels or encoding differ from shard 1's frame");
      if (c.at("cameras").at(0).get<size_t>() != range->begin || c.at("cameras").at(1).get<size_t>() != range->end)
        return content_error(p, "its cameras are not shard " + to_string(p.shard) + "'s");
      rep->alpha_masks += c.at("alpha_masks").get<size_t>();
      rep->rays += c.at("rays").get<size_t>();
      if (&p == &first) rep->exposure_texels = c.at("exposure_texels").get<size_t>();
      for (const json& f : p.origin().at("files"))
        rep->origin.files.push_back({f.at(0).get<std::string>(), f.at(1).get<uint64_t>(), f.at(2).get<int64_t>()});
    } catch (const json::exception&) {
      return content_error(p, "its header is incomplete");
    }
    rep->origin.parts.emplace_back(p.file.path, p.digest);
  }
  for (const auto& [k, v] : asset.bake_options)
    if (k == "exposure") rep->exposure_equalised = v == "equalised";
  bool folder_masks = false;
  for (const auto& [k, v] : asset.bake_options)
    if (k == "masks") folder_masks = v == "per photo";
  set_masked(folder_masks || rep->alpha_masks > 0, &asset);
  *parts_out = std::move(*parts);
  return asset;
}

// The asset's size from its frame and sample count (chunks padded to 64 bytes, a generous
// allowance for the header), against the free space of `path`'s folder.
Status check_free_space(const AssetData& a, uint64_t samples, const std::string& path, uint64_t keep_free_bytes) {
  const uint64_t sample_bytes = a.encoding == SampleEncoding::srgb8 ? sizeof(Sample8) : sizeof(SampleHalf);
  const uint64_t needed = (1u << 20) + a.cameras.size() * 1024 + a.positions.size() * 20 + a.indices.size() * 4 +
                          a.texels.size() * (sizeof(TexelRecord) + 12) + samples * sample_bytes +
                          a.seam_crossings.size() * sizeof(SeamCrossing) + a.gutter.size() * sizeof(GutterRecord) +
                          a.heights.size() * sizeof(float);
  std::error_code ec;
  const std::string folder = parent_path(path);
  const auto space = std::filesystem::space(folder, ec);
  if (!ec && needed + keep_free_bytes > space.available)
    return Status::error("the asset needs about " + std::to_string(needed / 1000000 + 1) + " MB in " + folder + ", only " +
                         std::to_string(space.available / 1000000) + " MB free");
  return Status::ok();
}

template <class S>
Status merge_streamed(const std::vector<Part>& parts, const std::vector<CameraRange>& ranges, AssetData* frame,
                      const std::string& path, const MergeOptions& options, MergeReport* rep, size_t* file_bytes) {
  const size_t ntex = frame->texels.size();
  std::vector<CameraStream> streams(frame->cameras.size());
  {
    std::vector<uint32_t> counts;
    MACHTEX_RETURN_IF_ERROR(count_samples<S>(parts, ranges, ntex, &streams, &counts, &rep->bytes_read));
    frame->sample_offsets.assign(ntex + 1, 0);
    for (size_t k = 0; k < ntex; ++k) {
      frame->sample_offsets[k + 1] = frame->sample_offsets[k] + counts[k];
      frame->texels[k].flags = counts[k] == 0 ? kTexelUnseen : 0;
      rep->unseen_texels += counts[k] == 0;
    }
  }
  rep->texels = ntex;
  rep->samples = frame->sample_offsets[ntex];
  if (rep->samples == 0)
    return Status::error("no camera sees any of the proxy (check the cameras and the proxy's position and facing)");
  MACHTEX_RETURN_IF_ERROR(check_free_space(*frame, rep->samples, path, options.keep_free_bytes));
  const uint64_t block = std::max<uint64_t>(1, options.block_samples);
  return write_asset_streamed(
      path, *frame,
      [&](SampleSink& sink) { return stream_samples<S>(parts, *frame, block, &streams, sink, &rep->bytes_read); },
      file_bytes);
}

}  // namespace

Status merge_samples_parts(const std::vector<std::string>& paths, const std::string& path, const MergeOptions& options,
                           MergeReport* report) {
  const auto t0 = Clock::now();
  MergeReport rep;
  std::vector<Part> parts;
  std::vector<CameraRange> ranges;
  auto frame = open_merge(paths, &parts, &ranges, &rep);
  if (!frame) return frame.status();
  size_t file_bytes = 0;
  MACHTEX_RETURN_IF_ERROR(frame->encoding == SampleEncoding::srgb8
                              ? merge_streamed<Sample8>(parts, ranges, &*frame, path, options, &rep, &file_bytes)
                              : merge_streamed<SampleHalf>(parts, ranges, &*frame, path, options, &rep, &file_bytes));
  rep.atlas_width = frame->atlas_width;
  rep.atlas_height = frame->atlas_height;
  for (const Camera& c : frame->cameras) rep.camera_names.push_back(c.name);
  rep.file_bytes = file_bytes;
  rep.seconds = seconds_since(t0);
  if (report) *report = std::move(rep);
  return Status::ok();
}

}  // namespace machtex
