// Relief estimation (bake/relief.h) on scenes with a known height field: a plane proxy in front of a
// textured wall with a step (a part 6 cm proud, a part 4 cm recessed), and a wall that is the
// proxy itself. The recovered heights are checked against the truth; the bake is deterministic
// over thread counts; the samples are taken on the displaced surface.

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "bake/bake_fixture.h"
#include "bake/pipeline.h"
#include "bake/relief.h"
#include "bake/synth/capture.h"
#include "geometry/ray_scene.h"
#include "runtime/asset.h"
#include "runtime/playback.h"

namespace machtex {
namespace {

constexpr float kTexel = 0.01f;

float true_height(float x, bool step) { return test::step_wall_height(x, step); }
Image photograph_wall(const Camera& cam, bool step) { return test::photograph_step_wall(cam, step); }
std::vector<Camera> wall_cameras() { return test::step_wall_cameras(); }

struct Baked {
  AssetData data;
  PipelineReport report;
};

Baked bake_photos(const std::vector<Camera>& cams, const std::vector<Image>& photos, bool relief,
                  bool self_check = true) {
  PipelineOptions po;
  po.texel_size = kTexel;
  po.relief.enabled = relief;
  po.relief.self_check = self_check;
  po.relief.range = 0.15f;
  Baked b;
  auto data = bake_proxy_in_memory(test::textured_plane(0.f, 2.f, 1.5f), cams, photos, po, {}, &b.report);
  EXPECT_TRUE(data) << data.message();
  if (data) b.data = std::move(*data);
  return b;
}

Baked bake_wall(bool step, bool relief, bool self_check = true) {
  const std::vector<Camera> cams = wall_cameras();
  std::vector<Image> photos;
  for (const Camera& c : cams) photos.push_back(photograph_wall(c, step));
  return bake_photos(cams, photos, relief, self_check);
}

// The stepped wall without texture: one albedo, lit by a light that changes slowly over the wall
// (the same for every camera: Lambertian, view-independent). Nothing in the photos says where
// the surface is.
Image photograph_plain_wall(const Camera& cam) {
  return test::photograph(cam, [&](const glm::dvec3& c, const glm::dvec3& d, glm::vec3& v) {
    if (!(d.y > 0)) return false;
    const glm::dvec3 p = c + ((-true_height(0.5f, true) - c.y) / d.y) * d;
    const float shade = 0.35f + 0.3f * float(std::cos(1.7 * p.x) * std::sin(0.9 * p.z + 0.4));
    v = glm::vec3(0.8f, 0.7f, 0.6f) * shade;
    return true;
  });
}

// Heights of an asset, 0 everywhere when it stores none.
float height_of(const AssetData& a, size_t k) { return a.heights.empty() ? 0.f : a.heights[k]; }

// |h - h_true| over the texels away from the step and the wall's border (where the patch and the
// median reach past what the photos show), sorted.
std::vector<float> height_errors(const AssetData& a, bool step) {
  std::vector<float> err;
  for (size_t k = 0; k < a.texels.size(); ++k) {
    const float x = a.texels[k].position[0], z = a.texels[k].position[2];
    if (x < 0.1f || x > 1.9f || z < 0.1f || z > 1.4f || std::abs(x - 1.f) < 0.08f) continue;
    err.push_back(std::abs(height_of(a, k) - true_height(x, step)));
  }
  std::sort(err.begin(), err.end());
  return err;
}

TEST(Relief, RecoversAStepFromThePhotos) {
  const Baked b = bake_wall(true, true);
  ASSERT_EQ(b.data.heights.size(), b.data.texels.size());
  EXPECT_FLOAT_EQ(b.data.relief_range, 0.15f);
  const std::vector<float> err = height_errors(b.data, true);
  ASSERT_GT(err.size(), 20000u);
  const float median = err[err.size() / 2], p90 = err[err.size() * 9 / 10];
  EXPECT_LE(median, 2.f * kTexel) << "p90 " << p90;
  EXPECT_LE(p90, 4.f * kTexel) << "median " << median;
  EXPECT_TRUE(b.report.relief);
  EXPECT_GT(b.report.relief_estimate.confident_texels, b.data.texels.size() / 2);
}

TEST(Relief, FlatWallStaysOnTheProxy) {
  // The estimator alone keeps 99% of the texels within a texel of the truth ...
  const Baked unchecked = bake_wall(false, true, false);
  const std::vector<float> err = height_errors(unchecked.data, false);
  ASSERT_FALSE(err.empty());
  const size_t within = size_t(std::upper_bound(err.begin(), err.end(), kTexel) - err.begin());
  EXPECT_GE(double(within), 0.99 * double(err.size())) << "p99 " << err[err.size() * 99 / 100];
  // ... and the self-check finds nothing the proxy does not explain as well: no region keeps
  // heights, and the asset stores none.
  const Baked b = bake_wall(false, true);
  const ReliefEstimate& e = b.report.relief_estimate;
  EXPECT_GT(e.regions, 20u);
  EXPECT_EQ(e.kept_regions, 0u);
  EXPECT_EQ(e.kept_texels, 0u);
  EXPECT_TRUE(b.data.heights.empty());
  EXPECT_GT(e.checked_samples, b.data.texels.size());
  EXPECT_NEAR(e.heldout_rms_kept, e.heldout_rms_proxy, 1e-9);
}

TEST(Relief, TexturelessWallStaysOnTheProxy) {
  // The step is there, but no photo shows it: whatever heights the sweep picks, they cannot
  // explain the held-out photos better than the proxy.
  const std::vector<Camera> cams = wall_cameras();
  std::vector<Image> photos;
  for (const Camera& c : cams) photos.push_back(photograph_plain_wall(c));
  const Baked b = bake_photos(cams, photos, true);
  EXPECT_EQ(b.report.relief_estimate.kept_regions, 0u);
  EXPECT_TRUE(b.data.heights.empty());
}

TEST(Relief, SelfCheckKeepsTheStepAndLowersTheHeldOutError) {
  const Baked b = bake_wall(true, true);
  const ReliefEstimate& e = b.report.relief_estimate;
  // Regions over the textured wall away from its border keep their heights.
  EXPECT_GT(double(e.kept_texels), 0.6 * double(b.data.texels.size()));
  EXPECT_GT(e.kept_regions, e.regions / 2);
  EXPECT_LT(e.heldout_rms_relief, 0.8 * e.heldout_rms_proxy);
  EXPECT_LT(e.heldout_rms_kept, 0.8 * e.heldout_rms_proxy);
}

TEST(Relief, KeepsTheFacadesRecessedWindows) {
  // The built-in façade at the quick demo's size (6 photos of 320 x 240): the plane proxy misses
  // its window recesses (0.25 m deep). Where the true surface is recessed, the self-check keeps the
  // heights the photos give.
  CaptureOptions co;
  co.photo_count = 6;
  co.photo_width = 320;
  co.photo_height = 240;
  co.frame_count = 0;
  co.orbit_count = 0;
  auto cap = capture_scene(co);
  ASSERT_TRUE(cap) << cap.message();
  PipelineOptions po;
  po.relief.enabled = true;
  PipelineReport rep;
  auto data = bake_proxy_in_memory(cap->scene.proxy, cap->photo_cameras, cap->photos, po, {}, &rep);
  ASSERT_TRUE(data) << data.message();
  ASSERT_FALSE(data->heights.empty());
  auto truth = RayScene::build(cap->scene.geometry);
  ASSERT_TRUE(truth);
  const float range = rep.relief_estimate.range;
  size_t recessed = 0, recovered = 0;
  for (size_t k = 0; k < data->texels.size(); ++k) {
    const TexelRecord& t = data->texels[k];
    const glm::vec3 p(t.position[0], t.position[1], t.position[2]), n = decode_normal_oct(t.normal);
    const RayHit hit = truth->intersect(p + range * n, -n, 0.f, 2.f * range);
    if (!hit.hit || std::abs(glm::dot(glm::normalize(hit.geometric_normal), n)) < 0.5f) continue;
    const float h_true = range - hit.t;
    if (h_true > -0.2f) continue;  // the recesses' floors (glazing), not the wall or the frames
    ++recessed;
    recovered += data->heights[k] < -0.1f;
  }
  ASSERT_GT(recessed, 1000u);
  EXPECT_GT(double(recovered), 0.5 * double(recessed)) << recovered << " of " << recessed;
  std::printf("recessed texels recovered: %zu of %zu\n", recovered, recessed);
}

TEST(Relief, FewerThanFourCamerasKeepTheProxy) {
  std::vector<Camera> cams = wall_cameras();
  cams.resize(3);
  std::vector<Image> photos;
  for (const Camera& c : cams) photos.push_back(photograph_wall(c, true));
  const Baked b = bake_photos(cams, photos, true);
  EXPECT_TRUE(b.report.relief);
  EXPECT_EQ(b.report.relief_estimate.regions, 0u);
  EXPECT_TRUE(b.data.heights.empty());
}

TEST(Relief, SamplesAreTakenOnTheDisplacedSurface) {
  // With the heights, every camera's sample of a texel describes the same surface point, so the
  // cameras agree with each other far better than on the bare proxy.
  auto spread = [](const AssetData& a) {
    double sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < a.texels.size(); ++k) {
      const float x = a.texels[k].position[0];
      if (x < 0.2f || x > 1.8f || std::abs(x - 1.f) < 0.1f) continue;
      const uint64_t b = a.sample_offsets[k], e = a.sample_offsets[k + 1];
      if (e - b < 2) continue;
      float lo = 1e9f, hi = -1e9f;
      for (uint64_t s = b; s < e; ++s) {
        const float v = float(int(a.samples8[s].t_n[1]) + a.samples8[s].t_m[1]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      sum += hi - lo;
      ++n;
    }
    return sum / double(std::max<size_t>(n, 1));
  };
  const Baked plain = bake_wall(true, false), relief = bake_wall(true, true);
  EXPECT_TRUE(plain.data.heights.empty());
  EXPECT_LT(spread(relief.data), 0.5 * spread(plain.data));
}

TEST(Relief, SameBytesForAnyThreadCount) {
  std::vector<uint8_t> first;
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    const Baked b = bake_wall(true, true);
    auto bytes = serialize_asset(b.data);
    ASSERT_TRUE(bytes) << bytes.message();
    if (first.empty()) first = *bytes;
    else EXPECT_TRUE(*bytes == first) << "threads " << threads;
  }
}

TEST(Relief, PlaysWithParallaxAndBetterMatchesTheTruthOffAxis) {
  // A view the photos do not have: the relief asset with the march against the plain one.
  const Baked plain = bake_wall(true, false), relief = bake_wall(true, true);
  Asset pa = Asset::from_data(plain.data), ra = Asset::from_data(relief.data);
  const Camera view = look_at_camera("view", 320, 240, 50.0, glm::dvec3(2.6, -2.0, 1.3), glm::dvec3(1.0, 0.0, 0.75),
                                     glm::dvec3(0, 0, 1));
  const Image truth = photograph_wall(view, true);
  auto error = [&](const Asset& a, bool on) {
    PlaybackOptions o;
    o.relief.enabled = on;
    const Frame f = render_single_view(a.view(), view, o);
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        if (!f.coverage[size_t(y) * f.width + x]) continue;
        sum += std::abs(double(f.color.at(x, y, 1)) - double(truth.at(x, y, 1)));
        ++n;
      }
    return sum / double(std::max<size_t>(n, 1));
  };
  const double plain_err = error(pa, true), relief_on = error(ra, true), relief_off = error(ra, false);
  EXPECT_LT(relief_on, 0.8 * plain_err) << "off " << relief_off;
  EXPECT_LT(relief_on, relief_off);
}

TEST(Relief, BadOptions) {
  ReliefBakeOptions o;
  o.range = -1.f;
  EXPECT_NE(validate(o).message().find("height range"), std::string::npos);
  EXPECT_EQ(validate(o).message().find("--"), std::string::npos);  // a library names no flag
  o.range = std::nanf("");
  EXPECT_FALSE(validate(o));
  o.range = 0.1f;
  EXPECT_TRUE(validate(o));
  o.region_size = 2;
  EXPECT_FALSE(validate(o));
  o.region_size = 32;
  o.min_gain = 1.f;
  EXPECT_FALSE(validate(o));
  o.min_gain = 0.05f;
  EXPECT_TRUE(validate(o));
  BakeOptions bo;
  bo.relief_heights = {0.2f};
  bo.relief_range = 0.1f;
  EXPECT_FALSE(validate(bo));
}

}  // namespace
}  // namespace machtex
