// machtex demo [--out DIR] [--quick]

#include <cstdio>

#include "bake/cli/commands.h"
#include "bake/eval/demo.h"

namespace machtex::cli {

void add_demo_command(CLI::App& app, Context& ctx) {
  auto opts = std::make_shared<DemoOptions>();
  auto scene = std::make_shared<std::string>("facade");
  auto* cmd = app.add_subcommand("demo", "synthesise the built-in façade, bake it, play a novel path in every mode, measure");
  cmd->add_option("--out", opts->out_dir, "output folder")->capture_default_str();
  cmd->add_flag("--quick", opts->quick, "a small, fast version (for tests)");
  cmd->add_option("--scene", *scene, std::string("built-in scene: ") + scene_kind_names())->capture_default_str();
  cmd->add_option("--k", opts->k, "cameras blended per texel")->capture_default_str();
  cmd->add_option("--fdi-width", opts->fdi_width, "default fdi width W")->capture_default_str();
  cmd->add_flag("--scenes,!--no-scenes", opts->scenes,
                "also play facade-levels, facade-specular and facade-light (default on)");
  cmd->callback([&ctx, opts, scene] {
    if (!parse_scene_kind(*scene, &opts->scene)) {
      ctx.exit_code = report_error("demo", "unknown scene '" + *scene + "' (" + scene_kind_names() + ")");
      return;
    }
    if (opts->k < 1) {
      ctx.exit_code = report_error("demo", "--k must be at least 1");
      return;
    }
    auto r = run_demo(*opts, terminal_progress());
    if (!r) {
      ctx.exit_code = report_error("demo", r.message());
      return;
    }
    std::fputs(r->table.c_str(), stdout);
    ctx.exit_code = 0;
  });
}

}  // namespace machtex::cli
