#pragma once
// Quality figures of an atlas (`machtex atlas`), measured on the final UVs of
// Atlas::mesh in texel units, independently of how the atlas was made.

#include <cstddef>
#include <string>

#include "atlas/atlas.h"

namespace machtex {

struct AtlasStats {
  size_t charts = 0;
  int pages = 0;
  int width = 0, page_height = 0;  // texels per page
  size_t valid_texels = 0;
  size_t gutter_texels = 0;
  double utilization = 0;           // valid (chart) texels / page texels over all pages, 0..1
  double conformal_distortion = 1;  // area-weighted mean sigma_max / sigma_min of the Jacobian
                                    // from the surface to texel space; 1 = conformal
  double density_spread = 0;        // area-weighted standard deviation of log texel density
                                    // (sqrt |det J|, texels per metre); 0 = uniform
  double mean_density = 0;          // area-weighted geometric mean texel density, texels per metre
  size_t overlapping_texels = 0;    // texel centres claimed by two triangles
  size_t flipped_triangles = 0;     // uv orientation opposite to the (area-weighted) majority of
                                    // its chart, or zero uv area, among triangles with surface area
  double seconds = 0;               // wall-clock time of build_atlas (filled by the caller)
};

// Weights are surface areas; triangles with no surface area or no uv area are left out of the
// distortion and density figures.
AtlasStats atlas_stats(const Atlas& atlas);

// One line: "N charts, P pages of WxH, utilisation U%, distortion D, density spread S, ...".
std::string to_string(const AtlasStats& stats);

}  // namespace machtex
