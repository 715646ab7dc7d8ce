// The seam strategy interface's output (runtime/tm_strategy.h).

#include "runtime/tm_strategy.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "runtime/check.h"
#include "runtime/parallel.h"

namespace machtex {
namespace {

constexpr size_t kGrain = 8192;

bool seen(const TmCandidate& c) { return c.sample[0] != kNoSample; }

// The first record in [0, records) for which `bad` holds, in parallel; `records` when none does.
template <class Bad>
size_t first_record(size_t records, const Bad& bad) {
  std::atomic<size_t> first{records};
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e && r < first.load(std::memory_order_relaxed); ++r)
      if (bad(r)) {
        size_t current = first.load();
        while (r < current && !first.compare_exchange_weak(current, r)) {
        }
        return;
      }
  });
  return first.load();
}

}  // namespace

TmOutput::TmOutput(const AssetView& asset, const std::vector<TmCandidate>& candidates, ViewTexture* texture)
    : asset_(asset), candidates_(candidates), records_(asset.texels.size), by_record_(false) {
  MACHTEX_CHECK(texture != nullptr);
  MACHTEX_CHECK_EQ(candidates.size(), records_);
  MACHTEX_CHECK_EQ(texture->rgb.size(), size_t(asset.atlas_width) * asset.atlas_height * 3);
  rgb_ = texture->rgb.data();
  camera_ = texture->t_m_camera.data();
}

TmOutput::TmOutput(const AssetView& asset, const std::vector<TmCandidate>& candidates, float* t_m, uint16_t* camera)
    : asset_(asset), candidates_(candidates), records_(asset.texels.size), by_record_(true), rgb_(t_m), camera_(camera) {
  MACHTEX_CHECK(t_m != nullptr && camera != nullptr);
  MACHTEX_CHECK_EQ(candidates.size(), records_);
  parallel_for(records_, kGrain, [&](size_t b, size_t e) {
    std::fill(rgb_ + 3 * b, rgb_ + 3 * e, 0.f);
    for (size_t r = b; r < e; ++r) camera_[r] = candidates_[r].camera[0];
  });
}

void TmOutput::set_share(size_t record, float s) {
  const TmCandidate& c = candidates_[record];
  const uint32_t texel = asset_.texels[record].texel;
  if (c.sample[1] == kNoSample) {
    set(record, texel, glm::vec3(c.t_m[0][0], c.t_m[0][1], c.t_m[0][2]), c.camera[0]);
    return;
  }
  const glm::vec3 best(c.t_m[0][0], c.t_m[0][1], c.t_m[0][2]), second(c.t_m[1][0], c.t_m[1][1], c.t_m[1][2]);
  set(record, texel, s * best + (1.f - s) * second, s >= 0.5f ? c.camera[0] : c.camera[1]);
}

void TmOutput::set_all(const float* t_m, const uint16_t* cameras) {
  parallel_for(records_, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      if (!seen(candidates_[r])) continue;
      const size_t i = by_record_ ? r : asset_.texels[r].texel;
      rgb_[3 * i] += t_m[3 * r];
      rgb_[3 * i + 1] += t_m[3 * r + 1];
      rgb_[3 * i + 2] += t_m[3 * r + 2];
      if (cameras) camera_[i] = cameras[r];
    }
  });
}

void TmOutput::set_all_shares(const float* shares) {
  parallel_for(records_, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r)
      if (seen(candidates_[r])) set_share(r, shares[r]);
  });
}

size_t first_bad_t_m(const std::vector<TmCandidate>& candidates, const float* t_m) {
  return first_record(candidates.size(), [&](size_t r) {
    return seen(candidates[r]) &&
           !(std::isfinite(t_m[3 * r]) && std::isfinite(t_m[3 * r + 1]) && std::isfinite(t_m[3 * r + 2]));
  });
}

size_t first_bad_share(const std::vector<TmCandidate>& candidates, const float* shares) {
  return first_record(candidates.size(), [&](size_t r) {
    return seen(candidates[r]) && !(shares[r] >= 0.f && shares[r] <= 1.f);
  });
}

}  // namespace machtex
