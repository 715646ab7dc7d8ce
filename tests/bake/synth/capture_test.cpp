// Synthetic capture: camera layouts, the renderer (hits, shadows, antialiasing, determinism
// across thread counts), the scene variants (two camera heights, a specular lobe, a sun that
// changes per photo) and writing a capture (a failure removes what it wrote).

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "bake/synth/capture.h"
#include "common/test_util.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

const ProceduralScene& facade() {
  static const ProceduralScene s = build_scene(SceneKind::facade);
  return s;
}
const RayScene& facade_rays() {
  static const RayScene r = std::move(RayScene::build(facade().geometry).value());
  return r;
}

float horizontal_distance(const Camera& c, const glm::vec3& target) {
  const glm::dvec3 e = c.center();
  return float(std::hypot(e.x - target.x, e.y - target.y));
}

TEST(CaptureCameras, PhotosOnAStreetLevelArc) {
  const ProceduralScene& s = facade();
  for (int count : {1, 2, 8, 13}) {
    const auto cams = capture_photo_cameras(s, count, 1024, 768);
    ASSERT_EQ(int(cams.size()), count);
    double min_az = 1e9, max_az = -1e9;
    for (int i = 0; i < count; ++i) {
      const Camera& c = cams[size_t(i)];
      SCOPED_TRACE(c.name);
      EXPECT_TRUE(validate(c).is_ok()) << validate(c).message();
      EXPECT_EQ(c.width, 1024);
      EXPECT_EQ(c.height, 768);
      EXPECT_TRUE(c.distortion.is_identity());
      const glm::dvec3 e = c.center();
      EXPECT_LT(e.y, 0.0);
      EXPECT_GE(horizontal_distance(c, s.look_target), 8.f - 1e-4f);
      EXPECT_LE(horizontal_distance(c, s.look_target), 12.f + 1e-4f);
      EXPECT_GE(e.z, 1.6 - 1e-9);
      EXPECT_LE(e.z, 1.8 + 1e-9);
      // The façade centre projects well inside the frame, in front of the camera.
      glm::dvec2 px;
      double depth = 0;
      ASSERT_TRUE(c.project(glm::dvec3(s.look_target), &px, &depth));
      EXPECT_GT(depth, 7.0);
      EXPECT_NEAR(px.x, 512.0, 0.15 * 1024);
      EXPECT_NEAR(px.y, 384.0, 0.15 * 768);
      // All four façade corners are in front of the camera; the façade fills most of the width.
      double left = 1e9, right = -1e9;
      for (glm::dvec3 corner : {glm::dvec3(-6, 0, 0), glm::dvec3(6, 0, 0), glm::dvec3(-6, 0, 8), glm::dvec3(6, 0, 8)}) {
        ASSERT_TRUE(c.project(corner, &px));
        left = std::min(left, px.x);
        right = std::max(right, px.x);
      }
      EXPECT_GT(std::min(right, 1024.0) - std::max(left, 0.0), 0.5 * 1024);
      const double az = std::atan2(e.x, -e.y) * 180.0 / M_PI;
      min_az = std::min(min_az, az);
      max_az = std::max(max_az, az);
    }
    if (count > 1) {
      EXPECT_NEAR(min_az, -40.0, 1.0);
      EXPECT_NEAR(max_az, 40.0, 1.0);
    }
  }
  const auto cams = capture_photo_cameras(s, 8, 64, 48);
  EXPECT_EQ(cams[0].name, "photo_00");
  EXPECT_EQ(cams[7].name, "photo_07");
  EXPECT_EQ(cams[7].image, "photos/photo_07.png");
  // Distances vary (not all on one circle).
  float lo = 1e9f, hi = -1e9f;
  for (const Camera& c : cams) {
    lo = std::min(lo, horizontal_distance(c, s.look_target));
    hi = std::max(hi, horizontal_distance(c, s.look_target));
  }
  EXPECT_GT(hi - lo, 2.f);
}

