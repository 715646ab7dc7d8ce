// machtex atlas --mesh M [--texel-size S | --resolution R] [--padding 2] [--max-size 4096]
//               [--uv auto|keep|generate] [--json FILE] --out DIR
// Builds the proxy's atlas and writes DIR/atlas.obj (the mesh with its atlas UVs),
// DIR/charts_<page>.png (every chart in its own colour, gutters darker) and DIR/checker.png (the
// mesh textured with a checkerboard laid out in texel space, seen from four sides), and prints
// the atlas figures (also written to --json).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/atlas.h"
#include "atlas/atlas_stats.h"
#include "bake/cli/commands.h"
#include "bake/cli/proxy_flags.h"
#include "geometry/obj_io.h"
#include "geometry/proxy_io.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"
#include "runtime/rasterizer.h"
#include "runtime/timing.h"

namespace machtex::cli {

namespace {

struct AtlasArgs {
  std::string mesh, out, json, uv = "auto";
  float texel_size = 0;
  int resolution = 0;
  int padding = 2;
  int max_size = 4096;
  CLI::Option* texel_size_opt = nullptr;
  CLI::Option* resolution_opt = nullptr;
  ProxyArgs proxy_args;
};

constexpr int kDefaultResolution = 1024;

// A well-spread colour per chart (golden-ratio hues), linear RGB.
glm::vec3 chart_colour(uint32_t chart) {
  const float h = std::fmod(float(chart) * 0.618033988749895f, 1.f) * 6.f;
  const float s = 0.55f + 0.35f * float((chart * 7u) % 3u) / 2.f, v = 0.95f;
  const float c = v * s, x = c * (1.f - std::abs(std::fmod(h, 2.f) - 1.f)), m = v - c;
  glm::vec3 rgb;
  switch (int(h)) {
    case 0: rgb = {c, x, 0}; break;
    case 1: rgb = {x, c, 0}; break;
    case 2: rgb = {0, c, x}; break;
    case 3: rgb = {0, x, c}; break;
    case 4: rgb = {x, 0, c}; break;
    default: rgb = {c, 0, x}; break;
  }
  rgb += m;
  return {srgb_to_linear(rgb.x), srgb_to_linear(rgb.y), srgb_to_linear(rgb.z)};
}

// Per page: valid texels in their chart's colour, gutter texels in half of their source's,
// everything else black.
std::vector<Image> chart_images(const Atlas& atlas) {
  std::vector<Image> pages(size_t(atlas.pages), Image(atlas.width, atlas.page_height, 3, 0.f));
  std::vector<int32_t> chart_of_texel(size_t(atlas.width) * atlas.height, -1);
  auto put = [&](uint32_t texel, const glm::vec3& c) {
    const int x = int(texel % uint32_t(atlas.width)), y = int(texel / uint32_t(atlas.width));
    pages[size_t(y / atlas.page_height)].set_rgb(x, y % atlas.page_height, c);
  };
  for (const TexelSample& s : atlas.texels) {
    const uint32_t chart = atlas.triangle_chart[s.triangle];
    chart_of_texel[s.texel] = int32_t(chart);
    put(s.texel, chart_colour(chart));
  }
  for (const GutterTexel& g : atlas.gutter) put(g.texel, 0.25f * chart_colour(uint32_t(chart_of_texel[g.source])));
  return pages;
}

// The mesh textured with a texel-space checkerboard of `square` texels, from four directions
// (a tetrahedron's corners, +y up), tiled 2 x 2 in one image.
Image checker_rendering(const Atlas& atlas, int square, int tile) {
  ViewTexture tex;
  tex.width = atlas.width;
  tex.height = atlas.height;
  const size_t n = size_t(atlas.width) * atlas.height;
  tex.rgb.assign(3 * n, 0.f);
  tex.state.assign(n, ViewTexture::kEmpty);
  tex.t_m_camera.assign(n, kNoCamera);
  auto colour = [&](uint32_t texel) {
    const int x = int(texel % uint32_t(atlas.width)), y = int(texel / uint32_t(atlas.width));
    return ((x / square + y / square) & 1) ? glm::vec3(0.9f) : glm::vec3(0.05f);
  };
  auto set = [&](uint32_t texel, const glm::vec3& c, uint8_t state) {
    tex.rgb[3 * size_t(texel)] = c.x;
    tex.rgb[3 * size_t(texel) + 1] = c.y;
    tex.rgb[3 * size_t(texel) + 2] = c.z;
    tex.state[texel] = state;
  };
  for (const TexelSample& s : atlas.texels) set(s.texel, colour(s.texel), ViewTexture::kSeen);
  for (const GutterTexel& g : atlas.gutter) set(g.texel, colour(g.source), ViewTexture::kGutterSeen);

  const Bounds3 b = bounds(atlas.mesh);
  const glm::dvec3 centre = 0.5 * (glm::dvec3(b.min) + glm::dvec3(b.max));
  const double hfov = 40.0;
  // The tile is square: a vertex at depth z and lateral offset (x, y) is in view when
  // max(|x|, |y|) <= z tan(hfov / 2); the nearest such camera distance frames the mesh.
  const double tan_half = std::tan(0.5 * hfov * M_PI / 180.0) * 0.95;
  auto framing_distance = [&](const glm::dvec3& dir) {
    const glm::dvec3 a = std::abs(dir.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(dir, a)), v = glm::cross(dir, u);
    double d = 1e-6;
    for (const glm::vec3& p : atlas.mesh.positions) {
      const glm::dvec3 r = glm::dvec3(p) - centre;
      d = std::max(d, glm::dot(r, dir) + std::max(std::abs(glm::dot(r, u)), std::abs(glm::dot(r, v))) / tan_half);
    }
    return d;
  };
  const MeshView view{{atlas.mesh.positions.data(), atlas.mesh.positions.size()},
                      {atlas.mesh.uvs.data(), atlas.mesh.uvs.size()},
                      {atlas.mesh.indices.data(), atlas.mesh.indices.size()}};
  RenderOptions ro;
  ro.background = glm::vec3(0.2f, 0.22f, 0.25f);
  ro.unseen_colour = glm::vec3(1, 0, 1);

  const glm::dvec3 dirs[4] = {{1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1}};
  Image out(2 * tile, 2 * tile, 3, 0.f);
  Frame frame;
  for (int v = 0; v < 4; ++v) {
    const glm::dvec3 dir = glm::normalize(dirs[v]);
    const double distance = framing_distance(dir);
    ro.near_plane = float(std::max(1e-6, 0.01 * distance));
    const glm::dvec3 eye = centre + dir * distance;
    const Camera cam = look_at_camera("view" + std::to_string(v), tile, tile, hfov, eye, centre, {0, 1, 0});
    render_view(view, tex, cam, ro, &frame);
    const int ox = (v % 2) * tile, oy = (v / 2) * tile;
    for (int y = 0; y < tile; ++y)
      for (int x = 0; x < tile; ++x) out.set_rgb(ox + x, oy + y, frame.color.rgb(x, y));
  }
  return out;
}

nlohmann::json stats_json(const AtlasStats& s, const Atlas& a, const std::string& mesh) {
  nlohmann::json j;
  j["mesh"] = mesh;
  j["charts"] = s.charts;
  j["pages"] = s.pages;
  j["width"] = s.width;
  j["page_height"] = s.page_height;
  j["texel_size"] = a.texel_size;
  j["padding"] = a.padding;
  j["triangles"] = a.mesh.triangle_count();
  j["valid_texels"] = s.valid_texels;
  j["gutter_texels"] = s.gutter_texels;
  j["utilization"] = s.utilization;
  j["conformal_distortion"] = s.conformal_distortion;
  j["density_spread"] = s.density_spread;
  j["overlapping_texels"] = s.overlapping_texels;
  j["flipped_triangles"] = s.flipped_triangles;
  j["seconds"] = s.seconds;
  j["generated_uvs"] = a.generated_uvs;
  j["uv_note"] = a.uv_note;
  return j;
}

int run_atlas(const AtlasArgs& args) {
  const std::string cmd = "atlas";
  const bool given_texel = args.texel_size_opt->count() > 0, given_res = args.resolution_opt->count() > 0;
  if (given_texel && given_res) return report_error(cmd, "give --texel-size or --resolution, not both");
  if (given_texel && !(args.texel_size > 0 && std::isfinite(args.texel_size)))
    return report_error(cmd, "--texel-size must be a positive number of metres");
  if (given_res && args.resolution <= 0) return report_error(cmd, "--resolution must be a positive number of texels");
  if (args.padding < 0) return report_error(cmd, "--padding must not be negative");
  if (args.max_size <= 0) return report_error(cmd, "--max-size must be a positive number of texels");
  AtlasOptions options;
  if (!parse_uv_policy(args.uv, &options.uv))
    return report_error(cmd, "--uv must be auto, keep or generate, not '" + args.uv + "'");
  options.texel_size = given_texel ? args.texel_size : 0.f;
  options.resolution = given_texel ? 0 : (given_res ? args.resolution : kDefaultResolution);
  if (options.resolution > args.max_size)
    return report_error(cmd, "--resolution " + std::to_string(options.resolution) + " exceeds --max-size " +
                                 std::to_string(args.max_size));
  options.padding = args.padding;
  options.max_size = args.max_size;

  auto proxy_options = to_proxy_options(args.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  auto mesh = load_proxy(args.mesh, *proxy_options);
  if (!mesh) return report_error(cmd, mesh.message());
  const auto t0 = std::chrono::steady_clock::now();
  auto atlas = build_atlas(*mesh, options, terminal_progress());
  const double seconds = seconds_since(t0);
  if (!atlas) return report_error(cmd, args.mesh + ": " + atlas.message());
  AtlasStats stats = atlas_stats(*atlas);
  stats.seconds = seconds;

  // Outputs: everything to temporary names first, renamed into place once all were written.
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool existed = fs::exists(args.out, ec);
  Status s = make_directories(args.out);
  if (!s) return report_error(cmd, s.message());
  std::vector<std::pair<std::string, std::string>> written;  // (temporary, final)
  auto fail = [&](const std::string& message) {
    for (const auto& w : written) fs::remove(w.first, ec);
    if (!existed) fs::remove(args.out, ec);  // only if still empty
    return report_error(cmd, message);
  };
  auto stage = [&](const std::string& final_path, const std::string& ext, auto&& write) -> bool {
    const std::string tmp = temporary_path_for(final_path) + ext;
    const Status st = write(tmp);
    if (!st) return false;
    written.emplace_back(tmp, final_path);
    return true;
  };
  if (!stage(join_path(args.out, "atlas.obj"), ".obj", [&](const std::string& p) { return write_obj(p, atlas->mesh); }))
    return fail(join_path(args.out, "atlas.obj") + ": cannot write");
  const std::vector<Image> pages = chart_images(*atlas);
  for (size_t p = 0; p < pages.size(); ++p) {
    const std::string name = "charts_" + std::to_string(p) + ".png";
    if (!stage(join_path(args.out, name), ".png", [&](const std::string& path) { return write_image_linear(path, pages[p]); }))
      return fail(join_path(args.out, name) + ": cannot write");
  }
  const double diagonal = glm::length(bounds(atlas->mesh).extent());
  const int square = std::max(2, int(std::lround(diagonal / 60.0 / std::max(1e-12, double(atlas->texel_size)))));
  const Image checker = checker_rendering(*atlas, square, 512);
  if (!stage(join_path(args.out, "checker.png"), ".png", [&](const std::string& p) { return write_image_linear(p, checker); }))
    return fail(join_path(args.out, "checker.png") + ": cannot write");
  const nlohmann::json j = stats_json(stats, *atlas, args.mesh);
  if (!args.json.empty() &&
      !stage(args.json, ".json", [&](const std::string& p) { return write_file_atomically(p, j.dump(2) + "\n"); }))
    return fail(args.json + ": cannot write");
  for (size_t i = 0; i < written.size(); ++i) {
    s = commit_temporary(written[i].first, written[i].second);
    if (!s) {
      for (size_t k = i + 1; k < written.size(); ++k) fs::remove(written[k].first, ec);
      return report_error(cmd, s.message());
    }
  }

  std::printf("atlas of %s -> %s: %zu triangles, %s texel size %.4g m, %s\n", args.mesh.c_str(),
              args.out.c_str(), atlas->mesh.triangle_count(),
              atlas->generated_uvs ? "generated UVs," : "the mesh's UVs,", atlas->texel_size,
              options.texel_size > 0 ? "given" : "from the resolution");
  std::printf("  %s\n", to_string(stats).c_str());
  std::printf("  checkerboard squares of %d texels (%.3g m) in checker.png\n", square, square * atlas->texel_size);
  return 0;
}

}  // namespace

void add_atlas_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<AtlasArgs>();
  auto* cmd = app.add_subcommand(
      "atlas",
      "Build the proxy's texture atlas (charts, parameterisation, packing) and write DIR/atlas.obj "
      "(the mesh with atlas UVs), DIR/charts_<page>.png (charts coloured, gutters darker) and "
      "DIR/checker.png (a texel-space checkerboard on the mesh, four views); prints charts, pages, "
      "utilization, conformal_distortion, density_spread, overlapping_texels, flipped_triangles "
      "and seconds.");
  cmd->add_option("--mesh", args->mesh,
                  "the proxy: a mesh (.obj .ply .off .stl .om), a subdivision cage (.obj with --subdiv) or a volume (.vdb)")
      ->required();
  add_proxy_options(cmd, &args->proxy_args);
  args->texel_size_opt = cmd->add_option("--texel-size", args->texel_size, "metres per texel");
  args->resolution_opt = cmd->add_option(
      "--resolution", args->resolution,
      "texels per side of a one-page atlas (default " + std::to_string(kDefaultResolution) +
          " when no --texel-size is given)");
  cmd->add_option("--padding", args->padding, "texels of gutter between charts, at least")->capture_default_str();
  cmd->add_option("--max-size", args->max_size, "texels per page side; more charts go to more pages")
      ->capture_default_str();
  cmd->add_option("--uv", args->uv,
                  "auto (the mesh's UVs when valid, else generate), keep (the mesh's UVs or an error), "
                  "generate")->capture_default_str();
  cmd->add_option("--json", args->json, "also write the figures as JSON");
  cmd->add_option("--out", args->out, "output folder (created if needed)")->required();
  cmd->callback([args, &ctx] { ctx.exit_code = run_atlas(*args); });
}

}  // namespace machtex::cli
