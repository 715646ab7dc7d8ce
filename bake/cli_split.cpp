#include "bake/cli.h"

namespace machtex::cli {

void add_split_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("split", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("split", "not implemented yet"); });
}

}  // namespace machtex::cli
