// The visual hull (geometry/visual_hull.h) from 16 synthetic views at 256^3: analytic silhouettes
// of a blob (three overlapping spheres) seen from two rings of eight 640x480 cameras, generated
// once outside the timing. Baseline: dense_seconds, the same carving evaluated at every voxel
// centre of the 256^3 box against every view (one projection and mask lookup each, the cost a
// non-hierarchical carver pays; on all threads), measured on 8 slabs and scaled; speedup =
// dense / hierarchical. The hierarchical figure includes the automatic box, the distance fields
// and the meshing, the dense one none of them.
//
// Counters: seconds (all of carve_visual_hull) and its stages (box: silhouette tables and the
// automatic box; carve: fine carving and level set; mesh: volumeToMesh), occupied_voxels, triangles, peak_rss_mb (the
// process's peak so far, getrusage), dense_seconds, speedup.
//
//   hull_bench --benchmark_filter=Blob

#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "bench/bench_util.h"
#include "geometry/visual_hull.h"
#include "runtime/timing.h"

namespace machtex {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Ball {
  glm::dvec3 c;
  double r;
};
const Ball kBlob[] = {{{0.0, 0.0, 0.0}, 0.35}, {{0.3, 0.15, 0.05}, 0.22}, {{-0.2, 0.25, -0.15}, 0.18}};

const std::vector<SilhouetteView>& views() {
  static const std::vector<SilhouetteView> v = [] {
    std::vector<SilhouetteView> out;
    for (int ring = 0; ring < 2; ++ring)
      for (int i = 0; i < 8; ++i) {
        const double a = 2 * kPi * (i + 0.5 * ring) / 8, e = ring ? -0.5 : 0.35;
        const glm::dvec3 eye = 3.0 * glm::dvec3(std::cos(e) * std::cos(a), std::sin(e), std::cos(e) * std::sin(a));
        SilhouetteView s;
        s.camera = look_at_camera("v" + std::to_string(out.size()), 640, 480, 35, eye, {0.05, 0.1, 0}, {0, 1, 0});
        s.inside.assign(640 * 480, 0);
        for (int y = 0; y < 480; ++y)
          for (int x = 0; x < 640; ++x) {
            const glm::dvec3 d = s.camera.pixel_ray({x + 0.5, y + 0.5});
            for (const Ball& b : kBlob) {
              const glm::dvec3 oc = b.c - eye;
              const double along = glm::dot(oc, d);
              if (along > 0 && glm::dot(oc, oc) - along * along < b.r * b.r) s.inside[size_t(y) * 640 + x] = 1;
            }
          }
        out.push_back(std::move(s));
      }
    return out;
  }();
  return v;
}

// Every voxel centre against every view, over `slabs` of the box's z layers, on all threads like
// the hull.
double dense_seconds(const HullReport& r, int slabs) {
  const auto& v = views();
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<size_t> kept{0};
  const glm::dvec3 o = glm::dvec3(r.box.min) + 0.5 * r.voxel_size;
  tbb::parallel_for(0, slabs * r.dims.y, [&](int row) {
    const int z = row / r.dims.y, y = row % r.dims.y;
    size_t k = 0;
    for (int x = 0; x < r.dims.x; ++x) {
      const glm::dvec3 p = o + r.voxel_size * glm::dvec3(x, y, r.dims.z / 2 + z);
      int seen = 0;
      bool in = true;
      for (const SilhouetteView& s : v) {
        glm::dvec2 px;
        if (!s.camera.project(p, &px) || px.x < 0 || px.y < 0 || px.x >= 640 || px.y >= 480) continue;
        ++seen;
        if (!s.inside[size_t(px.y) * 640 + size_t(px.x)]) {
          in = false;
          break;
        }
      }
      k += in && seen >= 2;
    }
    kept += k;
  });
  benchmark::DoNotOptimize(kept.load());
  const double s = seconds_since(t0);
  return s * double(r.dims.z) / slabs;
}

void Blob(benchmark::State& state) {
  const auto& v = views();
  HullOptions o;
  o.resolution = int(state.range(0));
  HullReport report;
  for (auto _ : state) {
    auto hull = carve_visual_hull(v, o);
    if (!hull) {
      state.SkipWithError(hull.message().c_str());
      return;
    }
    report = hull->report;
  }
  const double dense = dense_seconds(report, 8);
  state.counters["seconds"] = report.seconds;
  state.counters["box_seconds"] = report.box_seconds;
  state.counters["carve_seconds"] = report.carve_seconds;
  state.counters["mesh_seconds"] = report.mesh_seconds;
  state.counters["occupied_voxels"] = double(report.occupied_voxels);
  state.counters["triangles"] = double(report.triangles);
  state.counters["voxel_mm"] = report.voxel_size * 1e3;
  state.counters["peak_rss_mb"] = bench::peak_rss_mb();
  state.counters["dense_seconds"] = dense;
  state.counters["speedup"] = report.seconds > 0 ? dense / report.seconds : 0.0;
}

BENCHMARK(Blob)->Arg(256)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
