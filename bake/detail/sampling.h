#pragma once
// The bake's per-(texel, camera) building blocks, shared by the in-memory bake (baker.cpp,
// texel-block-major) and the streamed one (baker_streamed.cpp, camera-major), so that both cast
// the same rays and encode the same samples bit for bit.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "atlas/atlas.h"
#include "bake/baker.h"
#include "geometry/ray_scene.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/sample_codec.h"

namespace machtex::detail {

constexpr size_t kBlockTexels = 1024;  // fixed, so the output does not depend on thread count

// A camera in the float form the hot loop uses.
struct CameraF {
  glm::mat3 R;  // world-to-camera
  glm::vec3 t, center;
  float fx, fy, cx, cy, skew;
  float width, height, feather_px;
  bool distorted;
  Distortion distortion;

  explicit CameraF(const Camera& c, float border_feather)
      : R(glm::mat3(c.R)), t(glm::vec3(c.t)), center(glm::vec3(c.center())), fx(float(c.fx)),
        fy(float(c.fy)), cx(float(c.cx)), cy(float(c.cy)), skew(float(c.skew)),
        width(float(c.width)), height(float(c.height)),
        feather_px(border_feather * float(std::min(c.width, c.height))),
        distorted(!c.distortion.is_identity()), distortion(c.distortion) {}

