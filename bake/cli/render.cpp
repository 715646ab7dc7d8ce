// machtex render ASSET --cameras CAMERAS.json [--camera NAME] --mode MODE [--mesh M] --out DIR
// Renders views one by one with no state between them (render_single_view).

#include <chrono>
#include <cstdio>
#include <memory>

#include "bake/cameras/import.h"
#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "runtime/io/blend_flags.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/io/seam_flags.h"
#include "runtime/playback.h"
#include "runtime/timing.h"

namespace machtex::cli {

namespace {

struct RenderArgs {
  std::string asset, cameras, camera, out;
  std::string camera_format = "auto";
  std::string mode = "fdi";
  BlendFlags blend;
  std::string relief = "on";
  VolumeFlags volume;
  SeamFlags seams;
};

int run_render(const RenderArgs& args) {
  const std::string cmd = "render";
  PlaybackOptions options;
  const Status blend = apply_blend_flags(args.blend, &options.blend);
  if (!blend) return report_error(cmd, blend.message());
  const Status relief = apply_relief_flag(args.relief, &options.relief);
  if (!relief) return report_error(cmd, relief.message());
  if (const Status volume = apply_volume_flags(args.volume, &options.render); !volume)
    return report_error(cmd, volume.message());
  if (!parse_blend_mode(args.mode, &options.blend.mode))
    return report_error(cmd, "--mode must be one of " + blend_mode_names() + ", not '" + args.mode + "'");
  Status flags = apply_seam_flags(args.seams, &options);
  if (!flags) return report_error(cmd, flags.message());

  auto asset = Asset::read(args.asset);
  if (!asset) return report_error(cmd, asset.message());
  Result<Mesh> mesh = Mesh{};
  if (!args.volume.mesh.empty()) {
    mesh = read_play_mesh(args.volume.mesh);
    if (!mesh) return report_error(cmd, mesh.message());
    options.mesh = {{mesh->positions.data(), mesh->positions.size()}, {}, {mesh->indices.data(), mesh->indices.size()}};
  }
  if (Status playable = check_playback(asset->view(), options, args.asset); !playable)
    return report_error(cmd, playable.message());
  auto cams = read_cameras(args.cameras, args.camera_format);
  if (!cams) return report_error(cmd, cams.message());
  std::vector<Camera> views = *cams;
  if (!args.camera.empty()) {
    const int i = find_camera(views, args.camera);
    if (i < 0) return report_error(cmd, args.cameras + ": no camera named '" + args.camera + "'");
    views = {views[size_t(i)]};
  }
  Status s = make_directories(args.out);
  if (!s) return report_error(cmd, s.message());
  double seconds = 0;
  // The hole-fill plan depends on the asset only: built once, not per view.
  std::unique_ptr<HoleFill> holes;
  if (options.holes == HoleMode::fill && unseen_texel_count(asset->view()) > 0)
    holes = std::make_unique<HoleFill>(asset->view());
  for (const Camera& view : views) {
    const auto t0 = std::chrono::steady_clock::now();
    Frame frame = render_single_view(asset->view(), view, options, nullptr, holes.get());
    seconds += seconds_since(t0);
    s = write_image_linear(join_path(args.out, view.name + ".png"), frame.color);
    if (s) s = write_image_raw8(join_path(args.out, view.name + "_coverage.png"),
                                mask_image(frame.coverage, frame.width, frame.height));
    if (!s) return report_error(cmd, s.message());
  }
  std::printf("rendered %zu view(s) with %s%s%s (%s weights, k = %d, fdi width %.3g) into %s, %.1f ms/view\n",
              views.size(), mode_name(options).c_str(),
              args.volume.mesh.empty() ? "" : (" on " + args.volume.mesh).c_str(),
              asset->view().has_relief() ? (options.relief.enabled ? ", relief on" : ", relief off") : "", args.blend.weights.c_str(), args.blend.k, args.blend.fdi_width,
              args.out.c_str(), 1e3 * seconds / double(views.size()));
  return 0;
}

}  // namespace

void add_render_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "render views of an asset one by one (no state between views)");
  cmd->add_option("asset", args->asset, "the .mtex asset")->required();
  cmd->add_option("--cameras", args->cameras, "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler bundle.out, Middlebury *_par.txt")->required();
  cmd->add_option("--camera-format", args->camera_format, "auto | json | colmap | nerf | bundler | middlebury")
      ->capture_default_str();
  cmd->add_option("--camera", args->camera, "render only the camera with this name");
  cmd->add_option("--mode", args->mode, blend_mode_names(" | "))->capture_default_str();
  add_blend_flags(cmd, &args->blend);
  add_relief_flag(cmd, &args->relief);
  add_volume_flags(cmd, &args->volume, "obj, ply, off, stl, om");
  add_seam_flags(cmd, &args->seams, /*temporal=*/false);
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->callback([&ctx, args] { ctx.exit_code = run_render(*args); });
}

}  // namespace machtex::cli
