#pragma once
// The camera-major steps of the streamed bake (baker_streamed.cpp), shared with the sharded bake
// (sharded.cpp), so that a bake cut into shards does the very same work in the very same order
// within each camera: per camera, its exposure observations and its samples over the whole atlas;
// then, over every camera, the observations' reduce into gains and the samples' scatter into the
// texel-major CSR.

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bake/detail/sampling.h"

namespace machtex::detail {

constexpr size_t kGroupBlocks = 256;  // blocks baked in parallel before their samples are appended
constexpr size_t kWordsPerBlock = kBlockTexels / 64;
static_assert(kBlockTexels % 64 == 0, "visibility bits of a block fill whole words");

inline size_t block_count(size_t texels) { return (texels + kBlockTexels - 1) / kBlockTexels; }
// 64-bit words of one camera's visibility bits over `texels` texels (whole blocks).
inline size_t seen_words(size_t texels) { return block_count(texels) * kWordsPerBlock; }
inline bool seen_bit(const std::vector<uint64_t>& bits, size_t k) { return (bits[k >> 6] >> (k & 63)) & 1u; }

// One camera's samples over the atlas: a bit per texel (1 = a sample; seen_words words), the
// samples in texel order.
template <class S>
struct CameraSamples {
  std::vector<uint64_t> seen;
  std::vector<S> samples;
};

// Camera c over texels [begin, end) through sample_camera_block (the same candidates, the
// same 16-ray packets, flushed at the block's end), appending the samples in texel order and
// setting their bits. Returns the rays cast.
template <class S>
size_t sample_block(const Atlas& atlas, const RayScene& scene, const CameraF& cam, uint16_t c,
                    const SplitPhoto& photo, size_t begin, size_t end, float offset,
                    const ReliefSurface& relief, uint64_t* seen, std::vector<S>* out) {
  return sample_camera_block(atlas, scene, cam, photo, begin, end, offset, relief,
                             [&](size_t texel, const float v[6], float weight) {
                               S q{};
                               encode_sample(c, v, weight, &q);
                               if (!slot_used(q)) return;
                               out->push_back(q);
                               const size_t k = texel - begin;
                               seen[k >> 6] |= uint64_t(1) << (k & 63);
                             });
}

// Camera c over the whole atlas, groups of blocks in parallel, into `out` (`reserve` samples
// reserved up front), at the texels displaced by `relief` (BakeOptions::relief_heights; empty:
// the proxy). Returns the rays cast.
template <class S>
size_t sample_camera(const Atlas& atlas, const RayScene& scene, const CameraF& cam, uint16_t c,
                     const SplitPhoto& photo, float offset, const ReliefSurface& relief, size_t reserve,
                     CameraSamples<S>* out) {
  const size_t ntex = atlas.texels.size();
  const size_t nblocks = block_count(ntex);
  out->seen.assign(nblocks * kWordsPerBlock, 0);
  out->samples.clear();
  out->samples.reserve(reserve);
  struct BlockOut {
    std::vector<S> samples;
    size_t rays = 0;
  };
  std::vector<BlockOut> blocks(std::min(nblocks, kGroupBlocks));
  size_t rays = 0;
  for (size_t g0 = 0; g0 < nblocks; g0 += kGroupBlocks) {
    const size_t g1 = std::min(nblocks, g0 + kGroupBlocks);
    tbb::parallel_for(g0, g1, [&](size_t b) {
      BlockOut& bo = blocks[b - g0];
      bo.samples.clear();
      const size_t begin = b * kBlockTexels, end = std::min(ntex, begin + kBlockTexels);
      bo.rays = sample_block(atlas, scene, cam, c, photo, begin, end, offset, relief, &out->seen[b * kWordsPerBlock],
                             &bo.samples);
    });
    for (size_t b = g0; b < g1; ++b) {
      const BlockOut& bo = blocks[b - g0];
      out->samples.insert(out->samples.end(), bo.samples.begin(), bo.samples.end());
      rays += bo.rays;
    }
  }
  if (out->samples.capacity() > out->samples.size() + out->samples.size() / 4) out->samples.shrink_to_fit();
  return rays;
}

// Camera c's exposure observations: observe_exposure at every picked texel (every
// exposure_stride(texels, stride)-th of the atlas), in ascending texel order.
std::vector<ExposureObservation> observe_camera(const Atlas& atlas, const RayScene& scene, const CameraF& cam,
                                                uint16_t c, const SplitPhoto& photo, float offset, size_t stride = 0);

// The gains from every camera's observations in any order (estimate_exposure's): sorted
// texel-major with cameras ascending (the keys are unique), the texels one photo alone sees
// dropped, then solve_exposure.
ExposureReport reduce_exposure(std::vector<ExposureObservation> observations, size_t camera_count);

// The texel-major CSR from the per-camera samples (index = camera), ascending camera order
// within a texel. `asset->texels` holds the texel records already (their flags are set here from
// the sample counts); `asset->sample_offsets` and `samples` are filled. The cameras' vectors are
// released as they are consumed. Returns the unseen texel count.
template <class S>
size_t scatter_samples(std::vector<CameraSamples<S>>& per_camera, AssetData* asset, std::vector<S>* samples) {
  const size_t ntex = asset->texels.size(), ncam = per_camera.size();
  const size_t nblocks = block_count(ntex);
  // Per camera and block, where the block's samples start in the camera's list; per block, its
  // first sample in the asset.
  std::vector<uint64_t> camera_start(ncam * (nblocks + 1)), block_start(nblocks + 1, 0);
  tbb::parallel_for(size_t(0), ncam, [&](size_t c) {
    uint64_t acc = 0;
    for (size_t b = 0; b < nblocks; ++b) {
      camera_start[c * (nblocks + 1) + b] = acc;
      for (size_t w = 0; w < kWordsPerBlock; ++w)
        acc += uint64_t(__builtin_popcountll(per_camera[c].seen[b * kWordsPerBlock + w]));
    }
    camera_start[c * (nblocks + 1) + nblocks] = acc;
  });
  for (size_t b = 0; b < nblocks; ++b) {
    uint64_t in_block = 0;
    for (size_t c = 0; c < ncam; ++c)
      in_block += camera_start[c * (nblocks + 1) + b + 1] - camera_start[c * (nblocks + 1) + b];
    block_start[b + 1] = block_start[b] + in_block;
  }
  samples->resize(block_start[nblocks]);
  asset->sample_offsets.resize(ntex + 1);
  std::atomic<size_t> unseen{0};
  tbb::parallel_for(size_t(0), nblocks, [&](size_t b) {
    std::vector<uint64_t> cursor(ncam);
    for (size_t c = 0; c < ncam; ++c) cursor[c] = camera_start[c * (nblocks + 1) + b];
    uint64_t pos = block_start[b];
    size_t local_unseen = 0;
    const size_t begin = b * kBlockTexels, end = std::min(ntex, begin + kBlockTexels);
    for (size_t k = begin; k < end; ++k) {
      asset->sample_offsets[k] = pos;
      for (size_t c = 0; c < ncam; ++c)
        if (seen_bit(per_camera[c].seen, k)) (*samples)[pos++] = per_camera[c].samples[cursor[c]++];
      const uint32_t count = uint32_t(pos - asset->sample_offsets[k]);
      asset->texels[k].flags = count == 0 ? kTexelUnseen : 0;
      local_unseen += count == 0;
    }
    unseen += local_unseen;
  });
  asset->sample_offsets[ntex] = block_start[nblocks];
  per_camera.clear();
  per_camera.shrink_to_fit();
  return unseen;
}

}  // namespace machtex::detail
