// Visibility and sampling: the ray-bound stage of the bake (README "What it does").

#include "bake/baker.h"
#include "bake/detail/sampling.h"
#include "bake/detail/streamed.h"
#include "bake/image_filters.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "runtime/check.h"
#include "runtime/sample_codec.h"
#include "runtime/timing.h"

namespace machtex {

using namespace detail;

namespace {

// One block of texels [begin, end). Camera-major: each 16-ray packet goes to one camera
// (coherent rays) and the photo is sampled for consecutive texels (coherent memory); the
// encoded samples wait in per-(texel, camera) slots (weight 0 = not visible) and are then
// emitted texel-major, in ascending camera order. Returns the rays cast.
template <class S>
size_t bake_block(const Atlas& atlas, const RayScene& scene, const std::vector<CameraF>& cams,
                  const std::vector<SplitPhoto>& photos, size_t begin, size_t end, float offset,
                  const ReliefSurface& relief, std::vector<S>& slots, std::vector<uint32_t>* counts, std::vector<S>* samples) {
  const size_t n = end - begin, ncam = cams.size();
  slots.assign(n * ncam, S{});
  size_t rays = 0;
  for (size_t c = 0; c < ncam; ++c)
    rays += sample_camera_block(atlas, scene, cams[c], photos[c], begin, end, offset, relief,
                                [&](size_t texel, const float v[6], float weight) {
                                  encode_sample(uint16_t(c), v, weight, &slots[(texel - begin) * ncam + c]);
                                });
  counts->assign(n, 0);
  samples->reserve(rays);
  for (size_t k = 0; k < n; ++k)
    for (size_t c = 0; c < ncam; ++c) {
      const S& q = slots[k * ncam + c];
      if (!slot_used(q)) continue;
      samples->push_back(q);
      ++(*counts)[k];
    }
  return rays;
}

}  // namespace

Status validate(const BakeOptions& o) {
  MACHTEX_RETURN_IF_ERROR(validate(o.split));
  if (!(o.border_feather >= 0.f && o.border_feather <= 0.5f))
    return Status::error("border feather must be in [0, 0.5] (a fraction of the photo's smaller side)");
  if (!(o.mask_feather >= 0.f && o.mask_feather <= 0.5f))
    return Status::error("mask feather must be in [0, 0.5] (a fraction of the photo's smaller side)");
  if (!(o.ray_offset >= 0.f) || !std::isfinite(o.ray_offset))
    return Status::error("ray offset must be a non-negative number of metres");
  if (!o.relief_heights.empty()) {
    if (!(o.relief_range > 0.f) || !std::isfinite(o.relief_range))
      return Status::error("relief range must be a positive number of metres");
    for (float h : o.relief_heights)
      if (!std::isfinite(h) || std::abs(h) > o.relief_range)
        return Status::error("relief heights must be finite and within the relief range");
  }
  return Status::ok();
}

SplitPhoto interleave(const SplitResult& s) {
  SplitPhoto p;
  p.width = s.t_n.width;
  p.height = s.t_n.height;
  p.tn_tm.resize(s.t_n.pixel_count() * 6);
  const int ch = s.t_n.channels;
  for (size_t i = 0; i < s.t_n.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) {
      const int src = std::min(c, ch - 1);
      p.tn_tm[i * 6 + c] = s.t_n.pixels[i * ch + src];
      p.tn_tm[i * 6 + 3 + c] = s.t_m.pixels[i * ch + src];
    }
  return p;
}

Status apply_mask(const std::vector<uint8_t>& mask, float feather_px, SplitPhoto* photo) {
  const size_t n = size_t(photo->width) * size_t(photo->height);
  if (mask.size() != n)
    return Status::error("mask has " + std::to_string(mask.size()) + " pixels, the photo " + std::to_string(n));
  photo->mask_weight.assign(n, 0.f);
  if (!(feather_px > 0.f)) {
    for (size_t i = 0; i < n; ++i) photo->mask_weight[i] = mask[i] ? 1.f : 0.f;
    return Status::ok();
  }
  std::vector<uint8_t> unusable(n);
  for (size_t i = 0; i < n; ++i) unusable[i] = mask[i] == 0;
  const std::vector<float> d = distance_transform(unusable, photo->width, photo->height, feather_px + 1.f);
  for (size_t i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    const float s = std::min(d[i] / feather_px, 1.f);  // +inf (no unusable pixel near) -> 1
    photo->mask_weight[i] = s * s * (3.f - 2.f * s);
  }
  return Status::ok();
}

Result<std::vector<SplitPhoto>> split_photos(const std::vector<Image>& photos,
                                             const SplitOptions& options, double* seconds) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  const auto t0 = Clock::now();
  std::vector<SplitPhoto> out(photos.size());
  std::vector<Status> status(photos.size());
  tbb::parallel_for(size_t(0), photos.size(), [&](size_t i) {
    auto split = frequency_split(photos[i], options);
    if (!split) {
      status[i] = split.status();
      return;
    }
    out[i] = interleave(*split);
  });
  for (const Status& s : status)
    if (!s) return s;
  if (seconds) *seconds = seconds_since(t0);
  return out;
}

