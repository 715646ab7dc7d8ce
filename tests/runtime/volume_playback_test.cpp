// Playing a volume asset. Drawing (runtime/rasterizer.h render_volume_view): any mesh of the
// surface reads the voxels around its points trilinearly; points off the band of voxels reach for
// the nearest seen voxel within RenderOptions::volume_reach, beyond which they are holes; Playback
// draws a mesh of one's own (PlaybackOptions::mesh) and check_playback refuses what cannot play.
// The hole fill and the seam strategies over the voxels' neighbours: on a plane, whose voxels
// are one layer, the strategies give what they give on the same plane's atlas.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "runtime/hole_fill.h"
#include "runtime/playback.h"
#include "runtime/sample_codec.h"
#include "runtime/tm_strategy.h"
#include "runtime/rasterizer.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

constexpr int kSide = 40;            // voxels along x and z
constexpr float kVoxel = 0.1f;       // metres
const VoxelGrid kGrid{{-2.f, -0.05f, -2.f}, kVoxel, {0, 0, 0, 0}};  // voxel (i, 0, k) centred on y = 0

// One layer of voxels (i, 0, k), 0 <= i, k < kSide: the band a bake of the plane y = 0 gives.
struct VoxelPlane {
  std::vector<glm::ivec3> order;  // record order
  std::vector<VoxelBrick> bricks;
  VoxelIndex index;
  ViewTexture texture;            // voxel (i, 0, k) shows (i, k, 0.5) / kSide, every one seen

  // `keep(i, k)`: whether the band holds voxel (i, 0, k) (default: all).
  explicit VoxelPlane(const std::function<bool(int, int)>& keep = nullptr) {
    std::vector<glm::ivec3> voxels;
    for (int k = 0; k < kSide; ++k)
      for (int i = 0; i < kSide; ++i)
        if (!keep || keep(i, k)) voxels.push_back({i, 0, k});
    bricks = test::bricks_of(voxels, &order);
    index = VoxelIndex({bricks.data(), bricks.size()});
    texture.width = int(kVolumeRowTexels);
    texture.height = int((order.size() + kVolumeRowTexels - 1) / kVolumeRowTexels);
    const size_t n = size_t(texture.width) * size_t(texture.height);
    texture.rgb.assign(3 * n, 0.f);
    texture.state.assign(n, ViewTexture::kEmpty);
    texture.t_m_camera.assign(n, kNoCamera);
    for (size_t r = 0; r < order.size(); ++r) {
      texture.rgb[3 * r] = float(order[r].x) / kSide;
      texture.rgb[3 * r + 1] = float(order[r].z) / kSide;
      texture.rgb[3 * r + 2] = 0.5f;
      texture.state[r] = ViewTexture::kSeen;
    }
  }
  // The trilinear colour at world x, z on the voxels' centre plane, inside the band.
  static glm::vec2 expected_rg(double x, double z) {
    return {float(((x - kGrid.origin[0]) / kVoxel - 0.5) / kSide), float(((z - kGrid.origin[2]) / kVoxel - 0.5) / kSide)};
  }
};

// The square [-1, 1]^2 at height y, each edge cut into `cuts` (2 cuts^2 triangles).
struct Square {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;
  Square(float y, int cuts) { test::cut_plane_mesh(cuts, y, &positions, &indices); }
  MeshView view() const { return {{positions.data(), positions.size()}, {}, {indices.data(), indices.size()}}; }
};

Camera front_camera() {
  return look_at_camera("front", 64, 64, 40.0, glm::dvec3(0.3, -3.0, 0.2), glm::dvec3(0), glm::dvec3(0, 0, 1));
}

Frame draw(const VoxelPlane& p, const Square& mesh, RenderOptions o = {}) {
  Frame f;
  render_volume_view(mesh.view(), p.texture, p.index, kGrid, front_camera(), o, &f);
  return f;
}

// The world point pixel (x, y) shows at depth z (render_volume_view's own rule).
glm::dvec3 pixel_point(const Camera& cam, int x, int y, double z) {
  const glm::dvec3 c(((x + 0.5 - cam.cx) - cam.skew * ((y + 0.5 - cam.cy) / cam.fy)) / cam.fx * z,
                     (y + 0.5 - cam.cy) / cam.fy * z, z);
  return glm::transpose(cam.R) * (c - cam.t);
}

