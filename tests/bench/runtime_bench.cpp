// Runtime throughput: blend_view on a synthetic 1024 x 1024 atlas whose every texel is seen by
// 8 cameras (the target: >= 30 views/s on 2 cores, blend alone), against the baseline
// of a plain memcpy of as many bytes as one blend reads, measured in the same run; and
// render_view at 1280 x 720, reported separately.
//
//   ./runtime_bench                                 all
//   ./runtime_bench --benchmark_filter=Blend        blending only
//
// Counters: views_per_second; blend_bytes_per_second (blend_bytes_read() per view);
// memcpy_bytes_per_second (the baseline); memcpy_ratio = blend / memcpy bandwidth (1 = the blend
// runs at memory-copy speed). Times are wall-clock (the blend is multi-threaded).
// Relief: the same atlas with a height field (bumps and steps, +-0.3 m, about 38 texels):
// the parallax march + fdi blend against fdi on the bare asset, interleaved view by view in the
// same run (counter relief_ratio; the target: <= 1.6), and the march alone.
// Volume: the same plane as a volume asset (one voxel per texel, tests/runtime/runtime_fixtures.h
// volume_of_plane), blended and drawn through the voxel lookup against the atlas asset,
// interleaved view by view (counters blend_ratio = volume views/s over the atlas's, target >= 0.8;
// render_ratio = the volume render's time over the atlas sampler's, target <= 1.5).

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/detail/relief_kernel.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"
#include "runtime/rasterizer.h"
#include "runtime/relief.h"
#include "runtime/runtime_fixtures.h"
#include "runtime/timing.h"
#include "runtime/voxel_index.h"

