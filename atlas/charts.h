#pragma once
// The automatic atlas's stages and the plain data between them:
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
  size_t degenerate_triangles = 0;   // zero area (exactly collinear corners) or a repeated
                                     // vertex after welding: dropped
  size_t invalid_triangles = 0;      // an index out of range or a non-finite corner: dropped
  size_t duplicate_triangles = 0;    // kept triangles on the same three vertices as an earlier
                                     // kept one (either winding): kept, charted apart
  size_t welded_vertices = 0;        // distinct positions used by kept triangles
  size_t non_manifold_edges = 0;     // edges shared by more than two triangles
  size_t boundary_edges = 0;         // edges of one triangle
  size_t kept_triangles() const { return input_triangles - degenerate_triangles - invalid_triangles; }
};

// Edges shared by more triangles than this list no neighbours at all (a fin of hundreds of
// faces on one edge would otherwise make the adjacency quadratic); they count as non-manifold.
constexpr uint32_t kMaxEdgeFan = 32;

// A mesh ready for charting: the input's usable triangles over welded positions.
struct CleanMesh {
  Mesh mesh;                              // triangles kept (input order), indices into welded
                                          // positions (exactly equal positions are one vertex);
                                          // materials carried over, normals and UVs dropped
  std::vector<uint32_t> source_triangle;  // per kept triangle: its index in the input mesh
  // Per kept triangle and corner k (edge k = corner k -> corner k+1): the other triangles sharing
  // that welded edge (every one of them, so non-manifold edges keep all their pairs, up to
  // kMaxEdgeFan), flattened: edge_neighbours[edge_offsets[3t+k] .. edge_offsets[3t+k+1]).
  std::vector<uint32_t> edge_offsets;     // 3 * triangles + 1
  std::vector<uint32_t> edge_neighbours;
  CleanReport report;
};

// Never fails on a mesh with at least one usable triangle; errors (naming what was wrong) only
// when no usable triangle remains: no triangles, or all degenerate or invalid.
Result<CleanMesh> clean_mesh(const Mesh& input);

// ---------------------------------------------------------------------------------------------
// Segmentation

struct SegmentOptions {
  float max_normal_deviation = 40.f;  // degrees: a triangle joins a chart only within this angle
                                      // of the chart's area-weighted average normal (< 90);
                                      // normals are first smoothed over neighbours within it,
                                      // notch filling widens it by half, enclosed bumps to twice
  float normal_weight = 2.f;          // cost weights (xatlas / D-Charts style): 1 - n.N,
  float roundness_weight = 0.01f;     // growth of perimeter^2 / area,
  float straightness_weight = 6.f;    // a bonus for closing notches (<= 0),
  float compactness_weight = 0.5f;    // and D-Charts' pi d^2 / A beyond a round chart's rim
  float max_cost = 2.f;               // a triangle costlier than this starts a new chart
  int max_iterations = 3;             // growth rounds; after each, seeds move to their charts
                                      // most interior triangles (Lloyd-like); 1 = grow once
  double max_chart_area = 0;          // m^2 per chart; 0 = unlimited
  int max_chart_triangles = 0;        // triangles per chart; 0 = unlimited
};

// Chart id per kept triangle (0 .. chart_count-1). Every chart is edge-connected, a manifold
// (no edge carries three of its triangles), consistently oriented, and holds no two triangles on
// the same vertices. Deterministic; O(n log n).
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
  // A conformal chart whose area-weighted conformal distortion (sigma_max / sigma_min of the UV
  // Jacobian) or density spread (area-weighted standard deviation of log texel density) exceeds
  // these is split and redone, like one that fails validation. 0 = no limit.
  float max_chart_distortion = 1.08f;
  float max_chart_density_spread = 0.2f;
};

