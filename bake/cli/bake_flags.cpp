#include "bake/cli/bake_flags.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "bake/cameras/import.h"
#include "bake/photos.h"
#include "geometry/mesh_io.h"
#include "geometry/volume.h"
#include "runtime/file_util.h"

namespace machtex::cli {

void add_split_flags(CLI::App* cmd, SplitOptions* o) {
  cmd->add_option("--sigma-e", o->sigma_e, "Marr-Hildreth scale, pixels")->capture_default_str();
  cmd->add_option("--edge-threshold", o->edge_threshold, "minimum |L(p) - L(q)| across an edge's zero crossing")
      ->capture_default_str();
  cmd->add_option_function<float>(
         "--threshold",
         [o](float v) {
           std::fprintf(stderr, "machtex: --threshold is deprecated; use --edge-threshold\n");
           o->edge_threshold = v;
         },
         "deprecated spelling of --edge-threshold")
      ->group("");  // hidden from --help
  cmd->add_option("--sigma-g", o->sigma_g, "blur of t_n near edges, pixels")->capture_default_str();
  cmd->add_option("--region", o->region_radius, "region radius around edges where alpha = 1, pixels (0 = 2.5 sigma_g)")
      ->capture_default_str();
  cmd->add_option("--feather", o->feather, "width of alpha's fall-off beyond the region, pixels (0 = sigma_g)")
      ->capture_default_str();
}

void add_bake_options(CLI::App* cmd, BakeOptionArgs* args) {
  add_proxy_options(cmd, &args->proxy_args);
  cmd->add_option("--camera-format", args->camera_format, "auto | json | colmap | nerf | bundler | middlebury")
      ->capture_default_str();
  cmd->add_option("--texel-size", args->texel_size, "metres per texel (default: derived from the photos)");
  cmd->add_option("--uv", args->uv, "auto | keep | generate: the mesh's UVs or a generated atlas")->capture_default_str();
  cmd->add_option("--texture-space", args->texture_space,
                  "atlas: texels of an atlas of the proxy's charts; volume: the voxels its surface passes through "
                  "(runtime/ASSET_FORMAT.md \"Volume assets\")")
      ->capture_default_str();
  cmd->add_option("--padding", args->options.atlas.padding, "generated atlas: texels of gutter between charts, at least")
      ->capture_default_str();
  cmd->add_option("--max-size", args->options.atlas.max_size,
                  "generated atlas: texels per page side; more charts go to more pages")->capture_default_str();
  cmd->add_option("--encoding", args->encoding, "sample encoding: srgb8 (10 B/sample) or half (16 B/sample)")->capture_default_str();
  add_split_flags(cmd, &args->options.bake.split);
  cmd->add_option("--exposure", args->exposure,
                  "auto: estimate per-photo, per-channel gains from shared texels and divide them out; off")
      ->capture_default_str();
  cmd->add_option("--masks", args->masks,
                  "folder of per-photo masks (the photos' file names, or their stems .png): black = occluder or "
                  "background, never sampled; combined with the photos' alpha channels unless --alpha ignore");
  cmd->add_option("--alpha", args->alpha,
                  "auto: a photo's alpha channel masks it (transparent = never sampled); ignore")
      ->capture_default_str();
  cmd->add_option("--mask-feather", args->options.bake.mask_feather,
                  "mask weight ramp, fraction of the photo's smaller side")->capture_default_str();
  cmd->add_option("--border-feather", args->options.bake.border_feather,
                  "photo border fade, fraction of the smaller side")->capture_default_str();
  cmd->add_option("--ray-offset", args->options.bake.ray_offset,
                  "occlusion ray offset, metres (0 = 1e-4 of the proxy's diagonal)")->capture_default_str();
  cmd->add_option("--seam-radius", args->options.seams.radius,
                  "texels beyond each chart border covered by the seam map")->capture_default_str();
  cmd->add_option("--relief", args->relief,
                  "per-texel heights from the photos, samples taken on the displaced surface: auto | off")
      ->capture_default_str();
  cmd->add_option("--relief-range", args->relief_range,
                  "metres: heights within +-range (0 = 6% of the proxy's bounding-box diagonal)")
      ->capture_default_str();
  cmd->add_option("--relief-window", args->relief_window,
                  "texels: radius of the photo-consistency patch (and of the median that regularises it), 1 to 8")
      ->capture_default_str();
}

Result<PipelineOptions> to_pipeline_options(const BakeOptionArgs& args) {
  PipelineOptions options = args.options;
  if (!(args.texel_size >= 0) || !std::isfinite(args.texel_size))
    return Status::error("--texel-size must be a positive number of metres");
  options.texel_size = args.texel_size;
  if (!parse_uv_policy(args.uv, &options.atlas.uv))
    return Status::error("--uv must be auto, keep or generate, not '" + args.uv + "'");
  if (args.texture_space == "volume") options.volume = true;
  else if (args.texture_space != "atlas")
    return Status::error("--texture-space must be atlas or volume, not '" + args.texture_space + "'");
  if (options.atlas.padding < 0) return Status::error("--padding must not be negative");
  if (options.atlas.max_size <= 0) return Status::error("--max-size must be a positive number of texels");
  if (args.exposure == "auto") options.equalize_exposure = true;
  else if (args.exposure == "off") options.equalize_exposure = false;
  else return Status::error("--exposure must be auto or off, not '" + args.exposure + "'");
  if (!parse_sample_encoding(args.encoding, &options.bake.encoding))
    return Status::error("--encoding must be srgb8 or half, not '" + args.encoding + "'");
  if (args.relief == "auto") options.relief.enabled = true;
  else if (args.relief == "off") options.relief.enabled = false;
  else return Status::error("--relief must be auto or off, not '" + args.relief + "'");
  if (!(args.relief_range >= 0.f) || !std::isfinite(args.relief_range))
    return Status::error("--relief-range must be a positive number of metres (0 = derive it from the proxy)");
  options.relief.range = args.relief_range;
  if (args.relief_window < 1 || args.relief_window > 8)
    return Status::error("--relief-window must be 1 to 8 texels, not " + std::to_string(args.relief_window));
  options.relief.window = args.relief_window;
  options.relief.median_radius = args.relief_window;
  if (options.volume && options.relief.enabled)
    return Status::error("--relief auto needs --texture-space atlas (relief over voxels is not built yet)");
  if (options.volume && args.uv != "auto") return Status::error("--uv is for --texture-space atlas: voxels have no UVs");
  if (args.alpha != "auto" && args.alpha != "ignore")
    return Status::error("--alpha must be auto or ignore, not '" + args.alpha + "'");
  return options;
}

Status use_image_folder(const std::string& images_dir, std::vector<Camera>* cameras) {
  if (images_dir.empty()) return Status::ok();
  std::error_code ec;
  if (!std::filesystem::is_directory(images_dir, ec)) return Status::error(images_dir + ": no such image folder");
  for (Camera& c : *cameras)
    if (!c.image.empty()) c.image = join_path(images_dir, std::filesystem::path(c.image).filename().string());
  return Status::ok();
}

void use_level_set_voxels(const std::string& proxy_path, const ProxyOptions& proxy, const ProxyReport& report,
                          PipelineOptions* options) {
  if (!options->volume || !report.level_set) return;
  // The voxels sit on the level set's zero crossing, the occlusion rays meet its mesh, which
  // departs from it by up to about half a grid voxel: unless --ray-offset says otherwise, rays
  // start a grid voxel out so that a voxel does not shadow itself.
  if (options->bake.ray_offset == 0.f) options->bake.ray_offset = float(report.voxel_size);
  options->surface_voxels = [proxy_path, volume = proxy.volume](float voxel_size) {
    return level_set_surface_voxels(proxy_path, volume, voxel_size);
  };
}

Result<Mesh> read_play_mesh(const std::string& path) {
  auto mesh = read_mesh(path);
  if (mesh && mesh->triangle_count() == 0) return Status::error(path + ": no triangles");
  return mesh;
}

Result<BakeInputs> load_bake_inputs(const std::string& proxy_path, const std::string& cameras_path,
                                    const BakeOptionArgs& args, const std::string& images_dir) {
  BakeInputs in;
  auto proxy_options = to_proxy_options(args.proxy_args);
  if (!proxy_options) return proxy_options.status();
  auto cameras = read_cameras(cameras_path, args.camera_format);
  if (!cameras) return cameras.status();
  in.cameras = std::move(*cameras);
  MACHTEX_RETURN_IF_ERROR(use_image_folder(images_dir, &in.cameras));
  auto proxy = load_proxy(proxy_path, *proxy_options, &in.proxy_report);
  if (!proxy) return proxy.status();
  in.proxy = std::move(*proxy);
  in.proxy_path = proxy_path;
  in.proxy_options = *proxy_options;
  std::vector<std::vector<uint8_t>> alpha;
  auto photos = load_photos(in.cameras, args.alpha == "auto" ? &alpha : nullptr);
  if (!photos) return photos.status();
  in.photos = std::move(*photos);
  in.alpha_masks = size_t(std::count_if(alpha.begin(), alpha.end(), [](const auto& m) { return !m.empty(); }));
  if (in.alpha_masks > 0) in.masks = std::move(alpha);
  if (!args.masks.empty()) {
    auto masks = load_masks(in.cameras, args.masks);
    if (!masks) return masks.status();
    in.masks = intersect_masks(std::move(in.masks), *masks);
  }
  return in;
}

}  // namespace machtex::cli
