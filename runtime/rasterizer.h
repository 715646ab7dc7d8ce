#pragma once
// A software rasteriser that draws the proxy mesh textured with a view's atlas texture:
// perspective-correct, bilinear, depth-tested, at the camera's resolution, with a coverage mask
// (and a mask of the pixels that show filled holes).
// Pinhole only (the camera's distortion is ignored: novel views are rendered undistorted).
//
// Conventions (docs/method.md "Conventions"): pixel (x, y) is sampled at its centre (x + 0.5, y + 0.5)
// in the camera's continuous image coordinates; atlas uv (0, 0) is the top-left corner of the
// atlas, texel (i, j) has its centre at ((i + 0.5) / W, (j + 0.5) / H). Triangles are drawn from
// both sides (no culling), clipped against z = near_plane in camera space (never dropped) and
// against a guard band far outside the image, snapped to 1/256 pixel and filled with the
// top-left rule, so two triangles sharing an edge cover each pixel along it exactly once.
// The depth test keeps the smallest camera-space z; on equal depth the earlier triangle wins.

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/voxel_index.h"

namespace machtex {

struct MeshView {
  Span<glm::vec3> positions;
  Span<glm::vec2> uvs;  // atlas uv, origin top-left (one per position; a volume's mesh may have none)
  Span<uint32_t> indices;
};
inline MeshView mesh_view(const AssetView& a) { return {a.positions, a.uvs, a.indices}; }

struct RenderOptions {
  glm::vec3 background{0.f, 0.f, 0.f};  // linear RGB where the proxy is not drawn
  glm::vec3 unseen_colour{1.f, 0.f, 1.f};  // linear RGB where the texel is unseen
  float near_plane = 0.01f;  // metres, > 0; triangles are clipped against z = near_plane
  // Volume assets: a pixel whose 8 voxels show no rgb (its surface point off the asset's band of
  // voxels, as on a mesh other than the baked one) takes the nearest voxel that does within this
  // many voxel sizes of the point (to the voxel's centre); beyond it the pixel is a hole. >= 0.
  float volume_reach = 2.f;
};

struct Frame {
  int width = 0;
  int height = 0;
  Image color;                    // linear RGB
  std::vector<uint8_t> proxy;     // 1 where the proxy is drawn
  std::vector<uint8_t> coverage;  // 1 where the proxy is drawn and its texel is seen
  std::vector<uint8_t> filled;    // 1 where the proxy is drawn and its texel is a filled hole
                                  // (runtime/hole_fill.h); never also in `coverage`
  std::vector<float> depth;       // camera-space z, +inf where nothing is drawn
};

// Draws `mesh` with `texture` as seen by `camera` into `out` (resized as needed; reuse it across
// views to avoid allocation). Bilinear filtering uses only texels that carry a chart's colour
// (chart texels and gutter texels, ViewTexture::has_colour: seen and filled ones contribute their
// rgb, unseen ones options.unseen_colour), with the weights renormalised, so it never needs the
// gutter but uses it: with the asset's gutters filled, the four texels are all coloured next to
// chart borders too. Where none of the four is coloured the nearest texel decides, and a pixel
// whose uv falls on no such texel at all is drawn in unseen_colour. The texel nearest to a
// pixel's uv classifies it: covered when it shows a seen point (ViewTexture::shows_seen), filled
// when it shows a filled hole (ViewTexture::shows_filled). Multi-threaded over bands of rows
// with runtime/parallel.h; the result does not depend on the thread count. Indices must be valid
// for the positions (the asset reader checks).
void render_view(const MeshView& mesh, const ViewTexture& texture, const Camera& camera,
                 const RenderOptions& options, Frame* out);

// The same for a volume asset (runtime/ASSET_FORMAT.md "Volume assets"; `texture` its blend, one
// texel per voxel record): any mesh of the surface, its uvs unused. Each pixel's surface point (its
// depth on the ray through the pixel's centre) reads the 8 voxels around it trilinearly, over
// those that show their rgb, renormalised as above. The nearest of those 8 voxels that the asset
// holds classifies the pixel (covered, filled) and, where none of them shows rgb, gives its colour
// (a hole among seen voxels stays a hole): the voxel holding the point when the asset has it.
// Where the asset holds none of the 8 (a mesh that leaves the baked band of voxels), the nearest
// voxel that shows rgb within options.volume_reach voxel sizes of the point decides (ties: the
// lower record); beyond that the pixel is drawn in unseen_colour and not covered. `index` is the
// asset's (VoxelIndex over its bricks).
void render_volume_view(const MeshView& mesh, const ViewTexture& texture, const VoxelIndex& index,
                        const VoxelGrid& grid, const Camera& camera, const RenderOptions& options, Frame* out);

// What render_volume_view draws at each world point of `points` (one pixel's rule, without a
// camera; options.unseen_colour beyond options.volume_reach), linear rgb: a volume asset's blend at
// a mesh's vertices (the glTF export's vertex colours) or at any points.
std::vector<glm::vec3> sample_volume(const ViewTexture& texture, const VoxelIndex& index, const VoxelGrid& grid,
                                     Span<glm::vec3> points, const RenderOptions& options = {});

// render_view of `mesh` for an atlas asset (its own mesh: mesh_view(asset)), render_volume_view
// of `mesh` (any mesh of the surface) for a volume asset.
void render_asset_view(const AssetView& asset, const MeshView& mesh, const ViewTexture& texture, const Camera& camera,
                       const RenderOptions& options, Frame* out);

}  // namespace machtex
