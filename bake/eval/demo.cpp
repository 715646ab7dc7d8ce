#include "bake/eval/demo.h"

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
#include "bake/eval/experiment.h"
#include "bake/eval/metrics.h"
#include "bake/eval/plot.h"
#include "bake/image_filters.h"
#include "bake/pipeline.h"
#include "bake/synth/capture.h"
#include "runtime/check.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"
#include "runtime/timing.h"

namespace machtex {

namespace {

using nlohmann::json;

// ---- Constants of the study, each with its reason ----

// The short demo's path modes, always played; the full study plays kPathModes.
const char* const kMainModes[] = {"nearest", "linear", "fdi"};
// The main table, in order: strategies are played with the playback object's temporal coherence
// (their "/stateless" runs without it, in the full study).
const char* const kPathModes[] = {"nearest", "linear", "fdi", "fdi-paper", "fdi+smooth", "fdi+cut"};
const char* const kStrategyModes[] = {"fdi+smooth", "fdi+cut"};

// The seam strategies' targets against plain fdi, as the seam issue set them before anything
// was measured: spurious Mach bands at most 0.85x fdi's, popping at most 0.70x, PSNR not below
// fdi's, spurious bands along t_m transition lines at most half, and a blend at most twice as
// expensive. The stretch goal against the single-mode optima: F1 within 0.005 of nearest's, PSNR
// within 0.3 dB of linear's and popping no worse than linear's.
constexpr double kTargetSpuriousRatio = 0.85;
constexpr double kTargetPoppingRatio = 0.70;
constexpr double kTargetPsnrDifference = 0.0;
constexpr double kTargetTransitionRatio = 0.5;
constexpr double kTargetCostRatio = 2.0;
constexpr double kStretchF1BelowNearest = 0.005;
constexpr double kStretchPsnrBelowLinear = 0.3;
// The scenes' smoothness check: fdi and the strategies count as smooth as linear when their
// popping is within 10% of linear's (the per-pair fractions vary by a few percent between runs
// of the same method over slightly different paths).
constexpr double kAsSmoothAsLinear = 1.1;
// Spurious Mach bands are counted along t_m transition lines within this many pixels: twice the
// metric's 2 px match radius, so that a band displaced by the transition still falls inside.
constexpr int kTransitionRadius = 4;
// PSNR of identical images is infinite; reports cap it here so that means stay finite.
constexpr double kPsnrCap = 99.0;
// Differences are drawn 4x brighter, so that small errors are visible.
constexpr float kDifferenceGain = 4.f;
// The hole experiment's made-unseen regions (metres, façade coordinates): the strip of wall the
// lamp post hides from some photos, from the pavement to the lamp's top and 0.6 m to either side
// of the post (wider than the post, so that every photo loses it), and a 1.5 m x 1.5 m patch of
// plain wall with a window edge, between the first-floor windows. Ground truth exists behind both.
constexpr float kHoleStripHalfWidth = 0.6f;
constexpr float kHoleStripBottom = 0.5f;
constexpr float kHolePatchX0 = 2.0f, kHolePatchX1 = 3.5f, kHolePatchZ0 = 4.4f, kHolePatchZ1 = 5.9f;
// Frames with fewer filled pixels than this are left out of the hole figures (a PSNR over a
// handful of pixels says nothing).
constexpr size_t kHoleMinPixels = 100;
// Runtime throughput: the full study times blends over every view of the path (at least this
// many, repeating the path's views when it has fewer) and renders over every frame; the short
// demo times this many views of each, spread over the path.
constexpr size_t kMinTimedViews = 24;
constexpr size_t kShortTimedViews = 12;
// The quick (test) capture: small enough for seconds, large enough for a path with popping.
constexpr int kQuickPhotos = 6, kQuickPhotoWidth = 320, kQuickPhotoHeight = 240;
// The volume rows' second mesh: the proxy with each triangle's edges cut this many times.
constexpr int kVolumeFineCuts = 16;
constexpr int kQuickFrames = 12, kQuickFrameWidth = 320, kQuickFrameHeight = 180, kQuickOrbitFrames = 8;
// Occlusion rays collected for the raw Embree baseline (the bake's own rays, capped).
constexpr size_t kRawRayCap = 16u << 20;

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A configuration played along the path (bake/eval/experiment.h), and what it measured.
struct Run {
  std::string key;  // "nearest", "linear", "fdi", "fdi@0.1", "fdi+smooth", ".../angular"
  std::unique_ptr<PathExperiment> experiment;
  const PlaybackOptions& options() const { return experiment->options(); }
  PathFigures figures() const { return experiment->figures(); }
};

const Run& find_run(const std::vector<Run>& runs, const std::string& key) {
  for (const Run& r : runs)
    if (r.key == key) return r;
  // A key the demo never plays is a bug in the demo, not bad input.
  detail::check_failed(__FILE__, __LINE__, "demo: no run '" + key + "' was played");
}
bool has_run(const std::vector<Run>& runs, const std::string& key) {
  return std::any_of(runs.begin(), runs.end(), [&](const Run& r) { return r.key == key; });
}

// A configuration's figures under the report's keys (docs/demo-report.md: record `run`).
json run_json(const PathFigures& f) {
  return json{{"mode", f.mode},
              {"weights", f.weights},
              {"k", f.k},
              {"fdi_width", f.fdi_width},
              {"seams", f.seams},
              {"t_n_cameras", f.t_n_cameras},
              {"temporal", f.temporal},
              {"transition_spurious_mean", f.transition_spurious_mean()},
              {"mach_bands_mean", f.mach_bands_mean()},
              {"spurious_mach_bands_mean", f.spurious_mach_bands_mean()},
              {"missing_mach_bands_mean", f.missing_mach_bands_mean()},
              {"mach_f1_mean", f.mach_f1_mean()},
              {"edge_fidelity_mean", f.edge_fidelity_mean()},
              {"psnr_mean", f.psnr_mean()},
              {"ssim_mean", f.ssim_mean()},
              {"popping", f.popping.percentile_95},
              {"popping_mean", f.popping.mean},
              {"per_frame", {{"mach_bands", f.mach_bands}, {"spurious", f.spurious}, {"mach_f1", f.mach_f1},
                             {"transition_spurious", f.transition_spurious},
                             {"psnr", f.psnr}, {"ssim", f.ssim}, {"popping", f.popping.fractions}}}};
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

// Copy bandwidth on `bytes` bytes, with the runtime's threads (the blend's own parallelism).
double memcpy_bytes_per_second(size_t bytes) {
  bytes = std::max<size_t>(bytes, 1 << 20);
  std::vector<uint8_t> src(bytes, 1), dst(bytes, 0);
  const size_t chunk = 1 << 20;
  double best = 0;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = Clock::now();
    parallel_for(bytes, chunk, [&](size_t b, size_t e) { std::memcpy(dst.data() + b, src.data() + b, e - b); });
    const double s = seconds_since(t0);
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
// How every path and orbit run is measured: the PSNR cap, and with `transition` the spurious
// bands along t_m transition lines within kTransitionRadius.
ExperimentOptions measured(bool transition) {
  ExperimentOptions xo;
  xo.transition = transition;
  xo.transition_radius = kTransitionRadius;
  xo.psnr_cap = kPsnrCap;
  return xo;
}

PlaybackOptions options_for(const std::string& key, int k, float fdi_width) {
  PlaybackOptions po;
  po.blend.k = k;
  po.blend.fdi_width = fdi_width;
  const size_t plus = key.find('+');
  const bool mode_ok = parse_blend_mode(key.substr(0, plus), &po.blend.mode);
  MACHTEX_CHECK(mode_ok);
  if (plus != std::string::npos) {
    const bool strategy_ok = parse_seam_strategy(key.substr(plus + 1), &po.seams.strategy);
    MACHTEX_CHECK(strategy_ok);
  }
  return po;
}

// ---- The study: what every step reads and writes ----

struct Study {
  const DemoOptions& o;
  const ProgressFn& progress;
  const DemoStepFn& step_fn;
  std::string dir;
  json report;
  CaptureOptions co;
  std::optional<Capture> cap;
  std::optional<Bake> bake;
  std::optional<Bake> relief_bake;  // DemoOptions::relief
  std::optional<Bake> volume_bake;  // DemoOptions::volume
  Mesh volume_fine_mesh;            // its proxy cut kVolumeFineCuts times finer, played on too
  double rays_per_second = 0, raw1 = 0, raw16 = 0;
  std::vector<Run> runs;
  std::vector<Run> orbit_runs;  // the main modes (and their relief runs) on the orbit
  std::string scene_table;

  const AssetView& asset() const { return bake->asset->view(); }
  const Run& run(const std::string& key) const { return find_run(runs, key); }
  void step(const std::string& line) const {
    if (step_fn) step_fn(line);
  }
  Status cancelled_unless(const char* stage, float fraction) const {
    if (progress && !progress(stage, fraction)) return Status::error("demo: cancelled");
    return Status::ok();
  }
};

Status capture_step(Study& s) {
  const DemoOptions& o = s.o;
  s.co.scene = o.scene;
  if (o.quick) {
    s.co.photo_count = kQuickPhotos;
    s.co.photo_width = kQuickPhotoWidth;
    s.co.photo_height = kQuickPhotoHeight;
    s.co.frame_count = kQuickFrames;
    s.co.frame_width = kQuickFrameWidth;
    s.co.frame_height = kQuickFrameHeight;
    s.co.orbit_count = kQuickOrbitFrames;
  }
  const CaptureOptions& co = s.co;
  s.step(std::string("capture: ") + to_string(o.scene) + ", " + std::to_string(co.photo_count) + " photos " +
         std::to_string(co.photo_width) + "x" + std::to_string(co.photo_height) + ", " +
         std::to_string(co.frame_count) + " ground-truth frames and " + std::to_string(co.orbit_count) +
         " orbit frames " + std::to_string(co.frame_width) + "x" + std::to_string(co.frame_height));
  const auto t0 = Clock::now();
  auto cap = capture_scene(co, s.progress);
  if (!cap) return cap.status();
  s.cap.emplace(std::move(*cap));
  const double capture_seconds = seconds_since(t0);
  MACHTEX_RETURN_IF_ERROR(write_capture(*s.cap, join_path(s.dir, "capture")));
  const FacadeDimensions& fd = s.cap->scene.dimensions;
  s.report["scene"] = {{"name", s.cap->scene.name},
                       {"photos", s.cap->photos.size()},
                       {"photo_size", {co.photo_width, co.photo_height}},
                       {"proxy", "plane " + fmt("%.0f", fd.max_x - fd.min_x) + " m x " + fmt("%.0f", fd.max_z - fd.min_z) + " m"},
                       {"frames", s.cap->path_cameras.size()},
                       {"orbit_frames", s.cap->orbit_cameras.size()},
                       {"frame_size", {co.frame_width, co.frame_height}},
                       {"capture_seconds", capture_seconds},
                       {"capture_rays", s.cap->stats.rays()}};
  return Status::ok();
}

// The bake, and raw Embree on the same rays in the same run.

// Height of record r (0 when the asset stores none: the self-check kept no region).
double height_of(const AssetView& v, size_t r) { return v.heights.empty() ? 0.0 : double(v.heights[r]); }

// The self-check's figures (docs/relief.md step 5; docs/demo-report.md: record `self_check`).
json self_check_json(const ReliefEstimate& e, size_t texels) {
  return {{"regions", e.regions},
          {"kept_regions", e.kept_regions},
          {"kept_texels", e.kept_texels},
          {"kept_texel_share", texels ? double(e.kept_texels) / double(texels) : 0.0},
          {"heldout_rms_proxy", e.heldout_rms_proxy},
          {"heldout_rms_relief", e.heldout_rms_relief},
          {"heldout_rms_kept", e.heldout_rms_kept}};
}

// The relief bake of the same capture, and its heights against the true geometry: h_true by a ray
// from p + range n along -n to the first front-facing true surface.
Status relief_bake_step(Study& s) {
  s.step("relief: heights from the photos, samples on the displaced surface -> facade-relief.mtex");
  PipelineOptions po;
  po.relief.enabled = true;
  auto bake = bake_capture(*s.cap, join_path(s.dir, "facade-relief.mtex"), s.progress, po);
  if (!bake) return bake.status();
  s.relief_bake.emplace(std::move(*bake));
  const PipelineReport& rr = s.relief_bake->report;
  const ReliefEstimate& e = rr.relief_estimate;
  const AssetView& v = s.relief_bake->asset->view();
  auto truth = RayScene::build(s.cap->scene.geometry);
  if (!truth) return truth.status();
  std::vector<double> err;
  for (size_t r = 0; r < v.texels.size; ++r) {
    const TexelRecord& t = v.texels[r];
    const glm::vec3 p(t.position[0], t.position[1], t.position[2]), n = decode_normal_oct(t.normal);
    const RayHit hit = truth->intersect(p + e.range * n, -n, 0.f, 2.f * e.range);
    // Beyond the range, or a face the height field cannot hold (a side, an underside).
    if (!hit.hit || std::abs(glm::dot(glm::normalize(hit.geometric_normal), n)) < 0.5f) continue;
    const double h_true = double(e.range) - double(hit.t);
    err.push_back(std::abs(height_of(v, r) - h_true));
  }
  const double median = percentile(err, 50), p90 = percentile(err, 90);
  const double ts = std::max(1e-9, double(rr.texel_size));
  s.report["relief"]["bake"] = {{"seconds", rr.total_seconds},
                                {"relief_seconds", e.seconds},
                                {"asset_bytes", s.relief_bake->file_bytes},
                                {"range", e.range},
                                {"confident_texels", e.confident_texels},
                                {"filled_texels", e.filled_texels},
                                {"folded_texels", e.folded_texels},
                                {"plain_seconds", s.bake->report.total_seconds},
                                {"plain_asset_bytes", s.bake->file_bytes}};
  s.report["relief"]["self_check"] = self_check_json(e, v.texels.size);
  s.report["relief"]["height_error"] = {{"texels", err.size()},
                                        {"median", median},
                                        {"p90", p90},
                                        {"median_texels", median / ts},
                                        {"p90_texels", p90 / ts}};
  return Status::ok();
}

// The volume asset's path runs, in report order: the main modes and the seam strategies the path
// plays, each "<mode>/volume" (the finer mesh's run is "fdi/volume-fine").
std::vector<std::string> volume_modes(const std::vector<Run>& runs) {
  std::vector<std::string> modes(std::begin(kMainModes), std::end(kMainModes));
  for (const char* m : kStrategyModes)
    if (has_run(runs, m)) modes.push_back(m);
  return modes;
}

// The volume texture space's bake of the same capture (DemoOptions::volume) and the finer mesh of
// its proxy that the same asset also plays on.
Status volume_bake_step(Study& s) {
  s.step("volume: the voxels of the proxy's surface -> facade-volume.mtex");
  PipelineOptions po;
  po.volume = true;
  auto bake = bake_capture(*s.cap, join_path(s.dir, "facade-volume.mtex"), s.progress, po);
  if (!bake) return bake.status();
  s.volume_bake.emplace(std::move(*bake));
  s.volume_fine_mesh = refine_uniform(s.cap->scene.proxy, kVolumeFineCuts);
  const PipelineReport& vr = s.volume_bake->report;
  const AssetView& v = s.volume_bake->asset->view();
  const AssetView& a = s.asset();
  const double vs = double(v.sample_count()), as = double(a.sample_count());
  s.report["volume"]["bake"] = {{"seconds", vr.total_seconds},
                                {"voxels", v.texels.size},
                                {"bricks", v.voxel_bricks.size},
                                {"asset_bytes", s.volume_bake->file_bytes},
                                {"samples", v.sample_count()},
                                {"bytes_per_sample", vs > 0 ? double(s.volume_bake->file_bytes) / vs : 0.0},
                                {"atlas_seconds", s.bake->report.total_seconds},
                                {"atlas_texels", a.texels.size},
                                {"atlas_asset_bytes", s.bake->file_bytes},
                                {"atlas_bytes_per_sample", as > 0 ? double(s.bake->file_bytes) / as : 0.0},
                                {"fine_mesh_triangles", s.volume_fine_mesh.triangle_count()},
                                {"proxy_triangles", s.cap->scene.proxy.triangle_count()}};
  return Status::ok();
}

Status bake_step(Study& s) {
  s.step("bake: atlas, frequency split, visibility and sampling -> facade.mtex");
  auto bake = bake_capture(*s.cap, join_path(s.dir, "facade.mtex"), s.progress);
  if (!bake) return bake.status();
  s.bake.emplace(std::move(*bake));
  const PipelineReport& br = s.bake->report;
  s.report["atlas"] = {{"width", br.atlas_width}, {"height", br.atlas_height}, {"valid_texels", br.valid_texels},
                       {"texel_size", br.texel_size}, {"unseen_texels", br.stats.unseen_texels}};
  OcclusionRays rays = collect_occlusion_rays(s.bake->atlas, s.cap->photo_cameras, *s.bake->scene, BakeOptions{}, kRawRayCap);
  s.raw1 = raw_occlusion_rays_per_second(*s.bake->scene, rays, false);
  s.raw16 = raw_occlusion_rays_per_second(*s.bake->scene, rays, true);
  s.rays_per_second = br.stats.sampling_seconds > 0 ? br.stats.rays / br.stats.sampling_seconds : 0;
  const size_t samples = br.stats.visible_samples;
  s.report["bake"] = {{"seconds", br.total_seconds},
                      {"split_seconds", br.stats.split_seconds},
                      {"sampling_seconds", br.stats.sampling_seconds},
                      {"visible_samples", samples},
                      {"rays", br.stats.rays},
                      {"rays_per_second", s.rays_per_second},
                      {"raw_embree_rays_per_second", s.raw1},
                      {"raw_embree_packet_rays_per_second", s.raw16},
                      {"asset_bytes", s.bake->file_bytes},
                      {"bytes_per_sample_budget",
                       samples ? (double(s.bake->file_bytes) - 32.0 * double(br.valid_texels)) / double(samples) : 0.0}};
  if (s.o.relief) MACHTEX_RETURN_IF_ERROR(relief_bake_step(s));
  if (s.o.volume) MACHTEX_RETURN_IF_ERROR(volume_bake_step(s));
  return Status::ok();
}

// The paper's Figure 5: two photos cross-faded in texture space, linearly and with fdi.
Status crossfade_step(Study& s) {
  s.step("cross-fade: two photos in texture space, linear and fdi (paper Fig. 5)");
  const AssetView& asset = s.asset();
  CrossfadeOptions xo;
  xo.fdi_width = s.o.fdi_width;
  auto xf = crossfade(asset, xo);
  if (!xf) return xf.status();
  s.report["crossfade"] = {{"alpha", xf->alpha}, {"linear", xf->linear}, {"fdi", xf->fdi},
                           {"cameras", {asset.cameras[size_t(xf->camera_a)].name, asset.cameras[size_t(xf->camera_b)].name}},
                           {"fdi_width", s.o.fdi_width}, {"common_texels", xf->common_texels}};
  PlotSpec ps;
  ps.title = "Cross-fade of two photos in texture space (paper Fig. 5)";
  ps.x_label = "alpha";
  ps.y_label = "Mach band pixels";
  ps.series = {{"linear", xf->alpha, xf->linear, "", true, true, {}},
               {"fdi (W " + fmt("%.2g", s.o.fdi_width) + ")", xf->alpha, xf->fdi, "", true, true, {}}};
  MACHTEX_RETURN_IF_ERROR(write_svg_plot(join_path(s.dir, "crossfade.svg"), ps));
  if (s.o.write_images) {
    MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/crossfade_linear_half.png"), xf->linear_half));
    MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/crossfade_fdi_half.png"), xf->fdi_half));
  }
  return Status::ok();
}

// The configurations played along the path: the main modes (all of kPathModes in the full study,
// with the strategies also without temporal state), and in the full study the angular weights
// and the fdi width sweep.
void plan_runs(Study& s) {
  const DemoOptions& o = s.o;
  const AssetView& asset = s.asset();
  auto add_run = [&](const std::string& key, BlendMode mode, Weighting w, float width,
                     SeamStrategy strategy = SeamStrategy::none, bool temporal = true) {
    PlaybackOptions po;
    po.blend.mode = mode;
    po.blend.weighting = w;
    po.blend.k = o.k;
    po.blend.fdi_width = width;
    po.seams.strategy = strategy;
    po.temporal.enabled = temporal;
    // Transition lines for the ulr path's modes, not for the width sweep.
    const ExperimentOptions xo = measured(w == Weighting::ulr && key.find('@') == std::string::npos);
    s.runs.push_back(Run{key, std::make_unique<PathExperiment>(asset, po, xo)});
  };
  auto wanted = [&](const std::string& key) {
    return o.full || std::find(std::begin(kMainModes), std::end(kMainModes), key) != std::end(kMainModes) ||
           std::find(o.extra_modes.begin(), o.extra_modes.end(), key) != o.extra_modes.end();
  };
  for (Weighting w : {Weighting::ulr, Weighting::angular}) {
    if (w == Weighting::angular && !o.full) break;
    const std::string suffix = w == Weighting::ulr ? "" : "/angular";
    add_run("nearest" + suffix, BlendMode::nearest, w, o.fdi_width);
    add_run("linear" + suffix, BlendMode::linear, w, o.fdi_width);
    add_run("fdi" + suffix, BlendMode::fdi, w, o.fdi_width);
    if (w == Weighting::ulr) {
      if (wanted("fdi-paper")) add_run("fdi-paper", BlendMode::fdi_paper, w, o.fdi_width);
      for (SeamStrategy strategy : {SeamStrategy::smooth, SeamStrategy::cut}) {
        const std::string name = mode_name(BlendMode::fdi, strategy);
        if (!wanted(name)) continue;
        add_run(name, BlendMode::fdi, w, o.fdi_width, strategy, true);
        if (o.full) add_run(name + "/stateless", BlendMode::fdi, w, o.fdi_width, strategy, false);
      }
    }
    if (o.full)
      for (float width : o.width_sweep)
        if (width != o.fdi_width) add_run("fdi@" + fmt("%g", width) + suffix, BlendMode::fdi, w, width);
  }
  if (s.relief_bake)
    for (const char* m : kMainModes) {
      // The same modes on the relief asset, the runtime's parallax on (PlaybackOptions::relief).
      const ExperimentOptions xo = measured(true);
      s.runs.push_back(Run{std::string(m) + "/relief",
                           std::make_unique<PathExperiment>(s.relief_bake->asset->view(), options_for(m, o.k, o.fdi_width), xo)});
    }
  if (s.volume_bake) {
    // The same modes on the volume asset, on its proxy; and fdi on the proxy cut finer.
    const ExperimentOptions xo = measured(true);
    const AssetView& v = s.volume_bake->asset->view();
    for (const std::string& m : volume_modes(s.runs))  // the strategies over the voxels' neighbours
      s.runs.push_back(Run{m + "/volume", std::make_unique<PathExperiment>(v, options_for(m, o.k, o.fdi_width), xo)});
    PlaybackOptions fine = options_for("fdi", o.k, o.fdi_width);
    const Mesh& fm = s.volume_fine_mesh;
    fine.mesh = {{fm.positions.data(), fm.positions.size()}, {}, {fm.indices.data(), fm.indices.size()}};
    s.runs.push_back(Run{"fdi/volume-fine", std::make_unique<PathExperiment>(v, fine, xo)});
  }
}

bool is_main_mode(const std::string& key) {
  return std::find(std::begin(kPathModes), std::end(kPathModes), key) != std::end(kPathModes);
}

// Plays every run along the path, frame by frame, measuring each frame against the truth; writes
// the first, middle and last frames' images.
Status play_path(Study& s) {
  const DemoOptions& o = s.o;
  const std::vector<Camera>& cams = s.cap->path_cameras;
  const size_t frames = cams.size();
  size_t main_runs = 0;
  for (const Run& r : s.runs) main_runs += is_main_mode(r.key);
  s.step("path: " + std::to_string(frames) + " frames in " + std::to_string(s.runs.size()) + " configurations (" +
         std::to_string(main_runs) + " modes" + (o.full ? ", the angular weights and the fdi width sweep" : "") +
         "), each measured against ground truth");
  PathScratch scratch;
  const std::vector<size_t> image_frames = {0, frames / 2, frames ? frames - 1 : 0};
  const auto is_image_frame = [&](size_t f) {
    return o.write_images && std::find(image_frames.begin(), image_frames.end(), f) != image_frames.end();
  };
  const auto t0 = Clock::now();
  for (size_t f = 0; f < frames; ++f) {
    const Camera& cam = cams[f];
    const Image& truth = s.cap->path_frames[f];
    scratch.next_frame();  // the truth is prepared once per frame for every run
    for (Run& r : s.runs) {
      auto m = r.experiment->play(cam, truth, &scratch);
      if (!m) return m.status();
      const Frame& fr = r.experiment->frame();
      const ViewTexture& tex = r.experiment->texture();
      if ((is_main_mode(r.key) || r.key.find("/relief") != std::string::npos) && is_image_frame(f)) {
        std::string file_key = r.key;
        std::replace(file_key.begin(), file_key.end(), '/', '-');  // "fdi/relief" -> "fdi-relief"
        const std::string base = join_path(s.dir, "images/" + cam.name + "_" + file_key);
        MACHTEX_RETURN_IF_ERROR(write_image_linear(base + ".png", fr.color));
        MACHTEX_RETURN_IF_ERROR(
            write_image_linear(base + "_diff.png", difference_image(fr.color, truth, fr.coverage, kDifferenceGain)));
        if ((r.key == "fdi" || r.key == "fdi/relief") && f == frames / 2)
          MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/" + cam.name + "_" + file_key + "_texture.png"), texture_image(tex)));
      }
    }
    if (is_image_frame(f))
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/" + cam.name + "_truth.png"), truth));
    MACHTEX_RETURN_IF_ERROR(s.cancelled_unless("path", float(f + 1) / float(frames)));
  }
  s.report["path"]["seconds"] = seconds_since(t0);
  return Status::ok();
}

// The orbit (capture_orbit_cameras): off the path and up to 30 degrees beyond the photos'
// directions, where relief must not do harm. The main modes on the plain asset and, with relief,
// on the relief asset, measured like the path (its popping over the loop's coarser steps); the
// images of every 4th frame.
Status orbit_step(Study& s) {
  const std::vector<Camera>& cams = s.cap->orbit_cameras;
  if (cams.empty()) return Status::ok();
  const DemoOptions& o = s.o;
  const ExperimentOptions xo = measured(true);
  for (const char* m : kMainModes)
    s.orbit_runs.push_back(Run{m, std::make_unique<PathExperiment>(s.asset(), options_for(m, o.k, o.fdi_width), xo)});
  if (s.relief_bake)
    for (const char* m : kMainModes)
      s.orbit_runs.push_back(Run{std::string(m) + "/relief", std::make_unique<PathExperiment>(
                                                                 s.relief_bake->asset->view(), options_for(m, o.k, o.fdi_width), xo)});
  s.step("orbit: " + std::to_string(cams.size()) + " frames off the path, up to 30 degrees beyond the photos, in " +
         std::to_string(s.orbit_runs.size()) + " configurations");
  PathScratch scratch;
  const auto t0 = Clock::now();
  for (size_t f = 0; f < cams.size(); ++f) {
    const Image& truth = s.cap->orbit_frames[f];
    scratch.next_frame();
    const bool images = o.write_images && f % 4 == 0;
    for (Run& r : s.orbit_runs) {
      auto m = r.experiment->play(cams[f], truth, &scratch);
      if (!m) return m.status();
      if (!images || (r.key != "fdi" && r.key != "fdi/relief")) continue;
      const Frame& fr = r.experiment->frame();
      const std::string base = join_path(s.dir, "images/" + cams[f].name + (r.key == "fdi" ? "_fdi" : "_fdi-relief"));
      MACHTEX_RETURN_IF_ERROR(write_image_linear(base + ".png", fr.color));
      MACHTEX_RETURN_IF_ERROR(
          write_image_linear(base + "_diff.png", difference_image(fr.color, truth, fr.coverage, kDifferenceGain)));
    }
    if (images) MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/" + cams[f].name + "_truth.png"), truth));
    MACHTEX_RETURN_IF_ERROR(s.cancelled_unless("orbit", float(f + 1) / float(cams.size())));
  }
  json modes;
  for (const Run& r : s.orbit_runs) modes[r.key] = run_json(r.figures());
  s.report["orbit"] = {{"frames", cams.size()}, {"weights", "ulr"}, {"k", o.k}, {"fdi_width", o.fdi_width},
                       {"modes", modes}, {"seconds", seconds_since(t0)}};
  return Status::ok();
}

// The path's report keys and plots.
Status path_report(Study& s) {
  const DemoOptions& o = s.o;
  const size_t frames = s.cap->path_cameras.size();
  json modes;
  for (const char* m : kPathModes)
    if (has_run(s.runs, m)) modes[m] = run_json(s.run(m).figures());
  const double seconds = s.report["path"]["seconds"].get<double>();
  s.report["path"] = {{"frames", frames}, {"weights", "ulr"}, {"k", o.k}, {"fdi_width", o.fdi_width},
                      {"transition_radius_px", kTransitionRadius}, {"modes", modes}, {"seconds", seconds}};
  if (s.relief_bake)
    for (const char* m : kMainModes) s.report["relief"]["modes"][m] = run_json(s.run(std::string(m) + "/relief").figures());
  if (s.volume_bake) {
    for (const std::string& m : volume_modes(s.runs)) s.report["volume"]["modes"][m] = run_json(s.run(m + "/volume").figures());
    s.report["volume"]["modes"]["fdi/fine"] = run_json(s.run("fdi/volume-fine").figures());
  }
  {
    PlotSpec ps;
    ps.title = "Spurious Mach band pixels along the path (ulr weights)";
    ps.x_label = "frame";
    ps.y_label = "spurious Mach band pixels";
    for (const char* m : kMainModes) {
      const PathFigures f = s.run(m).figures();
      PlotSeries series;
      series.label = m;
      series.x.resize(f.spurious.size());
      std::iota(series.x.begin(), series.x.end(), 0.0);
      series.y = f.spurious;
      ps.series.push_back(series);
    }
    MACHTEX_RETURN_IF_ERROR(write_svg_plot(join_path(s.dir, "path_spurious.svg"), ps));
  }
  if (!o.full) return Status::ok();

  json stateless, modes_angular;
  for (const char* m : kStrategyModes) stateless[m] = run_json(s.run(std::string(m) + "/stateless").figures());
  s.report["path"]["strategies_without_temporal"] = stateless;
  for (const char* m : kMainModes) modes_angular[m] = run_json(s.run(std::string(m) + "/angular").figures());
  s.report["path_angular"] = {{"frames", frames}, {"weights", "angular"}, {"k", o.k}, {"fdi_width", o.fdi_width},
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
      const PathFigures f = s.run(width == o.fdi_width ? "fdi" + suffix : "fdi@" + fmt("%g", width) + suffix).figures();
      json e = run_json(f);
      e.erase("per_frame");
      entries.push_back(e);
      series.x.push_back(f.popping.percentile_95);
      series.y.push_back(f.mach_f1_mean());
      series.point_labels.push_back("W " + fmt("%g", width));
    }
    sweep[to_string(w)] = entries;
    sweep_plot.series.push_back(series);
    for (const char* m : {"nearest", "linear"}) {
      const PathFigures f = s.run(m + suffix).figures();
      PlotSeries point;
      point.label = std::string(m) + ", " + to_string(w);
      point.lines = false;
      point.markers = true;
      point.x = {f.popping.percentile_95};
      point.y = {f.mach_f1_mean()};
      point.point_labels = {m};
      sweep_plot.series.push_back(point);
    }
  }
  s.report["fdi_width_sweep"] = sweep;
  return write_svg_plot(join_path(s.dir, "fdi_width_sweep.svg"), sweep_plot);
}

// The same bake with the strip behind the lamp post and a patch of wall unseen, played in fdi
// with the holes filled, against ground truth over the filled pixels, and against the full
// bake's render of the same pixels (what the photographs give there).
Status holes_step(Study& s) {
  s.step("holes: the strip behind the lamp post and a wall patch made unseen, filled, against ground truth");
  const FacadeDimensions& fd = s.cap->scene.dimensions;
  auto inside = [&](const glm::vec3& p) {
    const bool strip = std::abs(p.x - fd.lamp_post.x) < kHoleStripHalfWidth && p.z > kHoleStripBottom &&
                       p.z < fd.lamp_post_height;
    const bool patch = p.x > kHolePatchX0 && p.x < kHolePatchX1 && p.z > kHolePatchZ0 && p.z < kHolePatchZ1;
    return strip || patch;
  };
  const Asset holed = Asset::from_data(with_holes(s.bake->data, inside));
  const PlaybackOptions po = s.run("fdi").options();
  Playback filled(holed.view(), po), full(s.asset(), po);
  std::vector<double> fill_psnr, photo_psnr, pixels;
  const size_t frames = s.cap->path_cameras.size();
  for (size_t f = 0; f < frames; ++f) {
    const Frame& fr = filled.render(s.cap->path_cameras[f]);
    const size_t n = size_t(std::count(fr.filled.begin(), fr.filled.end(), uint8_t(1)));
    if (n < kHoleMinPixels) continue;
    const Frame& ref = full.render(s.cap->path_cameras[f]);
    fill_psnr.push_back(std::min(kPsnrCap, psnr(fr.color, s.cap->path_frames[f], fr.filled)));
    photo_psnr.push_back(std::min(kPsnrCap, psnr(ref.color, s.cap->path_frames[f], fr.filled)));
    pixels.push_back(double(n));
    if (s.o.write_images && f == frames / 2)
      MACHTEX_RETURN_IF_ERROR(
          write_image_linear(join_path(s.dir, "images/" + s.cap->path_cameras[f].name + "_holes_filled.png"), fr.color));
  }
  const HoleFill plan(holed.view());
  const PlaybackTimings& t = filled.timings();
  s.report["holes"] = {
      {"mode", "fdi"},
      {"regions", "strip behind the lamp post (|x - lamp x| < " + fmt("%g", kHoleStripHalfWidth) + " m, " +
                      fmt("%g", kHoleStripBottom) + " m < z < lamp top), wall patch x " + fmt("%g", kHolePatchX0) + ".." +
                      fmt("%g", kHolePatchX1) + " m, z " + fmt("%g", kHolePatchZ0) + ".." + fmt("%g", kHolePatchZ1) + " m"},
      {"texels", unseen_texel_count(holed.view())},
      {"fillable_texels", plan.fillable_count()},
      {"frames_measured", fill_psnr.size()},
      {"filled_pixels_mean", mean(pixels)},
      {"psnr_filled_mean", mean(fill_psnr)},
      {"psnr_photos_same_pixels_mean", mean(photo_psnr)},
      {"fill_ms", t.blends ? 1e3 * t.fill_seconds / t.blends : 0.0}};
  return Status::ok();
}

// Runtime throughput: the blend alone along the path (and each strategy played, against fdi and
// against fdi with t_n over as many cameras), then blend plus rasterisation; memcpy bandwidth on
// as many bytes as a blend reads, in the same run.
Status runtime_step(Study& s) {
  s.step("runtime: blend and render throughput against memory copy bandwidth");
  const AssetView& asset = s.asset();
  const std::vector<Camera>& cams = s.cap->path_cameras;
  const size_t frames = cams.size();
  const size_t views = s.o.full ? std::max(frames, kMinTimedViews) : std::min(frames, kShortTimedViews);
  // The i-th timed view: the path's, in order; in the short demo spread evenly over it.
  auto view = [&](size_t i) -> const Camera& { return cams[s.o.full ? i % frames : i * frames / views]; };
  // Seconds per blend along the path (a fresh playback object, buffers warmed up).
  auto time_blend = [&](const PlaybackOptions& po) {
    Playback pb(asset, po);
    pb.blend(cams.front());
    const auto start = Clock::now();
    for (size_t i = 0; i < views; ++i) pb.blend(view(i));
    return seconds_since(start) / double(views);
  };
  const BlendOptions& fdi = s.run("fdi").options().blend;
  PlaybackOptions fdi_only;
  fdi_only.blend = fdi;
  const double blend_s = time_blend(s.run("fdi").options());
  json strategy_cost = json::object();
  for (const char* m : kStrategyModes) {
    if (!has_run(s.runs, m)) continue;
    const PlaybackOptions& so = s.run(m).options();
    const double s_blend = time_blend(so);
    // fdi with t_n over as many cameras as the strategy's: what the wider t_n blend costs alone.
    PlaybackOptions same_k = fdi_only;
    same_k.blend.k = so.seams.t_n_cameras > 0 ? so.seams.t_n_cameras : so.blend.k;
    const double k_blend = time_blend(same_k);
    strategy_cost[m] = {{"blend_ms", 1e3 * s_blend}, {"ratio_to_fdi", blend_s > 0 ? s_blend / blend_s : 0.0},
                        {"fdi_same_k_blend_ms", 1e3 * k_blend},
                        {"ratio_to_fdi_same_k", k_blend > 0 ? s_blend / k_blend : 0.0}};
  }
  Playback pb(asset, fdi_only);
  pb.blend(cams.front());
  const size_t renders = s.o.full ? frames : views;
  const auto t0 = Clock::now();
  for (size_t i = 0; i < renders; ++i) pb.render(s.o.full ? cams[i] : view(i));
  const double render_s = seconds_since(t0) / double(renders) - blend_s;
  const size_t bytes = blend_bytes_read(asset);
  s.report["runtime"] = {{"atlas_texels", asset.texels.size},
                         {"atlas_size", {asset.atlas_width, asset.atlas_height}},
                         {"cameras", asset.cameras.size()},
                         {"views_per_second", blend_s > 0 ? 1.0 / blend_s : 0.0},
                         {"blend_ms", 1e3 * blend_s},
                         {"render_ms", 1e3 * std::max(0.0, render_s)},
                         {"blend_bytes", bytes},
                         {"blend_bytes_per_second", blend_s > 0 ? double(bytes) / blend_s : 0.0},
                         {"memcpy_bytes_per_second", memcpy_bytes_per_second(bytes)},
                         {"threads", runtime_threads()}};
  if (!strategy_cost.empty()) s.report["runtime"]["strategies"] = strategy_cost;
  if (s.relief_bake) {
    // fdi with the parallax march on the relief asset, against fdi on the plain asset, same views.
    const AssetView& rv = s.relief_bake->asset->view();
    Playback rp(rv, s.run("fdi/relief").options());
    rp.blend(cams.front());
    const auto r0 = Clock::now();
    for (size_t i = 0; i < views; ++i) rp.blend(view(i));
    const double relief_s = seconds_since(r0) / double(views);
    s.report["relief"]["blend_ms"] = 1e3 * relief_s;
    s.report["relief"]["fdi_blend_ms"] = 1e3 * blend_s;
    s.report["relief"]["blend_cost_ratio"] = blend_s > 0 ? relief_s / blend_s : 0.0;
  }
  return Status::ok();
}

// Correctness of conventions, sampling and weights: the flat scene's capture cameras rendered
// from its asset reproduce their own photos.
Status flat_step(Study& s) {
  s.step("flat check: the flat wall's capture cameras rendered back against their own photos");
  CaptureOptions fo = s.co;
  fo.scene = SceneKind::flat;
  fo.frame_count = 0;
  fo.orbit_count = 0;
  auto flat = capture_scene(fo, s.progress);
  if (!flat) return flat.status();
  auto flat_bake = bake_capture(*flat, join_path(s.dir, "flat.mtex"), s.progress);
  if (!flat_bake) return flat_bake.status();
  json per_view = json::array();
  double worst = 1e300;
  PlaybackOptions po;
  po.blend.k = s.o.k;
  po.blend.fdi_width = s.o.fdi_width;
  for (size_t i = 0; i < flat->photo_cameras.size(); ++i) {
    const Camera& cam = flat->photo_cameras[i];
    const Frame fr = render_single_view(flat_bake->asset->view(), cam, po);
    const double p = std::min(kPsnrCap, psnr(fr.color, flat->photos[i], fr.coverage));
    worst = std::min(worst, p);
    per_view.push_back({{"camera", cam.name}, {"psnr", p}});
    if (s.o.write_images && i == 0) {
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/flat_" + cam.name + "_render.png"), fr.color));
      MACHTEX_RETURN_IF_ERROR(write_image_linear(join_path(s.dir, "images/flat_" + cam.name + "_photo.png"), flat->photos[i]));
    }
  }
  s.report["capture_views"] = {{"scene", "flat"}, {"mode", "fdi"}, {"weights", "ulr"}, {"psnr_min", worst}, {"views", per_view}};
  if (!s.o.relief) return Status::ok();
  // The flat wall is its own proxy: every true height is 0, so |h| is the estimator's error.
  s.step("flat relief: heights of the flat wall, whose true height is 0 everywhere");
  PipelineOptions rpo;
  rpo.relief.enabled = true;
  auto relief = bake_capture(*flat, join_path(s.dir, "flat-relief.mtex"), s.progress, rpo);
  if (!relief) return relief.status();
  const AssetView& rv = relief->asset->view();
  const double ts = std::max(1e-9, double(relief->report.texel_size));
  std::vector<double> abs_h(rv.texels.size);
  for (size_t r = 0; r < rv.texels.size; ++r) abs_h[r] = std::abs(height_of(rv, r));
  const size_t within = size_t(std::count_if(abs_h.begin(), abs_h.end(), [&](double a) { return a <= ts; }));
  s.report["relief"]["flat"] = {{"texels", abs_h.size()},
                                {"within_one_texel", abs_h.empty() ? 0.0 : double(within) / double(abs_h.size())},
                                {"p99_texels", percentile(abs_h, 99) / ts},
                                {"max_texels", percentile(abs_h, 100) / ts},
                                {"confident_texels", relief->report.relief_estimate.confident_texels},
                                {"self_check", self_check_json(relief->report.relief_estimate, rv.texels.size)}};
  return Status::ok();
}

// A scene that linear t_n blending exists for (the paper's §4.2-4.3 and §6.1), captured and baked
// like the façade (facade-light without exposure equalisation: the change of light is the point)
// and its path played in the main modes at half the frame size (popping is measured in texture
// space, independent of it). fdi and the strategies must stay as smooth as linear.
Result<json> play_scene(SceneKind kind, CaptureOptions co, int k, float fdi_width, const std::string& dir,
                        const ProgressFn& progress, std::string* table) {
  co.scene = kind;
  co.orbit_count = 0;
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
  const ExperimentOptions xo = measured(false);
  for (const char* key : kPathModes)
    runs.push_back(Run{key, std::make_unique<PathExperiment>(asset, options_for(key, k, fdi_width), xo)});
  PathScratch scratch;
  for (size_t f = 0; f < cap->path_cameras.size(); ++f) {
    scratch.next_frame();
    for (Run& r : runs) {
      auto m = r.experiment->play(cap->path_cameras[f], cap->path_frames[f], &scratch);
      if (!m) return m.status();
    }
    if (progress && !progress(to_string(kind), float(f + 1) / float(cap->path_cameras.size())))
      return Status::error("demo: cancelled");
  }
  const double linear_popping = find_run(runs, "linear").figures().popping.percentile_95;
  json modes;
  char line[256];
  std::snprintf(line, sizeof line, "%-16s", to_string(kind));
  *table += line;
  bool smooth = true;
  for (const Run& r : runs) {
    const PathFigures f = r.figures();
    json m = run_json(f);
    m.erase("per_frame");
    m.erase("transition_spurious_mean");
    const double pop = f.popping.percentile_95;
    const bool checked = r.key != "nearest" && r.key != "linear" && r.key != "fdi-paper";
    if (checked) {
      m["popping_ratio_to_linear"] = linear_popping > 0 ? pop / linear_popping : 0.0;
      m["as_smooth_as_linear"] = pop <= kAsSmoothAsLinear * linear_popping;
      smooth = smooth && pop <= kAsSmoothAsLinear * linear_popping;
    }
    modes[r.key] = m;
    std::snprintf(line, sizeof line, " %s %.4f/%.2f", r.key.c_str(), pop, f.psnr_mean());
    *table += line;
  }
  *table += smooth ? "  -> fdi and strategies within " + fmt("%g", kAsSmoothAsLinear) + "x linear's popping\n"
                   : "  -> NOT all within " + fmt("%g", kAsSmoothAsLinear) + "x linear's popping\n";
  return json{{"photos", cap->photos.size()},
              {"frames", cap->path_cameras.size()},
              {"frame_size", {co.frame_width, co.frame_height}},
              {"equalize_exposure", po.equalize_exposure},
              {"photo_sun_scales", cap->photo_sun_scales},
              {"modes", modes},
              {"fdi_and_strategies_as_smooth_as_linear", smooth}};
}

Status scenes_step(Study& s) {
  json scenes;
  for (SceneKind kind : {SceneKind::facade_levels, SceneKind::facade_specular, SceneKind::facade_light}) {
    s.step(std::string("scene ") + to_string(kind) + ": capture, bake and the path in the main modes");
    auto sj = play_scene(kind, s.co, s.o.k, s.o.fdi_width, s.dir, s.progress, &s.scene_table);
    if (!sj) return sj.status();
    scenes[to_string(kind)] = *sj;
  }
  s.report["scenes"] = scenes;
  return Status::ok();
}

// The seam strategies against the targets (only those played; needs their blend cost).
std::string targets_block(Study& s) {
  std::string t;
  char line[512];
  const PathFigures fdi = s.run("fdi").figures();
  const PathFigures nearest = s.run("nearest").figures();
  const PathFigures linear = s.run("linear").figures();
  const double fdi_pop = fdi.popping.percentile_95;
  json targets;
  for (const char* m : kStrategyModes) {
    if (!has_run(s.runs, m)) continue;
    if (t.empty())
      t = "\nstrategies against fdi (spurious, popping, transition: ratio to fdi; PSNR: difference; cost: blend time ratio)\n";
    const PathFigures r = s.run(m).figures();
    const json& cost_json = s.report["runtime"]["strategies"][m];
    const double spurious = r.spurious_mach_bands_mean() / std::max(1e-9, fdi.spurious_mach_bands_mean());
    const double popping = r.popping.percentile_95 / std::max(1e-9, fdi_pop);
    const double dpsnr = r.psnr_mean() - fdi.psnr_mean();
    const double transition = r.transition_spurious_mean() / std::max(1e-9, fdi.transition_spurious_mean());
    const double cost = cost_json["ratio_to_fdi"].get<double>();
    const bool met = spurious <= kTargetSpuriousRatio && popping <= kTargetPoppingRatio &&
                     dpsnr >= kTargetPsnrDifference && transition <= kTargetTransitionRatio && cost <= kTargetCostRatio;
    const double f1_gap = nearest.mach_f1_mean() - r.mach_f1_mean();
    const double psnr_gap = linear.psnr_mean() - r.psnr_mean();
    const bool smooth = r.popping.percentile_95 <= linear.popping.percentile_95;
    const bool stretch = f1_gap <= kStretchF1BelowNearest && psnr_gap <= kStretchPsnrBelowLinear && smooth;
    targets[m] = {{"spurious_ratio", spurious}, {"popping_ratio", popping}, {"psnr_difference", dpsnr},
                  {"transition_spurious_ratio", transition}, {"blend_cost_ratio", cost}, {"targets_met", met},
                  {"f1_below_nearest", f1_gap}, {"psnr_below_linear", psnr_gap}, {"stretch_met", stretch}};
    std::snprintf(line, sizeof line,
                  "%-12s spurious %.3f (<= %.2f)  popping %.3f (<= %.2f)  PSNR %+.2f dB (>= %g)  transition %.3f (<= %g)  "
                  "cost %.2f (<= %g; %.2f against fdi with t_n over as many cameras)  -> %s\n",
                  m, spurious, kTargetSpuriousRatio, popping, kTargetPoppingRatio, dpsnr, kTargetPsnrDifference, transition,
                  kTargetTransitionRatio, cost, kTargetCostRatio, cost_json["ratio_to_fdi_same_k"].get<double>(),
                  met ? "targets met" : "targets NOT met");
    t += line;
    std::snprintf(line, sizeof line,
                  "%-12s stretch: F1 %.3f below nearest (<= %g), PSNR %.2f dB below linear (<= %g), popping %s linear's -> %s\n",
                  "", f1_gap, kStretchF1BelowNearest, psnr_gap, kStretchPsnrBelowLinear, smooth ? "<=" : ">",
                  stretch ? "met" : "not met");
    t += line;
  }
  if (!targets.empty()) s.report["targets"] = targets;
  return t;
}

// One row of a path or orbit table: "label" and the figures; "fdi/relief" reads "fdi, relief",
// "fdi/volume-fine" "fdi, volume, 16x mesh".
std::string figures_row(std::string label, const PathFigures& r) {
  if (label.find("/volume-fine") != std::string::npos)
    label = label.substr(0, label.find('/')) + ", volume, " + std::to_string(kVolumeFineCuts) + "x mesh";
  else if (label.find('/') != std::string::npos && label.find("/angular") == std::string::npos &&
           label.find("/stateless") == std::string::npos)
    label = label.substr(0, label.find('/')) + ", " + label.substr(label.find('/') + 1);
  char line[256];
  std::snprintf(line, sizeof line, "%-25s %8.0f %9.0f %7.3f %8.3f %7.2f %7.4f %8.4f", label.c_str(), r.mach_bands_mean(),
                r.spurious_mach_bands_mean(), r.mach_f1_mean(), r.edge_fidelity_mean(), r.psnr_mean(), r.ssim_mean(),
                r.popping.percentile_95);
  return line;
}

std::string figures_header(const std::string& title, bool transition) {
  char line[256];
  std::snprintf(line, sizeof line, "\n%-25s %8s %9s %7s %8s %7s %7s %8s%s\n", title.c_str(), "mach", "spurious", "F1",
                "fidelity", "PSNR", "SSIM", "popping", transition ? " transition" : "");
  return line;
}

// The path tables: ulr weights (every mode run, the strategies stateless with --full, the
// relief rows), and with --full the angular weights.
std::string path_tables(Study& s) {
  std::string t;
  for (const char* weights : {"ulr", "angular"}) {
    const bool ulr = std::string(weights) == "ulr";
    if (!ulr && !s.o.full) break;
    t += figures_header(std::string("path, ") + weights + " weights", ulr);
    std::vector<std::string> keys;
    if (ulr) {
      for (const char* m : kPathModes)
        if (has_run(s.runs, m)) keys.push_back(m);
      if (s.o.full)
        for (const char* m : kStrategyModes) keys.push_back(std::string(m) + "/stateless");
      if (s.relief_bake)
        for (const char* m : kMainModes) keys.push_back(std::string(m) + "/relief");
      if (s.volume_bake) {
        for (const std::string& m : volume_modes(s.runs)) keys.push_back(m + "/volume");
        keys.push_back("fdi/volume-fine");
      }
    } else {
      keys = {"nearest/angular", "linear/angular", "fdi/angular"};
    }
    for (const std::string& key : keys) {
      const PathFigures r = s.run(key).figures();
      t += figures_row(key.substr(0, key.find("/angular")), r);
      if (ulr) t += fmt(" %10.0f", r.transition_spurious_mean());
      t += "\n";
    }
  }
  return t;
}

std::string orbit_table(const Study& s) {
  if (s.orbit_runs.empty()) return "";
  std::string t =
      figures_header("orbit (" + std::to_string(s.cap->orbit_cameras.size()) + " frames off the path)", false);
  for (const Run& run : s.orbit_runs) t += figures_row(run.key, run.figures()) + "\n";
  return t;
}

// The cross-fade in one line: the mean Mach band count over the blends strictly between the two
// photos (at alpha 0.5 the two methods coincide by construction: equal weights split t_m evenly),
// against the photos' own counts.
std::string crossfade_line(const Study& s) {
  const json& xf = s.report["crossfade"];
  const std::vector<double> lin = xf["linear"], fd = xf["fdi"];
  const auto inner_mean = [](const std::vector<double>& v) {
    return v.size() > 2 ? std::accumulate(v.begin() + 1, v.end() - 1, 0.0) / double(v.size() - 2) : 0.0;
  };
  char line[256];
  std::snprintf(line, sizeof line,
                "\ncross-fade of two photos (paper Fig. 5), Mach band pixels over 0 < alpha < 1: linear %.0f, fdi %.0f "
                "(the photos alone: %.0f and %.0f)\n",
                inner_mean(lin), inner_mean(fd), lin.front(), lin.back());
  return line;
}

// The relief bake's two lines: heights, costs, and the self-check.
std::string relief_lines(const Study& s) {
  const json& rl = s.report["relief"];
  char line[512];
  std::snprintf(line, sizeof line,
                "relief: heights within +-%.3g m, |h - h_true| median %.3g m (%.1f texels), p90 %.3g m; bake %.1f s "
                "(relief %.1f s) vs %.1f s, %.1f MB vs %.1f MB; fdi blend %.1f ms vs %.1f ms (x%.2f)\n",
                rl["bake"]["range"].get<double>(), rl["height_error"]["median"].get<double>(),
                rl["height_error"]["median_texels"].get<double>(), rl["height_error"]["p90"].get<double>(),
                rl["bake"]["seconds"].get<double>(), rl["bake"]["relief_seconds"].get<double>(),
                rl["bake"]["plain_seconds"].get<double>(), rl["bake"]["asset_bytes"].get<double>() / 1e6,
                rl["bake"]["plain_asset_bytes"].get<double>() / 1e6, rl["blend_ms"].get<double>(),
                rl["fdi_blend_ms"].get<double>(), rl["blend_cost_ratio"].get<double>());
  std::string t = line;
  const json& sc = rl["self_check"];
  std::snprintf(line, sizeof line,
                "relief self-check: %zu of %zu regions (%.1f%% of texels) keep heights; held-out RMS luma %.4f on "
                "the proxy, %.4f with every height, %.4f as kept\n",
                sc["kept_regions"].get<size_t>(), sc["regions"].get<size_t>(), 100.0 * sc["kept_texel_share"].get<double>(),
                sc["heldout_rms_proxy"].get<double>(), sc["heldout_rms_relief"].get<double>(),
                sc["heldout_rms_kept"].get<double>());
  return t + line;
}

// The flat scene's lines (capture views, and its relief with --full) and the holes' with --full.
std::string flat_and_holes_lines(const Study& s) {
  char line[512];
  std::snprintf(line, sizeof line, "flat scene capture views: min PSNR %.2f dB\n",
                s.report["capture_views"]["psnr_min"].get<double>());
  std::string t = line;
  if (s.report.contains("relief") && s.report["relief"].contains("flat")) {
    const json& fl = s.report["relief"]["flat"];
    std::snprintf(line, sizeof line,
                  "flat scene relief: |h| <= 1 texel for %.2f%% of texels (p99 %.2f, max %.2f texels); %zu of %zu "
                  "regions keep heights\n",
                  100.0 * fl["within_one_texel"].get<double>(), fl["p99_texels"].get<double>(), fl["max_texels"].get<double>(),
                  fl["self_check"]["kept_regions"].get<size_t>(), fl["self_check"]["regions"].get<size_t>());
    t += line;
  }
  if (s.report.contains("holes")) {
    const json& h = s.report["holes"];
    std::snprintf(line, sizeof line,
                  "holes (%zu texels made unseen, fdi): filled PSNR %.2f dB over %.0f px/frame vs %.2f dB from the photos there; fill %.1f ms/view\n",
                  h["texels"].get<size_t>(), h["psnr_filled_mean"].get<double>(), h["filled_pixels_mean"].get<double>(),
                  h["psnr_photos_same_pixels_mean"].get<double>(), h["fill_ms"].get<double>());
    t += line;
  }
  return t;
}

// The short human summary.
std::string summary_table(Study& s, double total) {
  const DemoOptions& o = s.o;
  const PipelineReport& br = s.bake->report;
  std::string t;
  char line[256];
  std::snprintf(line, sizeof line, "machtex demo: %s, %zu photos %dx%d, %zu frames %dx%d, atlas %dx%d (%zu texels)\n",
                s.cap->scene.name.c_str(), s.cap->photos.size(), s.co.photo_width, s.co.photo_height,
                s.cap->path_cameras.size(), s.co.frame_width, s.co.frame_height, br.atlas_width, br.atlas_height,
                br.valid_texels);
  t += line;
  std::snprintf(line, sizeof line, "bake: %.2f s, %.1f M rays/s (raw Embree %.1f M/s single, %.1f M/s packets), %.1f MB\n",
                br.total_seconds, s.rays_per_second / 1e6, s.raw1 / 1e6, s.raw16 / 1e6, s.bake->file_bytes / 1e6);
  t += line;
  t += path_tables(s) + orbit_table(s) + crossfade_line(s) + targets_block(s);
  if (o.full) {
    t += "\nfdi width sweep (ulr): ";
    for (float width : o.width_sweep) {
      const PathFigures r = s.run(width == o.fdi_width ? "fdi" : "fdi@" + fmt("%g", width)).figures();
      std::snprintf(line, sizeof line, "W %g: F1 %.3f pop %.4f; ", width, r.mach_f1_mean(), r.popping.percentile_95);
      t += line;
    }
    t += "\n";
  }
  const json& rt = s.report["runtime"];
  std::snprintf(line, sizeof line, "runtime: %.1f views/s blend (%.1f ms), render %.1f ms; blend %.2f GB/s vs memcpy %.2f GB/s\n",
                rt["views_per_second"].get<double>(), rt["blend_ms"].get<double>(), rt["render_ms"].get<double>(),
                rt["blend_bytes_per_second"].get<double>() / 1e9, rt["memcpy_bytes_per_second"].get<double>() / 1e9);
  t += line;
  if (s.relief_bake) t += relief_lines(s);
  if (s.volume_bake) {
    const json& vb = s.report["volume"]["bake"];
    std::snprintf(line, sizeof line,
                  "volume: %zu voxels in %zu bricks (%zu atlas texels); bake %.1f s vs %.1f s, %.1f vs %.1f bytes per "
                  "sample; also drawn on the proxy cut %dx finer (%zu triangles)\n",
                  vb["voxels"].get<size_t>(), vb["bricks"].get<size_t>(), vb["atlas_texels"].get<size_t>(),
                  vb["seconds"].get<double>(), vb["atlas_seconds"].get<double>(), vb["bytes_per_sample"].get<double>(),
                  vb["atlas_bytes_per_sample"].get<double>(), kVolumeFineCuts, vb["fine_mesh_triangles"].get<size_t>());
    t += line;
  }
  t += flat_and_holes_lines(s);
  if (!s.scene_table.empty()) t += "\nscenes (popping/PSNR per mode):\n" + s.scene_table;
  t += fmt("total %.1f s (", total);
  bool first = true;
  for (const auto& [name, seconds] : s.report["step_seconds"].items()) {
    std::snprintf(line, sizeof line, "%s%s %.1f", first ? "" : ", ", name.c_str(), seconds.get<double>());
    t += line;
    first = false;
  }
  t += "); report " + join_path(s.dir, "report.json") + "\n";
  if (!o.full) t += "(machtex demo --full runs the whole study: fdi-paper, the seam strategies, the angular weights, the width sweep, holes and three more scenes)\n";
  return t;
}

}  // namespace

const std::vector<std::string>& demo_extra_mode_names() {
  static const std::vector<std::string> names = {"fdi-paper", "fdi+smooth", "fdi+cut"};
  return names;
}

Status validate(const DemoOptions& o) {
  if (o.k < 1 || o.k > kMaxBlendCameras)
    return Status::error("k (cameras blended) must be between 1 and " + std::to_string(kMaxBlendCameras) + ", not " +
                         std::to_string(o.k));
  if (!(o.fdi_width >= 0) || !std::isfinite(o.fdi_width)) return Status::error("fdi width must be a finite number >= 0");
  const auto& names = demo_extra_mode_names();
  for (const std::string& m : o.extra_modes)
    if (std::find(names.begin(), names.end(), m) == names.end())
      return Status::error("mode '" + m + "' is not one of nearest, linear, fdi, fdi-paper, fdi+smooth, fdi+cut");
  for (float w : o.width_sweep)
    if (!(w >= 0) || !std::isfinite(w)) return Status::error("the fdi width sweep takes finite widths >= 0");
  return Status::ok();
}

Result<DemoResult> run_demo(const DemoOptions& o, const ProgressFn& progress, const DemoStepFn& step) {
  MACHTEX_RETURN_IF_ERROR(validate(o));
  const auto t_start = Clock::now();
  Study s{o, progress, step, o.out_dir, json::object(), {}, {}, {}, {}, {}, {}, 0, 0, 0, {}, {}, {}};
  MACHTEX_RETURN_IF_ERROR(make_directories(s.dir));
  MACHTEX_RETURN_IF_ERROR(make_directories(join_path(s.dir, "images")));

  // Each step, timed (report.step_seconds).
  json step_seconds = json::object();
  auto run_step = [&](const char* name, const std::function<Status(Study&)>& fn) {
    const auto t0 = Clock::now();
    Status st = fn(s);
    step_seconds[name] = seconds_since(t0);
    return st;
  };
  MACHTEX_RETURN_IF_ERROR(run_step("capture", capture_step));
  MACHTEX_RETURN_IF_ERROR(run_step("bake", bake_step));
  MACHTEX_RETURN_IF_ERROR(run_step("crossfade", crossfade_step));
  MACHTEX_RETURN_IF_ERROR(run_step("path", [](Study& st) {
    plan_runs(st);
    MACHTEX_RETURN_IF_ERROR(play_path(st));
    return path_report(st);
  }));
  MACHTEX_RETURN_IF_ERROR(run_step("orbit", orbit_step));
  if (o.full) MACHTEX_RETURN_IF_ERROR(run_step("holes", holes_step));
  MACHTEX_RETURN_IF_ERROR(run_step("runtime", runtime_step));
  MACHTEX_RETURN_IF_ERROR(run_step("flat", flat_step));
  if (o.full && o.scenes) MACHTEX_RETURN_IF_ERROR(run_step("scenes", scenes_step));
  s.report["step_seconds"] = step_seconds;

  const double total = seconds_since(t_start);
  s.report["seconds"] = total;
  s.report["quick"] = o.quick;
  s.report["full"] = o.full;
  DemoResult result;
  result.report_path = join_path(s.dir, "report.json");
  result.seconds = total;
  result.table = summary_table(s, total);  // also adds report["targets"]
  MACHTEX_RETURN_IF_ERROR(write_file_atomically(result.report_path, s.report.dump(2) + "\n"));
  s.step("done in " + fmt("%.1f", total) + " s: " + result.report_path);
  return result;
}

}  // namespace machtex
