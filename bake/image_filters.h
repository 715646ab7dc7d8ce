#pragma once
// Image filters shared by the frequency split and the metrics. Free functions over Image,
// multi-threaded with TBB, deterministic for any thread count; borders clamp to the edge
// (the pixel beyond the border repeats the border pixel). Distances and radii are in pixels.

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "runtime/image.h"

namespace machtex {

// Separable Gaussian blur of every channel. The kernel is exp(-i^2 / (2 sigma^2)) sampled at the
// integers |i| <= radius and normalised to sum 1, so constants are preserved (exactly: the sum is
// taken over differences to the centre pixel) and, away from the border, so is the mean.
// sigma <= 0 or radius <= 0 returns a copy. The radius is capped at the image's larger side.
Image gaussian_blur(const Image& in, float sigma, int radius);
// As above with radius ceil(4 sigma).
Image gaussian_blur(const Image& in, float sigma);
// The same blur delivered one output row at a time, so a caller can consume it without storing
// it: sink(y, row) receives row y (width * channels floats, valid during the call) for every y
// with rows[y] != 0 (rows: one entry per image row; empty = all), each once, from several
// threads at a time. Rows not asked for cost nothing.
void gaussian_blur_rows(const Image& in, float sigma, int radius, const std::vector<uint8_t>& rows,
                        const std::function<void(int y, const float* row)>& sink);

// The scale-normalised Laplacian of Gaussian sigma^2 * Laplacian(G_sigma * in) of a
// single-channel image, separable: sigma^2 * (g''(x) g(y) + g(x) g''(y)), radius ceil(4 sigma)
// (capped like the blur's).
// g is the normalised sampled Gaussian above. g'' is the analytic second derivative
// (x^2/sigma^4 - 1/sigma^2) G(x), sampled and then made exact on low-order polynomials:
// it is applied as sum_{i>0} d_i (f(x-i) + f(x+i) - 2 f(x)), which is exactly 0 on constants
// (and on linear ramps, being symmetric), with the d_i scaled so that sum_{i>0} d_i i^2 = 1,
// i.e. the discrete second derivative of x^2 is exactly 2 (the truncated sampled kernel misses
// that by ~1e-3). Hence: 0 on constants and ramps, sigma^2 (2a + 2b) on a x^2 + b y^2 + c xy.
Image scale_normalized_log(const Image& in, float sigma);

// Marr-Hildreth zero crossings of a single-channel response L (docs/method.md "The Mach band metric"): for every
// 4-neighbour pair (p, q) whose signs differ (sign in {-1, 0, +1}, so that a crossing exactly
// on a pixel, where L = 0, is found on that pixel) with |L(p) - L(q)| > threshold, the pixel of
// the pair with the smaller |L| is marked (on a tie, the first in raster order). A pixel is
// marked once however many pairs select it; the result does not depend on L's polarity. Only
// pairs with both pixels inside `mask` count (empty = everywhere).
// Returns width * height bytes, 1 on marked pixels.
std::vector<uint8_t> zero_crossings(const Image& response, float threshold,
                                    const std::vector<uint8_t>& mask = {});

// Euclidean distance (pixels) from every pixel to the nearest pixel with seeds[i] != 0
// (Felzenszwalb-Huttenlocher exact EDT); +inf everywhere when there is no seed. Distances above
// max_distance are reported as +inf (and cost less to compute: only seeds within max_distance
// of a row take part in it).
std::vector<float> distance_transform(const std::vector<uint8_t>& seeds, int width, int height,
                                      float max_distance = std::numeric_limits<float>::infinity());
// Binary erosion by a (2r+1)^2 square (Chebyshev radius r); pixels outside count as 0, so pixels
// within r of the image border are always eroded. O(n) in the pixel count for any r (separable:
// runs of set pixels along rows, sliding counts down columns). r <= 0 returns the mask as 0/1.
std::vector<uint8_t> erode(const std::vector<uint8_t>& mask, int width, int height, int radius);
// Binary dilation by a (2r+1)^2 square; pixels outside count as 0. O(n) for any r.
std::vector<uint8_t> dilate(const std::vector<uint8_t>& mask, int width, int height, int radius);

// srgb_luma (runtime/image.h), multi-threaded: sRGB-encoded Rec. 709
// luma in [0, 1] of a linear-light grey (1 channel) or RGB(A) image; alpha is ignored.
// Use it for per-frame metrics: the exact srgb_luma takes ~3x the CPU time, on one thread.
Image fast_srgb_luma(const Image& linear);
// linear_to_srgb_fast (runtime/image.h) on every colour channel of a linear-light image (alpha copied as is).
Image fast_srgb_encode(const Image& linear);
// Rec. 709 luma of an image's values as they are (grey: the channel itself); on an sRGB-encoded
// image (fast_srgb_encode) this equals fast_srgb_luma of the linear one.
Image rec709_luma(const Image& image);

}  // namespace machtex
