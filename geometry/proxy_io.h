#pragma once
// Every kind of proxy a user may bring, loaded as the plain triangle mesh the rest of the
// pipeline takes: mesh files (geometry/mesh_io.h: OBJ, PLY, OFF, STL, OM), subdivision
// cages refined by OpenSubdiv (geometry/subdiv.h), OpenVDB volumes meshed at an iso value
// (geometry/volume.h; also a visual hull saved by `machtex hull` as .vdb), and, for messy
// meshes, the level-set repair route (remesh). What was repaired is said in one warning.

#include <optional>
#include <string>

#include "geometry/mesh.h"
#include "geometry/subdiv.h"
#include "geometry/volume.h"
#include "runtime/status.h"

namespace machtex {

struct ProxyOptions {
  // Subdivision: when set, the file is a polygon cage (OBJ) refined by this scheme.
  std::optional<SubdivScheme> subdiv;
  int subdiv_level = 2;            // uniform refinement levels
  float crease_angle = 0.f;        // degrees; 0 = the cage's crease tags only
  // Volumes (.vdb).
  VolumeMeshOptions volume;        // grid name, iso value, adaptivity
  // Repair: when remesh.voxel_size > 0, the loaded mesh (any kind) is replaced by its
  // watertight, manifold level-set remesh.
  RemeshOptions remesh;
};

struct ProxyReport {
  std::string kind;      // "mesh", "subdivision", "volume", plus "+remesh"
  std::string summary;   // one line: what was read, made and repaired
  size_t triangles = 0;
  double seconds = 0;
  double voxel_size = 0;   // a .vdb volume's grid voxel, metres
  bool level_set = false;  // a .vdb level set, not remeshed: its surface voxels can come from the
                           // grid itself (geometry/volume.h level_set_surface_voxels)
};

// Errors (one message naming the file): a missing file, an unknown format, options that do not
// fit the file kind (--subdiv on a volume), whatever the loader rejects, a result with no
// triangles or only zero-area ones.
Result<Mesh> load_proxy(const std::string& path, const ProxyOptions& options = {},
                        ProxyReport* report = nullptr);

}  // namespace machtex
