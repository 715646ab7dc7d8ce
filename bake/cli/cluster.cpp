// machtex cluster slurm --shards N [--wait] [--emit-commands FILE] [--work DIR] [--keep-parts]
//                       [sbatch options] -- BAKE ARGS
//
// A sharded bake (bake/sharded.h) as Slurm jobs: the atlas step, the exposure pass as a job
// array, its reduce, the sampling pass as a job array and the merge, each depending on the one
// before (afterok; a failure cancels what depends on it), their parts and logs in a work folder on
// the shared filesystem. Steps whose outputs are current are not submitted, so resubmitting after
// a failure runs only what is missing. With --emit-commands, nothing is submitted: the same steps
// are written as plain command lines for other farms, in dependency order.

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "bake/cameras/import.h"
#include "bake/cli/bake_command.h"
#include "bake/cli/commands.h"
#include "bake/sharded.h"
#include "runtime/file_util.h"
#include "runtime/timing.h"

namespace machtex::cli {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct ClusterArgs {
  uint32_t shards = 0;
  bool wait = false;
  std::string emit_commands;
  std::string work;
  bool keep_parts = false;
  std::vector<std::string> sbatch;  // passed to every sbatch
  std::vector<std::string> bake;    // BAKE ARGS, paths made absolute
};

std::string absolute(const std::string& path) {
  std::error_code ec;
  return fs::absolute(path, ec).lexically_normal().string();
}

// A word for a POSIX shell: as it is when it is plain, else single-quoted.
std::string quote(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_/.,:=+@%-", c) != nullptr;
  });
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string join(const std::vector<std::string>& words) {
  std::string line;
  for (const std::string& w : words) line += (line.empty() ? "" : " ") + quote(w);
  return line;
}

