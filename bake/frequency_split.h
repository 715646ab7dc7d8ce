#pragma once
// The frequency split of a photograph (paper §7; docs/method.md "The frequency split"):
//   1. Marr-Hildreth edges on the sRGB-encoded Rec. 709 luma: zero crossings of
//      L = sigma_e^2 * Laplacian(G_sigma_e * Y) whose slope |L(p) - L(q)| between 4-neighbours
//      exceeds `edge_threshold`.
//   2. The edge map dilated to a region of radius `region_radius` around each edge, feathered
//      over `feather` pixels beyond it, giving a soft mask alpha in [0, 1]: with d the exact
//      Euclidean distance to the nearest edge pixel, alpha = 1 for d <= R, 0 for d >= R + F and
//      1 - smoothstep((d - R) / F) between (C1, so t_n has no kink at the region's border).
//   3. t_n = alpha * (G_sigma_g * t) + (1 - alpha) * t, in linear light: free of Mach-band
//      producing edges, with no step at the region's border.
//   4. t_m = t - t_n, signed, zero far from edges.

#include <cstdint>
#include <functional>
#include <vector>

#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

struct SplitOptions {
  float sigma_e = 1.5f;          // pixels; Marr-Hildreth scale (the metric's sigma_m)
  float edge_threshold = 0.01f;  // minimum |L(p) - L(q)| across a zero crossing (half the
                                 // metric's T = 0.02, so every edge the metric sees is caught)
  float sigma_g = 4.5f;          // pixels; the blur of t_n inside the region (3 sigma_e: a blurred
                                 // step's zero-crossing slope at sigma_m falls under T for any
                                 // contrast <= 1; measured on sRGB luma, steps from near black
                                 // to white need sigma_g >= 3, so the default has a 1.5x margin)
  float region_radius = 0;       // pixels; alpha = 1 within it; 0 = 2.5 * sigma_g
  float feather = 0;             // pixels; alpha falls to 0 over this band; 0 = sigma_g
  // Optional: derive sigma_e from a viewing condition instead (pixels per degree of visual
  // angle and the eye's cut-off in cycles per degree); 0 = use sigma_e as given. Both or neither.
  float pixels_per_degree = 0;
  float cutoff_cycles_per_degree = 0;
};

// sigma_e after applying the optional viewing-condition derivation: the Gaussian whose frequency
// response exp(-2 pi^2 sigma^2 f^2) has fallen to one half at the cut-off
// f_c = cutoff_cycles_per_degree / pixels_per_degree cycles per pixel, i.e.
//   sigma_e = sqrt(2 ln 2) / (2 pi f_c) = 0.1874 * pixels_per_degree / cutoff_cycles_per_degree.
// (60 px/degree and a 30 cycles/degree cut-off give 0.37 px; 120 px/degree and 8 c/deg, 2.8 px.)
float effective_sigma_e(const SplitOptions& options);
// region_radius and feather with their 0 = default rules applied.
float effective_region_radius(const SplitOptions& options);
float effective_feather(const SplitOptions& options);
// Rejects non-finite values, sigma_e, edge_threshold or sigma_g <= 0, negative region_radius or
// feather, and a viewing condition given by half (or with a negative value); the message names
// the parameter and its value.
Status validate(const SplitOptions& options);

struct SplitResult {
  Image t_n;                    // linear light, same size and channels as the input
  Image t_m;                    // linear light, signed
  std::vector<uint8_t> edges;   // width * height, 1 on Marr-Hildreth edge pixels
  Image alpha;                  // 1 channel, the feathered region mask
  float sigma_e = 0;            // the effective parameters used (pixels)
  float region_radius = 0;
  float feather = 0;
};

// Splits a linear-light image (1, 3 or 4 channels; alpha, if present, is copied to t_n and zero
// in t_m, and takes no part in the blur). Multi-threaded, deterministic. Where alpha = 0,
// t_n == t and t_m == 0 exactly. Errors: invalid options (validate), an empty image, or a
// channel count other than 1, 3, 4.
Result<SplitResult> frequency_split(const Image& linear, const SplitOptions& options = {});

// The same split of a linear-light RGB photo computed in horizontal bands, for photos too large
// to hold the whole-image split's full-size float temporaries (large photo sets: for a 24 MP
// photo they come to about 750 MB besides the photo and the result). read_rows(y0, y1, rgb) delivers rows [y0, y1) of the photo
// (width * (y1 - y0) * 3 floats); bands of `band_rows` output rows are read with
// split_band_margin() rows more above and below, which cover every filter's support (the
// zero-crossing pairs of the LoG at sigma_e, the region radius plus feather, the blur at
// sigma_g), so that every value is the whole-image split's, bit for bit. Photos that one band
// would cover, or narrower than a filter's radius (whose kernels are capped by the image's larger
// side), are split whole. Writes t_n rgb, t_m rgb per pixel (SplitPhoto's layout, baker.h) into
// tn_tm: width * height * 6 floats, caller-owned. Besides tn_tm, memory is about
// (band_rows + 2 * margin) * width * 30 bytes (100 MB for 6000 pixels wide). Errors: invalid options, an empty size,
// read_rows' own errors (returned as they are).
using RowReader = std::function<Status(int y0, int y1, float* rgb)>;
Status frequency_split_rows(int width, int height, const RowReader& read_rows,
                            const SplitOptions& options, float* tn_tm, int band_rows = 512);
// Rows of context a band needs above and below its own for `options` (valid options).
int split_band_margin(const SplitOptions& options);

// Marr-Hildreth edge map of a single-channel image (already sRGB-encoded luma):
// zero_crossings(scale_normalized_log(luma, sigma), threshold) over the whole image. Borders
// clamp, so a gradient steep in sRGB that meets the image border (a linear-light ramp rising
// from black, say) reads as a kink there and may be marked.
std::vector<uint8_t> marr_hildreth_edges(const Image& luma, float sigma, float threshold);

}  // namespace machtex
