#include "bake/eval/demo.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <numeric>
#include <optional>

#include <nlohmann/json.hpp>

#include "bake/eval/crossfade.h"
#include "bake/eval/metrics.h"
#include "bake/eval/plot.h"
#include "bake/image_filters.h"
#include "bake/pipeline.h"
#include "bake/synth/capture.h"
#include "geometry/obj_io.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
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
  std::string key;         // "nearest", "linear", "fdi", "fdi@0.1", "fdi+smooth", ...
  PlaybackOptions options;
  std::unique_ptr<Playback> playback;
  PoppingMeter popping;
  std::vector<double> mach, spurious, missing, f1, fidelity, psnr_v, ssim_v, transition_spurious;
};

// The modes of the main table, in order; strategies are played with the playback object's
// temporal coherence (their "/stateless" runs without it).
const char* const kPathModes[] = {"nearest", "linear", "fdi", "fdi-paper", "fdi+smooth", "fdi+cut"};
const char* const kStrategyModes[] = {"fdi+smooth", "fdi+cut"};

json run_json(const Run& r) {
  const Popping p = r.popping.result();
  const BlendOptions& blend = r.options.blend;
  const bool strategy = r.options.seams.strategy != SeamStrategy::none;
  return json{{"mode", mode_name(r.options)},
              {"weights", to_string(blend.weighting)},
              {"k", blend.k},
              {"fdi_width", blend.fdi_width},
              {"seams", to_string(r.options.seams.strategy)},
              {"t_n_cameras", strategy ? r.options.seams.t_n_cameras : blend.k},
              {"temporal", strategy && r.options.temporal.enabled},
              {"transition_spurious_mean", mean(r.transition_spurious)},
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
                             {"transition_spurious", r.transition_spurious},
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

// Pixels within `radius` px of a t_m transition line: a line texel is a seen texel whose t_m
// camera differs from that of a seen 4-neighbour in the atlas (the façade's proxy is one chart;
// across chart borders atlas neighbours are not surface neighbours, and none is counted). The
// lines are drawn through the rasteriser into the frame, so the region follows the render.
struct TransitionScratch {
  ViewTexture lines;
  Frame frame;
};
std::vector<uint8_t> transition_region(const MeshView& mesh, const ViewTexture& tex, const Camera& camera, int radius,
                                       TransitionScratch* scratch) {
  ViewTexture& lines = scratch->lines;
  lines.width = tex.width;
  lines.height = tex.height;
  lines.state = tex.state;
  lines.t_m_camera = tex.t_m_camera;
  lines.rgb.assign(tex.rgb.size(), 0.f);
  const int w = tex.width, h = tex.height;
  parallel_for(size_t(h), 16, [&](size_t yb, size_t ye) {
    for (int y = int(yb); y < int(ye); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x;
        if (tex.state[i] != ViewTexture::kSeen) continue;
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
          const size_t j = size_t(ny[k]) * w + nx[k];
          if (tex.state[j] == ViewTexture::kSeen && tex.t_m_camera[j] != tex.t_m_camera[i]) {
            lines.rgb[3 * i] = 1.f;
            break;
          }
        }
      }
  });
  RenderOptions ro;
  ro.unseen_colour = glm::vec3(0.f);
  render_view(mesh, lines, camera, ro, &scratch->frame);
  const Frame& f = scratch->frame;
  std::vector<uint8_t> on_line(size_t(f.width) * f.height, 0);
  for (size_t i = 0; i < on_line.size(); ++i) on_line[i] = f.coverage[i] && f.color.pixels[3 * i] > 0.f;
  return dilate(on_line, f.width, f.height, radius);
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

// Per-texel buffers for the popping meter, reused across frames.
struct TexelScratch {
  std::vector<float> luma;
  std::vector<uint8_t> seen;
};

// One frame of a run: its metrics against the prepared truth, and its view texture's luma into
// the popping meter (seen texels only: holes and gutters stay out).
FrameMetrics record_frame(Run& r, const Frame& fr, const TruthFrame& truth, const MachBandOptions& mo,
                          TexelScratch* scratch) {
  FrameMetrics m = measure_frame(fr.color, truth, mo);
  r.mach.push_back(double(m.mach.count));
  r.spurious.push_back(double(m.mach.spurious));
  r.missing.push_back(double(m.mach.missing));
  r.f1.push_back(m.mach.f1);
  r.fidelity.push_back(m.mach.edge_fidelity);
  r.psnr_v.push_back(std::min(99.0, m.psnr));
  r.ssim_v.push_back(m.ssim);
  const ViewTexture& tex = r.playback->texture();
  const size_t nt = size_t(tex.width) * tex.height;
  scratch->luma.resize(nt);
  scratch->seen.resize(nt);
  parallel_for(nt, 1 << 16, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      scratch->seen[i] = tex.state[i] == ViewTexture::kSeen;
      scratch->luma[i] = scratch->seen[i] ? texel_luma_srgb(&tex.rgb[3 * i]) : 0.f;
    }
  });
  r.popping.add_view(scratch->luma, scratch->seen);
  return m;
}

