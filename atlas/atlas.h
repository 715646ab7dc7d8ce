#pragma once
// The texture atlas of a proxy: a texel grid over the mesh's UV layout and, per texel whose
// centre lies on the surface, the surface sample it stands for.
//
// First version (issue 2): the mesh's own UVs when they are valid (inside [0, 1], no two
// triangles covering one texel centre, no flipped triangle); otherwise a simple fallback:
// charts grown over near-coplanar neighbours, projected orthographically, split to single
// triangles where a projection overlaps itself, shelf-packed with padding.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

enum class UvPolicy {
  automatic,  // keep the mesh's UVs when valid, else generate (and say why in one warning)
  keep,       // the mesh's UVs or an error saying why they cannot be used
  generate,   // always generate
};
bool parse_uv_policy(const std::string& text, UvPolicy* out);

struct AtlasOptions {
  float texel_size = 0;      // metres per texel; must be > 0 (bake derives it from the photos)
  int max_size = 8192;       // texels per side; a larger atlas is an error (raise --texel-size)
  int padding = 2;           // texels between generated charts
  float chart_angle = 30.f;  // degrees: a generated chart grows over neighbours whose normals
                             // lie within this angle of the chart's seed normal
  UvPolicy uv = UvPolicy::automatic;
};

// One valid texel: its centre's surface point.
struct TexelSample {
  uint32_t texel = 0;        // y * width + x
  uint32_t triangle = 0;     // triangle of Atlas::mesh
  glm::vec3 barycentric{0};  // of the texel centre in that triangle (sums to 1)
  glm::vec3 position{0};     // world, metres
  glm::vec3 normal{0};       // unit; the interpolated vertex normal when the mesh has normals,
                             // otherwise the face normal
};

struct Atlas {
  int width = 0;
  int height = 0;
  float texel_size = 0;             // metres per texel requested
  Mesh mesh;                        // the proxy with atlas UVs (vertices split at chart borders)
  std::vector<TexelSample> texels;  // valid texels in ascending texel order
  std::vector<uint8_t> valid;       // width * height, 1 where a texel is valid
  bool generated_uvs = false;
  std::string uv_note;              // why the mesh's UVs were not used (when generated)
};

Result<Atlas> build_atlas(const Mesh& mesh, const AtlasOptions& options);

// Checks the mesh's UVs for use as an atlas at the given resolution; ok or the reason.
Status check_uvs(const Mesh& mesh, int width, int height);

// Atlas resolution for the mesh's UVs at `texel_size` metres per texel: the area-weighted
// metres per unit u and v, divided by the texel size.
void resolution_for_uvs(const Mesh& mesh, float texel_size, int* width, int* height);

// Rasterises the mesh's UV triangles: every texel whose centre lies inside a triangle (top-left
// fill rule, so a shared edge's texels go to one triangle) becomes a TexelSample.
// `overlaps` (optional) counts texel centres claimed by more than one triangle.
std::vector<TexelSample> rasterize_texels(const Mesh& mesh, int width, int height,
                                          size_t* overlaps = nullptr);

}  // namespace machtex