namespace machtex {
namespace {

constexpr int kAtlas = 1024;
constexpr int kCameras = 8;
constexpr float kPlane = 8.f;  // metres: the proxy is a kPlane x kPlane square at y = 0

std::vector<Camera> capture_cameras() {
  std::vector<Camera> cams;
  for (int i = 0; i < kCameras; ++i) {
    const double a = (-35.0 + 70.0 * i / (kCameras - 1)) * M_PI / 180.0;
    cams.push_back(look_at_camera("cam_" + std::to_string(i), 1024, 768, 60.0,
                                  glm::dvec3(10 * std::sin(a), -10 * std::cos(a), 1.6),
                                  glm::dvec3(0, 0, 0), glm::dvec3(0, 0, 1)));
  }
  return cams;
}

// Every texel valid and seen by all cameras; random sample codes (t_n + t_m within 0..255).
AssetData synthetic_asset(SampleEncoding encoding) {
  AssetData d;
  d.atlas_width = d.atlas_height = kAtlas;
  d.texel_size = kPlane / kAtlas;
  d.encoding = encoding;
  d.cameras = capture_cameras();
  const float h = kPlane / 2;
  d.positions = {{-h, 0, h}, {h, 0, h}, {h, 0, -h}, {-h, 0, -h}};
  d.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  d.indices = {0, 1, 2, 0, 2, 3};
  const size_t texels = size_t(kAtlas) * kAtlas;
  d.texels.resize(texels);
  d.sample_offsets.resize(texels + 1);
  if (encoding == SampleEncoding::srgb8) d.samples8.resize(texels * kCameras);
  else d.samples_half.resize(texels * kCameras);
  int16_t normal[2];
  encode_normal_oct(glm::vec3(0, -1, 0), normal);
  std::mt19937 rng(1);
  for (size_t k = 0; k < texels; ++k) {
    TexelRecord& t = d.texels[k];
    t = TexelRecord{};
    t.texel = uint32_t(k);
    const int i = int(k % kAtlas), j = int(k / kAtlas);
    t.position[0] = -h + kPlane * (i + 0.5f) / kAtlas;
    t.position[1] = 0;
    t.position[2] = h - kPlane * (j + 0.5f) / kAtlas;
    t.normal[0] = normal[0];
    t.normal[1] = normal[1];
    d.sample_offsets[k] = k * kCameras;
    for (int c = 0; c < kCameras; ++c) {
      const uint32_t r = rng();
      if (encoding == SampleEncoding::srgb8) {
        Sample8& s = d.samples8[k * kCameras + c];
        s.camera = uint16_t(c);
        for (int ch = 0; ch < 3; ++ch) {
          s.t_n[ch] = uint8_t(32 + ((r >> (8 * ch)) & 127));
          s.t_m[ch] = int8_t(int((r >> (3 * ch + 20)) & 31) - 16);
        }
        s.weight = uint8_t(128 + (r & 127));
        s.reserved = 0;
      } else {
        SampleHalf& s = d.samples_half[k * kCameras + c];
        s.camera = uint16_t(c);
        s.weight = uint16_t(32768 + (r & 32767));
        for (int ch = 0; ch < 3; ++ch) {
          s.t_n[ch] = float_to_half(0.1f + float((r >> (8 * ch)) & 255) / 400.f);
          s.t_m[ch] = float_to_half(float(int((r >> (3 * ch + 20)) & 31) - 16) / 300.f);
        }
      }
    }
  }
  d.sample_offsets[texels] = texels * kCameras;
  return d;
}

const Asset& asset(SampleEncoding encoding) {
  static std::unique_ptr<Asset> a8, ah;
  auto& slot = encoding == SampleEncoding::srgb8 ? a8 : ah;
  if (!slot) slot = std::make_unique<Asset>(Asset::from_data(synthetic_asset(encoding)));
  return *slot;
}

// The srgb8 asset with heights: a field of smooth bumps and 0.2 m steps (a recess every 2 m),
// within +-0.3 m; the height is along the normal (towards -y, the cameras).
const Asset& relief_asset() {
  static std::unique_ptr<Asset> a;
  if (a) return *a;
  AssetData d = synthetic_asset(SampleEncoding::srgb8);
  d.relief_range = 0.3f;
  d.heights.resize(d.texels.size());
  for (size_t k = 0; k < d.texels.size(); ++k) {
    const float x = d.texels[k].position[0], z = d.texels[k].position[2];
    const float bumps = 0.08f * std::sin(3.f * x) * std::cos(2.f * z);
    const bool recess = std::fmod(x + 8.f, 2.f) < 0.6f && std::fmod(z + 8.f, 2.f) < 1.0f;
    d.heights[k] = std::clamp(bumps - (recess ? 0.2f : 0.f), -0.3f, 0.3f);
  }
  a = std::make_unique<Asset>(Asset::from_data(std::move(d)));
  return *a;
}

// The baseline: a plain copy of `bytes` bytes (warm buffers, best of several), bytes/s.
double memcpy_bytes_per_second(size_t bytes) {
  static size_t measured_bytes = 0;
  static double rate = 0;
  if (measured_bytes == bytes) return rate;
  std::vector<uint8_t> src(bytes, 1), dst(bytes, 0);
  double best = 1e30;
  for (int rep = 0; rep < 8; ++rep) {
    src[size_t(rep) * 4096 % bytes] = uint8_t(rep);
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), bytes);
    benchmark::ClobberMemory();
    best = std::min(best, seconds_since(t0));
  }
  benchmark::DoNotOptimize(dst.data());
  measured_bytes = bytes;
  rate = double(bytes) / best;
  return rate;
}

glm::vec3 viewer_on_path(int64_t frame) {
  const double a = (-30.0 + 60.0 * double(frame % 48) / 47.0) * M_PI / 180.0;
  return glm::vec3(float(9 * std::sin(a)), float(-9 * std::cos(a)), 1.7f);
}

