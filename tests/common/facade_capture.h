#pragma once
// The built-in façade, small (8 photos of 200x150), captured with `machtex capture` and baked
// locally (exposure equalised and not) as the reference for sharded bakes. Kept between test
// processes while the tool is the same build, and made under a lock so that concurrent tests
// share one.

#include <string>

namespace machtex::test {

struct FacadeCapture {
  std::string dir, proxy, cameras;
  std::string local, local_off;  // the unsharded bakes: --exposure auto, --exposure off
  std::string bake_args() const { return "--proxy " + proxy + " --cameras " + cameras; }
};
// In `dir` (under the build tree), made with the machtex executable `tool`. Fails the running test
// (gtest ADD_FAILURE) and returns what it has when a command fails.
FacadeCapture facade_capture(const std::string& tool, const std::string& dir);

}  // namespace machtex::test