TEST(CaptureCameras, PathIsSmoothNovelAndSpansThePhotos) {
  const ProceduralScene& s = facade();
  const auto photos = capture_photo_cameras(s, 8, 1024, 768);
  const auto path = capture_path_cameras(s, 48, 1280, 720);
  ASSERT_EQ(path.size(), 48u);
  EXPECT_EQ(path[0].name, "path_000");
  EXPECT_EQ(path[47].name, "path_047");
  EXPECT_EQ(path[47].image, "path/path_047.png");
  double max_step = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const Camera& c = path[i];
    EXPECT_TRUE(validate(c).is_ok());
    EXPECT_EQ(c.width, 1280);
    EXPECT_EQ(c.height, 720);
    EXPECT_LT(c.center().y, 0.0);
    // Not at any photo's position: a novel view.
    for (const Camera& p : photos) EXPECT_GT(glm::length(c.center() - p.center()), 0.5);
    if (i > 0) max_step = std::max(max_step, glm::length(c.center() - path[i - 1].center()));
  }
  EXPECT_LT(max_step, 0.5) << "dense enough that popping shows";
  // The path sweeps across most of the photos' span of azimuths.
  auto azimuth = [](const Camera& c) { return std::atan2(c.center().x, -c.center().y) * 180.0 / M_PI; };
  EXPECT_LT(azimuth(path.front()), azimuth(photos[1]));
  EXPECT_GT(azimuth(path.back()), azimuth(photos[6]));
}

TEST(CaptureCameras, OrbitLeavesThePhotosDirectionsBy30Degrees) {
  const ProceduralScene& s = facade();
  const auto photos = capture_photo_cameras(s, 8, 1024, 768);
  const auto orbit = capture_orbit_cameras(s, 24, 640, 360);
  ASSERT_EQ(orbit.size(), 24u);
  EXPECT_EQ(orbit[0].name, "orbit_000");
  EXPECT_EQ(orbit[23].image, "orbit/orbit_023.png");
  const glm::dvec3 centre(s.look_target);
  // Directions from the façade centre: azimuth about its normal (-y) and elevation.
  auto azimuth = [&](const Camera& c) {
    const glm::dvec3 d = c.center() - centre;
    return std::atan2(d.x, -d.y) * 180.0 / M_PI;
  };
  auto elevation = [&](const Camera& c) {
    const glm::dvec3 d = glm::normalize(c.center() - centre);
    return std::asin(d.z) * 180.0 / M_PI;
  };
  double photo_lo = 1e9, photo_hi = -1e9, photo_low_el = 1e9;
  for (const Camera& p : photos) {
    photo_lo = std::min(photo_lo, azimuth(p));
    photo_hi = std::max(photo_hi, azimuth(p));
    photo_low_el = std::min(photo_low_el, elevation(p));
  }
  double lo = 1e9, hi = -1e9, low_el = 1e9, high_el = -1e9;
  for (const Camera& c : orbit) {
    EXPECT_TRUE(validate(c).is_ok());
    EXPECT_EQ(c.width, 640);
    EXPECT_GT(c.center().z, 0.39) << c.name << " above the ground";
    EXPECT_LT(c.center().y, 0.0) << c.name << " in front of the façade";
    lo = std::min(lo, azimuth(c));
    hi = std::max(hi, azimuth(c));
    low_el = std::min(low_el, elevation(c));
    high_el = std::max(high_el, elevation(c));
  }
  // 30 degrees beyond the photos' span at either end (to the step of the loop), from below and
  // from above.
  EXPECT_NEAR(lo, photo_lo - 30.0, 2.0);
  EXPECT_NEAR(hi, photo_hi + 30.0, 2.0);
  EXPECT_LT(low_el, photo_low_el - 20.0);
  EXPECT_GT(high_el, 10.0);
}

