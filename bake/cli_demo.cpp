#include "bake/cli.h"

namespace machtex::cli {

void add_demo_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("demo", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("demo", "not implemented yet"); });
}

}  // namespace machtex::cli
