// Writes the small synthetic asset the browser tests blend besides the demo's façade
// (tests/CMakeLists.txt, web_synthetic): the plane fixture of runtime_fixtures.h with what the
// façade lacks, so that every rule of the player is compared with the C++ runtime:
// - texels off the proxy around the chart and a 2-texel gutter repeating its border (the gutter pass);
// - a disc of holes no camera sees (the fallback texture's colour, hole fill in the export);
// - 12 cameras, so k up to 8 ranks more cameras than it keeps; strips seen by one or two cameras
//   only (no p_t, no second camera); a block where every camera's border weight is zero (the
//   all-zero fallback) and another where two cameras tie exactly;
// - signed t_m with steps (fdi's cross-fade), in srgb8 or, with --half, the half encoding.
// Also writes DIR/cameras.json with the novel view `view` the tests render.
// With --relief the plane carries heights (HGHT, HPAG) for the relief case: a raised block that
// overlaps the hole disc (crossings on texels no camera sees), a round recess, a ramp and a
// raised strip along the chart's border (marches that leave the proxy), and `view` looks more
// obliquely, so that the march moves texels by several texels.
// With --volume the plane is square (128 x 128 texels, no gutter) and written as a volume asset
// (runtime_fixtures.h volume_of_plane: texel (i, j) becomes the voxel holding its point), drawn on
// the same plane cut into 16 x 16 quads (its vertices inside the band of voxels get the export's
// vertex colours; its margin of 4 texels lies off the band: the volume lookup's reach, then holes).
// With --relief-seams the same relief plane is split into two charts at column 96 with a seam map
// that continues each across the split (the march crosses it, in the C++ runtime and in the
// browser player), and DIR/plane-stop.mtex is the same asset without seam crossings (where the
// march stops at the split).
//
//   write_web_asset DIR [--half | --relief | --relief-seams | --volume]
//       -> DIR/plane.mtex (and DIR/plane-stop.mtex), DIR/cameras.json

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/runtime_fixtures.h"

namespace {

constexpr int kWidth = 192, kHeight = 128, kMargin = 4, kGutter = 2;

bool on_proxy(int i, int j, int width = kWidth) {
  return i >= kMargin && i < width - kMargin && j >= kMargin && j < kHeight - kMargin;
}
bool in_hole(int i, int j) { return (i - 70) * (i - 70) + (j - 60) * (j - 60) < 12 * 12; }

}  // namespace

