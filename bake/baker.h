#pragma once
// The bake: for every valid atlas texel and every camera, visibility (inside the frustum and the
// photo, front-facing, unoccluded by the proxy) and the projected t_n / t_m samples, into the
// .mtex asset's per-texel tables (runtime/asset.h).
//
// Visibility of texel x (normal n) in camera C: the projection lies inside the photo; n faces C
// (dot(n, C - x) > 0); and an occlusion ray from x towards C's centre, over the open interval
// (ray_offset, |C - x| - ray_offset), hits nothing in the proxy's ray scene. The offset keeps the
// ray from hitting the texel's own triangle; it defaults to 1e-4 of the proxy's bounding-box
// diagonal (1.4 mm on the 12 m x 8 m façade).
//
// Weight (the paper's alpha projector): a sample's weight falls smoothly from 1 to 0 over the
// last `border_feather` of the photo towards its border (smoothstep of the distance to the
// nearest border over border_feather * min(width, height) pixels), so a camera's contribution
// fades out instead of ending in a seam where its frustum ends. A photo with a mask (occluders,
// background: SplitPhoto::mask_weight) multiplies in the same ramp towards the mask's border;
// a texel whose projection falls outside the mask gets no sample from that photo.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "atlas/atlas.h"
#include "bake/frequency_split.h"
#include "geometry/ray_scene.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct BakeOptions {
  SplitOptions split;                 // the frequency split of every photo
  float border_feather = 0.05f;       // fraction of min(width, height); 0 = hard border
  float mask_feather = 0.02f;         // fraction of min(width, height): mask weights ramp from 0
                                      // at a mask border to 1 this far inside; 0 = hard
  float ray_offset = 0;               // metres; 0 = 1e-4 * proxy bounding-box diagonal
  SampleEncoding encoding = SampleEncoding::srgb8;
  // Relief (bake/relief.h): per atlas texel (Atlas::texels order), the height of the surface
  // above the proxy along the texel's normal, metres; empty = sample the proxy itself. With
  // heights, camera c's samples of texel x are taken where c sees x + h n, and the occlusion ray
  // starts there (for h < 0 just past where it leaves the proxy's tangent plane, so that the
  // proxy the point lies behind does not hide it). The asset stores them (AssetData::heights).
  std::vector<float> relief_heights;
  float relief_range = 0;             // metres: every |h| <= range; > 0 with heights
};
Status validate(const BakeOptions& options);

// The photo after the frequency split, interleaved for sampling: t_n rgb, t_m rgb per pixel.
struct SplitPhoto {
  int width = 0;
  int height = 0;
  std::vector<float> tn_tm;  // width * height * 6, linear light
  std::vector<float> mask_weight;  // width * height in [0, 1] (apply_mask), or empty = no mask
};
SplitPhoto interleave(const SplitResult& split);

// Masks the photo: mask (width * height, nonzero = usable) becomes mask_weight, 0 outside the
// mask, rising as a smoothstep of the exact Euclidean distance to the nearest unusable pixel
// over feather_px pixels (0 = hard). Errors for a mask of the wrong size.
Status apply_mask(const std::vector<uint8_t>& mask, float feather_px, SplitPhoto* photo);

struct BakeStats {
  double split_seconds = 0;      // frequency split of all photos (streamed: reading, splitting
                                 // and masking them, both passes)
  double sampling_seconds = 0;   // visibility + sampling (the ray-bound stage)
  size_t rays = 0;               // occlusion rays cast
  size_t visible_samples = 0;    // (texel, camera) samples stored
  size_t texels = 0;             // valid texels
  size_t unseen_texels = 0;      // valid texels no camera sees
  double ray_offset = 0;         // metres, as used
};

// Splits the photos (in parallel) with options.split.
Result<std::vector<SplitPhoto>> split_photos(const std::vector<Image>& photos,
                                             const SplitOptions& options, double* seconds = nullptr);

// Bakes the asset. `photos[i]` belongs to `cameras[i]` and has its size. Deterministic: the same
// inputs give the same AssetData (and file bytes) for any thread count.
Result<AssetData> bake_atlas_in_memory(const Atlas& atlas, const RayScene& proxy_scene,
                             const std::vector<Camera>& cameras,
                             const std::vector<SplitPhoto>& photos, const BakeOptions& options,
                             const ProgressFn& progress = {}, BakeStats* stats = nullptr);

