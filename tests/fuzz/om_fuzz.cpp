// Fuzz target: OpenMesh's OM format (geometry/mesh_io.h: a structural pre-check, then OpenMesh),
// on the bytes of a whole file.

#include <cstdint>

#include "tests/fuzz/mesh_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  machtex::fuzz::read_mesh_file("fuzz.om", data, size);
  return 0;
}
