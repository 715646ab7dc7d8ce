#include "bake/eval/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "atlas/texel_size.h"
#include "bake/image_filters.h"
#include "geometry/ray_scene.h"
#include "runtime/asset.h"
#include "runtime/check.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"
#include "runtime/timing.h"

namespace machtex {

namespace {


// Bilinear taps whose weight is below this do not make a pixel depend on a masked source pixel
// (with zero distortion, rounding leaves weights of ~1e-13 on the neighbours).
constexpr float kNegligibleWeight = 1e-6f;

// The side-by-side image, sRGB-encoded: photo | render | 4 x |difference| (inside the mask;
// dark blue outside it, so that "no difference" and "not measured" look different).
Image side_by_side(const Image& photo_srgb, const Image& render_linear, const std::vector<uint8_t>& mask) {
  const int w = photo_srgb.width, h = photo_srgb.height;
  const Image render = fast_srgb_encode(render_linear);
  Image out(3 * w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const glm::vec3 p = photo_srgb.rgb(x, y), r = render.rgb(x, y);
      out.set_rgb(x, y, p);
      out.set_rgb(w + x, y, r);
      out.set_rgb(2 * w + x, y, mask[i] ? glm::min(glm::vec3(1.f), 4.f * glm::abs(r - p)) : glm::vec3(0.f, 0.f, 0.25f));
    }
  return out;
}

template <class Get>
double mean_of(const std::vector<ViewEval>& views, Get get, bool finite_only = false) {
  double sum = 0;
  size_t n = 0;
  for (const ViewEval& v : views) {
    if (v.skipped) continue;
    const double x = get(v);
    if (finite_only && !std::isfinite(x)) continue;
    sum += x;
    ++n;
  }
  if (n == 0) return finite_only ? std::numeric_limits<double>::infinity() : 0.0;
  return sum / double(n);
}

}  // namespace

Camera pinhole_camera(const Camera& camera) {
  Camera c = camera;
  c.distortion = Distortion{};
  return c;
}

PinholePhoto undistort_to_pinhole(const Image& photo, const Camera& camera, const std::vector<uint8_t>* mask) {
  MACHTEX_CHECK_EQ(photo.width, camera.width);
  MACHTEX_CHECK_EQ(photo.height, camera.height);
  const int w = camera.width, h = camera.height, ch = photo.channels;
  if (mask && mask->empty()) mask = nullptr;
  if (mask) MACHTEX_CHECK_EQ(mask->size(), photo.pixel_count());
  PinholePhoto out;
  out.image = Image(w, h, ch, 0.f);
  out.valid.assign(size_t(w) * h, 0);
  std::vector<size_t> row_valid(size_t(h), 0);
  parallel_for(size_t(h), 8, [&](size_t y_begin, size_t y_end) {
    for (size_t yy = y_begin; yy < y_end; ++yy) {
      const int y = int(yy);
      for (int x = 0; x < w; ++x) {
        const double ny = (y + 0.5 - camera.cy) / camera.fy;
        const double nx = (x + 0.5 - camera.cx - camera.skew * ny) / camera.fx;
        const glm::dvec2 d = camera.distortion.apply({nx, ny});
        const double sx = camera.fx * d.x + camera.skew * d.y + camera.cx, sy = camera.fy * d.y + camera.cy;
        if (!(sx >= 0 && sx <= w && sy >= 0 && sy <= h)) continue;  // also NaN
        // Pixel-index space: pixel i's centre is at i.
        const double u = sx - 0.5, v = sy - 0.5;
        const int x0 = int(std::floor(u)), y0 = int(std::floor(v));
        const float ax = float(u - x0), ay = float(v - y0);
        const int xs[2] = {std::clamp(x0, 0, w - 1), std::clamp(x0 + 1, 0, w - 1)};
        const int ys[2] = {std::clamp(y0, 0, h - 1), std::clamp(y0 + 1, 0, h - 1)};
        const float wx[2] = {1.f - ax, ax}, wy[2] = {1.f - ay, ay};
        bool usable = true;
        if (mask)
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
              if (wx[i] * wy[j] > kNegligibleWeight && !(*mask)[size_t(ys[j]) * w + xs[i]]) usable = false;
        if (!usable) continue;
        float* dst = &out.image.pixels[(size_t(y) * w + x) * ch];
        for (int j = 0; j < 2; ++j)
          for (int i = 0; i < 2; ++i) {
            const float wt = wx[i] * wy[j];
            const float* src = &photo.pixels[(size_t(ys[j]) * w + xs[i]) * ch];
            for (int c = 0; c < ch; ++c) dst[c] += wt * src[c];
          }
        out.valid[size_t(y) * w + x] = 1;
        ++row_valid[yy];
      }
    }
  });
  for (size_t n : row_valid) out.valid_count += n;
  return out;
}

Status validate(const EvalOptions& o) {
  if (o.every < 1) return Status::error("every must be at least 1 (evaluate every K-th camera), not " + std::to_string(o.every));
  if (o.blend.k < 1 || o.blend.k > kMaxBlendCameras)
    return Status::error("k must be between 1 and " + std::to_string(kMaxBlendCameras));
  if (!(o.blend.fdi_width >= 0) || !std::isfinite(o.blend.fdi_width))
    return Status::error("the fdi width must be a finite number >= 0");
  if (o.play_mesh.triangle_count() > 0 && !o.pipeline.volume)
    return Status::error("only a volume bake plays on another mesh (--texture-space volume)");
  if (o.play_mesh.triangle_count() > 0) MACHTEX_RETURN_IF_ERROR(validate(o.play_mesh, "the mesh to play on"));
  if (!(o.volume_reach >= 0) || !std::isfinite(o.volume_reach))
    return Status::error("the volume reach must be a finite number of voxels >= 0");
  return Status::ok();
}

namespace {

// Identical images have an infinite PSNR; a view's is capped here so that means stay finite.
constexpr double kMaxPsnr = 99.0;

Status check_eval_inputs(const std::vector<Camera>& cameras, const std::vector<Image>& photos,
                         const EvalOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  if (cameras.size() < 2)
    return Status::error("leave-one-out needs at least 2 cameras, the camera set has " + std::to_string(cameras.size()));
  if (photos.size() != cameras.size()) return Status::error("one photo per camera is needed");
  const std::vector<std::vector<uint8_t>>& masks = options.pipeline.masks;
  if (!masks.empty() && masks.size() != cameras.size())
    return Status::error("one mask (or none) per camera is needed");
  for (size_t i = 0; i < cameras.size(); ++i) {
    MACHTEX_RETURN_IF_ERROR(validate(cameras[i]));
    if (photos[i].width != cameras[i].width || photos[i].height != cameras[i].height)
      return Status::error("camera '" + cameras[i].name + "': its photo does not have the camera's size");
  }
  return Status::ok();
}

// The bake of every camera but `held` (options `po`, their masks taken from it), in memory; its
// times go to `view` and `result`, the atlas's figures to `result`.
Result<Asset> bake_without(const Mesh& proxy, const std::vector<Camera>& cameras, const std::vector<Image>& photos,
                           const PipelineOptions& po, size_t held, ViewEval* view, EvalResult* result) {
  const auto t0 = Clock::now();
  const std::vector<std::vector<uint8_t>>& masks = po.masks;
  std::vector<Camera> rest_cameras;
  std::vector<Image> rest_photos;
  PipelineOptions rest = po;
  rest.masks.clear();
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (i == held) continue;
    rest_cameras.push_back(cameras[i]);
    rest_photos.push_back(photos[i]);
    if (!masks.empty()) rest.masks.push_back(masks[i]);
  }
  PipelineReport report;
  auto data = bake_proxy_in_memory(proxy, rest_cameras, rest_photos, rest, {}, &report);
  if (!data) return Status::error("bake without camera '" + cameras[held].name + "': " + data.message());
  rest_photos.clear();
  result->atlas_width = report.atlas_width;
  result->atlas_height = report.atlas_height;
  result->valid_texels = report.valid_texels;
  result->volume = po.volume;
  Asset asset = Asset::from_data(std::move(*data));
  view->bake_seconds = seconds_since(t0);
  view->atlas_seconds = report.atlas_seconds;
  view->split_seconds = report.stats.split_seconds;
  view->exposure_seconds = report.exposure_seconds;
  view->sampling_seconds = report.stats.sampling_seconds;
  result->bake_seconds += view->bake_seconds;
  return asset;
}

// Renders the held-out camera `cam` (photo `photo`, mask `mask` or null) from `asset` in every
// evaluated mode and measures each against the photo, into `view`; a view with nothing to
// measure is marked skipped. Writes the side-by-side images when options.image_dir is set (made
// once: `image_dir_made`).
Status measure_view(const Asset& asset, const Camera& cam, const Image& photo, const std::vector<uint8_t>* mask_in,
                    const EvalOptions& options, ViewEval* view, bool* image_dir_made) {
  const auto t0 = Clock::now();
  PlaybackOptions playback;
  playback.blend = options.blend;
  playback.render.volume_reach = options.volume_reach;
  const Mesh& drawn = options.play_mesh;
  if (drawn.triangle_count() > 0)
    playback.mesh = {{drawn.positions.data(), drawn.positions.size()}, {}, {drawn.indices.data(), drawn.indices.size()}};
  const Camera pinhole = pinhole_camera(cam);
  const PinholePhoto truth = undistort_to_pinhole(photo, cam, mask_in);
  std::optional<TruthFrame> prepared;
  // The hole-fill plan depends on the asset only: once for the modes of this view.
  std::unique_ptr<HoleFill> holes;
  if (playback.holes == HoleMode::fill && unseen_texel_count(asset.view()) > 0)
    holes = std::make_unique<HoleFill>(asset.view());
  for (int m = 0; m < kEvalModeCount && !view->skipped; ++m) {
    playback.blend.mode = kEvalModes[size_t(m)];
    auto tr = Clock::now();
    Frame frame = render_single_view(asset.view(), pinhole, playback, nullptr, holes.get());
    view->render_seconds += seconds_since(tr);
    std::vector<uint8_t> mask(frame.coverage.size());
    size_t proxy_pixels = 0, covered = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
      mask[i] = frame.coverage[i] && truth.valid[i];
      covered += mask[i];
      proxy_pixels += frame.proxy[i] != 0;
    }
    // Coverage depends on the geometry and on which texels are seen, not on the mode: the
    // photo's side is prepared once per view unless a mode's mask differs.
    if (!prepared || mask != prepared->mask) prepared = prepare_truth_frame(truth.image, std::move(mask), options.metrics);
    view->proxy_pixels = proxy_pixels;
    view->coverage_pixels = covered;
    view->eroded_pixels = prepared->bands.eroded_count;
    view->photo_mach_bands = prepared->bands.count;
    if (prepared->bands.eroded_count == 0) {
      view->skipped = true;
      view->skip_reason = covered == 0 ? (proxy_pixels == 0 ? "the proxy is not in view"
                                                            : "no remaining camera sees the proxy's visible part")
                                       : "the coverage mask is empty once eroded by " +
                                             std::to_string(mach_erosion_radius(options.metrics)) + " px";
      break;
    }
    const FrameMetrics fm = measure_frame(frame.color, *prepared, options.metrics);
    ModeMetrics& mm = view->modes[size_t(m)];
    mm.psnr = std::min(kMaxPsnr, fm.psnr);
    mm.ssim = fm.ssim;
    mm.mach_bands = double(fm.mach.count);
    mm.spurious = double(fm.mach.spurious);
    mm.missing = double(fm.mach.missing);
    mm.mach_f1 = fm.mach.f1;
    mm.edge_fidelity = fm.mach.edge_fidelity;
    if (!options.image_dir.empty()) {
      if (!*image_dir_made) {
        MACHTEX_RETURN_IF_ERROR(make_directories(options.image_dir));
        *image_dir_made = true;
      }
      const std::string path = join_path(options.image_dir, cam.name + "_" + to_string(kEvalModes[size_t(m)]) + ".png");
      MACHTEX_RETURN_IF_ERROR(write_image_raw8(path, side_by_side(prepared->srgb, frame.color, prepared->mask)));
    }
  }
  view->metric_seconds = seconds_since(t0) - view->render_seconds;
  if (view->skipped) view->modes = {};
  return Status::ok();
}

