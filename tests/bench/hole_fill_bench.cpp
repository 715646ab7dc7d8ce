// Hole filling against blending, measured in the same run on the same asset: HoleFill::apply()
// (runtime/hole_fill.h) after blend_view on
//   - sphere: a closed object seen from one side only (8 cameras on an arc), ~1024^2 atlas with
//     generated charts and a seam map: the back half is holes, whole charts of them, filled
//     across the seams;
//   - facade: a 1024^2 plane seen by 8 cameras with occluder-shaped holes (a lamp post strip, a
//     balcony band, scattered small blobs), ~6% of the texels.
//
//   ./hole_fill_bench                                  all
//   ./hole_fill_bench --benchmark_filter=scene:0       the sphere only
//
// Counters: blend_ms and fill_ms per view (wall clock, fill_ms includes fill_gutter),
// fill_ratio = fill_ms / blend_ms, holes and fillable texels, the plan's taps per view and MiB,
// and build_ms, the one-off HoleFill construction.

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "atlas/seam_map.h"
#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/hole_fill.h"
#include "runtime/parallel.h"
#include "runtime/timing.h"

namespace machtex {
namespace {

constexpr int kCameras = 8;

// Cameras on an arc at `radius` in front of the origin (on the -y side), looking at it.
std::vector<Camera> arc_cameras(double radius, double height) {
  std::vector<Camera> cams;
  for (int i = 0; i < kCameras; ++i) {
    const double a = (-35.0 + 70.0 * i / (kCameras - 1)) * M_PI / 180.0;
    cams.push_back(look_at_camera("cam_" + std::to_string(i), 1024, 768, 60.0,
                                  glm::dvec3(radius * std::sin(a), -radius * std::cos(a), height),
                                  glm::dvec3(0, 0, 0), glm::dvec3(0, 0, 1)));
  }
  return cams;
}

// Random sample codes (t_n + t_m within 0..255), one per camera that `sees` the texel.
void add_samples(AssetData* d, size_t record, const std::vector<bool>& sees, std::mt19937* rng) {
  for (int c = 0; c < kCameras; ++c) {
    if (!sees[size_t(c)]) continue;
    const uint32_t r = (*rng)();
    Sample8 s{};
    s.camera = uint16_t(c);
    for (int ch = 0; ch < 3; ++ch) {
      s.t_n[ch] = uint8_t(32 + ((r >> (8 * ch)) & 127));
      s.t_m[ch] = int8_t(int((r >> (3 * ch + 20)) & 31) - 16);
    }
    s.weight = uint8_t(128 + (r & 127));
    d->samples8.push_back(s);
  }
  d->texels[record].flags = d->samples8.size() == d->sample_offsets[record] ? kTexelUnseen : 0;
  d->sample_offsets[record + 1] = d->samples8.size();
}

// A latitude-longitude sphere of radius 1 m, 64 x 32 quads.
Mesh sphere_mesh() {
  Mesh m;
  const int seg = 64, rings = 32;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= seg; ++i) {
      const double theta = M_PI * j / rings, phi = 2 * M_PI * i / seg;
      m.positions.push_back(glm::vec3(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
                                      float(std::cos(theta))));
    }
  auto v = [&](int i, int j) { return uint32_t(j * (seg + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < seg; ++i) {
      if (j > 0) m.indices.insert(m.indices.end(), {v(i, j), v(i, j + 1), v(i + 1, j)});
      if (j + 1 < rings) m.indices.insert(m.indices.end(), {v(i + 1, j), v(i, j + 1), v(i + 1, j + 1)});
    }
  return m;
}

AssetData sphere_asset() {
  AtlasOptions ao;
  ao.resolution = 1024;
  auto atlas = build_atlas(sphere_mesh(), ao);
  if (!atlas) {
    std::fprintf(stderr, "hole_fill_bench: %s\n", atlas.message().c_str());
    std::exit(1);
  }
  const SeamMapData seams = build_seam_map(atlas->mesh, atlas->width, atlas->height, atlas->texels);
  AssetData d;
  d.atlas_width = uint32_t(atlas->width);
  d.atlas_height = uint32_t(atlas->height);
  d.texel_size = atlas->texel_size;
  d.encoding = SampleEncoding::srgb8;
  d.cameras = arc_cameras(4.0, 0.5);
  d.positions = atlas->mesh.positions;
  d.uvs = atlas->mesh.uvs;
  d.indices = atlas->mesh.indices;
  d.pages = uint32_t(atlas->pages);
  d.texels.resize(atlas->texels.size());
  d.sample_offsets.assign(atlas->texels.size() + 1, 0);
  std::mt19937 rng(1);
  std::vector<bool> sees(kCameras);
  for (size_t k = 0; k < atlas->texels.size(); ++k) {
    const TexelSample& s = atlas->texels[k];
    TexelRecord& t = d.texels[k];
    t = TexelRecord{};
    t.texel = s.texel;
    t.position[0] = s.position.x;
    t.position[1] = s.position.y;
    t.position[2] = s.position.z;
    encode_normal_oct(s.normal, t.normal);
    // A convex object: a camera sees the points that face it.
    for (int c = 0; c < kCameras; ++c) {
      const glm::vec3 to_camera = glm::normalize(glm::vec3(d.cameras[size_t(c)].center()) - s.position);
      sees[size_t(c)] = glm::dot(to_camera, s.normal) > 0.2f;
    }
    add_samples(&d, k, sees, &rng);
  }
  d.texel_charts = seams.texel_chart;
  d.seam_crossings = seams.crossings;
  d.seam_radius = seams.radius;
  for (const GutterTexel& g : atlas->gutter) {
    const auto it = std::lower_bound(atlas->texels.begin(), atlas->texels.end(), g.source,
                                     [](const TexelSample& s, uint32_t t) { return s.texel < t; });
    d.gutter.push_back({g.texel, uint32_t(it - atlas->texels.begin())});
  }
  return d;
}

// A 1024^2 plane (8 m square at y = 0) with occluder-shaped holes.
AssetData facade_asset() {
  constexpr int n = 1024;
  constexpr float size = 8.f, h = size / 2;
  AssetData d;
  d.atlas_width = d.atlas_height = n;
  d.texel_size = size / n;
  d.encoding = SampleEncoding::srgb8;
  d.cameras = arc_cameras(10.0, 1.6);
  d.positions = {{-h, 0, h}, {h, 0, h}, {h, 0, -h}, {-h, 0, -h}};
  d.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  d.indices = {0, 1, 2, 0, 2, 3};
  d.texels.resize(size_t(n) * n);
  d.sample_offsets.assign(size_t(n) * n + 1, 0);
  int16_t normal[2];
  encode_normal_oct(glm::vec3(0, -1, 0), normal);
  std::mt19937 rng(2);
  std::vector<glm::vec3> blobs;  // x, y, radius in texels
  for (int b = 0; b < 300; ++b)
    blobs.push_back(glm::vec3(float(rng() % n), float(rng() % n), 1.f + float(rng() % 6)));
  std::vector<bool> sees(kCameras);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const size_t k = size_t(j) * n + i;
      TexelRecord& t = d.texels[k];
      t = TexelRecord{};
      t.texel = uint32_t(k);
      t.position[0] = -h + size * (i + 0.5f) / n;
      t.position[2] = h - size * (j + 0.5f) / n;
      t.normal[0] = normal[0];
      t.normal[1] = normal[1];
      bool hole = (i >= 300 && i < 324 && j >= 380) || (j >= 500 && j < 516 && i >= 560 && i < 900);
      for (const glm::vec3& b : blobs) hole = hole || std::hypot(float(i) - b.x, float(j) - b.y) < b.z;
      for (int c = 0; c < kCameras; ++c) sees[size_t(c)] = !hole;
      add_samples(&d, k, sees, &rng);
    }
  return d;
}

struct Scene {
  std::unique_ptr<Asset> asset;
  std::unique_ptr<HoleFill> fill;
  double build_seconds = 0;
};

const Scene& scene(int which) {
  static Scene scenes[2];
  Scene& s = scenes[which];
  if (!s.asset) {
    s.asset = std::make_unique<Asset>(Asset::from_data(which == 0 ? sphere_asset() : facade_asset()));
    const auto t0 = std::chrono::steady_clock::now();
    s.fill = std::make_unique<HoleFill>(s.asset->view());
    s.build_seconds = seconds_since(t0);
  }
  return s;
}

glm::vec3 viewer_on_path(int64_t frame, double radius) {
  const double a = (-30.0 + 60.0 * double(frame % 48) / 47.0) * M_PI / 180.0;
  return glm::vec3(float(radius * std::sin(a)), float(-radius * std::cos(a)), 1.0f);
}

// Args: scene (0 sphere, 1 facade), threads.
void BM_FillVsBlend(benchmark::State& state) {
  const Scene& s = scene(int(state.range(0)));
  const AssetView& a = s.asset->view();
  const double radius = state.range(0) == 0 ? 4.0 : 9.0;
  set_runtime_threads(int(state.range(1)));
  BlendOptions o;
  ViewTexture texture;
  blend_view(a, viewer_on_path(0, radius), o, &texture);
  s.fill->apply(&texture);  // sizes the scratch once
  int64_t frame = 0;
  double blend_seconds = 0, fill_seconds = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    blend_view(a, viewer_on_path(++frame, radius), o, &texture);
    benchmark::DoNotOptimize(texture.rgb.data());
    blend_seconds += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    s.fill->apply(&texture);
    benchmark::DoNotOptimize(texture.rgb.data());
    fill_seconds += seconds_since(t0);
  }
  set_runtime_threads(0);
  const double views = double(state.iterations());
  state.counters["blend_ms"] = 1e3 * blend_seconds / views;
  state.counters["fill_ms"] = 1e3 * fill_seconds / views;
  state.counters["fill_ratio"] = fill_seconds / blend_seconds;
  state.counters["holes"] = double(s.fill->hole_count());
  state.counters["fillable"] = double(s.fill->fillable_count());
  state.counters["taps"] = double(s.fill->tap_count());
  state.counters["plan_MiB"] = double(s.fill->plan_bytes()) / (1 << 20);
  state.counters["build_ms"] = 1e3 * s.build_seconds;
  state.SetLabel(std::string(state.range(0) == 0 ? "sphere" : "facade") + " " + std::to_string(a.atlas_width) +
                 "x" + std::to_string(a.atlas_height) + ", " + std::to_string(a.texels.size) + " texels, " +
                 std::to_string(state.range(1)) + " thread(s)");
}
BENCHMARK(BM_FillVsBlend)
    ->ArgNames({"scene", "threads"})
    ->Args({0, 2})
    ->Args({0, 1})
    ->Args({1, 2})
    ->Args({1, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
