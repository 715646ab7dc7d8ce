// The whole automatic atlas (build_atlas: clean, segment, parameterise, pack, texels and gutters)
// on generated meshes of the sizes (175 k and 1 M triangles): a noisy, bumpy closed
// surface like a photogrammetry scan, and a terrain-like sheet with holes. Targets:
// 175 k triangles in <= 20 s, 1 M in <= 120 s on 2 cores; utilisation >= 0.70, distortion
// <= 1.05, density spread <= 0.25.
//
// Counters: seconds (wall clock of build_atlas) and per stage, charts, pages, utilization,
// conformal_distortion, density_spread, overlapping_texels, flipped_triangles, the process's peak
// RSS in MB so far (getrusage; run one benchmark per process for a clean figure). Baseline:
// clean_seconds, one pass over the mesh (weld, degenerate test, edge adjacency) that any atlas
// needs; seconds_per_clean is the whole atlas in units of it.
//
// The texel size gives about 12 M chart texels (a 4096^2 page at 70%), whatever the triangle
// count: the same texture budget for both sizes. Meshes are generated once, outside the timing.
//
//   atlas_bench --benchmark_filter='Noisy/175000'

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "atlas/atlas.h"
#include "atlas/atlas_stats.h"
#include "bench/bench_util.h"
#include "common/mesh_generators.h"

namespace machtex {
namespace {

constexpr double kChartTexels = 12e6;

const Mesh& cached(const std::string& kind, int triangles) {
  static std::map<std::pair<std::string, int>, Mesh> cache;
  auto key = std::make_pair(kind, triangles);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Mesh m = kind == "noisy" ? test::noisy_closed_surface(triangles) : test::terrain_with_holes(triangles);
    it = cache.emplace(key, std::move(m)).first;
  }
  return it->second;
}

void run_atlas(benchmark::State& state, const std::string& kind) {
  const Mesh& mesh = cached(kind, int(state.range(0)));
  double area = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) area += mesh.area(t);
  AtlasOptions o;
  o.texel_size = float(std::sqrt(area / kChartTexels));
  o.uv = UvPolicy::generate;
  AtlasStats stats;
  AtlasTimings timings;
  for (auto _ : state) {
    auto atlas = build_atlas(mesh, o);
    if (!atlas) {
      state.SkipWithError(atlas.message().c_str());
      return;
    }
    state.PauseTiming();
    stats = atlas_stats(*atlas);
    timings = atlas->timings;
    state.ResumeTiming();
  }
  state.counters["triangles"] = double(mesh.triangle_count());
  state.counters["seconds"] = timings.total;
  state.counters["clean_seconds"] = timings.clean;
  state.counters["segment_seconds"] = timings.segment;
  state.counters["parameterize_seconds"] = timings.parameterize;
  state.counters["pack_seconds"] = timings.pack;
  state.counters["texel_seconds"] = timings.texels;
  state.counters["seconds_per_clean"] = timings.clean > 0 ? timings.total / timings.clean : 0.0;
  state.counters["charts"] = double(stats.charts);
  state.counters["pages"] = stats.pages;
  state.counters["utilization"] = stats.utilization;
  state.counters["conformal_distortion"] = stats.conformal_distortion;
  state.counters["density_spread"] = stats.density_spread;
  state.counters["overlapping_texels"] = double(stats.overlapping_texels);
  state.counters["flipped_triangles"] = double(stats.flipped_triangles);
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
}

void Noisy(benchmark::State& state) { run_atlas(state, "noisy"); }
void Terrain(benchmark::State& state) { run_atlas(state, "terrain"); }

BENCHMARK(Noisy)->Arg(175000)->Arg(1000000)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(Terrain)->Arg(175000)->Arg(1000000)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
