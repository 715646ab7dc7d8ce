// Speed of the per-frame metrics (1280x720, the demo's frame size) and of the frequency split of
// a 1024x768 photo (the capture's photo size). Baseline in the same run: a plain copy of the
// frame's linear RGB floats (memory bandwidth), and the exact srgb_luma the fast one replaces.
//   build-*/tests/bench/filters_bench --benchmark_min_time=0.5

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <random>

#include "bake/eval/metrics.h"
#include "bake/frequency_split.h"
#include "bake/image_filters.h"

namespace machtex {
namespace {

// A frame with strong edges (rectangles), smooth shading and a little noise.
Image test_frame(int w, int h, uint32_t seed, float shift = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.004f);
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float v = 0.2f + 0.3f * float(x) / w;
      const float xs = x + shift;
      if ((int(xs) / 80 + y / 60) % 3 == 0) v = 0.75f;
      if (int(xs) % 160 < 6) v = 0.05f;
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = std::clamp(v * (0.8f + 0.1f * c) + noise(rng), 0.f, 1.f);
    }
  return img;
}

std::vector<uint8_t> coverage(int w, int h) {
  std::vector<uint8_t> m(size_t(w) * h, 0);
  for (int y = h / 10; y < h - h / 10; ++y)
    for (int x = w / 12; x < w - w / 12; ++x) m[size_t(y) * w + x] = 1;
  return m;
}

void BM_CopyFrameBaseline(benchmark::State& state) {
  const Image a = test_frame(1280, 720, 1);
  Image b(1280, 720, 3);
  for (auto _ : state) {
    std::memcpy(b.pixels.data(), a.pixels.data(), a.pixels.size() * sizeof(float));
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(a.pixels.size() * sizeof(float)));
}
BENCHMARK(BM_CopyFrameBaseline)->Unit(benchmark::kMillisecond);

void BM_SrgbLumaExact(benchmark::State& state) {
  const Image a = test_frame(1280, 720, 1);
  for (auto _ : state) benchmark::DoNotOptimize(srgb_luma(a));
}
BENCHMARK(BM_SrgbLumaExact)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_SrgbLumaFast(benchmark::State& state) {
  const Image a = test_frame(1280, 720, 1);
  for (auto _ : state) benchmark::DoNotOptimize(fast_srgb_luma(a));
}
BENCHMARK(BM_SrgbLumaFast)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_MachBands(benchmark::State& state) {
  const Image luma = fast_srgb_luma(test_frame(1280, 720, 1));
  const auto mask = coverage(1280, 720);
  for (auto _ : state) benchmark::DoNotOptimize(mach_bands(luma, mask));
}
BENCHMARK(BM_MachBands)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_CompareMachBands(benchmark::State& state) {
  const auto mask = coverage(1280, 720);
  const MachBands a = mach_bands(fast_srgb_luma(test_frame(1280, 720, 1)), mask);
  const MachBands b = mach_bands(fast_srgb_luma(test_frame(1280, 720, 2, 3.f)), mask);
  for (auto _ : state) benchmark::DoNotOptimize(compare_mach_bands(a, b));
}
BENCHMARK(BM_CompareMachBands)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_Ssim(benchmark::State& state) {
  const Image a = fast_srgb_luma(test_frame(1280, 720, 1));
  const Image b = fast_srgb_luma(test_frame(1280, 720, 2, 3.f));
  const auto mask = erode(coverage(1280, 720), 1280, 720, 6);
  for (auto _ : state) benchmark::DoNotOptimize(ssim(a, b, mask));
}
BENCHMARK(BM_Ssim)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_Psnr(benchmark::State& state) {
  const Image a = test_frame(1280, 720, 1), b = test_frame(1280, 720, 2, 3.f);
  const auto mask = coverage(1280, 720);
  for (auto _ : state) benchmark::DoNotOptimize(psnr(a, b, mask));
}
BENCHMARK(BM_Psnr)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Everything the demo computes per frame through the separate entry points: luma of render and
// truth, both Mach band maps, their comparison, SSIM and PSNR.
void BM_FrameMetricsSeparate(benchmark::State& state) {
  const Image render = test_frame(1280, 720, 1), truth = test_frame(1280, 720, 2, 3.f);
  const auto mask = coverage(1280, 720);
  for (auto _ : state) {
    const Image lr = fast_srgb_luma(render), lt = fast_srgb_luma(truth);
    const MachBands mr = mach_bands(lr, mask), mt = mach_bands(lt, mask);
    benchmark::DoNotOptimize(compare_mach_bands(mr, mt));
    benchmark::DoNotOptimize(ssim(lr, lt, mr.eroded));
    benchmark::DoNotOptimize(psnr(render, truth, mask));
  }
}
BENCHMARK(BM_FrameMetricsSeparate)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// The same through prepare_truth_frame + measure_frame, the truth prepared for every frame.
void BM_FrameMetrics(benchmark::State& state) {
  const Image render = test_frame(1280, 720, 1), truth = test_frame(1280, 720, 2, 3.f);
  const auto mask = coverage(1280, 720);
  for (auto _ : state) {
    const TruthFrame t = prepare_truth_frame(truth, mask);
    benchmark::DoNotOptimize(measure_frame(render, t));
  }
}
BENCHMARK(BM_FrameMetrics)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// One more mode measured against an already prepared truth frame (the demo measures several
// modes and widths per path frame).
void BM_FrameMetricsTruthReused(benchmark::State& state) {
  const Image render = test_frame(1280, 720, 1), truth = test_frame(1280, 720, 2, 3.f);
  const TruthFrame t = prepare_truth_frame(truth, coverage(1280, 720));
  for (auto _ : state) benchmark::DoNotOptimize(measure_frame(render, t));
}
BENCHMARK(BM_FrameMetricsTruthReused)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_FrequencySplit(benchmark::State& state) {
  const Image photo = test_frame(1024, 768, 3);
  for (auto _ : state) benchmark::DoNotOptimize(frequency_split(photo));
}
BENCHMARK(BM_FrequencySplit)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_GaussianBlurRgb(benchmark::State& state) {
  const Image photo = test_frame(1024, 768, 3);
  for (auto _ : state) benchmark::DoNotOptimize(gaussian_blur(photo, 4.5f));
}
BENCHMARK(BM_GaussianBlurRgb)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_DistanceTransform(benchmark::State& state) {
  std::vector<uint8_t> seeds(1024 * 768, 0);
  std::mt19937 rng(4);
  for (auto& s : seeds) s = rng() % 50 == 0;
  for (auto _ : state) benchmark::DoNotOptimize(distance_transform(seeds, 1024, 768));
}
BENCHMARK(BM_DistanceTransform)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
}  // namespace machtex

BENCHMARK_MAIN();
