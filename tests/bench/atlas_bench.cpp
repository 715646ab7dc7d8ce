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
// Mesh/<name>: small meshes at `machtex atlas`'s defaults (one 1024^2 page, padding 2, --uv
// auto): every mesh in ../shared/data/meshes and each given with --mesh FILE (loaded as the
// command loads it). Five runs; `seconds` and the stage counters are the fastest run's, and
// uv_seconds is its time to the packed UVs (clean to pack, what xatlas::Generate makes), the
// rest being texel samples (texel_seconds, of which gutter_seconds for the gutters). docs/benchmarks.md ("Atlas against xatlas") compares
// these with xatlas, built outside the project.
//
//   atlas_bench --benchmark_filter='Noisy/175000'
//   atlas_bench --benchmark_filter=Mesh --mesh hull.obj

#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "atlas/atlas_stats.h"
#include "bench/bench_util.h"
#include "common/mesh_generators.h"
#include "geometry/proxy_io.h"
#include "runtime/log.h"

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

// The counters every atlas benchmark reports: the stages' seconds and the atlas's figures.
void report_atlas(benchmark::State& state, const Mesh& mesh, const AtlasTimings& timings, const AtlasStats& stats) {
  state.counters["triangles"] = double(mesh.triangle_count());
  state.counters["seconds"] = timings.total;
  state.counters["clean_seconds"] = timings.clean;
  state.counters["segment_seconds"] = timings.segment;
  state.counters["parameterize_seconds"] = timings.parameterize;
  state.counters["pack_seconds"] = timings.pack;
  state.counters["texel_seconds"] = timings.texels;
  state.counters["gutter_seconds"] = timings.gutter;
  state.counters["seconds_per_clean"] = timings.clean > 0 ? timings.total / timings.clean : 0.0;
  state.counters["charts"] = double(stats.charts);
  state.counters["utilization"] = stats.utilization;
  state.counters["conformal_distortion"] = stats.conformal_distortion;
  state.counters["density_spread"] = stats.density_spread;
  state.counters["overlapping_texels"] = double(stats.overlapping_texels);
  state.counters["flipped_triangles"] = double(stats.flipped_triangles);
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
  report_atlas(state, mesh, timings, stats);
  state.counters["pages"] = stats.pages;
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
}

void Noisy(benchmark::State& state) { run_atlas(state, "noisy"); }
void Terrain(benchmark::State& state) { run_atlas(state, "terrain"); }

BENCHMARK(Noisy)->Arg(175000)->Arg(1000000)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(Terrain)->Arg(175000)->Arg(1000000)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

constexpr int kMeshRuns = 5;
constexpr int kDefaultResolution = 1024;  // `machtex atlas` without --texel-size or --resolution

void run_mesh(benchmark::State& state, const Mesh& mesh) {
  AtlasOptions o;
  o.resolution = kDefaultResolution;
  AtlasTimings best;
  best.total = 1e300;
  Result<Atlas> kept = Status::error("not run");
  for (auto _ : state) {
    auto atlas = build_atlas(mesh, o);
    if (!atlas) {
      state.SkipWithError(atlas.message().c_str());
      return;
    }
    if (atlas->timings.total < best.total) best = atlas->timings;
    state.PauseTiming();
    kept = std::move(atlas);  // freed outside the timing, as the command frees it at exit
    state.ResumeTiming();
  }
  const AtlasStats stats = atlas_stats(*kept);
  report_atlas(state, mesh, best, stats);
  state.counters["uv_seconds"] = best.clean + best.segment + best.parameterize + best.pack;
}

// The shared meshes and the --mesh files, loaded once; a file that does not load is reported
// and left out.
void register_meshes(const std::vector<std::string>& paths) {
  static std::vector<std::pair<std::string, Mesh>> meshes;
  meshes.reserve(paths.size());
  for (const std::string& path : paths) {
    auto mesh = load_proxy(path);
    if (!mesh) {
      std::fprintf(stderr, "atlas_bench: %s\n", mesh.message().c_str());
      continue;
    }
    meshes.emplace_back(std::filesystem::path(path).stem().string(), std::move(*mesh));
  }
  for (const auto& [name, mesh] : meshes) {
    const Mesh* m = &mesh;
    benchmark::RegisterBenchmark(("Mesh/" + name).c_str(), [m](benchmark::State& s) { run_mesh(s, *m); })
        ->Iterations(kMeshRuns)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

std::vector<std::string> shared_meshes() {
  namespace fs = std::filesystem;
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(MACHTEX_SHARED_DATA "/meshes", ec))
    if (entry.path().extension() == ".obj") paths.push_back(entry.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}

}  // namespace
}  // namespace machtex

int main(int argc, char** argv) {
  // --mesh FILE (repeatable) is ours; everything else goes to Google Benchmark.
  std::vector<std::string> paths = machtex::shared_meshes();
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--mesh") == 0 && i + 1 < argc) paths.push_back(argv[++i]);
    else argv[kept++] = argv[i];
  }
  argc = kept;
  // As `machtex` does (bake/cli/main.cpp): freed memory stays in the process.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  machtex::set_log_level(machtex::LogLevel::error);
  machtex::register_meshes(paths);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
