#pragma once
// Silhouettes for the visual hull (geometry/visual_hull.h): from a photograph by a threshold and
// a morphological clean-up, or read from a mask image. Masks are width * height bytes,
// row-major, row 0 at the top, 1 = object, 0 = background.
//
// The Middlebury recipe for their dark-background sets (dinoSparseRing README): threshold at
// 0.19 on values in [0, 1], dilate by 10 pixels, erode by 7 (a net 3-pixel dilation that fills
// shadows and keeps the silhouette conservative).

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

enum class SilhouetteChannel {
  max,   // max(R, G, B): a dark pixel of any hue stays object (conservative; the default)
  luma,  // Rec. 709 luma
};

struct SilhouetteOptions {
  // Object where the channel, sRGB-encoded in [0, 1] (the file's code value / 255 for 8-bit
  // photos, as Matlab reads them), exceeds this. [0, 1).
  float threshold = 0.19f;
  SilhouetteChannel channel = SilhouetteChannel::max;
  int dilate = 0;  // pixels, >= 0: disc (Euclidean radius) dilation, applied first
  int erode = 0;   // pixels, >= 0: disc erosion, applied after the dilation
};

// Options in range; the message names the field.
Status validate(const SilhouetteOptions& options);

// Binary morphology with a disc of Euclidean radius `radius` pixels (pixel centres within the
// radius; exact distance transform). Pixels beyond the image border count as neither object
// nor background: erosion does not eat in from the frame, where an object may leave the image.
// radius <= 0 returns the mask as 0/1.
std::vector<uint8_t> dilate_disc(const std::vector<uint8_t>& mask, int width, int height, int radius);
std::vector<uint8_t> erode_disc(const std::vector<uint8_t>& mask, int width, int height, int radius);

// Threshold, then dilate, then erode, of a linear-light photo (grey, RGB or RGBA; alpha ignored).
std::vector<uint8_t> threshold_silhouette(const Image& linear_photo, const SilhouetteOptions& options);

// Reads a photo and thresholds it; the photo must have the camera's size. Errors name the file
// and the camera.
Result<std::vector<uint8_t>> photo_silhouette(const std::string& photo_path, const Camera& camera,
                                              const SilhouetteOptions& options);

// Reads a mask image (any format OpenImageIO reads; a pixel is object where any colour channel
// is nonzero; alpha is ignored); it must have the camera's size. Errors name the file and the camera.
Result<std::vector<uint8_t>> read_silhouette_mask(const std::string& mask_path, const Camera& camera);

}  // namespace machtex
