// The camera model (runtime/camera.h): OpenCV/COLMAP axes, the pixel-corner origin, projection
// and back-projection, validation.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "runtime/camera.h"

namespace machtex {
namespace {

Camera test_camera() {
  return look_at_camera("c", 640, 480, 60.0, glm::dvec3(1, -5, 2), glm::dvec3(0, 0, 1), glm::dvec3(0, 0, 1));
}

TEST(Camera, LookAtFollowsTheOpenCvAxes) {
  const Camera c = test_camera();
  EXPECT_TRUE(validate(c).is_ok());
  const glm::dvec3 eye(1, -5, 2);
  EXPECT_LT(glm::length(c.center() - eye), 1e-12);
  EXPECT_LT(glm::length(c.forward() - glm::normalize(glm::dvec3(0, 0, 1) - eye)), 1e-12);
  // The target projects to the principal point, which is the image centre in pixel-corner
  // coordinates (width / 2, height / 2).
  glm::dvec2 px;
  double depth;
  ASSERT_TRUE(c.project(glm::dvec3(0, 0, 1), &px, &depth));
  EXPECT_NEAR(px.x, 320.0, 1e-9);
  EXPECT_NEAR(px.y, 240.0, 1e-9);
  EXPECT_NEAR(depth, glm::length(glm::dvec3(0, 0, 1) - eye), 1e-12);
  // World up (+z) is image up (-y); +x of the camera is to the right of the viewing direction.
  glm::dvec2 above;
  ASSERT_TRUE(c.project(glm::dvec3(0, 0, 1.5), &above));
  EXPECT_LT(above.y, px.y);
  const glm::dvec3 right = glm::cross(c.forward(), glm::dvec3(0, 0, 1));
  glm::dvec2 to_right;
  ASSERT_TRUE(c.project(glm::dvec3(0, 0, 1) + 0.5 * glm::normalize(right), &to_right));
  EXPECT_GT(to_right.x, px.x);
  // Horizontal field of view: the image's left and right borders are at +-30 degrees.
  EXPECT_NEAR(c.fx, 320.0 / std::tan(30.0 * M_PI / 180.0), 1e-9);
}

TEST(Camera, PixelRayInvertsProjection) {
  Camera c = test_camera();
  c.skew = 1.5;
  c.cx += 3.25;
  c.fy *= 1.1;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const glm::dvec2 pixel(u(rng) * c.width, u(rng) * c.height);
    const glm::dvec3 d = c.pixel_ray(pixel);
    EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
    glm::dvec2 back;
    ASSERT_TRUE(c.project(c.center() + (1 + 9 * u(rng)) * d, &back));
    EXPECT_NEAR(back.x, pixel.x, 1e-8);
    EXPECT_NEAR(back.y, pixel.y, 1e-8);
  }
  glm::dvec2 px;
  EXPECT_FALSE(c.project(c.center() - c.forward(), &px)) << "behind the camera";
}

TEST(Camera, DistortionFollowsOpenCv) {
  Distortion d;
  EXPECT_TRUE(d.is_identity());
  EXPECT_EQ(d.apply({0.3, -0.2}), glm::dvec2(0.3, -0.2));
  d.k1 = 0.1;
  const glm::dvec2 p = d.apply({0.3, 0.4});  // r^2 = 0.25
  EXPECT_NEAR(p.x, 0.3 * 1.025, 1e-12);
  EXPECT_NEAR(p.y, 0.4 * 1.025, 1e-12);
  Distortion t;
  t.p1 = 0.01;
  const glm::dvec2 q = t.apply({0.3, 0.4});
  EXPECT_NEAR(q.x, 0.3 + 2 * 0.01 * 0.3 * 0.4, 1e-12);
  EXPECT_NEAR(q.y, 0.4 + 0.01 * (0.25 + 2 * 0.16), 1e-12);
}

TEST(Camera, ValidationNamesTheProblem) {
  auto message = [](Camera c) { return validate(c).message(); };
  Camera c = test_camera();
  c.width = 0;
  EXPECT_NE(message(c).find("width"), std::string::npos);
  c = test_camera();
  c.fx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("K"), std::string::npos);
  c = test_camera();
  c.fy = -1;
  EXPECT_NE(message(c).find("focal"), std::string::npos);
  c = test_camera();
  c.t.y = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(c).find("t has"), std::string::npos);
  c = test_camera();
  c.R[0][0] *= 1.01;
  EXPECT_NE(message(c).find("orthonormal"), std::string::npos);
  c = test_camera();
  c.R[0] = -c.R[0];
  EXPECT_NE(message(c).find("reflection"), std::string::npos);
  c = test_camera();
  c.distortion.k3 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("distortion"), std::string::npos);
  EXPECT_NE(message(c).find("'c'"), std::string::npos) << "names the camera";
}

}  // namespace
}  // namespace machtex
