// OpenVDB proxies (geometry/volume.h) at the size of a 512^3 grid, kept sparse:
//   MeshLevelSet512: mesh_volume_file on a narrow-band (3 voxels) level set of a sphere whose
//     diameter spans 512 voxels (read the .vdb, volumeToMesh, split quads);
//   Remesh200k: remesh of a ~200 k-triangle noisy closed surface (a photogrammetry-like rock,
//     test::noisy_closed_surface) at the voxel size that makes its largest extent 512 voxels.
// The level set file and the mesh are generated once, outside the timing.
//
// Counters: seconds (wall clock of one call), triangles out, active_voxels, input_triangles, and
// the process's peak RSS in MB so far (getrusage; run one benchmark per process for a clean figure).
//
//   volume_bench --benchmark_filter=MeshLevelSet512
//   volume_bench --benchmark_filter=Remesh200k

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "bench/bench_util.h"
#include "common/mesh_generators.h"
#include "geometry/volume.h"

namespace machtex {
namespace {

constexpr float kExtentVoxels = 512.f;

const std::string& sphere_level_set_file() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "machtex_volume_bench_sphere.vdb").string();
    const Status s = write_level_set(p, test::sphere(6, 1.f), 2.f / kExtentVoxels);
    if (!s) std::fprintf(stderr, "%s\n", s.message().c_str());
    return p;
  }();
  return path;
}

void MeshLevelSet512(benchmark::State& state) {
  const std::string& path = sphere_level_set_file();
  VolumeReport rep;
  size_t triangles = 0;
  for (auto _ : state) {
    auto m = mesh_volume_file(path, {}, &rep);
    if (!m) {
      state.SkipWithError(m.message().c_str());
      return;
    }
    triangles = m->triangle_count();
  }
  state.counters["seconds"] = rep.seconds;
  state.counters["triangles"] = double(triangles);
  state.counters["active_voxels"] = double(rep.active_voxels);
  state.counters["extent_voxels"] = 2.0 / rep.voxel_size;
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
}
BENCHMARK(MeshLevelSet512)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(3);

void Remesh200k(benchmark::State& state) {
  static const Mesh mesh = test::noisy_closed_surface(200000);
  const Bounds3 b = bounds(mesh);
  const glm::vec3 e = b.extent();
  RemeshOptions o;
  o.voxel_size = std::max({e.x, e.y, e.z}) / kExtentVoxels;
  RemeshReport rep;
  for (auto _ : state) {
    auto m = remesh(mesh, o, &rep);
    if (!m) {
      state.SkipWithError(m.message().c_str());
      return;
    }
  }
  state.counters["seconds"] = rep.seconds;
  state.counters["input_triangles"] = double(rep.input_triangles);
  state.counters["triangles"] = double(rep.triangles);
  state.counters["active_voxels"] = double(rep.active_voxels);
  state.counters["voxel_size_mm"] = 1000.0 * o.voxel_size;
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
}
BENCHMARK(Remesh200k)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
