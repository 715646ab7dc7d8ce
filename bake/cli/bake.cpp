// machtex bake --proxy MESH --cameras CAMERAS.json --out ASSET.mtex [--texel-size S] ...

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "bake/cameras/import.h"
#include "bake/cli/bake_command.h"
#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "bake/cli/proxy_flags.h"
#include "bake/part_file.h"
#include "bake/pipeline.h"
#include "bake/sharded.h"
#include "geometry/proxy_io.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {


nlohmann::json report_json(const PipelineReport& r, const ProxyReport& p, const AssetData& a, size_t bytes,
                           size_t alpha_masks, bool mask_folder) {
  nlohmann::json j;
  j["masks"] = {{"from_alpha", alpha_masks}, {"from_folder", mask_folder}};
  j["proxy"] = {{"kind", p.kind}, {"triangles", p.triangles}, {"summary", p.summary}, {"seconds", p.seconds}};
  j["texel_size"] = r.texel_size;
  j["texel_size_derived"] = r.texel_size_derived;
  j["atlas"] = {{"width", r.atlas_width}, {"height", r.atlas_height}, {"pages", a.pages},
                {"gutter_texels", a.gutter.size()}, {"valid_texels", r.valid_texels},
                {"generated_uvs", r.generated_uvs}, {"unseen_texels", r.stats.unseen_texels}};
  j["cameras"] = a.cameras.size();
  j["visible_samples"] = r.stats.visible_samples;
  j["rays"] = r.stats.rays;
  j["split_seconds"] = r.stats.split_seconds;
  j["sampling_seconds"] = r.stats.sampling_seconds;
  j["rays_per_second"] = r.stats.sampling_seconds > 0 ? r.stats.rays / r.stats.sampling_seconds : 0.0;
  j["seconds"] = r.total_seconds;
  j["asset_bytes"] = bytes;
  j["estimated_asset_bytes"] = r.estimated_asset_bytes;  // the free-space check's upper bound
  j["encoding"] = to_string(a.encoding);
  j["exposure_gains"] = nlohmann::json::array();
  for (size_t i = 0; i < r.exposure_gains.size(); ++i)
    j["exposure_gains"].push_back({{"camera", a.cameras[i].name},
                                   {"gain", {r.exposure_gains[i].x, r.exposure_gains[i].y, r.exposure_gains[i].z}}});
  j["charts"] = r.charts;
  j["seam_edges"] = r.seam_edges;
  j["seam_crossings"] = r.seam_crossings;
  if (r.relief) {
    const ReliefEstimate& e = r.relief_estimate;
    j["relief"] = {{"range", e.range},
                   {"confident_texels", e.confident_texels},
                   {"filled_texels", e.filled_texels},
                   {"folded_texels", e.folded_texels},
                   {"regions", e.regions},
                   {"kept_regions", e.kept_regions},
                   {"kept_texels", e.kept_texels},
                   {"kept_texel_share", r.valid_texels ? double(e.kept_texels) / double(r.valid_texels) : 0.0},
                   {"heldout_rms", {{"proxy", e.heldout_rms_proxy}, {"relief", e.heldout_rms_relief},
                                    {"kept", e.heldout_rms_kept}, {"samples", e.checked_samples}}},
                   {"heights_stored", !a.heights.empty()},
                   {"seconds", e.seconds}};
  } else {
    j["relief"] = nullptr;
  }
  return j;
}

