#pragma once
// The metrics of DESIGN.md ("The Mach band metric", paper §6 and Fig. 5), with its frozen
// defaults. The same code measures every mode. Images in: linear-light RGB; the metrics read
// sRGB-encoded Rec. 709 luma in [0, 1]. Masks: width * height bytes, nonzero = inside.

#include <cstdint>
#include <vector>

#include "runtime/image.h"

namespace machtex {

struct MachBandOptions {
  float sigma = 1.5f;        // sigma_m, pixels
  float threshold = 0.02f;   // T, on |L(p) - L(q)|
  float match_radius = 2;    // Chebyshev pixels, for spurious / missing
  // The mask is eroded by ceil(3 sigma) + 1 pixels before counting.
};
int mach_erosion_radius(const MachBandOptions& options);

// The Mach band response of one image: L, the Mach band pixels, within the eroded mask.
struct MachBands {
  Image response;                // L = sigma^2 Laplacian(G_sigma * Y), 1 channel
  std::vector<uint8_t> bands;    // 1 on Mach band pixels (inside the eroded mask)
  std::vector<uint8_t> eroded;   // the eroded mask used
  size_t count = 0;              // number of Mach band pixels
  double edge_energy = 0;        // mean |L| over the eroded mask
};
// `luma` is sRGB-encoded luma (srgb_luma of a linear image). An empty mask means everywhere.
MachBands mach_bands(const Image& luma, const std::vector<uint8_t>& mask,
                     const MachBandOptions& options = {});

// Comparison of a render's Mach bands against ground truth's (both from mach_bands over the
// same mask).
struct MachComparison {
  size_t count = 0;         // render's Mach band pixels
  size_t truth_count = 0;   // ground truth's
  size_t spurious = 0;      // render bands with no truth band within match_radius
  size_t missing = 0;       // truth bands with no render band within match_radius
  double precision = 1;     // 1 - spurious / count (1 when count = 0)
  double recall = 1;        // 1 - missing / truth_count (1 when truth_count = 0)
  double f1 = 1;
  double edge_fidelity = 1; // render edge energy / truth edge energy (1 when both are 0)
};
MachComparison compare_mach_bands(const MachBands& render, const MachBands& truth,
                                  const MachBandOptions& options = {});

// PSNR (dB) over the mask on sRGB-encoded RGB in [0, 1]; +inf for identical images (reported as
// 99 by the tools).
double psnr(const Image& linear_a, const Image& linear_b, const std::vector<uint8_t>& mask);
// Mean SSIM (Wang et al. 2004: 11x11 Gaussian window sigma 1.5, K1 0.01, K2 0.03) on sRGB luma,
// averaged over `mask` (pass the eroded mask).
double ssim(const Image& luma_a, const Image& luma_b, const std::vector<uint8_t>& mask);

// Popping in texture space (DESIGN.md): for consecutive view textures (sRGB luma per texel) the
// fraction of `seen` texels whose luma changes by more than `threshold`; the result's
// percentile_95 is the reported figure.
struct PoppingOptions {
  float threshold = 0.1f;
};
struct Popping {
  std::vector<double> fractions;  // one per consecutive pair
  double percentile_95 = 0;
  double mean = 0;
};
// Accumulates pairs one at a time (so a whole path need not be kept in memory).
class PoppingMeter {
 public:
  explicit PoppingMeter(PoppingOptions options = {}) : options_(options) {}
  // `luma`: per texel sRGB luma of this view; `seen`: nonzero where some camera sees the texel.
  void add_view(const std::vector<float>& luma, const std::vector<uint8_t>& seen);
  Popping result() const;

 private:
  PoppingOptions options_;
  std::vector<float> previous_;
  std::vector<uint8_t> previous_seen_;
  std::vector<double> fractions_;
  bool has_previous_ = false;
};

// Linear interpolation percentile (p in [0, 100]) of values; 0 when empty.
double percentile(std::vector<double> values, double p);

}  // namespace machtex
