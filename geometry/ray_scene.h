#pragma once
// The Embree ray scene of a mesh, behind a plain interface (no Embree types outside geometry/).
// One Embree device per process, with an error callback registered at the device boundary.
// Thread-safe for concurrent queries once built.

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

struct RayHit {
  bool hit = false;
  float t = 0;              // distance along the (unit) direction
  uint32_t triangle = 0;    // index into the mesh's triangles
  float u = 0, v = 0;       // barycentrics of corners 1 and 2
  glm::vec3 geometric_normal{0.f};  // unnormalised, Embree's convention (e1 x e2 orientation)
};

class RayScene {
 public:
  // Builds the scene from a mesh (which need not outlive it: the data is copied).
  static Result<RayScene> build(const Mesh& mesh);

  RayScene(RayScene&&) noexcept;
  RayScene& operator=(RayScene&&) noexcept;
  ~RayScene();

  // True when anything blocks the segment origin + t * dir, t in (t_near, t_far).
  bool occluded(const glm::vec3& origin, const glm::vec3& dir, float t_near, float t_far) const;
  RayHit intersect(const glm::vec3& origin, const glm::vec3& dir, float t_near = 0.f,
                   float t_far = 1e30f) const;

  // Packet forms (up to 16 rays, coherent rays are faster). valid[i] == 0 skips ray i;
  // results[i] is true (occluded) for skipped rays.
  void occluded16(const int valid[16], const glm::vec3 origin[16], const glm::vec3 dir[16],
                  float t_near, const float t_far[16], bool results[16]) const;
  void intersect16(const int valid[16], const glm::vec3 origin[16], const glm::vec3 dir[16],
                   RayHit hits[16]) const;

  size_t triangle_count() const;

 private:
  RayScene();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The default offset of a secondary ray's start from the surface it leaves (so that it does not
// hit its own triangle): 1e-4 of the mesh's bounding-box diagonal (1.4 mm on a 12 m x 8 m
// facade), or 1e-4 m for an empty mesh.
double default_ray_offset(const Mesh& mesh);

}  // namespace machtex
