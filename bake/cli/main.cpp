// machtex: the offline tool (atlas, capture, split, bake, render, crossfade, demo, eval, ...).

#include <cstdio>
#include <malloc.h>
#include <memory>
#include <mutex>

#include <csignal>

#include <tbb/global_control.h>
#include <unistd.h>

#include "bake/cli/commands.h"
#include "runtime/file_util.h"
#include "runtime/log.h"
#include "runtime/parallel.h"

namespace machtex::cli {

int report_error(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "machtex %s: %s\n", command.c_str(), message.c_str());
  return 1;
}

std::string with_flag(const std::string& message, std::initializer_list<std::pair<const char*, const char*>> flags) {
  for (const auto& [option, flag] : flags)
    if (message.rfind(option, 0) == 0) return std::string(flag) + ": " + message;
  return message;
}

ProgressFn terminal_progress() {
  if (!::isatty(2)) return [](const char*, float) { return true; };
  struct State {
    std::mutex mutex;
    std::string stage;
    int drawn = -1;
  };
  auto state = std::make_shared<State>();
  return [state](const char* stage, float fraction) {
    std::lock_guard<std::mutex> lock(state->mutex);
    const int permille = int(fraction * 1000.f);
    if (stage == state->stage && permille == state->drawn) return true;
    if (stage != state->stage && !state->stage.empty() && state->drawn < 1000) std::fputc('\n', stderr);
    state->stage = stage;
    state->drawn = permille;
    const int width = 30, filled = int(fraction * width + 0.5f);
    std::fprintf(stderr, "\r%-12s [%.*s%*s] %5.1f%%", stage, filled,
                 "##############################", width - filled, "", fraction * 100.f);
    if (permille >= 1000) std::fputc('\n', stderr);
    std::fflush(stderr);
    return true;
  };
}

void apply_thread_count(int threads) {
  static std::unique_ptr<tbb::global_control> control;
  if (threads > 0) {
    control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    size_t(threads));
  } else {
    control.reset();
  }
  set_runtime_threads(threads);
}

}  // namespace machtex::cli

namespace {

// A batch system stops a job with SIGTERM (its time limit, scancel) before it kills it: the file
// being written goes first, so a stopped step leaves nothing half-written in a shared folder.
extern "C" void remove_temporaries_and_stop(int sig) {
  machtex::remove_tracked_temporaries();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace machtex;
  // Keep freed memory in the process: every frame, photo and texture is a large allocation, and
  // handing it back to the kernel means paying page faults (~11 us per 4 KiB page on the VMs this
  // runs on) to touch fresh memory again for the next one.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) std::signal(sig, remove_temporaries_and_stop);
  CLI::App app{"machtex: texture-space baker for view-dependent texture mapping with "
               "frequency-dependent interpolation"};
  app.require_subcommand(1);
  cli::Context ctx;
  app.add_option("--threads", ctx.threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log progress details");
  app.parse_complete_callback([&] {
    cli::apply_thread_count(ctx.threads);
    if (verbose) set_log_level(LogLevel::info);
  });
  cli::add_atlas_command(app, ctx);
  cli::add_bake_command(app, ctx);
  cli::add_cameras_command(app, ctx);
  cli::add_capture_command(app, ctx);
  cli::add_cluster_command(app, ctx);
  cli::add_crossfade_command(app, ctx);
  cli::add_demo_command(app, ctx);
  cli::add_eval_command(app, ctx);
  cli::add_export_command(app, ctx);
  cli::add_hull_command(app, ctx);
  cli::add_info_command(app, ctx);
  cli::add_relief_mesh_command(app, ctx);
  cli::add_merge_command(app, ctx);
  cli::add_mesh_command(app, ctx);
  cli::add_render_command(app, ctx);
  cli::add_split_command(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "machtex: %s\n", e.what());
    return 2;
  }
  return ctx.exit_code;
}
