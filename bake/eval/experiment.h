#pragma once
// The evaluation harness: a camera path played through the playback object (runtime/playback.h)
// in one configuration (a blend mode, a built-in seam strategy or one's own, runtime/tm_strategy.h),
// every frame measured against its ground truth with the metrics of bake/eval/metrics.h. What the
// demo reports per mode (report.json path.modes.<mode>, docs/demo-report.md) is exactly this; the
// Python module's machtex.experiment runs the same code, so a strategy written there and a
// built-in one are compared with the same figures.
//
// Per frame: the render's Mach bands against the truth's within the coverage mask (rendered
// proxy pixels whose texel is seen), spurious and missing ones, their F1, edge fidelity, PSNR
// (capped at psnr_cap) and SSIM; the view texture's sRGB luma into the popping meter (seen texels
// only); and, with `transition`, the spurious Mach band pixels within transition_radius px of a
// t_m transition line (a seen texel whose t_m camera differs from a seen 4-neighbour's in the
// atlas, or of a volume asset's 26 voxel neighbours, drawn through the rasteriser: across chart
// borders atlas neighbours are not surface neighbours, and none is counted). Cost per frame: a render, measure_frame (~24 ms CPU at 720p),
// a pass over the atlas for the popping luma, and with `transition` a second render.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bake/eval/metrics.h"
#include "runtime/playback.h"
#include "runtime/progress.h"
#include "runtime/status.h"
#include "runtime/tm_strategy.h"
#include "runtime/voxel_index.h"

namespace machtex {

struct ExperimentOptions {
  bool transition = true;     // also count spurious Mach bands along t_m transition lines
  int transition_radius = 4;  // px: twice the metric's 2 px match radius, so that a band displaced
                              // by the transition still falls inside
  double psnr_cap = 99;       // dB: PSNR of identical images is infinite; capped so means stay finite
  MachBandOptions mach;       // the metric's frozen defaults
  PoppingOptions popping;
};

// The figures of one configuration along a path (the demo's path.modes.<mode> keys).
struct PathFigures {
  std::string mode;      // "fdi", "fdi+smooth", "fdi+<strategy name>"
  std::string weights;   // "ulr" | "angular"
  int k = 0;
  float fdi_width = 0;
  std::string seams;     // "none", "smooth", "cut", or a strategy's name
  int t_n_cameras = 0;   // under a strategy its t_n_cameras() (0 = k), else k
  bool temporal = false; // a strategy with temporal coherence
  // Per frame.
  std::vector<double> mach_bands, spurious, missing, mach_f1, edge_fidelity, psnr, ssim;
  std::vector<double> transition_spurious;  // empty without ExperimentOptions::transition
  Popping popping;  // per consecutive pair of views, its 95th percentile and mean

  // Means over the frames (0 without frames).
  double mach_bands_mean() const { return mean(mach_bands); }
  double spurious_mach_bands_mean() const { return mean(spurious); }
  double missing_mach_bands_mean() const { return mean(missing); }
  double mach_f1_mean() const { return mean(mach_f1); }
  double edge_fidelity_mean() const { return mean(edge_fidelity); }
  double psnr_mean() const { return mean(psnr); }
  double ssim_mean() const { return mean(ssim); }
  double transition_spurious_mean() const { return mean(transition_spurious); }
  static double mean(const std::vector<double>& v);
};

// What configurations measured on the same frames share: the truth's side of the current frame
// (prepared once, reused while the coverage mask is the same) and scratch buffers. Call
// next_frame() before the first configuration of each frame.
class PathScratch {
 public:
  PathScratch();
  ~PathScratch();
  void next_frame() { truth.reset(); }
  std::optional<TruthFrame> truth;

 private:
  friend class PathExperiment;
  struct Buffers;
  std::unique_ptr<Buffers> buffers_;
};

// One configuration played along a path, frame by frame.
class PathExperiment {
 public:
  // `asset` (and `strategy`) must outlive it. With `strategy` (not null) it replaces
  // options.seams.strategy, as in Playback's constructor.
  PathExperiment(const AssetView& asset, const PlaybackOptions& options, const ExperimentOptions& experiment = {});
  PathExperiment(const AssetView& asset, const PlaybackOptions& options, std::shared_ptr<TmStrategy> strategy,
                 const ExperimentOptions& experiment = {});

  // Renders the next view of the path and measures it against `truth` (linear RGB at the
  // camera's size). Errors: a truth of another size, the strategy's error (Playback::status()).
  Result<FrameMetrics> play(const Camera& camera, const Image& truth, PathScratch* scratch);

  PathFigures figures() const;
  int frames() const { return int(figures_.psnr.size()); }
  const Frame& frame() const { return playback_.frame(); }
  const ViewTexture& texture() const { return playback_.texture(); }
  const Playback& playback() const { return playback_; }
  const PlaybackOptions& options() const { return playback_.options(); }
  const ExperimentOptions& experiment_options() const { return experiment_; }

 private:
  const AssetView& asset_;
  Playback playback_;
  ExperimentOptions experiment_;
  PoppingMeter popping_;
  PathFigures figures_;  // per-frame figures so far (popping filled in by figures())
  std::unique_ptr<VoxelIndex> voxels_;  // a volume asset's, for its transition lines
};

// A whole path: `truth[i]` is the ground truth of `cameras[i]`. `strategy` may be null. Progress
// stage "experiment" advances per frame; a callback returning false cancels with an error.
Result<PathFigures> run_experiment(const AssetView& asset, const PlaybackOptions& options,
                                   std::shared_ptr<TmStrategy> strategy, const std::vector<Camera>& cameras,
                                   const std::vector<Image>& truth, const ExperimentOptions& experiment = {},
                                   const ProgressFn& progress = {});

}  // namespace machtex
