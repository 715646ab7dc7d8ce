// machtex demo [--out DIR] [--full] [--quick] [--modes LIST] [--scene NAME] [--k K] [--fdi-width W]
//              [--relief | --no-relief] [--texture-space atlas|volume]

#include <unistd.h>

#include <cstdio>
#include <sstream>

#include "bake/cli/commands.h"
#include "bake/eval/demo.h"

namespace machtex::cli {

namespace {

// "nearest,linear,fdi,fdi+cut" -> the extra modes beyond the three the demo always plays.
Status parse_modes(const std::string& text, std::vector<std::string>* extra) {
  extra->clear();
  std::stringstream ss(text);
  std::string m;
  while (std::getline(ss, m, ',')) {
    if (m == "nearest" || m == "linear" || m == "fdi") continue;
    const auto& names = demo_extra_mode_names();
    if (std::find(names.begin(), names.end(), m) == names.end())
      return Status::error("--modes: '" + m + "' is not one of nearest, linear, fdi, fdi-paper, fdi+smooth, fdi+cut");
    extra->push_back(m);
  }
  return Status::ok();
}

}  // namespace

void add_demo_command(CLI::App& app, Context& ctx) {
  auto opts = std::make_shared<DemoOptions>();
  auto scene = std::make_shared<std::string>(to_string(DemoOptions{}.scene));
  auto modes = std::make_shared<std::string>("nearest,linear,fdi");
  auto* cmd = app.add_subcommand(
      "demo", "synthesise the built-in façade, bake it, play a novel path in nearest, linear and fdi, measure (--full: the whole study)");
  cmd->add_option("--out", opts->out_dir, "output folder")->capture_default_str();
  cmd->add_flag("--full", opts->full,
                "the whole study: fdi-paper, the seam strategies with and without temporal state, the angular weights, the "
                "fdi width sweep, the hole fill and the scenes facade-levels, facade-specular, facade-light");
  cmd->add_flag("--quick", opts->quick, "small photos and frames: seconds, for tests (the figures do not show the method)");
  cmd->add_option("--modes", *modes, "path modes, comma-separated: nearest,linear,fdi always, plus any of fdi-paper, fdi+smooth, fdi+cut")
      ->capture_default_str();
  cmd->add_option("--scene", *scene, std::string("built-in scene: ") + scene_kind_names())->capture_default_str();
  cmd->add_option("--k", opts->k, "cameras blended per texel")->capture_default_str();
  cmd->add_option("--fdi-width", opts->fdi_width, "fdi width W")->capture_default_str();
  auto relief = std::make_shared<bool>(false), no_relief = std::make_shared<bool>(false);
  cmd->add_flag("--relief", *relief,
                "also bake with relief and play nearest, linear and fdi with parallax (on with --full)");
  cmd->add_flag("--no-relief", *no_relief, "with --full, leave the relief rows out");
  auto texture_space = std::make_shared<std::string>("atlas");
  cmd->add_option("--texture-space", *texture_space,
                  "volume: also bake the voxels of the proxy's surface and play them on the proxy and on it cut 16x "
                  "finer (on with --full)")
      ->capture_default_str();
  cmd->add_flag("--scenes,!--no-scenes", opts->scenes,
                "with --full, also play facade-levels, facade-specular and facade-light (default on)");
  cmd->callback([&ctx, opts, scene, modes, relief, no_relief, texture_space] {
    if (*relief && *no_relief) {
      ctx.exit_code = report_error("demo", "--relief and --no-relief contradict each other; give one");
      return;
    }
    opts->relief = *relief || (opts->full && !*no_relief);
    if (*texture_space != "atlas" && *texture_space != "volume") {
      ctx.exit_code = report_error("demo", "--texture-space must be atlas or volume, not '" + *texture_space + "'");
      return;
    }
    opts->volume = *texture_space == "volume" || opts->full;
    if (!parse_scene_kind(*scene, &opts->scene)) {
      ctx.exit_code = report_error("demo", "unknown scene '" + *scene + "' (" + scene_kind_names() + ")");
      return;
    }
    const Status m = parse_modes(*modes, &opts->extra_modes);
    if (!m) {
      ctx.exit_code = report_error("demo", m.message());
      return;
    }
    const Status v = validate(*opts);
    if (!v) {
      ctx.exit_code = report_error("demo", with_flag(v.message(), {{"k ", "--k"}, {"fdi width", "--fdi-width"},
                                                                   {"mode '", "--modes"}}));
      return;
    }
    // One line per step on stderr as it starts; on a terminal, a progress bar under it.
    const bool tty = ::isatty(2);
    auto step = [tty](const std::string& line) {
      std::fprintf(stderr, "%smachtex demo: %s\n", tty ? "\r\033[K" : "", line.c_str());
      std::fflush(stderr);
    };
    auto r = run_demo(*opts, terminal_progress(), step);
    if (!r) {
      ctx.exit_code = report_error("demo", r.message());
      return;
    }
    std::fputs(r->table.c_str(), stdout);
    ctx.exit_code = 0;
  });
}

}  // namespace machtex::cli
