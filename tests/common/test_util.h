#pragma once
// Helpers shared by the test suites: scratch folders, running the command-line tools.

#include <string>

namespace machtex::test {

// A fresh, empty folder under the build tree for this test (named after the running test).
std::string scratch_dir();

struct CommandResult {
  int exit_code = 0;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs a shell command line, capturing stdout and stderr.
CommandResult run_command(const std::string& command_line);

// Path of the shared data folder, or "" when it is absent (tests then skip with a message).
std::string shared_data();

}  // namespace machtex::test
