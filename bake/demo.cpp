#include "bake/demo.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numeric>
#include <optional>

#include <nlohmann/json.hpp>

#include "bake/capture.h"
#include "bake/crossfade.h"
#include "bake/image_io.h"
#include "bake/metrics.h"
#include "bake/pipeline.h"
#include "bake/plot.h"
#include "geometry/obj_io.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"

namespace machtex {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

inline float texel_luma_srgb(const float* rgb) {
  return luma709(linear_to_srgb_fast(rgb[0]), linear_to_srgb_fast(rgb[1]), linear_to_srgb_fast(rgb[2]));
}

// A configuration played along the path.
struct Run {
  std::string key;         // "nearest", "linear", "fdi", "fdi@0.1", ...
  BlendOptions blend;
  std::unique_ptr<Playback> playback;
  PoppingMeter popping;
  std::vector<double> mach, spurious, missing, f1, fidelity, psnr_v, ssim_v;
};

json run_json(const Run& r) {
  const Popping p = r.popping.result();
  return json{{"mode", to_string(r.blend.mode)},
              {"weights", to_string(r.blend.weighting)},
              {"k", r.blend.k},
              {"fdi_width", r.blend.fdi_width},
              {"mach_bands_mean", mean(r.mach)},
              {"spurious_mach_bands_mean", mean(r.spurious)},
              {"missing_mach_bands_mean", mean(r.missing)},
              {"mach_f1_mean", mean(r.f1)},
              {"edge_fidelity_mean", mean(r.fidelity)},
              {"psnr_mean", mean(r.psnr_v)},
              {"ssim_mean", mean(r.ssim_v)},
              {"popping", p.percentile_95},
              {"popping_mean", p.mean},
              {"per_frame", {{"mach_bands", r.mach}, {"spurious", r.spurious}, {"mach_f1", r.f1},
                             {"psnr", r.psnr_v}, {"ssim", r.ssim_v}, {"popping", p.fractions}}}};
}

Image difference_image(const Image& a, const Image& b, const std::vector<uint8_t>& mask, float gain) {
  Image d(a.width, a.height, 3);
  for (size_t i = 0; i < a.pixel_count(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    for (int c = 0; c < 3; ++c)
      d.pixels[i * 3 + c] = std::min(1.f, gain * std::abs(linear_to_srgb(std::clamp(a.pixels[i * 3 + c], 0.f, 1.f)) -
                                                          linear_to_srgb(std::clamp(b.pixels[i * 3 + c], 0.f, 1.f))));
  }
  return d;
}

Image texture_image(const ViewTexture& t) {
  Image img(t.width, t.height, 3);
  img.pixels = t.rgb;
  return img;
}

// Pinhole copy (the runtime renders undistorted views).
std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Copy bandwidth on `bytes` bytes, with the runtime's threads (the blend's own parallelism).
double memcpy_bytes_per_second(size_t bytes) {
  bytes = std::max<size_t>(bytes, 1 << 20);
  std::vector<uint8_t> src(bytes, 1), dst(bytes, 0);
  const size_t chunk = 1 << 20;
  double best = 0;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = Clock::now();
    parallel_for(bytes, chunk, [&](size_t b, size_t e) { std::memcpy(dst.data() + b, src.data() + b, e - b); });
    const double s = since(t0);
    if (s > 0) best = std::max(best, double(bytes) / s);
  }
  if (dst[bytes / 2] != 1) return 0;  // keeps the copy observable
  return best;
}

struct Bake {
  PipelineReport report;
  std::optional<Asset> asset;
  Atlas atlas;
  std::optional<RayScene> scene;
  size_t file_bytes = 0;
};

Result<Bake> bake_capture(const Capture& cap, const std::string& asset_path, const ProgressFn& progress) {
  Bake b;
  PipelineOptions po;
  auto data = bake_pipeline(cap.scene.proxy, cap.photo_cameras, cap.photos, po, progress, &b.report,
                            &b.atlas, &b.scene);
  if (!data) return data.status();
  Status s = write_asset(asset_path, *data);
  if (!s) return s;
  auto asset = Asset::read(asset_path);  // play back what a runtime would load
  if (!asset) return asset.status();
  b.file_bytes = asset->file_bytes();
  b.asset.emplace(std::move(*asset));
  return b;
}

}  // namespace

