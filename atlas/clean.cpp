// Cleaning for the automatic atlas: weld exactly equal positions, drop triangles that
// have no area (or refer to nothing), and build an edge adjacency that keeps non-manifold edges,
// so that charting never depends on the input being a manifold.

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <utility>

#include "atlas/charts.h"
#include "atlas/detail/orient2d.h"

namespace machtex {

namespace {

inline bool finite(const glm::vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Zero area exactly: the three corners are collinear in 3D iff all three axis projections of the
// triangle have zero signed area.
bool exactly_collinear(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  using detail::orient2d_sign;
  return orient2d_sign(a.y, a.z, b.y, b.z, c.y, c.z) == 0 &&
         orient2d_sign(a.z, a.x, b.z, b.x, c.z, c.x) == 0 &&
         orient2d_sign(a.x, a.y, b.x, b.y, c.x, c.y) == 0;
}

// A triangle whose height over its longest edge underflows single precision cannot be laid out
// in float chart coordinates with positive area: it counts as zero area too.
bool height_underflows(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 da(a), db(b), dc(c);
  const double twice_area = glm::length(glm::cross(db - da, dc - da));
  const double longest = std::max({glm::length(db - da), glm::length(dc - db), glm::length(da - dc)});
  const float height = float(twice_area / longest);
  return !(height > 0) || !std::isfinite(height);
}

constexpr uint32_t kNone = UINT32_MAX;

// Weld: per vertex, the lowest index of the vertices at its position (kNone for a non-finite
// one). Vertices are sorted by position (-0 as +0), ties by index, so equal positions form runs
// and the result does not depend on the sort's internals.
std::vector<uint32_t> weld_representatives(const std::vector<glm::vec3>& positions) {
  const size_t vertex_count = positions.size();
  auto key_of = [&](uint32_t v) {
    glm::vec3 p = positions[v];
    for (int k = 0; k < 3; ++k)
      if (p[k] == 0) p[k] = 0;  // -0 -> +0
    return p;
  };
  std::vector<uint32_t> order;
  order.reserve(vertex_count);
  for (uint32_t v = 0; v < vertex_count; ++v)
    if (finite(positions[v])) order.push_back(v);
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const glm::vec3 pa = key_of(a), pb = key_of(b);
    if (pa.x != pb.x) return pa.x < pb.x;
    if (pa.y != pb.y) return pa.y < pb.y;
    if (pa.z != pb.z) return pa.z < pb.z;
    return a < b;
  });
  std::vector<uint32_t> representative(vertex_count, kNone);
  for (size_t i = 0; i < order.size();) {
    size_t j = i + 1;
    while (j < order.size() && key_of(order[j]) == key_of(order[i])) ++j;
    for (size_t k = i; k < j; ++k) representative[order[k]] = order[i];
    i = j;
  }
  return representative;
}

// The triangles of `input` over welded vertices (numbered in order of first use) into out->mesh
// and out->source_triangle, counting the invalid and degenerate ones left out.
void keep_usable_triangles(const Mesh& input, const std::vector<uint32_t>& representative, CleanMesh* out) {
  const size_t tri_count = input.triangle_count(), vertex_count = input.positions.size();
  CleanReport& report = out->report;
  const bool materials = input.materials.size() == tri_count;
  std::vector<uint32_t> welded_id(vertex_count, kNone);
  for (size_t t = 0; t < tri_count; ++t) {
    uint32_t r[3];
    bool valid = true;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = input.indices[3 * t + k];
      r[k] = v < vertex_count ? representative[v] : kNone;
      valid &= r[k] != kNone;
    }
    if (!valid) {
      ++report.invalid_triangles;
      continue;
    }
    const glm::vec3 &a = input.positions[r[0]], &b = input.positions[r[1]], &c = input.positions[r[2]];
    if (r[0] == r[1] || r[1] == r[2] || r[2] == r[0] || exactly_collinear(a, b, c) ||
        height_underflows(a, b, c)) {
      ++report.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      uint32_t& id = welded_id[r[k]];
      if (id == kNone) {
        id = uint32_t(out->mesh.positions.size());
        out->mesh.positions.push_back(input.positions[r[k]]);
      }
      out->mesh.indices.push_back(id);
    }
    out->source_triangle.push_back(uint32_t(t));
    if (materials) out->mesh.materials.push_back(input.materials[t]);
  }
}

