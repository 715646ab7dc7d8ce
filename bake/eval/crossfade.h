#pragma once
// The paper's Figure 5: two photographs projected into texture space and cross-faded by alpha,
// linearly and with fdi, with the Mach band count of each step. Counted in texture space over
// the texels both photos see (the mask eroded as the metric prescribes).

#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

struct CrossfadeOptions {
  int camera_a = -1;      // asset camera indices; -1 = the two middle cameras
  int camera_b = -1;
  int steps = 21;         // alpha = 0, 1/(steps-1), ..., 1
  float fdi_width = BlendOptions{}.fdi_width;  // W of the fdi cross-fade of t_m
};

struct Crossfade {
  int camera_a = 0, camera_b = 0;
  std::vector<double> alpha;
  std::vector<double> linear;  // Mach band counts
  std::vector<double> fdi;
  size_t common_texels = 0;    // texels both cameras see
  // Texture-space images (linear light, atlas size) at alpha = 0.5, for looking at.
  Image linear_half, fdi_half;
};

Result<Crossfade> crossfade(const AssetView& asset, const CrossfadeOptions& options);

}  // namespace machtex