TEST(CaptureCameras, LevelsAlternateStreetAndUpperFloors) {
  const ProceduralScene levels = build_scene(SceneKind::facade_levels);
  for (int count : {2, 8, 13}) {
    SCOPED_TRACE(count);
    const auto cams = capture_photo_cameras(levels, count, 1024, 768);
    const auto street = capture_photo_cameras(facade(), count, 1024, 768);
    ASSERT_EQ(int(cams.size()), count);
    double street_top = -1e9, upper_bottom = 1e9, previous_azimuth = -1e9;
    for (int i = 0; i < count; ++i) {
      const Camera& c = cams[size_t(i)];
      SCOPED_TRACE(c.name);
      EXPECT_TRUE(validate(c).is_ok()) << validate(c).message();
      EXPECT_EQ(c.name, street[size_t(i)].name);
      EXPECT_EQ(c.image, street[size_t(i)].image);
      const glm::dvec3 e = c.center();
      const double azimuth = std::atan2(e.x, -e.y) * 180.0 / M_PI;
      EXPECT_GT(azimuth, previous_azimuth) << "left to right";
      previous_azimuth = azimuth;
      if (i % 2 == 0) {
        // The street views are the façade's own, exactly.
        EXPECT_EQ(c.R, street[size_t(i)].R);
        EXPECT_EQ(c.t, street[size_t(i)].t);
        EXPECT_EQ(c.fx, street[size_t(i)].fx);
        street_top = std::max(street_top, e.z);
        continue;
      }
      upper_bottom = std::min(upper_bottom, e.z);
      EXPECT_GE(e.z, 6.0 - 1e-9);
      EXPECT_LE(e.z, 10.0 + 1e-9);
      EXPECT_GE(horizontal_distance(c, levels.look_target), 14.f - 1e-4f);
      EXPECT_LE(horizontal_distance(c, levels.look_target), 18.f + 1e-4f);
      EXPECT_LT(c.forward().z, -0.1) << "looking down at the façade";
      // The same azimuth as the street view this slot would have had.
      const glm::dvec3 se = street[size_t(i)].center();
      EXPECT_NEAR(azimuth, std::atan2(se.x, -se.y) * 180.0 / M_PI, 1e-6);
      // The façade centre near the middle of the frame and the whole façade inside it, filling
      // most of its width.
      glm::dvec2 px;
      ASSERT_TRUE(c.project(glm::dvec3(levels.look_target), &px));
      EXPECT_NEAR(px.x, 512.0, 0.15 * 1024);
      EXPECT_NEAR(px.y, 384.0, 0.15 * 768);
      double left = 1e9, right = -1e9;
      for (glm::dvec3 corner : {glm::dvec3(-6, 0, 0), glm::dvec3(6, 0, 0), glm::dvec3(-6, 0, 8), glm::dvec3(6, 0, 8)}) {
        ASSERT_TRUE(c.project(corner, &px));
        EXPECT_GE(px.x, 0.0);
        EXPECT_LE(px.x, 1024.0);
        EXPECT_GE(px.y, 0.0);
        EXPECT_LE(px.y, 768.0);
        left = std::min(left, px.x);
        right = std::max(right, px.x);
      }
      EXPECT_GT(right - left, 0.5 * 1024);
    }
    // Two clearly different heights, and consecutive views alternate between them: no arc (a
    // planar curve swept in azimuth order) rises and falls at every step.
    EXPECT_GT(upper_bottom - street_top, 4.0);
    for (int i = 1; i < count; ++i) {
      const double dz = cams[size_t(i)].center().z - cams[size_t(i - 1)].center().z;
      EXPECT_GT(i % 2 == 1 ? dz : -dz, 4.0) << i;
    }
  }
}

TEST(Render, CentrePixelHitsTheWall) {
  const ProceduralScene& s = facade();
  for (const Camera& c : capture_photo_cameras(s, 8, 1024, 768)) {
    const glm::dvec3 dir = c.pixel_ray({512.0, 384.0});
    const RayHit h = facade_rays().intersect(glm::vec3(c.center()), glm::vec3(dir));
    ASSERT_TRUE(h.hit) << c.name;
    const glm::vec3 p = glm::vec3(c.center()) + h.t * glm::vec3(dir);
    EXPECT_GT(p.x, -6.f);
    EXPECT_LT(p.x, 6.f);
    EXPECT_GT(p.z, 0.5f);
    EXPECT_LT(p.z, 7.5f);
    EXPECT_GE(p.y, -s.dimensions.balcony_depth - 1e-3f) << c.name << ": hits the façade, not the lamp post";
    EXPECT_LE(p.y, s.dimensions.recess_depth + 1e-3f);
  }
}

