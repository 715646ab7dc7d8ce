// machtex mesh IN --out OUT [--decimate F | --refine N] [proxy options]
// One mesh of a proxy to another: any proxy machtex reads (a mesh file, a subdivision cage, a
// .vdb volume at --adaptivity, a remesh), optionally decimated to a fraction of its triangles or
// each triangle cut finer, written in any mesh format by extension. Its use: the meshes a volume
// asset plays on (`render --mesh`, `machtex-play --mesh`, `eval --mesh`).

#include <cstdio>
#include <memory>

#include "bake/cli/commands.h"
#include "bake/cli/proxy_flags.h"
#include "geometry/decimate.h"
#include "geometry/mesh_io.h"
#include "geometry/proxy_io.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {

struct MeshArgs {
  std::string in, out;
  double decimate = 0;
  int refine = 0;
  ProxyArgs proxy_args;
};

int run_mesh(const MeshArgs& args) {
  const std::string cmd = "mesh";
  if (args.decimate != 0 && args.refine != 0) return report_error(cmd, "--decimate and --refine exclude each other");
  if (args.decimate != 0 && !(args.decimate > 0 && args.decimate <= 1))
    return report_error(cmd, "--decimate must be a fraction of the triangles in (0, 1], not " + std::to_string(args.decimate));
  if (args.refine < 0 || args.refine > 64) return report_error(cmd, "--refine must be 1 to 64 cuts per edge");
  if (!is_mesh_extension(lower_extension(args.out)))
    return report_error(cmd, args.out + ": --out must end in .obj .ply .off .stl or .om");
  auto proxy_options = to_proxy_options(args.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  ProxyReport rep;
  auto mesh = load_proxy(args.in, *proxy_options, &rep);
  if (!mesh) return report_error(cmd, mesh.message());
  const size_t input = mesh->triangle_count();
  std::string made = "as read";
  if (args.decimate != 0) {
    DecimateReport dr;
    auto fewer = decimate(*mesh, args.decimate, &dr);
    if (!fewer) return report_error(cmd, args.in + ": " + fewer.message());
    mesh = std::move(fewer);
    made = "decimated to " + std::to_string(dr.triangles) + " triangles" +
           (dr.skipped_faces ? " (" + std::to_string(dr.skipped_faces) + " non-manifold or degenerate faces left out)" : "");
  } else if (args.refine > 0) {
    mesh = refine_uniform(*mesh, args.refine);
    made = "each edge cut in " + std::to_string(args.refine);
  }
  if (Status s = write_mesh(args.out, *mesh); !s) return report_error(cmd, s.message());
  std::printf("mesh: %s (%s, %zu triangles), %s: %zu triangles, %zu vertices into %s\n", args.in.c_str(),
              rep.kind.c_str(), input, made.c_str(), mesh->triangle_count(), mesh->vertex_count(), args.out.c_str());
  return 0;
}

}  // namespace

void add_mesh_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<MeshArgs>();
  auto* cmd = app.add_subcommand(
      "mesh", "one mesh of a proxy to another (decimated, refined, a volume meshed), in any mesh format: the meshes a "
              "volume asset plays on");
  cmd->add_option("in", args->in, "proxy: a mesh (.obj .ply .off .stl .om), a cage (with --subdiv) or a volume (.vdb)")
      ->required();
  cmd->add_option("--out", args->out, "output mesh (.obj .ply .off .stl .om)")->required();
  cmd->add_option("--decimate", args->decimate, "keep about this fraction of the triangles (quadric edge collapses)");
  cmd->add_option("--refine", args->refine, "cut each triangle's edges into this many parts");
  add_proxy_options(cmd, &args->proxy_args);
  cmd->callback([&ctx, args] { ctx.exit_code = run_mesh(*args); });
}

}  // namespace machtex::cli
