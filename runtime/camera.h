#pragma once
// The camera model shared by the asset, the rasteriser, the baker and every importer.
//
// Pinhole with optional lens distortion, OpenCV/COLMAP convention (docs/method.md "Conventions"):
//   x_c = R * X + t            (R world-to-camera, +z forward, +x right, +y down)
//   (x', y') = distort(x_c.x / x_c.z, x_c.y / x_c.z)
//   pixel = (fx * x' + skew * y' + cx, fy * y' + cy)
// in continuous image coordinates whose origin is the top-left *corner* of the top-left pixel,
// so that pixel's centre is (0.5, 0.5). Importers convert other conventions on the way in.

#include <glm/glm.hpp>

#include <string>

#include "runtime/status.h"

namespace machtex {

// OpenCV's rational model: k1..k6 radial, p1 p2 tangential. All zero = none.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  bool is_identity() const {
    return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0 && k4 == 0 && k5 == 0 && k6 == 0;
  }
  // Normalised image coordinates (x/z, y/z) -> distorted normalised coordinates.
  glm::dvec2 apply(glm::dvec2 xy) const;
};

struct Camera {
  std::string name;   // unique within a camera set
  std::string image;  // photograph path (relative to the camera file's folder in files)
  int width = 0;      // pixels
  int height = 0;     // pixels
  double fx = 0, fy = 0;  // focal lengths in pixels
  double cx = 0, cy = 0;  // principal point, pixel-corner origin (see above)
  double skew = 0;
  glm::dmat3 R{1.0};  // world-to-camera rotation (GLM is column-major: R[col][row])
  glm::dvec3 t{0.0};  // world-to-camera translation
  Distortion distortion;

  glm::dvec3 center() const { return -(glm::transpose(R) * t); }
  glm::dvec3 to_camera(const glm::dvec3& world) const { return R * world + t; }
  // Viewing direction (+z of the camera) in world coordinates.
  glm::dvec3 forward() const { return glm::transpose(R) * glm::dvec3(0, 0, 1); }

  // Camera-space point -> pixel; false when behind the camera (z <= 0).
  bool project_camera(const glm::dvec3& xc, glm::dvec2* pixel) const;
  // World point -> pixel and depth (camera-space z); false when behind the camera.
  bool project(const glm::dvec3& world, glm::dvec2* pixel, double* depth = nullptr) const;
  // Pixel -> unit world-space direction of the pinhole ray through it (distortion ignored:
  // the synthetic renderer and the rasteriser use undistorted cameras).
  glm::dvec3 pixel_ray(const glm::dvec2& pixel) const;
};

// Finite values, positive size and focal lengths, R orthonormal with det +1 (tolerance 1e-4).
// The message names the camera.
Status validate(const Camera& camera);

// A camera at `eye` looking at `target` with world up `up`, horizontal field of view in degrees,
// principal point at the image centre.
Camera look_at_camera(const std::string& name, int width, int height, double hfov_degrees,
                      const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up);

}  // namespace machtex
