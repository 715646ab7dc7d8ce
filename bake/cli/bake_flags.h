#pragma once
// The options of every command that bakes (`bake`, `eval`): camera format, masks, exposure,
// texel size, atlas, encoding, frequency split, feathers, ray offset, seam radius and the shared
// proxy options (proxy_flags.h); the same flags with the same defaults and the same messages as
// `machtex bake`, so a capture is evaluated with exactly the options it is baked with. Also
// loading a command's inputs (proxy, cameras, photos, masks) in `machtex bake`'s order. (The
// blend flags of the commands that render are runtime/io/blend_flags.h.)

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "bake/cli/proxy_flags.h"
#include "bake/pipeline.h"
#include "geometry/mesh.h"
#include "geometry/proxy_io.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex::cli {

struct BakeOptionArgs {
  std::string camera_format = "auto";
  std::string masks;             // folder, "" = none
  std::string alpha = PhotoFileOptions{}.alpha_masks ? "auto" : "ignore";  // auto: alpha masks the photo
  std::string exposure = PipelineOptions{}.equalize_exposure ? "auto" : "off";
  float texel_size = PipelineOptions{}.texel_size;
  std::string uv = "auto";
  std::string texture_space = "atlas";
  std::string encoding = to_string(BakeOptions{}.encoding);
  std::string relief = ReliefBakeOptions{}.enabled ? "auto" : "off";
  float relief_range = ReliefBakeOptions{}.range;
  int relief_window = ReliefBakeOptions{}.window;
  PipelineOptions options;       // split, feathers, atlas padding and size, seams, ray offset
  ProxyArgs proxy_args;
};

// The frequency split's flags, one name per option for every command that splits photos (bake,
// split, eval): --sigma-e, --edge-threshold, --sigma-g, --region, --feather. The old spelling
// --threshold still works and warns that it is deprecated.
void add_split_flags(CLI::App* cmd, SplitOptions* options);

// Registers every flag above (not --proxy, --cameras, --out or --json, which each command words
// itself).
void add_bake_options(CLI::App* cmd, BakeOptionArgs* args);

// The pipeline options (masks not loaded yet), or an error message naming the flag.
Result<PipelineOptions> to_pipeline_options(const BakeOptionArgs& args);

struct BakeInputs {
  Mesh proxy;
  std::string proxy_path;
  ProxyOptions proxy_options;
  ProxyReport proxy_report;
  std::vector<Camera> cameras;
  std::vector<Image> photos;  // linear light, one per camera
  // Per camera (an empty entry = none), the photo's alpha mask intersected with its --masks
  // file, as `machtex bake` combines them; empty when no photo has a mask.
  std::vector<std::vector<uint8_t>> masks;
  size_t alpha_masks = 0;  // photos masked by their alpha channel
};
// `images_dir`, when not empty, replaces the folder of every camera's image (the file name is
// kept): the one rule of every command's --images. An error names a folder that does not exist.
Status use_image_folder(const std::string& images_dir, std::vector<Camera>* cameras);

// Reads the cameras (--camera-format), the proxy (its options), the photos and their masks
// (alpha channels with --alpha auto, and --masks).
// `images_dir`: as use_image_folder. Errors name the file.
// With --texture-space volume (options->volume) and a level-set proxy (a .vdb level set, not
// remeshed: report.level_set), the bake's voxels come from the grid itself
// (geometry/volume.h level_set_surface_voxels) instead of from its mesh, which the bake's rays
// and the asset's drawing still use; occlusion rays then start a grid voxel out unless
// --ray-offset is given (the mesh departs from the zero crossing by up to about half a voxel).
// Otherwise nothing changes.
void use_level_set_voxels(const std::string& proxy_path, const ProxyOptions& proxy, const ProxyReport& report,
                          PipelineOptions* options);

// The mesh of `--mesh M` (render, eval): any mesh file geometry/mesh_io.h reads, with a triangle.
Result<Mesh> read_play_mesh(const std::string& path);

Result<BakeInputs> load_bake_inputs(const std::string& proxy_path, const std::string& cameras_path,
                                    const BakeOptionArgs& args, const std::string& images_dir = "");

}  // namespace machtex::cli
