// machtex capture --scene NAME --out DIR [--photos N] [--frames N] [--orbit N]
//                 [--photo-size WxH] [--frame-size WxH] [--spp N]
// NAME: facade|facade-brick|flat|facade-levels|facade-specular|facade-light (scene_kind_names).

#include <cstdio>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>

#include "bake/cli/commands.h"
#include "bake/synth/capture.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {

struct CaptureArgs {
  std::string scene = "facade";
  std::string out;
  std::string photo_size = "1024x768";
  std::string frame_size = "1280x720";
  CaptureOptions options;
};

// Fails early, before minutes of rendering, when `dir` cannot be created or written; leaves
// nothing behind either way.
Status check_writable_folder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return Status::error(dir + ": exists and is not a folder");
  std::vector<fs::path> created;
  for (fs::path p = fs::absolute(dir, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created.push_back(p);
    if (p == p.parent_path()) break;
  }
  Status s = make_directories(dir);
  if (s) {
    const std::string probe = temporary_path_for(join_path(dir, "probe"));
    s = write_file_atomically(probe, "", 0);
    if (s) fs::remove(probe, ec);
    else s = Status::error(dir + ": cannot write into the output folder");
  }
  for (const fs::path& p : created) fs::remove(p, ec);  // innermost first; only empty folders go
  return s;
}

int run_capture(CaptureArgs args) {
  const std::string cmd = "capture";
  if (!parse_scene_kind(args.scene, &args.options.scene))
    return report_error(cmd, "unknown scene '" + args.scene + "' (expected " + scene_kind_names() + ")");
  if (Status s = parse_image_size(args.photo_size, &args.options.photo_width, &args.options.photo_height); !s)
    return report_error(cmd, "--photo-size: " + s.message());
  if (Status s = parse_image_size(args.frame_size, &args.options.frame_width, &args.options.frame_height); !s)
    return report_error(cmd, "--frame-size: " + s.message());
  if (Status s = validate(args.options); !s)
    return report_error(cmd, with_flag(s.message(), {{"photo count", "--photos"}, {"frame count", "--frames"},
                                                     {"orbit frame count", "--orbit"}, {"samples per pixel", "--spp"}}));
  if (Status s = check_writable_folder(args.out); !s) return report(cmd, s);

  auto cap = capture_scene(args.options, terminal_progress());
  if (!cap) return report_error(cmd, cap.message());
  if (Status s = write_capture(*cap, args.out); !s) return report(cmd, s);

  const CaptureOptions& o = args.options;
  const double mrays = double(cap->stats.rays()) / 1e6;
  std::printf("captured %s into %s: %d photos %dx%d, %d frames and %d orbit frames %dx%d, %d spp, %zu triangles\n",
              cap->scene.name.c_str(), args.out.c_str(), o.photo_count, o.photo_width, o.photo_height,
              o.frame_count, o.orbit_count, o.frame_width, o.frame_height, o.samples_per_pixel,
              cap->scene.geometry.triangle_count());
  std::printf("  rendered in %.2f s: %.1f M rays (%.1f M primary, %.1f M shadow), %.1f M rays/s\n",
              cap->seconds, mrays, cap->stats.primary_rays / 1e6, cap->stats.shadow_rays / 1e6,
              cap->seconds > 0 ? mrays / cap->seconds : 0.0);
  return 0;
}

}  // namespace

void add_capture_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<CaptureArgs>();
  auto* cmd = app.add_subcommand(
      "capture", "render a built-in scene: photographs, their cameras, a ground-truth camera path and the proxy");
  cmd->add_option("--scene", args->scene, std::string("scene: ") + scene_kind_names())->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--photos", args->options.photo_count, "number of photographs")->capture_default_str();
  cmd->add_option("--frames", args->options.frame_count, "ground-truth frames along the novel path")
      ->capture_default_str();
  cmd->add_option("--orbit", args->options.orbit_count,
                  "ground-truth frames off the path, up to 30 degrees beyond the photos' directions (0 = none)")
      ->capture_default_str();
  cmd->add_option("--photo-size", args->photo_size, "photograph size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--frame-size", args->frame_size, "ground-truth frame size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--spp", args->options.samples_per_pixel, "stratified samples per pixel (box filter)")
      ->capture_default_str();
  cmd->callback([args, &ctx] { ctx.exit_code = run_capture(*args); });
}

}  // namespace machtex::cli