struct Bake {
  PipelineReport report;
  std::optional<Asset> asset;
  Atlas atlas;
  std::optional<RayScene> scene;
  size_t file_bytes = 0;
  AssetData data;  // what was written
};

// A copy of `data` in which no camera sees the texels whose surface point satisfies `inside`:
// holes with ground truth behind them, for measuring the hole fill.
AssetData with_holes(const AssetData& data, const std::function<bool(const glm::vec3&)>& inside) {
  AssetData d = data;
  d.samples8.clear();
  d.samples_half.clear();
  d.sample_offsets.assign(1, 0);
  for (size_t r = 0; r < data.texels.size(); ++r) {
    TexelRecord& rec = d.texels[r];
    const bool hole = inside(glm::vec3(rec.position[0], rec.position[1], rec.position[2]));
    if (hole) rec.flags |= kTexelUnseen;
    const uint64_t b = data.sample_offsets[r], e = hole ? b : data.sample_offsets[r + 1];
    if (data.encoding == SampleEncoding::srgb8)
      d.samples8.insert(d.samples8.end(), data.samples8.begin() + b, data.samples8.begin() + e);
    else
      d.samples_half.insert(d.samples_half.end(), data.samples_half.begin() + b, data.samples_half.begin() + e);
    d.sample_offsets.push_back(d.sample_offsets.back() + (e - b));
  }
  return d;
}

Result<Bake> bake_capture(const Capture& cap, const std::string& asset_path, const ProgressFn& progress,
                          const PipelineOptions& po = {}) {
  Bake b;
  auto data = bake_proxy_in_memory(cap.scene.proxy, cap.photo_cameras, cap.photos, po, progress, &b.report,
                            &b.atlas, &b.scene);
  if (!data) return data.status();
  Status s = write_asset(asset_path, *data);
  if (!s) return s;
  auto asset = Asset::read(asset_path);  // play back what a runtime would load
  if (!asset) return asset.status();
  b.file_bytes = asset->file_bytes();
  b.asset.emplace(std::move(*asset));
  b.data = std::move(*data);
  return b;
}

// The options of a main-table mode by its report name ("fdi+smooth": fdi under the smooth
// strategy, with temporal coherence).
PlaybackOptions options_for(const std::string& key, int k, float fdi_width) {
  PlaybackOptions po;
  po.blend.k = k;
  po.blend.fdi_width = fdi_width;
  const size_t plus = key.find('+');
  parse_blend_mode(key.substr(0, plus), &po.blend.mode);
  if (plus != std::string::npos) parse_seam_strategy(key.substr(plus + 1), &po.seams.strategy);
  return po;
}

