// Fuzz target: Bundler v0.3 (bake/cameras/formats.h, read_bundler). The input is bundle.out and
// its list.txt, separated by fuzz::kFileSeparator.

#include <cstdint>

#include "bake/cameras/formats.h"
#include "tests/fuzz/camera_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace machtex;
  if (fuzz::names_system_files(data, size)) return 0;
  fuzz::camera_folder();
  const auto files = fuzz::split_files(data, size, 2);
  const std::string bundle = fuzz::ScratchFolder::write("bundle.out", files[0]);
  const std::string list = fuzz::ScratchFolder::write("list.txt", files[1]);
  size_t skipped = 0;
  fuzz::check_cameras(read_bundler(bundle, list, &skipped));
  return 0;
}
