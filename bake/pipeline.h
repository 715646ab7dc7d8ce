#pragma once
// The whole bake from a proxy mesh, cameras and photographs to an asset: ray scene, texel size
// (derived from the photos unless given), atlas, frequency split, visibility and sampling.
// Shared by `machtex bake` and `machtex demo`.

#include <optional>
#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "atlas/seam_map.h"
#include "bake/baker.h"
#include "geometry/mesh.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/progress.h"

namespace machtex {

struct PipelineOptions {
  float texel_size = 0;  // metres per texel; 0 = derive from the photos (texel_size.h)
  AtlasOptions atlas;    // its texel_size is set from the above
  BakeOptions bake;
  SeamMapOptions seams;  // the seam map stored in the asset when the atlas has seams
  // Per camera, a mask of usable pixels (the photo's size, nonzero = usable: not an occluder or
  // background); empty = no masks, an empty entry = that photo has none.
  std::vector<std::vector<uint8_t>> masks;
  bool equalize_exposure = true;  // estimate per-photo gains and divide them out (baker.h)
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
  double exposure_seconds = 0;
  uint32_t charts = 0;
  size_t seam_edges = 0, seam_ghosts = 0;
  double scene_seconds = 0, texel_size_seconds = 0, atlas_seconds = 0, seam_seconds = 0, total_seconds = 0;
};

// `photos[i]` is cameras[i]'s photograph (linear light, the camera's size). `atlas_out` and
// `scene_out`, when given, receive the atlas and the proxy's ray scene (for measurements).
Result<AssetData> bake_pipeline(const Mesh& proxy, const std::vector<Camera>& cameras,
                                const std::vector<Image>& photos, const PipelineOptions& options,
                                const ProgressFn& progress, PipelineReport* report,
                                Atlas* atlas_out = nullptr,
                                std::optional<RayScene>* scene_out = nullptr);

}  // namespace machtex