// Runs argv (no shell), capturing stdout and stderr together. -1 when it cannot be started.
struct Run {
  int exit_code = -1;
  std::string output;
};
Run run(const std::vector<std::string>& argv) {
  Run r;
  int fds[2];
  if (::pipe(fds) != 0) return r;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "%s: %s\n", argv[0].c_str(), std::strerror(errno));
    ::_exit(127);
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return r;
  }
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) r.output.append(buf, size_t(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

std::string first_line(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  return line.empty() ? text : line;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');)
    if (!dir.empty() && ::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
  return false;
}

// The last `count` non-empty lines of a log, or a note that it is missing.
std::string log_tail(const std::string& path, size_t count) {
  std::ifstream in(path);
  if (!in) return "    (no log: " + path + " was not written; the job may not have started)\n";
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.find('\r') == std::string::npos) lines.push_back(line);
  std::string out;
  for (size_t i = lines.size() > count ? lines.size() - count : 0; i < lines.size(); ++i) out += "    " + lines[i] + "\n";
  return out.empty() ? "    (the log is empty)\n" : out;
}

// ---- Arguments --------------------------------------------------------------------------------

// sbatch options machtex sets itself.
bool reserved_sbatch_option(const std::string& a) {
  static const char* const kReserved[] = {"--array", "--dependency", "--output", "--error", "--wrap", "--parsable",
                                          "--kill-on-invalid-dep", "--wait", "--open-mode", "--chdir"};
  for (const char* r : kReserved)
    if (a == r || a.rfind(std::string(r) + "=", 0) == 0) return true;
  for (const char* s : {"-a", "-d", "-o", "-e", "-W", "-D"})
    if (a.rfind(s, 0) == 0) return true;
  return false;
}

Result<ClusterArgs> parse_args(const std::vector<std::string>& words) {
  ClusterArgs a;
  auto dash = std::find(words.begin(), words.end(), "--");
  if (dash == words.end()) return Status::error("give the bake's arguments after --: --shards N [sbatch options] -- BAKE ARGS");
  bool shards_given = false;
  for (auto it = words.begin(); it != dash; ++it) {
    const std::string& w = *it;
    auto value = [&](const std::string& flag, std::string* out) -> Status {
      if (w.rfind(flag + "=", 0) == 0) {
        *out = w.substr(flag.size() + 1);
        return Status::ok();
      }
      if (std::next(it) == dash) return Status::error(flag + " needs a value");
      *out = *++it;
      return Status::ok();
    };
    auto is = [&](const std::string& flag) { return w == flag || w.rfind(flag + "=", 0) == 0; };
    if (is("--shards")) {
      std::string v;
      MACHTEX_RETURN_IF_ERROR(value("--shards", &v));
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != 0 || n < 1 || n > long(kMaxShards))
        return Status::error("--shards must be a whole number from 1 to " + std::to_string(kMaxShards) + ", not '" +
                             v + "'");
      a.shards = uint32_t(n);
      shards_given = true;
    } else if (w == "--wait") {
      a.wait = true;
    } else if (w == "--keep-parts") {
      a.keep_parts = true;
    } else if (is("--emit-commands")) {
      MACHTEX_RETURN_IF_ERROR(value("--emit-commands", &a.emit_commands));
    } else if (is("--work")) {
      MACHTEX_RETURN_IF_ERROR(value("--work", &a.work));
    } else if (reserved_sbatch_option(w)) {
      return Status::error("sbatch option " + w.substr(0, w.find('=')) + " is set by machtex cluster slurm itself");
    } else {
      a.sbatch.push_back(w);
    }
  }
  if (!shards_given) return Status::error("--shards N is required");
  if (a.wait && !a.emit_commands.empty()) return Status::error("--emit-commands submits nothing: it cannot --wait");
  for (auto it = std::next(dash); it != words.end(); ++it) {
    const std::string flag = it->substr(0, it->find('='));
    for (const char* own : {"--shard", "--atlas", "--atlas-only", "--exposure-stats", "--exposure-gains"})
      if (flag == own) return Status::error(flag + " is set by machtex cluster slurm itself: give the bake's own arguments");
    a.bake.push_back(*it);
  }
  return a;
}

// ---- The steps --------------------------------------------------------------------------------

struct Step {
  std::string name;      // atlas, exposure, reduce, samples, merge
  std::string title;     // for people
  bool sharded = false;  // one command per shard (a job array)
  // The command of shard i (1-based; 0 for a step that is not sharded), the machtex executable
  // first. `slurm`: with Slurm's array index in place of i.
  std::function<std::vector<std::string>(const std::string& index)> command;
  std::vector<std::string> cleanup;  // files removed after the command succeeds
  std::vector<uint32_t> pending;     // shards (or {0}) not current: to run
};
Step step(std::string name, std::string title, bool sharded,
          std::function<std::vector<std::string>(const std::string&)> command) {
  Step s;
  s.name = std::move(name);
  s.title = std::move(title);
  s.sharded = sharded;
  s.command = std::move(command);
  return s;
}

struct Plan {
  std::string machtex;  // this executable
  std::string cwd;      // where every step runs: the bake's own paths are relative to it, as given
  std::string work, out, record;
  uint32_t shards = 0;
  bool exposure = true;
  std::vector<Step> steps;
  std::string atlas_part() const { return work + "/atlas.part"; }
  std::string gains_part() const { return work + "/gains.part"; }
  std::string shard_part(const std::string& kind, const std::string& i) const {
    return work + "/" + kind + "-" + i + "-of-" + std::to_string(shards) + ".part";
  }
  std::vector<std::string> shard_parts(const std::string& kind) const {
    std::vector<std::string> p;
    for (uint32_t i = 1; i <= shards; ++i) p.push_back(shard_part(kind, std::to_string(i)));
    return p;
  }
};

Plan make_plan(const ClusterArgs& args, const BakeArgs& bake_args, bool exposure) {
  Plan p;
  std::error_code ec;
  p.machtex = fs::canonical("/proc/self/exe", ec).string();
  p.cwd = fs::current_path(ec).string();
  p.out = absolute(bake_args.out);
  const fs::path out(p.out);
  p.work = args.work.empty() ? (out.parent_path() / (out.stem().string() + ".parts")).string() : absolute(args.work);
  p.record = bake_args.json.empty() ? p.work + "/merge.json" : absolute(bake_args.json);
  p.shards = args.shards;
  p.exposure = exposure;
  // BAKE ARGS without --out and --json: each step has its own output, and the asset and its
  // summary are the merge's.
  std::vector<std::string> bake = {p.machtex, "bake"};
  for (size_t i = 0; i < args.bake.size(); ++i) {
    const std::string& w = args.bake[i];
    if (w == "--out" || w == "--json") {
      ++i;
      continue;
    }
    if (w.rfind("--out=", 0) == 0 || w.rfind("--json=", 0) == 0) continue;
    bake.push_back(w);
  }
  auto with = [bake](std::vector<std::string> extra) {
    std::vector<std::string> c = bake;
    c.insert(c.end(), extra.begin(), extra.end());
    return c;
  };
  const std::string n = std::to_string(p.shards);
  p.steps.push_back(step("atlas", "the atlas", false, [=](const std::string&) {
                       return with({"--atlas-only", "--out", p.atlas_part()});
                     }));
  if (exposure) {
    p.steps.push_back(step("exposure", "exposure statistics", true, [=](const std::string& i) {
                         return with({"--atlas", p.atlas_part(), "--shard", i + "/" + n, "--exposure-stats", "--out",
                                      p.shard_part("exposure", i)});
                       }));
    p.steps.push_back(step("reduce", "the exposure gains", false, [=](const std::string&) {
                         std::vector<std::string> c = {p.machtex, "merge"};
                         for (const std::string& part : p.shard_parts("exposure")) c.push_back(part);
                         c.insert(c.end(), {"--out", p.gains_part()});
                         return c;
                       }));
  }
  p.steps.push_back(step("samples", "samples", true, [=](const std::string& i) {
                       std::vector<std::string> extra = {"--atlas", p.atlas_part(), "--shard", i + "/" + n};
                       if (exposure) extra.insert(extra.end(), {"--exposure-gains", p.gains_part()});
                       extra.insert(extra.end(), {"--out", p.shard_part("samples", i)});
                       return with(extra);
                     }));
  Step merge = step("merge", "the merge", false, [=](const std::string&) {
               std::vector<std::string> c = {p.machtex, "merge"};
               for (const std::string& part : p.shard_parts("samples")) c.push_back(part);
               c.insert(c.end(), {"--out", p.out, "--json", p.record});
               return c;
             });
  if (!args.keep_parts) {
    merge.cleanup.push_back(p.atlas_part());
    if (exposure) {
      for (const std::string& part : p.shard_parts("exposure")) merge.cleanup.push_back(part);
      merge.cleanup.push_back(p.gains_part());
    }
    for (const std::string& part : p.shard_parts("samples")) merge.cleanup.push_back(part);
  }
  p.steps.push_back(merge);
  return p;
}

// Which steps are not current, each depending on the ones before: a step whose input is remade
// is remade too (it skips itself at run time if the new input turns out the same).
void find_pending(Plan* p, const ShardedBake& bake) {
  bool upstream_current = atlas_part_is_current(p->atlas_part(), bake);
  for (Step& s : p->steps) {
    s.pending.clear();
    if (s.name == "atlas") {
      if (!upstream_current) s.pending = {0};
    } else if (s.name == "exposure" || s.name == "samples") {
      const std::string gains = s.name == "samples" && p->exposure ? p->gains_part() : "";
      bool all = true;
      for (uint32_t i = 1; i <= p->shards; ++i) {
        const bool current = upstream_current &&
                             shard_part_is_current(p->shard_part(s.name, std::to_string(i)), s.name, bake,
                                                   {i, p->shards}, p->atlas_part(), gains);
        if (!current) s.pending.push_back(i);
        all = all && current;
      }
      upstream_current = upstream_current && all;
    } else if (s.name == "reduce") {
      const bool current = upstream_current && gains_part_is_current(p->gains_part(), p->shard_parts("exposure"));
      if (!current) s.pending = {0};
      upstream_current = current;
    } else {
      s.pending = {0};
    }
  }
}

std::string array_list(const std::vector<uint32_t>& shards) {
  std::string list;
  for (size_t i = 0; i < shards.size();) {
    size_t j = i;
    while (j + 1 < shards.size() && shards[j + 1] == shards[j] + 1) ++j;
    list += (list.empty() ? "" : ",") + std::to_string(shards[i]) + (j > i ? "-" + std::to_string(shards[j]) : "");
    i = j + 1;
  }
  return list;
}

// ---- --emit-commands ----------------------------------------------------------------------------

// FILE: the whole bake as a bash script, the steps in order. FILE.steps/K-NAME.txt: step K's
// commands alone, one self-contained line each (`cd` to where the bake was given, then the
// command), for farms that run a list of independent commands as one job (cuecmd, HTCondor's
// `queue from`, Deadline's command-line jobs); step K+1's list may start once step K's is done.
int emit_commands(const Plan& p, const std::string& file) {
  const std::string cmd = "cluster slurm";
  const std::string steps_dir = file + ".steps";
  std::string text = "#!/usr/bin/env bash\n"
                     "# machtex cluster: " + std::to_string(p.shards) + " shard" + (p.shards == 1 ? "" : "s") + " of " + p.out +
                     ", parts in " + p.work + ".\n"
                     "# The steps in dependency order: run them in order (bash this file), or give each step's list in\n"
                     "# " + steps_dir + "/ to a farm once the step before has finished; the lines of one step may run at\n"
                     "# once, on any machines. Every step skips itself when its output is current, so the file may be\n"
                     "# run again after a failure.\n"
                     "set -euo pipefail\n"
                     "cd " + quote(p.cwd) + "\n"
                     "mkdir -p " + quote(p.work) + "\n";
  Status made = make_directories(steps_dir);
  if (!made) return report_error(cmd, made.message());
  std::error_code ec;
  for (const auto& old : fs::directory_iterator(steps_dir, ec))
    if (old.path().extension() == ".txt") fs::remove(old.path(), ec);
  const std::string prefix = "cd " + quote(p.cwd) + " && ";
  size_t commands = 0, number = 0;
  for (const Step& s : p.steps) {
    ++number;
    text += "# step " + std::to_string(number) + " of " + std::to_string(p.steps.size()) + ": " + s.title +
            (s.sharded ? " (" + std::to_string(p.shards) + " command" + (p.shards == 1 ? "" : "s") + ")" : "") + "\n";
    std::vector<std::string> lines;
    if (s.sharded) {
      for (uint32_t i = 1; i <= p.shards; ++i) lines.push_back(join(s.command(std::to_string(i))));
    } else {
      lines.push_back(join(s.command("")));
    }
    std::string list;
    for (const std::string& line : lines) {
      text += line + "\n";
      list += prefix + (number == 1 ? "mkdir -p " + quote(p.work) + " && " : std::string()) + line + "\n";
    }
    commands += lines.size();
    if (!s.cleanup.empty()) {
      std::vector<std::string> rm = {"rm", "-f"};
      rm.insert(rm.end(), s.cleanup.begin(), s.cleanup.end());
      text += "# the parts are no longer needed\n" + join(rm) + "\n";
      list.back() = ' ';
      list += "&& " + join(rm) + "\n";
    }
    const std::string step_file = steps_dir + "/" + std::to_string(number) + "-" + s.name + ".txt";
    Status w = write_file_atomically(step_file, list);
    if (!w) return report_error(cmd, w.message());
  }
  Status s = write_file_atomically(file, text);
  if (!s) return report_error(cmd, s.message());
  std::printf("wrote %zu steps (%zu commands) to %s: run them in order (bash %s), or each step's list in %s/ on a "
              "farm, in order\n",
              p.steps.size(), commands, file.c_str(), file.c_str(), steps_dir.c_str());
  return 0;
}

// ---- Slurm ------------------------------------------------------------------------------------

// The job ids of a previous submission into this work folder that Slurm still runs or queues.
std::vector<std::string> active_jobs(const std::string& jobs_file) {
  std::vector<std::string> active;
  auto text = read_text_file(jobs_file);
  if (!text) return active;
  const json j = json::parse(*text, nullptr, false);
  if (!j.is_object() || !j.contains("jobs")) return active;
  std::string ids;
  for (const json& job : j["jobs"])
    if (job.contains("id")) ids += (ids.empty() ? "" : ",") + job["id"].get<std::string>();
  if (ids.empty()) return active;
  const Run r = run({"squeue", "-h", "-j", ids, "-o", "%A"});
  if (r.exit_code != 0) return active;
  std::stringstream ss(r.output);
  for (std::string line; std::getline(ss, line);)
    if (!line.empty()) active.push_back(line);
  return active;
}

// Stand-ins for the shell variables of a job script (no path or argument holds them).
constexpr const char* kShard = "\x01shard\x01";
constexpr const char* kThreads = "\x01threads\x01";

std::string write_job_script(const Plan& p, const Step& s, size_t number) {
  const std::string path = p.work + "/jobs/" + std::to_string(number) + "-" + s.name + ".sh";
  std::string text = "#!/bin/bash\n# machtex cluster slurm: step " + std::to_string(number) + " of " +
                     std::to_string(p.steps.size()) + " (" + s.title + ") of " + p.out + "\n"
                     "set -euo pipefail\n"
                     "# As many threads as the job was given cores.\n"
                     "threads=${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-0}}\n";
  std::vector<std::string> c = s.command(s.sharded ? kShard : "");
  c.insert(c.begin() + 1, {"--threads", kThreads});
  // Each word quoted around the shell variables it holds.
  std::string line;
  for (const std::string& word : c) {
    std::string w;
    size_t at = 0;
    while (at < word.size()) {
      const size_t shard = word.find(kShard, at), threads = word.find(kThreads, at);
      const size_t next = std::min(shard, threads);
      if (next == std::string::npos) {
        w += quote(word.substr(at));
        break;
      }
      if (next > at) w += quote(word.substr(at, next - at));
      w += next == shard ? "\"${SLURM_ARRAY_TASK_ID}\"" : "\"$threads\"";
      at = next + (next == shard ? std::strlen(kShard) : std::strlen(kThreads));
    }
    line += (line.empty() ? "" : " ") + w;
  }
  if (s.cleanup.empty()) {
    text += "exec " + line + "\n";
  } else {
    std::vector<std::string> rm = {"rm", "-f"};
    rm.insert(rm.end(), s.cleanup.begin(), s.cleanup.end());
    text += line + "\n# the parts are no longer needed\n" + join(rm) + "\n";
  }
  Status st = write_file_atomically(path, text);
  if (!st) return "";
  fs::permissions(path, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec, fs::perm_options::replace);
  return path;
}

struct Submitted {
  std::string step, id, array;  // array: "" or the shard list
  std::string log;              // with %a for arrays
};

// Waits until the final job leaves the queue: polled with squeue, less often as time goes on.
void wait_for(const std::string& id) {
  const auto t0 = std::chrono::steady_clock::now();
  int failures = 0;
  for (;;) {
    const Run r = run({"squeue", "-h", "-j", id, "-o", "%T"});
    if (r.exit_code == 0 && r.output.find_first_not_of(" \n") == std::string::npos) return;  // gone
    if (r.exit_code != 0) {
      if (r.output.find("Invalid job id") != std::string::npos) return;  // purged: finished
      if (++failures > 60) return;  // the controller is unreachable: report what the files say
    } else {
      failures = 0;
      const std::string state = first_line(r.output);
      if (state != "PENDING" && state != "RUNNING" && state != "CONFIGURING" && state != "COMPLETING" &&
          state != "SUSPENDED" && state != "REQUEUED" && state != "RESIZING")
        return;
    }
    const double elapsed = seconds_since(t0);
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(30.0, 0.5 + elapsed / 20.0)));
  }
}

