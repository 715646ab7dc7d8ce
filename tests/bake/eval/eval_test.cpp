// Leave-one-out evaluation (bake/eval/eval.h): the undistorting resampler against analytic
// photographs through barrel and pincushion lenses, and the identity without distortion.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bake/bake_fixture.h"
#include "bake/eval/eval.h"
#include "bake/silhouette.h"
#include "common/test_util.h"
#include "bake/eval/lens_test_util.h"
#include "geometry/obj_io.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
namespace fs = std::filesystem;

// A smooth pattern over normalised image coordinates; its period is ~25 px at fx = 150, so a
// half-pixel shift changes it by up to ~0.04 while bilinear interpolation errs by < 0.003.
glm::vec3 lens_pattern(glm::dvec2 n) {
  const float a = float(0.5 + 0.3 * std::sin(38.0 * n.x + 0.4) * std::cos(31.0 * n.y - 0.2));
  return glm::vec3(a, 0.8f * a, 0.3f + 0.4f * float(n.y));
}

Camera lens_camera(const Distortion& d) {
  Camera c;
  c.name = "lens";
  c.width = 160;
  c.height = 120;
  c.fx = 150;
  c.fy = 148;
  c.cx = 81.3;
  c.cy = 58.6;
  c.skew = 0.7;
  c.distortion = d;
  return c;
}

// The pattern photographed through the camera's lens (pixel centres, no supersampling), and
// through the distortion-free camera.
Image photograph_through_lens(const Camera& cam) {
  Image img(cam.width, cam.height, 3);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) img.set_rgb(x, y, lens_pattern(test::undistort_normalised(cam, {x + 0.5, y + 0.5})));
  return img;
}
Image photograph_pinhole(const Camera& cam, double shift_x = 0) {
  Image img(cam.width, cam.height, 3);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const double ny = (y + 0.5 - cam.cy) / cam.fy, nx = (x + 0.5 + shift_x - cam.cx - cam.skew * ny) / cam.fx;
      img.set_rgb(x, y, lens_pattern({nx, ny}));
    }
  return img;
}

// Where pinhole pixel (x, y)'s centre was recorded in the real photo (the forward model).
glm::dvec2 source_of(const Camera& cam, int x, int y) {
  const double ny = (y + 0.5 - cam.cy) / cam.fy, nx = (x + 0.5 - cam.cx - cam.skew * ny) / cam.fx;
  const glm::dvec2 s = cam.distortion.apply({nx, ny});
  return {cam.fx * s.x + cam.skew * s.y + cam.cx, cam.fy * s.y + cam.cy};
}

// Max |a - b| over the valid pixels.
float max_error(const Image& a, const Image& b, const std::vector<uint8_t>& valid) {
  float worst = 0;
  for (size_t i = 0; i < a.pixel_count(); ++i)
    if (valid[i])
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a.pixels[i * 3 + c] - b.pixels[i * 3 + c]));
  return worst;
}