int run_bake(const BakeArgs& args) {
  const std::string cmd = "bake";
  PhotoFileOptions files;
  auto pipeline_options = bake_pipeline_options(args, &files);
  if (!pipeline_options) return report_error(cmd, pipeline_options.message());
  PipelineOptions options = std::move(*pipeline_options);
  options.disk.folder = parent_path(args.out);

  auto proxy_options = to_proxy_options(args.common.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  auto cameras = read_cameras(args.cameras, args.common.camera_format);
  if (!cameras) return report_error(cmd, cameras.message());
  if (Status s = use_image_folder(args.images, &*cameras); !s) return report_error(cmd, "--images: " + s.message());
  ProxyReport proxy_report;
  auto proxy = load_proxy(args.proxy, *proxy_options, &proxy_report);
  if (!proxy) return report_error(cmd, proxy.message());
  use_level_set_voxels(args.proxy, *proxy_options, proxy_report, &options);

  // The photos are read one at a time as the bake needs them (bake_proxy_from_files).
  PipelineReport rep;
  auto asset = bake_proxy_from_files(*proxy, *cameras, files, options, terminal_progress(), &rep);
  if (!asset) return report_error(cmd, asset.message());
  const size_t alpha_masks = rep.alpha_masks;
  size_t file_bytes = 0;
  Status s = write_asset(args.out, *asset, &file_bytes);
  if (!s) return report_error(cmd, s.message());

  const double rays_per_s = rep.stats.sampling_seconds > 0 ? rep.stats.rays / rep.stats.sampling_seconds : 0;
  const bool volume = !asset->voxel_bricks.empty();
  const char* texels_from = volume ? (options.surface_voxels ? ", the level set's surface voxels" : ", the proxy's surface voxels")
                                   : (rep.generated_uvs ? ", generated UVs" : ", the mesh's UVs");
  if (volume)
    std::printf("baked %s: volume of %zu voxels (%zu unseen) in %zu bricks of 8^3, %zu cameras, %zu samples, %.1f MB\n",
                args.out.c_str(), rep.valid_texels, rep.stats.unseen_texels, asset->voxel_bricks.size(),
                asset->cameras.size(), rep.stats.visible_samples, file_bytes / 1e6);
  else
    std::printf("baked %s: atlas %dx%d (%u page%s), %zu valid texels (%zu unseen), %zu cameras, %zu samples, %.1f MB\n",
                args.out.c_str(), rep.atlas_width, rep.atlas_height, asset->pages, asset->pages == 1 ? "" : "s",
                rep.valid_texels, rep.stats.unseen_texels, asset->cameras.size(), rep.stats.visible_samples,
                file_bytes / 1e6);
  std::printf("  proxy: %s, %zu triangles (%s)\n", proxy_report.kind.c_str(), proxy_report.triangles,
              proxy_report.summary.c_str());
  std::printf("  texel size %.4g m (%s)%s; split %.2f s, sampling %.2f s (%.1f M rays/s), total %.2f s\n",
              rep.texel_size, rep.texel_size_derived ? "derived from the photos" : "given",
              texels_from, rep.stats.split_seconds, rep.stats.sampling_seconds, rays_per_s / 1e6, rep.total_seconds);
  if (options.equalize_exposure) {
    glm::vec3 lo(1e30f), hi(0.f);
    for (const glm::vec3& g : rep.exposure_gains) lo = glm::min(lo, g), hi = glm::max(hi, g);
    std::printf("  exposure gains (R, G, B) from %zu shared texels: min (%.3f, %.3f, %.3f), max (%.3f, %.3f, %.3f)\n",
                rep.exposure_texels, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
  }
  if (alpha_masks > 0 || !args.common.masks.empty())
    std::printf("  masks: %zu from the photos' alpha channels%s\n", alpha_masks,
                args.common.masks.empty() ? "" : (", and the folder " + args.common.masks).c_str());
  if (rep.seam_edges > 0)
    std::printf("  %u charts, seam map: %zu seam edges, %zu crossing texels within %.3g texels\n", rep.charts,
                rep.seam_edges, rep.seam_crossings, double(options.seams.radius));
  if (rep.relief) {
    const ReliefEstimate& e = rep.relief_estimate;
    const double n = double(std::max<size_t>(rep.valid_texels, 1));
    std::printf("  relief: heights within +-%.3g m, %.1f%% of texels decided by their photos, %.1f%% by their "
                "neighbours, %.2f s\n",
                double(e.range), 100.0 * e.confident_texels / n, 100.0 * e.filled_texels / n, e.seconds);
    if (e.regions > 0)
      std::printf("  relief self-check: %zu of %zu regions (%.1f%% of texels) keep their heights; held-out RMS luma "
                  "error %.4f on the proxy, %.4f with relief everywhere, %.4f as kept\n",
                  e.kept_regions, e.regions, 100.0 * e.kept_texels / n, e.heldout_rms_proxy, e.heldout_rms_relief,
                  e.heldout_rms_kept);
    else
      std::printf("  relief self-check: fewer than 4 cameras, the heights cannot be checked on held-out photos; "
                  "the proxy is kept\n");
    if (e.folded_texels > 0)
      std::fprintf(stderr, "machtex bake: warning: the displaced surface folds over itself at %.2f%% of texels "
                   "(a proxy too coarse for --relief-range %.3g m); their heights were reduced\n",
                   100.0 * e.folded_texels / n, double(e.range));
  }
  if (!args.json.empty()) {
    Status js = write_file_atomically(args.json, report_json(rep, proxy_report, *asset, file_bytes, alpha_masks, !args.common.masks.empty()).dump(2) + "\n");
    if (!js) return report_error(cmd, js.message());
  }
  return 0;
}

nlohmann::json step_json(const StepReport& r, const char* step) {
  return {{"step", step},
          {"output", r.output},
          {"skipped", r.skipped},
          {"shard", to_string(r.shard)},
          {"cameras", {r.cameras.begin, r.cameras.end}},
          {"seconds", r.seconds},
          {"photo_seconds", r.photo_seconds},
          {"sampling_seconds", r.sampling_seconds},
          {"rays", r.rays},
          {"samples", r.samples},
          {"observations", r.observations},
          {"bytes_read", r.bytes_read},
          {"bytes_written", r.bytes_written}};
}

// A step of a sharded bake (bake/sharded.h): the atlas part, or one shard's exposure statistics
// or samples. Each is skipped when its part is current.
int run_step(const BakeArgs& args, const CLI::App& command) {
  const std::string cmd = "bake";
  if (args.atlas_only && (!args.shard.empty() || !args.atlas.empty() || args.exposure_stats || !args.exposure_gains.empty()))
    return report_error(cmd, "--atlas-only writes the atlas part alone: no --shard, --atlas, --exposure-stats or --exposure-gains");
  PhotoFileOptions files;
  auto pipeline_options = bake_pipeline_options(args, &files);
  if (!pipeline_options) return report_error(cmd, pipeline_options.message());
  ShardId shard;
  if (!args.atlas_only) {
    auto parsed = parse_shard(args.shard);
    if (!parsed) return report_error(cmd, "--shard: " + parsed.message());
    shard = *parsed;
    if (args.exposure_stats && !pipeline_options->equalize_exposure)
      return report_error(cmd, "--exposure-stats is the first pass of exposure equalisation, not of --exposure off");
    if (args.exposure_stats && !args.exposure_gains.empty())
      return report_error(cmd, "--exposure-stats is the first pass and --exposure-gains the second: give one");
    if (!args.exposure_gains.empty() && !pipeline_options->equalize_exposure)
      return report_error(cmd, "--exposure-gains is for --exposure auto, not --exposure off");
    if (!args.exposure_stats && args.exposure_gains.empty() && pipeline_options->equalize_exposure)
      return report_error(cmd, "--shard with --exposure auto takes two passes: --exposure-stats, then --exposure-gains "
                               "with `machtex merge` of those parts (or --exposure off)");
  }
  auto cameras = read_cameras(args.cameras, args.common.camera_format);
  if (!cameras) return report_error(cmd, cameras.message());
  if (Status s = use_image_folder(args.images, &*cameras); !s) return report_error(cmd, "--images: " + s.message());
  auto identity = bake_identity(command, args, *cameras);
  if (!identity) return report_error(cmd, identity.message());
  ShardedBake bake{std::move(*identity), std::move(*cameras), std::move(*pipeline_options), files};
  bake.options.disk.folder = parent_path(args.out);

  // The plan as the unsharded bake makes it: with relief, its heights from every photo.
  auto plan_with_relief = [&](const Mesh& proxy) -> Result<BakePlan> {
    auto plan = make_bake_plan(proxy, bake.cameras, bake.options, !files.mask_folder.empty());
    if (!plan || !bake.options.relief.enabled) return plan;
    auto lumas = read_photo_lumas(bake.cameras, files, bake.options.bake);
    if (!lumas) return lumas.status();
    MACHTEX_RETURN_IF_ERROR(estimate_plan_relief(bake.cameras, bake.options.relief, *lumas, terminal_progress(), &*plan));
    return plan;
  };
  // The proxy, and with it a level-set proxy's own voxels for a volume bake.
  auto load_step_proxy = [&]() -> Result<Mesh> {
    auto proxy_options = to_proxy_options(args.common.proxy_args);
    if (!proxy_options) return proxy_options.status();
    ProxyReport proxy_report;
    auto proxy = load_proxy(args.proxy, *proxy_options, &proxy_report);
    if (proxy) use_level_set_voxels(args.proxy, *proxy_options, proxy_report, &bake.options);
    return proxy;
  };
  // The plan: from the atlas part, or built here.
  auto make_plan = [&](StepReport* rep) -> Result<BakePlan> {
    if (!args.atlas.empty()) return read_atlas_part(args.atlas, bake, rep);
    auto proxy = load_step_proxy();
    if (!proxy) return proxy.status();
    return plan_with_relief(*proxy);
  };

  StepReport rep;
  const char* step = args.atlas_only ? "atlas" : args.exposure_stats ? "exposure" : "samples";
  if (args.atlas_only) {
    if (atlas_part_is_current(args.out, bake)) {
      rep.skipped = true;
      rep.output = args.out;
    } else {
      auto proxy = load_step_proxy();
      if (!proxy) return report_error(cmd, proxy.message());
      auto plan = plan_with_relief(*proxy);
      if (!plan) return report_error(cmd, plan.message());
      Status s = write_atlas_part(args.out, bake, *proxy, *plan, &rep);
      if (!s) return report_error(cmd, s.message());
      std::printf("atlas part %s: atlas %dx%d, %zu valid texels, texel size %.4g m (%s), %u chart%s; %.1f MB in %.2f s\n",
                  args.out.c_str(), plan->report.atlas_width, plan->report.atlas_height, plan->report.valid_texels,
                  plan->report.texel_size, plan->report.texel_size_derived ? "derived from the photos" : "given",
                  plan->report.charts, plan->report.charts == 1 ? "" : "s", double(rep.bytes_written) / 1e6, rep.seconds);
    }
  } else {
    const std::string kind = args.exposure_stats ? "exposure" : "samples";
    if (shard_part_is_current(args.out, kind, bake, shard, args.atlas, args.exposure_gains)) {
      rep.skipped = true;
      rep.output = args.out;
      rep.shard = shard;
    } else {
      Status files_ok = check_shard_files(bake, shard);
      if (!files_ok) return report_error(cmd, "shard " + to_string(shard) + ": " + files_ok.message());
      auto plan = make_plan(&rep);
      if (!plan) return report_error(cmd, plan.message());
      const uint64_t plan_bytes = rep.bytes_read;
      Status s = args.exposure_stats
                     ? bake_exposure_part(args.out, bake, shard, *plan, args.atlas, &rep)
                     : bake_samples_part(args.out, bake, shard, *plan, args.atlas, args.exposure_gains, &rep);
      if (!s) return report_error(cmd, "shard " + to_string(shard) + ": " + s.message());
      rep.bytes_read += plan_bytes;
      const size_t photos = rep.cameras.end - rep.cameras.begin;
      std::printf("shard %s (cameras %zu-%zu of %zu): %s of %zu photo%s in %s (%.1f MB) in %.2f s (photos %.2f s%s)\n",
                  to_string(shard).c_str(), rep.cameras.begin, rep.cameras.end - 1, bake.cameras.size(),
                  args.exposure_stats ? "exposure statistics" : "samples", photos, photos == 1 ? "" : "s",
                  args.out.c_str(), double(rep.bytes_written) / 1e6, rep.seconds, rep.photo_seconds,
                  args.exposure_stats ? "" : (", sampling " + std::to_string(rep.sampling_seconds).substr(0, 5) + " s").c_str());
    }
  }
  if (rep.skipped)
    std::printf("%s%s is up to date (made from these inputs), skipped\n",
                args.atlas_only ? "" : ("shard " + to_string(shard) + ": ").c_str(), args.out.c_str());
  if (!args.json.empty()) {
    Status js = write_file_atomically(args.json, step_json(rep, step).dump(2) + "\n");
    if (!js) return report_error(cmd, js.message());
  }
  return 0;
}

}  // namespace

void add_bake_flags(CLI::App* cmd, BakeArgs* args) {
  cmd->add_option("--proxy", args->proxy,
                  "proxy: a mesh (.obj .ply .off .stl .om), a subdivision cage (.obj with --subdiv) or a volume (.vdb)")
      ->required();
  cmd->add_option("--cameras", args->cameras, "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler bundle.out, Middlebury *_par.txt")->required();
  cmd->add_option("--images", args->images, "folder of the photos (default: the camera file's image paths)");
  cmd->add_option("--out", args->out, "output asset (.mtex); with --shard or --atlas-only, the part file")->required();
  add_bake_options(cmd, &args->common);
  cmd->add_option("--cache-mb", args->cache_mb,
                  "MiB of decoded photo strips OpenImageIO's image cache may keep (photos are read one at a time)")
      ->capture_default_str();
  cmd->add_option("--keep-split-mb", args->keep_split_mb,
                  "MiB of split photos kept between the exposure pass and the sampling pass (each saves reading and "
                  "splitting it twice)")->capture_default_str();
  cmd->add_option("--keep-free", args->keep_free,
                  "GB of disk that must stay free beside the asset; checked before any photo is read")
      ->capture_default_str();
  cmd->add_option("--json", args->json, "also write the bake summary as JSON");
  cmd->add_option("--shard", args->shard,
                  "I/N: bake shard I of N (its photos only) into a part file at --out, for `machtex merge`");
  cmd->add_flag("--atlas-only", args->atlas_only,
                "write the atlas part of a sharded bake (proxy, atlas, seam map) at --out and stop");
  cmd->add_option("--atlas", args->atlas, "with --shard: the atlas part to use instead of building the atlas");
  cmd->add_flag("--exposure-stats", args->exposure_stats,
                "with --shard: the first pass, the shard's exposure statistics (for `machtex merge` into gains)");
  cmd->add_option("--exposure-gains", args->exposure_gains,
                  "with --shard: the gains part (`machtex merge` of every shard's --exposure-stats part)");
}

bool flag_changes_asset(const std::string& name) {
  static const char* const kNot[] = {"--help", "--out", "--json", "--cache-mb", "--keep-split-mb", "--keep-free",
                                     "--shard", "--atlas-only", "--atlas", "--exposure-stats", "--exposure-gains"};
  for (const char* n : kNot)
    if (name == n) return false;
  return true;
}

Result<PipelineOptions> bake_pipeline_options(const BakeArgs& args, PhotoFileOptions* files) {
  auto pipeline_options = to_pipeline_options(args.common);
  if (!pipeline_options) return pipeline_options.status();
  PipelineOptions options = std::move(*pipeline_options);
  char* end = nullptr;
  const long long mb = std::strtoll(args.cache_mb.c_str(), &end, 10);
  if (args.cache_mb.empty() || *end != 0 || mb < 16 || mb > (1 << 20))
    return Status::error("--cache-mb must be a whole number of MiB from 16 to 1048576, not '" + args.cache_mb + "'");
  files->cache_mb = size_t(mb);
  const long long keep = std::strtoll(args.keep_split_mb.c_str(), &end, 10);
  if (args.keep_split_mb.empty() || *end != 0 || keep < 0 || keep > (1 << 24))
    return Status::error("--keep-split-mb must be a whole number of MiB from 0 to 16777216, not '" + args.keep_split_mb +
                         "'");
  files->keep_split_mb = size_t(keep);
  const double gb = std::strtod(args.keep_free.c_str(), &end);
  if (args.keep_free.empty() || *end != 0 || !(gb >= 0) || !std::isfinite(gb))
    return Status::error("--keep-free must be a number of GB >= 0, not '" + args.keep_free + "'");
  options.disk.keep_free_bytes = uint64_t(gb * 1e9);
  files->alpha_masks = args.common.alpha == "auto";
  files->mask_folder = args.common.masks;
  return options;
}

Result<BakeIdentity> bake_identity(const CLI::App& cmd, const BakeArgs& args, const std::vector<Camera>& cameras) {
  BakeIdentity id;
  std::error_code ec;
  const std::string proxy = std::filesystem::absolute(args.proxy, ec).lexically_normal().string();
  auto stamp = stamp_file(proxy);
  if (!stamp) return Status::error(stamp.message() + " (--proxy)");
  id.fields.emplace_back("proxy", proxy + " (" + std::to_string(stamp->bytes) + " bytes, modified " +
                                      std::to_string(stamp->mtime_ns) + " ns)");
  // Every camera exactly (hexadecimal floats), its image path as the bake resolves it.
  std::string text;
  char buf[64];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, "%a ", v);
    text += buf;
  };
  for (const Camera& c : cameras) {
    text += c.name + "\x1f" + std::filesystem::absolute(c.image, ec).lexically_normal().string() + "\x1f" +
            std::to_string(c.width) + " " + std::to_string(c.height) + " ";
    for (double v : {c.fx, c.fy, c.cx, c.cy, c.skew}) put(v);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) put(c.R[i][j]);
    for (int i = 0; i < 3; ++i) put(c.t[i]);
    const Distortion& d = c.distortion;
    for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6}) put(v);
    text += "\x1e";
  }
  id.fields.emplace_back("cameras", std::filesystem::absolute(args.cameras, ec).lexically_normal().string() + " (" +
                                        std::to_string(cameras.size()) + " cameras, digest " + fnv1a_hex(text) + ")");
  for (const CLI::Option* opt : cmd.get_options()) {
    const std::string name = opt->get_name();
    if (name.rfind("--", 0) != 0 || !flag_changes_asset(name) || name == "--proxy" || name == "--cameras") continue;
    std::string value;
    if (name == "--masks") {
      value = args.common.masks.empty() ? "" : std::filesystem::absolute(args.common.masks, ec).lexically_normal().string();
    } else if (opt->count() > 0) {
      for (const std::string& r : opt->results()) value += (value.empty() ? "" : " ") + r;
    } else {
      value = opt->get_default_str();
    }
    id.fields.emplace_back("option " + name, value);
  }
  return id;
}

void add_bake_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<BakeArgs>();
  auto* cmd = app.add_subcommand("bake", "bake photographs into a .mtex asset over a proxy mesh");
  add_bake_flags(cmd, args.get());
  cmd->callback([&ctx, args, cmd] {
    const bool step = !args->shard.empty() || args->atlas_only;
    if (!step && (!args->atlas.empty() || args->exposure_stats || !args->exposure_gains.empty())) {
      ctx.exit_code = report_error("bake", "--atlas, --exposure-stats and --exposure-gains are for the steps of a "
                                           "sharded bake: give --shard I/N");
      return;
    }
    ctx.exit_code = step ? run_step(*args, *cmd) : run_bake(*args);
  });
}

}  // namespace machtex::cli