// Slurm's word on an array task ("FAILED", "TIMEOUT", "OUT_OF_MEMORY", ...), while it remembers.
std::string task_state(const std::string& id, uint32_t shard) {
  const Run r = run({"squeue", "-h", "--states=all", "-j", id + (shard > 0 ? "_" + std::to_string(shard) : ""), "-o", "%T %r"});
  return r.exit_code == 0 ? first_line(r.output) : "";
}

int report_outcome(const Plan& p, const ShardedBake& bake, const std::vector<Submitted>& jobs) {
  const std::string cmd = "cluster slurm";
  if (merged_asset_is_current(p.record, bake.identity)) {
    std::printf("done: %s\n", p.out.c_str());
    return 0;
  }
  // The first step with outputs missing holds the failure; the steps after it never ran.
  Plan after = p;
  find_pending(&after, bake);
  for (size_t k = 0; k < after.steps.size(); ++k) {
    const Step& s = after.steps[k];
    if (s.pending.empty()) continue;
    const Submitted* job = nullptr;
    for (const Submitted& j : jobs)
      if (j.step == s.name) job = &j;
    std::string lines;
    for (uint32_t i : s.pending) {
      std::string log = job ? job->log : p.work + "/logs/" + s.name + ".log";
      const size_t at = log.find("%a");
      if (at != std::string::npos) log.replace(at, 2, std::to_string(i));
      const std::string state = job ? task_state(job->id, i) : "";
      lines += "  " + (i > 0 ? "shard " + to_string(ShardId{i, p.shards}) + " of " : std::string()) + s.title +
               (job ? " (job " + job->id + (i > 0 ? "_" + std::to_string(i) : "") + ")" : "") + " failed" +
               (state.empty() ? "" : " [" + state + "]") + "; " + log + " ends:\n" + log_tail(log, 5);
    }
    std::fprintf(stderr, "machtex cluster slurm: %s failed, so the merge did not run:\n%s", s.title.c_str(),
                 lines.c_str());
    std::fprintf(stderr, "machtex cluster slurm: fix it and submit the same command again: only what is missing runs\n");
    return 1;
  }
  return report_error(cmd, "the merge did not write " + p.out + " (see " + p.work + "/logs/merge.log)");
}

