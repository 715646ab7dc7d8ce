// Refining a 10 k-face cage (geometry/subdiv.h) to level 3: a bumpy torus of 100 x 100 quads
// with a UV grid (a seam along each of its two circles), Catmull-Clark, 640 k refined quads,
// 1.28 M triangles out. Arg: 1 = limit surface (positions, normals and UVs), 0 = refined control
// points only (the limit projection's cost is the difference).
//
// Counters: seconds (wall clock of refine_cage), triangles, triangles_per_second, vertices,
// estimated_mb (refine_cage's own memory estimate, the one checked against
// SubdivOptions::memory_limit_mb) and the process's peak RSS in MB so far (getrusage; run one
// benchmark per process for a clean figure). The cage is generated once, outside the timing.
//
//   subdiv_bench --benchmark_filter='Torus/1'

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "bench/bench_util.h"
#include "geometry/subdiv.h"

namespace machtex {
namespace {

// A torus around z, n x m quads, its tube radius modulated by a few waves (bumps), with a
// (n + 1) x (m + 1) UV grid: face-varying seams where the grid wraps.
SubdivCage bumpy_torus(int n, int m) {
  SubdivCage c;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double a = 2 * pi * i / n, b = 2 * pi * j / m;
      const double r = 0.35 * (1.0 + 0.08 * std::sin(7 * a) * std::cos(5 * b) + 0.04 * std::sin(13 * a + 3 * b));
      c.positions.push_back({float((1.0 + r * std::cos(b)) * std::cos(a)), float((1.0 + r * std::cos(b)) * std::sin(a)),
                             float(r * std::sin(b))});
    }
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= m; ++j) c.uvs.push_back({float(i) / float(n), float(j) / float(m)});
  auto vertex = [&](int i, int j) { return (i % n) * m + (j % m); };
  auto uv = [&](int i, int j) { return i * (m + 1) + j; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      // Counter-clockwise seen from outside: a grows around z, b around the tube.
      const int ci[4] = {i, i + 1, i + 1, i}, cj[4] = {j, j, j + 1, j + 1};
      c.face_sizes.push_back(4);
      for (int k = 0; k < 4; ++k) {
        c.face_vertices.push_back(vertex(ci[k], cj[k]));
        c.face_uvs.push_back(uv(ci[k], cj[k]));
      }
    }
  return c;
}

void Torus(benchmark::State& state) {
  static const SubdivCage cage = bumpy_torus(100, 100);
  SubdivOptions o;
  o.level = 3;
  o.limit = state.range(0) != 0;
  SubdivReport rep;
  size_t vertices = 0;
  for (auto _ : state) {
    auto mesh = refine_cage(cage, o, &rep);
    if (!mesh) {
      state.SkipWithError(mesh.message().c_str());
      return;
    }
    vertices = mesh->vertex_count();
    benchmark::DoNotOptimize(mesh->indices.data());
  }
  state.counters["cage_faces"] = double(rep.cage_faces);
  state.counters["seconds"] = rep.seconds;
  state.counters["triangles"] = double(rep.triangles);
  state.counters["triangles_per_second"] = rep.seconds > 0 ? double(rep.triangles) / rep.seconds : 0.0;
  state.counters["vertices"] = double(vertices);
  state.counters["estimated_mb"] = double(rep.estimated_mb);
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
}

BENCHMARK(Torus)->Arg(1)->Arg(0)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
