#include "runtime/playback.h"

#include <chrono>
#include <cmath>

#include "runtime/check.h"
#include "runtime/timing.h"

namespace machtex {
namespace {

void blend_texture(const AssetView& asset, const PlaybackOptions& options, SeamBlender* seams,
                   const glm::vec3& viewer, const TemporalOptions* temporal, ViewTexture* texture,
                   const ReliefRemap* relief, RankCache* ranks = nullptr) {
  if (seams)
    seams->blend(viewer, texture, options.render.unseen_colour, temporal, relief, ranks);
  else
    blend_view(asset, viewer, options.blend, texture, options.render.unseen_colour, relief, ranks);
}

std::unique_ptr<ReliefField> make_relief(const AssetView& asset, const PlaybackOptions& options) {
  if (!options.relief.enabled || !asset.has_relief()) return nullptr;
  return std::make_unique<ReliefField>(asset);
}

std::unique_ptr<HoleFill> make_hole_fill(const AssetView& asset, const PlaybackOptions& options) {
  if (options.holes != HoleMode::fill || unseen_texel_count(asset) == 0) return nullptr;
  return std::make_unique<HoleFill>(asset);
}

}  // namespace

MeshView drawn_mesh(const AssetView& asset, const PlaybackOptions& options) {
  return options.mesh.indices.size > 0 ? options.mesh : mesh_view(asset);
}

Status check_playback(const AssetView& asset, const PlaybackOptions& options, const std::string& name) {
  if (options.mesh.indices.size > 0 && !asset.is_volume())
    return Status::error(name + ": only a volume asset plays on another mesh (an atlas asset's texels are its own "
                                "mesh's uvs; bake with --texture-space volume)");
  if (!(options.render.volume_reach >= 0.f) || !std::isfinite(options.render.volume_reach))
    return Status::error(name + ": the volume reach must be a finite number of voxels >= 0");
  return Status::ok();
}

Playback::Playback(const AssetView& asset, const PlaybackOptions& options)
    : asset_(asset), options_(options) {
  MACHTEX_CHECK(options.mesh.indices.size == 0 || asset.is_volume());  // check_playback says so in one line
  if (options.seams.strategy != SeamStrategy::none)
    seams_ = std::make_unique<SeamBlender>(asset, options.blend, options.seams);
  holes_ = make_hole_fill(asset, options);
  relief_ = make_relief(asset, options);
  if (asset.is_volume()) voxels_ = std::make_unique<VoxelIndex>(asset.voxel_bricks);
}

Playback::Playback(const AssetView& asset, const PlaybackOptions& options, std::shared_ptr<TmStrategy> strategy)
    : asset_(asset), options_(options), custom_strategy_(true) {
  MACHTEX_CHECK(strategy != nullptr);
  MACHTEX_CHECK(options.mesh.indices.size == 0 || asset.is_volume());
  seams_ = std::make_unique<SeamBlender>(asset, options.blend, std::move(strategy));
  holes_ = make_hole_fill(asset, options);
  relief_ = make_relief(asset, options);
  if (asset.is_volume()) voxels_ = std::make_unique<VoxelIndex>(asset.voxel_bricks);
}

std::string Playback::mode_name() const {
  return machtex::mode_name(options_, custom_strategy_ ? strategy() : nullptr);
}

const ViewTexture& Playback::blend(const Camera& view) {
  const auto start = std::chrono::steady_clock::now();
  const glm::vec3 viewer(view.center());
  if (relief_) {
    march_relief(*relief_, viewer, options_.relief, &remap_);
    timings_.relief_seconds += seconds_since(start);
  }
  RankCache* ranks = options_.incremental && !relief_ ? &ranks_ : nullptr;
  blend_texture(asset_, options_, seams_.get(), viewer, &options_.temporal, &texture_, relief_ ? &remap_ : nullptr,
                ranks);
  if (ranks) {
    timings_.ranks_reused += ranks->reused();
    timings_.ranks_computed += ranks->reranked();
  }
  if (holes_) {
    const auto fill_start = std::chrono::steady_clock::now();
    holes_->apply(&texture_);
    timings_.fill_seconds += seconds_since(fill_start);
  }
  timings_.blend_seconds += seconds_since(start);
  ++timings_.blends;
  ++views_played_;
  return texture_;
}

const Frame& Playback::render(const Camera& view) {
  blend(view);
  const auto start = std::chrono::steady_clock::now();
  if (voxels_)
    render_volume_view(drawn_mesh(asset_, options_), texture_, *voxels_, asset_.voxel_grid, view, options_.render, &frame_);
  else
    render_view(mesh_view(asset_), texture_, view, options_.render, &frame_);
  timings_.render_seconds += seconds_since(start);
  ++timings_.renders;
  return frame_;
}

void Playback::reset() {
  if (seams_) seams_->reset();
  ranks_.clear();
  views_played_ = 0;
  timings_ = PlaybackTimings();
}

Frame render_single_view(const AssetView& asset, const Camera& view, const PlaybackOptions& options,
                         ViewTexture* texture_out, const HoleFill* holes) {
  MACHTEX_CHECK(options.mesh.indices.size == 0 || asset.is_volume());
  ViewTexture local;
  ViewTexture* texture = texture_out ? texture_out : &local;
  std::unique_ptr<SeamBlender> seams;
  if (options.seams.strategy != SeamStrategy::none)
    seams = std::make_unique<SeamBlender>(asset, options.blend, options.seams);
  std::unique_ptr<ReliefField> relief = make_relief(asset, options);
  ReliefRemap remap;
  if (relief) march_relief(*relief, glm::vec3(view.center()), options.relief, &remap);
  blend_texture(asset, options, seams.get(), glm::vec3(view.center()), nullptr, texture, relief ? &remap : nullptr);
  if (options.holes == HoleMode::fill) {
    std::unique_ptr<HoleFill> own;
    if (!holes) holes = (own = make_hole_fill(asset, options)).get();
    if (holes) holes->apply(texture);
  }
  Frame frame;
  render_asset_view(asset, drawn_mesh(asset, options), *texture, view, options.render, &frame);
  return frame;
}

}  // namespace machtex