TEST(VolumeRender, TheSurfacesPointsReadTheVoxelsTrilinearly) {
  const VoxelPlane p;
  const Frame f = draw(p, Square(0.f, 1));
  const Camera cam = front_camera();
  size_t covered = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const size_t i = size_t(y) * f.width + x;
      if (!f.proxy[i]) continue;
      ASSERT_TRUE(f.coverage[i]) << x << "," << y;
      ++covered;
      const glm::dvec3 w = pixel_point(cam, x, y, f.depth[i]);
      EXPECT_NEAR(w.y, 0.0, 1e-5);
      const glm::vec2 rg = VoxelPlane::expected_rg(w.x, w.z);
      EXPECT_NEAR(f.color.row(y)[3 * x], rg.x, 2e-5) << x << "," << y;
      EXPECT_NEAR(f.color.row(y)[3 * x + 1], rg.y, 2e-5) << x << "," << y;
      EXPECT_NEAR(f.color.row(y)[3 * x + 2], 0.5f, 1e-6);
    }
  EXPECT_GT(covered, 1500u);  // the square fills most of the 64 x 64 view
}

TEST(VolumeRender, AFinerTessellationOfTheSameSurfaceDrawsTheSameFrame) {
  const VoxelPlane p;
  const Frame coarse = draw(p, Square(0.f, 1)), fine = draw(p, Square(0.f, 16));
  ASSERT_EQ(coarse.proxy, fine.proxy);
  EXPECT_EQ(coarse.coverage, fine.coverage);
  float worst = 0.f;
  for (size_t i = 0; i < coarse.color.pixels.size(); ++i)
    worst = std::max(worst, std::abs(coarse.color.pixels[i] - fine.color.pixels[i]));
  EXPECT_LT(worst, 1e-5f);
}

// A curved or oblique surface passes through voxels that the band does not hold (their centre's
// nearest surface point lies in a neighbour): the pixels whose points they hold are covered all
// the same, classified and coloured by the band's voxels around them.
TEST(VolumeRender, AVoxelTheBandLacksDoesNotHoleThePixelsItHolds) {
  const VoxelPlane p([](int i, int k) { return (i + 2 * k) % 5 != 0; });  // a fifth of the voxels gone
  const Frame f = draw(p, Square(0.f, 1));
  const Camera cam = front_camera();
  size_t in_lacking = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const size_t i = size_t(y) * f.width + x;
      if (!f.proxy[i]) continue;
      ASSERT_TRUE(f.coverage[i]) << x << "," << y;
      const glm::dvec3 w = pixel_point(cam, x, y, f.depth[i]);
      const int vi = int(std::floor((w.x - kGrid.origin[0]) / kVoxel)), vk = int(std::floor((w.z - kGrid.origin[2]) / kVoxel));
      in_lacking += (vi + 2 * vk) % 5 == 0;
      EXPECT_NEAR(f.color.row(y)[3 * x + 2], 0.5f, 1e-6);
    }
  EXPECT_GT(in_lacking, 200u);
}

TEST(VolumeRender, PointsOffTheBandReachForTheNearestSeenVoxelAndBeyondAreHoles) {
  const VoxelPlane p;
  const Camera cam = front_camera();
  // 1.5 voxels in front of the voxels' centres: none of a point's 8 voxels is in the band.
  const Square off(-0.15f, 1);
  const Frame near = draw(p, off);  // reach 2 (the default)
  size_t drawn = 0;
  for (int y = 0; y < near.height; ++y)
    for (int x = 0; x < near.width; ++x) {
      const size_t i = size_t(y) * near.width + x;
      if (!near.proxy[i]) continue;
      ++drawn;
      ASSERT_TRUE(near.coverage[i]) << x << "," << y;
      // The nearest voxel is the one straight behind the point: its colour, not a blend.
      const glm::dvec3 w = pixel_point(cam, x, y, near.depth[i]);
      const int vi = int(std::floor((w.x - kGrid.origin[0]) / kVoxel)), vk = int(std::floor((w.z - kGrid.origin[2]) / kVoxel));
      EXPECT_FLOAT_EQ(near.color.row(y)[3 * x], float(vi) / kSide) << x << "," << y;
      EXPECT_FLOAT_EQ(near.color.row(y)[3 * x + 1], float(vk) / kSide) << x << "," << y;
    }
  EXPECT_GT(drawn, 1500u);
  for (const float reach : {1.f, 0.f}) {
    RenderOptions o;
    o.volume_reach = reach;
    o.unseen_colour = {1.f, 0.f, 1.f};
    const Frame holes = draw(p, off, o);
    EXPECT_EQ(holes.proxy, near.proxy);
    for (size_t i = 0; i < holes.proxy.size(); ++i) {
      if (!holes.proxy[i]) continue;
      ASSERT_FALSE(holes.coverage[i]) << "reach " << reach;
      ASSERT_EQ(holes.color.pixels[3 * i], 1.f);
      ASSERT_EQ(holes.color.pixels[3 * i + 1], 0.f);
    }
  }
}

