#include "geometry/ray_scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "runtime/log.h"

namespace machtex {

namespace {

void embree_error(void*, RTCError code, const char* message) {
  log_error(std::string("embree: error ") + std::to_string(int(code)) + ": " + (message ? message : ""));
}

RTCDevice shared_device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (d) rtcSetDeviceErrorFunction(d, embree_error, nullptr);
    return d;
  }();
  return device;
}

void fill_ray(RTCRay& r, const glm::vec3& o, const glm::vec3& d, float t_near, float t_far) {
  r.org_x = o.x; r.org_y = o.y; r.org_z = o.z;
  r.dir_x = d.x; r.dir_y = d.y; r.dir_z = d.z;
  r.tnear = t_near;
  r.tfar = t_far;
  r.time = 0.f;
  r.mask = 0xffffffffu;
  r.id = 0;
  r.flags = 0;
}

}  // namespace

struct RayScene::Impl {
  RTCScene scene = nullptr;
  size_t triangles = 0;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

RayScene::RayScene() : impl_(std::make_unique<Impl>()) {}
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;
RayScene::~RayScene() = default;

size_t RayScene::triangle_count() const { return impl_->triangles; }

Result<RayScene> RayScene::build(const Mesh& mesh) {
  MACHTEX_RETURN_IF_ERROR(validate(mesh, "ray scene"));
  if (mesh.triangle_count() == 0) return Status::error("ray scene: the mesh has no triangles");
  RTCDevice device = shared_device();
  if (!device) return Status::error("embree: cannot create a device (" + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");

  RayScene rs;
  rs.impl_->scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(rs.impl_->scene, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(rs.impl_->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree reads vertices with 16-byte loads: the buffer it allocates is padded for that.
  auto* verts = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
  auto* tris = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangle_count()));
  if (!verts || !tris) {
    rtcReleaseGeometry(geom);
    return Status::error("embree: cannot allocate geometry buffers");
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    verts[3 * i] = mesh.positions[i].x;
    verts[3 * i + 1] = mesh.positions[i].y;
    verts[3 * i + 2] = mesh.positions[i].z;
  }
  std::copy(mesh.indices.begin(), mesh.indices.end(), tris);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(rs.impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(rs.impl_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
    return Status::error("embree: building the ray scene failed");
  rs.impl_->triangles = mesh.triangle_count();
  return rs;
}

bool RayScene::occluded(const glm::vec3& o, const glm::vec3& d, float t_near, float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  fill_ray(r, o, d, t_near, t_far);
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar < 0.f;  // Embree sets tfar to -inf on a hit
}

RayHit RayScene::intersect(const glm::vec3& o, const glm::vec3& d, float t_near, float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fill_ray(rh.ray, o, d, t_near, t_far);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    h.hit = true;
    h.t = rh.ray.tfar;
    h.triangle = rh.hit.primID;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
    h.geometric_normal = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
  }
  return h;
}

void RayScene::occluded16(const int valid[16], const glm::vec3 origin[16], const glm::vec3 dir[16],
                          float t_near, const float t_far[16], bool results[16]) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRay16 r;
  alignas(64) int v[16];
  for (int i = 0; i < 16; ++i) {
    v[i] = valid[i] ? -1 : 0;
    // Skipped lanes get a well-formed empty ray rather than the caller's stale values: Embree's
    // packet kernels check every lane's ray for finite values (an assertion in Debian's build).
    const glm::vec3 o = valid[i] ? origin[i] : glm::vec3(0.f), d = valid[i] ? dir[i] : glm::vec3(0, 0, 1);
    r.org_x[i] = o.x; r.org_y[i] = o.y; r.org_z[i] = o.z;
    r.dir_x[i] = d.x; r.dir_y[i] = d.y; r.dir_z[i] = d.z;
    r.tnear[i] = t_near;
    r.tfar[i] = valid[i] ? t_far[i] : t_near;
    r.time[i] = 0.f;
    r.mask[i] = 0xffffffffu;
    r.id[i] = unsigned(i);
    r.flags[i] = 0;
  }
  rtcOccluded16(v, impl_->scene, &ctx, &r);
  for (int i = 0; i < 16; ++i) results[i] = !valid[i] || r.tfar[i] < 0.f;
}

void RayScene::intersect16(const int valid[16], const glm::vec3 origin[16], const glm::vec3 dir[16],
                           RayHit hits[16]) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int v[16];
  for (int i = 0; i < 16; ++i) {
    v[i] = valid[i] ? -1 : 0;
    const glm::vec3 o = valid[i] ? origin[i] : glm::vec3(0.f), d = valid[i] ? dir[i] : glm::vec3(0, 0, 1);
    rh.ray.org_x[i] = o.x; rh.ray.org_y[i] = o.y; rh.ray.org_z[i] = o.z;
    rh.ray.dir_x[i] = d.x; rh.ray.dir_y[i] = d.y; rh.ray.dir_z[i] = d.z;
    rh.ray.tnear[i] = 0.f;
    rh.ray.tfar[i] = 1e30f;
    rh.ray.time[i] = 0.f;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = unsigned(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(v, impl_->scene, &ctx, &rh);
  for (int i = 0; i < 16; ++i) {
    RayHit& h = hits[i];
    h = RayHit{};
    if (valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      h.hit = true;
      h.t = rh.ray.tfar[i];
      h.triangle = rh.hit.primID[i];
      h.u = rh.hit.u[i];
      h.v = rh.hit.v[i];
      h.geometric_normal = {rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]};
    }
  }
}

double default_ray_offset(const Mesh& mesh) {
  const Bounds3 b = bounds(mesh);
  return b.empty() ? 1e-4 : 1e-4 * double(glm::length(b.extent()));
}

}  // namespace machtex
