#pragma once
// The visual hull of silhouettes (Laurentini 1994): the region of space that projects inside the
// object's silhouette in every view that sees it, carved as a sparse OpenVDB grid and meshed.
// A view only carves what it sees: a point that projects outside a view's image is not carved by
// that view (the object may leave the frame), and a point that fewer than `min_views` views see
// is carved. OpenVDB types stay in geometry/visual_hull.cpp.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

// One view: its camera and its silhouette mask, camera.width x camera.height, row-major,
// 1 = object, 0 = background.
struct SilhouetteView {
  Camera camera;
  std::vector<uint8_t> inside;
};

struct HullOptions {
  int resolution = 256;   // voxels along the longest side of the carving box
  Bounds3 box;            // region to carve, metres; empty = found from the views (the
                          // intersection of their viewing cones, by a coarse pass)
  int min_views = 2;      // points seen by fewer views are carved away
  float adaptivity = 0.f; // volumeToMesh adaptivity of the hull mesh, [0, 1]
};

struct HullReport {
  Bounds3 box;              // the box carved
  double voxel_size = 0;    // metres
  size_t occupied_voxels = 0;
  size_t triangles = 0;
  double seconds = 0;
};

struct HullGrid;  // the carved level set (opaque; geometry/visual_hull.cpp)

struct VisualHull {
  Mesh mesh;  // closed, outward facing
  HullReport report;
  std::shared_ptr<const HullGrid> grid;
};

// Errors: no views, a mask whose size disagrees with its camera, an invalid camera, options out
// of range, silhouettes that carve everything away (naming that), a box no view sees.
Result<VisualHull> carve_visual_hull(const std::vector<SilhouetteView>& views, const HullOptions& options);

// Writes the hull's level set grid (named "hull") to a .vdb file that `mesh_volume_file` reads.
Status write_hull_vdb(const std::string& path, const VisualHull& hull);

}  // namespace machtex