TEST(VolumeRender, TheReachTakesOnlySeenVoxels) {
  VoxelPlane p;
  // Every voxel with odd i unseen: a point off the band over one takes a seen neighbour.
  for (size_t r = 0; r < p.order.size(); ++r)
    if (p.order[r].x % 2) p.texture.state[r] = ViewTexture::kUnseen;
  const Frame f = draw(p, Square(-0.15f, 1));
  for (size_t i = 0; i < f.proxy.size(); ++i) {
    if (!f.proxy[i]) continue;
    ASSERT_TRUE(f.coverage[i]);
    const float vi = f.color.pixels[3 * i] * kSide;
    ASSERT_NEAR(vi, std::round(vi), 1e-4);
    ASSERT_EQ(int(std::round(vi)) % 2, 0);  // a seen voxel's colour
  }
}

TEST(VolumeRender, PlaybackDrawsTheCallersMeshAndCheckPlaybackRefusesWhatCannotPlay) {
  const Asset volume = Asset::from_data(test::volume_asset(test::sphere_shell(12.f, glm::vec3(0.f))));
  const Square mesh(0.f, 4);
  PlaybackOptions o;
  o.mesh = mesh.view();
  EXPECT_TRUE(check_playback(volume.view(), o, "v.mtex").is_ok());
  // The fixture's volume asset has no mesh of its own: only the caller's is drawn.
  auto drawn = [&](const PlaybackOptions& options) {
    Playback playback(volume.view(), options);
    const Frame& f = playback.render(front_camera());
    return size_t(std::count(f.proxy.begin(), f.proxy.end(), uint8_t(1)));
  };
  EXPECT_GT(drawn(o), 1500u);
  EXPECT_EQ(drawn(PlaybackOptions{}), 0u);
  const Asset atlas = Asset::from_data(test::make_plane_asset({}));
  const Status refused = check_playback(atlas.view(), o, "a.mtex");
  ASSERT_FALSE(refused.is_ok());
  EXPECT_NE(refused.message().find("a.mtex: only a volume asset plays on another mesh"), std::string::npos)
      << refused.message();
  EXPECT_EQ(refused.message().find('\n'), std::string::npos);
  PlaybackOptions bad;
  bad.render.volume_reach = -1.f;
  EXPECT_FALSE(check_playback(volume.view(), bad, "v.mtex").is_ok());
  bad.render.volume_reach = std::nanf("");
  EXPECT_FALSE(check_playback(volume.view(), bad, "v.mtex").is_ok());
}

// A volume asset of voxels (i, 0, k), 0 <= i, k < 40, and an island at (100..103, 0, 100..103): the
// disc of radius 6 voxels about (20, 20) and the island unseen, every other voxel seen by camera 0
// in a linear ramp (i / 40 in red, k / 40 in green).
AssetData ramp_with_holes() {
  std::vector<glm::ivec3> voxels;
  for (int k = 0; k < kSide; ++k)
    for (int i = 0; i < kSide; ++i) voxels.push_back({i, 0, k});
  for (int k = 100; k < 104; ++k)
    for (int i = 100; i < 104; ++i) voxels.push_back({i, 0, k});
  AssetData d = test::volume_asset(voxels);
  const VoxelIndex index({d.voxel_bricks.data(), d.voxel_bricks.size()});
  d.samples8.clear();
  d.sample_offsets.assign(1, 0);
  for (size_t r = 0; r < d.texels.size(); ++r) {
    const glm::ivec3 v = index.voxel(r);
    const bool hole = v.x >= 100 || (v.x - 20) * (v.x - 20) + (v.z - 20) * (v.z - 20) <= 36;
    d.texels[r].flags = hole ? kTexelUnseen : 0;
    if (!hole) {
      Sample8 s{};
      const float t_n[3] = {float(v.x) / kSide, float(v.z) / kSide, 0.5f}, t_m[3] = {0, 0, 0};
      encode_srgb8(t_n, t_m, s.t_n, s.t_m);
      s.weight = 255;
      d.samples8.push_back(s);
    }
    d.sample_offsets.push_back(d.samples8.size());
  }
  return d;
}

