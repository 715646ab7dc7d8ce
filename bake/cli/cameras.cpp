// machtex cameras convert IN OUT [--from FORMAT] [--to FORMAT]: converts camera files between
// the formats of bake/cameras/import.h (the project's JSON, which machtex-play reads, COLMAP,
// NeRF transforms.json, Bundler, Middlebury).

#include <cstdio>
#include <memory>
#include <string>

#include "bake/cameras/import.h"
#include "bake/cli/commands.h"

namespace machtex::cli {

namespace {

struct ConvertArgs {
  std::string in, out, from = "auto", to = "auto";
};

int run_convert(const ConvertArgs& args) {
  const std::string cmd = "cameras convert";
  auto cameras = read_cameras(args.in, args.from);
  if (!cameras) return report_error(cmd, cameras.message());
  Status s = write_cameras(args.out, *cameras, args.to);
  if (!s) return report_error(cmd, s.message());
  std::printf("converted %zu cameras: %s -> %s\n", cameras->size(), args.in.c_str(), args.out.c_str());
  return 0;
}

}  // namespace

void add_cameras_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("cameras", "camera files: convert between formats");
  cmd->require_subcommand(1);
  auto args = std::make_shared<ConvertArgs>();
  auto* convert = cmd->add_subcommand(
      "convert", "convert a camera file: json | colmap (a model folder or its files) | nerf (transforms.json) | "
                 "bundler (bundle.out + list.txt) | middlebury (*_par.txt)");
  convert->add_option("IN", args->in, "input camera file or COLMAP model folder")->required();
  convert->add_option("OUT", args->out,
                      "output: *.json (project), *transforms.json (nerf), *.out (bundler), *_par.txt "
                      "(middlebury), a folder (colmap text)")
      ->required();
  convert->add_option("--from", args->from, "input format (auto = from the name and content)")->capture_default_str();
  convert->add_option("--to", args->to, "output format (auto = from the output name)")->capture_default_str();
  convert->callback([args, &ctx] { ctx.exit_code = run_convert(*args); });
}

}  // namespace machtex::cli
