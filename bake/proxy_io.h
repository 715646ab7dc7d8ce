#pragma once
// Loading a proxy mesh by file type. Issue 2 reads OBJ; other formats (PLY, OFF, STL, OM,
// subdivision cages, volumes) arrive with the proxy issue.

#include <string>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

// Reads the proxy; errors for a missing file, an unknown format or a mesh with no triangles.
Result<Mesh> load_proxy(const std::string& path);

}  // namespace machtex