TEST(VolumeHoleFill, FillsHolesFromTheVoxelsAroundThemAndLeavesUnreachableOnes) {
  const Asset asset = Asset::from_data(ramp_with_holes());
  const AssetView& v = asset.view();
  const VoxelIndex index(v.voxel_bricks);
  // The layer fill alone extrapolates from one side; the Jacobi passes relax it toward the ramp
  // (measured: 0.099 with none, 0.047 with 4, 0.0099 with 16, the default, 0.0013 with 64: the
  // seen values' own 8-bit rounding).
  std::vector<double> worst_of;
  for (int passes : {0, 4, 16, 64}) {
    HoleFillOptions ho;
    ho.volume_smoothing_passes = passes;
    ViewTexture tt;
    blend_view(v, glm::vec3(0, -5, 0), BlendOptions{}, &tt);
    HoleFill(v, ho).apply(&tt);
    double w = 0;
    for (size_t r = 0; r < v.texels.size; ++r) {
      const glm::ivec3 c = index.voxel(r);
      if (c.x < 100 && (v.texels[r].flags & kTexelUnseen)) w = std::max(w, std::abs(double(tt.rgb[3 * r]) - double(c.x) / kSide));
    }
    worst_of.push_back(w);
  }
  for (size_t i = 1; i < worst_of.size(); ++i) EXPECT_LT(worst_of[i], worst_of[i - 1]) << i;
  EXPECT_LT(worst_of.back(), 0.003);
  const HoleFill fill(v);
  EXPECT_EQ(fill.hole_count(), 113u + 16u);  // the disc (113 lattice points) and the island
  EXPECT_EQ(fill.fillable_count(), 113u);
  ViewTexture t;
  blend_view(v, glm::vec3(0, -5, 0), BlendOptions{}, &t);
  float lo = 1e9f, hi = -1e9f;
  for (size_t r = 0; r < v.texels.size; ++r)
    if (t.state[r] == ViewTexture::kSeen) lo = std::min(lo, t.rgb[3 * r]), hi = std::max(hi, t.rgb[3 * r]);
  fill.apply(&t);
  double worst = 0;
  for (size_t r = 0; r < v.texels.size; ++r) {
    const glm::ivec3 c = index.voxel(r);
    if (c.x >= 100) {
      EXPECT_EQ(t.state[r], ViewTexture::kUnseen) << "no path to a seen voxel";
      continue;
    }
    if (!(v.texels[r].flags & kTexelUnseen)) continue;
    ASSERT_EQ(t.state[r], ViewTexture::kFilled);
    EXPECT_EQ(t.t_m_camera[r], kNoCamera);
    EXPECT_GE(t.rgb[3 * r], lo - 1e-6f);  // a convex combination of seen values
    EXPECT_LE(t.rgb[3 * r], hi + 1e-6f);
    // The ramp runs through the disc: the fill follows it (its low frequencies).
    worst = std::max(worst, std::abs(double(t.rgb[3 * r]) - double(c.x) / kSide));
    worst = std::max(worst, std::abs(double(t.rgb[3 * r + 1]) - double(c.z) / kSide));
  }
  std::printf("volume hole fill: worst |filled - ramp| %.4f\n", worst);
  EXPECT_LT(worst, 0.015);
  // Applying twice changes nothing; a Playback fills them too.
  ViewTexture again = t;
  fill.apply(&again);
  EXPECT_EQ(again.rgb, t.rgb);
  Playback playback(v, PlaybackOptions{});
  const ViewTexture& played = playback.blend(look_at_camera("c", 8, 8, 40.0, glm::dvec3(0, -5, 0), glm::dvec3(0),
                                                           glm::dvec3(0, 0, 1)));
  EXPECT_EQ(played.state, t.state);
}

