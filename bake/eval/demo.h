#pragma once
// `machtex demo`: the pipeline on a built-in scene, measured, in two sizes.
//
// The default (about a minute on two cores) shows the method: it synthesises the façade
// (bake/synth/capture.h), bakes it (bake/pipeline.h), plays the novel camera path through the
// runtime's playback object in nearest, linear and fdi, reproduces the paper's Figure 5
// cross-fade, renders the flat scene's capture cameras back against their own photos, and
// measures bake and runtime throughput against their baselines (raw Embree rays, memory copy
// bandwidth) in the same run.
//
// `full` adds the study: the paper's fdi-paper and the seam strategies (with and without
// temporal state, against their targets), the angular weights, the fdi width sweep, the hole
// fill, and the three scenes linear t_n blending exists for.
//
// It writes DIR/report.json, the capture, the assets, plots and images; progress goes to the
// callbacks as it runs.
//
// report.json keys, the short demo's (every run):
//   scene      name, photos, photo_size, proxy, frames, frame_size, capture_seconds, capture_rays
//   atlas      width, height, valid_texels, texel_size, unseen_texels
//   bake       seconds, split_seconds, sampling_seconds, visible_samples, rays, rays_per_second
//              (the bake's occlusion rays over its visibility-and-sampling stage),
//              raw_embree_rays_per_second and raw_embree_packet_rays_per_second (exactly those rays
//              with nothing else to do: rtcOccluded1, and 16-wide packets as the bake casts them),
//              asset_bytes, bytes_per_sample_budget
//   crossfade  alpha, linear, fdi (Mach band counts per alpha), cameras, fdi_width, common_texels
//   path       frames, weights ("ulr"), k, fdi_width, transition_radius_px, seconds,
//              modes.<mode> for nearest, linear, fdi and every --modes extra: mode, weights, k,
//              fdi_width, seams, t_n_cameras, temporal, mach_bands_mean, spurious_mach_bands_mean,
//              missing_mach_bands_mean, mach_f1_mean, edge_fidelity_mean, psnr_mean, ssim_mean,
//              popping (p95), popping_mean, transition_spurious_mean (spurious Mach band pixels
//              within 4 px of a line where the texels' t_m camera changes), per_frame.{mach_bands,
//              spurious, mach_f1, transition_spurious, psnr, ssim, popping}
//   runtime    atlas_texels, atlas_size, cameras, views_per_second, blend_ms, render_ms,
//              blend_bytes, blend_bytes_per_second, memcpy_bytes_per_second, threads;
//              strategies.<fdi+smooth|fdi+cut> when played: blend_ms, ratio_to_fdi,
//              fdi_same_k_blend_ms, ratio_to_fdi_same_k (fdi with t_n over as many cameras)
//   capture_views  scene ("flat"), mode, weights, psnr_min, views[{camera, psnr}]
//   targets    <strategy> when played: spurious_ratio, popping_ratio, psnr_difference,
//              transition_spurious_ratio, blend_cost_ratio, targets_met, f1_below_nearest,
//              psnr_below_linear, stretch_met
//   orbit      frames, weights, k, fdi_width, seconds, modes.<nearest|linear|fdi> and, with relief,
//              modes.<mode>/relief: the path keys over the capture's orbit frames
//              (capture_orbit_cameras: off the path, up to 30 degrees beyond the photos)
//   relief     (with DemoOptions::relief) bake.{seconds, relief_seconds, asset_bytes, range,
//              confident_texels, filled_texels, folded_texels, plain_seconds, plain_asset_bytes},
//              self_check.{regions, kept_regions, kept_texels, kept_texel_share, heldout_rms_proxy,
//              heldout_rms_relief, heldout_rms_kept} (bake/relief.h step 5),
//              height_error.{texels, median, p90, median_texels, p90_texels} (|h - h_true| over
//              texels whose true surface lies within the range along the normal and faces the
//              front; metres, and in texel sizes), modes.<nearest|linear|fdi> (the path keys, relief
//              on), blend_ms (fdi, relief on), fdi_blend_ms (fdi on the plain asset),
//              blend_cost_ratio, flat.{texels, within_one_texel (share with |h| <= one texel size),
//              p99_texels, max_texels, confident_texels, self_check} (the flat wall baked with relief:
//              its true height is 0); the rows also print in the summary table as "<mode>, relief"
//   seconds, step_seconds.<step> (capture, bake, crossfade, path, orbit, runtime, flat; full: holes,
//   scenes), quick, full
// and the full study's besides:
//   path.modes also fdi-paper, fdi+smooth, fdi+cut; path.strategies_without_temporal.<strategy>
//   path_angular  frames, weights ("angular"), k, fdi_width, modes.{nearest, linear, fdi}
//   fdi_width_sweep  ulr, angular: one entry per width (the path mode keys but per_frame)
//   holes      mode, regions, texels, fillable_texels, frames_measured, filled_pixels_mean,
//              psnr_filled_mean (against the truth over the filled pixels),
//              psnr_photos_same_pixels_mean (the full bake's render there), fill_ms
//   scenes.<facade-levels|facade-specular|facade-light>  photos, frames, frame_size,
//              equalize_exposure, photo_sun_scales, modes.<mode> (the path keys but per_frame and
//              transition_spurious_mean, plus popping_ratio_to_linear and as_smooth_as_linear for
//              fdi and the strategies), fdi_and_strategies_as_smooth_as_linear

#include <functional>
#include <string>
#include <vector>

#include "geometry/facade.h"
#include "runtime/blend.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct DemoOptions {
  std::string out_dir = "demo-out";
  bool full = false;   // the whole study (above); the default runs the short demo
  bool quick = false;  // small photos and frames: checks the plumbing in seconds, but at that
                       // size the figures do not show the method
  SceneKind scene = SceneKind::facade;
  int k = BlendOptions{}.k;                    // cameras blended per texel
  float fdi_width = BlendOptions{}.fdi_width;  // the fdi width W of every fdi mode but the sweep
  // Path modes played beyond nearest, linear and fdi in the short demo ("fdi-paper",
  // "fdi+smooth", "fdi+cut"); `full` plays them all.
  std::vector<std::string> extra_modes;
  std::vector<float> width_sweep = {0.f, 0.1f, 0.3f, 1.f};  // full: fdi widths swept
  bool write_images = true;
  bool scenes = true;  // full: also play facade-levels, facade-specular, facade-light
  // Also bake the scene with relief (bake/relief.h) and play nearest, linear and fdi on it with the
  // runtime's parallax (runtime/relief.h) along the same path, in the same run. The command line
  // turns it on with --full (its height search is most of a full-size bake's time, too much
  // for the short demo) or --relief.
  bool relief = false;
};
// An error naming the option for a bad one (k, width, an unknown extra mode).
Status validate(const DemoOptions& options);

// The path modes the short demo can add (extra_modes), in report order.
const std::vector<std::string>& demo_extra_mode_names();

struct DemoResult {
  std::string table;        // the short human summary
  std::string report_path;  // DIR/report.json
  double seconds = 0;
};

// `step` is told, in a line, each step as it starts ("capture: facade, 8 photos 1024x768, ...")
// and the total at the end; `progress` reports the long stages inside the steps.
using DemoStepFn = std::function<void(const std::string& line)>;
Result<DemoResult> run_demo(const DemoOptions& options, const ProgressFn& progress = {},
                            const DemoStepFn& step = {});

}  // namespace machtex
