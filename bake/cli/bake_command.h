#pragma once
// `machtex bake`'s arguments, shared with the commands that run its steps elsewhere (`merge`,
// `cluster`): the flags and their registration on a CLI11 command, the photo-file options they
// give, and the bake's identity that every part of a sharded bake records (bake/sharded.h):
// every flag that changes the asset as given (or its default), the proxy file's stamp and the
// cameras' digest.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "bake/cli/bake_flags.h"
#include "bake/pipeline.h"
#include "bake/sharded.h"
#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex::cli {

struct BakeArgs {
  std::string proxy, cameras, images, out, json;
  BakeOptionArgs common;  // the flags every baking command shares (bake_flags.h)
  std::string cache_mb = "256";
  std::string keep_split_mb = "512";
  std::string keep_free = "0";
  // The steps of a sharded bake (bake/sharded.h).
  std::string shard;           // "I/N": bake shard I of N into a part at --out
  bool atlas_only = false;     // write the atlas part at --out and stop
  std::string atlas;           // an atlas part to take the plan from
  bool exposure_stats = false; // the first pass: the shard's exposure statistics
  std::string exposure_gains;  // the reduce's gains part, for the second pass
};

// Registers every flag of `machtex bake` on `cmd`.
void add_bake_flags(CLI::App* cmd, BakeArgs* args);

// The flags of `machtex bake` that change nothing in the asset: where the outputs go, caches
// and memory, and which step of a sharded bake runs.
bool flag_changes_asset(const std::string& long_name);

// The pipeline and photo-file options of parsed arguments (masks not loaded), or an error
// naming the flag.
Result<PipelineOptions> bake_pipeline_options(const BakeArgs& args, PhotoFileOptions* files);

// The bake's identity from `cmd` (the bake command the arguments were parsed on): every flag that
// changes the asset, its value as given or its default; the proxy's and the mask folder's
// absolute paths, the proxy file's size and modification time; the cameras' digest (names,
// images, sizes, intrinsics, poses, distortion, exactly).
Result<BakeIdentity> bake_identity(const CLI::App& cmd, const BakeArgs& args, const std::vector<Camera>& cameras);

// `machtex merge --json RECORD` records what the asset was made from. Whether the asset it names
// is still the one written then and was made from this bake and these photo and mask files, as
// they are now (then the whole sharded bake is done: `machtex cluster` submits nothing).
bool merged_asset_is_current(const std::string& record, const BakeIdentity& identity);

}  // namespace machtex::cli
