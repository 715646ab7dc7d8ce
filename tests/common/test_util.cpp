#include "common/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "common/mesh_generators.h"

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

std::vector<std::string> mesh_files(const std::string& dir) {
  fs::create_directories(dir);
  std::vector<std::string> paths;
  for (const auto& [name, text] : generated_obj_meshes()) {
    paths.push_back(dir + "/" + name);
    std::ofstream(paths.back(), std::ios::binary) << text;
  }
  const std::string data = shared_data();
  std::error_code ec;
  if (data.empty() || !fs::is_directory(data + "/meshes", ec)) return paths;
  std::vector<std::string> shared;
  for (const auto& entry : fs::directory_iterator(data + "/meshes"))
    if (entry.path().extension() == ".obj") shared.push_back(entry.path().string());
  std::sort(shared.begin(), shared.end());
  paths.insert(paths.end(), shared.begin(), shared.end());
  return paths;
}

int line_count(const std::string& text) { return int(std::count(text.begin(), text.end(), '\n')); }

void expect_clean_failure(const CommandResult& r, const std::string& needle, const std::string& out,
                          const std::string& also) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << out << " was left behind";
  if (!also.empty()) {
    EXPECT_FALSE(fs::exists(also)) << also << " was left behind";
  }
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path(), ec))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace machtex::test
