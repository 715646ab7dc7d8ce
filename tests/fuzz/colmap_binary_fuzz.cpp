// Fuzz target: COLMAP binary models (bake/cameras/formats.h, read_colmap). The input is
// cameras.bin and images.bin, separated by fuzz::kFileSeparator.

#include <cstdint>

#include "bake/cameras/formats.h"
#include "tests/fuzz/camera_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace machtex;
  if (fuzz::names_system_files(data, size)) return 0;
  const std::string& folder = fuzz::camera_folder();
  const auto files = fuzz::split_files(data, size, 2);
  fuzz::ScratchFolder::write("cameras.bin", files[0]);
  fuzz::ScratchFolder::write("images.bin", files[1]);
  fuzz::check_cameras(read_colmap(folder));
  return 0;
}
