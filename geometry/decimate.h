#pragma once
// Fewer triangles of the same surface, for the meshes a volume asset plays on (a level of detail
// of the proxy, `machtex mesh --decimate`): quadric-error edge collapses (Garland and Heckbert
// 1997) through OpenMesh's Decimater. OpenMesh types stay in geometry/decimate.cpp.

#include <cstddef>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

struct DecimateReport {
  size_t input_triangles = 0;
  size_t triangles = 0;
  size_t skipped_faces = 0;  // faces OpenMesh could not add (non-manifold, degenerate), left out
  double seconds = 0;
};

// `mesh` collapsed to about `fraction` of its triangles (0 < fraction <= 1), its vertices welded
// by exact position first so that collapses see the connectivity (split uv seams do not stop
// them). Positions only: uvs, normals and materials are dropped (a volume asset reads none).
// Border edges may collapse along the border. Errors: a fraction outside (0, 1], no triangle
// that OpenMesh can take.
Result<Mesh> decimate(const Mesh& mesh, double fraction, DecimateReport* report = nullptr);

}  // namespace machtex
