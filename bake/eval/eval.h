#pragma once
// Leave-one-out evaluation on real captures (docs/evaluation.md "Leave-one-out evaluation"): for each held-out photo,
// bake the asset from the other photos, render the held-out camera as a pinhole camera in every
// blend mode, and measure the render against the held-out photo inside the coverage mask with
// the metrics of bake/eval/metrics.h (docs/method.md "The Mach band metric"). `machtex eval` is this plus
// a table, a JSON report and side-by-side images.
//
// The comparison frame is the held-out camera without its lens distortion: same fx, fy, cx, cy,
// skew and size (the runtime renders pinhole views). The photo is resampled into it
// (undistort_to_pinhole): for every pinhole pixel centre, the camera's forward distortion model
// gives the point of the real photo it was recorded at, sampled bilinearly.
//
// The measured mask of a view is: the render's coverage (proxy drawn, texel seen by a remaining
// camera) AND the resampled photo is defined there (its source lies inside the photo and, with
// masks, on usable mask pixels). The Mach band counts and SSIM use that mask eroded by
// mach_erosion_radius (6 px), as every metric of the project does. A view whose eroded mask is
// empty cannot be measured: it is skipped (ViewEval::skipped, with the reason) and left out of
// the means; evaluate_leave_one_out fails only when every evaluated view is skipped.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bake/eval/metrics.h"
#include "bake/pipeline.h"
#include "geometry/mesh.h"
#include "runtime/blend.h"
#include "runtime/rasterizer.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

// The camera without its lens distortion (everything else kept).
Camera pinhole_camera(const Camera& camera);

// A photo resampled into its camera's pinhole frame.
struct PinholePhoto {
  Image image;                 // camera.width x camera.height, the photo's channels; 0 where invalid
  std::vector<uint8_t> valid;  // width * height, 1 where the source lies inside the photo (and mask)
  size_t valid_count = 0;
};
// For pinhole pixel (x, y), centre p = (x + 0.5, y + 0.5): normalised coordinates
// n = ((p.x - cx - skew n.y) / fx, (p.y - cy) / fy), distorted d = camera.distortion.apply(n),
// source s = (fx d.x + skew d.y + cx, fy d.y + cy) in the photo's continuous coordinates
// (docs/method.md "Conventions": pixel (i, j)'s centre is (i + 0.5, j + 0.5)). The value is the photo's bilinear
// interpolation at s (edge pixels clamped within the outer half pixel). A pixel is valid when s
// lies inside [0, width] x [0, height] and, when `mask` is given (width * height, nonzero =
// usable), every source pixel with a non-negligible bilinear weight is usable. With zero
// distortion s = p: the identity (to float rounding). `photo` must have the camera's size.
PinholePhoto undistort_to_pinhole(const Image& photo, const Camera& camera,
                                  const std::vector<uint8_t>* mask = nullptr);

constexpr int kEvalModeCount = 3;
constexpr std::array<BlendMode, kEvalModeCount> kEvalModes = {BlendMode::nearest, BlendMode::linear,
                                                               BlendMode::fdi};

struct EvalOptions {
  // The bake of every held-out view. texel_size 0 = derived once from all the cameras (the
  // held-out camera's geometry, never its photo), so every bake uses the same atlas. `masks`
  // (per camera, or empty) mask the bakes and the held-out photo alike.
  PipelineOptions pipeline;
  int every = 1;           // evaluate cameras 0, every, 2 every, ... (>= 1)
  BlendOptions blend;      // weighting, k, fdi_width; the mode is each of kEvalModes in turn
  MachBandOptions metrics; // the frozen defaults of docs/method.md "The Mach band metric"
  // When non-empty, one side-by-side PNG per evaluated view and mode is written here,
  // "<camera>_<mode>.png": resampled photo | render | 4 x |difference| in sRGB, the difference
  // drawn only inside the measured mask (dark blue outside it); the folder is made when the
  // first image is written.
  std::string image_dir;
  // A volume bake (pipeline.volume) is drawn on this mesh of the surface instead of the proxy when
  // it has triangles (PlaybackOptions::mesh; runtime/rasterizer.h volume_reach), so that one bake
  // is measured on several meshes; an atlas bake refuses it.
  Mesh play_mesh;
  float volume_reach = RenderOptions{}.volume_reach;
};
Status validate(const EvalOptions& options);

struct ModeMetrics {
  double psnr = 0;           // dB over the mask, capped at 99 (identical images)
  double ssim = 0;           // over the eroded mask
  double mach_bands = 0;     // render's Mach band pixels (a count per view; a mean in EvalResult)
  double spurious = 0;       // spurious Mach band pixels
  double missing = 0;        // missing Mach band pixels
  double mach_f1 = 0;
  double edge_fidelity = 0;  // render / photo edge energy; +inf when the photo has none
};

struct ViewEval {
  std::string name;            // camera name
  int camera = 0;              // index into the camera set
  bool skipped = false;        // nothing to measure (see the top of this file)
  std::string skip_reason;
  size_t proxy_pixels = 0;     // pixels where the proxy is drawn
  size_t coverage_pixels = 0;  // the measured mask
  size_t eroded_pixels = 0;    // the mask eroded for the Mach band counts and SSIM
  size_t photo_mach_bands = 0; // Mach band pixels of the held-out photo in the eroded mask
  double bake_seconds = 0, render_seconds = 0;  // the bake; blends and rasterisation
  double metric_seconds = 0;                    // resampling the photo, metrics, images
  // The bake's stages (PipelineReport): the atlas is the same for every held-out view.
  double atlas_seconds = 0, split_seconds = 0, exposure_seconds = 0, sampling_seconds = 0;
  std::array<ModeMetrics, kEvalModeCount> modes;  // in kEvalModes order
};

struct EvalResult {
  std::vector<ViewEval> views;  // every evaluated view, skipped ones included, in camera order
  size_t measured_views = 0;    // views not skipped
  // Means over the measured views (edge fidelity over the finite ones).
  std::array<ModeMetrics, kEvalModeCount> mean;
  float texel_size = 0;         // metres per texel, as used by every bake
  bool texel_size_derived = false;
  int atlas_width = 0, atlas_height = 0;
  size_t valid_texels = 0;      // atlas texels or, for a volume bake, voxels
  bool volume = false;          // a volume bake (EvalOptions::pipeline.volume)
  double seconds = 0;           // the whole evaluation
  double bake_seconds = 0;      // the bakes' share
};

// `photos[i]` is cameras[i]'s photo (linear light, its camera's size). Errors: fewer than two
// cameras, bad options, a failing bake (message names the held-out camera), every evaluated view
// skipped, a side-by-side image that cannot be written, or cancellation through `progress`
// (stage "eval", fraction of views done).
Result<EvalResult> evaluate_leave_one_out(const Mesh& proxy, const std::vector<Camera>& cameras,
                                          const std::vector<Image>& photos, const EvalOptions& options,
                                          const ProgressFn& progress = {});

}  // namespace machtex
