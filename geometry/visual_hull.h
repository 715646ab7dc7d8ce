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

// One view: its camera and its silhouette mask, camera.width x camera.height, row-major (row 0 at
// the top), nonzero = object, 0 = background. Pixel (x, y) covers [x, x + 1) x [y, y + 1) in the
// camera's image coordinates; a point is tested at its projection (lens distortion applied).
struct SilhouetteView {
  Camera camera;
  std::vector<uint8_t> inside;
};

struct HullOptions {
  int resolution = 256;   // voxels along the longest side of the carving box, [8, 4096]
  Bounds3 box;            // region to carve, metres; empty = found from the views: the bounds
                          // of what a conservative coarse carving keeps among the points that at
                          // least half of the views (and min_views) see, padded by the narrow
                          // band. (Since a view carves only inside its frame, two views whose
                          // cones meet far from the object, e.g. opposite cameras, keep spikes
                          // there that no third view sees; this box leaves them out.)
                          // A given box is carved as it is: a hull reaching its border is closed
                          // there (flat).
  int min_views = 2;      // points seen by fewer views are carved away; >= 1 and <= the view count
  float adaptivity = 0.f; // volumeToMesh adaptivity of the hull mesh, [0, 1]; 0 = uniform
};

struct HullReport {
  Bounds3 box;              // the box carved
  double voxel_size = 0;    // metres
  glm::ivec3 dims{0};       // voxels along x, y, z
  size_t occupied_voxels = 0;  // voxels whose centre lies inside the hull
  size_t triangles = 0;
  double seconds = 0;       // wall clock, all of carve_visual_hull
  double box_seconds = 0;   // of which: silhouette tables and the automatic box
  double carve_seconds = 0; //   the fine carving and the level set
  double mesh_seconds = 0;  //   volumeToMesh
};

// The carved level set (opaque; geometry/visual_hull.cpp): a narrow-band signed distance in
// metres, negative inside, 3 voxels either side of the surface, approximated as the smallest
// distance to a viewing cone across the rays of the views that see a point.
struct HullGrid;

struct VisualHull {
  Mesh mesh;  // closed, outward facing
  HullReport report;
  std::shared_ptr<const HullGrid> grid;
};

// Carves and meshes the hull; multi-threaded (TBB). Work and memory follow the hull's surface: the
// box is split into blocks tested whole against every silhouette's summed-area table, and only
// blocks straddling a silhouette border are evaluated voxel by voxel.
// Errors: no views, a mask whose size disagrees with its camera, an invalid camera, options out
// of range, silhouettes that carve everything away (naming that, and any empty silhouette), a
// box no view sees. OpenVDB's exceptions are turned into errors.
Result<VisualHull> carve_visual_hull(const std::vector<SilhouetteView>& views, const HullOptions& options);

// Writes the hull's level set grid (named "hull", class level set, world-space transform) to a
// .vdb file that `mesh_volume_file` reads; through a temporary file renamed into place.
Status write_hull_vdb(const std::string& path, const VisualHull& hull);

}  // namespace machtex
