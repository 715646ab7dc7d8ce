#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include "atlas/atlas.h"
#include "atlas/texel_size.h"
#include "bake/bake_fixture.h"
#include "bake/baker.h"
#include "geometry/ray_scene.h"
#include "runtime/sample_codec.h"

namespace machtex {
namespace {

// Photos with t_n = the photo and t_m = 0: sampling tests do not depend on the split.
SplitPhoto unsplit(const Image& photo) {
  SplitResult s;
  s.t_n = photo;
  s.t_m = Image(photo.width, photo.height, photo.channels, 0.f);
  return interleave(s);
}

struct Scene {
  Mesh proxy = test::textured_plane(-1.f, 4.f, 3.f);
  std::vector<Camera> cameras = test::plane_cameras(3);
  std::vector<SplitPhoto> photos;
  Atlas atlas;
  std::optional<RayScene> rays;
  Scene() {
    for (const Camera& c : cameras) photos.push_back(unsplit(test::photograph_plane(c, -1.f, 4.f, 3.f)));
    AtlasOptions o;
    o.texel_size = 0.05f;
    atlas = *build_atlas(proxy, o);
    rays.emplace(std::move(*RayScene::build(proxy)));
  }
};

TEST(Bake, WithReliefTheDisplacedSurfaceOccludes) {
  // Heights that recess the wall 40 cm right of x = 1: the recess's left wall hides its floor
  // near it from the camera on the left (within 0.4 m * tan of its angle, about 22 cm), not from
  // the camera on the right; the bare proxy hides nothing.
  Scene s;
  AtlasOptions o;
  o.texel_size = 0.02f;
  s.atlas = *build_atlas(s.proxy, o);
  BakeOptions bo;
  bo.relief_range = 0.5f;
  for (const TexelSample& t : s.atlas.texels) bo.relief_heights.push_back(t.position.x > 1.f ? -0.4f : 0.f);
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, bo, {});
  ASSERT_TRUE(asset) << asset.message();
  auto seen_by = [&](size_t k, uint16_t camera) {
    for (uint64_t i = asset->sample_offsets[k]; i < asset->sample_offsets[k + 1]; ++i)
      if (asset->samples8[i].camera == camera) return true;
    return false;
  };
  size_t near = 0, near_left = 0, near_right = 0, far = 0, far_left = 0;
  for (size_t k = 0; k < s.atlas.texels.size(); ++k) {
    const glm::vec3 p = s.atlas.texels[k].position;
    if (p.z < 0.5f || p.z > 2.5f) continue;
    if (p.x > 1.03f && p.x < 1.17f) {
      ++near;
      near_left += seen_by(k, 0);
      near_right += seen_by(k, 2);
    } else if (p.x > 1.4f && p.x < 2.5f) {
      ++far;
      far_left += seen_by(k, 0);
    }
  }
  ASSERT_GT(near, 100u);
  EXPECT_EQ(near_left, 0u);
  EXPECT_GT(double(near_right), 0.95 * double(near));
  EXPECT_GT(double(far_left), 0.95 * double(far));
}

TEST(Bake, SamplesReproduceThePhotographedPattern) {
  Scene s;
  BakeStats stats;
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {}, &stats);
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_EQ(asset->texels.size(), s.atlas.texels.size());
  EXPECT_GT(stats.visible_samples, asset->texels.size());  // most texels are seen more than once
  EXPECT_EQ(stats.visible_samples, asset->samples8.size());
  ASSERT_TRUE(validate_asset_data(*asset)) << validate_asset_data(*asset).message();
  // Away from the sharp square, samples match the painted pattern at the texel's position.
  double worst = 0;
  size_t checked = 0;
  for (size_t k = 0; k < asset->texels.size(); ++k) {
    const TexelRecord& r = asset->texels[k];
    const float x = r.position[0], z = r.position[2];
    if (x > 0.3f && x < 1.7f && z > 0.8f && z < 2.2f) continue;
    // The photos' edge pixels mix the plane with the black background.
    if (x < -0.85f || x > 2.85f || z < 0.15f || z > 2.85f) continue;
    for (uint64_t i = asset->sample_offsets[k]; i < asset->sample_offsets[k + 1]; ++i) {
      glm::vec3 tn, tm;
      decode_srgb8(asset->samples8[i], &tn, &tm);
      const glm::vec3 expect = test::plane_pattern(x, z);
      worst = std::max(worst, double(glm::length(tn + tm - expect)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_LT(worst, 0.03);
}

TEST(Bake, TexelsOutsideEveryPhotoAreFlaggedUnseen) {
  Scene s;
  s.proxy = test::textured_plane(-30.f, 60.f, 3.f);  // far wider than the views
  AtlasOptions o;
  o.texel_size = 0.1f;
  s.atlas = *build_atlas(s.proxy, o);
  s.rays.emplace(std::move(*RayScene::build(s.proxy)));
  BakeStats stats;
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {}, &stats);
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_GT(stats.unseen_texels, 0u);
  for (size_t k = 0; k < asset->texels.size(); ++k) {
    const bool unseen = asset->texels[k].flags & kTexelUnseen;
    EXPECT_EQ(unseen, asset->sample_offsets[k] == asset->sample_offsets[k + 1]);
    if (std::abs(asset->texels[k].position[0]) > 25.f) {
      EXPECT_TRUE(unseen);
    }
  }
}

TEST(Bake, OccludedAndBackFacingCamerasAreLeftOut) {
  Scene s;
  // A blocker square 1 m in front of the plane, covering x in [0, 1], z in [1, 2].
  Mesh proxy = s.proxy;
  Mesh blocker = test::textured_plane(0.f, 1.f, 1.f);
  for (auto& p : blocker.positions) { p.y = -1.f; p.z += 1.f; }
  append(&proxy, blocker);
  auto rays = RayScene::build(proxy);
  ASSERT_TRUE(rays);
  // A camera behind the wall, looking at its back: never visible (back-facing).
  std::vector<Camera> cams = s.cameras;
  cams.push_back(look_at_camera("behind", 160, 120, 50.0, {1, 5, 1.6}, {1, 0, 1.5}, {0, 0, 1}));
  std::vector<SplitPhoto> photos = s.photos;
  photos.push_back(s.photos[0]);
  auto asset = bake_atlas_in_memory(s.atlas, *rays, cams, photos, BakeOptions{}, {});
  ASSERT_TRUE(asset) << asset.message();
  const glm::dvec3 c1 = cams[1].center();  // the middle camera, looking straight at x = 1
  size_t shadowed = 0;
  for (size_t k = 0; k < asset->texels.size(); ++k) {
    const glm::vec3 x(asset->texels[k].position[0], asset->texels[k].position[1], asset->texels[k].position[2]);
    // Does the segment texel -> camera 1 pass through the blocker (y = -1)?
    const double t = (-1.0 - x.y) / (c1.y - x.y);
    const glm::dvec3 p = glm::dvec3(x) + t * (c1 - glm::dvec3(x));
    const bool blocked = p.x > 0.02 && p.x < 0.98 && p.z > 1.02 && p.z < 1.98;
    bool has1 = false;
    for (uint64_t i = asset->sample_offsets[k]; i < asset->sample_offsets[k + 1]; ++i) {
      EXPECT_NE(asset->samples8[i].camera, 3) << "a back-facing camera was sampled";
      has1 |= asset->samples8[i].camera == 1;
    }
    if (blocked) {
      EXPECT_FALSE(has1);
      ++shadowed;
    }
  }
  EXPECT_GT(shadowed, 50u);
}

TEST(Bake, BorderWeightsFeatherTowardsThePhotoBorder) {
  Scene s;
  s.proxy = test::textured_plane(-30.f, 60.f, 3.f);
  AtlasOptions o;
  o.texel_size = 0.05f;
  s.atlas = *build_atlas(s.proxy, o);
  s.rays.emplace(std::move(*RayScene::build(s.proxy)));
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {});
  ASSERT_TRUE(asset);
  int min_w = 255, max_w = 0;
  for (const Sample8& q : asset->samples8) {
    min_w = std::min<int>(min_w, q.weight);
    max_w = std::max<int>(max_w, q.weight);
  }
  EXPECT_EQ(max_w, 255);
  EXPECT_LT(min_w, 64);
  EXPECT_GT(min_w, 0);  // a weight that would round to 0 is not stored
}

TEST(Bake, MaskedPixelsAreNeverSampledAndWeightsFeatherTowardsTheMask) {
  Scene s;
  const Camera& cam = s.cameras[1];
  // Camera 1's left half is an occluder.
  std::vector<uint8_t> mask(size_t(cam.width) * cam.height, 1);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width / 2; ++x) mask[size_t(y) * cam.width + x] = 0;
  std::vector<SplitPhoto> photos = s.photos;
  const float feather = 8.f;
  ASSERT_TRUE(apply_mask(mask, feather, &photos[1]));
  auto plain = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {});
  auto masked = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, photos, BakeOptions{}, {});
  ASSERT_TRUE(plain);
  ASSERT_TRUE(masked);
  auto weight_of = [](const AssetData& a, size_t k, uint16_t camera) {
    for (uint64_t i = a.sample_offsets[k]; i < a.sample_offsets[k + 1]; ++i)
      if (a.samples8[i].camera == camera) return int(a.samples8[i].weight);
    return -1;
  };
  size_t hidden = 0, ramp = 0, kept = 0;
  for (size_t k = 0; k < masked->texels.size(); ++k) {
    const glm::vec3 p(masked->texels[k].position[0], masked->texels[k].position[1], masked->texels[k].position[2]);
    glm::dvec2 px;
    if (!cam.project(glm::dvec3(p), &px)) continue;
    const int before = weight_of(*plain, k, 1), after = weight_of(*masked, k, 1);
    if (before < 0) continue;
    const double inside = px.x - cam.width / 2;  // pixels into the usable half
    if (inside < -1.0) {
      EXPECT_EQ(after, -1) << "a masked pixel was sampled";
      ++hidden;
    } else if (inside > feather + 1.0) {
      EXPECT_EQ(after, before);
      ++kept;
    } else if (inside > 1.0 && inside < feather - 1.0) {
      EXPECT_LT(after, before);
      ++ramp;
    }
    // The other cameras are untouched.
    EXPECT_EQ(weight_of(*plain, k, 0), weight_of(*masked, k, 0));
  }
  EXPECT_GT(hidden, 100u);
  EXPECT_GT(kept, 100u);
  EXPECT_GT(ramp, 10u);
  EXPECT_LT(masked->samples8.size(), plain->samples8.size());
  EXPECT_FALSE(apply_mask(std::vector<uint8_t>(7, 1), feather, &photos[0]));
}

