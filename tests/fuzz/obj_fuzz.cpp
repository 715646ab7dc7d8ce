// Fuzz target: Wavefront OBJ (geometry/obj_io.h, through read_mesh as the tools read it),
// on the bytes of a whole file.

#include <cstdint>

#include "tests/fuzz/mesh_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  machtex::fuzz::read_mesh_file("fuzz.obj", data, size);
  return 0;
}
