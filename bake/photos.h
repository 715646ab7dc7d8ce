#pragma once
// Loading the photographs named by a camera set: decoded to linear light, checked against their
// cameras (the file exists, decodes, and has the camera's size).

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

// Loads every camera's image (RGB, linear light), in parallel. Errors name the file and camera.
// With `alpha_masks`, a photo that has an alpha channel (RGBA or grey + alpha) also gives its
// mask there: usable where alpha >= 0.5 (transparent = occluder or background); photos without
// alpha get an empty entry. Without it, alpha channels are dropped.
Result<std::vector<Image>> load_photos(const std::vector<Camera>& cameras,
                                       std::vector<std::vector<uint8_t>>* alpha_masks = nullptr);

// Per pixel, usable in both: the intersection of two mask sets (per camera; an empty set or an
// empty entry means "everything usable"). Sizes of two non-empty entries must agree.
std::vector<std::vector<uint8_t>> intersect_masks(std::vector<std::vector<uint8_t>> a,
                                                  const std::vector<std::vector<uint8_t>>& b);

// Per camera, its mask from `folder`: the file with the photo's file name, or else the photo's
// stem with .png; a pixel is usable where any colour channel is nonzero (black = occluder or
// background). Every camera needs one, of its photo's size. Errors name the file and camera.
Result<std::vector<std::vector<uint8_t>>> load_masks(const std::vector<Camera>& cameras, const std::string& folder);
// The mask file load_masks reads for a camera: `folder`/<photo file name> when it exists, else
// `folder`/<photo stem>.png (which may not exist either).
std::string mask_path_for(const Camera& camera, const std::string& folder);

}  // namespace machtex
