#pragma once
// The proxy mesh: a plain indexed triangle mesh. It never refuses non-manifold input; loaders
// and repair passes report what they changed instead.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/status.h"

namespace machtex {

struct Mesh {
  std::vector<glm::vec3> positions;  // metres
  std::vector<glm::vec3> normals;    // per vertex, optional (empty or positions.size())
  std::vector<glm::vec2> uvs;        // per vertex, optional; origin top-left (docs/method.md "Conventions")
  std::vector<uint32_t> indices;     // 3 per triangle, counter-clockwise seen from the front
  std::vector<uint32_t> materials;   // per triangle, optional (procedural scenes)

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return indices.size() / 3; }
  bool has_uvs() const { return !uvs.empty() && uvs.size() == positions.size(); }
  bool has_normals() const { return !normals.empty() && normals.size() == positions.size(); }

  glm::vec3 vertex(size_t triangle, int corner) const {
    return positions[indices[3 * triangle + corner]];
  }
  // Unnormalised geometric normal (length = 2 * area) of a triangle.
  glm::vec3 face_normal(size_t triangle) const;
  float area(size_t triangle) const { return 0.5f * glm::length(face_normal(triangle)); }
};

// Sizes agree, indices in range, all values finite. The message names `what` (a file name).
Status validate(const Mesh& mesh, const std::string& what);

// Axis-aligned bounds of the positions.
struct Bounds3 {
  glm::vec3 min{1e30f};
  glm::vec3 max{-1e30f};
  void add(const glm::vec3& p) { min = glm::min(min, p); max = glm::max(max, p); }
  glm::vec3 extent() const { return max - min; }
  bool empty() const { return min.x > max.x; }
};
Bounds3 bounds(const Mesh& mesh);

// Appends `other` to `mesh` (indices shifted). Attributes present on one side only are dropped.
void append(Mesh* mesh, const Mesh& other);

// The same surface in finer triangles: each triangle's edges cut into `cuts` equal parts (cuts^2
// triangles each, same winding), positions, normals and uvs interpolated linearly, materials
// repeated. Triangles that share an edge's two vertices share its new vertices (the same
// positions bit for bit), so the result stays watertight where `mesh` is. cuts >= 1.
Mesh refine_uniform(const Mesh& mesh, int cuts);

}  // namespace machtex