TEST(Bake, ExposureGainsFromX07ToX13AreEqualisedWithinTwoPercent) {
  Scene s;
  s.cameras = test::plane_cameras(5);
  // Known per-photo, per-channel gains between 0.7 and 1.3.
  const std::vector<glm::vec3> truth = {{1.0f, 1.0f, 1.0f}, {0.7f, 0.8f, 0.9f}, {1.3f, 1.2f, 1.1f},
                                        {0.85f, 1.25f, 0.75f}, {1.15f, 0.72f, 1.28f}};
  s.photos.clear();
  for (size_t i = 0; i < s.cameras.size(); ++i) {
    Image photo = test::photograph_plane(s.cameras[i], -1.f, 4.f, 3.f);
    // Plus +-5% pixel noise and a bright patch (a reflection) in the middle photo: the median
    // estimates must not follow them.
    uint32_t state = 12345u + uint32_t(i);
    for (size_t p = 0; p < photo.pixel_count(); ++p)
      for (int c = 0; c < 3; ++c) {
        state = state * 1664525u + 1013904223u;
        const float noise = 1.f + 0.1f * (float(state >> 8) / float(1 << 24) - 0.5f);
        photo.pixels[p * 3 + size_t(c)] *= truth[i][c] * noise;
      }
    if (i == 2)
      for (int y = 20; y < 50; ++y)
        for (int x = 60; x < 100; ++x) photo.set_rgb(x, y, photo.rgb(x, y) * 1.6f);
    s.photos.push_back(unsplit(photo));
  }
  auto report = estimate_exposure(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{});
  ASSERT_TRUE(report) << report.message();
  EXPECT_GT(report->texels_used, 1000u);
  EXPECT_EQ(report->unmatched_photos, 0u);
  // Gains are relative (geometric mean 1): compare ratios to photo 0.
  float worst = 0.f;
  for (size_t i = 1; i < truth.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const float expected = truth[i][c] / truth[0][c];
      const float got = report->gains[i][c] / report->gains[0][c];
      EXPECT_NEAR(got / expected, 1.f, 0.02f) << "photo " << i << " channel " << c;
      worst = std::max(worst, std::abs(got / expected - 1.f));
    }
  std::printf("exposure: worst relative gain error %.4f over %zu shared texels\n", worst, report->texels_used);
  // Equalised, the bake's samples of one texel agree across photos.
  apply_exposure(report->gains, &s.photos);
  BakeOptions o;
  o.encoding = SampleEncoding::half;
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, o, {});
  ASSERT_TRUE(asset);
  std::vector<float> spread;
  for (size_t k = 0; k < asset->texels.size(); ++k) {
    const uint64_t a = asset->sample_offsets[k], b = asset->sample_offsets[k + 1];
    if (b - a < 2) continue;
    for (int c = 0; c < 3; ++c) {
      float lo = 1e9f, hi = 0.f;
      for (uint64_t i = a; i < b; ++i) {
        const float v = half_to_float(asset->samples_half[i].t_n[c]);
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
      if (lo > 0.05f) spread.push_back(hi / lo - 1.f);
    }
  }
  ASSERT_GT(spread.size(), 1000u);
  std::nth_element(spread.begin(), spread.begin() + spread.size() / 2, spread.end());
  EXPECT_LT(spread[spread.size() / 2], 0.12f) << "median spread between photos of one texel (noise: up to 10%)";
  std::printf("exposure: median spread between the photos of one texel after equalising %.4f\n",
              spread[spread.size() / 2]);
}

