#include "bake/cli.h"

namespace machtex::cli {

void add_render_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("render", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("render", "not implemented yet"); });
}

}  // namespace machtex::cli
