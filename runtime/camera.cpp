#include "runtime/camera.h"

#include <cmath>
#include <sstream>

namespace machtex {

glm::dvec2 Distortion::apply(glm::dvec2 p) const {
  if (is_identity()) return p;
  const double x = p.x, y = p.y;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

bool Camera::project_camera(const glm::dvec3& xc, glm::dvec2* pixel) const {
  if (!(xc.z > 0)) return false;
  glm::dvec2 n = distortion.apply({xc.x / xc.z, xc.y / xc.z});
  *pixel = {fx * n.x + skew * n.y + cx, fy * n.y + cy};
  return true;
}

bool Camera::project(const glm::dvec3& world, glm::dvec2* pixel, double* depth) const {
  glm::dvec3 xc = to_camera(world);
  if (depth) *depth = xc.z;
  return project_camera(xc, pixel);
}

glm::dvec3 Camera::pixel_ray(const glm::dvec2& pixel) const {
  const double yn = (pixel.y - cy) / fy;
  const double xn = (pixel.x - cx - skew * yn) / fx;
  return glm::normalize(glm::transpose(R) * glm::dvec3(xn, yn, 1.0));
}

Status validate(const Camera& c) {
  auto fail = [&](const std::string& what) {
    return Status::error("camera '" + c.name + "': " + what);
  };
  if (c.width <= 0 || c.height <= 0) return fail("width and height must be positive");
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(c.fx) || !finite(c.fy) || !finite(c.cx) || !finite(c.cy) || !finite(c.skew))
    return fail("K has a non-finite value");
  if (!(c.fx > 0) || !(c.fy > 0)) return fail("focal lengths must be positive");
  for (int i = 0; i < 3; ++i) {
    if (!finite(c.t[i])) return fail("t has a non-finite value");
    for (int j = 0; j < 3; ++j)
      if (!finite(c.R[i][j])) return fail("R has a non-finite value");
  }
  const Distortion& d = c.distortion;
  for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6})
    if (!finite(v)) return fail("distortion has a non-finite value");
  glm::dmat3 rtr = glm::transpose(c.R) * c.R;
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(rtr[i][j] - (i == j ? 1.0 : 0.0)));
  if (worst > 1e-4) {
    std::ostringstream os;
    os << "R is not orthonormal (max |R^T R - I| = " << worst << ")";
    return fail(os.str());
  }
  if (glm::determinant(c.R) < 0) return fail("R is a reflection (det R < 0)");
  return Status::ok();
}

Camera look_at_camera(const std::string& name, int width, int height, double hfov_degrees,
                      const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up) {
  Camera c;
  c.name = name;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_degrees * M_PI / 180.0);
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  const glm::dvec3 z = glm::normalize(target - eye);   // forward
  const glm::dvec3 x = glm::normalize(glm::cross(z, up));  // right (up is -y)
  const glm::dvec3 y = glm::cross(z, x);               // down
  // Rows of R are the camera axes in world coordinates.
  glm::dmat3 rt(x, y, z);  // columns x, y, z = R^T
  c.R = glm::transpose(rt);
  c.t = -(c.R * eye);
  return c;
}

}  // namespace machtex
