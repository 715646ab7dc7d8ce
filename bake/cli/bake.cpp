// machtex bake --proxy MESH --cameras CAMERAS.json --out ASSET.mtex [--texel-size S] ...

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "bake/cameras/import.h"
#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "bake/cli/proxy_flags.h"
#include "bake/pipeline.h"
#include "geometry/proxy_io.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {

struct BakeArgs {
  std::string proxy, cameras, out, json;
  BakeOptionArgs common;  // the flags every baking command shares (bake_flags.h)
  std::string cache_mb = "256";
  std::string keep_split_mb = "512";
  std::string keep_free = "0";
};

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
    j["relief"] = {{"range", e.range}, {"confident_texels", e.confident_texels}, {"filled_texels", e.filled_texels},
                   {"folded_texels", e.folded_texels}, {"seconds", e.seconds}};
  } else {
    j["relief"] = nullptr;
  }
  return j;
}

int run_bake(const BakeArgs& args) {
  const std::string cmd = "bake";
  auto pipeline_options = to_pipeline_options(args.common);
  if (!pipeline_options) return report_error(cmd, pipeline_options.message());
  PipelineOptions options = std::move(*pipeline_options);

  PhotoFileOptions files;
  {
    char* end = nullptr;
    const long long mb = std::strtoll(args.cache_mb.c_str(), &end, 10);
    if (args.cache_mb.empty() || *end != 0 || mb < 16 || mb > (1 << 20))
      return report_error(cmd, "--cache-mb must be a whole number of MiB from 16 to 1048576, not '" + args.cache_mb + "'");
    files.cache_mb = size_t(mb);
    const long long keep = std::strtoll(args.keep_split_mb.c_str(), &end, 10);
    if (args.keep_split_mb.empty() || *end != 0 || keep < 0 || keep > (1 << 24))
      return report_error(cmd, "--keep-split-mb must be a whole number of MiB from 0 to 16777216, not '" +
                                   args.keep_split_mb + "'");
    files.keep_split_mb = size_t(keep);
    const double gb = std::strtod(args.keep_free.c_str(), &end);
    if (args.keep_free.empty() || *end != 0 || !(gb >= 0) || !std::isfinite(gb))
      return report_error(cmd, "--keep-free must be a number of GB >= 0, not '" + args.keep_free + "'");
    options.disk.keep_free_bytes = uint64_t(gb * 1e9);
  }
  files.alpha_masks = args.common.alpha == "auto";
  files.mask_folder = args.common.masks;
  options.disk.folder = parent_path(args.out);

  auto proxy_options = to_proxy_options(args.common.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  auto cameras = read_cameras(args.cameras, args.common.camera_format);
  if (!cameras) return report_error(cmd, cameras.message());
  ProxyReport proxy_report;
  auto proxy = load_proxy(args.proxy, *proxy_options, &proxy_report);
  if (!proxy) return report_error(cmd, proxy.message());

  // The photos are read one at a time as the bake needs them (bake_proxy_from_files).
  PipelineReport rep;
  auto asset = bake_proxy_from_files(*proxy, *cameras, files, options, terminal_progress(), &rep);
  if (!asset) return report_error(cmd, asset.message());
  const size_t alpha_masks = rep.alpha_masks;
  size_t file_bytes = 0;
  Status s = write_asset(args.out, *asset, &file_bytes);
  if (!s) return report_error(cmd, s.message());

  const double rays_per_s = rep.stats.sampling_seconds > 0 ? rep.stats.rays / rep.stats.sampling_seconds : 0;
  std::printf("baked %s: atlas %dx%d (%u page%s), %zu valid texels (%zu unseen), %zu cameras, %zu samples, %.1f MB\n",
              args.out.c_str(), rep.atlas_width, rep.atlas_height, asset->pages, asset->pages == 1 ? "" : "s",
              rep.valid_texels, rep.stats.unseen_texels,
              asset->cameras.size(), rep.stats.visible_samples, file_bytes / 1e6);
  std::printf("  proxy: %s, %zu triangles (%s)\n", proxy_report.kind.c_str(), proxy_report.triangles,
              proxy_report.summary.c_str());
  std::printf("  texel size %.4g m (%s)%s; split %.2f s, sampling %.2f s (%.1f M rays/s), total %.2f s\n",
              rep.texel_size, rep.texel_size_derived ? "derived from the photos" : "given",
              rep.generated_uvs ? ", generated UVs" : ", the mesh's UVs", rep.stats.split_seconds,
              rep.stats.sampling_seconds, rays_per_s / 1e6, rep.total_seconds);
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

}  // namespace

void add_bake_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<BakeArgs>();
  auto* cmd = app.add_subcommand("bake", "bake photographs into a .mtex asset over a proxy mesh");
  cmd->add_option("--proxy", args->proxy,
                  "proxy: a mesh (.obj .ply .off .stl .om), a subdivision cage (.obj with --subdiv) or a volume (.vdb)")
      ->required();
  cmd->add_option("--cameras", args->cameras, "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler bundle.out, Middlebury *_par.txt")->required();
  cmd->add_option("--out", args->out, "output asset (.mtex)")->required();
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
  cmd->callback([&ctx, args] { ctx.exit_code = run_bake(*args); });
}

}  // namespace machtex::cli