int main(int argc, char** argv) {
  using namespace machtex;
  const std::string flag = argc == 3 ? argv[2] : "";
  if (argc < 2 || argc > 3 ||
      (argc == 3 && flag != "--half" && flag != "--relief" && flag != "--relief-seams" && flag != "--volume")) {
    std::fprintf(stderr, "usage: %s DIR [--half | --relief | --relief-seams | --volume]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const bool seams = flag == "--relief-seams";
  const bool relief = flag == "--relief" || seams;
  const bool volume = flag == "--volume";
  test::PlaneAssetSpec spec;
  spec.width = volume ? kHeight : kWidth;
  spec.height = kHeight;
  spec.encoding = flag == "--half" ? SampleEncoding::half : SampleEncoding::srgb8;
  spec.cameras = test::arc_cameras(12, 4.0, 50.0, 320, 240);
  const int width = spec.width;
  spec.on_proxy = [width](int i, int j) { return on_proxy(i, j, width); };
  spec.sees = [](int i, int j, int c) {
    if (in_hole(i, j)) return false;
    if (i < 20) return c == 3;                 // one camera
    if (i < 30) return c == 2 || c == 9;       // two
    if (i >= 40 && i < 48 && j >= 20 && j < 28) return c == 4 || c == 7;  // two cameras, tied below
    const unsigned h = unsigned(i / 8) * 73856093u ^ unsigned(j / 8) * 19349663u ^ unsigned(c) * 83492791u;
    return (h >> 7) % 5 != 0;                  // blocks of texels share a camera subset
  };
  spec.sample = [](int i, int j, int c) {
    test::SampleValue v;
    const float x = float(i), y = float(j);
    v.t_n = {0.25f + 0.15f * std::sin(0.07f * x + 0.9f * float(c)), 0.3f + 0.12f * std::cos(0.05f * y + 0.5f * float(c)),
             0.2f + 0.002f * x};
    const bool edge = ((i + 3 * c) / 12) % 2 == 0;  // steps whose position differs per camera
    v.t_m = edge ? glm::vec3(0.2f, 0.15f, 0.1f) : glm::vec3(-0.04f, -0.02f, -0.03f);
    v.border = 0.2f + 0.8f * (0.5f + 0.5f * std::sin(0.03f * x * float(c + 1) + 0.04f * y));
    if (i >= 100 && i < 110 && j >= 80 && j < 90) v.border = 0.f;  // every camera: the fallback
    if (i >= 40 && i < 48 && j >= 20 && j < 28) v.border = 1.f;
    return v;
  };
  AssetData data = test::make_plane_asset(spec);
  // The tie: camera 7 moved to camera 4's mirror image about the plane x = x(column 44), so on
  // that column of the block seen by those two alone both have the same penalty.
  {
    const glm::vec3 p = test::plane_point(44, 24, spec.width, kHeight);
    glm::dvec3 centre = data.cameras[4].center();
    centre.x = 2.0 * p.x - centre.x;
    data.cameras[7] = look_at_camera("cam_7", 320, 240, 60.0, centre, glm::dvec3(p.x, 0.0, p.z), glm::dvec3(0, 0, 1));
  }
  if (volume) {
    data = test::volume_of_plane(data);
    data.bake_options = {{"fixture", "plane"}, {"texture_space", "volume"}};
    test::cut_plane_mesh(16, 0.f, &data.positions, &data.indices);
    data.uvs.assign(data.positions.size(), glm::vec2(0.f));
  }
  // The gutter: off-proxy texels within kGutter of the chart repeat the nearest chart texel.
  std::vector<int> record_of(size_t(kWidth) * kHeight, -1);
  for (size_t r = 0; r < data.texels.size(); ++r) record_of[data.texels[r].texel] = int(r);
  for (int j = 0; j < kHeight && !volume; ++j)
    for (int i = 0; i < kWidth; ++i) {
      if (on_proxy(i, j)) continue;
      const int si = std::min(std::max(i, kMargin), kWidth - kMargin - 1), sj = std::min(std::max(j, kMargin), kHeight - kMargin - 1);
      if (std::abs(si - i) > kGutter || std::abs(sj - j) > kGutter) continue;
      data.gutter.push_back({uint32_t(j * kWidth + i), uint32_t(record_of[size_t(sj) * kWidth + si])});
    }
  if (relief) {
    for (const TexelRecord& t : data.texels) {
      const int i = int(t.texel % uint32_t(kWidth)), j = int(t.texel / uint32_t(kWidth));
      float h = 0.f;
      if (i >= 76 && i < 110 && j >= 50 && j < 75) h = 0.1f;                                   // block over the hole's edge
      else if ((i - 150) * (i - 150) + (j - 95) * (j - 95) < 15 * 15) h = -0.08f;                // recess
      else if (i >= 30 && i < 70 && j >= 14 && j < 40) h = 0.0025f * float(i - 30);              // ramp
      else if (i >= kWidth - kMargin - 6 && j >= 20 && j < 110) h = 0.06f;                       // at the border
      data.heights.push_back(h);
    }
    data.relief_range = 0.2f;
  }
  Status s = make_directories(dir);
  if (seams) {
    // Two charts, split at column kSplit; the crossings continue each one into the other for
    // kRadius texels (an identity map: the plane is continuous across the split).
    constexpr int kSplit = 96, kRadius = 6;
    const float no_seams_radius = data.seam_radius;
    test::split_into_two_charts(&data, kWidth, kSplit, kRadius, kMargin, kHeight - kMargin);
    AssetData stop = data;  // the same charts without a seam map: the march stops at the split
    stop.seam_crossings.clear();
    stop.seam_radius = no_seams_radius;
    if (s) s = write_asset(dir + "/plane-stop.mtex", stop);
  }
  if (s) s = write_asset(dir + "/plane.mtex", data);
  if (s) {
    const Camera view = relief ? look_at_camera("view", 320, 240, 55.0, glm::dvec3(1.7, -2.9, 1.0), glm::dvec3(0.1, 0.0, 0.05),
                                                glm::dvec3(0, 0, 1))
                               : look_at_camera("view", 320, 240, 55.0, glm::dvec3(0.9, -3.3, 0.7), glm::dvec3(0.1, 0.0, 0.05),
                                                glm::dvec3(0, 0, 1));
    s = write_camera_json(dir + "/cameras.json", {view});
  }
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  std::printf("%s/plane.mtex: %ux%u %s, %zu texels, %zu gutter texels, %s%s; %s/cameras.json: camera 'view'\n",
              dir.c_str(), data.atlas_width, data.atlas_height, volume ? "record layout (a volume asset)" : "atlas",
              data.texels.size(), data.gutter.size(), to_string(spec.encoding), relief ? ", heights" : "", dir.c_str());
  return 0;
}
