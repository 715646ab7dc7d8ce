// Fuzz target: Middlebury multi-view stereo `*_par.txt` (bake/cameras/import.h,
// read_middlebury_cameras), on the text of a whole file.

#include <cstdint>

#include "bake/cameras/import.h"
#include "tests/fuzz/camera_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace machtex;
  if (fuzz::names_system_files(data, size)) return 0;
  fuzz::camera_folder();
  const std::string path = fuzz::ScratchFolder::write(
      "fuzz_par.txt", std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::check_cameras(read_middlebury_cameras(path));
  return 0;
}
