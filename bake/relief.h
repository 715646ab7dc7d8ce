#pragma once
// Relief estimation: per atlas texel, the height h of the photographed surface above the proxy,
// along the texel's interpolated normal n, within +-range, from multi-view photo consistency: a
// plane sweep in texture space (Collins 1996) scored by ZNCC over texel patches, regularised over
// texel neighbourhoods that continue across chart borders, and kept only in the regions where a
// two-fold cross-validation over the cameras (the self-check, step 5) confirms it; everywhere else
// h = 0, the proxy. Deterministic: the same heights for any thread count.
// The six steps: docs/relief.md "Estimation".

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "geometry/ray_scene.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct ReliefBakeOptions {
  bool enabled = false;        // estimate heights (`--relief auto`) or bake the proxy (`off`)
  float range = 0;             // metres, the bound on |h|; 0 = 6% of the proxy's bounding-box diagonal
  int heights = 17;            // coarse plane-sweep hypotheses over [-range, range] (odd: h = 0 is
                               // one); the best is refined by 9 finer ones within a coarse step
  int window = 6;              // ZNCC patch radius, texels (13 x 13; --relief-window): a patch must
                               // hold structure (an edge, a corner) for its score to single out a
                               // height; on the demo's façade at 1 cm texels 5 x 5 patches mostly
                               // held plain stucco (docs/benchmarks.md "The demo with relief")
  int max_cameras = 5;         // cameras per texel in the sweep, the most frontal
  float min_zncc = 0.6f;       // best score below which a texel does not decide its height
  float min_contrast = 0.01f;  // sRGB luma standard deviation of a textured patch
  float proxy_margin = 0.02f;  // a texel whose score at h = 0 is within this of its best keeps h = 0
  int median_radius = 6;       // texels of the weighted median (13 x 13: as wide as the patch)
  int fill_radius = 16;        // texels within which neighbours decide for undecided texels
  int slope_radius = 2;        // texels of the final box filter (0 = none)
  bool self_check = true;      // keep heights only where held-out photos confirm them (step 5);
                               // false keeps every height (for studying the estimator)
  int region_size = 32;        // texels, the side of a self-check region (within one chart)
  float min_gain = 0.05f;      // a region keeps relief when its held-out error is below
                               // (1 - min_gain) times the proxy's (both folds pooled)
  int min_region_samples = 64; // held-out samples (both folds) a region needs to keep relief
};
// Checks the options (errors name the option, not a command-line flag).
Status validate(const ReliefBakeOptions& options);

// sRGB-encoded Rec. 709 luma of a photo, 8 bits, the photo's size (what the sweep reads).
struct LumaImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> y;
};

struct ReliefEstimate {
  std::vector<float> heights;  // per atlas texel (Atlas::texels order), metres
  float range = 0;             // metres, as used
  size_t confident_texels = 0; // texels whose own patch decided its height
  size_t filled_texels = 0;    // undecided texels their neighbours decided for
  size_t folded_texels = 0;    // texels whose height was reduced so that the surface does not fold
  // The self-check (step 5); all 0 without it or with fewer than four cameras.
  size_t regions = 0;          // self-check regions
  size_t kept_regions = 0;     // regions that keep their heights
  size_t kept_texels = 0;      // texels of those regions
  size_t checked_samples = 0;  // held-out (texel, camera) samples the check compared
  // RMS sRGB luma error of the held-out cameras' renders (step 5), over those samples:
  double heldout_rms_proxy = 0;   // at h = 0 everywhere
  double heldout_rms_relief = 0;  // at the folds' heights everywhere
  double heldout_rms_kept = 0;    // with the check's decision (kept regions at their heights)
  double seconds = 0;
};

// `texel_chart` (per atlas texel, may be empty: one chart) and `crossings` are the seam map
// (atlas/seam_map.h); `lumas[i]` is cameras[i]'s photo. Errors: a luma image of the wrong size,
// bad options, cancellation (progress stage "relief").
Result<ReliefEstimate> estimate_relief(const Atlas& atlas, const std::vector<uint32_t>& texel_chart,
                                       const std::vector<SeamCrossing>& crossings, float seam_radius,
                                       const RayScene& scene, const std::vector<Camera>& cameras,
                                       const std::vector<LumaImage>& lumas, const ReliefBakeOptions& options,
                                       const ProgressFn& progress = {});

// The range the options give for a proxy (options.range, or 6% of its bounding-box diagonal).
float relief_range_for(const Mesh& mesh, const ReliefBakeOptions& options);

}  // namespace machtex
