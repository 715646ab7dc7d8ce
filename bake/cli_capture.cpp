#include "bake/cli.h"

namespace machtex::cli {

void add_capture_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("capture", "(not implemented yet)");
  cmd->callback([&ctx] { ctx.exit_code = report_error("capture", "not implemented yet"); });
}

}  // namespace machtex::cli