// Exposure: per photo and channel, the gain by which its values differ from the
// others' at the same surface points (auto exposure, changing light). Estimated robustly from
// t_n at texels (every `stride`-th) that at least two photos see, unoccluded, away from their
// borders and masks, with values in [0.02, 0.95] (no black or clipped pixels): alternately each
// texel's reference = the median over its photos of value / gain, and each photo's gain = the
// median over its texels of value / reference; gains normalised to a geometric mean of 1 per
// channel. A photo that shares no usable texel with another keeps gain 1 and is counted.
struct ExposureReport {
  std::vector<glm::vec3> gains;   // per camera
  size_t texels_used = 0;         // texels seen by two or more photos
  size_t unmatched_photos = 0;    // photos left at gain 1
};
Result<ExposureReport> estimate_exposure(const Atlas& atlas, const RayScene& proxy_scene,
                                         const std::vector<Camera>& cameras,
                                         const std::vector<SplitPhoto>& photos, const BakeOptions& options,
                                         size_t stride = 0);  // 0 = about 100 k texels
// Divides each photo's t_n and t_m by its gains, so that the bake stores equalised samples.
void apply_exposure(const std::vector<glm::vec3>& gains, std::vector<SplitPhoto>* photos);
void apply_exposure(const glm::vec3& gain, SplitPhoto* photo);

// The bake for photo sets too large to hold split (a 24 MP photo is 576 MB split): camera-major
// over the whole atlas with one photo alive at a time, giving exactly the AssetData that
// split_photos + apply_mask + (estimate_exposure, apply_exposure) + bake_atlas_in_memory give for the same
// photos, byte for byte.
//   photo(c, &p) fills p with camera c's split photo (SplitPhoto's layout, masked as apply_mask
//   does). It is called in ascending camera order: once per camera, or, with exposure
//   equalised, twice (a first pass records the exposure observations, the t_n of the ~100 k
//   sampled texels in every photo, which gives the gains; the second samples). `p` is the same
//   object on every call, so its storage is reused.
//   Sampling: per camera, the atlas's texels in the in-memory bake's 1024-texel blocks (in
//   parallel), with the same 16-ray packets, so the very same rays; the encoded samples are kept
//   per camera in texel order with one bit per texel, and scattered into the texel-major CSR in
//   ascending camera order once every camera is done.
// Memory: the photo (24 bytes per pixel, 4 more with a mask) plus the samples (sample bytes each,
// twice that during the final scatter), a bit per texel and camera and the exposure
// observations (20 bytes each). Errors as bake_atlas_in_memory's, the photo callback's (returned as they
// are), "a photo of the wrong size", cancellation (progress stages "exposure" and "sampling",
// per camera).
using SplitPhotoSource = std::function<Status(size_t camera, SplitPhoto* photo)>;
struct StreamedBakeReport {
  ExposureReport exposure;      // all gains 1 when not equalised
  double photo_seconds = 0;     // in the photo callback (reading, splitting, masking)
  double exposure_seconds = 0;  // the first pass, callback included
};
Result<AssetData> bake_atlas_streamed(const Atlas& atlas, const RayScene& proxy_scene,
                                      const std::vector<Camera>& cameras, const SplitPhotoSource& photo,
                                      const BakeOptions& options, bool equalize_exposure,
                                      const ProgressFn& progress = {}, BakeStats* stats = nullptr,
                                      StreamedBakeReport* report = nullptr);

// An upper bound on the bytes of the asset bake_atlas_in_memory will give (before any photo is read):
// exact for everything but the samples, counted as every (texel, camera) that passes the
// frustum, photo-border and facing tests (no rays: occlusion and masks only remove samples), plus
// the seam map's `seam_crossings` crossing records and `texel_charts` (0 or the texel count).
uint64_t estimate_asset_bytes(const Atlas& atlas, const std::vector<Camera>& cameras,
                              const BakeOptions& options, size_t seam_crossings = 0, size_t texel_charts = 0,
                              size_t option_bytes = 4096);

// The bake's (texel, camera) occlusion rays, for measuring raw Embree throughput on exactly the
// rays the bake casts: one per texel and camera that passes the frustum, photo and facing tests.
struct OcclusionRays {
  std::vector<glm::vec3> origin;
  std::vector<glm::vec3> direction;  // unit
  std::vector<float> t_far;
  float t_near = 0;
};
OcclusionRays collect_occlusion_rays(const Atlas& atlas, const std::vector<Camera>& cameras,
                                     const RayScene& proxy_scene, const BakeOptions& options,
                                     size_t max_rays);
// Casts the rays with nothing else to do (rtcOccluded1 per ray, or 16-wide packets), in
// parallel; returns rays per second.
double raw_occlusion_rays_per_second(const RayScene& scene, const OcclusionRays& rays, bool packets);


}  // namespace machtex
