// The streamed bake (baker.h, bake_atlas_streamed): camera-major over the whole atlas, one photo
// alive at a time, for photo sets too large to hold split. The same building blocks as the
// in-memory bake (detail/sampling.h) in the same blocks and packets, so the output is the same
// bit for bit; only the order of the work differs.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>

#include "bake/baker.h"
#include "bake/detail/streamed.h"
#include "runtime/timing.h"

namespace machtex {

using namespace detail;

namespace {


}  // namespace

Result<AssetData> bake_atlas_streamed(const Atlas& atlas, const RayScene& scene, const std::vector<Camera>& cameras,
                                      const SplitPhotoSource& photo_source, const BakeOptions& options,
                                      bool equalize_exposure, const ProgressFn& progress, BakeStats* stats,
                                      StreamedBakeReport* report) {
  MACHTEX_RETURN_IF_ERROR(check_bake_inputs(atlas, cameras, options));
  if (!photo_source) return Status::error("bake: no photo source");
  const float offset = ray_offset_for(atlas, options);
  auto relief = ReliefSurface::build(atlas, options.relief_heights);
  if (!relief) return relief.status();
  std::vector<CameraF> cams;
  cams.reserve(cameras.size());
  for (const Camera& c : cameras) cams.emplace_back(c, options.border_feather);
  const size_t ncam = cameras.size(), ntex = atlas.texels.size();

  StreamedBakeReport rep;
  SplitPhoto photo;
  auto load = [&](size_t c) -> Status {
    const auto t = Clock::now();
    Status s = photo_source(c, &photo);
    rep.photo_seconds += seconds_since(t);
    if (!s) return s;
    const size_t pixels = size_t(photo.width) * size_t(photo.height);
    if (photo.width != cameras[c].width || photo.height != cameras[c].height || photo.tn_tm.size() != pixels * 6 ||
        (!photo.mask_weight.empty() && photo.mask_weight.size() != pixels))
      return Status::error("bake: photo of camera '" + cameras[c].name + "' has the wrong size");
    return Status::ok();
  };
  auto cancelled = [&](const char* stage, size_t done) {
    return progress && !progress(stage, float(done) / float(ncam));
  };

  // Pass 1: the exposure observations, camera by camera (estimate_exposure's), reduced to gains.
  rep.exposure.gains.assign(ncam, glm::vec3(1.f));
  if (equalize_exposure) {
    const auto t1 = Clock::now();
    std::vector<ExposureObservation> obs;
    if (ncam >= 2) {
      for (size_t c = 0; c < ncam; ++c) {
        MACHTEX_RETURN_IF_ERROR(load(c));
        const std::vector<ExposureObservation> seen = observe_camera(atlas, scene, cams[c], uint16_t(c), photo, offset);
        obs.insert(obs.end(), seen.begin(), seen.end());
        if (cancelled("exposure", c + 1)) return Status::error("bake: cancelled");
      }
    }
    rep.exposure = reduce_exposure(std::move(obs), ncam);
    rep.exposure_seconds = seconds_since(t1);
  }

  // Pass 2: sampling, camera by camera.
  const bool srgb8 = options.encoding == SampleEncoding::srgb8;
  std::vector<CameraSamples<Sample8>> s8(srgb8 ? ncam : 0);
  std::vector<CameraSamples<SampleHalf>> sh(srgb8 ? 0 : ncam);
  size_t rays = 0, reserve = 0;
  double sampling_seconds = 0;
  for (size_t c = 0; c < ncam; ++c) {
    MACHTEX_RETURN_IF_ERROR(load(c));
    if (equalize_exposure) apply_exposure(rep.exposure.gains[c], &photo);
    const auto t2 = Clock::now();
    if (srgb8) {
      rays += sample_camera(atlas, scene, cams[c], uint16_t(c), photo, offset, *relief, reserve,
                            &s8[c]);
      reserve = s8[c].samples.size() + s8[c].samples.size() / 16 + 16;
    } else {
      rays += sample_camera(atlas, scene, cams[c], uint16_t(c), photo, offset, *relief, reserve,
                            &sh[c]);
      reserve = sh[c].samples.size() + sh[c].samples.size() / 16 + 16;
    }
    sampling_seconds += seconds_since(t2);
    if (cancelled("sampling", c + 1)) return Status::error("bake: cancelled");
  }
  photo = SplitPhoto{};

  const auto t3 = Clock::now();
  AssetData asset;
  MACHTEX_RETURN_IF_ERROR(asset_frame(atlas, cameras, options, &asset));
  asset.texels.resize(ntex);
  for (size_t k = 0; k < ntex; ++k) asset.texels[k] = texel_record(atlas.texels[k], 0);
  const size_t unseen = srgb8 ? scatter_samples(s8, &asset, &asset.samples8)
                              : scatter_samples(sh, &asset, &asset.samples_half);
  sampling_seconds += seconds_since(t3);
  const uint64_t total = asset.sample_offsets[ntex];
  if (total == 0)
    return Status::error("bake: no camera sees any of the proxy (check the cameras and the proxy's position and facing)");
  if (stats) {
    stats->split_seconds = rep.photo_seconds;
    stats->sampling_seconds = sampling_seconds;
    stats->rays = rays;
    stats->visible_samples = total;
    stats->texels = ntex;
    stats->unseen_texels = unseen;
    stats->ray_offset = offset;
  }
  if (report) *report = std::move(rep);
  return asset;
}

namespace detail {

std::vector<ExposureObservation> observe_camera(const Atlas& atlas, const RayScene& scene, const CameraF& cam,
                                                uint16_t c, const SplitPhoto& photo, float offset, size_t stride) {
  stride = exposure_stride(atlas.texels.size(), stride);
  const size_t picked = (atlas.texels.size() + stride - 1) / stride;
  std::vector<std::vector<ExposureObservation>> per_chunk((picked + 1023) / 1024);
  tbb::parallel_for(size_t(0), per_chunk.size(), [&](size_t chunk) {
    std::vector<ExposureObservation>& out = per_chunk[chunk];
    const size_t end = std::min(picked, (chunk + 1) * 1024);
    for (size_t j = chunk * 1024; j < end; ++j) {
      glm::vec3 tn;
      if (observe_exposure(atlas.texels[j * stride], cam, photo, scene, offset, &tn))
        out.push_back({uint32_t(j), c, tn});
    }
  });
  std::vector<ExposureObservation> obs;
  for (const auto& v : per_chunk) obs.insert(obs.end(), v.begin(), v.end());
  return obs;
}

ExposureReport reduce_exposure(std::vector<ExposureObservation> obs, size_t camera_count) {
  std::sort(obs.begin(), obs.end(), [](const ExposureObservation& a, const ExposureObservation& b) {
    return a.texel != b.texel ? a.texel < b.texel : a.camera < b.camera;
  });
  size_t kept = 0;
  for (size_t i = 0; i < obs.size();) {
    size_t e = i;
    while (e < obs.size() && obs[e].texel == obs[i].texel) ++e;
    if (e - i >= 2)
      for (size_t k = i; k < e; ++k) obs[kept++] = obs[k];
    i = e;
  }
  obs.resize(kept);
  return solve_exposure(obs, camera_count);
}

}  // namespace detail

uint64_t estimate_asset_bytes(const Atlas& atlas, const std::vector<Camera>& cameras, const BakeOptions& options,
                              size_t seam_crossings, size_t texel_charts, size_t option_bytes) {
  std::vector<CameraF> cams;
  for (const Camera& c : cameras) cams.emplace_back(c, options.border_feather);
  const size_t ntex = atlas.texels.size();
  std::atomic<uint64_t> candidates{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ntex, 4096), [&](const tbb::blocked_range<size_t>& r) {
    uint64_t local = 0;
    for (size_t k = r.begin(); k < r.end(); ++k)
      for (const CameraF& cam : cams) {
        glm::vec2 px;
        glm::vec3 dir;
        float w, dist;
        local += cam.candidate(atlas.texels[k].position, atlas.texels[k].normal, &px, &w, &dir, &dist);
      }
    candidates += local;
  });
  const uint64_t sample_bytes = options.encoding == SampleEncoding::srgb8 ? sizeof(Sample8) : sizeof(SampleHalf);
  // The file's chunks (runtime/ASSET_FORMAT.md), each 64-byte aligned; header, chunk table,
  // info, camera records (232 bytes) and strings rounded up generously.
  uint64_t strings = option_bytes;
  for (const Camera& c : cameras) strings += c.name.size() + c.image.size() + 256;
  const uint64_t chunks[] = {
      1024 + strings,
      uint64_t(atlas.mesh.positions.size()) * sizeof(glm::vec3),
      uint64_t(atlas.mesh.uvs.size()) * sizeof(glm::vec2),
      uint64_t(atlas.mesh.indices.size()) * sizeof(uint32_t),
      uint64_t(ntex) * sizeof(TexelRecord),
      uint64_t(ntex + 1) * sizeof(uint64_t),
      candidates.load() * sample_bytes,
      uint64_t(texel_charts) * sizeof(uint32_t),
      uint64_t(seam_crossings) * sizeof(SeamCrossing),
      uint64_t(atlas.gutter.size()) * sizeof(GutterRecord),
      options.relief_heights.empty() ? 0 : uint64_t(ntex) * sizeof(float),
      options.relief_heights.empty() ? 0 : uint64_t(std::max(atlas.pages, 1)) * sizeof(ReliefPage),
  };
  uint64_t bytes = 0;
  for (uint64_t c : chunks) bytes += (c + 63) / 64 * 64;
  return bytes;
}

}  // namespace machtex