namespace detail {

Status check_bake_inputs(const Atlas& atlas, const std::vector<Camera>& cameras, const BakeOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (cameras.empty()) return Status::error("bake: no cameras");
  if (cameras.size() > 65535) return Status::error("bake: more than 65535 cameras");
  for (const Camera& c : cameras) MACHTEX_RETURN_IF_ERROR(validate(c));
  if (atlas.texels.empty()) return Status::error("bake: the atlas has no valid texels");
  return Status::ok();
}

Result<ReliefSurface> ReliefSurface::build(const Atlas& atlas, const std::vector<float>& heights) {
  ReliefSurface out;
  if (heights.empty()) return out;
  MACHTEX_CHECK_EQ(heights.size(), atlas.texels.size());
  out.heights = &heights;
  out.offset = std::max(1.5f * atlas.texel_size, float(default_ray_offset(atlas.mesh)));
  const int W = atlas.width, H = atlas.height;
  std::vector<int32_t> at(size_t(W) * H, -1);
  for (size_t k = 0; k < atlas.texels.size(); ++k) at[atlas.texels[k].texel] = int32_t(k);
  Mesh mesh;
  mesh.positions.resize(atlas.texels.size());
  for (size_t k = 0; k < atlas.texels.size(); ++k)
    mesh.positions[k] = atlas.texels[k].position + heights[k] * atlas.texels[k].normal;
  auto chart = [&](int32_t k) {
    const uint32_t t = atlas.texels[size_t(k)].triangle;
    return t < atlas.triangle_chart.size() ? atlas.triangle_chart[t] : 0u;
  };
  for (int y = 0; y + 1 < H; ++y)
    for (int x = 0; x + 1 < W; ++x) {
      const int32_t a = at[size_t(y) * W + x], b = at[size_t(y) * W + x + 1], c = at[size_t(y + 1) * W + x],
                    d = at[size_t(y + 1) * W + x + 1];
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      if (chart(b) != chart(a) || chart(c) != chart(a) || chart(d) != chart(a)) continue;
      for (int32_t v : {a, b, d, a, d, c}) mesh.indices.push_back(uint32_t(v));
    }
  if (mesh.indices.empty()) return out;
  auto scene = RayScene::build(mesh);
  if (!scene) return Status::error("relief: the displaced surface: " + scene.message());
  out.scene.emplace(std::move(*scene));
  return out;
}

Status asset_frame(const Atlas& atlas, const std::vector<Camera>& cameras, const BakeOptions& options,
                   AssetData* out) {
  AssetData& asset = *out;
  asset.atlas_width = uint32_t(atlas.width);
  asset.atlas_height = uint32_t(atlas.height);
  asset.texel_size = atlas.texel_size;
  asset.encoding = options.encoding;
  asset.cameras = cameras;
  asset.positions = atlas.mesh.positions;
  asset.uvs = atlas.mesh.uvs;
  asset.indices = atlas.mesh.indices;
  asset.pages = uint32_t(std::max(atlas.pages, 1));
  asset.voxel_grid = atlas.voxel_grid;
  asset.voxel_bricks = atlas.voxel_bricks;
  if (!options.relief_heights.empty()) {
    if (options.relief_heights.size() != atlas.texels.size())
      return Status::error("bake: " + std::to_string(options.relief_heights.size()) + " relief heights for " +
                           std::to_string(atlas.texels.size()) + " atlas texels");
    asset.heights = options.relief_heights;
    asset.relief_range = options.relief_range;
  }
  asset.gutter.reserve(atlas.gutter.size());
  // Gutter sources are grid texels; the asset names texel records (ascending by texel).
  auto record_of = [&](uint32_t texel) {
    auto it = std::lower_bound(atlas.texels.begin(), atlas.texels.end(), texel,
                               [](const TexelSample& s, uint32_t t) { return s.texel < t; });
    return it != atlas.texels.end() && it->texel == texel ? uint32_t(it - atlas.texels.begin()) : UINT32_MAX;
  };
  for (const GutterTexel& g : atlas.gutter) {
    const uint32_t source = record_of(g.source);
    if (source == UINT32_MAX) return Status::error("bake: a gutter texel's source is not a valid texel");
    asset.gutter.push_back({g.texel, source});
  }
  return Status::ok();
}

}  // namespace detail

