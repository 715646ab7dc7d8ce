#pragma once
// The blend flags shared by `machtex render`, `machtex eval` and `machtex-play`: --weights, --k,
// --fdi-width, and --relief, --mesh, --volume-reach (header only, as seam_flags.h: every program
// that takes them uses CLI11 already).
// Defaults are BlendOptions' own (runtime/blend.h).

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

#include "runtime/blend.h"
#include "runtime/rasterizer.h"
#include "runtime/relief.h"
#include "runtime/status.h"

namespace machtex {

struct BlendFlags {
  std::string weights = to_string(BlendOptions{}.weighting);
  int k = BlendOptions{}.k;
  float fdi_width = BlendOptions{}.fdi_width;
};

inline void add_blend_flags(CLI::App* app, BlendFlags* f) {
  app->add_option("--weights", f->weights, "fitness weights: ulr | angular")->capture_default_str();
  app->add_option("--k", f->k, "cameras blended per texel (1 to " + std::to_string(kMaxBlendCameras) + ")")
      ->capture_default_str();
  app->add_option("--fdi-width", f->fdi_width, "fdi transition width W in normalised weight (0 = t_m from the best camera)")
      ->capture_default_str();
}

// Fills options' weighting, k and fdi width (the mode is left as it is); the error names the flag.
inline Status apply_blend_flags(const BlendFlags& f, BlendOptions* options) {
  if (!parse_weighting(f.weights, &options->weighting))
    return Status::error("--weights must be ulr or angular, not '" + f.weights + "'");
  if (f.k < 1 || f.k > kMaxBlendCameras)
    return Status::error("--k must be between 1 and " + std::to_string(kMaxBlendCameras) + ", not " +
                         std::to_string(f.k));
  if (!(f.fdi_width >= 0) || !std::isfinite(f.fdi_width))
    return Status::error("--fdi-width must be a finite number >= 0");
  options->k = f.k;
  options->fdi_width = f.fdi_width;
  return Status::ok();
}

// --relief on|off of the commands that play an asset (`render`, `machtex-play`): parallax over the
// asset's heights (runtime/relief.h); on by default, which changes nothing for an asset without them.
inline void add_relief_flag(CLI::App* app, std::string* relief) {
  app->add_option("--relief", *relief, "parallax over the asset's relief heights: on | off (no effect without heights)")
      ->capture_default_str();
}
inline Status apply_relief_flag(const std::string& relief, ReliefOptions* options) {
  if (!parse_relief_switch(relief, &options->enabled))
    return Status::error("--relief must be on or off, not '" + relief + "'");
  return Status::ok();
}

// --mesh M and --volume-reach of the commands that draw an asset: a volume asset drawn on a mesh
// other than its own (PlaybackOptions::mesh), and how far its pixels reach for a seen voxel
// (RenderOptions::volume_reach). Each command reads the mesh its own way (`formats` for the help).
struct VolumeFlags {
  std::string mesh;
  float reach = RenderOptions{}.volume_reach;
};
inline void add_volume_flags(CLI::App* app, VolumeFlags* f, const std::string& formats) {
  app->add_option("--mesh", f->mesh, "volume asset: draw this mesh of the surface (" + formats + ") instead of its own");
  app->add_option("--volume-reach", f->reach,
                  "volume asset: voxel sizes a pixel off the voxels reaches for the nearest seen one (beyond: a hole)")
      ->capture_default_str();
}
inline Status apply_volume_flags(const VolumeFlags& f, RenderOptions* options) {
  if (!(f.reach >= 0) || !std::isfinite(f.reach)) return Status::error("--volume-reach must be a finite number >= 0");
  options->volume_reach = f.reach;
  return Status::ok();
}

}  // namespace machtex
