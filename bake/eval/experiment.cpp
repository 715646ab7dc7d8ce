// The evaluation harness (bake/eval/experiment.h): what the demo measures per mode along its path.

#include "bake/eval/experiment.h"

#include <algorithm>
#include <numeric>

#include "bake/image_filters.h"
#include "runtime/parallel.h"

namespace machtex {
namespace {

inline float texel_luma_srgb(const float* rgb) {
  return luma709(linear_to_srgb_fast(rgb[0]), linear_to_srgb_fast(rgb[1]), linear_to_srgb_fast(rgb[2]));
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

double PathFigures::mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

// Per-texel buffers for the popping meter and the transition lines, reused across frames.
struct PathScratch::Buffers {
  std::vector<float> luma;
  std::vector<uint8_t> seen;
  ViewTexture lines;
  Frame frame;
};

PathScratch::PathScratch() : buffers_(std::make_unique<Buffers>()) {}
PathScratch::~PathScratch() = default;

namespace {

// Whether seen texel record i has a seen neighbour with another t_m camera: its 4 atlas neighbours,
// or a volume asset's 26 voxel neighbours (`voxels`).
bool on_transition(const ViewTexture& tex, const VoxelIndex* voxels, size_t i) {
  auto differs = [&](size_t j) { return tex.state[j] == ViewTexture::kSeen && tex.t_m_camera[j] != tex.t_m_camera[i]; };
  if (voxels) {
    int64_t n[26];
    voxels->neighbours(voxels->voxel(i), n);
    for (const int64_t j : n)
      if (j >= 0 && differs(size_t(j))) return true;
    return false;
  }
  const int w = tex.width, h = tex.height, x = int(i % size_t(w)), y = int(i / size_t(w));
  const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
  for (int k = 0; k < 4; ++k)
    if (nx[k] >= 0 && ny[k] >= 0 && nx[k] < w && ny[k] < h && differs(size_t(ny[k]) * w + nx[k])) return true;
  return false;
}

// Pixels within `radius` px of a t_m transition line (experiment.h), drawn through the rasteriser
// into the frame (the volume lookup for a volume asset) so that the region follows the render.
std::vector<uint8_t> transition_region(const AssetView& asset, const PlaybackOptions& options, const VoxelIndex* voxels,
                                       const ViewTexture& tex, const Camera& camera, int radius, ViewTexture* lines,
                                       Frame* frame) {
  lines->width = tex.width;
  lines->height = tex.height;
  lines->state = tex.state;
  lines->t_m_camera = tex.t_m_camera;
  lines->rgb.assign(tex.rgb.size(), 0.f);
  const size_t records = voxels ? voxels->voxel_count() : size_t(tex.width) * size_t(tex.height);
  parallel_for(records, 1 << 12, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i)
      if (tex.state[i] == ViewTexture::kSeen && on_transition(tex, voxels, i)) lines->rgb[3 * i] = 1.f;
  });
  RenderOptions ro = options.render;
  ro.unseen_colour = glm::vec3(0.f);
  const MeshView mesh = drawn_mesh(asset, options);
  if (voxels)
    render_volume_view(mesh, *lines, *voxels, asset.voxel_grid, camera, ro, frame);
  else
    render_view(mesh, *lines, camera, ro, frame);
  const Frame& f = *frame;
  std::vector<uint8_t> on_line(size_t(f.width) * f.height, 0);
  for (size_t i = 0; i < on_line.size(); ++i) on_line[i] = f.coverage[i] && f.color.pixels[3 * i] > 0.f;
  return dilate(on_line, f.width, f.height, radius);
}

PathFigures describe(const Playback& playback) {
  PathFigures f;
  const PlaybackOptions& o = playback.options();
  const TmStrategy* strategy = playback.strategy();
  f.mode = playback.mode_name();
  f.weights = to_string(o.blend.weighting);
  f.k = o.blend.k;
  f.fdi_width = o.blend.fdi_width;
  f.seams = strategy ? strategy->name() : to_string(o.seams.strategy);
  f.t_n_cameras = strategy ? strategy->t_n_cameras() : o.blend.k;
  f.temporal = strategy && o.temporal.enabled;
  return f;
}

}  // namespace

PathExperiment::PathExperiment(const AssetView& asset, const PlaybackOptions& options, const ExperimentOptions& experiment)
    : asset_(asset), playback_(asset, options), experiment_(experiment), popping_(experiment.popping),
      figures_(describe(playback_)) {
  if (asset.is_volume()) voxels_ = std::make_unique<VoxelIndex>(asset.voxel_bricks);
}

PathExperiment::PathExperiment(const AssetView& asset, const PlaybackOptions& options, std::shared_ptr<TmStrategy> strategy,
                               const ExperimentOptions& experiment)
    : asset_(asset), playback_(asset, options, std::move(strategy)), experiment_(experiment),
      popping_(experiment.popping), figures_(describe(playback_)) {
  if (asset.is_volume()) voxels_ = std::make_unique<VoxelIndex>(asset.voxel_bricks);
}

Result<FrameMetrics> PathExperiment::play(const Camera& camera, const Image& truth, PathScratch* scratch) {
  if (truth.width != camera.width || truth.height != camera.height || truth.channels != 3)
    return Status::error("experiment: the ground truth of camera " + camera.name + " is " +
                         size_text(truth.width, truth.height) + " with " + std::to_string(truth.channels) +
                         " channel(s); the camera is " + size_text(camera.width, camera.height) + ", RGB");
  const Frame& fr = playback_.render(camera);
  if (!playback_.status()) return playback_.status();
  // The coverage mask depends on the geometry and on which texels are seen, not on the mode: the
  // truth is prepared once per frame unless a configuration's mask differs.
  if (!scratch->truth || fr.coverage != scratch->truth->mask)
    scratch->truth = prepare_truth_frame(truth, fr.coverage, experiment_.mach);
  const TruthFrame& prepared = *scratch->truth;
  FrameMetrics m = measure_frame(fr.color, prepared, experiment_.mach);
  figures_.mach_bands.push_back(double(m.mach.count));
  figures_.spurious.push_back(double(m.mach.spurious));
  figures_.missing.push_back(double(m.mach.missing));
  figures_.mach_f1.push_back(m.mach.f1);
  figures_.edge_fidelity.push_back(m.mach.edge_fidelity);
  figures_.psnr.push_back(std::min(experiment_.psnr_cap, m.psnr));
  figures_.ssim.push_back(m.ssim);
  // The view texture's luma into the popping meter (seen texels only: holes and gutters stay out).
  PathScratch::Buffers& b = *scratch->buffers_;
  const ViewTexture& tex = playback_.texture();
  const size_t nt = size_t(tex.width) * tex.height;
  b.luma.resize(nt);
  b.seen.resize(nt);
  parallel_for(nt, 1 << 16, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      b.seen[i] = tex.state[i] == ViewTexture::kSeen;
      b.luma[i] = b.seen[i] ? texel_luma_srgb(&tex.rgb[3 * i]) : 0.f;
    }
  });
  popping_.add_view(b.luma, b.seen);
  if (experiment_.transition) {
    const std::vector<uint8_t> region =
        transition_region(asset_, playback_.options(), voxels_.get(), tex, camera, experiment_.transition_radius, &b.lines,
                          &b.frame);
    figures_.transition_spurious.push_back(
        double(spurious_mach_bands_in(m.render, prepared.bands, region, experiment_.mach)));
  }
  return m;
}

