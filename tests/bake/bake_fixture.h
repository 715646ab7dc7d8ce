#pragma once
// A tiny scene built in code for the bake tests: a textured plane in y = 0 facing -y, cameras
// in front of it, and "photographs" ray-cast from the same plane (so they agree with the proxy).

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/camera.h"
#include "runtime/image.h"

namespace machtex::test {

// Plane x in [x0, x0 + w], z in [0, h], uv (0,0) at the top-left.
inline Mesh textured_plane(float x0, float w, float h) {
  Mesh m;
  m.positions = {{x0, 0, h}, {x0 + w, 0, h}, {x0 + w, 0, 0}, {x0, 0, 0}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 3, 2, 0, 2, 1};
  return m;
}

// Linear-light albedo of the painted plane at (x, z): soft stripes plus a sharp-edged square.
inline glm::vec3 plane_pattern(float x, float z) {
  const float stripes = 0.5f + 0.3f * std::sin(2.f * x) * std::cos(1.3f * z);
  const bool square = x > 0.5f && x < 1.5f && z > 1.0f && z < 2.0f;
  return square ? glm::vec3(0.9f, 0.2f, 0.1f) : glm::vec3(stripes, 0.6f * stripes, 0.3f);
}

// A photograph by `cam`, 2x2 supersampled: `shade(centre, ray)` gives the linear colour seen along
// a ray, or false for background (black). `ray`, when given, maps a pixel position to the world
// direction recorded there (a lens model, say); by default the pinhole ray (cam.pixel_ray).
inline Image photograph(const Camera& cam,
                        const std::function<bool(const glm::dvec3&, const glm::dvec3&, glm::vec3&)>& shade,
                        const std::function<glm::dvec3(const glm::dvec2&)>& ray = {}) {
  Image img(cam.width, cam.height, 3);
  const glm::dvec3 c = cam.center();
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::vec3 acc(0);
      for (int s = 0; s < 4; ++s) {
        const glm::dvec2 px(x + 0.25 + 0.5 * (s & 1), y + 0.25 + 0.5 * (s >> 1));
        glm::vec3 v;
        if (shade(c, ray ? ray(px) : cam.pixel_ray(px), v)) acc += v;
      }
      img.set_rgb(x, y, acc / 4.f);
    }
  return img;
}

// The plane seen by `cam`; background (no hit) is black.
inline Image photograph_plane(const Camera& cam, float x0, float w, float h,
                              const std::function<glm::dvec3(const glm::dvec2&)>& ray = {}) {
  return photograph(
      cam,
      [&](const glm::dvec3& c, const glm::dvec3& d, glm::vec3& v) {
        if (!(d.y > 0)) return false;
        const glm::dvec3 p = c + (-c.y / d.y) * d;
        if (p.x < x0 || p.x > x0 + w || p.z < 0 || p.z > h) return false;
        v = plane_pattern(float(p.x), float(p.z));
        return true;
      },
      ray);
}

inline std::vector<Camera> plane_cameras(int count, int width = 160, int height = 120) {
  std::vector<Camera> cams;
  for (int i = 0; i < count; ++i) {
    const double az = (count == 1 ? 0.0 : -0.5 + 1.0 * i / (count - 1));
    const glm::dvec3 eye(1.0 + 5.0 * std::sin(az), -5.0 * std::cos(az), 1.6);
    cams.push_back(look_at_camera("cam_" + std::to_string(i), width, height, 50.0, eye,
                                  glm::dvec3(1.0, 0.0, 1.5), glm::dvec3(0, 0, 1)));
  }
  return cams;
}

// A wall with a step that the plane proxy textured_plane(0, 2, 1.5) (y = 0) does not model: for
// x < 1 it stands 6 cm proud of the proxy (towards the cameras, -y), for x >= 1 it is 4 cm
// recessed, its vertical face at the step grey; a block texture of 3 cm cells, grey levels from a
// hash, gives texture and edges everywhere. Without `step` the wall is the proxy itself.
inline float step_wall_height(float x, bool step) {
  if (!step) return 0.f;
  return x < 1.f ? 0.06f : -0.04f;
}
inline glm::vec3 step_wall_blocks(float x, float z) {
  const int i = int(std::floor(x / 0.03f)), j = int(std::floor(z / 0.03f));
  uint32_t h = uint32_t(i) * 73856093u ^ uint32_t(j) * 19349663u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  const float g = 0.1f + 0.8f * float(h & 1023u) / 1023.f;
  return glm::vec3(g, 0.9f * g, 0.8f * g);
}
inline Image photograph_step_wall(const Camera& cam, bool step) {
  return photograph(cam, [&](const glm::dvec3& c, const glm::dvec3& d, glm::vec3& v) {
    if (!(d.y > 0)) return false;
    const double ya = -step_wall_height(0.5f, step), yb = -step_wall_height(1.5f, step);
    const glm::dvec3 pa = c + ((ya - c.y) / d.y) * d;
    const glm::dvec3 pb = c + ((yb - c.y) / d.y) * d;
    v = glm::vec3(0.5f);
    if (!step || pa.x < 1.0) v = step_wall_blocks(float(pa.x), float(pa.z));
    else if (pb.x >= 1.0) v = step_wall_blocks(float(pb.x), float(pb.z));
    return true;
  });
}
// Cameras 2.5 m in front of the wall, azimuths -0.45..0.45 rad, heights alternating.
inline std::vector<Camera> step_wall_cameras(int count = 5, int width = 320, int height = 240) {
  std::vector<Camera> cams;
  for (int i = 0; i < count; ++i) {
    const double az = count == 1 ? 0.0 : -0.45 + 0.9 * i / double(count - 1);
    const glm::dvec3 eye(1.0 + 2.5 * std::sin(az), -2.5 * std::cos(az), 0.75 + 0.2 * (i % 2));
    cams.push_back(look_at_camera("cam_" + std::to_string(i), width, height, 50.0, eye, glm::dvec3(1.0, 0.0, 0.75),
                                  glm::dvec3(0, 0, 1)));
  }
  return cams;
}

}  // namespace machtex::test