// The means over the measured views, per mode (edge fidelity over the finite ones).
void mean_over_views(EvalResult* result) {
  for (size_t m = 0; m < size_t(kEvalModeCount); ++m) {
    ModeMetrics& mean = result->mean[m];
    const std::vector<ViewEval>& views = result->views;
    mean.psnr = mean_of(views, [m](const ViewEval& v) { return v.modes[m].psnr; });
    mean.ssim = mean_of(views, [m](const ViewEval& v) { return v.modes[m].ssim; });
    mean.mach_bands = mean_of(views, [m](const ViewEval& v) { return v.modes[m].mach_bands; });
    mean.spurious = mean_of(views, [m](const ViewEval& v) { return v.modes[m].spurious; });
    mean.missing = mean_of(views, [m](const ViewEval& v) { return v.modes[m].missing; });
    mean.mach_f1 = mean_of(views, [m](const ViewEval& v) { return v.modes[m].mach_f1; });
    mean.edge_fidelity = mean_of(views, [m](const ViewEval& v) { return v.modes[m].edge_fidelity; }, true);
  }
}

}  // namespace

Result<EvalResult> evaluate_leave_one_out(const Mesh& proxy, const std::vector<Camera>& cameras,
                                          const std::vector<Image>& photos, const EvalOptions& options,
                                          const ProgressFn& progress) {
  const auto t_start = Clock::now();
  MACHTEX_RETURN_IF_ERROR(check_eval_inputs(cameras, photos, options));

  EvalResult result;
  PipelineOptions po = options.pipeline;
  if (po.texel_size == 0) {
    auto scene = RayScene::build(proxy);
    if (!scene) return Status::error("proxy: " + scene.message());
    auto derived = derive_texel_size(proxy, *scene, cameras);
    if (!derived) return Status::error("proxy: " + derived.message());
    po.texel_size = *derived;
    result.texel_size_derived = true;
  }
  result.texel_size = po.texel_size;

  const std::vector<std::vector<uint8_t>>& masks = options.pipeline.masks;
  const size_t n = cameras.size(), step = size_t(options.every);
  const size_t evaluated = (n + step - 1) / step;
  bool image_dir_made = false;
  for (size_t held = 0; held < n; held += step) {
    const Camera& cam = cameras[held];
    ViewEval view;
    view.name = cam.name;
    view.camera = int(held);
    Result<Asset> asset = bake_without(proxy, cameras, photos, po, held, &view, &result);
    if (!asset) return asset.status();
    const std::vector<uint8_t>* mask = masks.empty() || masks[held].empty() ? nullptr : &masks[held];
    MACHTEX_RETURN_IF_ERROR(measure_view(*asset, cam, photos[held], mask, options, &view, &image_dir_made));
    result.measured_views += !view.skipped;
    result.views.push_back(std::move(view));
    if (progress && !progress("eval", float(result.views.size()) / float(evaluated)))
      return Status::error("cancelled");
  }
  if (result.measured_views == 0)
    return Status::error("no evaluated view could be measured (" + result.views.front().name + ": " +
                         result.views.front().skip_reason + ")");
  mean_over_views(&result);
  result.seconds = seconds_since(t_start);
  return result;
}

}  // namespace machtex
