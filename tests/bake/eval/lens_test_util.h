#pragma once
// Shared by the leave-one-out tests (tests/bake/eval/eval_test.cpp, tests/bake/cli/eval_test.cpp).

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include "runtime/camera.h"

namespace machtex::test {

// Normalised undistorted coordinates of a point of the real (distorted) photo: the inverse of
// Distortion::apply by Newton's method with a numerical Jacobian.
inline glm::dvec2 undistort_normalised(const Camera& cam, glm::dvec2 pixel) {
  const double dy = (pixel.y - cam.cy) / cam.fy;
  const glm::dvec2 d((pixel.x - cam.cx - cam.skew * dy) / cam.fx, dy);
  glm::dvec2 n = d;
  for (int it = 0; it < 50; ++it) {
    const glm::dvec2 r = cam.distortion.apply(n) - d;
    if (glm::length(r) < 1e-14) break;
    const double h = 1e-7;
    const glm::dvec2 jx = (cam.distortion.apply(n + glm::dvec2(h, 0)) - cam.distortion.apply(n)) / h;
    const glm::dvec2 jy = (cam.distortion.apply(n + glm::dvec2(0, h)) - cam.distortion.apply(n)) / h;
    const double det = jx.x * jy.y - jy.x * jx.y;
    n -= glm::dvec2(jy.y * r.x - jy.x * r.y, -jx.y * r.x + jx.x * r.y) / det;
  }
  EXPECT_LT(glm::length(cam.distortion.apply(n) - d), 1e-10);
  return n;
}

}  // namespace machtex::test