Result<DemoResult> run_demo(const DemoOptions& o, const ProgressFn& progress) {
  const auto t_start = Clock::now();
  const std::string dir = o.out_dir;
  MACHTEX_RETURN_IF_ERROR(make_directories(dir));
  MACHTEX_RETURN_IF_ERROR(make_directories(join_path(dir, "images")));
  json report;

  // 1. Capture.
  CaptureOptions co;
  co.scene = o.scene;
  if (o.quick) {
    co.photo_count = 6;
    co.photo_width = 320;
    co.photo_height = 240;
    co.frame_count = 12;
    co.frame_width = 320;
    co.frame_height = 180;
  }
  auto t0 = Clock::now();
  auto cap = capture_scene(co, progress);
  if (!cap) return cap.status();
  const double capture_seconds = since(t0);
  MACHTEX_RETURN_IF_ERROR(write_capture(*cap, join_path(dir, "capture")));
  report["scene"] = {{"name", cap->scene.name},
                     {"photos", cap->photos.size()},
                     {"photo_size", {co.photo_width, co.photo_height}},
                     {"proxy", "plane " + fmt("%.0f", cap->scene.dimensions.max_x - cap->scene.dimensions.min_x) +
                                   " m x " + fmt("%.0f", cap->scene.dimensions.max_z - cap->scene.dimensions.min_z) + " m"},
                     {"frames", cap->path_cameras.size()},
                     {"frame_size", {co.frame_width, co.frame_height}},
                     {"capture_seconds", capture_seconds},
                     {"capture_rays", cap->stats.rays()}};

  // 2. Bake.
  auto bake = bake_capture(*cap, join_path(dir, "facade.mtex"), progress);
  if (!bake) return bake.status();
  const AssetView& asset = bake->asset->view();
  const PipelineReport& br = bake->report;
  report["atlas"] = {{"width", br.atlas_width}, {"height", br.atlas_height}, {"valid_texels", br.valid_texels},
                     {"texel_size", br.texel_size}, {"unseen_texels", br.stats.unseen_texels}};
  // Raw Embree on the same rays, in the same run.
  OcclusionRays rays = collect_occlusion_rays(bake->atlas, cap->photo_cameras, *bake->scene, BakeOptions{}, 16u << 20);
  const double raw1 = raw_occlusion_rays_per_second(*bake->scene, rays, false);
  const double raw16 = raw_occlusion_rays_per_second(*bake->scene, rays, true);
  rays = OcclusionRays{};
  const double rays_per_second = br.stats.sampling_seconds > 0 ? br.stats.rays / br.stats.sampling_seconds : 0;
  const size_t samples = br.stats.visible_samples;
  report["bake"] = {{"seconds", br.total_seconds},
                    {"split_seconds", br.stats.split_seconds},
                    {"sampling_seconds", br.stats.sampling_seconds},
                    {"visible_samples", samples},
                    {"rays", br.stats.rays},
                    {"rays_per_second", rays_per_second},
                    {"raw_embree_rays_per_second", raw1},
                    {"raw_embree_packet_rays_per_second", raw16},
                    {"asset_bytes", bake->file_bytes},
                    {"bytes_per_sample_budget", samples ? (double(bake->file_bytes) - 32.0 * double(br.valid_texels)) / double(samples) : 0.0}};

  // 3. Cross-fade (the paper's Figure 5).
  CrossfadeOptions xo;
  xo.fdi_width = o.fdi_width;
  auto xf = crossfade(asset, xo);
  if (!xf) return xf.status();
  report["crossfade"] = {{"alpha", xf->alpha}, {"linear", xf->linear}, {"fdi", xf->fdi},
                         {"cameras", {asset.cameras[size_t(xf->camera_a)].name, asset.cameras[size_t(xf->camera_b)].name}},
                         {"fdi_width", o.fdi_width}, {"common_texels", xf->common_texels}};
  {
    PlotSpec ps;
    ps.title = "Cross-fade of two photos in texture space (paper Fig. 5)";
    ps.x_label = "alpha";
    ps.y_label = "Mach band pixels";
    ps.series = {{"linear", xf->alpha, xf->linear, "", true, true, {}},
                 {"fdi (W " + fmt("%.2g", o.fdi_width) + ")", xf->alpha, xf->fdi, "", true, true, {}}};
    MACHTEX_RETURN_IF_ERROR(write_svg_plot(join_path(dir, "crossfade.svg"), ps));
    if (o.write_images) {
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/crossfade_linear_half.png"), xf->linear_half));
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/crossfade_fdi_half.png"), xf->fdi_half));
    }
  }

  // 4. The path, in every configuration.
  std::vector<Run> runs;
  auto add_run = [&](const std::string& key, BlendMode mode, Weighting w, float width) {
    Run r;
    r.key = key;
    r.blend.mode = mode;
    r.blend.weighting = w;
    r.blend.k = o.k;
    r.blend.fdi_width = width;
    PlaybackOptions po;
    po.blend = r.blend;
    r.playback = std::make_unique<Playback>(asset, po);
    runs.push_back(std::move(r));
  };
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    const std::string suffix = w == Weighting::ulr ? "" : "/angular";
    add_run("nearest" + suffix, BlendMode::nearest, w, o.fdi_width);
    add_run("linear" + suffix, BlendMode::linear, w, o.fdi_width);
    add_run("fdi" + suffix, BlendMode::fdi, w, o.fdi_width);
    for (float width : o.width_sweep)
      if (width != o.fdi_width) add_run("fdi@" + fmt("%g", width) + suffix, BlendMode::fdi, w, width);
  }
  const size_t frames = cap->path_cameras.size();
  const MachBandOptions mo;
  std::vector<float> texel_luma;
  std::vector<uint8_t> texel_seen;
  const std::vector<size_t> image_frames = {0, frames / 2, frames ? frames - 1 : 0};
  t0 = Clock::now();
  for (size_t f = 0; f < frames; ++f) {
    const Camera& cam = cap->path_cameras[f];
    const Image& truth = cap->path_frames[f];
    std::optional<TruthFrame> prepared;
    for (Run& r : runs) {
      const Frame& fr = r.playback->render(cam);
      // The coverage mask depends on the geometry and on which texels are seen, not on the mode:
      // the truth is prepared once per frame unless a run's mask differs.
      if (!prepared || fr.coverage != prepared->mask) prepared = prepare_truth_frame(truth, fr.coverage, mo);
      const FrameMetrics m = measure_frame(fr.color, *prepared, mo);
      r.mach.push_back(double(m.mach.count));
      r.spurious.push_back(double(m.mach.spurious));
      r.missing.push_back(double(m.mach.missing));
      r.f1.push_back(m.mach.f1);
      r.fidelity.push_back(m.mach.edge_fidelity);
      r.psnr_v.push_back(std::min(99.0, m.psnr));
      r.ssim_v.push_back(m.ssim);
      const ViewTexture& tex = r.playback->texture();
      const size_t nt = size_t(tex.width) * tex.height;
      texel_luma.resize(nt);
      texel_seen.resize(nt);
      parallel_for(nt, 1 << 16, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) {
          texel_seen[i] = tex.state[i] == ViewTexture::kSeen;
          texel_luma[i] = texel_seen[i] ? texel_luma_srgb(&tex.rgb[3 * i]) : 0.f;
        }
      });
      r.popping.add_view(texel_luma, texel_seen);
      const bool main_mode = r.key == "nearest" || r.key == "linear" || r.key == "fdi";
      if (o.write_images && main_mode && std::find(image_frames.begin(), image_frames.end(), f) != image_frames.end()) {
        const std::string base = join_path(dir, "images/" + cam.name + "_" + r.key);
        MACHTEX_RETURN_IF_ERROR(write_image_linear(base + ".png", fr.color));
        MACHTEX_RETURN_IF_ERROR(write_image_linear(base + "_diff.png", difference_image(fr.color, truth, fr.coverage, 4.f)));
        if (r.key == "fdi" && f == frames / 2)
          MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/" + cam.name + "_fdi_texture.png"), texture_image(tex)));
      }
    }
    if (o.write_images && std::find(image_frames.begin(), image_frames.end(), f) != image_frames.end())
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/" + cam.name + "_truth.png"), truth));
    if (progress && !progress("path", float(f + 1) / float(frames))) return Status::error("demo: cancelled");
  }
  const double path_seconds = since(t0);

  auto find_run = [&](const std::string& key) -> const Run& {
    for (const Run& r : runs)
      if (r.key == key) return r;
    return runs.front();
  };
  json modes, modes_angular;
  for (const char* m : {"nearest", "linear", "fdi"}) {
    modes[m] = run_json(find_run(m));
    modes_angular[m] = run_json(find_run(std::string(m) + "/angular"));
  }
  report["path"] = {{"frames", frames}, {"weights", "ulr"}, {"k", o.k}, {"fdi_width", o.fdi_width},
                    {"modes", modes}, {"seconds", path_seconds}};
  report["path_angular"] = {{"frames", frames}, {"weights", "angular"}, {"k", o.k}, {"fdi_width", o.fdi_width},
                            {"modes", modes_angular}};
  json sweep;
  PlotSpec sweep_plot;
  sweep_plot.title = "fdi width sweep: ghosting vs popping (Mach band F1 against popping)";
  sweep_plot.x_label = "popping (95th percentile of the changed-texel fraction)";
  sweep_plot.y_label = "Mach band F1 (mean over frames)";
  sweep_plot.y_from_zero = false;
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    const std::string suffix = w == Weighting::ulr ? "" : "/angular";
    json entries = json::array();
    PlotSeries series;
    series.label = std::string("fdi, ") + to_string(w);
    series.markers = true;
    for (float width : o.width_sweep) {
      const Run& r = find_run(width == o.fdi_width ? "fdi" + suffix : "fdi@" + fmt("%g", width) + suffix);
      json e = run_json(r);
      e.erase("per_frame");
      entries.push_back(e);
      series.x.push_back(r.popping.result().percentile_95);
      series.y.push_back(mean(r.f1));
      series.point_labels.push_back("W " + fmt("%g", width));
    }
    sweep[to_string(w)] = entries;
    sweep_plot.series.push_back(series);
    for (const char* m : {"nearest", "linear"}) {
      const Run& r = find_run(m + suffix);
      PlotSeries s;
      s.label = std::string(m) + ", " + to_string(w);
      s.lines = false;
      s.markers = true;
      s.x = {r.popping.result().percentile_95};
      s.y = {mean(r.f1)};
      s.point_labels = {m};
      sweep_plot.series.push_back(s);
    }
  }
  report["fdi_width_sweep"] = sweep;
  MACHTEX_RETURN_IF_ERROR(write_svg_plot(join_path(dir, "fdi_width_sweep.svg"), sweep_plot));
  {
    PlotSpec ps;
    ps.title = "Spurious Mach band pixels along the path (ulr weights)";
    ps.x_label = "frame";
    ps.y_label = "spurious Mach band pixels";
    for (const char* m : {"nearest", "linear", "fdi"}) {
      const Run& r = find_run(m);
      PlotSeries s;
      s.label = m;
      s.x.resize(r.spurious.size());
      std::iota(s.x.begin(), s.x.end(), 0.0);
      s.y = r.spurious;
      ps.series.push_back(s);
    }
    MACHTEX_RETURN_IF_ERROR(write_svg_plot(join_path(dir, "path_spurious.svg"), ps));
  }

  // 5. Runtime throughput: the blend alone, default configuration, along the path.
  {
    PlaybackOptions po;
    po.blend = find_run("fdi").blend;
    Playback pb(asset, po);
    pb.blend(cap->path_cameras.front());  // warm up buffers
    const size_t views = std::max<size_t>(frames, 24);
    t0 = Clock::now();
    for (size_t i = 0; i < views; ++i) pb.blend(cap->path_cameras[i % frames]);
    const double blend_s = since(t0) / double(views);
    t0 = Clock::now();
    for (size_t i = 0; i < frames; ++i) pb.render(cap->path_cameras[i]);
    const double render_s = since(t0) / double(frames) - blend_s;
    const size_t bytes = blend_bytes_read(asset);
    report["runtime"] = {{"atlas_texels", asset.texels.size},
                         {"atlas_size", {asset.atlas_width, asset.atlas_height}},
                         {"cameras", asset.cameras.size()},
                         {"views_per_second", blend_s > 0 ? 1.0 / blend_s : 0.0},
                         {"blend_ms", 1e3 * blend_s},
                         {"render_ms", 1e3 * std::max(0.0, render_s)},
                         {"blend_bytes", bytes},
                         {"blend_bytes_per_second", blend_s > 0 ? double(bytes) / blend_s : 0.0},
                         {"memcpy_bytes_per_second", memcpy_bytes_per_second(bytes)},
                         {"threads", runtime_threads()}};
  }

  // 6. Correctness: the flat scene's capture cameras rendered from its asset.
  {
    CaptureOptions fo = co;
    fo.scene = SceneKind::flat;
    fo.frame_count = 0;
    auto flat = capture_scene(fo, progress);
    if (!flat) return flat.status();
    auto flat_bake = bake_capture(*flat, join_path(dir, "flat.mtex"), progress);
    if (!flat_bake) return flat_bake.status();
    json per_view = json::array();
    double worst = 1e300;
    PlaybackOptions po;
    po.blend.k = o.k;
    po.blend.fdi_width = o.fdi_width;
    for (size_t i = 0; i < flat->photo_cameras.size(); ++i) {
      const Frame fr = render_single_view(flat_bake->asset->view(), flat->photo_cameras[i], po);
      const double p = std::min(99.0, psnr(fr.color, flat->photos[i], fr.coverage));
      worst = std::min(worst, p);
      per_view.push_back({{"camera", flat->photo_cameras[i].name}, {"psnr", p}});
      if (o.write_images && i == 0) {
        MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/flat_" + flat->photo_cameras[i].name + "_render.png"), fr.color));
        MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/flat_" + flat->photo_cameras[i].name + "_photo.png"), flat->photos[i]));
      }
    }
    report["capture_views"] = {{"scene", "flat"}, {"mode", "fdi"}, {"weights", "ulr"}, {"psnr_min", worst}, {"views", per_view}};
  }

  const double total = since(t_start);
  report["seconds"] = total;
  report["quick"] = o.quick;
  DemoResult result;
  result.report_path = join_path(dir, "report.json");
  result.seconds = total;
  MACHTEX_RETURN_IF_ERROR(write_file_atomically(result.report_path, report.dump(2) + "\n"));

  // The table.
  std::string t;
  char line[256];
  std::snprintf(line, sizeof line, "machtex demo: %s, %zu photos %dx%d, %zu frames %dx%d, atlas %dx%d (%zu texels)\n",
                cap->scene.name.c_str(), cap->photos.size(), co.photo_width, co.photo_height, frames, co.frame_width,
                co.frame_height, br.atlas_width, br.atlas_height, br.valid_texels);
  t += line;
  std::snprintf(line, sizeof line, "bake: %.2f s, %.1f M rays/s (raw Embree %.1f M/s single, %.1f M/s packets), %.1f MB\n",
                br.total_seconds, rays_per_second / 1e6, raw1 / 1e6, raw16 / 1e6, bake->file_bytes / 1e6);
  t += line;
  for (const char* weights : {"ulr", "angular"}) {
    std::snprintf(line, sizeof line, "\n%-22s %8s %9s %7s %8s %7s %7s %8s\n", (std::string("path, ") + weights + " weights").c_str(),
                  "mach", "spurious", "F1", "fidelity", "PSNR", "SSIM", "popping");
    t += line;
    for (const char* m : {"nearest", "linear", "fdi"}) {
      const Run& r = find_run(std::string(m) + (std::string(weights) == "ulr" ? "" : "/angular"));
      std::snprintf(line, sizeof line, "%-22s %8.0f %9.0f %7.3f %8.3f %7.2f %7.4f %8.4f\n", m, mean(r.mach), mean(r.spurious),
                    mean(r.f1), mean(r.fidelity), mean(r.psnr_v), mean(r.ssim_v), r.popping.result().percentile_95);
      t += line;
    }
  }
  t += "\nfdi width sweep (ulr): ";
  for (float width : o.width_sweep) {
    const Run& r = find_run(width == o.fdi_width ? "fdi" : "fdi@" + fmt("%g", width));
    std::snprintf(line, sizeof line, "W %g: F1 %.3f pop %.4f; ", width, mean(r.f1), r.popping.result().percentile_95);
    t += line;
  }
  t += "\n";
  const json& rt = report["runtime"];
  std::snprintf(line, sizeof line, "runtime: %.1f views/s blend (%.1f ms), render %.1f ms; blend %.2f GB/s vs memcpy %.2f GB/s\n",
                rt["views_per_second"].get<double>(), rt["blend_ms"].get<double>(), rt["render_ms"].get<double>(),
                rt["blend_bytes_per_second"].get<double>() / 1e9, rt["memcpy_bytes_per_second"].get<double>() / 1e9);
  t += line;
  std::snprintf(line, sizeof line, "flat scene capture views: min PSNR %.2f dB\n", report["capture_views"]["psnr_min"].get<double>());
  t += line;
  std::snprintf(line, sizeof line, "total %.1f s; report %s\n", total, result.report_path.c_str());
  t += line;
  result.table = t;
  return result;
}

}  // namespace machtex
