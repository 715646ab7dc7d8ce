// Fuzz target: NeRF / instant-ngp transforms.json (bake/cameras/formats.h,
// read_nerf_transforms), on the text of a whole file.

#include <cstdint>

#include "bake/cameras/formats.h"
#include "tests/fuzz/camera_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace machtex;
  if (fuzz::names_system_files(data, size)) return 0;
  fuzz::camera_folder();
  const std::string path = fuzz::ScratchFolder::write(
      "transforms.json", std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::check_cameras(read_nerf_transforms(path));
  return 0;
}
