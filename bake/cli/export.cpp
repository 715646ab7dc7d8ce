// machtex export ASSET.mtex --out DIR [--force] [--mode M --weights W --k K --fdi-width W]
//                 [--mesh M --volume-reach R] [--png-level L] [--rows-per-page R] [--keep-free GB]
//                 [--json FILE]
// Writes DIR/scene.glb (runtime/io/gltf_export.h, runtime/web/EXTENSION.md) and the browser
// player (runtime/web/), a folder any static web server can serve. Everything is written into a
// staging folder beside DIR and moved into place at the end, so a failure (a full disk, say)
// leaves DIR as it was.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "bake/cli/web_player.h"
#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/io/blend_flags.h"
#include "runtime/io/gltf_export.h"

namespace machtex::cli {

namespace {

namespace fs = std::filesystem;

// The browser player blends at most this many cameras per texel (a fixed-size list in its shader).
constexpr int kPlayerMaxK = 8;
// Its volume lookup reaches at most this many voxel sizes off the band (it visits (2 ceil(r) + 1)^3
// voxels; runtime/web/mtex_gltf.js kMaxVolumeReach).
constexpr float kPlayerMaxReach = 8.f;

struct ExportArgs {
  std::string asset, out, json, mode = to_string(BlendOptions{}.mode), keep_free = "0";
  BlendFlags blend;
  VolumeFlags volume;
  bool force = false;
  int png_level = GltfExportOptions{}.png_level;
  int rows_per_page = GltfExportOptions{}.rows_per_page;
};

// Writes `bytes` to `path`; the error names the file (a full disk shows here).
Status write_bytes(const std::string& path, const void* data, size_t bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::error(path + ": cannot create the file");
  out.write(static_cast<const char*>(data), std::streamsize(bytes));
  out.flush();
  if (!out) return Status::error(path + ": write failed (disk full?)");
  return Status::ok();
}

std::string mb(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  return buf;
}

int run_export(const ExportArgs& args) {
  const std::string cmd = "export";
  GltfExportOptions o;
  if (!parse_blend_mode(args.mode, &o.fallback_blend.mode))
    return report_error(cmd, "--mode must be one of " + blend_mode_names() + ", not '" + args.mode + "'");
  if (Status s = apply_blend_flags(args.blend, &o.fallback_blend); !s) return report_error(cmd, s.message());
  if (o.fallback_blend.k > kPlayerMaxK)
    return report_error(cmd, "--k must be at most " + std::to_string(kPlayerMaxK) +
                                 " for the browser player, not " + std::to_string(o.fallback_blend.k));
  if (args.png_level < 0 || args.png_level > 9) return report_error(cmd, "--png-level must be between 0 and 9");
  o.png_level = args.png_level;
  if (args.rows_per_page < 1 || args.rows_per_page > 4096)
    return report_error(cmd, "--rows-per-page must be between 1 and 4096");
  o.rows_per_page = args.rows_per_page;
  char* end = nullptr;
  const double keep_free_gb = std::strtod(args.keep_free.c_str(), &end);
  if (args.keep_free.empty() || *end != 0 || !(keep_free_gb >= 0) || !std::isfinite(keep_free_gb))
    return report_error(cmd, "--keep-free must be a number of GB >= 0, not '" + args.keep_free + "'");

  // The output folder: absent, empty, or replaced with --force; never a file.
  std::error_code ec;
  const fs::path out = fs::path(args.out).lexically_normal();
  const bool out_exists = fs::exists(out, ec);
  if (out_exists && !fs::is_directory(out, ec)) return report_error(cmd, args.out + ": exists and is not a folder");
  const bool out_empty = !out_exists || fs::is_empty(out, ec);
  if (!out_empty && !args.force)
    return report_error(cmd, args.out + ": exists and is not empty (--force replaces its contents)");

  RenderOptions render;
  if (Status s = apply_volume_flags(args.volume, &render); !s) return report_error(cmd, s.message());
  o.volume_reach = render.volume_reach;

  auto asset = Asset::read(args.asset);
  if (!asset) return report_error(cmd, asset.message());
  if (asset->view().is_volume() && o.volume_reach > kPlayerMaxReach) {
    char given[32];
    std::snprintf(given, sizeof given, "%g", double(o.volume_reach));
    return report_error(cmd, "--volume-reach must be at most " + std::to_string(int(kPlayerMaxReach)) +
                                 " voxel sizes for the browser player, not " + given);
  }
  Result<Mesh> mesh = Mesh{};
  if (!args.volume.mesh.empty()) {
    mesh = read_play_mesh(args.volume.mesh);
    if (!mesh) return report_error(cmd, mesh.message());
    o.mesh = {{mesh->positions.data(), mesh->positions.size()}, {}, {mesh->indices.data(), mesh->indices.size()}};
  }
  o.source_bytes = asset->file_bytes();
  GltfExportReport rep;
  auto glb = export_gltf(asset->view(), o, &rep, terminal_progress());
  if (!glb) return report_error(cmd, glb.message());

  // Room for it all, before anything is written.
  size_t needed = glb->size();
  for (const EmbeddedFile& f : web_player_files()) needed += f.size;
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  const fs::space_info space = fs::space(out_exists ? out : parent, ec);
  const double keep = keep_free_gb * 1e9;
  if (!ec && double(needed) + keep > double(space.available))
    return report_error(cmd, "needs about " + mb(double(needed) + keep) + " in " + parent.string() + ", only " +
                                 mb(double(space.available)) + " free");

  // Stage, then move into place.
  const fs::path staging = fs::path(out.string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  auto fail = [&](const std::string& message) {
    fs::remove_all(staging, ec);
    return report_error(cmd, message);
  };
  if (!fs::create_directories(staging, ec) || ec) return fail(staging.string() + ": cannot create the folder");
  if (Status s = write_bytes((staging / "scene.glb").string(), glb->data(), glb->size()); !s) return fail(s.message());
  for (const EmbeddedFile& f : web_player_files()) {
    const fs::path p = staging / f.path;
    fs::create_directories(p.parent_path(), ec);
    if (Status s = write_bytes(p.string(), f.data, f.size); !s) return fail(s.message());
  }
  const fs::path old = fs::path(out.string() + ".old-" + std::to_string(::getpid()));
  if (out_exists) {
    fs::rename(out, old, ec);
    if (ec) return fail(args.out + ": cannot move it aside (" + ec.message() + ")");
  }
  fs::rename(staging, out, ec);
  if (ec) {
    const std::string why = ec.message();
    if (out_exists) fs::rename(old, out, ec);
    return fail(args.out + ": cannot move the export into place (" + why + ")");
  }
  if (out_exists) fs::remove_all(old, ec);

  const double mtex = double(asset->file_bytes());
  std::printf("exported %s (%s) to %s: scene.glb %s (%.2fx the asset) and the player (%zu files)\n", args.asset.c_str(),
              mb(mtex).c_str(), args.out.c_str(), mb(double(rep.glb_bytes)).c_str(), double(rep.glb_bytes) / mtex,
              web_player_files().size());
  std::printf("  samples %s as PNG (%s raw, %d page%s), texel table and positions %s, fallback %s, mesh %s%s\n",
              mb(double(rep.sample_png_bytes)).c_str(), mb(double(rep.sample_raw_bytes)).c_str(), rep.sample_pages,
              rep.sample_pages == 1 ? "" : "s", mb(double(rep.texel_png_bytes)).c_str(),
              mb(double(rep.fallback_png_bytes)).c_str(), mb(double(rep.mesh_bytes)).c_str(),
              rep.relief_png_bytes ? (", relief field " + mb(double(rep.relief_png_bytes))).c_str() : "");
  std::printf("  fallback: %s from the capture cameras' mean centre (%.2f, %.2f, %.2f), %zu holes filled; %.1f s\n",
              to_string(o.fallback_blend.mode), rep.fallback_viewer.x, rep.fallback_viewer.y,
              rep.fallback_viewer.z, rep.fallback_holes_filled, rep.seconds);
  if (!args.json.empty()) {
    nlohmann::json j = {{"asset", args.asset},
                        {"asset_bytes", asset->file_bytes()},
                        {"out", args.out},
                        {"glb_bytes", rep.glb_bytes},
                        {"glb_ratio", double(rep.glb_bytes) / mtex},
                        {"player_files", web_player_files().size()},
                        {"sample_png_bytes", rep.sample_png_bytes},
                        {"sample_raw_bytes", rep.sample_raw_bytes},
                        {"sample_pages", rep.sample_pages},
                        {"texel_png_bytes", rep.texel_png_bytes},
                        {"fallback_png_bytes", rep.fallback_png_bytes},
                        {"mesh_bytes", rep.mesh_bytes},
                        {"fallback_viewer", {rep.fallback_viewer.x, rep.fallback_viewer.y, rep.fallback_viewer.z}},
                        {"fallback_holes_filled", rep.fallback_holes_filled},
                        {"seconds", rep.seconds}};
    if (rep.relief_png_bytes) j["relief_png_bytes"] = rep.relief_png_bytes;
    if (Status s = write_file_atomically(args.json, j.dump(2) + "\n"); !s) return report_error(cmd, s.message());
  }
  return 0;
}

}  // namespace

void add_export_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand("export", "write a glTF 2.0 file (scene.glb) and the browser player into a folder");
  cmd->add_option("asset", args->asset, "the .mtex asset")->required();
  cmd->add_option("--out", args->out, "output folder (absent or empty, or --force)")->required();
  cmd->add_flag("--force", args->force, "replace the output folder's contents");
  cmd->add_option("--mode", args->mode, "the fallback texture's blend and the player's default: " + blend_mode_names(" | "))
      ->capture_default_str();
  add_blend_flags(cmd, &args->blend);
  add_volume_flags(cmd, &args->volume, "obj, ply, off, stl, om");
  cmd->add_option("--png-level", args->png_level, "zlib level of the PNG data images (0..9)")->capture_default_str();
  cmd->add_option("--rows-per-page", args->rows_per_page,
                  "rows of 2048 samples per sample image (fewer make more pages: for testing players)")
      ->capture_default_str();
  cmd->add_option("--keep-free", args->keep_free, "GB of disk to leave free")->capture_default_str();
  cmd->add_option("--json", args->json, "write the export's figures as JSON");
  cmd->callback([&ctx, args] { ctx.exit_code = run_export(*args); });
}

}  // namespace machtex::cli
