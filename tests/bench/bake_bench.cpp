// The bake's visibility-and-sampling stage against raw Embree occlusion rays on exactly the same
// (texel, camera) rays, in the same run (target: rays_per_second >= 0.5 x raw).
//
// Scene: the built-in façade's proxy plane (12 m x 8 m) and its 8 capture cameras at 1024x768,
// with synthetic photographs (their content does not change the work), at the texel size the
// photos give.

#include <benchmark/benchmark.h>

#include <cmath>
#include <malloc.h>
#include <optional>

#include "atlas/atlas.h"
#include "atlas/texel_size.h"
#include "bake/baker.h"
#include "bake/synth/capture.h"
#include "geometry/facade.h"
#include "geometry/ray_scene.h"

namespace machtex {
namespace {

struct BakeScene {
  ProceduralScene scene = build_scene(SceneKind::flat);
  std::vector<Camera> cameras = capture_photo_cameras(scene, 8, 1024, 768);
  std::vector<SplitPhoto> photos;
  Atlas atlas;
  std::optional<RayScene> rays;
  OcclusionRays occlusion;
  BakeScene() {
    rays.emplace(std::move(*RayScene::build(scene.proxy)));
    for (const Camera& c : cameras) {
      SplitPhoto p;
      p.width = c.width;
      p.height = c.height;
      p.tn_tm.resize(size_t(c.width) * c.height * 6);
      for (size_t i = 0; i < p.tn_tm.size(); ++i) p.tn_tm[i] = 0.25f + 0.2f * std::sin(0.001f * float(i));
      photos.push_back(std::move(p));
    }
    AtlasOptions o;
    o.texel_size = *derive_texel_size(scene.proxy, *rays, cameras);
    atlas = *build_atlas(scene.proxy, o);
    occlusion = collect_occlusion_rays(atlas, cameras, *rays, BakeOptions{}, size_t(1) << 30);
  }
};

BakeScene& scene() {
  static BakeScene s;
  return s;
}

void BM_BakeSampling(benchmark::State& state) {
  BakeScene& s = scene();
  BakeStats stats;
  for (auto _ : state) {
    auto asset = bake_atlas_in_memory(s.atlas, *s.rays, s.cameras, s.photos, BakeOptions{}, {}, &stats);
    benchmark::DoNotOptimize(asset);
  }
  state.counters["rays"] = double(stats.rays);
  state.counters["texels"] = double(stats.texels);
  state.counters["rays_per_s"] = benchmark::Counter(double(stats.rays) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BakeSampling)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_RawEmbreeSingle(benchmark::State& state) {
  BakeScene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(raw_occlusion_rays_per_second(*s.rays, s.occlusion, false));
  state.counters["rays_per_s"] = benchmark::Counter(double(s.occlusion.origin.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RawEmbreeSingle)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RawEmbreePackets(benchmark::State& state) {
  BakeScene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(raw_occlusion_rays_per_second(*s.rays, s.occlusion, true));
  state.counters["rays_per_s"] = benchmark::Counter(double(s.occlusion.origin.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RawEmbreePackets)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace machtex

int main(int argc, char** argv) {
  // As the machtex tool does (bake/main.cpp): keep freed memory instead of paying fresh page
  // faults for every large buffer.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