// Args: mode, weighting, threads, encoding, k.
void BM_Blend(benchmark::State& state) {
  const BlendMode mode = BlendMode(state.range(0));
  const Weighting weighting = Weighting(state.range(1));
  const int threads = int(state.range(2));
  const SampleEncoding encoding = state.range(3) ? SampleEncoding::half : SampleEncoding::srgb8;
  const AssetView& a = asset(encoding).view();
  const size_t bytes = blend_bytes_read(a);
  const double copy_rate = memcpy_bytes_per_second(bytes);
  set_runtime_threads(threads);
  BlendOptions o;
  o.mode = mode;
  o.weighting = weighting;
  o.k = state.range(4);
  ViewTexture texture;
  blend_view(a, viewer_on_path(0), o, &texture);  // sizes the output once
  int64_t frame = 0;
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    blend_view(a, viewer_on_path(++frame), o, &texture);
    benchmark::DoNotOptimize(texture.rgb.data());
    seconds += seconds_since(t0);
  }
  set_runtime_threads(0);
  const double views_per_second = double(state.iterations()) / seconds;
  const double blend_rate = views_per_second * double(bytes);
  state.counters["views_per_second"] = views_per_second;
  state.counters["ms_per_view"] = 1e3 / views_per_second;
  state.counters["blend_bytes_per_second"] = benchmark::Counter(blend_rate, benchmark::Counter::kDefaults,
                                                                benchmark::Counter::kIs1024);
  state.counters["memcpy_bytes_per_second"] = benchmark::Counter(copy_rate, benchmark::Counter::kDefaults,
                                                                 benchmark::Counter::kIs1024);
  state.counters["memcpy_ratio"] = blend_rate / copy_rate;
  state.SetLabel(std::string(to_string(encoding)) + " " + to_string(mode) + " " + to_string(weighting) +
                 " k=" + std::to_string(o.k) + ", " + std::to_string(threads) + " thread(s), " + std::to_string(bytes >> 20) + " MiB/view");
}

