// Embedding the machtex runtime: read an asset, play its first capture camera through a Playback
// (fdi blend, holes filled: the default options), print what was rendered and write the frame as
// a binary PPM. Links machtex::runtime alone. Usage: machtex-embed ASSET.mtex OUT.ppm
#include <cstdio>
#include <string>

#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/playback.h"

int main(int argc, char** argv) {
  if (argc != 3) return std::fprintf(stderr, "usage: %s ASSET.mtex OUT.ppm\n", argv[0]), 2;
  machtex::Result<machtex::Asset> asset = machtex::Asset::read(argv[1]);
  if (!asset) return std::fprintf(stderr, "%s\n", asset.message().c_str()), 1;
  const machtex::AssetView& view = asset->view();
  if (view.cameras.empty()) return std::fprintf(stderr, "%s: no cameras\n", argv[1]), 1;

  machtex::Playback playback(view, machtex::PlaybackOptions{});
  const machtex::Frame& frame = playback.render(view.cameras.front());

  // The frame is linear light: the PPM gets sRGB codes, the mean over covered pixels stays linear.
  std::string ppm = "P6\n" + std::to_string(frame.width) + " " + std::to_string(frame.height);
  ppm += "\n255\n";
  size_t covered = 0;
  glm::dvec3 sum(0.0);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const glm::vec3 c = frame.color.rgb(x, y);
      for (int k = 0; k < 3; ++k) ppm += char(machtex::linear_to_srgb8(c[k]));
      if (frame.coverage[size_t(y) * frame.width + x]) covered++, sum += glm::dvec3(c);
    }
  const glm::dvec3 mean = covered ? sum / double(covered) : glm::dvec3(0.0);
  std::printf("%s: %dx%d, %zu covered pixels, mean colour (linear RGB) %.4f %.4f %.4f\n",
              view.cameras.front().name.c_str(), frame.width, frame.height, covered, mean.r,
              mean.g, mean.b);
  const machtex::Status written = machtex::write_file_atomically(argv[2], ppm);
  if (!written) return std::fprintf(stderr, "%s\n", written.message().c_str()), 1;
  return 0;
}
