#pragma once
// The whole bake from a proxy mesh, cameras and photographs to an asset: ray scene, texel size
// (derived from the photos unless given), atlas, frequency split, visibility and sampling.
//
// The four bakes, by what they start from (all give the same bytes for the same photos):
//   bake_proxy_from_files  a proxy and photo files, read one photo at a time (`machtex bake`)
//   bake_proxy_in_memory   a proxy and decoded photos held in memory (`machtex demo`, eval)
//   bake_atlas_streamed    an atlas and a source of split photos, one alive at a time (baker.h)
//   bake_atlas_in_memory   an atlas and every photo split in memory (baker.h)

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "atlas/seam_map.h"
#include "bake/baker.h"
#include "bake/relief.h"
#include "geometry/mesh.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/progress.h"

namespace machtex {

struct PipelineOptions {
  float texel_size = 0;  // metres per texel; 0 = derive from the photos (atlas/texel_size.h)
  AtlasOptions atlas;    // its texel_size is set from the above
  bool volume = false;   // the texture space: the voxels of the proxy's surface at the texel size
                         // (atlas/atlas.h build_volume_atlas) instead of an atlas of its charts
  // With `volume`: the voxels at a voxel size when they come from elsewhere than the proxy mesh
  // (a level-set proxy's own, geometry/volume.h level_set_surface_voxels); unset: the mesh's.
  std::function<Result<std::vector<SurfaceVoxel>>(float voxel_size)> surface_voxels;
  BakeOptions bake;
  SeamMapOptions seams;  // the seam map stored in the asset when the atlas has seams
  ReliefBakeOptions relief;  // heights from the photos (bake/relief.h), sampled at the displaced surface
  // Per camera, a mask of usable pixels (the photo's size, nonzero = usable: not an occluder or
  // background); empty = no masks, an empty entry = that photo has none.
  std::vector<std::vector<uint8_t>> masks;
  bool equalize_exposure = true;  // estimate per-photo gains and divide them out (baker.h)
  // Free disk space, checked once the atlas is built and before any photo is split: the bake
  // fails up front ("needs about X GB in DIR, only Y GB free") when the asset's estimated size
  // (estimate_asset_bytes, an upper bound) plus keep_free_bytes exceeds the space available in
  // `folder` (where the asset will be written). Empty folder = no check.
  struct DiskCheck {
    std::string folder;
    uint64_t keep_free_bytes = 0;
    // Bytes available in a folder's file system; empty = std::filesystem::space's `available`.
    std::function<Result<uint64_t>(const std::string& folder)> free_space;
  } disk;
};

struct PipelineReport {
  float texel_size = 0;
  bool texel_size_derived = false;
  int atlas_width = 0, atlas_height = 0;
  size_t valid_texels = 0;
  bool generated_uvs = false;
  std::string uv_note;
  BakeStats stats;
  std::vector<glm::vec3> exposure_gains;  // per camera (all 1 when not equalised)
  size_t exposure_texels = 0;             // texels the gains were estimated from
  double exposure_seconds = 0;            // (files: the first pass, reading and splitting included)
  uint64_t estimated_asset_bytes = 0;     // the disk check's estimate (0 without a check)
  uint64_t free_bytes = 0;                // what it found free
  size_t alpha_masks = 0;                 // photos masked by their alpha channel (files)
  bool relief = false;                    // heights estimated and stored
  ReliefEstimate relief_estimate;         // its figures (heights cleared: they are in the asset)
  uint32_t charts = 0;
  size_t seam_edges = 0, seam_crossings = 0;
  double scene_seconds = 0, texel_size_seconds = 0, atlas_seconds = 0, seam_seconds = 0, total_seconds = 0;
};

// The photo-independent half of a bake: the proxy's ray scene, the texel size (derived from the
// cameras unless given), the atlas, its seam map and the asset's frame. Every bake builds it
// first; a sharded bake (sharded.h) builds it once, in its atlas step, and its other steps read it.
struct BakePlan {
  std::optional<RayScene> scene;  // the proxy's
  Atlas atlas;                    // (read back from an atlas part: the texels, sizes, pages, texel
                                  // size, mesh and UV note; no gutter or triangle maps)
  float ray_offset = 0;           // metres, as the bake casts its rays (BakeOptions::ray_offset or
                                  // the proxy's default)
  // The asset without its texels and samples: header, cameras, the mesh with atlas UVs, pages,
  // the gutter, the seam map (when the atlas has seams) and the bake options.
  AssetData frame;
  PipelineReport report;          // texel size, atlas, seams and their timings (and relief's)
  // With relief (estimate_plan_relief): per atlas texel, the heights the samples are taken at;
  // empty when the self-check kept none (the bake is then the plain one's), or without relief.
  std::vector<float> relief_heights;
  float relief_range = 0;         // metres, with heights
};
// `masked`: whether any photo is masked (the frame's "masks" option). Errors: the proxy's (no
// ray scene), the texel size's, the atlas's.
Result<BakePlan> make_bake_plan(const Mesh& proxy, const std::vector<Camera>& cameras, const PipelineOptions& options,
                                bool masked);
// The relief step of a bake (bake/relief.h) on a plan: the heights from every camera's photo as
// sRGB luma (`lumas`, one per camera), into plan->relief_heights and relief_range, their figures
// into plan->report (relief, relief_estimate) and the frame's bake options. Errors: the estimate's.
Status estimate_plan_relief(const std::vector<Camera>& cameras, const ReliefBakeOptions& options,
                            const std::vector<LumaImage>& lumas, const ProgressFn& progress, BakePlan* plan);
// The frame's "masks" option for `masked` (the sharded merge learns it from the parts).
void set_masked(bool masked, AssetData* frame);

// `photos[i]` is cameras[i]'s photograph (linear light, the camera's size). `atlas_out` and
// `scene_out`, when given, receive the atlas and the proxy's ray scene (for measurements).
Result<AssetData> bake_proxy_in_memory(const Mesh& proxy, const std::vector<Camera>& cameras,
                                const std::vector<Image>& photos, const PipelineOptions& options,
                                const ProgressFn& progress, PipelineReport* report,
                                Atlas* atlas_out = nullptr,
                                std::optional<RayScene>* scene_out = nullptr);

// The same bake with the photos read from the cameras' image files as they are needed, for photo
// sets too large to hold in memory (any size works; a 24 MP photo is 288 MB decoded and 576 MB
// split): each photo is read through OpenImageIO's ImageCache (photo_cache.h), split in bands
// (frequency_split_rows), masked and sampled camera-major (bake_atlas_streamed); read twice when
// exposure is equalised, unless kept (keep_split_mb). Gives the AssetData that load_photos +
// load_masks + bake_proxy_in_memory give (alpha and folder masks combined as intersect_masks does),
// byte for byte. Every photo's header (it exists, decodes, has its camera's size) and mask file
// is checked before the bake starts. Memory: one split photo plus the samples (baker.h), the
// cache's strips and the kept split photos.
struct PhotoFileOptions {
  size_t cache_mb = 256;    // MiB of decoded strips the ImageCache keeps (OIIO's max_memory_MB)
  size_t keep_split_mb = 512;  // MiB of split photos kept from the exposure pass for the sampling
                               // pass, in camera order while they fit (each saves a second read
                               // and split); 0 = none
  bool alpha_masks = true;  // a photo's alpha channel masks it (load_photos' alpha_masks)
  std::string mask_folder;  // per-photo masks (load_masks' file naming); empty = none
  int band_rows = 512;      // output rows per band of the frequency split
};
// Every camera's photo read from its file as sRGB luma (what the relief sweep reads): one photo at a
// time, 1 byte per pixel kept. Errors name the file.
Result<std::vector<LumaImage>> read_photo_lumas(const std::vector<Camera>& cameras, const PhotoFileOptions& files,
                                                const BakeOptions& options);

Result<AssetData> bake_proxy_from_files(const Mesh& proxy, const std::vector<Camera>& cameras,
                                      const PhotoFileOptions& files, const PipelineOptions& options,
                                      const ProgressFn& progress, PipelineReport* report,
                                      Atlas* atlas_out = nullptr,
                                      std::optional<RayScene>* scene_out = nullptr);

}  // namespace machtex
