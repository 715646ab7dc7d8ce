// machtex info ASSET [--json FILE]
// What an asset holds: atlas, cameras, samples, charts and seams, gutter, and its holes (texels no
// camera sees, and how many of them a runtime can fill from their neighbourhood).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "bake/cli/commands.h"
#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/hole_fill.h"
#include "runtime/timing.h"
#include "runtime/voxel_index.h"

namespace machtex::cli {

namespace {

struct InfoArgs {
  std::string asset, json;
};

// The relief self-check's figures from the bake options (bake/pipeline.cpp add_relief_figures),
// or null when the asset was baked without relief.
nlohmann::json relief_json(const AssetView& a) {
  std::map<std::string, std::string> o(a.bake_options.begin(), a.bake_options.end());
  if (o.count("relief") == 0 || o["relief"] != "auto") return nullptr;
  auto num = [&](const char* key) { return o.count(key) ? std::atof(o[key].c_str()) : 0.0; };
  const double regions = num("relief.regions"), texels = double(a.texels.size);
  return {{"heights_stored", a.has_relief()},
          {"range", num("relief_range")},
          {"regions", regions},
          {"kept_regions", num("relief.kept_regions")},
          {"kept_region_share", regions > 0 ? num("relief.kept_regions") / regions : 0.0},
          {"kept_texels", num("relief.kept_texels")},
          {"kept_texel_share", texels > 0 ? num("relief.kept_texels") / texels : 0.0},
          {"heldout_rms", {{"proxy", num("relief.heldout_rms_proxy")}, {"relief", num("relief.heldout_rms_relief")},
                           {"kept", num("relief.heldout_rms_kept")}}}};
}

int run_info(const InfoArgs& args) {
  const std::string cmd = "info";
  auto asset = Asset::read(args.asset);
  if (!asset) return report_error(cmd, asset.message());
  const AssetView& a = asset->view();
  uint32_t charts = 0;
  for (uint32_t c : a.texel_charts) charts = std::max(charts, c + 1);
  const size_t holes = unseen_texel_count(a);
  // Which holes a runtime can fill needs the fill plan's connectivity (a fraction of a second).
  const auto t0 = std::chrono::steady_clock::now();
  const HoleFill fill(a);
  const double plan_seconds = seconds_since(t0);
  const size_t fillable = fill.fillable_count();
  const double hole_percent = a.texels.size ? 100.0 * double(holes) / double(a.texels.size) : 0.0;

  std::printf("%s: %.1f MB\n", args.asset.c_str(), double(asset->file_bytes()) / 1e6);
  std::printf("atlas %u x %u (%u page%s), %zu texels, texel size %.4g m\n", a.atlas_width, a.atlas_height, a.pages,
              a.pages == 1 ? "" : "s", a.texels.size, a.texel_size);
  std::printf("%zu cameras, %zu samples (%s), %.2f per texel\n", a.cameras.size(), a.sample_count(),
              to_string(a.encoding), a.texels.size ? double(a.sample_count()) / double(a.texels.size) : 0.0);
  std::printf("mesh %zu vertices, %zu triangles\n", a.positions.size, a.indices.size / 3);
  if (a.texel_charts.empty())
    std::printf("no seam map\n");
  else
    std::printf("%u charts, seam map of %zu crossings (radius %.3g texels)\n", charts, a.seam_crossings.size,
                a.seam_radius);
  std::printf("gutter %zu texels\n", a.gutter.size);
  if (a.is_volume()) {
    const VoxelIndex index(a.voxel_bricks);
    std::printf("volume: %zu voxels in %zu bricks of 8^3, voxel size %.4g m, index %.2f bytes per voxel\n",
                a.texels.size, a.voxel_bricks.size, a.voxel_grid.voxel_size,
                double(a.voxel_bricks.size * sizeof(VoxelBrick) + index.bytes()) / double(a.texels.size));
  }
  std::printf("holes %zu texels no camera sees (%.2f%%): %zu fillable from their neighbourhood, %zu not "
              "connected to a seen texel\n",
              holes, hole_percent, fillable, holes - fillable);

  const nlohmann::json relief = relief_json(a);
  if (relief.is_null()) {
    std::printf("relief: none (baked with --relief off)\n");
  } else if (relief["regions"].get<double>() == 0) {
    std::printf("relief: %s; not self-checked (fewer than four cameras, or baked by a version without the check)\n",
                a.has_relief() ? "heights stored" : "no heights stored");
  } else {
    std::printf("relief: %s; %.0f of %.0f self-check regions (%.1f%% of texels) keep heights; held-out RMS luma "
                "error %.4f on the proxy, %.4f with relief everywhere, %.4f as kept\n",
                a.has_relief() ? "heights stored" : "no heights stored (no region kept them)",
                relief["kept_regions"].get<double>(), relief["regions"].get<double>(),
                100.0 * relief["kept_texel_share"].get<double>(), relief["heldout_rms"]["proxy"].get<double>(),
                relief["heldout_rms"]["relief"].get<double>(), relief["heldout_rms"]["kept"].get<double>());
  }

  if (!args.json.empty()) {
    nlohmann::json j;
    j["relief"] = relief;
    j["asset"] = args.asset;
    j["file_bytes"] = asset->file_bytes();
    j["atlas"] = {{"width", a.atlas_width}, {"height", a.atlas_height}, {"pages", a.pages},
                  {"texels", a.texels.size}, {"texel_size", a.texel_size}};
    j["cameras"] = a.cameras.size();
    j["samples"] = {{"count", a.sample_count()}, {"encoding", to_string(a.encoding)}};
    j["mesh"] = {{"vertices", a.positions.size}, {"triangles", a.indices.size / 3}};
    j["seam_map"] = {{"present", !a.texel_charts.empty()}, {"charts", charts}, {"crossings", a.seam_crossings.size},
                     {"radius", a.seam_radius}};
    j["gutter_texels"] = a.gutter.size;
    j["holes"] = {{"unseen_texels", holes},
                  {"fraction", a.texels.size ? double(holes) / double(a.texels.size) : 0.0},
                  {"fillable", fillable},
                  {"unfillable", holes - fillable},
                  {"plan_bytes", fill.plan_bytes()},
                  {"plan_seconds", plan_seconds}};
    j["volume"] = nullptr;
    if (a.is_volume())
      j["volume"] = {{"voxels", a.texels.size},
                     {"bricks", a.voxel_bricks.size},
                     {"voxel_size", a.voxel_grid.voxel_size},
                     {"origin", {a.voxel_grid.origin[0], a.voxel_grid.origin[1], a.voxel_grid.origin[2]}}};
    nlohmann::json options = nlohmann::json::object();
    for (const auto& kv : a.bake_options) options[kv.first] = kv.second;
    j["bake_options"] = options;
    Status s = write_file_atomically(args.json, j.dump(2) + "\n");
    if (!s) return report_error(cmd, s.message());
  }
  return 0;
}

}  // namespace

void add_info_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "summarise an asset: atlas, cameras, samples, seams, gutter, holes");
  cmd->add_option("asset", args->asset, "the .mtex asset")->required();
  cmd->add_option("--json", args->json, "also write the summary as JSON");
  cmd->callback([&ctx, args] { ctx.exit_code = run_info(*args); });
}

}  // namespace machtex::cli