struct ParameterizeReport {
  size_t charts = 0;
  size_t orthographic = 0;     // including single-triangle charts (laid out isometrically)
  size_t conformal = 0;
  size_t splits = 0;           // charts that failed validation or the quality limits and were
                               // split and redone
  size_t single_triangle = 0;  // charts of one triangle
  // Over all returned charts, area-weighted (weights: surface area): mean sigma_max/sigma_min
  // and the standard deviation of log(sqrt(uv area / surface area)).
  double conformal_distortion = 1;
  double density_spread = 0;
};

// Every returned chart is valid: no flipped (non-positive area) triangle with surface area, no
// two triangles of a chart overlapping in their interiors, both decided exactly on the float
// chart coordinates. Each chart's uv area equals its surface area (texel density consistent
// across charts), its principal axis lies along s, its bounding box starts at (0, 0).
// Charts are processed in parallel (TBB); the result does not depend on the thread count.
// Charts are returned in chart-id order, a split chart's pieces in place of it. A chart given
// as not edge-connected is parameterised per connected piece. Errors on inconsistent input
// (sizes, ids out of range) or when a solver or allocation throws.
Result<std::vector<Chart>> parameterize_charts(const CleanMesh& mesh,
                                               const std::vector<uint32_t>& chart_of_triangle,
                                               uint32_t chart_count,
                                               const ParameterizeOptions& options,
                                               ParameterizeReport* report = nullptr);

// ---------------------------------------------------------------------------------------------
// Packing

// Each chart is turned to its minimum-area bounding rectangle (rotating calipers on its convex
// hull: Freeman & Shapira 1975, Toussaint 1983), rasterised conservatively into a bitmap at the
// texel size (every texel its triangles touch) and placed, largest first, at the first free
// position (top-most, then left-most) in either of two quarter turns, whichever reaches less far
// down, into page bitmaps that hold the placed charts dilated by `padding` texels (the bitmap
// packing of xatlas, after Lévy et al.'s "Tetris" packing in LSCM, SIGGRAPH 2002): texels of two
// different charts are always more than `padding` apart (Chebyshev distance), i.e. at least
// `padding` free texels lie between them. With a texel size, a few page widths are tried and the
// densest kept, and several pages are lowered until the charts fill them about evenly; with a
// resolution, the texel size is searched for by repeated passes (a few, at most 24).
struct PackOptions {
  float texel_size = 0;  // metres per texel; 0 = derive from `resolution`
  int resolution = 0;    // when texel_size is 0: one resolution x resolution page, at the
                         // smallest texel size (within 0.5%) that fits every chart; must not
                         // exceed max_size
  int padding = 2;       // texels of gutter between charts, at least (>= 0)
  int max_size = 4096;   // texels per page side (> 0); with a texel size, charts that do not fit
                         // one page go to further pages (a chart larger than a page is an error)
  bool rotate = true;    // minimum-area rectangle and quarter turns; false = the t flip only
};

struct ChartPlacement {
  uint32_t page = 0;
  // texel = offset + transform * (s, t) / texel_size: the chart's texel coordinates within its
  // page (continuous, x right, y down). transform is orthogonal with determinant -1: a rotation
  // composed with the t flip described above.
  glm::vec2 offset{0};
  glm::mat2 transform{1};
};

struct PackedAtlas {
  // Per page, texels: with a resolution, resolution x resolution; with a texel size, cropped to
  // the extent the charts use (every page the same size). With several pages every page keeps
  // `padding` free rows at its bottom, so the gutter holds when pages are stacked vertically.
  int width = 0, height = 0;
  int pages = 0;
  float texel_size = 0;       // metres per texel used
  std::vector<ChartPlacement> placements;  // per chart
};

// Errors (naming the option or the chart and the texel size) for invalid options, no charts, a
// chart larger than a page, more than 64 pages, charts that fit no resolution x resolution page,
// or cancellation through `progress` (stage "packing").
Result<PackedAtlas> pack_charts(const std::vector<Chart>& charts, const PackOptions& options,
                                const ProgressFn& progress = {});

}  // namespace machtex
