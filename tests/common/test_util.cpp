#include "common/test_util.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace machtex::test {

namespace fs = std::filesystem;

std::string scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (char& c : name)
    if (c == '/') c = '_';
  fs::path dir = fs::path(MACHTEX_BINARY_DIR) / "test-scratch" / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir.string();
}

CommandResult run_command(const std::string& command_line) {
  static int counter = 0;
  const fs::path base = fs::path(MACHTEX_BINARY_DIR) / "test-scratch";
  fs::create_directories(base);
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path out = base / ("cmd-" + tag + ".out"), err = base / ("cmd-" + tag + ".err");
  const std::string full = command_line + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return r;
}

std::string shared_data() {
  std::error_code ec;
  return fs::is_directory(MACHTEX_SHARED_DATA, ec) ? std::string(MACHTEX_SHARED_DATA) : std::string();
}

}  // namespace machtex::test
