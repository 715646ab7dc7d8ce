#pragma once
// Loading the photographs named by a camera set: decoded to linear light, checked against their
// cameras (the file exists, decodes, and has the camera's size).

#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

// Loads every camera's image (RGB, linear light), in parallel. Errors name the file and camera.
Result<std::vector<Image>> load_photos(const std::vector<Camera>& cameras);

}  // namespace machtex