// A scene that linear t_n blending exists for (the paper's §4.2-4.3 and §6.1), captured
// and baked like the façade (facade-light without exposure equalisation: the change of light is
// the point) and its path played in the main modes at a smaller frame size (popping is measured in
// texture space, independent of it). fdi and the strategies must stay as smooth as linear:
// popping <= 1.1 x linear's.
Result<json> play_scene(SceneKind kind, CaptureOptions co, int k, float fdi_width, const std::string& dir,
                        const ProgressFn& progress, std::string* table) {
  co.scene = kind;
  co.frame_width = std::max(64, co.frame_width / 2);
  co.frame_height = std::max(36, co.frame_height / 2);
  auto cap = capture_scene(co, progress);
  if (!cap) return cap.status();
  PipelineOptions po;
  po.equalize_exposure = kind != SceneKind::facade_light;
  auto bake = bake_capture(*cap, join_path(dir, std::string(to_string(kind)) + ".mtex"), progress, po);
  if (!bake) return bake.status();
  const AssetView& asset = bake->asset->view();
  std::vector<Run> runs;
  for (const char* key : kPathModes) {
    Run r;
    r.key = key;
    r.options = options_for(key, k, fdi_width);
    r.playback = std::make_unique<Playback>(asset, r.options);
    runs.push_back(std::move(r));
  }
  const MachBandOptions mo;
  TexelScratch scratch;
  for (size_t f = 0; f < cap->path_cameras.size(); ++f) {
    std::optional<TruthFrame> prepared;
    for (Run& r : runs) {
      const Frame& fr = r.playback->render(cap->path_cameras[f]);
      if (!prepared || fr.coverage != prepared->mask) prepared = prepare_truth_frame(cap->path_frames[f], fr.coverage, mo);
      record_frame(r, fr, *prepared, mo, &scratch);
    }
    if (progress && !progress(to_string(kind), float(f + 1) / float(cap->path_cameras.size())))
      return Status::error("demo: cancelled");
  }
  const double linear_popping = runs[1].popping.result().percentile_95;
  json modes;
  char line[256];
  std::snprintf(line, sizeof line, "%-16s", to_string(kind));
  *table += line;
  bool smooth = true;
  for (const Run& r : runs) {
    json m = run_json(r);
    m.erase("per_frame");
    m.erase("transition_spurious_mean");
    const double pop = r.popping.result().percentile_95;
    const bool checked = r.key != "nearest" && r.key != "linear" && r.key != "fdi-paper";
    if (checked) {
      m["popping_ratio_to_linear"] = linear_popping > 0 ? pop / linear_popping : 0.0;
      m["as_smooth_as_linear"] = pop <= 1.1 * linear_popping;
      smooth = smooth && pop <= 1.1 * linear_popping;
    }
    modes[r.key] = m;
    std::snprintf(line, sizeof line, " %s %.4f/%.2f", r.key.c_str(), pop, mean(r.psnr_v));
    *table += line;
  }
  *table += smooth ? "  -> fdi and strategies within 1.1x linear's popping\n" : "  -> NOT all within 1.1x linear's popping\n";
  return json{{"photos", cap->photos.size()},
              {"frames", cap->path_cameras.size()},
              {"frame_size", {co.frame_width, co.frame_height}},
              {"equalize_exposure", po.equalize_exposure},
              {"photo_sun_scales", cap->photo_sun_scales},
              {"modes", modes},
              {"fdi_and_strategies_as_smooth_as_linear", smooth}};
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
  auto add_run = [&](const std::string& key, BlendMode mode, Weighting w, float width,
                     SeamStrategy strategy = SeamStrategy::none, bool temporal = true) {
    Run r;
    r.key = key;
    r.options.blend.mode = mode;
    r.options.blend.weighting = w;
    r.options.blend.k = o.k;
    r.options.blend.fdi_width = width;
    r.options.seams.strategy = strategy;
    r.options.temporal.enabled = temporal;
    r.playback = std::make_unique<Playback>(asset, r.options);
    runs.push_back(std::move(r));
  };
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    const std::string suffix = w == Weighting::ulr ? "" : "/angular";
    add_run("nearest" + suffix, BlendMode::nearest, w, o.fdi_width);
    add_run("linear" + suffix, BlendMode::linear, w, o.fdi_width);
    add_run("fdi" + suffix, BlendMode::fdi, w, o.fdi_width);
    if (w == Weighting::ulr) {
      add_run("fdi-paper", BlendMode::fdi_paper, w, o.fdi_width);
      for (SeamStrategy strategy : {SeamStrategy::smooth, SeamStrategy::cut}) {
        const std::string name = mode_name(BlendMode::fdi, strategy);
        add_run(name, BlendMode::fdi, w, o.fdi_width, strategy, true);
        add_run(name + "/stateless", BlendMode::fdi, w, o.fdi_width, strategy, false);
      }
    }
    for (float width : o.width_sweep)
      if (width != o.fdi_width) add_run("fdi@" + fmt("%g", width) + suffix, BlendMode::fdi, w, width);
  }
  const size_t frames = cap->path_cameras.size();
  const MachBandOptions mo;
  TexelScratch texel_scratch;
  const std::vector<size_t> image_frames = {0, frames / 2, frames ? frames - 1 : 0};
  constexpr int kTransitionRadius = 4;  // px around a t_m transition line
  TransitionScratch transition_scratch;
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
      const FrameMetrics m = record_frame(r, fr, *prepared, mo, &texel_scratch);
      const ViewTexture& tex = r.playback->texture();
      if (r.options.blend.weighting == Weighting::ulr && r.key.find('@') == std::string::npos) {
        const std::vector<uint8_t> region =
            transition_region(mesh_view(asset), tex, cam, kTransitionRadius, &transition_scratch);
        r.transition_spurious.push_back(double(spurious_mach_bands_in(m.render, prepared->bands, region, mo)));
      }
      const bool main_mode = std::find(std::begin(kPathModes), std::end(kPathModes), r.key) != std::end(kPathModes);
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
  json modes, modes_angular, stateless;
  for (const char* m : kPathModes) modes[m] = run_json(find_run(m));
  for (const char* m : {"nearest", "linear", "fdi"}) modes_angular[m] = run_json(find_run(std::string(m) + "/angular"));
  for (const char* m : kStrategyModes) stateless[m] = run_json(find_run(std::string(m) + "/stateless"));
  report["path"] = {{"frames", frames}, {"weights", "ulr"}, {"k", o.k}, {"fdi_width", o.fdi_width},
                    {"transition_radius_px", kTransitionRadius},
                    {"modes", modes}, {"strategies_without_temporal", stateless}, {"seconds", path_seconds}};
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

  // 4b. Holes: the same bake with the strip behind the lamp post and a patch of wall unseen, played
  // in fdi with the holes filled, against ground truth over the filled pixels, and against the
  // full bake's render of the same pixels (what the photographs give there).
  {
    const FacadeDimensions& fd = cap->scene.dimensions;
    auto inside = [&](const glm::vec3& p) {
      const bool strip = std::abs(p.x - fd.lamp_post.x) < 0.6f && p.z > 0.5f && p.z < fd.lamp_post_height;
      const bool patch = p.x > 2.0f && p.x < 3.5f && p.z > 4.4f && p.z < 5.9f;
      return strip || patch;
    };
    const Asset holed = Asset::from_data(with_holes(bake->data, inside));
    PlaybackOptions po = find_run("fdi").options;
    Playback filled(holed.view(), po), full(asset, po);
    std::vector<double> fill_psnr, photo_psnr, pixels;
    for (size_t f = 0; f < frames; ++f) {
      const Frame& fr = filled.render(cap->path_cameras[f]);
      const size_t n = size_t(std::count(fr.filled.begin(), fr.filled.end(), uint8_t(1)));
      if (n < 100) continue;
      const Frame& ref = full.render(cap->path_cameras[f]);
      fill_psnr.push_back(std::min(99.0, psnr(fr.color, cap->path_frames[f], fr.filled)));
      photo_psnr.push_back(std::min(99.0, psnr(ref.color, cap->path_frames[f], fr.filled)));
      pixels.push_back(double(n));
      if (o.write_images && f == frames / 2) {
        MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(dir, "images/" + cap->path_cameras[f].name + "_holes_filled.png"), fr.color));
      }
    }
    const HoleFill plan(holed.view());
    report["holes"] = {{"mode", "fdi"},
                       {"regions", "strip behind the lamp post (|x - lamp x| < 0.6 m, 0.5 m < z < lamp top), wall patch x 2..3.5 m, z 4.4..5.9 m"},
                       {"texels", unseen_texel_count(holed.view())},
                       {"fillable_texels", plan.fillable_count()},
                       {"frames_measured", fill_psnr.size()},
                       {"filled_pixels_mean", mean(pixels)},
                       {"psnr_filled_mean", mean(fill_psnr)},
                       {"psnr_photos_same_pixels_mean", mean(photo_psnr)},
                       {"fill_ms", filled.timings().blends ? 1e3 * filled.timings().fill_seconds / filled.timings().blends : 0.0}};
  }

  // 5. Runtime throughput: the blend alone, default configuration, along the path.
  {
    const size_t views = std::max<size_t>(frames, 24);
    // Seconds per blend along the path (a fresh playback object, buffers warmed up).
    auto time_blend = [&](const PlaybackOptions& po) {
      Playback pb(asset, po);
      pb.blend(cap->path_cameras.front());
      const auto start = Clock::now();
      for (size_t i = 0; i < views; ++i) pb.blend(cap->path_cameras[i % frames]);
      return since(start) / double(views);
    };
    const double blend_s = time_blend(find_run("fdi").options);
    json strategy_cost;
    for (const char* m : kStrategyModes) {
      const PlaybackOptions& so = find_run(m).options;
      const double s_blend = time_blend(so);
      // fdi with t_n over as many cameras as the strategy's, in the same run: what the wider
      // t_n blend costs by itself.
      PlaybackOptions same_k;
      same_k.blend = find_run("fdi").options.blend;
      same_k.blend.k = so.seams.t_n_cameras > 0 ? so.seams.t_n_cameras : so.blend.k;
      const double k_blend = time_blend(same_k);
      strategy_cost[m] = {{"blend_ms", 1e3 * s_blend}, {"ratio_to_fdi", blend_s > 0 ? s_blend / blend_s : 0.0},
                          {"fdi_same_k_blend_ms", 1e3 * k_blend},
                          {"ratio_to_fdi_same_k", k_blend > 0 ? s_blend / k_blend : 0.0}};
    }
    PlaybackOptions po;
    po.blend = find_run("fdi").options.blend;
    Playback pb(asset, po);
    pb.blend(cap->path_cameras.front());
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
                         {"threads", runtime_threads()},
                         {"strategies", strategy_cost}};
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

  // 7. The scenes linear t_n blending exists for.
  std::string scene_table;
  if (o.scenes) {
    json scenes;
    for (SceneKind kind : {SceneKind::facade_levels, SceneKind::facade_specular, SceneKind::facade_light}) {
      auto sj = play_scene(kind, co, o.k, o.fdi_width, dir, progress, &scene_table);
      if (!sj) return sj.status();
      scenes[to_string(kind)] = *sj;
    }
    report["scenes"] = scenes;
  }

  const double total = since(t_start);
  report["seconds"] = total;
  report["quick"] = o.quick;
  DemoResult result;
  result.report_path = join_path(dir, "report.json");
  result.seconds = total;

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
    const bool ulr = std::string(weights) == "ulr";
    std::snprintf(line, sizeof line, "\n%-25s %8s %9s %7s %8s %7s %7s %8s%s\n", (std::string("path, ") + weights + " weights").c_str(),
                  "mach", "spurious", "F1", "fidelity", "PSNR", "SSIM", "popping", ulr ? " transition" : "");
    t += line;
    std::vector<std::string> keys;
    if (ulr) {
      keys.assign(std::begin(kPathModes), std::end(kPathModes));
      for (const char* m : kStrategyModes) keys.push_back(std::string(m) + "/stateless");
    } else {
      keys = {"nearest/angular", "linear/angular", "fdi/angular"};
    }
    for (const std::string& key : keys) {
      const Run& r = find_run(key);
      std::snprintf(line, sizeof line, "%-25s %8.0f %9.0f %7.3f %8.3f %7.2f %7.4f %8.4f", key.substr(0, key.find("/angular")).c_str(),
                    mean(r.mach), mean(r.spurious), mean(r.f1), mean(r.fidelity), mean(r.psnr_v), mean(r.ssim_v),
                    r.popping.result().percentile_95);
      t += line;
      if (ulr) {
        std::snprintf(line, sizeof line, " %10.0f", mean(r.transition_spurious));
        t += line;
      }
      t += "\n";
    }
  }
  {
    // The issue's targets against plain fdi, and the stretch against nearest and linear.
    const Run& fdi = find_run("fdi");
    const Run& nearest = find_run("nearest");
    const Run& linear = find_run("linear");
    const double fdi_pop = fdi.popping.result().percentile_95;
    t += "\nstrategies against fdi (spurious, popping, transition: ratio to fdi; PSNR: difference; cost: blend time ratio)\n";
    json targets;
    for (const char* m : kStrategyModes) {
      const Run& r = find_run(m);
      const double spurious = mean(r.spurious) / std::max(1e-9, mean(fdi.spurious));
      const double popping = r.popping.result().percentile_95 / std::max(1e-9, fdi_pop);
      const double dpsnr = mean(r.psnr_v) - mean(fdi.psnr_v);
      const double transition = mean(r.transition_spurious) / std::max(1e-9, mean(fdi.transition_spurious));
      const double cost = report["runtime"]["strategies"][m]["ratio_to_fdi"].get<double>();
      const bool met = spurious <= 0.85 && popping <= 0.70 && dpsnr >= 0 && transition <= 0.5 && cost <= 2.0;
      const double f1_gap = mean(nearest.f1) - mean(r.f1);
      const double psnr_gap = mean(linear.psnr_v) - mean(r.psnr_v);
      const bool stretch = f1_gap <= 0.005 && psnr_gap <= 0.3 && r.popping.result().percentile_95 <= linear.popping.result().percentile_95;
      targets[m] = {{"spurious_ratio", spurious}, {"popping_ratio", popping}, {"psnr_difference", dpsnr},
                    {"transition_spurious_ratio", transition}, {"blend_cost_ratio", cost}, {"targets_met", met},
                    {"f1_below_nearest", f1_gap}, {"psnr_below_linear", psnr_gap}, {"stretch_met", stretch}};
      std::snprintf(line, sizeof line,
                    "%-12s spurious %.3f (<= 0.85)  popping %.3f (<= 0.70)  PSNR %+.2f dB (>= 0)  transition %.3f (<= 0.5)  "
                    "cost %.2f (<= 2; %.2f against fdi with t_n over as many cameras)  -> %s\n",
                    m, spurious, popping, dpsnr, transition, cost,
                    report["runtime"]["strategies"][m]["ratio_to_fdi_same_k"].get<double>(),
                    met ? "targets met" : "targets NOT met");
      t += line;
      std::snprintf(line, sizeof line, "%-12s stretch: F1 %.3f below nearest (<= 0.005), PSNR %.2f dB below linear (<= 0.3), popping %s linear's -> %s\n",
                    "", f1_gap, psnr_gap, r.popping.result().percentile_95 <= linear.popping.result().percentile_95 ? "<=" : ">",
                    stretch ? "met" : "not met");
      t += line;
    }
    report["targets"] = targets;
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
  {
    const json& h = report["holes"];
    std::snprintf(line, sizeof line,
                  "holes (%zu texels made unseen, fdi): filled PSNR %.2f dB over %.0f px/frame vs %.2f dB from the photos there; fill %.1f ms/view\n",
                  h["texels"].get<size_t>(), h["psnr_filled_mean"].get<double>(), h["filled_pixels_mean"].get<double>(),
                  h["psnr_photos_same_pixels_mean"].get<double>(), h["fill_ms"].get<double>());
    t += line;
  }
  if (!scene_table.empty()) t += "\nscenes (popping/PSNR per mode):\n" + scene_table;
  std::snprintf(line, sizeof line, "total %.1f s; report %s\n", total, result.report_path.c_str());
  t += line;
  MACHTEX_RETURN_IF_ERROR(write_file_atomically(result.report_path, report.dump(2) + "\n"));
  result.table = t;
  return result;
}

}  // namespace machtex