void blend_args(benchmark::internal::Benchmark* b) {
  for (int mode : {0, 1, 2})
    for (int weighting : {0, 1}) b->Args({mode, weighting, 2, 0, 2});
  b->Args({2, 0, 1, 0, 2});  // fdi, ulr, one thread
  b->Args({2, 0, 2, 1, 2});  // fdi, ulr, half encoding
  b->Args({0, 0, 2, 1, 2});  // nearest, ulr, half encoding
  b->Args({2, 0, 2, 0, 4});  // fdi, ulr, k = 4
}
BENCHMARK(BM_Blend)->Apply(blend_args)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Incremental playback (RankCache): consecutive frames of the same path as BM_Blend, each texel
// ranked again only when its set of k+1 cameras can have changed; the baseline is BM_Blend with
// the same arguments in the same run. Args: mode, k.
void BM_BlendIncremental(benchmark::State& state) {
  const AssetView& a = asset(SampleEncoding::srgb8).view();
  set_runtime_threads(2);
  BlendOptions o;
  o.mode = BlendMode(state.range(0));
  o.k = int(state.range(1));
  ViewTexture texture;
  RankCache ranks;
  int64_t frame = 0;
  blend_view(a, viewer_on_path(frame), o, &texture, glm::vec3(1, 0, 1), nullptr, &ranks);
  double seconds = 0, reused = 0, records = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    blend_view(a, viewer_on_path(++frame), o, &texture, glm::vec3(1, 0, 1), nullptr, &ranks);
    benchmark::DoNotOptimize(texture.rgb.data());
    seconds += seconds_since(t0);
    reused += double(ranks.reused());
    records += double(ranks.reused() + ranks.reranked());
  }
  set_runtime_threads(0);
  state.counters["ms_per_view"] = 1e3 * seconds / double(state.iterations());
  state.counters["reused_share"] = reused / std::max(records, 1.0);
  state.SetLabel(std::string("srgb8 ") + to_string(o.mode) + " ulr k=" + std::to_string(o.k) + ", 2 threads, incremental");
}
BENCHMARK(BM_BlendIncremental)->Args({2, 2})->Args({2, 4})->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Args: threads. Per iteration one view with the march + fdi and the same view with fdi on the bare
// asset (interleaved so both see the same machine load); the reported time is the pair's.
void BM_ReliefBlend(benchmark::State& state) {
  const AssetView& bare = asset(SampleEncoding::srgb8).view();
  const AssetView& rel = relief_asset().view();
  set_runtime_threads(int(state.range(0)));
  BlendOptions o;
  o.mode = BlendMode::fdi;
  const ReliefField field(rel);
  ReliefRemap remap;
  ViewTexture texture;
  blend_view(bare, viewer_on_path(0), o, &texture);
  int64_t frame = 0;
  double relief_s = 0, march_s = 0, bare_s = 0;
  size_t moved = 0;
  for (auto _ : state) {
    const glm::vec3 eye = viewer_on_path(++frame);
    auto t0 = std::chrono::steady_clock::now();
    march_relief(field, eye, ReliefOptions{}, &remap);
    const auto t1 = std::chrono::steady_clock::now();
    blend_view(rel, eye, o, &texture, glm::vec3(1, 0, 1), &remap);
    benchmark::DoNotOptimize(texture.rgb.data());
    const auto t2 = std::chrono::steady_clock::now();
    blend_view(bare, eye, o, &texture);
    benchmark::DoNotOptimize(texture.rgb.data());
    const auto t3 = std::chrono::steady_clock::now();
    march_s += std::chrono::duration<double>(t1 - t0).count();
    relief_s += std::chrono::duration<double>(t2 - t0).count();
    bare_s += std::chrono::duration<double>(t3 - t2).count();
    moved += remap.moved;
  }
  set_runtime_threads(0);
  const double n = double(std::max<int64_t>(1, state.iterations()));
  state.counters["relief_ms"] = 1e3 * relief_s / n;
  state.counters["march_ms"] = 1e3 * march_s / n;
  state.counters["fdi_ms"] = 1e3 * bare_s / n;
  state.counters["relief_ratio"] = bare_s > 0 ? relief_s / bare_s : 0.0;
  state.counters["moved_share"] = double(moved) / n / double(rel.texels.size);
  state.SetLabel("srgb8 fdi ulr k=2 with the march (" + std::string(detail::relief_kernel_name()) + ") vs without, " +
                 std::to_string(state.range(0)) + " thread(s)");
}
BENCHMARK(BM_ReliefBlend)->Arg(2)->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The march alone, the AVX-512 kernel against the scalar march it repeats bit for bit (the
// baseline, same run). Args: kernel (0 scalar, 1 best), threads.
void BM_ReliefMarch(benchmark::State& state) {
  const AssetView& rel = relief_asset().view();
  detail::set_relief_kernel(state.range(0) ? detail::ReliefKernel::best : detail::ReliefKernel::scalar);
  set_runtime_threads(int(state.range(1)));
  const ReliefField field(rel);
  ReliefRemap remap;
  int64_t frame = 0;
  for (auto _ : state) {
    march_relief(field, viewer_on_path(++frame), ReliefOptions{}, &remap);
    benchmark::DoNotOptimize(remap.source.data());
  }
  set_runtime_threads(0);
  state.counters["records_per_second"] =
      benchmark::Counter(double(field.active_count()) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(detail::relief_kernel_name()) + " kernel, " + std::to_string(state.range(1)) + " thread(s)");
  detail::set_relief_kernel(detail::ReliefKernel::best);
}
BENCHMARK(BM_ReliefMarch)->Args({0, 2})->Args({1, 2})->Args({0, 1})->Args({1, 1})->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_Memcpy(benchmark::State& state) {
  const size_t bytes = blend_bytes_read(asset(SampleEncoding::srgb8).view());
  std::vector<uint8_t> src(bytes, 1), dst(bytes, 0);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), bytes);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
  state.SetLabel("as many bytes as one srgb8 blend reads");
}
BENCHMARK(BM_Memcpy)->UseRealTime()->Unit(benchmark::kMillisecond);

