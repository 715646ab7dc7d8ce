#pragma once
// The mesh a player draws instead of an asset's own (PlaybackOptions::mesh): a volume asset's
// voxels colour any mesh of its surface, so `machtex-play --mesh M` reads one from a Wavefront OBJ
// file here, with the standard library alone. Only positions and faces are read (polygons
// fan-triangulated, negative indices resolved); uvs and normals are not needed to draw a volume.
// `machtex render --mesh` reads every proxy format through geometry/mesh_io.h instead.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/rasterizer.h"
#include "runtime/status.h"

namespace machtex {

struct DrawMesh {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;  // 3 per triangle, each < positions.size()
  MeshView view() const { return {{positions.data(), positions.size()}, {}, {indices.data(), indices.size()}}; }
};

// Errors, one line naming the file: not named .obj, not readable, not an OBJ (the tokeniser's
// "name:line: what"), no vertices, no face with three corners.
Result<DrawMesh> parse_draw_mesh(const std::string& text, const std::string& name);
Result<DrawMesh> read_draw_mesh(const std::string& path);

}  // namespace machtex
