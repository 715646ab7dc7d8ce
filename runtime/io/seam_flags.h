#pragma once
// The seam-strategy, hole and temporal flags shared by `machtex render` and `machtex-play` (header only:
// both programs use CLI11 already). Defaults are the option structs' own (runtime/seams.h).

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

#include "runtime/playback.h"
#include "runtime/status.h"

namespace machtex {

struct SeamFlags {
  std::string seams = to_string(SeamOptions{}.strategy);
  float radius = SeamOptions{}.radius;
  int t_n_cameras = SeamOptions{}.t_n_cameras;
  float cut_edge = SeamOptions{}.edge_threshold;
  int cut_tile = SeamOptions{}.cut_tile;
  std::string temporal = TemporalOptions{}.enabled ? "on" : "off";
  float hysteresis = TemporalOptions{}.hysteresis;
  int fade_views = TemporalOptions{}.fade_views;
  std::string holes = to_string(PlaybackOptions{}.holes);
};

// `temporal`: whether the program plays views through one playback object (machtex-play), so
// that the temporal flags mean something.
inline void add_seam_flags(CLI::App* app, SeamFlags* f, bool temporal) {
  app->add_option("--seams", f->seams, "seam strategy: " + seam_strategy_names(" | ") + " (runtime/seams.h)")
      ->capture_default_str();
  app->add_option("--seam-radius", f->radius, "texels: reach of the spatial t_m cross-fade (0 = a step)")
      ->capture_default_str();
  app->add_option("--t-n-cameras", f->t_n_cameras, "cameras t_n is blended over under a strategy (0 = --k)")
      ->capture_default_str();
  app->add_option("--cut-edge", f->cut_edge, "cut: sRGB luma step of t_m that marks an edge structure")
      ->capture_default_str();
  app->add_option("--cut-tile", f->cut_tile, "cut: texels; structures are voted on per tile this size")
      ->capture_default_str();
  app->add_option("--holes", f->holes, "fill | flag: texels no camera sees are filled from their neighbourhood or drawn in the unseen colour")
      ->capture_default_str();
  if (!temporal) return;
  app->add_option("--temporal", f->temporal, "on | off: hysteresis and fades of the t_m choice between views")
      ->capture_default_str();
  app->add_option("--hysteresis", f->hysteresis, "normalised weight a new t_m camera must win by")
      ->capture_default_str();
  app->add_option("--fade-views", f->fade_views, "views a change of t_m camera is cross-faded over")
      ->capture_default_str();
}

// Fills options->seams and options->temporal; the error names the flag.
inline Status apply_seam_flags(const SeamFlags& f, PlaybackOptions* options) {
  SeamOptions& s = options->seams;
  if (!parse_seam_strategy(f.seams, &s.strategy))
    return Status::error("--seams must be one of " + seam_strategy_names() + ", not '" + f.seams + "'");
  if (!(f.radius >= 0.f) || !(f.radius <= 16.f)) return Status::error("--seam-radius must be between 0 and 16 texels");
  if (f.t_n_cameras < 0 || f.t_n_cameras > kMaxBlendCameras)
    return Status::error("--t-n-cameras must be between 0 and " + std::to_string(kMaxBlendCameras));
  if (!(f.cut_edge >= 0.f) || !std::isfinite(f.cut_edge)) return Status::error("--cut-edge must be a number >= 0");
  if (f.cut_tile < 1) return Status::error("--cut-tile must be >= 1");
  if (f.temporal != "on" && f.temporal != "off") return Status::error("--temporal must be on or off, not '" + f.temporal + "'");
  if (!(f.hysteresis >= 0.f) || !std::isfinite(f.hysteresis)) return Status::error("--hysteresis must be a number >= 0");
  if (f.fade_views < 1 || f.fade_views > 255) return Status::error("--fade-views must be between 1 and 255");
  if (!parse_hole_mode(f.holes, &options->holes))
    return Status::error("--holes must be fill or flag, not '" + f.holes + "'");
  if (s.strategy != SeamStrategy::none && options->blend.mode != BlendMode::fdi)
    return Status::error("--seams " + f.seams + " needs --mode fdi (a strategy chooses fdi's t_m), not " +
                         to_string(options->blend.mode));
  s.radius = f.radius;
  s.t_n_cameras = f.t_n_cameras;
  s.edge_threshold = f.cut_edge;
  s.cut_tile = f.cut_tile;
  options->temporal.enabled = f.temporal == "on";
  options->temporal.hysteresis = f.hysteresis;
  options->temporal.fade_views = f.fade_views;
  return Status::ok();
}

}  // namespace machtex
