#include "common/facade_capture.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/test_util.h"

namespace machtex::test {

namespace fs = std::filesystem;

FacadeCapture facade_capture(const std::string& tool, const std::string& dir) {
  FacadeCapture f;
  f.dir = dir;
  f.proxy = dir + "/facade/proxy.obj";
  f.cameras = dir + "/facade/cameras.json";
  f.local = dir + "/local.mtex";
  f.local_off = dir + "/local-off.mtex";
  const std::string tool_stamp = std::to_string(fs::last_write_time(tool).time_since_epoch().count()) + " " +
                                 std::to_string(fs::file_size(tool));
  fs::create_directories(fs::path(dir).parent_path());
  const int lock = ::open((dir + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (lock < 0) {
    ADD_FAILURE() << dir << ".lock: cannot open";
    return f;
  }
  ::flock(lock, LOCK_EX);
  std::string stamp;
  {
    std::ifstream in(dir + "/tool-stamp");
    std::getline(in, stamp);
  }
  if (stamp != tool_stamp) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    bool ok = true;
    for (const std::string& cmd :
         {tool + " capture --scene facade --out " + dir +
              "/facade --photos 8 --frames 1 --photo-size 200x150 --frame-size 32x24 --spp 1",
          tool + " bake " + f.bake_args() + " --out " + f.local,
          tool + " bake " + f.bake_args() + " --exposure off --out " + f.local_off}) {
      const CommandResult r = run_command(cmd);
      if (r.exit_code != 0) {
        ADD_FAILURE() << cmd << ": " << r.err;
        ok = false;
        break;
      }
    }
    if (ok) std::ofstream(dir + "/tool-stamp") << tool_stamp << "\n";
  }
  ::close(lock);
  return f;
}

}  // namespace machtex::test