// A camera looking straight at the wall from the street.
Camera frontal(int w, int h, const glm::dvec3& eye, const glm::dvec3& target, double hfov) {
  return look_at_camera("test", w, h, hfov, eye, target, {0, 0, 1});
}

TEST(Render, LinearImageOfTheCameraSizeWithinRange) {
  const Camera c = capture_photo_cameras(facade(), 8, 96, 72)[3];
  RenderStats stats;
  const Image img = trace_view(facade(), facade_rays(), c, 4, &stats);
  ASSERT_EQ(img.width, 96);
  ASSERT_EQ(img.height, 72);
  ASSERT_EQ(img.channels, 3);
  for (float v : img.pixels) {
    ASSERT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.f);
    EXPECT_LT(v, 0.95f) << "nothing clips";
  }
  EXPECT_EQ(stats.primary_rays, uint64_t(96 * 72 * 4));
  EXPECT_GT(stats.shadow_rays, stats.primary_rays / 4);
  EXPECT_LE(stats.shadow_rays, stats.primary_rays);
}

TEST(Render, ShadowsDarkenLitSurfaces) {
  const ProceduralScene& s = facade();
  // Look down at the pavement behind the lamp post (along the sun direction) and at a lit patch.
  const glm::vec3 foot = s.dimensions.lamp_post;
  const glm::vec3 in_shadow = foot - s.to_sun * (1.0f / s.to_sun.z);  // its sun ray meets the post at 1 m
  const glm::vec3 lit(foot.x - 1.5f, foot.y - 0.5f, 0.f);
  auto radiance_at = [&](const glm::vec3& target) {
    const glm::dvec3 t(target.x, target.y, 0.0);
    const Camera c = frontal(8, 8, t + glm::dvec3(0.3, -3.0, 3.0), t, 2.0);
    const Image img = trace_view(s, facade_rays(), c, 4);
    return img.rgb(4, 4);
  };
  const glm::vec3 dark = radiance_at({in_shadow.x, in_shadow.y, 0.f});
  const glm::vec3 bright = radiance_at(lit);
  const glm::vec3 albedo = scene_albedo(s, kMaterialGround, lit);
  EXPECT_NEAR(dark.g, albedo.g * s.ambient.g, 0.02f) << "ambient only";
  EXPECT_GT(bright.g, 2.f * dark.g);
  // The wall just under the cornice is in its shadow; the middle of a bay is lit.
  const Camera under = frontal(8, 8, {-3.875, -10.0, 6.93}, {-3.875, 0.0, 6.93}, 0.5);
  const Camera bay = frontal(8, 8, {-3.875, -10.0, 3.9}, {-3.875, 0.0, 3.9}, 0.5);
  EXPECT_LT(trace_view(s, facade_rays(), under, 4).rgb(4, 4).g,
            0.5f * trace_view(s, facade_rays(), bay, 4).rgb(4, 4).g);
}

TEST(Render, MissesShowTheSky) {
  // Nearly straight up from the street (look_at needs the view off the up axis).
  const Camera sky = frontal(4, 4, {0, -30, 2}, {0, -29, 50}, 10.0);
  const Image img = trace_view(facade(), facade_rays(), sky, 1);
  const glm::vec3 expected = scene_sky(facade(), glm::vec3(glm::normalize(glm::dvec3(0, 1, 48))));
  EXPECT_NEAR(img.rgb(2, 2).b, expected.b, 0.02f);
}

