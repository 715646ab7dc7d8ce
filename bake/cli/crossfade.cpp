// machtex crossfade ASSET [--photos A B] [--fdi-width W] [--steps N] --out DIR
// The paper's Figure 5: Mach band counts of a linear and an fdi cross-fade of two photographs
// in texture space.

#include <cstdio>

#include <nlohmann/json.hpp>

#include "bake/cli/commands.h"
#include "bake/eval/crossfade.h"
#include "bake/eval/plot.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex::cli {

namespace {

struct CrossfadeArgs {
  std::string asset, out;
  std::vector<std::string> photos;
  CrossfadeOptions options;
};

int run_crossfade(const CrossfadeArgs& args) {
  const std::string cmd = "crossfade";
  auto asset = Asset::read(args.asset);
  if (!asset) return report_error(cmd, asset.message());
  if (Status atlas = require_atlas_asset(asset->view(), args.asset); !atlas)
    return report_error(cmd, atlas.message());
  CrossfadeOptions o = args.options;
  const auto& cams = asset->view().cameras;
  if (!args.photos.empty()) {
    if (args.photos.size() != 2) return report_error(cmd, "--photos takes exactly two camera names");
    o.camera_a = find_camera(cams, args.photos[0]);
    o.camera_b = find_camera(cams, args.photos[1]);
    for (int i = 0; i < 2; ++i)
      if ((i ? o.camera_b : o.camera_a) < 0)
        return report_error(cmd, args.asset + ": no camera named '" + args.photos[size_t(i)] + "'");
  }
  auto xf = crossfade(asset->view(), o);
  if (!xf) return report_error(cmd, xf.message());
  Status s = make_directories(args.out);
  if (!s) return report_error(cmd, s.message());

  std::printf("cross-fade of %s and %s over %zu common texels (fdi width %.3g)\n",
              cams[size_t(xf->camera_a)].name.c_str(), cams[size_t(xf->camera_b)].name.c_str(),
              xf->common_texels, o.fdi_width);
  std::printf("%6s %10s %10s\n", "alpha", "linear", "fdi");
  for (size_t i = 0; i < xf->alpha.size(); ++i)
    std::printf("%6.2f %10.0f %10.0f\n", xf->alpha[i], xf->linear[i], xf->fdi[i]);

  nlohmann::json j = {{"alpha", xf->alpha}, {"linear", xf->linear}, {"fdi", xf->fdi},
                      {"cameras", {cams[size_t(xf->camera_a)].name, cams[size_t(xf->camera_b)].name}},
                      {"fdi_width", o.fdi_width}, {"common_texels", xf->common_texels}};
  PlotSpec ps;
  ps.title = "Cross-fade of two photos in texture space (paper Fig. 5)";
  ps.x_label = "alpha";
  ps.y_label = "Mach band pixels";
  ps.series = {{"linear", xf->alpha, xf->linear, "", true, true, {}}, {"fdi", xf->alpha, xf->fdi, "", true, true, {}}};
  s = write_file_atomically(join_path(args.out, "crossfade.json"), j.dump(2) + "\n");
  if (s) s = write_svg_plot(join_path(args.out, "crossfade.svg"), ps);
  if (s) s = write_image_linear(join_path(args.out, "linear_half.png"), xf->linear_half);
  if (s) s = write_image_linear(join_path(args.out, "fdi_half.png"), xf->fdi_half);
  if (!s) return report_error(cmd, s.message());
  return 0;
}

}  // namespace

void add_crossfade_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<CrossfadeArgs>();
  auto* cmd = app.add_subcommand("crossfade", "Mach band counts of linear and fdi cross-fades of two photos (paper Fig. 5)");
  cmd->add_option("asset", args->asset, "the .mtex asset")->required();
  cmd->add_option("--photos", args->photos, "the two camera names (default: the two middle cameras)")->expected(2);
  cmd->add_option("--fdi-width", args->options.fdi_width, "fdi transition width W")->capture_default_str();
  cmd->add_option("--steps", args->options.steps, "alpha steps from 0 to 1")->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->callback([&ctx, args] { ctx.exit_code = run_crossfade(*args); });
}

}  // namespace machtex::cli
