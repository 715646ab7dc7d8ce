#pragma once
// The playback object: plays views one after another through the blend and the rasteriser and
// keeps state between them: its buffers, and under a seam strategy (runtime/seams.h) the temporal
// coherence of the t_m choice (hysteresis, and a cross-fade over a few views instead of a pop).
// `machtex-play` and the demo play camera paths through it; `render_single_view` is the
// stateless one-off (the same strategy, no temporal state).

#include <memory>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/hole_fill.h"
#include "runtime/rasterizer.h"
#include "runtime/relief.h"
#include "runtime/seams.h"
#include "runtime/voxel_index.h"

namespace machtex {

struct PlaybackOptions {
  BlendOptions blend;
  SeamOptions seams;         // strategy none: plain blend_view in blend.mode
  TemporalOptions temporal;  // used under a seam strategy only
  HoleMode holes = HoleMode::fill;  // texels no camera sees: filled (runtime/hole_fill.h) or
                                    // left in render.unseen_colour
  RenderOptions render;      // render.unseen_colour is also the blend's fill colour
  ReliefOptions relief;      // parallax over the asset's heights (on by default when it has them)
  MeshView mesh;             // drawn instead of the asset's own mesh when it has triangles: any
                             // mesh of the surface, for a volume asset only (check_playback), its
                             // arrays outliving the Playback; each pixel's point reads the voxels
                             // around it (render_volume_view, render.volume_reach)
  bool incremental = false;  // reuse each texel's camera ranking while the viewer moves little
                             // (RankCache, runtime/blend.h): the same textures bit for bit, and
                             // ~75% of the rankings reused along the demo path, but no faster on
                             // the CPU yet (docs/play.md "Incremental playback"); not under relief
};
// The name of the configuration in reports: "fdi", "fdi+smooth", ...; with a third-party
// strategy (Playback's constructor), "fdi+" its name().
inline std::string mode_name(const PlaybackOptions& options, const TmStrategy* strategy = nullptr) {
  return strategy ? std::string(to_string(options.blend.mode)) + "+" + strategy->name()
                  : mode_name(options.blend.mode, options.seams.strategy);
}

// Wall-clock time spent by a Playback since construction or reset(), seconds.
struct PlaybackTimings {
  double blend_seconds = 0;   // relief march, blend, seam strategy and hole fill
  double relief_seconds = 0;  // of which the relief march
  double fill_seconds = 0;    // of which the hole fill
  double render_seconds = 0;
  int blends = 0;   // blend_view calls
  int renders = 0;  // render_view calls
  size_t ranks_reused = 0;    // texel records whose camera ranking was reused (incremental)
  size_t ranks_computed = 0;  // texel records ranked afresh
};

class Playback {
 public:
  // `asset` must outlive the Playback.
  Playback(const AssetView& asset, const PlaybackOptions& options);
  // Under a strategy of one's own (runtime/tm_strategy.h; not null) instead of
  // options.seams.strategy, with options.temporal; the strategy is prepared for `asset` here and
  // serves this Playback alone.
  Playback(const AssetView& asset, const PlaybackOptions& options, std::shared_ptr<TmStrategy> strategy);

  // Blends the next view's atlas texture for a viewer at view.center(); returns it (valid until
  // the next call). Counts as one view played.
  const ViewTexture& blend(const Camera& view);
  // Blends and renders the next view at the camera's resolution; returns the frame (valid until
  // the next call). Counts as one view played. The buffers are kept between views: no
  // allocation per view while the atlas and image sizes stay the same.
  const Frame& render(const Camera& view);

  const ViewTexture& texture() const { return texture_; }
  const Frame& frame() const { return frame_; }
  int views_played() const { return views_played_; }
  const PlaybackOptions& options() const { return options_; }
  // The strategy in use: the built-in one of options().seams, or the caller's; null for none.
  const TmStrategy* strategy() const { return seams_ ? &seams_->strategy() : nullptr; }
  // "fdi", "fdi+smooth", "fdi+<a third-party strategy's name>".
  std::string mode_name() const;
  // The strategy's error (its prepare(), or its choose() on the last view: that view then shows
  // t_n alone, or what the strategy had set); ok otherwise and without a strategy.
  Status status() const { return seams_ ? seams_->status() : Status::ok(); }
  const PlaybackTimings& timings() const { return timings_; }
  // Forgets everything learned from previous views (views_played and timings back to 0, the
  // temporal state; the buffers keep their memory).
  void reset();

 private:
  const AssetView& asset_;
  PlaybackOptions options_;
  std::unique_ptr<SeamBlender> seams_;  // under a seam strategy
  bool custom_strategy_ = false;
  std::unique_ptr<HoleFill> holes_;     // with HoleMode::fill and an asset that has holes
  std::unique_ptr<ReliefField> relief_;  // with relief enabled and an asset that has heights
  std::unique_ptr<VoxelIndex> voxels_;   // a volume asset's index (built once, read by every render)
  ReliefRemap remap_;
  RankCache ranks_;  // with options.incremental and no relief
  ViewTexture texture_;
  Frame frame_;
  int views_played_ = 0;
  PlaybackTimings timings_;
};

// The mesh a view of `asset` draws under `options`: options.mesh when it has triangles, else the
// asset's own.
MeshView drawn_mesh(const AssetView& asset, const PlaybackOptions& options);

// Ok when `asset` can be played with `options`; else one line naming `name`: a mesh of one's own
// (options.mesh)
// for an atlas asset, whose texels are its own mesh's uvs; a negative or non-finite
// render.volume_reach.
Status check_playback(const AssetView& asset, const PlaybackOptions& options, const std::string& name);

// One view with no state: blend + render (allocates its buffers). When `texture_out` is given,
// the view's atlas texture is left there. With HoleMode::fill the asset's hole-fill plan is built
// for the call unless `holes` gives one already built for this asset (a caller rendering many
// single views builds it once: it depends on the asset only).
Frame render_single_view(const AssetView& asset, const Camera& view, const PlaybackOptions& options,
                         ViewTexture* texture_out = nullptr, const HoleFill* holes = nullptr);

}  // namespace machtex