TEST(Render, EdgePixelsAreAntialiased) {
  // The flat scene's band of vertical stripes (z 0.6..1.6) has a light-to-dark edge at x = -3.5.
  // Look at it square-on at 5 cm per pixel with that edge 3/8 of the way into pixel 32: with 4
  // multi-jittered samples (one per quarter of the pixel's width) every row's edge pixel takes a
  // value strictly between the two sides', never all-light or all-dark.
  const ProceduralScene s = build_scene(SceneKind::flat);
  auto rays = RayScene::build(s.geometry);
  ASSERT_TRUE(rays.is_ok());
  const int w = 64, h = 16, edge_px = 32;
  const double pixel = 0.05, distance = 5.0;
  const double x_centre = -3.5 - 0.375 * pixel;  // pixel 32 starts at the image centre
  const double hfov = 2.0 * std::atan(0.5 * w * pixel / distance) * 180.0 / M_PI;
  const Camera c = frontal(w, h, {x_centre, -distance, 1.1}, {x_centre, 0.0, 1.1}, hfov);
  const Image img = trace_view(s, *rays, c, 4);
  for (int y = 0; y < h; ++y) {
    const float left = img.rgb(edge_px - 1, y).g, right = img.rgb(edge_px + 1, y).g, mid = img.rgb(edge_px, y).g;
    const float contrast = left - right;
    ASSERT_GT(contrast, 0.2f) << "light stripe left, dark right, row " << y;
    EXPECT_GT(mid, right + 0.15f * contrast) << "row " << y;
    EXPECT_LT(mid, left - 0.15f * contrast) << "row " << y;
  }
}

TEST(Render, DeterministicAndIndependentOfThreadCount) {
  const Camera c = capture_photo_cameras(facade(), 8, 80, 56)[2];
  const Image a = trace_view(facade(), facade_rays(), c, 4);
  Image b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = trace_view(facade(), facade_rays(), c, 4);
  }
  const Image again = trace_view(facade(), facade_rays(), c, 4);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(a.pixels, again.pixels);
  // A different sample count changes the noise, i.e. the samples really are jittered.
  const Image other = trace_view(facade(), facade_rays(), c, 9);
  EXPECT_NE(a.pixels, other.pixels);
}

TEST(Render, SpecularWallChangesWithTheViewpointLambertianDoesNot) {
  // A lit point of open wall (between a pilaster and a first-floor window), seen square-ish from
  // the right, near the sun's mirror direction, and obliquely from the left.
  const ProceduralScene shiny = build_scene(SceneKind::facade_specular);
  const glm::dvec3 p(-2.6, 0.0, 5.5);
  const glm::dvec3 eyes[2] = {{4.0, -8.0, 1.7}, {-10.0, -8.0, 1.7}};
  glm::vec3 lambertian[2], specular[2];
  for (int e = 0; e < 2; ++e) {
    const Camera c = frontal(8, 8, eyes[e], p, 0.3);
    lambertian[e] = trace_view(facade(), facade_rays(), c, 4).rgb(4, 4);
    specular[e] = trace_view(shiny, facade_rays(), c, 4).rgb(4, 4);
    // The lobe is what the shading function says it is, on top of the same diffuse light.
    const float lobe = scene_specular(shiny, kMaterialWall, {0, -1, 0}, glm::vec3(glm::normalize(eyes[e] - p)));
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(specular[e][ch] - lambertian[e][ch], shiny.sun_radiance[ch] * lobe, 3e-3f) << e << " " << ch;
  }
  EXPECT_GT(lambertian[0].g, 0.5f) << "lit";
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(lambertian[0][ch], lambertian[1][ch], 3e-3f) << "Lambertian: one value";
  EXPECT_GT(specular[0].g - specular[1].g, 0.05f) << "specular: brighter towards the mirror direction";
}

// A small capture of `kind`.
Capture small_capture(SceneKind kind, int photos = 8) {
  CaptureOptions o;
  o.scene = kind;
  o.photo_count = photos;
  o.photo_width = 48;
  o.photo_height = 36;
  o.frame_count = 3;
  o.frame_width = 48;
  o.frame_height = 27;
  o.samples_per_pixel = 2;
  auto cap = capture_scene(o);
  EXPECT_TRUE(cap.is_ok()) << cap.message();
  return std::move(cap.value());
}

