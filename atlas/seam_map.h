#pragma once
// The seam map: for every texel within a filter's reach outside a chart, where the
// surface continues: the texel coordinates on the other side of the chart border's 3D edge in
// the neighbouring chart, and the rotation between the two charts' texel axes. With it a filter
// over texel neighbourhoods continues across chart borders as it would on the surface
// (runtime/seam_filter.h). Works on any UV layout (generated or the mesh's own).
//
// Construction, per chart A:
//   1. charts are the components of triangles joined by edges whose two sides have the same uv at
//      both (welded) endpoints; a border edge of A is one whose 3D neighbour lies in another chart
//      or meets it with different uvs (a seam), or has no neighbour (an open boundary);
//   2. crossing texels: texel positions not in A (possibly beyond the atlas's edge) whose centre
//      lies within `radius` texels of A's texel centres (exact Euclidean distance);
//   3. each crossing is mapped across the border edge of A nearest to it, by the similarity that
//      takes the edge's texel coordinates in A onto its coordinates in the neighbouring chart B
//      (rotation, uniform scale, translation; a mirrored B is handled by a reflection);
//   4. crossings across open boundaries are left out (the surface ends there). A target may fall
//      beyond B's own border, near a vertex where more charts meet: readers then continue through
//      B's crossings (runtime/seam_filter.h), which composes the two crossings.

#include <cstdint>
#include <vector>

#include "atlas/atlas.h"
#include "runtime/asset.h"
#include "runtime/status.h"

namespace machtex {

struct SeamMapOptions {
  float radius = 6.f;  // texels: covers a Gaussian of sigma 2 texels to 3 sigma
};

struct SeamMapData {
  std::vector<uint32_t> triangle_chart;  // chart id per atlas mesh triangle
  std::vector<uint32_t> texel_chart;     // chart id per atlas texel sample (Atlas::texels order)
  std::vector<SeamCrossing> crossings;         // sorted by (chart, y, x)
  uint32_t chart_count = 0;
  float radius = 0;
  size_t seam_edges = 0;                 // border edges with a neighbour across
  size_t boundary_edges = 0;             // border edges without (open boundary)
};

// `height` is the whole texel grid's height (all pages).
SeamMapData build_seam_map(const Mesh& mesh, int width, int height,
                           const std::vector<TexelSample>& texels, const SeamMapOptions& options = {});

}  // namespace machtex
