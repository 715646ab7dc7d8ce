#include "geometry/decimate.h"

// GCC 12 reports OpenMesh's property containers (Property.hh push_back of a default-constructed
// quadric) as maybe-uninitialized at -O3; a false positive in third-party code, silenced here only.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <chrono>
#include <cmath>
#include <map>
#include <tuple>
#include <vector>

#include "runtime/timing.h"

namespace machtex {

namespace {

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<>;

}  // namespace

Result<Mesh> decimate(const Mesh& mesh, double fraction, DecimateReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(fraction > 0.0 && fraction <= 1.0))
    return Status::error("decimate: the fraction of triangles to keep must be in (0, 1], not " + std::to_string(fraction));
  TriMesh tm;
  std::map<std::tuple<float, float, float>, TriMesh::VertexHandle> welded;
  std::vector<TriMesh::VertexHandle> handle(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    const auto key = std::make_tuple(p.x, p.y, p.z);
    auto it = welded.find(key);
    if (it == welded.end()) it = welded.emplace(key, tm.add_vertex(TriMesh::Point(p.x, p.y, p.z))).first;
    handle[i] = it->second;
  }
  DecimateReport rep;
  rep.input_triangles = mesh.triangle_count();
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const TriMesh::VertexHandle a = handle[mesh.indices[3 * t]], b = handle[mesh.indices[3 * t + 1]],
                                c = handle[mesh.indices[3 * t + 2]];
    if (a == b || b == c || a == c || !tm.add_face(a, b, c).is_valid()) ++rep.skipped_faces;
  }
  if (tm.n_faces() == 0)
    return Status::error("decimate: none of the " + std::to_string(mesh.triangle_count()) +
                         " triangles could be added (degenerate or non-manifold)");
  OpenMesh::Decimater::DecimaterT<TriMesh> decimater(tm);
  OpenMesh::Decimater::ModQuadricT<TriMesh>::Handle quadric;
  decimater.add(quadric);
  decimater.initialize();
  const size_t target = std::max<size_t>(1, size_t(std::llround(fraction * double(tm.n_faces()))));
  decimater.decimate_to_faces(0, target);
  tm.garbage_collection();
  Mesh out;
  out.positions.reserve(tm.n_vertices());
  for (const auto v : tm.vertices()) {
    const TriMesh::Point& p = tm.point(v);
    out.positions.push_back({p[0], p[1], p[2]});
  }
  out.indices.reserve(3 * tm.n_faces());
  for (const auto f : tm.faces())
    for (const auto v : tm.fv_range(f)) out.indices.push_back(uint32_t(v.idx()));
  rep.triangles = out.triangle_count();
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return out;
}

}  // namespace machtex
