#pragma once
// OpenVDB volumes as proxies: meshing a level set or fog grid from a .vdb file, and the repair
// route for messy meshes (mesh -> signed-distance level set -> optional morphological close and
// smoothing -> a watertight, manifold mesh). Grids stay sparse (narrow bands), so memory
// follows the surface area, not the bounding volume. OpenVDB types stay in geometry/*.cpp.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

struct VolumeMeshOptions {
  std::string grid;          // grid name; empty = the file's only float grid, or its first
                             // level set when it has several
  std::optional<float> iso;  // iso value in the grid's units; required for a fog (density)
                             // grid; a level set defaults to 0
  float adaptivity = 0.f;    // volumeToMesh adaptivity in [0, 1]; 0 = uniform triangles
};

struct VolumeReport {
  std::string grid;          // the grid meshed
  bool level_set = false;    // grid class: level set (true) or fog / unknown (false)
  float iso = 0.f;
  double voxel_size = 0;     // metres (the grid's uniform scale)
  size_t active_voxels = 0;
  size_t triangles = 0;
  double seconds = 0;
};

// Reads `path` (.vdb) and meshes the chosen grid (quads split into triangles, outward facing,
// counter-clockwise from outside). Errors: a missing or unreadable file, no such grid (listing
// the grids there are), a grid that is not float-valued, a fog grid without `iso`, an empty
// grid, or an iso value at which the grid has no surface.
Result<Mesh> mesh_volume_file(const std::string& path, const VolumeMeshOptions& options,
                              VolumeReport* report = nullptr);

struct RemeshOptions {
  float voxel_size = 0.f;    // metres (> 0)
  float close_radius = 0.f;  // metres: morphological close (dilate, then erode) that fills gaps
                             // and holes narrower than about twice this; 0 = none
  int smooth_iterations = 0; // mean-curvature smoothing passes of the level set; 0 = none
  float adaptivity = 0.f;    // volumeToMesh adaptivity in [0, 1]
  size_t max_voxels = 200'000'000;  // narrow-band voxel budget (about 20 bytes each while
                                    // building), estimated from the surface area /
                                    // voxel_size^2 before anything is allocated; 0 = no limit
};

struct RemeshReport {
  size_t input_triangles = 0;
  size_t triangles = 0;
  size_t active_voxels = 0;
  double seconds = 0;
};

// The watertight, manifold surface of `mesh`'s level set at `voxel_size`. A closed input (every
// edge in two triangles once positions are welded and duplicates dropped) gets its signed
// distance; any other input the unsigned distance shell around it (about one voxel thick on
// each side), whose enclosed cavities are filled, so that a closed-off box comes back solid.
// Holes narrower than about 2 * close_radius are closed first. Degenerate, non-finite and
// duplicated triangles are ignored. Errors: voxel size not > 0, no usable triangle, a grid that
// would exceed `max_voxels` (the message suggests a voxel size), a result with no surface.
Result<Mesh> remesh(const Mesh& mesh, const RemeshOptions& options, RemeshReport* report = nullptr);

// A voxel the surface passes through, for a volumetric texture space (runtime/ASSET_FORMAT.md
// "Volume assets"): voxel (i, j, k) of a grid of voxel_size is the cube centred on
// voxel_size * (i, j, k), side voxel_size (half-open: [c - s/2, c + s/2) per axis).
struct SurfaceVoxel {
  int32_t x = 0, y = 0, z = 0;
  uint32_t triangle = 0;  // the mesh triangle that holds `point` (surface_voxels; 0 from a level set)
  glm::vec3 point{0};     // the surface point nearest the voxel's centre, world metres (in the voxel)
  glm::vec3 normal{0};    // a level set's unit gradient at `point` (level_set_surface_voxels); zero
                          // from a mesh, whose triangle gives the normal
};

// The voxels of `mesh`'s surface at `voxel_size`: those that hold the point of the surface nearest
// their centre (a thin layer over the surface: of a plane with unit normal n, the voxels whose
// centre lies within voxel_size / (2 max_k |n_k|) of it, one or two per column along its dominant
// axis; 1.19 per voxel_size^2 of a sphere's area), from OpenVDB's mesh-to-volume and its
// closest-primitive grid. Open and closed meshes alike; degenerate and non-finite triangles are ignored. Ascending by
// (z, y, x). Errors: voxel size not > 0, no usable triangle, more than about `max_voxels` voxels
// (estimated from the surface area before anything is allocated; the message names a voxel size
// that fits).
Result<std::vector<SurfaceVoxel>> surface_voxels(const Mesh& mesh, float voxel_size,
                                                 size_t max_voxels = 200'000'000);

// The same voxels of a level set's zero crossing, read from the grid of `path` that
// mesh_volume_file would mesh (options.grid; iso and adaptivity unused), with no mesh: voxel
// (i, j, k) is kept when the surface point nearest its centre c, found by two Newton steps
// p <- p - phi(p) grad phi(p) / |grad phi(p)|^2 from c (phi trilinear in the grid, its gradient by
// central differences half a grid voxel apart), lies in the voxel; the voxel's normal is the unit
// gradient at p. Ascending by (z, y, x). Errors: a missing or unreadable file or grid (as
// mesh_volume_file), a grid that is not a level set, non-uniform grid voxels, voxel_size not > 0,
// a narrow band thinner than a voxel of `voxel_size` (the message names the widest voxel size the
// band holds), more than about `max_voxels` voxels, no voxel at all.
Result<std::vector<SurfaceVoxel>> level_set_surface_voxels(const std::string& path, const VolumeMeshOptions& options,
                                                           float voxel_size, size_t max_voxels = 200'000'000);

// Writes `mesh`'s signed-distance level set at `voxel_size` to `path` (.vdb; grid name
// `grid`), for tests and for hulls saved as volumes.
Status write_level_set(const std::string& path, const Mesh& mesh, float voxel_size,
                       const std::string& grid = "surface");

}  // namespace machtex