// Args: threads. The proxy fills most of a 1280 x 720 frame, textured from a blended view.
void BM_Render(benchmark::State& state) {
  const AssetView& a = asset(SampleEncoding::srgb8).view();
  BlendOptions o;
  ViewTexture texture;
  blend_view(a, viewer_on_path(10), o, &texture);
  const Camera view = look_at_camera("view", 1280, 720, 50.0, glm::dvec3(viewer_on_path(10)),
                                     glm::dvec3(0, 0, 0), glm::dvec3(0, 0, 1));
  set_runtime_threads(int(state.range(0)));
  Frame frame;
  render_view(mesh_view(a), texture, view, RenderOptions{}, &frame);
  for (auto _ : state) {
    render_view(mesh_view(a), texture, view, RenderOptions{}, &frame);
    benchmark::DoNotOptimize(frame.color.pixels.data());
  }
  set_runtime_threads(0);
  size_t drawn = 0;
  for (uint8_t p : frame.proxy) drawn += p;
  state.counters["proxy_fraction"] = double(drawn) / double(frame.proxy.size());
  state.SetLabel("1280x720, " + std::to_string(state.range(0)) + " thread(s)");
}
BENCHMARK(BM_Render)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The atlas asset and its volume twin, interleaved view by view: fdi ulr k = 2 blends, then each
// texture drawn at 1280 x 720 on the plane (the atlas sampler against the voxel lookup).
void BM_VolumeAgainstAtlas(benchmark::State& state) {
  static const Asset volume = Asset::from_data(test::volume_of_plane(synthetic_asset(SampleEncoding::srgb8)));
  const AssetView &a = asset(SampleEncoding::srgb8).view(), &v = volume.view();
  const VoxelIndex index(v.voxel_bricks);
  BlendOptions o;
  ViewTexture ta, tv;
  Frame fa, fv;
  double blend_a = 0, blend_v = 0, render_a = 0, render_v = 0;
  int64_t frame = 0;
  for (auto _ : state) {
    const glm::vec3 eye = viewer_on_path(frame++);
    const Camera view = look_at_camera("view", 1280, 720, 50.0, glm::dvec3(eye), glm::dvec3(0), glm::dvec3(0, 0, 1));
    auto t0 = std::chrono::steady_clock::now();
    blend_view(a, eye, o, &ta);
    blend_a += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    blend_view(v, eye, o, &tv);
    blend_v += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    render_view(mesh_view(a), ta, view, RenderOptions{}, &fa);
    render_a += seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    render_volume_view(mesh_view(v), tv, index, v.voxel_grid, view, RenderOptions{}, &fv);
    render_v += seconds_since(t0);
    benchmark::DoNotOptimize(fv.color.pixels.data());
  }
  const double n = double(std::max<int64_t>(frame, 1));
  state.counters["atlas_blend_ms"] = 1e3 * blend_a / n;
  state.counters["volume_blend_ms"] = 1e3 * blend_v / n;
  state.counters["blend_ratio"] = blend_v > 0 ? blend_a / blend_v : 0.0;
  state.counters["atlas_render_ms"] = 1e3 * render_a / n;
  state.counters["volume_render_ms"] = 1e3 * render_v / n;
  state.counters["render_ratio"] = render_a > 0 ? render_v / render_a : 0.0;
  state.SetLabel("1024^2 texels = voxels x 8 cameras, fdi ulr k=2, 1280x720");
}
BENCHMARK(BM_VolumeAgainstAtlas)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(3.0);

// A whole view through the playback object: blend + render.
void BM_Playback(benchmark::State& state) {
  const AssetView& a = asset(SampleEncoding::srgb8).view();
  PlaybackOptions options;
  Playback playback(a, options);
  int64_t frame = 0;
  for (auto _ : state) {
    const glm::vec3 eye = viewer_on_path(frame++);
    const Camera view = look_at_camera("view", 1280, 720, 50.0, glm::dvec3(eye), glm::dvec3(0),
                                       glm::dvec3(0, 0, 1));
    benchmark::DoNotOptimize(playback.render(view).color.pixels.data());
  }
  state.counters["views_per_second"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel("fdi ulr k=2, 1024^2 atlas x 8 cameras, 1280x720");
}
BENCHMARK(BM_Playback)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