Result<AssetData> bake_atlas_in_memory(const Atlas& atlas, const RayScene& scene,
                             const std::vector<Camera>& cameras,
                             const std::vector<SplitPhoto>& photos, const BakeOptions& options,
                             const ProgressFn& progress, BakeStats* stats) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (cameras.empty()) return Status::error("bake: no cameras");
  if (cameras.size() > 65535) return Status::error("bake: more than 65535 cameras");
  if (photos.size() != cameras.size()) return Status::error("bake: one photo per camera is needed");
  MACHTEX_RETURN_IF_ERROR(check_bake_inputs(atlas, cameras, options));
  for (size_t i = 0; i < cameras.size(); ++i)
    if (photos[i].width != cameras[i].width || photos[i].height != cameras[i].height)
      return Status::error("bake: photo of camera '" + cameras[i].name + "' has the wrong size");

  const auto t0 = Clock::now();
  const float offset = ray_offset_for(atlas, options);
  auto relief = ReliefSurface::build(atlas, options.relief_heights);
  if (!relief) return relief.status();
  std::vector<CameraF> cams;
  cams.reserve(cameras.size());
  for (const Camera& c : cameras) cams.emplace_back(c, options.border_feather);
  const size_t ntex = atlas.texels.size();
  const size_t nblocks = (ntex + kBlockTexels - 1) / kBlockTexels;
  const bool srgb8 = options.encoding == SampleEncoding::srgb8;

  AssetData asset;
  MACHTEX_RETURN_IF_ERROR(asset_frame(atlas, cameras, options, &asset));
  asset.texels.resize(ntex);
  asset.sample_offsets.resize(ntex + 1);

  // Groups of blocks are baked in parallel into per-block buffers that are reused from group to
  // group, then appended in order to the asset. Fresh memory is expensive to touch on some
  // machines (page faults), so the samples are written once into their final array and the
  // scratch stays small.
  struct BlockOut {
    std::vector<uint32_t> counts;  // samples per texel
    std::vector<Sample8> s8;
    std::vector<SampleHalf> sh;
    size_t rays = 0;
  };
  constexpr size_t kGroupBlocks = 64;
  std::vector<BlockOut> blocks(std::min(nblocks, kGroupBlocks));
  std::atomic<size_t> done{0};
  std::atomic<bool> cancelled{false};
  size_t rays = 0, unseen = 0;
  uint64_t offset_acc = 0;
  for (size_t g0 = 0; g0 < nblocks && !cancelled; g0 += kGroupBlocks) {
    const size_t g1 = std::min(nblocks, g0 + kGroupBlocks);
    tbb::parallel_for(g0, g1, [&](size_t b) {
      if (cancelled.load(std::memory_order_relaxed)) return;
      const size_t begin = b * kBlockTexels, end = std::min(ntex, begin + kBlockTexels);
      BlockOut& out = blocks[b - g0];
      out.s8.clear();
      out.sh.clear();
      if (srgb8) {
        thread_local std::vector<Sample8> slots;
        out.rays = bake_block(atlas, scene, cams, photos, begin, end, offset, *relief, slots, &out.counts, &out.s8);
      } else {
        thread_local std::vector<SampleHalf> slots;
        out.rays = bake_block(atlas, scene, cams, photos, begin, end, offset, *relief, slots, &out.counts, &out.sh);
      }
      const size_t finished = ++done;
      if (progress && !progress("sampling", float(finished) / float(nblocks))) cancelled = true;
    });
    if (cancelled) break;
    if (g0 == 0) {
      // Reserve the final arrays from the first group's sample density (10% margin); growth
      // beyond that is amortised as usual.
      size_t first = 0;
      for (size_t b = g0; b < g1; ++b) first += srgb8 ? blocks[b - g0].s8.size() : blocks[b - g0].sh.size();
      const size_t texels_done = std::min(ntex, g1 * kBlockTexels);
      const size_t estimate = size_t(double(first) * double(ntex) / double(texels_done) * 1.1) + 16;
      if (srgb8) asset.samples8.reserve(estimate);
      else asset.samples_half.reserve(estimate);
    }
    for (size_t b = g0; b < g1; ++b) {
      const BlockOut& bo = blocks[b - g0];
      const size_t begin = b * kBlockTexels;
      rays += bo.rays;
      for (size_t k = 0; k < bo.counts.size(); ++k) {
        asset.texels[begin + k] = texel_record(atlas.texels[begin + k], bo.counts[k]);
        unseen += bo.counts[k] == 0;
        asset.sample_offsets[begin + k] = offset_acc;
        offset_acc += bo.counts[k];
      }
      if (srgb8) asset.samples8.insert(asset.samples8.end(), bo.s8.begin(), bo.s8.end());
      else asset.samples_half.insert(asset.samples_half.end(), bo.sh.begin(), bo.sh.end());
    }
  }
  if (cancelled) return Status::error("bake: cancelled");
  asset.sample_offsets[ntex] = offset_acc;
  if (offset_acc == 0)
    return Status::error("bake: no camera sees any of the proxy (check the cameras and the proxy's position and facing)");

  if (stats) {
    stats->sampling_seconds = seconds_since(t0);
    stats->rays = rays;
    stats->visible_samples = offset_acc;
    stats->texels = ntex;
    stats->unseen_texels = unseen;
    stats->ray_offset = offset;
  }
  return asset;
}

