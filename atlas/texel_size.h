#pragma once
// The atlas texel size derived from the photos: per surface point, the finest
// footprint among the cameras that see it; the median over points. A camera pixel at depth z
// covers z / f metres across the ray; on a surface tilted by theta from the ray its footprint
// has area (z / f)^2 / cos(theta), i.e. a side of (z / f) / sqrt(cos(theta)).

#include <vector>

#include "geometry/mesh.h"
#include "geometry/ray_scene.h"
#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

struct TexelSizeOptions {
  size_t sample_count = 20000;  // surface points, spread over the triangles by area
  double ray_offset = 0;        // metres; 0 = default_ray_offset(mesh)
};

// Metres per texel; an error when no camera sees any of the proxy.
Result<float> derive_texel_size(const Mesh& proxy, const RayScene& scene,
                                const std::vector<Camera>& cameras,
                                const TexelSizeOptions& options = {});

}  // namespace machtex
