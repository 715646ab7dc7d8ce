#pragma once
// Shared by the mesh file targets: one input is one file of the given name (the extension picks
// the reader, geometry/mesh_io.h), read with read_mesh.

#include <cstdint>
#include <string>
#include <string_view>

#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "runtime/check.h"
#include "tests/fuzz/fuzz_util.h"

namespace machtex::fuzz {

// What read_mesh promises: an error with a message, or a valid mesh with at least one triangle
// that its report describes.
inline void read_mesh_file(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path =
      ScratchFolder::write(name, std::string_view(reinterpret_cast<const char*>(data), size));
  MeshReadReport read_report;
  auto mesh = read_mesh(path, &read_report);
  fuzz::report(mesh.is_ok() ? read_report.summary() : mesh.message());
  if (!mesh.is_ok()) {
    MACHTEX_CHECK(!mesh.message().empty());
    return;
  }
  MACHTEX_CHECK(validate(*mesh, path).is_ok());
  MACHTEX_CHECK_GT(mesh->triangle_count(), size_t(0));
  MACHTEX_CHECK_EQ(read_report.triangles, mesh->triangle_count());
}

}  // namespace machtex::fuzz
