#include "geometry/mesh.h"

#include <cmath>
#include <map>
#include <tuple>

#include "runtime/check.h"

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

Mesh refine_uniform(const Mesh& mesh, int cuts) {
  MACHTEX_CHECK_GE(cuts, 1);
  Mesh out;
  const bool normals = mesh.has_normals(), uvs = mesh.has_uvs();
  const bool materials = mesh.materials.size() == mesh.triangle_count() && !mesh.materials.empty();
  // A new vertex on an edge is keyed by the edge's vertices (lower first) and its step from the
  // lower one, and interpolated from that end: both triangles of the edge make the same one.
  std::map<std::tuple<uint32_t, uint32_t, int>, uint32_t> on_edge;
  auto add = [&](uint32_t a, uint32_t b, uint32_t c, float wa, float wb, float wc) {
    out.positions.push_back(wa * mesh.positions[a] + wb * mesh.positions[b] + wc * mesh.positions[c]);
    if (normals) out.normals.push_back(wa * mesh.normals[a] + wb * mesh.normals[b] + wc * mesh.normals[c]);
    if (uvs) out.uvs.push_back(wa * mesh.uvs[a] + wb * mesh.uvs[b] + wc * mesh.uvs[c]);
    return uint32_t(out.positions.size() - 1);
  };
  auto edge_vertex = [&](uint32_t a, uint32_t b, int step) {  // `step` of `cuts` from a toward b
    if (step == 0) b = a;
    if (step == cuts) a = b, step = 0;
    if (a > b) std::swap(a, b), step = cuts - step;
    auto [it, inserted] = on_edge.try_emplace({a, b, step}, 0u);
    if (inserted) {
      const float t = float(step) / float(cuts);
      it->second = a == b ? add(a, a, a, 1.f, 0.f, 0.f) : add(a, b, b, 1.f - t, t, 0.f);
    }
    return it->second;
  };
  std::vector<uint32_t> grid;  // (i, j): i steps toward b, j toward c, i + j <= cuts
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
    grid.assign(size_t(cuts + 1) * size_t(cuts + 1), 0u);
    auto at = [&](int i, int j) -> uint32_t& { return grid[size_t(j) * size_t(cuts + 1) + size_t(i)]; };
    for (int j = 0; j <= cuts; ++j)
      for (int i = 0; i + j <= cuts; ++i) {
        if (j == 0) at(i, j) = edge_vertex(a, b, i);
        else if (i == 0) at(i, j) = edge_vertex(a, c, j);
        else if (i + j == cuts) at(i, j) = edge_vertex(b, c, j);
        else at(i, j) = add(a, b, c, float(cuts - i - j) / float(cuts), float(i) / float(cuts), float(j) / float(cuts));
      }
    for (int j = 0; j < cuts; ++j)
      for (int i = 0; i + j < cuts; ++i) {
        for (uint32_t v : {at(i, j), at(i + 1, j), at(i, j + 1)}) out.indices.push_back(v);
        if (materials) out.materials.push_back(mesh.materials[t]);
        if (i + j + 1 < cuts) {
          for (uint32_t v : {at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}) out.indices.push_back(v);
          if (materials) out.materials.push_back(mesh.materials[t]);
        }
      }
  }
  if (normals)
    for (glm::vec3& n : out.normals)
      if (const float l = glm::length(n); l > 0.f) n /= l;
  return out;
}

}  // namespace machtex