Result<ExposureReport> estimate_exposure(const Atlas& atlas, const RayScene& scene, const std::vector<Camera>& cameras,
                                         const std::vector<SplitPhoto>& photos, const BakeOptions& options,
                                         size_t stride) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (photos.size() != cameras.size()) return Status::error("exposure: one photo per camera is needed");
  const size_t ncam = cameras.size();
  if (ncam < 2 || atlas.texels.empty()) return solve_exposure({}, ncam);
  const float offset = ray_offset_for(atlas, options);
  // Every camera's observations, reduced as the streamed and sharded bakes reduce theirs.
  std::vector<ExposureObservation> obs;
  for (size_t c = 0; c < ncam; ++c) {
    const std::vector<ExposureObservation> seen =
        observe_camera(atlas, scene, CameraF(cameras[c], options.border_feather), uint16_t(c), photos[c], offset, stride);
    obs.insert(obs.end(), seen.begin(), seen.end());
  }
  return reduce_exposure(std::move(obs), ncam);
}

namespace detail {

ExposureReport solve_exposure(const std::vector<ExposureObservation>& obs, size_t ncam) {
  ExposureReport report;
  report.gains.assign(ncam, glm::vec3(1.f));
  if (ncam < 2) {
    report.unmatched_photos = ncam;
    return report;
  }
  // Group by texel (already contiguous and in order).
  std::vector<size_t> group_start;
  for (size_t i = 0; i < obs.size(); ++i)
    if (i == 0 || obs[i].texel != obs[i - 1].texel) group_start.push_back(i);
  group_start.push_back(obs.size());
  report.texels_used = group_start.size() - 1;
  auto median = [](std::vector<float>& v) {
    const size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + m, v.end());
    float hi = v[m];
    if (v.size() % 2) return hi;
    return 0.5f * (hi + *std::max_element(v.begin(), v.begin() + m));
  };
  std::vector<size_t> per_camera(ncam, 0);
  for (const ExposureObservation& o : obs) ++per_camera[o.camera];
  for (int channel = 0; channel < 3; ++channel) {
    std::vector<float> gain(ncam, 1.f), reference(group_start.size() - 1, 0.f);
    std::vector<std::vector<float>> ratios(ncam);
    std::vector<float> values;
    for (int iteration = 0; iteration < 8; ++iteration) {
      for (size_t g = 0; g + 1 < group_start.size(); ++g) {
        values.clear();
        for (size_t i = group_start[g]; i < group_start[g + 1]; ++i) values.push_back(obs[i].value[channel] / gain[obs[i].camera]);
        reference[g] = median(values);
      }
      for (auto& r : ratios) r.clear();
      for (size_t g = 0; g + 1 < group_start.size(); ++g)
        for (size_t i = group_start[g]; i < group_start[g + 1]; ++i)
          ratios[obs[i].camera].push_back(obs[i].value[channel] / reference[g]);
      double log_sum = 0;
      size_t matched = 0;
      for (size_t c = 0; c < ncam; ++c) {
        if (ratios[c].empty()) continue;
        gain[c] = median(ratios[c]);
        log_sum += std::log(double(gain[c]));
        ++matched;
      }
      const float norm = matched ? float(std::exp(-log_sum / double(matched))) : 1.f;
      for (size_t c = 0; c < ncam; ++c)
        if (!ratios[c].empty()) gain[c] *= norm;
    }
    for (size_t c = 0; c < ncam; ++c) report.gains[c][channel] = gain[c];
  }
  for (size_t c = 0; c < ncam; ++c) report.unmatched_photos += per_camera[c] == 0;
  return report;
}

}  // namespace detail