  // Frustum, photo and facing tests for surface point x with normal n. On success: the pixel,
  // the border weight in (0, 1] and the unit direction and distance to the camera centre.
  bool candidate(const glm::vec3& x, const glm::vec3& n, glm::vec2* pixel, float* weight,
                 glm::vec3* dir, float* dist) const {
    const glm::vec3 to_cam = center - x;
    if (!(glm::dot(n, to_cam) > 0.f)) return false;
    const glm::vec3 xc = R * x + t;
    if (!(xc.z > 0.f)) return false;
    float xn = xc.x / xc.z, yn = xc.y / xc.z;
    if (distorted) {
      const glm::dvec2 d = distortion.apply({xn, yn});
      xn = float(d.x);
      yn = float(d.y);
    }
    const float px = fx * xn + skew * yn + cx, py = fy * yn + cy;
    const float border = std::min(std::min(px, width - px), std::min(py, height - py));
    if (!(border > 0.f)) return false;
    float w = 1.f;
    if (feather_px > 0.f && border < feather_px) {
      const float s = border / feather_px;
      w = s * s * (3.f - 2.f * s);
    }
    if (!(w * 255.f >= 0.5f)) return false;  // would be stored as weight 0
    *pixel = {px, py};
    *weight = w;
    *dist = glm::length(to_cam);
    *dir = to_cam / *dist;
    return true;
  }
};

// Bilinear sample of t_n and t_m at continuous pixel coordinates (pixel centres at +0.5).
inline void sample_bilinear(const SplitPhoto& p, glm::vec2 px, float out[6]) {
  const float fx = px.x - 0.5f, fy = px.y - 0.5f;
  const float x0f = std::floor(fx), y0f = std::floor(fy);
  const float ax = fx - x0f, ay = fy - y0f;
  const int x0 = std::clamp(int(x0f), 0, p.width - 1), x1 = std::clamp(int(x0f) + 1, 0, p.width - 1);
  const int y0 = std::clamp(int(y0f), 0, p.height - 1), y1 = std::clamp(int(y0f) + 1, 0, p.height - 1);
  const float* r0 = p.tn_tm.data() + size_t(y0) * p.width * 6;
  const float* r1 = p.tn_tm.data() + size_t(y1) * p.width * 6;
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  for (int c = 0; c < 6; ++c)
    out[c] = w00 * r0[x0 * 6 + c] + w10 * r0[x1 * 6 + c] + w01 * r1[x0 * 6 + c] + w11 * r1[x1 * 6 + c];
}


inline void encode_sample(uint16_t camera, const float v[6], float weight, Sample8* q) {
  q->camera = camera;
  encode_srgb8(v, v + 3, q->t_n, q->t_m);
  q->weight = uint8_t(weight * 255.f + 0.5f);
  q->reserved = 0;
}
inline void encode_sample(uint16_t camera, const float v[6], float weight, SampleHalf* q) {
  q->camera = camera;
  encode_half(v, v + 3, q->t_n, q->t_m);
  q->weight = uint16_t(weight * 65535.f + 0.5f);
}
inline bool slot_used(const Sample8& q) { return q.weight != 0; }
inline bool slot_used(const SampleHalf& q) { return q.weight != 0; }

// Whether camera `cam` may see texel `ts` in `photo` before any ray is cast: in front, facing,
// inside the photo (CameraF::candidate) and, with a mask, where the mask's weight at the pixel the
// texel centre projects to leaves a non-zero 8-bit weight (it multiplies `weight`).
inline bool masked_candidate(const CameraF& cam, const SplitPhoto& photo, const TexelSample& ts,
                             glm::vec2* pixel, float* weight, glm::vec3* direction, float* distance) {
  if (!cam.candidate(ts.position, ts.normal, pixel, weight, direction, distance)) return false;
  if (photo.mask_weight.empty()) return true;
  const int px = std::clamp(int(pixel->x), 0, photo.width - 1);
  const int py = std::clamp(int(pixel->y), 0, photo.height - 1);
  *weight *= photo.mask_weight[size_t(py) * photo.width + px];
  return *weight * 255.f >= 0.5f;
}

// Sampling on the displaced surface (BakeOptions::relief_heights): the heights, and the ray scene
// of the surface the photos agree on (the texel grid displaced by h: two triangles per 2 x 2
// block of one chart's texels), which is the occluder of every displaced texel instead of the
// proxy: a camera the displaced surface hides from a point (a sill over a recess, the reveal of a
// window) gives that point no sample, and a point below the proxy is not hidden by the proxy it
// lies under. Texels on the proxy (h = 0) are tested against the proxy as the plain bake tests
// them, so that where the self-check kept no heights the samples are the plain bake's. Empty:
// the bare proxy.
struct ReliefSurface {
  const std::vector<float>* heights = nullptr;  // per atlas texel
  std::optional<RayScene> scene;                // the displaced texel grid
  float offset = 0;  // the displaced test starts 1.5 texels out, past the texel's own triangles
  // An error only when Embree cannot build the scene.
  static Result<ReliefSurface> build(const Atlas& atlas, const std::vector<float>& heights);
};

// One camera over texels [begin, end): the candidates (masked_candidate) in 16-ray occlusion
// packets, flushed when full and at the end; for every unoccluded one, in ascending texel order,
// emit(texel, t_n|t_m sample, weight). With relief, each texel is sampled where the camera sees it
// displaced (ReliefSurface says against what it is tested). Both bakes walk
// their blocks through this, so they cast the same rays and sample the same points. Returns the
// rays cast.
template <class Emit>
size_t sample_camera_block(const Atlas& atlas, const RayScene& scene, const CameraF& cam,
                           const SplitPhoto& photo, size_t begin, size_t end, float offset,
                           const ReliefSurface& relief, Emit&& emit) {
  size_t rays = 0;
  int valid[16];
  glm::vec3 org[16], dir[16], displaced[16];
  float tfar[16], tfar_displaced[16];
  bool occluded[16], occluded_displaced[16], moved[16];
  size_t texel_of[16];
  glm::vec2 pix[16];
  float wgt[16];
  float v[6];
  int lanes = 0;
  auto flush = [&] {
    for (int i = lanes; i < 16; ++i) valid[i] = 0;
    // Texels on the proxy (h = 0) are tested against it, as the plain bake tests them; displaced
    // ones against the displaced surface.
    int on_proxy[16], off_proxy[16];
    for (int i = 0; i < 16; ++i) {
      on_proxy[i] = valid[i] && !moved[i];
      off_proxy[i] = valid[i] && moved[i];
    }
    scene.occluded16(on_proxy, org, dir, offset, tfar, occluded);
    if (relief.scene) {
      relief.scene->occluded16(off_proxy, displaced, dir, relief.offset, tfar_displaced, occluded_displaced);
      for (int i = 0; i < lanes; ++i)
        if (moved[i]) occluded[i] = occluded_displaced[i];
    }
    for (int i = 0; i < lanes; ++i) {
      if (occluded[i]) continue;
      sample_bilinear(photo, pix[i], v);
      emit(texel_of[i], v, wgt[i]);
    }
    rays += size_t(lanes);
    lanes = 0;
  };
  const float* heights = relief.heights && !relief.heights->empty() ? relief.heights->data() : nullptr;
  for (size_t k = begin; k < end; ++k) {
    TexelSample ts = atlas.texels[k];
    const float h = heights ? heights[k] : 0.f;
    ts.position += h * ts.normal;  // the surface point the photos agree on (BakeOptions::relief_heights)
    float dist;
    if (!masked_candidate(cam, photo, ts, &pix[lanes], &wgt[lanes], &dir[lanes], &dist)) continue;
    // Below the proxy (h < 0) the ray starts where it leaves the proxy's tangent plane.
    float skip = 0.f;
    if (h < 0.f) skip = std::min(-h / std::max(glm::dot(dir[lanes], ts.normal), 1e-3f), dist);
    valid[lanes] = 1;
    moved[lanes] = h != 0.f && relief.scene;
    org[lanes] = ts.position + skip * dir[lanes];
    tfar[lanes] = dist - skip - offset;
    displaced[lanes] = ts.position;
    tfar_displaced[lanes] = dist - offset;
    if (!(moved[lanes] ? tfar_displaced[lanes] > relief.offset : tfar[lanes] > offset)) continue;
    texel_of[lanes] = k;
    if (++lanes == 16) flush();
  }
  if (lanes) flush();
  return rays;
}

// Exposure observations (baker.h, estimate_exposure): the t_n of picked texel j (atlas texel
// j * stride) in camera c, when c sees it well: unoccluded, away from the photo's border and its
// mask, with t_n in [0.02, 0.95] in every channel.
struct ExposureObservation {
  uint32_t texel;  // j, the index among the picked texels
  uint16_t camera;
  glm::vec3 value;
};
inline bool observe_exposure(const TexelSample& ts, const CameraF& cam, const SplitPhoto& p,
                             const RayScene& scene, float offset, glm::vec3* value) {
  glm::vec2 px;
  glm::vec3 dir;
  float w, dist;
  if (!cam.candidate(ts.position, ts.normal, &px, &w, &dir, &dist) || w < 0.999f) return false;
  if (!p.mask_weight.empty()) {
    const int x = std::clamp(int(px.x), 0, p.width - 1), y = std::clamp(int(px.y), 0, p.height - 1);
    if (p.mask_weight[size_t(y) * p.width + x] < 0.999f) return false;
  }
  if (scene.occluded(ts.position, dir, offset, dist - offset)) return false;
  float v[6];
  sample_bilinear(p, px, v);
  const glm::vec3 tn(v[0], v[1], v[2]);
  if (glm::any(glm::lessThan(tn, glm::vec3(0.02f))) || glm::any(glm::greaterThan(tn, glm::vec3(0.95f)))) return false;
  *value = tn;
  return true;
}
// Picked texels for a stride (0 = about 100 k texels), and that stride.
inline size_t exposure_stride(size_t texels, size_t stride) {
  return stride == 0 ? std::max<size_t>(1, texels / 100000) : stride;
}
// The gains from observations grouped by texel (ascending), cameras ascending within a texel,
// every group of two or more (estimate_exposure's alternating medians).
ExposureReport solve_exposure(const std::vector<ExposureObservation>& obs, size_t camera_count);

// The first texel record fields from the atlas (flags from the sample count).
inline TexelRecord texel_record(const TexelSample& ts, uint32_t sample_count) {
  TexelRecord r{};
  r.texel = ts.texel;
  r.position[0] = ts.position.x;
  r.position[1] = ts.position.y;
  r.position[2] = ts.position.z;
  encode_normal_oct(ts.normal, r.normal);
  r.flags = sample_count == 0 ? kTexelUnseen : 0;
  return r;
}

// The asset's header, mesh, cameras and gutter from the atlas (the parts that do not depend on
// the photos); texels and samples left empty. Error: a gutter source that is not a valid texel.
Status asset_frame(const Atlas& atlas, const std::vector<Camera>& cameras, const BakeOptions& options,
                   AssetData* asset);

// Checks bake_atlas_in_memory's preconditions on the options, cameras and atlas (not the photos).
Status check_bake_inputs(const Atlas& atlas, const std::vector<Camera>& cameras, const BakeOptions& options);

inline float ray_offset_for(const Atlas& atlas, const BakeOptions& options) {
  return float(options.ray_offset > 0 ? options.ray_offset : default_ray_offset(atlas.mesh));
}

}  // namespace machtex::detail
