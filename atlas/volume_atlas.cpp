// The volumetric texture space (atlas/atlas.h build_volume_atlas).

#include <algorithm>
#include <cmath>

#include "atlas/atlas.h"
#include "geometry/volume.h"
#include "runtime/voxel_index.h"

namespace machtex {

Result<Atlas> build_volume_atlas(const Mesh& mesh, float voxel_size, std::vector<SurfaceVoxel> voxels) {
  if (voxels.size() >= (uint64_t(1) << 32))
    return Status::error("volume texture space: " + std::to_string(voxels.size()) + " voxels exceed 2^32 texels");
  auto coord = [](const SurfaceVoxel& v) { return glm::ivec3(v.x, v.y, v.z); };
  std::sort(voxels.begin(), voxels.end(),
            [&](const SurfaceVoxel& a, const SurfaceVoxel& b) { return voxel_record_less(coord(a), coord(b)); });
  Atlas a;
  a.width = int(kVolumeRowTexels);
  a.height = int(std::max<size_t>(1, (voxels.size() + kVolumeRowTexels - 1) / kVolumeRowTexels));
  a.page_height = a.height;
  a.pages = 1;
  a.texel_size = voxel_size;
  a.mesh = mesh;
  a.mesh.uvs.assign(mesh.positions.size(), glm::vec2(0.f));
  a.source_triangle.resize(mesh.triangle_count());
  for (size_t t = 0; t < a.source_triangle.size(); ++t) a.source_triangle[t] = uint32_t(t);
  a.triangle_chart.assign(mesh.triangle_count(), 0u);
  a.valid.assign(size_t(a.width) * size_t(a.height), 0);
  a.texels.resize(voxels.size());
  std::vector<glm::ivec3> order(voxels.size());
  for (size_t r = 0; r < voxels.size(); ++r) {
    const SurfaceVoxel& v = voxels[r];
    order[r] = coord(v);
    TexelSample& s = a.texels[r];
    s.texel = uint32_t(r);
    s.position = v.point;
    a.valid[r] = 1;
    if (v.normal != glm::vec3(0.f)) {  // a level set's voxel: its gradient, no triangle
      s.triangle = 0;
      s.barycentric = glm::vec3(1.f, 0.f, 0.f);
      s.normal = v.normal;
      continue;
    }
    if (v.triangle >= mesh.triangle_count()) return Status::error("volume texture space: a voxel names no triangle");
    s.triangle = v.triangle;
    // Barycentric coordinates of the point in its triangle (it lies on the triangle).
    const glm::dvec3 p0(mesh.vertex(v.triangle, 0)), p1(mesh.vertex(v.triangle, 1)), p2(mesh.vertex(v.triangle, 2));
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0, q = glm::dvec3(v.point) - p0;
    const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
    const double q1 = glm::dot(q, e1), q2 = glm::dot(q, e2), det = d11 * d22 - d12 * d12;
    const double b1 = det > 0 ? (d22 * q1 - d12 * q2) / det : 0.0, b2 = det > 0 ? (d11 * q2 - d12 * q1) / det : 0.0;
    s.barycentric = glm::vec3(float(1.0 - b1 - b2), float(b1), float(b2));
    s.normal = sample_normal(mesh, v.triangle, s.barycentric);
  }
  // Voxel (i, j, k) is centred on voxel_size * (i, j, k): the grid's corner is half a voxel below.
  const float half = -0.5f * voxel_size;
  a.voxel_grid = VoxelGrid{{half, half, half}, voxel_size, {0, 0, 0, 0}};
  a.voxel_bricks = build_voxel_bricks(order);
  return a;
}

}  // namespace machtex
