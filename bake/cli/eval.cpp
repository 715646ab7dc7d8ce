// machtex eval --proxy P --cameras C [--images DIR] [--every K] [--texture-space volume [--mesh M]] [--json FILE] --out DIR
// Leave-one-out on a real capture (bake/eval/eval.h): per held-out photo, bake without it, render its
// camera as a pinhole camera in every mode, measure against the photo resampled to that camera.
//
// The --json report's keys:
//   modes.{nearest,linear,fdi}.{psnr, ssim, mach_bands, spurious_mach_bands, missing_mach_bands,
//     mach_f1, edge_fidelity}: means over the measured views (edge fidelity over its finite values)
//   views[]: per held-out view: name, camera (index), skipped and skip_reason, proxy_pixels,
//     coverage_pixels (the measured mask), eroded_pixels, photo_mach_bands, bake_seconds and
//     bake_stages (atlas, split, exposure and sampling seconds), render_seconds, metric_seconds,
//     and modes with the keys above
//   cameras, every, evaluated_views, measured_views, proxy, texel_size, atlas, texture_space
//   ("atlas" | "volume"), voxels (volume), mesh (the mesh played on, or null), blend, metric,
//   masks, exposure, bake_seconds, seconds
// A non-finite figure (edge fidelity against a photo with no edges) is null.

#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "runtime/io/blend_flags.h"
#include "bake/eval/eval.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {

struct EvalArgs {
  std::string proxy, cameras, images, out, json;
  int every = 1;
  BakeOptionArgs bake;
  BlendFlags blend;
  VolumeFlags volume;
};

nlohmann::json mode_json(const ModeMetrics& m) {
  // Non-finite values (edge fidelity against a photo without edges) are written as null.
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"psnr", number(m.psnr)},
          {"ssim", number(m.ssim)},
          {"mach_bands", m.mach_bands},
          {"spurious_mach_bands", m.spurious},
          {"missing_mach_bands", m.missing},
          {"mach_f1", number(m.mach_f1)},
          {"edge_fidelity", number(m.edge_fidelity)}};
}

nlohmann::json report_json(const EvalArgs& args, const BakeInputs& in, const EvalOptions& o, const EvalResult& r) {
  nlohmann::json j;
  j["cameras"] = in.cameras.size();
  j["every"] = args.every;
  j["evaluated_views"] = r.views.size();
  j["measured_views"] = r.measured_views;
  j["proxy"] = {{"kind", in.proxy_report.kind}, {"triangles", in.proxy_report.triangles},
                {"summary", in.proxy_report.summary}};
  j["texel_size"] = r.texel_size;
  j["texel_size_derived"] = r.texel_size_derived;
  j["atlas"] = {{"width", r.atlas_width}, {"height", r.atlas_height}, {"valid_texels", r.valid_texels}};
  j["texture_space"] = r.volume ? "volume" : "atlas";
  if (r.volume) j["voxels"] = r.valid_texels;
  j["mesh"] = args.volume.mesh.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.volume.mesh);
  j["blend"] = {{"weights", to_string(o.blend.weighting)}, {"k", o.blend.k}, {"fdi_width", o.blend.fdi_width}};
  j["metric"] = {{"sigma", o.metrics.sigma}, {"threshold", o.metrics.threshold},
                 {"match_radius", o.metrics.match_radius}, {"erosion_radius", mach_erosion_radius(o.metrics)}};
  j["masks"] = {{"from_alpha", in.alpha_masks}, {"from_folder", !args.bake.masks.empty()}};
  j["exposure"] = o.pipeline.equalize_exposure ? "auto" : "off";
  nlohmann::json modes;
  for (int m = 0; m < kEvalModeCount; ++m) modes[to_string(kEvalModes[size_t(m)])] = mode_json(r.mean[size_t(m)]);
  j["modes"] = modes;
  nlohmann::json views = nlohmann::json::array();
  for (const ViewEval& v : r.views) {
    nlohmann::json e = {{"name", v.name},
                        {"camera", v.camera},
                        {"skipped", v.skipped},
                        {"proxy_pixels", v.proxy_pixels},
                        {"coverage_pixels", v.coverage_pixels},
                        {"eroded_pixels", v.eroded_pixels},
                        {"photo_mach_bands", v.photo_mach_bands},
                        {"bake_seconds", v.bake_seconds},
                        {"bake_stages", {{"atlas_seconds", v.atlas_seconds}, {"split_seconds", v.split_seconds},
                                         {"exposure_seconds", v.exposure_seconds},
                                         {"sampling_seconds", v.sampling_seconds}}},
                        {"render_seconds", v.render_seconds},
                        {"metric_seconds", v.metric_seconds}};
    if (v.skipped) {
      e["skip_reason"] = v.skip_reason;
    } else {
      nlohmann::json vm;
      for (int m = 0; m < kEvalModeCount; ++m) vm[to_string(kEvalModes[size_t(m)])] = mode_json(v.modes[size_t(m)]);
      e["modes"] = vm;
    }
    views.push_back(e);
  }
  j["views"] = views;
  j["images"] = args.out;
  j["bake_seconds"] = r.bake_seconds;
  j["seconds"] = r.seconds;
  return j;
}

