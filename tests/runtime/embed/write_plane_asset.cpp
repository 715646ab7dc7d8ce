// Writes the tiny asset that the embedding example's tests read (check_embed_example.cmake): the
// plane fixture of runtime_fixtures.h with four capture cameras, every texel seen by every camera,
// each camera's photo one flat colour. Seen from camera 0's centre, ULR weights are
// epipole-consistent (DESIGN.md "Blending"), so the frame shows camera 0's colour wherever the
// plane is drawn. Prints the first camera's name, its size and that colour for the test to check.
#include <cstdio>

#include "runtime/asset.h"
#include "runtime/image.h"
#include "runtime/runtime_fixtures.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.mtex\n", argv[0]);
    return 2;
  }
  // sRGB code values per camera, far apart so that a blend of the wrong cameras shows.
  const int kCameraCodes[4][3] = {{200, 120, 60}, {40, 180, 90}, {90, 60, 210}, {150, 150, 150}};
  machtex::test::PlaneAssetSpec spec;
  spec.width = 16;
  spec.height = 16;
  spec.cameras = machtex::test::arc_cameras(4);
  const auto colour = [&](int camera) {
    const int* c = kCameraCodes[camera];
    return glm::vec3(machtex::srgb_to_linear(c[0] / 255.f), machtex::srgb_to_linear(c[1] / 255.f),
                     machtex::srgb_to_linear(c[2] / 255.f));
  };
  spec.sample = [&](int, int, int camera) {
    machtex::test::SampleValue v;
    v.t_n = colour(camera);
    return v;
  };
  const machtex::Status written = machtex::write_asset(argv[1], machtex::test::make_plane_asset(spec));
  if (!written) {
    std::fprintf(stderr, "%s\n", written.message().c_str());
    return 1;
  }
  const machtex::Camera& first = spec.cameras.front();
  const glm::vec3 c = colour(0);
  std::printf("%s: first camera %s %dx%d, colour (linear RGB) %.4f %.4f %.4f\n", argv[1],
              first.name.c_str(), first.width, first.height, c.r, c.g, c.b);
  return 0;
}