int submit(const ClusterArgs& args, Plan& p, const ShardedBake& bake) {
  const std::string cmd = "cluster slurm";
  if (!on_path("sbatch")) return report_error(cmd, "sbatch is not on PATH (is this a Slurm login node?)");
  const std::string jobs_file = p.work + "/jobs.json";
  const std::vector<std::string> active = active_jobs(jobs_file);
  if (!active.empty()) {
    std::string ids;
    for (const std::string& a : active) ids += (ids.empty() ? "" : ", ") + a;
    return report_error(cmd, "jobs of an earlier submission into " + p.work + " are still queued or running (" + ids +
                                 "): wait for them or scancel them");
  }
  if (merged_asset_is_current(p.record, bake.identity)) {
    std::printf("%s is up to date (made from these inputs, as recorded in %s): nothing to submit\n", p.out.c_str(),
                p.record.c_str());
    return 0;
  }
  find_pending(&p, bake);
  for (const char* dir : {"", "/logs", "/jobs"}) {
    Status s = make_directories(p.work + dir);
    if (!s) return report_error(cmd, s.message());
  }
  std::vector<Submitted> jobs;
  auto cancel_all = [&] {
    std::vector<std::string> c = {"scancel"};
    for (const Submitted& j : jobs) c.push_back(j.id);
    if (c.size() > 1) run(c);
  };
  std::string previous;
  std::printf("machtex cluster slurm: %u shard%s of %zu photos, parts and logs in %s\n", p.shards,
              p.shards == 1 ? "" : "s", bake.cameras.size(), p.work.c_str());
  std::string stem = fs::path(p.out).stem().string();
  for (size_t k = 0; k < p.steps.size(); ++k) {
    const Step& s = p.steps[k];
    if (s.pending.empty()) {
      std::printf("  %-9s up to date\n", s.name.c_str());
      continue;
    }
    const std::string script = write_job_script(p, s, k + 1);
    if (script.empty()) {
      cancel_all();
      return report_error(cmd, p.work + "/jobs: cannot write the job scripts");
    }
    Submitted job;
    job.step = s.name;
    job.log = p.work + "/logs/" + s.name + (s.sharded ? "-%a" : "") + ".log";
    std::vector<std::string> c = {"sbatch", "--parsable", "--job-name=machtex-" + stem + "-" + s.name,
                                  "--output=" + job.log, "--kill-on-invalid-dep=yes", "--chdir=" + p.cwd};
    if (s.sharded) {
      job.array = array_list(s.pending);
      c.push_back("--array=" + job.array);
    }
    if (!previous.empty()) c.push_back("--dependency=afterok:" + previous);
    c.insert(c.end(), args.sbatch.begin(), args.sbatch.end());
    c.push_back(script);
    const Run r = run(c);
    const std::string out = first_line(r.output);
    const std::string id = out.substr(0, out.find(';'));
    if (r.exit_code != 0 || id.empty() || !std::all_of(id.begin(), id.end(), ::isdigit)) {
      cancel_all();
      return report_error(cmd, "sbatch failed for " + s.title + ": " + (out.empty() ? "no output" : out));
    }
    job.id = id;
    previous = id;
    jobs.push_back(job);
    if (s.sharded) {
      std::string current;
      for (uint32_t i = 1; i <= p.shards; ++i)
        if (std::find(s.pending.begin(), s.pending.end(), i) == s.pending.end())
          current += (current.empty() ? "" : ",") + std::to_string(i);
      std::printf("  %-9s job %s, shards %s%s; logs %s\n", s.name.c_str(), id.c_str(), job.array.c_str(),
                  current.empty() ? "" : (" (" + current + " up to date)").c_str(), job.log.c_str());
    } else {
      std::printf("  %-9s job %s; log %s\n", s.name.c_str(), id.c_str(), job.log.c_str());
    }
  }
  json record = {{"out", p.out}, {"work", p.work}, {"shards", p.shards}, {"jobs", json::array()}};
  for (const Submitted& j : jobs) record["jobs"].push_back({{"step", j.step}, {"id", j.id}, {"array", j.array}, {"log", j.log}});
  Status w = write_file_atomically(jobs_file, record.dump(2) + "\n");
  if (!w) return report_error(cmd, w.message());
  std::fflush(stdout);
  if (!args.wait) return 0;
  wait_for(previous);
  return report_outcome(p, bake, jobs);
}

