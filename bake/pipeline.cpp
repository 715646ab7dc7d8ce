#include "bake/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "bake/texel_size.h"
#include "geometry/ray_scene.h"

namespace machtex {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

Result<AssetData> bake_pipeline(const Mesh& proxy, const std::vector<Camera>& cameras,
                                const std::vector<Image>& photos, const PipelineOptions& options,
                                const ProgressFn& progress, PipelineReport* report,
                                Atlas* atlas_out, std::optional<RayScene>* scene_out) {
  PipelineReport rep;
  const auto t0 = Clock::now();
  MACHTEX_RETURN_IF_ERROR(validate(options.bake));
  if (!(options.texel_size >= 0) || !std::isfinite(options.texel_size))
    return Status::error("texel size must be a positive number of metres (or 0 to derive it)");
  if (photos.size() != cameras.size()) return Status::error("one photo per camera is needed");
  auto scene = RayScene::build(proxy);
  if (!scene) return Status::error("proxy: " + scene.message());
  rep.scene_seconds = since(t0);

  auto t1 = Clock::now();
  float texel_size = options.texel_size;
  if (texel_size == 0) {
    auto derived = derive_texel_size(proxy, *scene, cameras);
    if (!derived) return Status::error("proxy: " + derived.message());
    texel_size = *derived;
    rep.texel_size_derived = true;
  }
  rep.texel_size = texel_size;
  rep.texel_size_seconds = since(t1);

  t1 = Clock::now();
  AtlasOptions ao = options.atlas;
  ao.texel_size = texel_size;
  auto atlas = build_atlas(proxy, ao);
  if (!atlas) return atlas.status();
  rep.atlas_seconds = since(t1);
  rep.atlas_width = atlas->width;
  rep.atlas_height = atlas->height;
  rep.valid_texels = atlas->texels.size();
  rep.generated_uvs = atlas->generated_uvs;
  rep.uv_note = atlas->uv_note;

  auto split = split_photos(photos, options.bake.split, &rep.stats.split_seconds);
  if (!split) return split.status();
  if (!options.masks.empty()) {
    if (options.masks.size() != cameras.size()) return Status::error("one mask (or none) per camera is needed");
    for (size_t i = 0; i < cameras.size(); ++i) {
      if (options.masks[i].empty()) continue;
      const float feather = options.bake.mask_feather * float(std::min(cameras[i].width, cameras[i].height));
      Status s = apply_mask(options.masks[i], feather, &(*split)[i]);
      if (!s) return Status::error("camera '" + cameras[i].name + "': " + s.message());
    }
  }
  rep.exposure_gains.assign(cameras.size(), glm::vec3(1.f));
  if (options.equalize_exposure) {
    t1 = Clock::now();
    auto exposure = estimate_exposure(*atlas, *scene, cameras, *split, options.bake);
    if (!exposure) return exposure.status();
    apply_exposure(exposure->gains, &*split);
    rep.exposure_gains = exposure->gains;
    rep.exposure_texels = exposure->texels_used;
    rep.exposure_seconds = since(t1);
  }
  const double split_seconds = rep.stats.split_seconds;
  auto asset = bake_asset(*atlas, *scene, cameras, *split, options.bake, progress, &rep.stats);
  if (!asset) return asset.status();
  rep.stats.split_seconds = split_seconds;

  t1 = Clock::now();
  SeamMapData seams = build_seam_map(atlas->mesh, atlas->width, atlas->height, atlas->texels, options.seams);
  rep.charts = seams.chart_count;
  rep.seam_edges = seams.seam_edges;
  if (seams.seam_edges > 0) {  // a single chart without seams needs no seam map
    rep.seam_ghosts = seams.ghosts.size();
    asset->texel_charts = std::move(seams.texel_chart);
    asset->seam_ghosts = std::move(seams.ghosts);
    asset->seam_radius = seams.radius;
  }
  rep.seam_seconds = since(t1);

  const SplitOptions& so = options.bake.split;
  asset->bake_options = {
      {"machtex_version", "0.1.0"},
      {"texel_size", number(texel_size)},
      {"texel_size_derived", rep.texel_size_derived ? "true" : "false"},
      {"uvs", atlas->generated_uvs ? "generated" : "mesh"},
      {"split.sigma_e", number(effective_sigma_e(so))},
      {"split.edge_threshold", number(so.edge_threshold)},
      {"split.sigma_g", number(so.sigma_g)},
      {"split.region_radius", number(so.region_radius)},
      {"split.feather", number(so.feather)},
      {"border_feather", number(options.bake.border_feather)},
      {"masks", options.masks.empty() ? "none" : "per photo"},
      {"exposure", options.equalize_exposure ? "equalised" : "as photographed"},
      {"mask_feather", number(options.bake.mask_feather)},
      {"ray_offset", number(rep.stats.ray_offset)},
      {"encoding", to_string(options.bake.encoding)},
      {"seam_radius", number(options.seams.radius)},
  };
  rep.total_seconds = since(t0);
  if (report) *report = rep;
  if (atlas_out) *atlas_out = std::move(*atlas);
  if (scene_out) scene_out->emplace(std::move(*scene));
  return asset;
}

}  // namespace machtex
