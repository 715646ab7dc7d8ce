// Silhouettes (bake/silhouette.h): disc morphology and thresholding.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bake/silhouette.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

TEST(Silhouette, DiscMorphologyAndThreshold) {
  const int w = 41, h = 31;
  std::vector<uint8_t> dot(size_t(w) * h, 0);
  dot[15 * w + 20] = 1;
  const auto grown = dilate_disc(dot, w, h, 5);
  size_t n = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool in = (x - 20) * (x - 20) + (y - 15) * (y - 15) <= 25;
      EXPECT_EQ(grown[size_t(y) * w + x] != 0, in) << x << "," << y;
      n += grown[size_t(y) * w + x];
    }
  EXPECT_EQ(n, 81u);  // the lattice points of a radius-5 disc
  const auto back = erode_disc(grown, w, h, 5);
  EXPECT_EQ(std::count(back.begin(), back.end(), 1), 1);
  EXPECT_EQ(back[15 * w + 20], 1);
  // Erosion does not eat in from the frame: an all-object mask stays all object.
  const std::vector<uint8_t> full(size_t(w) * h, 1);
  EXPECT_EQ(erode_disc(full, w, h, 7), full);

  // Threshold on the sRGB-encoded max channel: a dark red pixel (encoded 0.25) is object, a
  // near-black one (0.15) is not; luma puts the red one below 0.19.
  Image photo(2, 1, 3, 0.f);
  photo.set_rgb(0, 0, glm::vec3(srgb_to_linear(0.25f), 0.f, 0.f));
  photo.set_rgb(1, 0, glm::vec3(srgb_to_linear(0.15f)));
  SilhouetteOptions o;
  auto m = threshold_silhouette(photo, o);
  EXPECT_EQ(m, (std::vector<uint8_t>{1, 0}));
  o.channel = SilhouetteChannel::luma;
  m = threshold_silhouette(photo, o);
  EXPECT_EQ(m, (std::vector<uint8_t>{0, 0}));
}

}  // namespace
}  // namespace machtex