PathFigures PathExperiment::figures() const {
  PathFigures f = figures_;
  f.popping = popping_.result();
  return f;
}

Result<PathFigures> run_experiment(const AssetView& asset, const PlaybackOptions& options,
                                   std::shared_ptr<TmStrategy> strategy, const std::vector<Camera>& cameras,
                                   const std::vector<Image>& truth, const ExperimentOptions& experiment,
                                   const ProgressFn& progress) {
  if (cameras.size() != truth.size())
    return Status::error("experiment: " + std::to_string(cameras.size()) + " camera(s) but " +
                         std::to_string(truth.size()) + " ground-truth frame(s)");
  std::unique_ptr<PathExperiment> run =
      strategy ? std::make_unique<PathExperiment>(asset, options, std::move(strategy), experiment)
               : std::make_unique<PathExperiment>(asset, options, experiment);
  if (!run->playback().status()) return run->playback().status();
  PathScratch scratch;
  for (size_t f = 0; f < cameras.size(); ++f) {
    scratch.next_frame();
    auto m = run->play(cameras[f], truth[f], &scratch);
    if (!m) return m.status();
    if (progress && !progress("experiment", float(f + 1) / float(cameras.size())))
      return Status::error("experiment: cancelled");
  }
  return run->figures();
}

}  // namespace machtex