int run_cluster_slurm(const std::vector<std::string>& words) {
  const std::string cmd = "cluster slurm";
  auto args = parse_args(words);
  if (!args) return report_error(cmd, args.message());
  // BAKE ARGS are checked as `machtex bake` checks them, before anything is submitted.
  CLI::App app;
  BakeArgs bake_args;
  CLI::App* bake_cmd = app.add_subcommand("bake");
  add_bake_flags(bake_cmd, &bake_args);
  try {
    std::vector<std::string> reversed = {"bake"};
    reversed.insert(reversed.end(), args->bake.begin(), args->bake.end());
    std::reverse(reversed.begin(), reversed.end());
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return report_error(cmd, std::string("the bake's arguments: ") + e.what());
  }
  PhotoFileOptions files;
  auto options = bake_pipeline_options(bake_args, &files);
  if (!options) return report_error(cmd, options.message());
  auto proxy_options = to_proxy_options(bake_args.common.proxy_args);
  if (!proxy_options) return report_error(cmd, proxy_options.message());
  auto cameras = read_cameras(bake_args.cameras, bake_args.common.camera_format);
  if (!cameras) return report_error(cmd, cameras.message());
  if (args->shards > cameras->size())
    return report_error(cmd, std::to_string(args->shards) + " shards but only " + std::to_string(cameras->size()) +
                                 " photos: at most one shard per photo");
  auto identity = bake_identity(*bake_cmd, bake_args, *cameras);
  if (!identity) return report_error(cmd, identity.message());
  ShardedBake bake{std::move(*identity), std::move(*cameras), *options, files};
  Plan plan = make_plan(*args, bake_args, options->equalize_exposure);
  if (!args->emit_commands.empty()) return emit_commands(plan, args->emit_commands);
  return submit(*args, plan, bake);
}

}  // namespace

void add_cluster_command(CLI::App& app, Context& ctx) {
  auto* cluster = app.add_subcommand("cluster", "run a sharded bake on a cluster");
  cluster->require_subcommand(1);
  auto* slurm = cluster->add_subcommand(
      "slurm",
      "submit a sharded bake to Slurm: --shards N [--wait] [--emit-commands FILE] [--work DIR] [--keep-parts] "
      "[sbatch options] -- BAKE ARGS");
  slurm->prefix_command();
  slurm->allow_extras();
  slurm->callback([&ctx, slurm] { ctx.exit_code = run_cluster_slurm(slurm->remaining()); });
}

}  // namespace machtex::cli
