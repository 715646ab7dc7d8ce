#pragma once
// The metrics of docs/method.md ("The Mach band metric", paper §6 and Fig. 5), with its frozen
// defaults. The same code measures every mode. Images in: linear-light RGB; the metrics read
// sRGB-encoded Rec. 709 luma in [0, 1] (srgb_luma, or the faster fast_srgb_luma of
// bake/image_filters.h). Masks: width * height bytes, nonzero = inside; an empty vector means
// the whole image. All functions are multi-threaded and deterministic for any thread count.
//
// Cost: every metric is a few separable passes over the frame, linear in its pixel count
// (mach_bands: a Gaussian of radius 3 sigma_m and a Laplacian, then one pass over 4-neighbours;
// ssim: five separable 11-tap blurs); tests/bench/filters_bench.cpp measures them
// (docs/benchmarks.md). A 720p RGB float frame is 11 MB: when malloc hands such a buffer back to the
// kernel and takes it again, every 4 KiB page faults anew, so tools that loop over frames want
// malloc to keep its memory (M_MMAP_THRESHOLD and M_TRIM_THRESHOLD raised, or tbbmalloc_proxy).

#include <cstdint>
#include <vector>

#include "runtime/image.h"

namespace machtex {

struct MachBandOptions {
  float sigma = 1.5f;        // sigma_m, pixels
  float threshold = 0.02f;   // T, on |L(p) - L(q)|
  float match_radius = 2;    // Chebyshev pixels, for spurious / missing (floored to an integer)
  // The mask is eroded by ceil(3 sigma) + 1 pixels before counting.
};
// ceil(3 sigma) + 1 (6 px for the default sigma 1.5).
int mach_erosion_radius(const MachBandOptions& options);

// The Mach band response of one image: L, the Mach band pixels, within the eroded mask.
//   L = sigma^2 Laplacian(G_sigma * Y) (scale_normalized_log).
//   p is a Mach band pixel when, for some 4-neighbour q with p and q both inside the eroded mask,
//   L(p) and L(q) differ in sign (sign in {-1, 0, +1}) and |L(p) - L(q)| > T, and p is the
//   pixel of the pair with the smaller |L| (ties: the first in raster order); each pixel counts
//   once (zero_crossings of bake/image_filters.h).
//   The eroded mask is erode(mask, mach_erosion_radius); pixels outside the image count as
//   outside the mask, so the image border (where the clamped LoG is not a real response) is
//   always excluded, also for an empty (= whole image) mask.
struct MachBands {
  Image response;                // L = sigma^2 Laplacian(G_sigma * Y), 1 channel
  std::vector<uint8_t> bands;    // 1 on Mach band pixels (inside the eroded mask)
  std::vector<uint8_t> eroded;   // the eroded mask used (0/1)
  size_t count = 0;              // number of Mach band pixels
  size_t eroded_count = 0;       // number of pixels in the eroded mask
  double edge_energy = 0;        // mean |L| over the eroded mask (0 when it is empty)
};
// `luma` is sRGB-encoded luma (srgb_luma of a linear image). An empty mask means everywhere.
MachBands mach_bands(const Image& luma, const std::vector<uint8_t>& mask,
                     const MachBandOptions& options = {});

// Comparison of a render's Mach bands against ground truth's (both from mach_bands over the
// same mask). A render band pixel is spurious when no truth band pixel lies within Chebyshev
// distance match_radius; a truth band pixel is missing likewise. Empty sets: precision is 1 when
// the render has no bands, recall is 1 when the truth has none; F1 = 2PR / (P + R), 0 when
// P + R = 0 (so a render that blurs every true edge away scores F1 = 0, and two band-free images
// score 1).
struct MachComparison {
  size_t count = 0;         // render's Mach band pixels
  size_t truth_count = 0;   // ground truth's
  size_t spurious = 0;      // render bands with no truth band within match_radius
  size_t missing = 0;       // truth bands with no render band within match_radius
  double precision = 1;     // 1 - spurious / count (1 when count = 0)
  double recall = 1;        // 1 - missing / truth_count (1 when truth_count = 0)
  double f1 = 1;
  double edge_fidelity = 1; // render edge energy / truth edge energy (1 when both are 0,
                            // +inf when only the truth's is 0)
};
MachComparison compare_mach_bands(const MachBands& render, const MachBands& truth,
                                  const MachBandOptions& options = {});

// The spurious Mach band pixels of `render` (as in compare_mach_bands: no truth band pixel
// within match_radius) that lie inside `region` (width * height bytes, nonzero = inside): the
// count along the t_m transition lines when `region` is a band around them (the demo's
// transition_spurious). 0 for an empty region.
size_t spurious_mach_bands_in(const MachBands& render, const MachBands& truth,
                              const std::vector<uint8_t>& region, const MachBandOptions& options = {});

// PSNR (dB) over the mask on sRGB-encoded RGB in [0, 1] (values clamped; grey images as one
// channel; a fourth channel ignored): 10 log10(1 / MSE), the MSE over every channel of every
// mask pixel. +inf for identical images (reported as 99 by the tools); NaN when the mask selects
// no pixel.
double psnr(const Image& linear_a, const Image& linear_b, const std::vector<uint8_t>& mask);
// The same on images already sRGB-encoded (fast_srgb_encode): a frame encoded once serves both
// PSNR and the luma of the other metrics (rec709_luma), saving half the encoding work.
double psnr_srgb(const Image& srgb_a, const Image& srgb_b, const std::vector<uint8_t>& mask);
// Mean SSIM (Wang, Bovik, Sheikh, Simoncelli, "Image quality assessment: from error visibility
// to structural similarity", IEEE TIP 2004) on sRGB luma, averaged over `mask` (pass the eroded
// mask). Local statistics under an 11x11 Gaussian window (sigma 1.5, normalised to sum 1, borders
// clamped), dynamic range L = 1, C1 = (0.01 L)^2, C2 = (0.03 L)^2:
//   SSIM = (2 mu_a mu_b + C1)(2 sigma_ab + C2) / ((mu_a^2 + mu_b^2 + C1)(sigma_a^2 + sigma_b^2 + C2)).
// 1 for identical images; NaN when the mask selects no pixel.
double ssim(const Image& luma_a, const Image& luma_b, const std::vector<uint8_t>& mask);

// Per-frame evaluation against ground truth, what the demo measures for every frame of a path
// in every mode, at the least cost: the truth's side is prepared once per frame and reused for
// every render compared with it, each image is sRGB-encoded once (shared by PSNR and the luma),
// and the mask is eroded once. Results equal the separate functions above (psnr over the mask,
// ssim over the eroded mask, mach_bands / compare_mach_bands), with luma from fast_srgb_luma.
struct TruthFrame {
  Image srgb;                  // sRGB-encoded ground truth (fast_srgb_encode; 11 MB at 720p RGB)
  Image luma;                  // its Rec. 709 luma
  MachBands bands;             // mach_bands(luma, mask)
  std::vector<uint8_t> mask;   // the coverage mask the frame is measured in (empty = everywhere)
};
TruthFrame prepare_truth_frame(const Image& truth_linear, std::vector<uint8_t> mask,
                               const MachBandOptions& options = {});
struct FrameMetrics {
  MachBands render;          // the render's Mach band response and pixels (in truth.mask)
  MachComparison mach;       // against the truth's bands
  double psnr = 0;           // dB, sRGB RGB over truth.mask
  double ssim = 0;           // luma, over the eroded mask
};
// render_linear: the same size and channel count as the truth.
FrameMetrics measure_frame(const Image& render_linear, const TruthFrame& truth,
                           const MachBandOptions& options = {});

// Popping in texture space (docs/method.md "The Mach band metric"): for consecutive view textures (sRGB luma per texel) the
// fraction of `seen` texels whose luma changes by more than `threshold`; the result's
// percentile_95 is the reported figure.
struct PoppingOptions {
  float threshold = 0.1f;  // sRGB luma change (strictly greater counts)
};
struct Popping {
  std::vector<double> fractions;  // one per consecutive pair
  double percentile_95 = 0;       // percentile(fractions, 95); 0 with fewer than two views
  double mean = 0;                // 0 with fewer than two views
};
// Accumulates pairs one at a time (so a whole path need not be kept in memory).
class PoppingMeter {
 public:
  explicit PoppingMeter(PoppingOptions options = {}) : options_(options) {}
  // `luma`: per texel sRGB luma of this view; `seen`: nonzero where some camera sees the texel
  // (empty = every texel). The pair's fraction is (texels seen in both views whose luma changed
  // by more than the threshold) / (texels seen in both views), 0 when none is. Every view must
  // have as many texels as the first.
  void add_view(const std::vector<float>& luma, const std::vector<uint8_t>& seen);
  Popping result() const;
  void reset() { has_previous_ = false; fractions_.clear(); }

 private:
  PoppingOptions options_;
  std::vector<float> previous_;
  std::vector<uint8_t> previous_seen_;
  std::vector<double> fractions_;
  bool has_previous_ = false;
};

// Linear interpolation percentile (p in [0, 100], clamped) of values, numpy's default: sorted
// v, rank p/100 (n - 1), interpolated between its neighbours; 0 when empty.
double percentile(std::vector<double> values, double p);

}  // namespace machtex
