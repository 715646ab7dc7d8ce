#include "runtime/playback.h"

#include <chrono>

namespace machtex {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Playback::Playback(const AssetView& asset, const PlaybackOptions& options)
    : asset_(asset), options_(options) {}

const ViewTexture& Playback::blend(const Camera& view) {
  const auto start = std::chrono::steady_clock::now();
  blend_view(asset_, glm::vec3(view.center()), options_.blend, &texture_, options_.render.unseen_colour);
  timings_.blend_seconds += seconds_since(start);
  ++timings_.blends;
  ++views_played_;
  return texture_;
}

const Frame& Playback::render(const Camera& view) {
  blend(view);
  const auto start = std::chrono::steady_clock::now();
  render_view(mesh_view(asset_), texture_, view, options_.render, &frame_);
  timings_.render_seconds += seconds_since(start);
  ++timings_.renders;
  return frame_;
}

void Playback::reset() {
  views_played_ = 0;
  timings_ = PlaybackTimings();
}

Frame render_single_view(const AssetView& asset, const Camera& view, const PlaybackOptions& options,
                         ViewTexture* texture_out) {
  ViewTexture local;
  ViewTexture* texture = texture_out ? texture_out : &local;
  blend_view(asset, glm::vec3(view.center()), options.blend, texture, options.render.unseen_colour);
  Frame frame;
  render_view(mesh_view(asset), *texture, view, options.render, &frame);
  return frame;
}

}  // namespace machtex