void apply_exposure(const glm::vec3& gain, SplitPhoto* photo) {
  const glm::vec3 inv = 1.f / gain;
  std::vector<float>& px = photo->tn_tm;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, px.size() / 6, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin() * 6; k < r.end() * 6; k += 6)
      for (int c = 0; c < 3; ++c) {
        px[k + size_t(c)] *= inv[c];
        px[k + 3 + size_t(c)] *= inv[c];
      }
  });
}

void apply_exposure(const std::vector<glm::vec3>& gains, std::vector<SplitPhoto>* photos) {
  MACHTEX_CHECK(gains.size() == photos->size());
  for (size_t i = 0; i < photos->size(); ++i) apply_exposure(gains[i], &(*photos)[i]);
}

OcclusionRays collect_occlusion_rays(const Atlas& atlas, const std::vector<Camera>& cameras,
                                     const RayScene& scene, const BakeOptions& options,
                                     size_t max_rays) {
  OcclusionRays rays;
  const float offset = float(options.ray_offset > 0 ? options.ray_offset : default_ray_offset(atlas.mesh));
  rays.t_near = offset;
  std::vector<CameraF> cams;
  for (const Camera& c : cameras) cams.emplace_back(c, options.border_feather);
  // Same order as the bake: per block of texels, camera-major.
  for (size_t begin = 0; begin < atlas.texels.size() && rays.origin.size() < max_rays; begin += kBlockTexels) {
    const size_t end = std::min(atlas.texels.size(), begin + kBlockTexels);
    for (const CameraF& cam : cams)
      for (size_t k = begin; k < end && rays.origin.size() < max_rays; ++k) {
        const TexelSample& ts = atlas.texels[k];
        glm::vec2 pixel;
        float w, dist;
        glm::vec3 dir;
        if (!cam.candidate(ts.position, ts.normal, &pixel, &w, &dir, &dist)) continue;
        rays.origin.push_back(ts.position);
        rays.direction.push_back(dir);
        rays.t_far.push_back(dist - offset);
      }
  }
  return rays;
}

double raw_occlusion_rays_per_second(const RayScene& scene, const OcclusionRays& rays, bool packets) {
  const size_t n = rays.origin.size();
  if (n == 0) return 0;
  std::atomic<size_t> blocked{0};
  const auto t0 = Clock::now();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    size_t local = 0;
    if (!packets) {
      for (size_t i = r.begin(); i < r.end(); ++i)
        local += scene.occluded(rays.origin[i], rays.direction[i], rays.t_near, rays.t_far[i]);
    } else {
      int valid[16];
      bool out[16];
      for (size_t i = r.begin(); i < r.end(); i += 16) {
        const int lanes = int(std::min<size_t>(16, r.end() - i));
        for (int l = 0; l < 16; ++l) valid[l] = l < lanes;
        // Packets read 16 entries; the tail beyond `lanes` is masked off but must be readable.
        glm::vec3 o[16], d[16];
        float tf[16];
        for (int l = 0; l < lanes; ++l) {
          o[l] = rays.origin[i + l];
          d[l] = rays.direction[i + l];
          tf[l] = rays.t_far[i + l];
        }
        scene.occluded16(valid, o, d, rays.t_near, tf, out);
        for (int l = 0; l < lanes; ++l) local += out[l];
      }
    }
    blocked += local;
  });
  const double s = seconds_since(t0);
  return s > 0 ? double(n) / s : 0;
}

}  // namespace machtex
