#include "bake/cli.h"

namespace machtex::cli {

void add_crossfade_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("crossfade", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("crossfade", "not implemented yet"); });
}

}  // namespace machtex::cli
