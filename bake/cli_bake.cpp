// machtex bake --proxy MESH --cameras CAMERAS.json --out ASSET.mtex [--texel-size S] ...

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "bake/cli.h"
#include "bake/cli_proxy.h"
#include "bake/photos.h"
#include "bake/pipeline.h"
#include "bake/proxy_io.h"
#include "runtime/file_util.h"
#include "bake/camera_import.h"

namespace machtex::cli {

namespace {

struct BakeArgs {
  std::string proxy, cameras, out, json;
  std::string camera_format = "auto";
  std::string masks;
  std::string alpha = "auto";
  std::string exposure = "auto";
  float texel_size = 0;
  std::string uv = "auto";
  std::string encoding = "srgb8";
  PipelineOptions options;
  ProxyArgs proxy_args;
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
  j["encoding"] = to_string(a.encoding);
  j["exposure_gains"] = nlohmann::json::array();
  for (size_t i = 0; i < r.exposure_gains.size(); ++i)
    j["exposure_gains"].push_back({{"camera", a.cameras[i].name},
                                   {"gain", {r.exposure_gains[i].x, r.exposure_gains[i].y, r.exposure_gains[i].z}}});
  j["charts"] = r.charts;
  j["seam_edges"] = r.seam_edges;
  j["seam_ghosts"] = r.seam_ghosts;
  return j;
}

int run_bake(const BakeArgs& args) {
  const std::string cmd = "bake";
  PipelineOptions options = args.options;
  options.texel_size = args.texel_size;
  if (!parse_uv_policy(args.uv, &options.atlas.uv))
    return report_error(cmd, "--uv must be auto, keep or generate, not '" + args.uv + "'");
  if (options.atlas.padding < 0) return report_error(cmd, "--padding must not be negative");
  if (options.atlas.max_size <= 0) return report_error(cmd, "--max-size must be a positive number of texels");
  if (args.exposure == "auto") options.equalize_exposure = true;
  else if (args.exposure == "off") options.equalize_exposure = false;
  else return report_error(cmd, "--exposure must be auto or off, not '" + args.exposure + "'");
  if (args.encoding == "srgb8") options.bake.encoding = SampleEncoding::srgb8;
  else if (args.encoding == "half") options.bake.encoding = SampleEncoding::half;
  else return report_error(cmd, "--encoding must be srgb8 or half, not '" + args.encoding + "'");
  if (args.alpha != "auto" && args.alpha != "ignore")
    return report_error(cmd, "--alpha must be auto or ignore, not '" + args.alpha + "'");

  auto proxy_options = to_proxy_options(args.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  auto cameras = read_cameras(args.cameras, args.camera_format);
  if (!cameras) return report_error(cmd, cameras.message());
  ProxyReport proxy_report;
  auto proxy = load_proxy(args.proxy, *proxy_options, &proxy_report);
  if (!proxy) return report_error(cmd, proxy.message());
  std::vector<std::vector<uint8_t>> alpha;
  auto photos = load_photos(*cameras, args.alpha == "auto" ? &alpha : nullptr);
  if (!photos) return report_error(cmd, photos.message());
  const size_t alpha_masks = size_t(std::count_if(alpha.begin(), alpha.end(), [](const auto& m) { return !m.empty(); }));
  if (alpha_masks > 0) options.masks = std::move(alpha);
  if (!args.masks.empty()) {
    auto masks = load_masks(*cameras, args.masks);
    if (!masks) return report_error(cmd, masks.message());
    options.masks = intersect_masks(std::move(options.masks), *masks);
  }

  PipelineReport rep;
  auto asset = bake_pipeline(*proxy, *cameras, *photos, options, terminal_progress(), &rep);
  if (!asset) return report_error(cmd, asset.message());
  auto bytes = serialize_asset(*asset);
  if (!bytes) return report_error(cmd, args.out + ": " + bytes.message());
  Status s = write_file_atomically(args.out, bytes->data(), bytes->size());
  if (!s) return report_error(cmd, s.message());

  const double rays_per_s = rep.stats.sampling_seconds > 0 ? rep.stats.rays / rep.stats.sampling_seconds : 0;
  std::printf("baked %s: atlas %dx%d (%u page%s), %zu valid texels (%zu unseen), %zu cameras, %zu samples, %.1f MB\n",
              args.out.c_str(), rep.atlas_width, rep.atlas_height, asset->pages, asset->pages == 1 ? "" : "s",
              rep.valid_texels, rep.stats.unseen_texels,
              asset->cameras.size(), rep.stats.visible_samples, bytes->size() / 1e6);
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
  if (alpha_masks > 0 || !args.masks.empty())
    std::printf("  masks: %zu from the photos' alpha channels%s\n", alpha_masks,
                args.masks.empty() ? "" : (", and the folder " + args.masks).c_str());
  if (rep.seam_edges > 0)
    std::printf("  %u charts, seam map: %zu seam edges, %zu ghost texels within %.3g texels\n", rep.charts,
                rep.seam_edges, rep.seam_ghosts, double(options.seams.radius));
  if (!args.json.empty()) {
    Status js = write_file_atomically(args.json, report_json(rep, proxy_report, *asset, bytes->size(), alpha_masks, !args.masks.empty()).dump(2) + "\n");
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
  add_proxy_options(cmd, &args->proxy_args);
  cmd->add_option("--cameras", args->cameras, "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler bundle.out, Middlebury *_par.txt")->required();
  cmd->add_option("--camera-format", args->camera_format, "auto | json | colmap | nerf | bundler | middlebury")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output asset (.mtex)")->required();
  cmd->add_option("--texel-size", args->texel_size, "metres per texel (default: derived from the photos)");
  cmd->add_option("--uv", args->uv, "auto | keep | generate: the mesh's UVs or a generated atlas")->capture_default_str();
  cmd->add_option("--padding", args->options.atlas.padding, "generated atlas: texels of gutter between charts, at least")
      ->capture_default_str();
  cmd->add_option("--max-size", args->options.atlas.max_size,
                  "generated atlas: texels per page side; more charts go to more pages")->capture_default_str();
  cmd->add_option("--encoding", args->encoding, "sample encoding: srgb8 (10 B/sample) or half (16 B/sample)")->capture_default_str();
  SplitOptions& so = args->options.bake.split;
  cmd->add_option("--sigma-e", so.sigma_e, "Marr-Hildreth scale, pixels")->capture_default_str();
  cmd->add_option("--edge-threshold", so.edge_threshold, "zero-crossing slope threshold")->capture_default_str();
  cmd->add_option("--sigma-g", so.sigma_g, "blur of t_n near edges, pixels")->capture_default_str();
  cmd->add_option("--region", so.region_radius, "edge region radius, pixels (0 = 2.5 sigma-g)")->capture_default_str();
  cmd->add_option("--feather", so.feather, "region feather, pixels (0 = sigma-g)")->capture_default_str();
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
  cmd->add_option("--json", args->json, "also write the bake summary as JSON");
  cmd->callback([&ctx, args] { ctx.exit_code = run_bake(*args); });
}

}  // namespace machtex::cli