TEST(Bake, TheAssetIsByteIdenticalForAnyThreadCount) {
  Scene s;
  std::vector<std::vector<uint8_t>> files;
  for (int threads : {1, 2, 3}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {});
    ASSERT_TRUE(asset);
    auto bytes = serialize_asset(*asset);
    ASSERT_TRUE(bytes);
    files.push_back(std::move(*bytes));
  }
  EXPECT_EQ(files[0], files[1]);
  EXPECT_EQ(files[0], files[2]);
}

TEST(Bake, HalfEncodingKeepsLinearValues) {
  Scene s;
  BakeOptions o;
  o.encoding = SampleEncoding::half;
  auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, o, {});
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_TRUE(asset->samples8.empty());
  EXPECT_FALSE(asset->samples_half.empty());
  EXPECT_TRUE(validate_asset_data(*asset));
}

TEST(Bake, ErrorsForUnusableInput) {
  Scene s;
  // Cameras that look away from the proxy.
  std::vector<Camera> away;
  for (const Camera& c : s.cameras) {
    away.push_back(look_at_camera(c.name, c.width, c.height, 50.0, c.center(), c.center() + glm::dvec3(0, -1, 0), {0, 0, 1}));
  }
  auto none = bake_atlas_in_memory(s.atlas, *s.rays, away, s.photos, BakeOptions{}, {});
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("no camera sees"), std::string::npos) << none.message();
  // A photo of the wrong size.
  std::vector<SplitPhoto> photos = s.photos;
  photos[1].width /= 2;
  EXPECT_FALSE(bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, photos, BakeOptions{}, {}));
  // Mismatched counts.
  photos.pop_back();
  EXPECT_FALSE(bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, photos, BakeOptions{}, {}));
  BakeOptions bad;
  bad.border_feather = -1;
  EXPECT_FALSE(bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, bad, {}));
}

