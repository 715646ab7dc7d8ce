#include "bake/pipeline.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "atlas/texel_size.h"
#include "bake/detail/photo_files.h"
#include "bake/detail/sampling.h"
#include "bake/photo_cache.h"
#include "bake/photos.h"
#include "geometry/ray_scene.h"
#include "runtime/check.h"
#include "runtime/image.h"
#include "runtime/timing.h"

namespace machtex {

namespace {
std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

namespace {

// The bake between the atlas (and seam map) and the asset's options: the photos in memory or
// streamed from their files.
using BakeStage =
    std::function<Result<AssetData>(const Atlas&, const RayScene&, const BakeOptions&, PipelineReport*)>;
// The photos' sRGB luma for the relief sweep, one per camera (read only when relief is on).
using LumaSource = std::function<Result<std::vector<LumaImage>>()>;

}  // namespace

namespace detail {
LumaImage luma_of(const float* rgb, int width, int height, int channels) {
  LumaImage l;
  l.width = width;
  l.height = height;
  l.y.resize(size_t(width) * height);
  for (size_t i = 0; i < l.y.size(); ++i) {
    const float* p = rgb + i * size_t(channels);
    const float r = linear_to_srgb_fast(p[0]);
    const float g = channels >= 3 ? linear_to_srgb_fast(p[1]) : r, b = channels >= 3 ? linear_to_srgb_fast(p[2]) : r;
    l.y[i] = uint8_t(std::clamp(0.2126f * r + 0.7152f * g + 0.0722f * b, 0.f, 1.f) * 255.f + 0.5f);
  }
  return l;
}
}  // namespace detail

namespace {

// The relief estimate's figures in the asset's bake options (`machtex info` shows them).
void add_relief_figures(const ReliefEstimate& e, std::vector<std::pair<std::string, std::string>>* options) {
  options->push_back({"relief_range", number(e.range)});
  options->push_back({"relief.regions", std::to_string(e.regions)});
  options->push_back({"relief.kept_regions", std::to_string(e.kept_regions)});
  options->push_back({"relief.kept_texels", std::to_string(e.kept_texels)});
  options->push_back({"relief.heldout_rms_proxy", number(e.heldout_rms_proxy)});
  options->push_back({"relief.heldout_rms_relief", number(e.heldout_rms_relief)});
  options->push_back({"relief.heldout_rms_kept", number(e.heldout_rms_kept)});
}

Status check_disk(const PipelineOptions::DiskCheck& disk, uint64_t needed, PipelineReport* rep) {
  uint64_t free_bytes = 0;
  if (disk.free_space) {
    auto f = disk.free_space(disk.folder);
    if (!f) return f.status();
    free_bytes = *f;
  } else {
    std::error_code ec;
    const auto space = std::filesystem::space(disk.folder, ec);
    if (ec) return Status::error(disk.folder + ": cannot read its free space (" + ec.message() + ")");
    free_bytes = space.available;
  }
  rep->estimated_asset_bytes = needed;
  rep->free_bytes = free_bytes;
  if (needed + disk.keep_free_bytes <= free_bytes) return Status::ok();
  auto gb = [](uint64_t bytes) {
    char buf[32];
    const double v = double(bytes) / 1e9;
    std::snprintf(buf, sizeof buf, v >= 100 ? "%.0f GB" : "%.3g GB", v);
    return std::string(buf);
  };
  return Status::error("needs about " + gb(needed) + " in " + disk.folder +
                       (disk.keep_free_bytes > 0 ? " (and " + gb(disk.keep_free_bytes) + " kept free)" : "") +
                       ", only " + gb(free_bytes) + " free");
}

Result<AssetData> run_pipeline(const Mesh& proxy, const std::vector<Camera>& cameras, const PipelineOptions& options,
                               bool masked, const BakeStage& bake_stage, const LumaSource& lumas,
                               const ProgressFn& progress, PipelineReport* report, Atlas* atlas_out,
                               std::optional<RayScene>* scene_out) {
  const auto t0 = Clock::now();
  auto plan = make_bake_plan(proxy, cameras, options, masked);
  if (!plan) return plan.status();
  PipelineReport rep = plan->report;
  if (!options.disk.folder.empty()) {
    const uint64_t needed = estimate_asset_bytes(plan->atlas, cameras, options.bake, plan->frame.seam_crossings.size(),
                                                 plan->frame.texel_charts.size()) +
                            (options.relief.enabled ? plan->atlas.texels.size() * sizeof(float) + 4096 : 0);
    MACHTEX_RETURN_IF_ERROR(check_disk(options.disk, needed, &rep));
  }

  if (options.relief.enabled) {
    auto luma = lumas();
    if (!luma) return luma.status();
    MACHTEX_RETURN_IF_ERROR(estimate_plan_relief(cameras, options.relief, *luma, progress, &*plan));
    rep.relief = plan->report.relief;
    rep.relief_estimate = plan->report.relief_estimate;
  }
  BakeOptions bake = options.bake;
  bake.relief_heights = std::move(plan->relief_heights);
  bake.relief_range = plan->relief_range;
  auto asset = bake_stage(plan->atlas, *plan->scene, bake, &rep);
  if (!asset) return asset.status();
  asset->texel_charts = std::move(plan->frame.texel_charts);
  asset->seam_crossings = std::move(plan->frame.seam_crossings);
  asset->seam_radius = plan->frame.seam_radius;
  asset->bake_options = std::move(plan->frame.bake_options);
  rep.total_seconds = seconds_since(t0);
  if (report) *report = rep;
  if (atlas_out) *atlas_out = std::move(plan->atlas);
  if (scene_out) scene_out->emplace(std::move(*plan->scene));
  return asset;
}

}  // namespace

Status estimate_plan_relief(const std::vector<Camera>& cameras, const ReliefBakeOptions& options,
                            const std::vector<LumaImage>& lumas, const ProgressFn& progress, BakePlan* plan) {
  auto est = estimate_relief(plan->atlas, plan->frame.texel_charts, plan->frame.seam_crossings, plan->frame.seam_radius,
                             *plan->scene, cameras, lumas, options, progress);
  if (!est) return est.status();
  // Heights only where the self-check kept some: otherwise the asset is the plain bake's.
  const bool any = std::any_of(est->heights.begin(), est->heights.end(), [](float h) { return h != 0.f; });
  plan->relief_heights.clear();
  plan->relief_range = 0.f;
  if (any) {
    plan->relief_heights = std::move(est->heights);
    plan->relief_range = est->range;
  }
  est->heights.clear();
  plan->report.relief = true;
  plan->report.relief_estimate = *est;
  add_relief_figures(*est, &plan->frame.bake_options);
  return Status::ok();
}

Result<std::vector<LumaImage>> read_photo_lumas(const std::vector<Camera>& cameras, const PhotoFileOptions& files,
                                                const BakeOptions& options) {
  auto opened = detail::PhotoFiles::open(cameras, 0, cameras.size(), files, options);
  if (!opened) return opened.status();
  std::vector<LumaImage> out(cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) MACHTEX_RETURN_IF_ERROR((*opened)->read_luma(i, &out[i]));
  return out;
}

Result<BakePlan> make_bake_plan(const Mesh& proxy, const std::vector<Camera>& cameras, const PipelineOptions& options,
                                bool masked) {
  BakePlan plan;
  PipelineReport& rep = plan.report;
  const auto t0 = Clock::now();
  MACHTEX_RETURN_IF_ERROR(validate(options.bake));
  if (options.relief.enabled) MACHTEX_RETURN_IF_ERROR(validate(options.relief));
  if (!(options.texel_size >= 0) || !std::isfinite(options.texel_size))
    return Status::error("texel size must be a positive number of metres (or 0 to derive it)");
  auto scene = RayScene::build(proxy);
  if (!scene) return Status::error("proxy: " + scene.message());
  rep.scene_seconds = seconds_since(t0);

  auto t1 = Clock::now();
  float texel_size = options.texel_size;
  if (texel_size == 0) {
    auto derived = derive_texel_size(proxy, *scene, cameras);
    if (!derived) return Status::error("proxy: " + derived.message());
    texel_size = *derived;
    rep.texel_size_derived = true;
  }
  rep.texel_size = texel_size;
  rep.texel_size_seconds = seconds_since(t1);

  t1 = Clock::now();
  AtlasOptions ao = options.atlas;
  ao.texel_size = texel_size;
  Result<Atlas> atlas = Status::error("no atlas");
  if (!options.volume) {
    atlas = build_atlas(proxy, ao);
  } else {
    auto voxels = options.surface_voxels ? options.surface_voxels(texel_size) : surface_voxels(proxy, texel_size);
    atlas = voxels ? build_volume_atlas(proxy, texel_size, std::move(*voxels)) : Result<Atlas>(voxels.status());
  }
  if (!atlas) return atlas.status();
  rep.atlas_seconds = seconds_since(t1);
  rep.atlas_width = atlas->width;
  rep.atlas_height = atlas->height;
  rep.valid_texels = atlas->texels.size();
  rep.generated_uvs = atlas->generated_uvs;
  rep.uv_note = atlas->uv_note;

  // The seam map depends on the atlas alone; built before any photo, so that the disk check
  // knows its size.
  t1 = Clock::now();
  SeamMapData seams = options.volume ? SeamMapData{}  // voxels: their neighbours are the grid's
                                     : build_seam_map(atlas->mesh, atlas->width, atlas->height, atlas->texels, options.seams);
  rep.charts = seams.chart_count;
  rep.seam_edges = seams.seam_edges;
  const bool with_seams = seams.seam_edges > 0;  // a single chart without seams needs no seam map
  rep.seam_seconds = seconds_since(t1);

  MACHTEX_RETURN_IF_ERROR(detail::asset_frame(*atlas, cameras, options.bake, &plan.frame));
  plan.ray_offset = detail::ray_offset_for(*atlas, options.bake);
  if (with_seams) {
    rep.seam_crossings = seams.crossings.size();
    plan.frame.texel_charts = std::move(seams.texel_chart);
    plan.frame.seam_crossings = std::move(seams.crossings);
    plan.frame.seam_radius = seams.radius;
  }
  const SplitOptions& so = options.bake.split;
  plan.frame.bake_options = {
      {"machtex_version", MACHTEX_VERSION},
      {"texel_size", number(texel_size)},
      {"texel_size_derived", rep.texel_size_derived ? "true" : "false"},
      {"uvs", options.volume ? "none" : atlas->generated_uvs ? "generated" : "mesh"},
      {"texture_space", options.volume ? "volume" : "atlas"},
      {"split.sigma_e", number(effective_sigma_e(so))},
      {"split.edge_threshold", number(so.edge_threshold)},
      {"split.sigma_g", number(so.sigma_g)},
      {"split.region_radius", number(so.region_radius)},
      {"split.feather", number(so.feather)},
      {"border_feather", number(options.bake.border_feather)},
      {"masks", "none"},
      {"exposure", options.equalize_exposure ? "equalised" : "as photographed"},
      {"mask_feather", number(options.bake.mask_feather)},
      {"ray_offset", number(plan.ray_offset)},
      {"encoding", to_string(options.bake.encoding)},
      {"seam_radius", number(options.seams.radius)},
      {"relief", options.relief.enabled ? "auto" : "off"},
  };
  if (options.relief.enabled) plan.frame.bake_options.push_back({"relief.window", std::to_string(options.relief.window)});
  set_masked(masked, &plan.frame);
  plan.atlas = std::move(*atlas);
  plan.scene.emplace(std::move(*scene));
  rep.total_seconds = seconds_since(t0);
  return plan;
}

void set_masked(bool masked, AssetData* frame) {
  for (auto& [key, value] : frame->bake_options)
    if (key == "masks") value = masked ? "per photo" : "none";
}

Result<AssetData> bake_proxy_in_memory(const Mesh& proxy, const std::vector<Camera>& cameras,
                                const std::vector<Image>& photos, const PipelineOptions& options,
                                const ProgressFn& progress, PipelineReport* report,
                                Atlas* atlas_out, std::optional<RayScene>* scene_out) {
  if (photos.size() != cameras.size()) return Status::error("one photo per camera is needed");
  if (!options.masks.empty() && options.masks.size() != cameras.size())
    return Status::error("one mask (or none) per camera is needed");
  auto stage = [&](const Atlas& atlas, const RayScene& scene, const BakeOptions& bake,
                   PipelineReport* rep) -> Result<AssetData> {
    auto split = split_photos(photos, options.bake.split, &rep->stats.split_seconds);
    if (!split) return split.status();
    for (size_t i = 0; i < options.masks.size(); ++i) {
      if (options.masks[i].empty()) continue;
      const float feather = options.bake.mask_feather * float(std::min(cameras[i].width, cameras[i].height));
      Status s = apply_mask(options.masks[i], feather, &(*split)[i]);
      if (!s) return Status::error("camera '" + cameras[i].name + "': " + s.message());
    }
    rep->exposure_gains.assign(cameras.size(), glm::vec3(1.f));
    if (options.equalize_exposure) {
      const auto t1 = Clock::now();
      auto exposure = estimate_exposure(atlas, scene, cameras, *split, options.bake);
      if (!exposure) return exposure.status();
      apply_exposure(exposure->gains, &*split);
      rep->exposure_gains = exposure->gains;
      rep->exposure_texels = exposure->texels_used;
      rep->exposure_seconds = seconds_since(t1);
    }
    const double split_seconds = rep->stats.split_seconds;
    auto asset = bake_atlas_in_memory(atlas, scene, cameras, *split, bake, progress, &rep->stats);
    rep->stats.split_seconds = split_seconds;
    return asset;
  };
  auto lumas = [&]() -> Result<std::vector<LumaImage>> {
    std::vector<LumaImage> out(photos.size());
    for (size_t i = 0; i < photos.size(); ++i) {
      const Image& p = photos[i];
      if (p.width != cameras[i].width || p.height != cameras[i].height || p.channels < 1)
        return Status::error("camera '" + cameras[i].name + "': the photo does not have its camera's size");
      out[i] = detail::luma_of(p.pixels.data(), p.width, p.height, p.channels);
    }
    return out;
  };
  return run_pipeline(proxy, cameras, options, !options.masks.empty(), stage, lumas, progress, report, atlas_out,
                      scene_out);
}

Result<AssetData> bake_proxy_from_files(const Mesh& proxy, const std::vector<Camera>& cameras,
                                      const PhotoFileOptions& files, const PipelineOptions& options,
                                      const ProgressFn& progress, PipelineReport* report,
                                      Atlas* atlas_out, std::optional<RayScene>* scene_out) {
  // Every photo's header and mask file before anything else (load_photos' and load_masks' errors).
  auto opened = detail::PhotoFiles::open(cameras, 0, cameras.size(), files, options.bake);
  if (!opened) return opened.status();
  detail::PhotoFiles& photos = **opened;

  // With two passes, the first pass's photos are kept for the second while they fit the budget.
  const bool two_passes = options.equalize_exposure && cameras.size() >= 2;
  std::vector<SplitPhoto> kept(cameras.size());
  std::vector<int> calls(cameras.size(), 0);
  size_t kept_bytes = 0;
  auto split_bytes = [](const SplitPhoto& p) {
    return (p.tn_tm.size() + p.mask_weight.size()) * sizeof(float);
  };
  auto photo_source = [&](size_t i, SplitPhoto* photo) -> Status {
    if (calls[i]++ > 0 && !kept[i].tn_tm.empty()) {
      photo->width = kept[i].width;
      photo->height = kept[i].height;
      photo->tn_tm = kept[i].tn_tm;
      photo->mask_weight = kept[i].mask_weight;
      kept_bytes -= split_bytes(kept[i]);
      kept[i] = SplitPhoto{};
      return Status::ok();
    }
    Status done = photos.read_split(i, photo);
    if (done && two_passes && calls[i] == 1 && kept_bytes + split_bytes(*photo) <= (files.keep_split_mb << 20)) {
      kept[i] = *photo;
      kept_bytes += split_bytes(*photo);
    }
    return done;
  };

  auto stage = [&](const Atlas& atlas, const RayScene& scene, const BakeOptions& bake,
                   PipelineReport* rep) -> Result<AssetData> {
    StreamedBakeReport streamed;
    auto asset = bake_atlas_streamed(atlas, scene, cameras, photo_source, bake, options.equalize_exposure,
                                     progress, &rep->stats, &streamed);
    if (!asset) return asset.status();
    rep->exposure_gains = streamed.exposure.gains;
    rep->exposure_texels = streamed.exposure.texels_used;
    rep->exposure_seconds = streamed.exposure_seconds;
    rep->alpha_masks = photos.alpha_masks();
    return asset;
  };
  // The relief sweep reads every photo's luma at once: one more read of each photo, 1 byte per
  // pixel kept.
  auto lumas = [&]() -> Result<std::vector<LumaImage>> {
    std::vector<LumaImage> out(cameras.size());
    for (size_t i = 0; i < cameras.size(); ++i) MACHTEX_RETURN_IF_ERROR(photos.read_luma(i, &out[i]));
    return out;
  };
  return run_pipeline(proxy, cameras, options, photos.masked(), stage, lumas, progress, report, atlas_out, scene_out);
}

namespace detail {

Result<std::unique_ptr<PhotoFiles>> PhotoFiles::open(const std::vector<Camera>& cameras, size_t begin, size_t end,
                                                     const PhotoFileOptions& files, const BakeOptions& options) {
  if (files.cache_mb == 0) return Status::error("the photo cache needs at least 1 MB");
  MACHTEX_RETURN_IF_ERROR(validate(options.split));
  MACHTEX_CHECK(begin <= end && end <= cameras.size());
  std::unique_ptr<PhotoFiles> p(new PhotoFiles(cameras, files, options));
  p->has_alpha_.assign(cameras.size(), false);
  for (size_t i = begin; i < end; ++i)
    if (cameras[i].image.empty()) return Status::error("camera '" + cameras[i].name + "' names no image");
  for (size_t i = begin; i < end; ++i) {
    const Camera& c = cameras[i];
    auto info = p->cache_.info(c.image);
    if (!info) return Status::error(info.message() + " (camera '" + c.name + "')");
    if (info->width != c.width || info->height != c.height)
      return Status::error(c.image + ": image is " + std::to_string(info->width) + "x" + std::to_string(info->height) +
                           " but camera '" + c.name + "' says " + std::to_string(c.width) + "x" +
                           std::to_string(c.height));
    p->has_alpha_[i] = files.alpha_masks && info->has_alpha;
    p->cache_.release(c.image);
  }
  if (!files.mask_folder.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(files.mask_folder, ec))
      return Status::error(files.mask_folder + ": no such mask folder");
    for (size_t i = begin; i < end; ++i) {
      const std::string path = mask_path_for(cameras[i], files.mask_folder);
      if (!std::filesystem::exists(path, ec))
        return Status::error(path + ": no such file (mask of camera '" + cameras[i].name + "')");
    }
  }
  p->alpha_masks_ = size_t(std::count(p->has_alpha_.begin(), p->has_alpha_.end(), true));
  return p;
}

Status PhotoFiles::read_luma(size_t i, LumaImage* out) {
  const Camera& c = cameras_[i];
  out->width = c.width;
  out->height = c.height;
  out->y.resize(size_t(c.width) * c.height);
  std::vector<float> rgb;
  for (int y0 = 0; y0 < c.height; y0 += files_.band_rows) {
    const int y1 = std::min(c.height, y0 + files_.band_rows);
    rgb.resize(size_t(c.width) * (y1 - y0) * 3);
    Status r = cache_.read_rows(c.image, y0, y1, rgb.data());
    if (!r) return Status::error(r.message() + " (camera '" + c.name + "')");
    const LumaImage band = luma_of(rgb.data(), c.width, y1 - y0, 3);
    std::copy(band.y.begin(), band.y.end(), out->y.begin() + size_t(y0) * c.width);
  }
  cache_.release(c.image);
  return Status::ok();
}

// One photo: read in bands through the cache, split, masked (alpha and folder masks combined).
Status PhotoFiles::read_split(size_t i, SplitPhoto* photo) {
  const Camera& c = cameras_[i];
  const bool alpha = has_alpha_[i];
  const size_t w = size_t(c.width), h = size_t(c.height);
  photo->width = c.width;
  photo->height = c.height;
  photo->tn_tm.resize(w * h * 6);
  if (alpha) alpha_.resize(w * h);
  Status s = frequency_split_rows(
      c.width, c.height,
      [&](int y0, int y1, float* rgb) {
        Status r = cache_.read_rows(c.image, y0, y1, rgb, alpha ? alpha_.data() + size_t(y0) * w : nullptr);
        return r ? r : Status::error(r.message() + " (camera '" + c.name + "')");
      },
      options_.split, photo->tn_tm.data(), files_.band_rows);
  cache_.release(c.image);
  if (!s) return s;
  photo->mask_weight.clear();
  std::vector<std::vector<uint8_t>> mask(1);
  if (alpha) mask[0] = alpha_;
  if (!files_.mask_folder.empty()) {
    auto from_folder = load_masks({c}, files_.mask_folder);
    if (!from_folder) return from_folder.status();
    mask = intersect_masks(std::move(mask), *from_folder);
  }
  if (mask[0].empty()) return Status::ok();
  const float feather = options_.mask_feather * float(std::min(c.width, c.height));
  Status m = apply_mask(mask[0], feather, photo);
  return m ? m : Status::error("camera '" + c.name + "': " + m.message());
}

}  // namespace detail

}  // namespace machtex
