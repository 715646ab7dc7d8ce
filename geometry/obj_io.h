#pragma once
// Wavefront OBJ, the proxy's first format: v, vt, vn and f (polygons fan-triangulated, negative
// indices, v/vt/vn combinations split into distinct vertices). OBJ's vt origin is bottom-left:
// v is flipped on the way in and out (docs/method.md "Conventions"). Other formats arrive with the OpenMesh
// importer (geometry/mesh_io.h, a later issue).

#include <string>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

struct ObjReadReport {
  size_t polygons = 0;           // faces read
  size_t triangles = 0;          // after triangulation
  size_t degenerate_faces = 0;   // faces with fewer than 3 vertices, skipped
};

Result<Mesh> read_obj(const std::string& path, ObjReadReport* report = nullptr);
Result<Mesh> parse_obj(const std::string& text, const std::string& name, ObjReadReport* report = nullptr);
Status write_obj(const std::string& path, const Mesh& mesh);

}  // namespace machtex
