// machtex relief-mesh ASSET --out MESH.obj [--step N] [--heights-png FILE]
// The recovered geometry of an asset baked with relief: the proxy tessellated at its texels (a
// vertex per texel record, displaced to position + h * normal, with the texel centre's atlas uv)
// and two triangles per 2x2 block of records of one chart, for any mesh viewer. Optionally the
// height field as a grey image (mid grey = the proxy, white = +range, black = -range).

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bake/cli/commands.h"
#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/image.h"
#include "runtime/io/image_io.h"

namespace machtex::cli {

namespace {

struct ReliefMeshArgs {
  std::string asset, out, heights_png;
  int step = 1;
};

int run_relief_mesh(const ReliefMeshArgs& args) {
  const std::string cmd = "relief-mesh";
  if (args.step < 1) return report_error(cmd, "--step must be a whole number of texels >= 1");
  auto asset = Asset::read(args.asset);
  if (!asset) return report_error(cmd, asset.message());
  if (Status atlas = require_atlas_asset(asset->view(), args.asset); !atlas)
    return report_error(cmd, atlas.message());
  const AssetView& v = asset->view();
  if (!v.has_relief())
    return report_error(cmd, args.asset + ": the asset has no relief heights (bake it with --relief auto)");
  const int W = int(v.atlas_width), H = int(v.atlas_height);
  std::vector<int32_t> record_at(size_t(W) * H, -1);
  for (size_t r = 0; r < v.texels.size; ++r) record_at[v.texels[r].texel] = int32_t(r);
  auto chart = [&](int32_t r) { return v.texel_charts.empty() ? 0u : v.texel_charts[size_t(r)]; };
  auto displaced = [&](int32_t r) {
    const TexelRecord& t = v.texels[size_t(r)];
    return glm::vec3(t.position[0], t.position[1], t.position[2]) + v.heights[size_t(r)] * decode_normal_oct(t.normal);
  };

  // Vertices: the records on the grid of every `step`-th texel.
  const int s = args.step;
  std::vector<int32_t> vertex_of(size_t(W) * H, -1);
  std::string obj = "# machtex relief-mesh: " + args.asset + "\n";
  char line[160];
  int32_t vertices = 0;
  for (int y = 0; y < H; y += s)
    for (int x = 0; x < W; x += s) {
      const int32_t r = record_at[size_t(y) * W + x];
      if (r < 0) continue;
      const glm::vec3 p = displaced(r);
      std::snprintf(line, sizeof line, "v %.6g %.6g %.6g\nvt %.7g %.7g\n", p.x, p.y, p.z, (x + 0.5) / W,
                    1.0 - (y + 0.5) / H);  // OBJ's vt origin is the bottom-left
      obj += line;
      vertex_of[size_t(y) * W + x] = ++vertices;
    }
  size_t triangles = 0;
  auto triangle = [&](int32_t a, int32_t b, int32_t c, const glm::vec3& normal) {
    const int32_t ia = vertex_of[size_t(a)], ib = vertex_of[size_t(b)], ic = vertex_of[size_t(c)];
    glm::vec3 pa = displaced(record_at[size_t(a)]), pb = displaced(record_at[size_t(b)]), pc = displaced(record_at[size_t(c)]);
    const bool flip = glm::dot(glm::cross(pb - pa, pc - pa), normal) < 0.f;  // counter-clockwise from the front
    std::snprintf(line, sizeof line, "f %d/%d %d/%d %d/%d\n", ia, ia, flip ? ic : ib, flip ? ic : ib, flip ? ib : ic,
                  flip ? ib : ic);
    obj += line;
    ++triangles;
  };
  for (int y = 0; y + s < H; y += s)
    for (int x = 0; x + s < W; x += s) {
      const int32_t t00 = y * W + x, t10 = y * W + x + s, t01 = (y + s) * W + x, t11 = (y + s) * W + x + s;
      const int32_t r00 = record_at[size_t(t00)], r10 = record_at[size_t(t10)], r01 = record_at[size_t(t01)],
                    r11 = record_at[size_t(t11)];
      if (r00 < 0 || r10 < 0 || r01 < 0 || r11 < 0) continue;
      if (chart(r10) != chart(r00) || chart(r01) != chart(r00) || chart(r11) != chart(r00)) continue;
      const glm::vec3 n = decode_normal_oct(v.texels[size_t(r00)].normal);
      triangle(t00, t10, t11, n);
      triangle(t00, t11, t01, n);
    }
  Status st = write_file_atomically(args.out, obj);
  if (!st) return report_error(cmd, st.message());

  if (!args.heights_png.empty()) {
    const float range = v.relief_pages.empty() ? 1.f : v.relief_pages[0].range;
    Image img(W, H, 1, 0.f);
    for (size_t r = 0; r < v.texels.size; ++r)
      img.pixels[v.texels[r].texel] = 0.5f + 0.5f * v.heights[r] / range;
    st = write_image_raw8(args.heights_png, img);
    if (!st) return report_error(cmd, st.message());
  }
  std::printf("relief mesh of %s: %d vertices, %zu triangles (every %d texel%s) into %s%s%s\n", args.asset.c_str(),
              vertices, triangles, s, s == 1 ? "" : "s", args.out.c_str(),
              args.heights_png.empty() ? "" : ", heights image ", args.heights_png.c_str());
  return 0;
}

}  // namespace

void add_relief_mesh_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<ReliefMeshArgs>();
  auto* cmd = app.add_subcommand("relief-mesh", "the proxy displaced by an asset's relief heights, as an OBJ with atlas uvs");
  cmd->add_option("asset", args->asset, "the .mtex asset (baked with --relief auto)")->required();
  cmd->add_option("--out", args->out, "the OBJ file to write")->required();
  cmd->add_option("--step", args->step, "texels between vertices")->capture_default_str();
  cmd->add_option("--heights-png", args->heights_png,
                  "also write the heights as a grey image (mid grey = proxy, white = +range, black = -range)");
  cmd->callback([&ctx, args] { ctx.exit_code = run_relief_mesh(*args); });
}

}  // namespace machtex::cli
