#include "bake/cli.h"

namespace machtex::cli {

void add_bake_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("bake", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("bake", "not implemented yet"); });
}

}  // namespace machtex::cli
