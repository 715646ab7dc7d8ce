#pragma once
// The playback object: plays views one after another through the blend and the rasteriser and
// keeps state between them (buffers now; temporal coherence lives here too). `machtex-play` and
// the demo play camera paths through it; `render_single_view` is the stateless one-off.

#include <memory>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/rasterizer.h"

namespace machtex {

struct PlaybackOptions {
  BlendOptions blend;
  RenderOptions render;
};

class Playback {
 public:
  // `asset` must outlive the Playback.
  Playback(const AssetView& asset, const PlaybackOptions& options);

  // Blends the next view's atlas texture; returns it (valid until the next call).
  const ViewTexture& blend(const Camera& view);
  // Blends and renders the next view; returns the frame (valid until the next call).
  const Frame& render(const Camera& view);

  const ViewTexture& texture() const { return texture_; }
  const Frame& frame() const { return frame_; }
  int views_played() const { return views_played_; }
  const PlaybackOptions& options() const { return options_; }
  // Forgets everything learned from previous views.
  void reset();

 private:
  const AssetView& asset_;
  PlaybackOptions options_;
  ViewTexture texture_;
  Frame frame_;
  int views_played_ = 0;
};

// One view with no state: blend + render.
Frame render_single_view(const AssetView& asset, const Camera& view, const PlaybackOptions& options,
                         ViewTexture* texture_out = nullptr);

}  // namespace machtex
