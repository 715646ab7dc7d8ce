#pragma once
// Image filters shared by the frequency split and the metrics. Free functions over Image,
// multi-threaded with TBB; borders clamp to the edge.

#include <cstdint>
#include <vector>

#include "runtime/image.h"

namespace machtex {

// Separable Gaussian blur of every channel, kernel radius ceil(4 sigma), normalised.
Image gaussian_blur(const Image& in, float sigma);
// sigma^2 * Laplacian(G_sigma * in) of a single-channel image, from the analytic second
// derivatives of the Gaussian (separable, radius ceil(4 sigma)): the scale-normalised LoG.
Image scale_normalized_log(const Image& in, float sigma);
// Euclidean distance (pixels) from every pixel to the nearest pixel with seeds[i] != 0
// (Felzenszwalb-Huttenlocher exact EDT); +inf everywhere when there is no seed.
std::vector<float> distance_transform(const std::vector<uint8_t>& seeds, int width, int height);
// Binary erosion by a (2r+1)^2 square (Chebyshev radius r); pixels outside count as 0.
std::vector<uint8_t> erode(const std::vector<uint8_t>& mask, int width, int height, int radius);
// Binary dilation by a (2r+1)^2 square.
std::vector<uint8_t> dilate(const std::vector<uint8_t>& mask, int width, int height, int radius);

}  // namespace machtex
