#include "geometry/mesh.h"

#include <cmath>

namespace machtex {

glm::vec3 Mesh::face_normal(size_t t) const {
  const glm::vec3 a = vertex(t, 0), b = vertex(t, 1), c = vertex(t, 2);
  return glm::cross(b - a, c - a);
}

Status validate(const Mesh& m, const std::string& what) {
  if (m.indices.size() % 3 != 0) return Status::error(what + ": index count is not a multiple of 3");
  if (!m.normals.empty() && m.normals.size() != m.positions.size())
    return Status::error(what + ": normal count differs from the vertex count");
  if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
    return Status::error(what + ": uv count differs from the vertex count");
  if (!m.materials.empty() && m.materials.size() != m.triangle_count())
    return Status::error(what + ": material count differs from the triangle count");
  for (size_t i = 0; i < m.indices.size(); ++i)
    if (m.indices[i] >= m.positions.size())
      return Status::error(what + ": index " + std::to_string(i) + " is out of range");
  for (const glm::vec3& p : m.positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return Status::error(what + ": a vertex position is not finite");
  for (const glm::vec2& t : m.uvs)
    if (!std::isfinite(t.x) || !std::isfinite(t.y)) return Status::error(what + ": a uv is not finite");
  return Status::ok();
}

Bounds3 bounds(const Mesh& m) {
  Bounds3 b;
  for (const glm::vec3& p : m.positions) b.add(p);
  return b;
}

void append(Mesh* mesh, const Mesh& o) {
  const uint32_t base = uint32_t(mesh->positions.size());
  const size_t old_tris = mesh->triangle_count();
  const bool normals = (mesh->positions.empty() || mesh->has_normals()) && o.has_normals();
  const bool uvs = (mesh->positions.empty() || mesh->has_uvs()) && o.has_uvs();
  const bool materials = (old_tris == 0 || mesh->materials.size() == old_tris) &&
                         o.materials.size() == o.triangle_count();
  mesh->positions.insert(mesh->positions.end(), o.positions.begin(), o.positions.end());
  if (normals) mesh->normals.insert(mesh->normals.end(), o.normals.begin(), o.normals.end());
  else mesh->normals.clear();
  if (uvs) mesh->uvs.insert(mesh->uvs.end(), o.uvs.begin(), o.uvs.end());
  else mesh->uvs.clear();
  for (uint32_t i : o.indices) mesh->indices.push_back(base + i);
  if (materials) mesh->materials.insert(mesh->materials.end(), o.materials.begin(), o.materials.end());
  else mesh->materials.clear();
}

}  // namespace machtex
