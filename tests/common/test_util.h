#pragma once
// Helpers shared by the test suites: scratch folders, running the command-line tools.

#include <string>
#include <vector>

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

// The OBJ files the mesh tests walk, generated first: generated_obj_meshes()
// (common/mesh_generators.h: the broken meshes, cube.obj, pavilion.obj) written into `dir`
// (created), then, when the shared data folder is present, every meshes/*.obj in it (the real
// gazebo.obj, cube.obj and broken meshes), by name. Paths; a test picks files by file name.
std::vector<std::string> mesh_files(const std::string& dir);

// Lines in `text` (newline characters).
int line_count(const std::string& text);

// A bad input to a command: non-zero exit, exactly one line on stderr containing `needle`, and
// neither `out` nor `also` (when given) nor any temporary file left in out's folder.
void expect_clean_failure(const CommandResult& result, const std::string& needle, const std::string& out,
                          const std::string& also = "");

}  // namespace machtex::test
