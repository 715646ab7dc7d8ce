#pragma once
// The `machtex` command line: each subcommand lives in its own bake/cli/<name>.cpp and registers
// itself on the app; its callback stores the exit code in the context. Errors are one line on
// stderr ("machtex <command>: <message>") and a non-zero exit.

#include <CLI/CLI.hpp>

#include <initializer_list>
#include <string>
#include <utility>

#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex::cli {

struct Context {
  int exit_code = 0;
  int threads = 0;  // --threads; 0 = all cores
};

void add_atlas_command(CLI::App& app, Context& ctx);
void add_bake_command(CLI::App& app, Context& ctx);
void add_cameras_command(CLI::App& app, Context& ctx);
void add_capture_command(CLI::App& app, Context& ctx);
void add_cluster_command(CLI::App& app, Context& ctx);
void add_crossfade_command(CLI::App& app, Context& ctx);
void add_demo_command(CLI::App& app, Context& ctx);
void add_eval_command(CLI::App& app, Context& ctx);
void add_export_command(CLI::App& app, Context& ctx);
void add_hull_command(CLI::App& app, Context& ctx);
void add_info_command(CLI::App& app, Context& ctx);
void add_relief_mesh_command(CLI::App& app, Context& ctx);
void add_merge_command(CLI::App& app, Context& ctx);
void add_mesh_command(CLI::App& app, Context& ctx);
void add_render_command(CLI::App& app, Context& ctx);
void add_split_command(CLI::App& app, Context& ctx);

// Prints "machtex <command>: <message>" on stderr; returns the exit code to use (1).
int report_error(const std::string& command, const std::string& message);
inline int report(const std::string& command, const Status& s) {
  return s ? 0 : report_error(command, s.message());
}
// A library error that names an option ("photo count must be ...") with the flag that sets it in
// front ("--photos: photo count must be ..."), for the first of `flags` (option name, flag) whose
// option name the message starts with; the message unchanged otherwise.
std::string with_flag(const std::string& message, std::initializer_list<std::pair<const char*, const char*>> flags);

// A progress bar on stderr when it is a terminal; a no-op callback otherwise.
ProgressFn terminal_progress();

// Applies --threads to TBB and the runtime's pool for the rest of the process.
void apply_thread_count(int threads);

}  // namespace machtex::cli