TEST(EvalResampler, UndistortsToThePinholeRendering) {
  Distortion barrel;
  barrel.k1 = -0.18, barrel.k2 = 0.04, barrel.p1 = 0.002, barrel.p2 = -0.0015, barrel.k3 = 0.01;
  Distortion pincushion;
  pincushion.k1 = 0.25, pincushion.k2 = 0.05, pincushion.p1 = -0.001;
  for (const Distortion& d : {barrel, pincushion}) {
    const Camera cam = lens_camera(d);
    const Image distorted = photograph_through_lens(cam);
    const Image pinhole = photograph_pinhole(cam);
    const PinholePhoto r = undistort_to_pinhole(distorted, cam);
    ASSERT_EQ(r.image.width, cam.width);
    ASSERT_EQ(r.image.channels, 3);
    // The distortion moves pixels by several pixels near the corners: without the resampling the
    // photo would not match the pinhole rendering at all.
    EXPECT_GT(max_error(distorted, pinhole, std::vector<uint8_t>(distorted.pixel_count(), 1)), 0.2f);
    // Valid exactly where the source point lies inside the photo. Within the photo's outer half
    // pixel the edge pixel is repeated (no neighbour to interpolate with): checked separately.
    size_t valid = 0;
    std::vector<uint8_t> interior(r.valid.size(), 0), rim(r.valid.size(), 0);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const glm::dvec2 s = source_of(cam, x, y);
        const bool inside = s.x >= 0 && s.x <= cam.width && s.y >= 0 && s.y <= cam.height;
        const bool away = s.x >= 0.5 && s.x <= cam.width - 0.5 && s.y >= 0.5 && s.y <= cam.height - 0.5;
        EXPECT_EQ(r.valid[size_t(y) * cam.width + x] != 0, inside) << x << "," << y;
        valid += inside;
        interior[size_t(y) * cam.width + x] = away;
        rim[size_t(y) * cam.width + x] = inside && !away;
      }
    const float error = max_error(r.image, pinhole, interior), rim_error = max_error(r.image, pinhole, rim);
    std::cout << "k1 " << d.k1 << ": max error " << error << ", in the outer half pixel " << rim_error
              << ", against a frame shifted by half a pixel "
              << max_error(r.image, photograph_pinhole(cam, 0.5), interior) << "\n";
    EXPECT_LT(error, 0.006f) << "k1 " << d.k1;
    EXPECT_LT(rim_error, 0.05f) << "k1 " << d.k1;
    // ... and a comparison frame half a pixel off would be caught at that tolerance.
    EXPECT_GT(max_error(r.image, photograph_pinhole(cam, 0.5), interior), 0.02f);
    EXPECT_EQ(r.valid_count, valid);
    if (d.k1 > 0) {  // pincushion: the pinhole frame's corners lie outside the photo
      EXPECT_EQ(r.valid[0], 0);
      EXPECT_LT(valid, cam.width * size_t(cam.height) * 95 / 100);
    } else {
      EXPECT_GT(valid, cam.width * size_t(cam.height) * 99 / 100);
    }
    EXPECT_EQ(r.valid[size_t(cam.height / 2) * cam.width + cam.width / 2], 1);
  }
}

TEST(EvalResampler, ZeroDistortionIsTheIdentityAndMasksExclude) {
  const Camera cam = lens_camera(Distortion{});
  Image noise(cam.width, cam.height, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (float& v : noise.pixels) v = u(rng);
  std::vector<uint8_t> mask(noise.pixel_count(), 1);
  for (size_t i = 0; i < mask.size(); ++i) mask[i] = u(rng) > 0.1f;

  const PinholePhoto r = undistort_to_pinhole(noise, cam);
  EXPECT_EQ(r.valid_count, noise.pixel_count());
  EXPECT_LT(max_error(r.image, noise, r.valid), 1e-5f);

  const PinholePhoto m = undistort_to_pinhole(noise, cam, &mask);
  EXPECT_EQ(m.valid, mask);  // the identity reads each pixel alone: exactly the mask
  EXPECT_LT(max_error(m.image, noise, m.valid), 1e-5f);

  // With distortion, a masked source pixel excludes every pinhole pixel that reads it.
  Distortion d;
  d.k1 = -0.1;
  const Camera lens = lens_camera(d);
  std::vector<uint8_t> hole(noise.pixel_count(), 1);
  hole[size_t(20) * cam.width + 30] = 0;
  const PinholePhoto h = undistort_to_pinhole(noise, lens, &hole);
  const PinholePhoto all = undistort_to_pinhole(noise, lens);
  size_t lost = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = size_t(y) * cam.width + x;
      EXPECT_LE(h.valid[i], all.valid[i]);
      if (h.valid[i] == all.valid[i]) continue;
      ++lost;
      // Only pixels that interpolate from source pixel (30, 20), centre (30.5, 20.5), are lost.
      const glm::dvec2 s = source_of(lens, x, y);
      EXPECT_LT(std::max(std::abs(s.x - 30.5), std::abs(s.y - 20.5)), 1.0) << x << "," << y;
    }
  EXPECT_GE(lost, 1u);
  EXPECT_EQ(all.valid_count - h.valid_count, lost);
}

// A painted plane (tests/bake/bake_fixture.h) photographed through a distorting lens by five
// cameras, with the plane as the (exact) proxy.
}  // namespace
}  // namespace machtex
