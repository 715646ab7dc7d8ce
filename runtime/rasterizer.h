#pragma once
// A software rasteriser that draws the proxy mesh textured with a view's atlas texture:
// perspective-correct, bilinear, depth-tested, at the camera's resolution, with a coverage mask.
// Pinhole only (the camera's distortion is ignored: novel views are rendered undistorted).

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/image.h"

namespace machtex {

struct MeshView {
  Span<glm::vec3> positions;
  Span<glm::vec2> uvs;  // atlas uv, origin top-left
  Span<uint32_t> indices;
};
inline MeshView mesh_view(const AssetView& a) { return {a.positions, a.uvs, a.indices}; }

struct RenderOptions {
  glm::vec3 background{0.f, 0.f, 0.f};  // linear RGB where the proxy is not drawn
  glm::vec3 unseen_colour{1.f, 0.f, 1.f};  // linear RGB where the texel is unseen
  float near_plane = 0.01f;  // metres; triangles are clipped against it
};

struct Frame {
  int width = 0;
  int height = 0;
  Image color;                    // linear RGB
  std::vector<uint8_t> proxy;     // 1 where the proxy is drawn
  std::vector<uint8_t> coverage;  // 1 where the proxy is drawn and its texel is seen
  std::vector<float> depth;       // camera-space z, +inf where nothing is drawn
};

// Draws `mesh` with `texture` as seen by `camera` into `out` (resized as needed).
// Bilinear filtering uses only texels on the proxy (states seen/unseen), renormalised; a pixel
// is covered when the texel nearest to its uv is seen.
void render_view(const MeshView& mesh, const ViewTexture& texture, const Camera& camera,
                 const RenderOptions& options, Frame* out);

}  // namespace machtex
