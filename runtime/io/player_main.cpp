// machtex-play: plays a camera file through one Playback (runtime/playback.h), one frame per
// camera, and writes DIR/<camera>.png (sRGB) and DIR/<camera>_coverage.png.
//
//   machtex-play ASSET --cameras CAMERAS.json [--camera NAME] --mode nearest|linear|fdi|fdi-paper
//                [--weights ulr|angular] [--k 2] [--fdi-width 0.3] [--mesh M.obj] --out DIR [--threads N]
//
// Every input is checked before anything is written; a bad input is one line on stderr
// ("machtex-play: ...") and exit code 1, and a failure while writing removes what this run
// wrote, so no partial output is left behind.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/io/blend_flags.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/draw_mesh.h"
#include "runtime/io/image_io.h"
#include "runtime/io/seam_flags.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"

namespace {

using namespace machtex;

struct Args {
  std::string asset, cameras, camera, mode, out;
  BlendFlags blend;
  std::string relief = "on";
  VolumeFlags volume;
  int threads = 0;
  SeamFlags seams;
};

int fail(const std::string& message) {
  std::string line = message;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  while (!line.empty() && line.back() == ' ') line.pop_back();
  std::fprintf(stderr, "machtex-play: %s\n", line.c_str());
  return 1;
}

// A camera name becomes a file name: it must not leave DIR.
bool safe_file_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." &&
         name.find_first_of("/\\") == std::string::npos;
}

int play(const Args& args) {
  PlaybackOptions options;
  if (!parse_blend_mode(args.mode, &options.blend.mode))
    return fail("--mode must be one of " + blend_mode_names() + ", not '" + args.mode + "'");
  const Status blend = apply_blend_flags(args.blend, &options.blend);
  if (!blend) return fail(blend.message());
  const Status relief = apply_relief_flag(args.relief, &options.relief);
  if (!relief) return fail(relief.message());
  if (const Status volume = apply_volume_flags(args.volume, &options.render); !volume) return fail(volume.message());
  if (args.threads < 0) return fail("--threads must be >= 0");
  const Status flags = apply_seam_flags(args.seams, &options);
  if (!flags) return fail(flags.message());
  set_runtime_threads(args.threads);

  auto asset = Asset::read(args.asset);
  if (!asset) return fail(asset.message());
  Result<DrawMesh> mesh = DrawMesh{};
  if (!args.volume.mesh.empty()) {
    mesh = read_draw_mesh(args.volume.mesh);
    if (!mesh) return fail(mesh.message());
    options.mesh = mesh->view();
  }
  if (Status playable = check_playback(asset->view(), options, args.asset); !playable) return fail(playable.message());
  auto cameras = read_camera_json(args.cameras);
  if (!cameras) return fail(cameras.message());
  std::vector<Camera> views = cameras->cameras;
  if (!args.camera.empty()) {
    const int i = find_camera(views, args.camera);
    if (i < 0) return fail(args.cameras + ": no camera named '" + args.camera + "'");
    views = {views[size_t(i)]};
  }
  for (const Camera& view : views)
    if (!safe_file_name(view.name))
      return fail(args.cameras + ": camera name '" + view.name + "' cannot be used as a file name");

  namespace fs = std::filesystem;
  std::error_code ec;
  const bool out_existed = fs::exists(args.out, ec);
  if (out_existed && !fs::is_directory(args.out, ec))
    return fail(args.out + ": exists and is not a folder");
  Status status = make_directories(args.out);
  if (!status) return fail(status.message());

  std::vector<std::string> written;
  auto undo = [&](const std::string& message) {
    for (const std::string& path : written) fs::remove(path, ec);
    if (!out_existed) fs::remove(args.out, ec);  // only removes it when empty
    return fail(message);
  };

  Playback playback(asset->view(), options);
  for (const Camera& view : views) {
    const Frame& frame = playback.render(view);
    const std::string image_path = join_path(args.out, view.name + ".png");
    const std::string mask_path = join_path(args.out, view.name + "_coverage.png");
    status = write_image_linear(image_path, frame.color);
    if (!status) return undo(status.message());
    written.push_back(image_path);
    status = write_image_raw8(mask_path, mask_image(frame.coverage, frame.width, frame.height));
    if (!status) return undo(status.message());
    written.push_back(mask_path);
  }

  const PlaybackTimings& t = playback.timings();
  const double frames = double(std::max(1, playback.views_played()));
  std::printf("machtex-play: %d frame(s), %s%s (%s weights, k = %d, fdi width %g), atlas %ux%u, "
              "%zu camera(s)\n",
              playback.views_played(), mode_name(options).c_str(),
              options.seams.strategy == SeamStrategy::none ? ""
                  : (options.temporal.enabled ? " with temporal coherence" : " without temporal coherence"),
              to_string(options.blend.weighting), options.blend.k, double(options.blend.fdi_width),
              asset->view().atlas_width, asset->view().atlas_height, asset->view().cameras.size());
  if (options.mesh.indices.size > 0)
    std::printf("  drawn on %s (%zu triangles)\n", args.volume.mesh.c_str(), options.mesh.indices.size / 3);
  if (asset->view().has_relief())
    std::printf("  relief %s (march %.2f ms/view, included in blend)\n", options.relief.enabled ? "on" : "off",
                1e3 * t.relief_seconds / frames);
  std::printf("  blend  %.2f ms/view\n  render %.2f ms/view\n  wrote %zu file(s) to %s\n",
              1e3 * t.blend_seconds / frames, 1e3 * t.render_seconds / frames, written.size(),
              args.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  CLI::App app{"machtex-play: plays a camera file through the machtex runtime's playback state"};
  app.add_option("asset", args.asset, "the .mtex asset")->required();
  app.add_option("--cameras", args.cameras, "camera file (project JSON)")->required();
  app.add_option("--camera", args.camera, "play only the camera with this name");
  app.add_option("--mode", args.mode, "blend mode: " + blend_mode_names(" | "))->required();
  add_blend_flags(&app, &args.blend);
  add_relief_flag(&app, &args.relief);
  add_volume_flags(&app, &args.volume, ".obj");
  add_seam_flags(&app, &args.seams, /*temporal=*/true);
  app.add_option("--out", args.out, "output folder")->required();
  app.add_option("--threads", args.threads, "worker threads (0 = all cores)")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(std::string(e.what()) + " (see --help)");
  }
  return play(args);
}