TEST(VolumeSeams, OnAPlaneTheStrategiesGiveTheAtlassChoiceOverTheVoxelsNeighbours) {
  test::PlaneAssetSpec spec;
  spec.width = spec.height = 48;
  spec.cameras = test::arc_cameras(4);
  spec.sample = [](int i, int j, int c) {
    test::SampleValue v;
    v.t_n = glm::vec3(0.2f + 0.5f * i / 47.f, 0.2f + 0.5f * j / 47.f, 0.1f + 0.2f * c);
    v.t_m = glm::vec3(((i / 6 + j / 6 + c) % 2) ? 0.1f : -0.05f, 0.02f * c, 0.f);
    return v;
  };
  const AssetData atlas_data = test::make_plane_asset(spec);
  const Asset atlas = Asset::from_data(atlas_data), volume = Asset::from_data(test::volume_of_plane(atlas_data));
  const AssetView &a = atlas.view(), &v = volume.view();
  ASSERT_TRUE(v.is_volume());
  const VoxelIndex index(v.voxel_bricks);
  // Each volume record's atlas texel.
  std::vector<uint32_t> texel_of(v.texels.size);
  for (size_t r = 0; r < v.texels.size; ++r) {
    const glm::ivec3 c = index.voxel(r);
    texel_of[r] = uint32_t((-c.z - 1) * spec.width + c.x);
  }
  for (const SeamStrategy strategy : {SeamStrategy::smooth, SeamStrategy::cut}) {
    PlaybackOptions o;
    o.blend.mode = BlendMode::fdi;
    o.seams.strategy = strategy;
    ASSERT_TRUE(check_playback(v, o, "v.mtex").is_ok());
    Playback pa(a, o), pv(v, o);
    PlaybackOptions plain = o;
    plain.seams.strategy = SeamStrategy::none;
    Playback pp(v, plain);
    double worst = 0;
    size_t changed = 0, unlike_plain = 0;
    for (int step = 0; step < 9; ++step) {  // a viewer sweeping the arc: labels change and fade
      const double t = -0.7 + 0.175 * step;
      const Camera view = look_at_camera("v", 32, 32, 60.0, glm::dvec3(4 * std::sin(t), -4 * std::cos(t), 0.4),
                                         glm::dvec3(0), glm::dvec3(0, 0, 1));
      const ViewTexture &ta = pa.blend(view), &tv = pv.blend(view), &tp = pp.blend(view);
      ASSERT_TRUE(pa.status().is_ok() && pv.status().is_ok()) << pv.status().message();
      for (size_t i = 0; i < tv.rgb.size(); ++i) unlike_plain += std::abs(tv.rgb[i] - tp.rgb[i]) > 1e-3f;
      for (size_t r = 0; r < v.texels.size; ++r) {
        const uint32_t t = texel_of[r];
        ASSERT_EQ(tv.state[r], ta.state[t]);
        changed += step > 0 && tv.t_m_camera[r] != ta.t_m_camera[t];
        for (int c = 0; c < 3; ++c) worst = std::max(worst, double(std::abs(tv.rgb[3 * r + c] - ta.rgb[3 * t + c])));
      }
    }
    std::printf("%s: volume against atlas, worst |rgb| %.2g, t_m cameras differing %zu\n", to_string(strategy), worst,
                changed);
    EXPECT_LT(worst, 1e-4) << to_string(strategy);
    EXPECT_EQ(changed, 0u) << to_string(strategy);
    EXPECT_GT(unlike_plain, 100u) << to_string(strategy) << ": the strategy changes nothing here, so the test shows nothing";
  }
}

TEST(VolumeSeams, AStrategyOfOnesOwnIsRefusedOnAVolume) {
  const Asset volume = Asset::from_data(test::volume_of_plane(test::make_plane_asset({})));
  struct Own final : TmStrategy {
    std::string name() const override { return "own"; }
    int t_n_cameras() const override { return 2; }
    Status prepare(const AssetView&, const SeamNeighbourhood&) override { return Status::ok(); }
    Status choose(const TmView&, TmOutput*) override { return Status::ok(); }
    void reset() override {}
  };
  Playback p(volume.view(), PlaybackOptions{}, std::make_shared<Own>());
  ASSERT_FALSE(p.status().is_ok());
  EXPECT_NE(p.status().message().find("own: a strategy of one's own reads an atlas's neighbourhoods"), std::string::npos)
      << p.status().message();
}

}  // namespace
}  // namespace machtex
