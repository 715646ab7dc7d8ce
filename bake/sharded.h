#pragma once
// Sharded bakes: the streamed bake (baker.h) cut by photos into N shards that run as separate
// processes on any machines, handing each other part files (part_file.h) in a shared folder, and
// merged into the asset that the unsharded bake of the same inputs gives, byte for byte, for any
// N and any assignment of shards to machines. Nothing goes through sockets.
//
// The steps, in dependency order (`machtex bake --shard`, `machtex merge`, `machtex cluster`):
//   atlas     once: the bake's photo-independent half (make_bake_plan: the proxy, the texel size,
//             the atlas, its seam map, the asset's frame) -> an atlas part. Optional: a shard
//             step without one builds the same plan itself (the same bytes, at the cost of the
//             atlas in every step).
//   exposure  per shard, when exposure is equalised: the exposure observations of the shard's
//             photos (the streamed bake's first pass) -> an exposure part
//   reduce    every exposure part -> a gains part (reduce_exposure over every observation)
//   samples   per shard: its photos' samples, divided by their gains (the streamed bake's second
//             pass) -> a samples part, camera by camera; shard 1's also carries the frame
//   merge     every samples part -> the asset (scatter_samples, cameras ascending)
// A shard is a contiguous range of cameras balanced by pixel count (shard_cameras), so that each
// decodes and splits only its own photos, the cost that dominates a bake.
//
// Every part records what it was made from (PartOrigin): the machtex version, the bake
// (BakeIdentity: options, proxy, cameras), its shard, the photo and mask files it read (path,
// size, modification time) and the digests of the parts it read. A step whose output exists with
// the origin it would be made from now is skipped (StepReport::skipped), so steps are
// restartable. Reduce and merge refuse parts of different bakes, shard counts or inputs, and
// missing or duplicated shards, with one line naming the part.
//
// Memory: a shard step holds one split photo and one camera's samples (it writes them camera by
// camera); the merge streams the samples from the parts to the asset (merge_samples_parts).

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bake/pipeline.h"
#include "geometry/mesh.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

// The version every part records; parts of other versions are refused.
const char* machtex_version();

// The most shards a bake may be cut into (a part naming more is refused as corrupt).
constexpr uint32_t kMaxShards = 100000;

struct ShardId {
  uint32_t index = 1;  // 1-based
  uint32_t count = 1;
};
// "I/N" with 1 <= I <= N; an error saying so otherwise.
Result<ShardId> parse_shard(const std::string& text);
std::string to_string(ShardId shard);

// Cameras [begin, end) of a shard: the shards are contiguous in camera order, cover every camera
// once, none is empty, and shard I ends where the running pixel count (width * height) first
// reaches I/N of the total. Error: more shards than cameras.
struct CameraRange {
  size_t begin = 0, end = 0;
};
Result<CameraRange> shard_cameras(const std::vector<Camera>& cameras, ShardId shard);

// A file's cheap identity.
struct FileStamp {
  std::string path;
  uint64_t bytes = 0;
  int64_t mtime_ns = 0;  // modification time, ns since the epoch
};
bool operator==(const FileStamp& a, const FileStamp& b);
Result<FileStamp> stamp_file(const std::string& path);

// What a bake is made from, field by field, as the caller names them (`machtex bake`: every
// option that changes the asset, the proxy file's stamp, the cameras' digest): parts whose
// fields are equal belong to the same bake.
struct BakeIdentity {
  std::vector<std::pair<std::string, std::string>> fields;
  std::string key() const;  // a digest of the fields
};
// The first field that differs, "NAME is A in A_NAME, B in B_NAME", or "" when none.
std::string identity_difference(const BakeIdentity& a, const std::string& a_name, const BakeIdentity& b,
                                const std::string& b_name);

// Everything a step needs besides its plan: the same for every step of one bake.
struct ShardedBake {
  BakeIdentity identity;
  std::vector<Camera> cameras;  // every camera of the bake
  PipelineOptions options;      // as for bake_proxy_from_files (masks and the disk check aside)
  PhotoFileOptions files;
};

