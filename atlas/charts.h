#pragma once
// The automatic atlas's stages and the plain data between them (issue 3):
//
//   clean_mesh        weld positions, drop degenerate triangles (counted), adjacency over welded
//                     edges that keeps non-manifold edges (every pair of faces on an edge)
//   segment_charts    charts that prefer planar regions and compact, straight-bordered shapes
//   parameterize      per chart: orthographic projection where nearly isometric, LSCM elsewhere;
//                     every chart checked (no flipped triangle, no self-overlap) and split and
//                     redone when it fails
//   pack_charts       rotations for a tight fit, a gutter of >= padding texels, several pages
//                     when one would exceed max_size
//
// Units: chart coordinates are metres on the surface. Orientation: a triangle that is
// counter-clockwise seen from its front has positive signed area in chart coordinates (s, t)
// (s right, t up); the packer maps t to atlas rows growing downward, so atlas images show the
// surface as seen from the front, not mirrored.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

// ---------------------------------------------------------------------------------------------
// Cleaning and adjacency

struct CleanReport {
  size_t input_triangles = 0;
  size_t degenerate_triangles = 0;   // zero area or repeated vertex: dropped
  size_t welded_vertices = 0;        // distinct positions after welding
  size_t non_manifold_edges = 0;     // edges shared by more than two triangles
  size_t boundary_edges = 0;         // edges of one triangle
};

// A mesh ready for charting: the input's usable triangles over welded positions.
struct CleanMesh {
  Mesh mesh;                            // triangles kept, indices into welded positions
  std::vector<uint32_t> source_triangle;  // per kept triangle: its index in the input mesh
  // Per kept triangle and corner k (edge k = corner k -> corner k+1): the triangles sharing that
  // welded edge, flattened: edge_neighbours[edge_offsets[3t+k] .. edge_offsets[3t+k+1]).
  std::vector<uint32_t> edge_offsets;
  std::vector<uint32_t> edge_neighbours;
  CleanReport report;
};

// Errors only when no usable triangle remains.
Result<CleanMesh> clean_mesh(const Mesh& input);

// ---------------------------------------------------------------------------------------------
// Segmentation

struct SegmentOptions {
  float max_normal_deviation = 40.f;  // degrees: a chart's triangles stay within this angle of
                                      // its average normal
  float normal_weight = 2.f;          // cost weights (xatlas / D-Charts style)
  float roundness_weight = 0.01f;
  float straightness_weight = 6.f;
  float max_cost = 2.f;               // a triangle costlier than this starts a new chart
  int max_iterations = 1;             // re-seeding iterations (Lloyd-like); 1 = grow once
};

// Chart id per kept triangle (0 .. chart_count-1), charts edge-connected.
std::vector<uint32_t> segment_charts(const CleanMesh& mesh, const SegmentOptions& options,
                                     uint32_t* chart_count);

// ---------------------------------------------------------------------------------------------
// Parameterisation

struct Chart {
  std::vector<uint32_t> triangles;  // kept triangles (CleanMesh::mesh)
  std::vector<glm::vec2> uv;        // 3 per triangle, corner order, chart coordinates in metres
  bool conformal = false;           // LSCM (true) or orthographic projection (false)
};

struct ParameterizeOptions {
  float orthographic_max_deviation = 10.f;  // degrees: charts whose normals all stay within this
                                            // of the average are projected orthographically
};

struct ParameterizeReport {
  size_t charts = 0;
  size_t orthographic = 0;
  size_t conformal = 0;
  size_t splits = 0;  // charts that failed validation and were split and redone
};

// Every returned chart is valid: no flipped (non-positive area) triangle with surface area, no
// two triangles of a chart overlapping.
Result<std::vector<Chart>> parameterize_charts(const CleanMesh& mesh,
                                               const std::vector<uint32_t>& chart_of_triangle,
                                               uint32_t chart_count,
                                               const ParameterizeOptions& options,
                                               ParameterizeReport* report = nullptr);

// ---------------------------------------------------------------------------------------------
// Packing

struct PackOptions {
  float texel_size = 0;  // metres per texel; 0 = derive from `resolution`
  int resolution = 0;    // target atlas side in texels when texel_size is 0
  int padding = 2;       // texels of gutter between charts, at least
  int max_size = 4096;   // texels per page side; more charts go to further pages
  bool rotate = true;    // try rotations for a tight fit
};

struct ChartPlacement {
  uint32_t page = 0;
  // texel = offset + M * (s, t) / texel_size, M a rotation (possibly composed with the t-flip
  // described above): texel coordinates of the chart's uv.
  glm::vec2 offset{0};
  glm::mat2 transform{1};
};

struct PackedAtlas {
  int width = 0, height = 0;  // per page, texels
  int pages = 0;
  float texel_size = 0;       // metres per texel used
  std::vector<ChartPlacement> placements;  // per chart
};

Result<PackedAtlas> pack_charts(const std::vector<Chart>& charts, const PackOptions& options,
                                const ProgressFn& progress = {});

}  // namespace machtex
