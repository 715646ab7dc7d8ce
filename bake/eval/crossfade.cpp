#include "bake/eval/crossfade.h"

#include <tbb/parallel_for.h>

#include "bake/eval/metrics.h"
#include "runtime/blend.h"
#include "runtime/sample_codec.h"

namespace machtex {

namespace {
bool find_sample(const AssetView& a, size_t texel, int camera, glm::vec3* t_n, glm::vec3* t_m) {
  for (uint64_t s = a.sample_offsets[texel]; s < a.sample_offsets[texel + 1]; ++s) {
    if (a.encoding == SampleEncoding::srgb8) {
      if (a.samples8[s].camera == camera) { decode_srgb8(a.samples8[s], t_n, t_m); return true; }
    } else {
      if (a.samples_half[s].camera == camera) { decode_half(a.samples_half[s], t_n, t_m); return true; }
    }
  }
  return false;
}
}  // namespace

Result<Crossfade> crossfade(const AssetView& a, const CrossfadeOptions& o) {
  const int ncam = int(a.cameras.size());
  Crossfade out;
  out.camera_a = o.camera_a >= 0 ? o.camera_a : std::max(0, ncam / 2 - 1);
  out.camera_b = o.camera_b >= 0 ? o.camera_b : std::min(ncam - 1, ncam / 2);
  if (out.camera_a >= ncam || out.camera_b >= ncam || out.camera_a == out.camera_b)
    return Status::error("crossfade: needs two different cameras of the asset's " + std::to_string(ncam));
  if (o.steps < 2) return Status::error("crossfade: needs at least 2 steps");
  if (!(o.fdi_width >= 0)) return Status::error("crossfade: the fdi width must be >= 0");

  const int w = int(a.atlas_width), h = int(a.atlas_height);
  const size_t n = a.texels.size;
  std::vector<glm::vec3> tn_a(n), tm_a(n), tn_b(n), tm_b(n);
  std::vector<uint8_t> both(n, 0);
  tbb::parallel_for(size_t(0), n, [&](size_t k) {
    both[k] = find_sample(a, k, out.camera_a, &tn_a[k], &tm_a[k]) &&
              find_sample(a, k, out.camera_b, &tn_b[k], &tm_b[k]);
  });
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  for (size_t k = 0; k < n; ++k)
    if (both[k]) {
      mask[a.texels[k].texel] = 1;
      ++out.common_texels;
    }
  if (out.common_texels == 0)
    return Status::error("crossfade: cameras '" + a.cameras[size_t(out.camera_a)].name + "' and '" +
                         a.cameras[size_t(out.camera_b)].name + "' see no texel in common");

  Image img(w, h, 3);
  for (int step = 0; step < o.steps; ++step) {
    const float alpha = float(step) / float(o.steps - 1);
    out.alpha.push_back(alpha);
    for (int mode = 0; mode < 2; ++mode) {
      const bool fdi = mode == 1;
      // Weights (1 - alpha, alpha): the best camera is a below alpha = 0.5.
      const float wa = 1.f - alpha, wb = alpha;
      const float s_a = wa >= wb ? fdi_share(wa, wb, o.fdi_width) : 1.f - fdi_share(wb, wa, o.fdi_width);
      std::fill(img.pixels.begin(), img.pixels.end(), 0.f);
      tbb::parallel_for(size_t(0), n, [&](size_t k) {
        if (!both[k]) return;
        glm::vec3 v;
        if (fdi) v = wa * tn_a[k] + wb * tn_b[k] + s_a * tm_a[k] + (1.f - s_a) * tm_b[k];
        else v = wa * (tn_a[k] + tm_a[k]) + wb * (tn_b[k] + tm_b[k]);
        img.set_rgb(int(a.texels[k].texel % uint32_t(w)), int(a.texels[k].texel / uint32_t(w)), v);
      });
      const MachBands bands = mach_bands(srgb_luma(img), mask);
      (fdi ? out.fdi : out.linear).push_back(double(bands.count));
      if (step == (o.steps - 1) / 2) (fdi ? out.fdi_half : out.linear_half) = img;
    }
  }
  return out;
}

}  // namespace machtex