void print_table(const EvalArgs& args, const BakeInputs& in, const EvalResult& r) {
  std::printf("machtex eval: %zu cameras, %zu views held out (every %d), %zu measured; proxy %s, %zu triangles\n",
              in.cameras.size(), r.views.size(), args.every, r.measured_views, in.proxy_report.kind.c_str(),
              in.proxy_report.triangles);
  if (r.volume)
    std::printf("  volume of %zu voxels, voxel size %.4g m (%s)%s\n", r.valid_texels, r.texel_size,
                r.texel_size_derived ? "derived from all cameras" : "given",
                args.volume.mesh.empty() ? "" : (", played on " + args.volume.mesh).c_str());
  else
    std::printf("  atlas %dx%d, %zu valid texels, texel size %.4g m (%s)\n", r.atlas_width, r.atlas_height,
                r.valid_texels, r.texel_size, r.texel_size_derived ? "derived from all cameras" : "given");
  std::printf("\n%-16s %9s   %-22s   %-22s %7s\n", "view", "coverage", "PSNR nearest/linear/fdi",
              "F1 nearest/linear/fdi", "bake s");
  for (const ViewEval& v : r.views) {
    if (v.skipped) {
      std::printf("%-16s %9zu   skipped: %s\n", v.name.c_str(), v.coverage_pixels, v.skip_reason.c_str());
      continue;
    }
    std::printf("%-16s %9zu   %6.2f %6.2f %6.2f   %6.3f %6.3f %6.3f   %7.2f\n", v.name.c_str(), v.coverage_pixels,
                v.modes[0].psnr, v.modes[1].psnr, v.modes[2].psnr, v.modes[0].mach_f1, v.modes[1].mach_f1,
                v.modes[2].mach_f1, v.bake_seconds);
  }
  std::printf("\n%-22s %8s %9s %8s %7s %8s %7s %7s\n", ("mean over " + std::to_string(r.measured_views) + " views").c_str(),
              "mach", "spurious", "missing", "F1", "fidelity", "PSNR", "SSIM");
  for (int m = 0; m < kEvalModeCount; ++m) {
    const ModeMetrics& mm = r.mean[size_t(m)];
    std::printf("%-22s %8.0f %9.0f %8.0f %7.3f %8.3f %7.2f %7.4f\n", to_string(kEvalModes[size_t(m)]), mm.mach_bands,
                mm.spurious, mm.missing, mm.mach_f1, mm.edge_fidelity, mm.psnr, mm.ssim);
  }
  std::printf("\ntotal %.1f s (bakes %.1f s); side-by-side images (photo | render | 4x difference) in %s\n", r.seconds,
              r.bake_seconds, args.out.c_str());
}

int run_eval(const EvalArgs& args) {
  const std::string cmd = "eval";
  if (args.every < 1)
    return report_error(cmd, "--every must be at least 1 (evaluate every K-th camera), not " + std::to_string(args.every));
  auto pipeline = to_pipeline_options(args.bake);
  if (!pipeline) return report_error(cmd, pipeline.message());
  BlendOptions blend;
  const Status blend_flags = apply_blend_flags(args.blend, &blend);
  if (!blend_flags) return report_error(cmd, blend_flags.message());
  RenderOptions render;
  if (const Status volume = apply_volume_flags(args.volume, &render); !volume) return report_error(cmd, volume.message());
  if (!args.volume.mesh.empty() && !pipeline->volume)
    return report_error(cmd, "--mesh needs --texture-space volume (an atlas bake's texels are its proxy's uvs)");

  auto in = load_bake_inputs(args.proxy, args.cameras, args.bake, args.images);
  if (!in) return report_error(cmd, in.message());
  if (in->cameras.size() < 2)
    return report_error(cmd, args.cameras + ": leave-one-out needs at least 2 cameras, the file has " +
                                 std::to_string(in->cameras.size()));

  EvalOptions options;
  options.pipeline = std::move(*pipeline);
  options.pipeline.masks = std::move(in->masks);
  use_level_set_voxels(in->proxy_path, in->proxy_options, in->proxy_report, &options.pipeline);
  options.every = args.every;
  options.blend = blend;
  options.image_dir = args.out;
  options.volume_reach = render.volume_reach;
  if (!args.volume.mesh.empty()) {
    auto mesh = read_play_mesh(args.volume.mesh);
    if (!mesh) return report_error(cmd, mesh.message());
    options.play_mesh = std::move(*mesh);
  }
  auto result = evaluate_leave_one_out(in->proxy, in->cameras, in->photos, options, terminal_progress());
  if (!result) return report_error(cmd, result.message());
  if (!args.json.empty()) {
    Status s = write_file_atomically(args.json, report_json(args, *in, options, *result).dump(2) + "\n");
    if (!s) return report_error(cmd, s.message());
  }
  print_table(args, *in, *result);
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand(
      "eval", "leave-one-out evaluation: bake without each photo, render its camera, compare with the photo");
  cmd->add_option("--proxy", args->proxy,
                  "proxy: a mesh (.obj .ply .off .stl .om), a subdivision cage (.obj with --subdiv) or a volume (.vdb)")
      ->required();
  cmd->add_option("--cameras", args->cameras,
                  "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler "
                  "bundle.out, Middlebury *_par.txt")
      ->required();
  cmd->add_option("--images", args->images, "folder of the photos (default: the camera file's image paths)");
  cmd->add_option("--every", args->every, "hold out cameras 0, K, 2K, ...")->capture_default_str();
  cmd->add_option("--out", args->out, "folder for the side-by-side images (<camera>_<mode>.png)")->required();
  cmd->add_option("--json", args->json, "also write the figures as JSON");
  add_bake_options(cmd, &args->bake);
  add_blend_flags(cmd, &args->blend);
  add_volume_flags(cmd, &args->volume, "obj, ply, off, stl, om");
  cmd->callback([&ctx, args] { ctx.exit_code = run_eval(*args); });
}

}  // namespace machtex::cli