// Triangles on the vertex triple of an earlier one, either winding.
size_t count_duplicates(const std::vector<uint32_t>& idx) {
  const size_t kept = idx.size() / 3;
  std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> triples(kept);
  for (size_t t = 0; t < kept; ++t) {
    std::array<uint32_t, 3> v{idx[3 * t], idx[3 * t + 1], idx[3 * t + 2]};
    std::sort(v.begin(), v.end());
    triples[t] = {v, uint32_t(t)};
  }
  tbb::parallel_sort(triples.begin(), triples.end());
  size_t duplicates = 0;
  for (size_t i = 1; i < kept; ++i) duplicates += triples[i].first == triples[i - 1].first;
  return duplicates;
}

// Edge adjacency: every corner edge keyed by its sorted welded endpoints, sorted so that the
// corners of one edge form a run (key, then corner, so the order is unique); the CSR lists of
// out->edge_offsets / edge_neighbours, and the boundary and non-manifold edges counted.
void edge_adjacency(CleanMesh* out) {
  const std::vector<uint32_t>& idx = out->mesh.indices;
  const size_t kept = idx.size() / 3;
  CleanReport& report = out->report;
  std::vector<std::pair<uint64_t, uint32_t>> edges(3 * kept);
  for (size_t t = 0; t < kept; ++t)
    for (int k = 0; k < 3; ++k) {
      uint64_t a = idx[3 * t + k], b = idx[3 * t + (k + 1) % 3];
      if (a > b) std::swap(a, b);
      edges[3 * t + k] = {(a << 32) | b, uint32_t(3 * t + k)};
    }
  tbb::parallel_sort(edges.begin(), edges.end());
  std::vector<uint32_t> count(3 * kept, 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    const size_t fan = j - i;
    if (fan == 1) ++report.boundary_edges;
    if (fan > 2) ++report.non_manifold_edges;
    if (fan > 1 && fan <= kMaxEdgeFan)
      for (size_t k = i; k < j; ++k) count[edges[k].second] = uint32_t(fan - 1);
    i = j;
  }
  out->edge_offsets.assign(3 * kept + 1, 0);
  for (size_t c = 0; c < 3 * kept; ++c) out->edge_offsets[c + 1] = out->edge_offsets[c] + count[c];
  out->edge_neighbours.resize(out->edge_offsets.back());
  std::vector<uint32_t> fill(out->edge_offsets.begin(), out->edge_offsets.end() - 1);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i > 1 && j - i <= kMaxEdgeFan)
      for (size_t a = i; a < j; ++a)
        for (size_t b = i; b < j; ++b)
          if (a != b) out->edge_neighbours[fill[edges[a].second]++] = edges[b].second / 3;
    i = j;
  }
}

}  // namespace

Result<CleanMesh> clean_mesh(const Mesh& input) {
  const size_t tri_count = input.triangle_count();
  if (tri_count == 0) return Status::error("clean: the mesh has no triangles");
  if (tri_count >= size_t(UINT32_MAX) / 3)
    return Status::error("clean: the mesh has too many triangles (" + std::to_string(tri_count) + ")");

  CleanMesh out;
  CleanReport& report = out.report;
  report.input_triangles = tri_count;
  keep_usable_triangles(input, weld_representatives(input.positions), &out);
  if (out.source_triangle.empty()) {
    std::string why;
    if (report.invalid_triangles == tri_count)
      why = "every triangle refers to a missing or non-finite vertex";
    else if (report.invalid_triangles == 0)
      why = "every triangle is degenerate (zero area or a repeated vertex)";
    else
      why = "every triangle is degenerate (" + std::to_string(report.degenerate_triangles) +
            ") or refers to a missing or non-finite vertex (" +
            std::to_string(report.invalid_triangles) + ")";
    return Status::error("clean: no usable triangle among " + std::to_string(tri_count) + ": " + why);
  }
  report.welded_vertices = out.mesh.positions.size();
  report.duplicate_triangles = count_duplicates(out.mesh.indices);
  edge_adjacency(&out);
  return out;
}

}  // namespace machtex