TEST(Capture, VariantsKeepTheFacadesPathAndDifferWhereTheySay) {
  const Capture plain = small_capture(SceneKind::facade);
  for (SceneKind k : {SceneKind::facade_levels, SceneKind::facade_specular, SceneKind::facade_light}) {
    const Capture v = small_capture(k);
    SCOPED_TRACE(v.scene.name);
    ASSERT_EQ(v.path_cameras.size(), plain.path_cameras.size());
    for (size_t i = 0; i < v.path_cameras.size(); ++i) {
      EXPECT_EQ(v.path_cameras[i].R, plain.path_cameras[i].R);
      EXPECT_EQ(v.path_cameras[i].t, plain.path_cameras[i].t);
      // Ground truth under the nominal light: only the specular scene's truth differs (it is
      // view-dependent too).
      EXPECT_EQ(v.path_frames[i].pixels == plain.path_frames[i].pixels, k != SceneKind::facade_specular) << i;
    }
    ASSERT_EQ(v.photos.size(), 8u);
    ASSERT_EQ(v.photo_sun_scales.size(), 8u);
    for (size_t i = 0; i < v.photos.size(); ++i) {
      EXPECT_EQ(v.photo_sun_scales[i], photo_sun_scale(v.scene, int(i)));
      // facade-levels: the street photos (even) are the façade's own, the upper-floor ones new.
      const bool same = k == SceneKind::facade_levels && i % 2 == 0;
      EXPECT_EQ(v.photos[i].pixels == plain.photos[i].pixels, same) << i;
    }
  }
  for (float f : plain.photo_sun_scales) EXPECT_EQ(f, 1.f);
}

TEST(Capture, SpecularAddsAViewDependentSheenAndNothingClips) {
  const Capture plain = small_capture(SceneKind::facade);
  const Capture shiny = small_capture(SceneKind::facade_specular);
  std::vector<double> mean_sheen;
  auto check = [&](const Image& a, const Image& b) {
    double sum = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
      EXPECT_GE(b.pixels[i], a.pixels[i] - 1e-6f) << "the lobe only adds light";
      EXPECT_LT(b.pixels[i], 0.95f) << "nothing clips";
      sum += b.pixels[i] - a.pixels[i];
    }
    return sum / double(a.pixels.size());
  };
  for (size_t i = 0; i < plain.photos.size(); ++i) mean_sheen.push_back(check(plain.photos[i], shiny.photos[i]));
  for (size_t i = 0; i < plain.path_frames.size(); ++i) check(plain.path_frames[i], shiny.path_frames[i]);
  // Visible but not dominant, and larger in the photos on the right (nearer the sun's mirror
  // direction) than on the left.
  const double most = *std::max_element(mean_sheen.begin(), mean_sheen.end());
  EXPECT_GT(most, 0.01);
  EXPECT_LT(most, 0.1);
  EXPECT_GT(mean_sheen.back(), 2.0 * mean_sheen.front());
}

TEST(Capture, LightScalesEachPhotosSunAndTheTruthIsNominal) {
  const Capture cap = small_capture(SceneKind::facade_light);
  const std::vector<float>& cycle = cap.scene.photo_sun_scales;
  ASSERT_FALSE(cycle.empty());
  for (size_t i = 0; i < cap.photos.size(); ++i) {
    const Camera& c = cap.photo_cameras[i];
    SCOPED_TRACE(c.name);
    const float f = cap.photo_sun_scales[i];
    EXPECT_EQ(f, cycle[i % cycle.size()]);
    // The same view under the nominal sun and without it: over the lit pixels the photo's sunlit
    // part is f times the nominal one (the ambient light stays), and its mean intensity moves
    // from the nominal one in the direction of f, diluted by the ambient.
    const Image nominal = trace_view(cap.scene, facade_rays(), c, 2);
    const Image ambient = trace_view(cap.scene, facade_rays(), c, 2, nullptr, 0.f);
    double sun_photo = 0, sun_nominal = 0, photo = 0, nominal_sum = 0;
    size_t lit = 0;
    for (size_t k = 0; k < nominal.pixels.size(); ++k) {
      if (nominal.pixels[k] - ambient.pixels[k] < 0.1f) continue;
      ++lit;
      sun_photo += cap.photos[i].pixels[k] - ambient.pixels[k];
      sun_nominal += nominal.pixels[k] - ambient.pixels[k];
      photo += cap.photos[i].pixels[k];
      nominal_sum += nominal.pixels[k];
    }
    ASSERT_GT(lit, nominal.pixels.size() / 4) << "the lit façade fills a good part of the view";
    EXPECT_NEAR(sun_photo / sun_nominal, f, 1e-4);
    const double ratio = photo / nominal_sum;
    EXPECT_GT((ratio - 1.0) * (f - 1.0), 0.0);
    EXPECT_LT(std::abs(ratio - 1.0), std::abs(f - 1.0));
  }
  // The truth is rendered at factor 1: what trace_view gives with the nominal light.
  for (size_t i = 0; i < cap.path_cameras.size(); ++i)
    EXPECT_EQ(cap.path_frames[i].pixels, trace_view(cap.scene, facade_rays(), cap.path_cameras[i], 2).pixels);
}