// What a step did, for its summary line and --json.
struct StepReport {
  bool skipped = false;      // its output was current: nothing was done
  std::string output;        // the file written (or found current)
  ShardId shard;
  CameraRange cameras;       // the shard's cameras (exposure, samples)
  double seconds = 0;        // the whole step
  double photo_seconds = 0;  // reading, splitting and masking photos
  double sampling_seconds = 0;
  size_t rays = 0, samples = 0, observations = 0;
  uint64_t bytes_read = 0;     // of the photo and part files it read
  uint64_t bytes_written = 0;  // of the file it wrote
};

// The shard's photos and masks exist (checked before a step builds its plan, so that a missing
// photo fails it at once): an error naming the file and the camera, or ok.
Status check_shard_files(const ShardedBake& bake, ShardId shard);

// Atlas step. The plan of make_bake_plan for `proxy` (masked = whether a mask folder is given),
// written to `path`.
Status write_atlas_part(const std::string& path, const ShardedBake& bake, const Mesh& proxy, const BakePlan& plan,
                        StepReport* report);
// Whether `path` holds the atlas part of this bake (then the atlas step is skipped).
bool atlas_part_is_current(const std::string& path, const ShardedBake& bake);
// The plan back from an atlas part: an error naming the part when it is of another bake.
Result<BakePlan> read_atlas_part(const std::string& path, const ShardedBake& bake, StepReport* report = nullptr);

// Exposure step for shard `shard` (`atlas_part`: the atlas part the plan came from, or "" when the
// step built its plan). Skipped when `path` is current.
Status bake_exposure_part(const std::string& path, const ShardedBake& bake, ShardId shard, const BakePlan& plan,
                          const std::string& atlas_part, StepReport* report);
// Reduce: every exposure part of one bake, in any order, to a gains part at `path`.
Status reduce_exposure_parts(const std::vector<std::string>& parts, const std::string& path, StepReport* report);

// Samples step for shard `shard`, with the gains of `gains_part` ("" when exposure is not
// equalised). Skipped when `path` is current.
Status bake_samples_part(const std::string& path, const ShardedBake& bake, ShardId shard, const BakePlan& plan,
                         const std::string& atlas_part, const std::string& gains_part, StepReport* report);

// Whether the exposure or samples part at `path` is what the step would make now from these
// inputs (the check the steps make first; `machtex cluster` makes it before submitting them).
bool shard_part_is_current(const std::string& path, const std::string& kind, const ShardedBake& bake, ShardId shard,
                           const std::string& atlas_part, const std::string& gains_part);
// Whether the gains part at `path` is the reduce of these exposure parts.
bool gains_part_is_current(const std::string& path, const std::vector<std::string>& exposure_parts);

// What a merged asset was made from: the bake, the parts (path, digest) and every photo and mask
// file the shards read.
struct MergeOrigin {
  BakeIdentity identity;
  std::vector<std::pair<std::string, std::string>> parts;
  std::vector<FileStamp> files;
};
struct MergeReport {
  MergeOrigin origin;
  std::vector<glm::vec3> exposure_gains;  // per camera (all 1 when not equalised)
  size_t exposure_texels = 0;
  bool exposure_equalised = false;
  size_t alpha_masks = 0;  // photos masked by their alpha channel
  size_t texels = 0, unseen_texels = 0, samples = 0, rays = 0;
  double seconds = 0;
  uint64_t bytes_read = 0;
  uint32_t atlas_width = 0, atlas_height = 0;
  std::vector<std::string> camera_names;
  size_t file_bytes = 0;  // of the asset written
};
// Merge: every samples part of one bake, in any order, into the asset at `path` (written through
// a temporary renamed into place; nothing is left on an error). Streamed: the samples go from the
// parts to the file block by block and are never all held (memory: the asset's frame and a block
// of samples, whatever the number of photos).
struct MergeOptions {
  uint64_t keep_free_bytes = 0;  // refused before writing when the asset would leave less free in its folder
  // Samples per block of the streamed pass, about (a block is at least 64 texels): its memory, 8
  // or 16 bytes a sample twice, against one read per camera and block.
  uint64_t block_samples = uint64_t(1) << 20;
};
Status merge_samples_parts(const std::vector<std::string>& parts, const std::string& path, const MergeOptions& options,
                           MergeReport* report);
// The kind of a part ("atlas", "exposure", "gains", "samples"), for the merge command to tell
// the reduce from the merge; an error naming the path for a file that is not a part.
Result<std::string> part_kind(const std::string& path);
// The digest that identifies a part's content and origin.
Result<std::string> part_digest(const std::string& path);

}  // namespace machtex
