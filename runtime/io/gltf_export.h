#pragma once
// The glTF 2.0 export of an asset (`machtex export`): one GLB holding the proxy mesh with its
// atlas UVs, a view-independent fallback texture as its unlit baseColorTexture (every glTF viewer
// shows it), and the view-dependent data in the vendor extension MACHTEX_view_dependent, laid out
// for WebGL2 textures as PNG data images. The layout, byte for byte: runtime/web/EXTENSION.md.
//
// The fallback is the asset blended for a viewer at the mean of the capture cameras' centres with
// `fallback_blend`, its holes filled (runtime/hole_fill.h) and its gutters filled. Deterministic:
// the same asset and options give the same bytes for any thread count.
//
// Cost: one blend_view and one hole-fill plan for the fallback; then a PNG encoding (a filter pass
// and deflate, runtime/io/png_data.h) of 9 bytes per sample and 20 per atlas texel, the images
// encoded in parallel. Memory: the GLB being built (about the compressed size) plus the raw bytes
// of the image being encoded.

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/progress.h"
#include "runtime/rasterizer.h"
#include "runtime/status.h"

namespace machtex {

constexpr int kGltfExtensionVersion = 1;
constexpr const char* kGltfExtensionName = "MACHTEX_view_dependent";

struct GltfExportOptions {
  BlendOptions fallback_blend;      // the fallback's blend, and the player's defaults
  int png_level = 6;                // zlib level of the data images (0..9)
  int samples_per_row = 2048;       // sample images' width (EXTENSION.md fixes 2048)
  int rows_per_page = 4096;         // rows per sample image (at most 4096)
  uint64_t source_bytes = 0;        // the .mtex's size, recorded in the extension (0 = unknown)
  // A volume asset's (EXTENSION.md "Volume assets"): the mesh the file is drawn with (empty: the
  // asset's own; an atlas asset takes none), and the volume lookup's reach in voxel sizes.
  MeshView mesh;
  float volume_reach = RenderOptions{}.volume_reach;
  std::string generator = "machtex export";
};

struct GltfExportReport {
  size_t glb_bytes = 0;
  size_t mesh_bytes = 0;          // positions, uvs and indices
  size_t fallback_png_bytes = 0;
  size_t texel_png_bytes = 0;     // the texel table and the positions
  size_t sample_png_bytes = 0;    // every sample page
  size_t sample_raw_bytes = 0;    // the same before PNG: 9 bytes per srgb8 sample
  int sample_pages = 0;
  size_t relief_png_bytes = 0;    // the relief field image and its seam crossings (0 without heights)
  glm::vec3 fallback_viewer{0.f};
  size_t fallback_holes_filled = 0;
  double seconds = 0;
};

// The GLB file's bytes. Errors: an asset the extension cannot hold (more than 2^32 samples, a
// texel with more than 65535 samples, an atlas of more than 2^32 texels), no mesh to draw, a mesh
// given for an atlas asset, a reach that is negative or not finite, a PNG or JSON failure.
// A volume asset exports with the record layout as its atlas, vertex colours for the fallback and
// its brick table (EXTENSION.md "Volume assets").
// Progress stages "fallback" and "images".
Result<std::vector<uint8_t>> export_gltf(const AssetView& asset, const GltfExportOptions& options = {},
                                         GltfExportReport* report = nullptr, const ProgressFn& progress = {});

}  // namespace machtex