TEST(Bake, CancellingThroughProgressStopsWithAnError) {
  Scene s;
  auto r = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{},
                      [](const char*, float) { return false; });
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("cancelled"), std::string::npos);
}

TEST(TexelSize, IsTheFinestFootprintOfTheCamerasThatSeeThePoint) {
  Mesh proxy = test::textured_plane(-1.f, 4.f, 3.f);
  auto rays = RayScene::build(proxy);
  ASSERT_TRUE(rays);
  // One camera straight in front at 5 m: footprint = 5 / f.
  Camera c = look_at_camera("c", 400, 300, 60.0, {1, -5, 1.5}, {1, 0, 1.5}, {0, 0, 1});
  auto t = derive_texel_size(proxy, *rays, {c});
  ASSERT_TRUE(t) << t.message();
  // Points off-centre are further away and more oblique: the median is a little above 5/f.
  EXPECT_GT(*t, 5.0 / c.fx * 0.99);
  EXPECT_LT(*t, 5.0 / c.fx * 1.15);
  // A second, closer camera halves it where it sees the wall.
  Camera near = look_at_camera("n", 400, 300, 90.0, {1, -2.5, 1.5}, {1, 0, 1.5}, {0, 0, 1});
  auto t2 = derive_texel_size(proxy, *rays, {c, near});
  ASSERT_TRUE(t2);
  EXPECT_LT(*t2, *t);
  // No camera sees the proxy: an error.
  Camera away = look_at_camera("a", 400, 300, 60.0, {1, -5, 1.5}, {1, -10, 1.5}, {0, 0, 1});
  EXPECT_FALSE(derive_texel_size(proxy, *rays, {away}));
}

TEST(RawRays, CollectsTheBakesRaysAndMeasuresThroughput) {
  Scene s;
  BakeStats stats;
  ASSERT_TRUE(bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {}, &stats));
  OcclusionRays rays = collect_occlusion_rays(s.atlas, s.cameras, *s.rays, BakeOptions{}, size_t(1) << 30);
  EXPECT_EQ(rays.origin.size(), stats.rays);
  EXPECT_GT(raw_occlusion_rays_per_second(*s.rays, rays, false), 0.0);
  EXPECT_GT(raw_occlusion_rays_per_second(*s.rays, rays, true), 0.0);
}

}  // namespace
}  // namespace machtex