TEST(Capture, InMemoryMatchesTheOptions) {
  CaptureOptions o;
  o.scene = SceneKind::flat;
  o.photo_count = 3;
  o.photo_width = 40;
  o.photo_height = 30;
  o.frame_count = 2;
  o.frame_width = 32;
  o.frame_height = 18;
  o.orbit_count = 2;
  int calls = 0;
  float last = -1;
  auto cap = capture_scene(o, [&](const char* stage, float f) {
    EXPECT_STREQ(stage, "capture");
    EXPECT_GE(f, last);
    last = f;
    ++calls;
    return true;
  });
  ASSERT_TRUE(cap.is_ok()) << cap.message();
  EXPECT_EQ(cap->scene.name, "flat");
  ASSERT_EQ(cap->photos.size(), 3u);
  ASSERT_EQ(cap->path_frames.size(), 2u);
  ASSERT_EQ(cap->orbit_frames.size(), 2u);
  EXPECT_EQ(cap->orbit_cameras[1].name, "orbit_001");
  EXPECT_EQ(cap->photos[0].width, 40);
  EXPECT_EQ(cap->path_frames[1].height, 18);
  EXPECT_EQ(cap->orbit_frames[1].height, 18);
  EXPECT_EQ(calls, 8);
  EXPECT_FLOAT_EQ(last, 1.f);
  EXPECT_EQ(cap->stats.primary_rays, uint64_t(4 * (3 * 40 * 30 + 4 * 32 * 18)));
  // Cancelling stops with an error.
  auto cancelled = capture_scene(o, [](const char*, float f) { return f < 0.3f; });
  ASSERT_FALSE(cancelled.is_ok());
  EXPECT_NE(cancelled.message().find("cancel"), std::string::npos);
  o.samples_per_pixel = 0;
  EXPECT_FALSE(capture_scene(o).is_ok());
}

TEST(Capture, ParseImageSize) {
  int w = 0, h = 0;
  ASSERT_TRUE(parse_image_size("1024x768", &w, &h).is_ok());
  EXPECT_EQ(w, 1024);
  EXPECT_EQ(h, 768);
  for (const char* bad : {"", "x", "1024", "1024x", "x768", "0x10", "10x0", "-5x10", "10x10x10", "abcxdef",
                          "99999x10", "1e3x10", " 10x10"}) {
    Status s = parse_image_size(bad, &w, &h);
    EXPECT_FALSE(s.is_ok()) << bad;
    EXPECT_NE(s.message().find(std::string("'") + bad + "'"), std::string::npos) << s.message();
  }
}

TEST(CaptureWrite, FailureRemovesWhatItWrote) {
  const std::string base = test::scratch_dir();
  CaptureOptions o;
  o.scene = SceneKind::flat;
  o.photo_count = 2;
  o.photo_width = o.photo_height = 8;
  o.frame_count = 1;
  o.frame_width = o.frame_height = 8;
  auto cap = capture_scene(o);
  ASSERT_TRUE(cap.is_ok());
  // A folder where the proxy file should go makes the write fail after the images.
  const std::string dir = base + "/out";
  ASSERT_TRUE(make_directories(dir + "/proxy.obj/blocker").is_ok());
  Status s = write_capture(*cap, dir);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("proxy.obj"), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(dir + "/photos/photo_00.png"));
  EXPECT_FALSE(fs::exists(dir + "/cameras.json"));
  EXPECT_FALSE(fs::exists(dir + "/photos"));
  EXPECT_TRUE(fs::exists(dir + "/proxy.obj/blocker")) << "what was there before stays";
}

}  // namespace
}  // namespace machtex
