#pragma once
// Seam strategies: a spatially coherent choice of the t_m camera in texture space. Plain fdi
// (runtime/blend.h) picks each texel's t_m camera from that texel's weights alone, so its changes
// of camera run through edges (the paper's §10 seams). A strategy blends t_n over `t_n_cameras`
// cameras and takes t_m from ONE camera per texel, its label, chosen coherently over texel
// neighbourhoods that continue across chart borders through the seam map: `smooth` cross-fades
// between labels over a Gaussian of `radius` texels, `cut` lets edge structures vote so that label
// changes run between them. On a volume asset (runtime/voxel_index.h) the neighbourhoods are the
// voxels': a window is the voxels within `radius` voxels (a 3D Gaussian), a structure's texels join
// over the 26 neighbours in a cube of cut_tile voxels. Through a SeamBlender kept across views,
// labels have hysteresis and a
// change fades over `fade_views` views; one SeamBlender per stream of views, a single render uses a
// fresh one (no state). Both are BuiltinSeams, implementations of the interface of
// runtime/tm_strategy.h; the enum SeamStrategy names them.
// How each chooses, its cost per view and its memory: docs/seams.md.

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/seam_filter.h"
#include "runtime/tm_strategy.h"

namespace machtex {

enum class SeamStrategy { none, smooth, cut };  // the built-in strategies (BuiltinSeams)
const char* to_string(SeamStrategy strategy);  // "none", "smooth", "cut"
bool parse_seam_strategy(const std::string& text, SeamStrategy* out);
std::string seam_strategy_names(const char* separator = ", ");
// The name of a blend mode under a strategy in reports: "fdi+smooth"; the mode's own name with
// SeamStrategy::none.
std::string mode_name(BlendMode mode, SeamStrategy strategy);

struct SeamOptions {
  SeamStrategy strategy = SeamStrategy::none;
  int t_n_cameras = 4;          // k of the t_n blend under a strategy; 0 = BlendOptions::k
  float radius = 3.f;           // texels, >= 0: reach of the spatial cross-fade between labels
                                // (Gaussian sigma radius / 2); 0 = labels switch as a step.
                                // Across chart borders it reaches as far as the seam map does.
  float edge_threshold = 0.05f; // cut: |t_m| in sRGB-encoded luma above which a texel is on an
                                // edge structure
  int cut_tile = 64;            // cut: texels; a structure is voted on per tile this size (> 0)
};

struct TemporalOptions {
  bool enabled = true;
  float hysteresis = 0.15f;  // normalised weight: how much a new camera must beat the current
                             // label's weight by before the label changes (0 = none)
  int fade_views = 4;        // views over which a label change is cross-faded (1 = at once)
};

// The built-in strategies, smooth and cut (above), as TmStrategy implementations
// (runtime/tm_strategy.h): `options.strategy` chooses which (not none). One object per stream of
// views: it keeps that stream's temporal state. prepare() builds the neighbourhood taps (and
// cut's structures) for an asset; choose() runs the steps of docs/seams.md.
class BuiltinSeams final : public TmStrategy {
 public:
  explicit BuiltinSeams(const SeamOptions& options);

  std::string name() const override { return to_string(seams_.strategy); }
  int t_n_cameras() const override { return seams_.t_n_cameras; }
  Status prepare(const AssetView& asset, const SeamNeighbourhood& neighbourhood) override;
  Status choose(const TmView& view, TmOutput* out) override;
  void reset() override { has_state_ = false; }

  // Edge structures found for `cut` (0 otherwise), for reports and tests.
  size_t structure_count() const { return structure_votes_.size(); }
  const SeamOptions& options() const { return seams_; }

 private:
  struct Tap {
    uint32_t texel;
    float weight;
  };

  void build_neighbourhoods(const SeamNeighbourhood& neighbourhood);
  void build_structures(const SeamNeighbourhood& neighbourhood);
  // A volume asset's (runtime/voxel_index.h): every record's taps are the voxels within `radius`
  // voxels of it (a 3D Gaussian), its structures join 26-neighbours within a tile's cube.
  void build_volume_neighbourhoods();
  void build_volume_structures(const std::vector<uint8_t>& edge);
  std::vector<uint8_t> edge_records() const;  // cut: records where some camera's t_m is a step
  // t_m of `camera` at texel record `record`; false when the camera does not see it.
  bool t_m_of(size_t record, uint16_t camera, glm::vec3* t_m) const;
  // Atlas texel t is fading from from_[t] to to_[t] (age below `fade` views), and the share of
  // to_[t] in it (1 when not fading).
  bool fading(size_t t, int fade) const { return age_[t] < fade && from_[t] != to_[t]; }
  float fade_alpha(size_t t, int fade) const { return fading(t, fade) ? float(age_[t]) / float(fade) : 1.f; }
  // The steps of choose(), in its order (each commented there).
  void vote_structures(bool use_state, float hysteresis);
  void update_labels(bool use_state, bool cut, float hysteresis);
  void uniform_keys(int fade, int w, int h);
  void add_t_m(int fade, TmOutput* out) const;

  const AssetView* asset_ = nullptr;     // set by prepare()
  SeamOptions seams_;
  int reach_ = 0;                        // window half-size in texels
  std::vector<float> kernel_;            // (2 reach + 1)^2 Gaussian weights, 0 outside the disc
  std::vector<uint32_t> record_of_;      // per atlas texel: texel record, or kNoRecord
  std::vector<uint8_t> interior_;        // per record: the whole window is in the record's chart
  std::vector<uint32_t> border_first_;   // per record + 1: CSR into border_taps_ (non-interior)
  std::vector<Tap> border_taps_;
  // cut
  std::vector<uint32_t> structure_;      // per record: structure id, or kNoRecord
  std::vector<uint16_t> structure_votes_;  // per structure: its current camera (kNoCamera: none)
  static constexpr int kVoteSlots = 4;   // cameras tallied per structure (each texel votes for two)
  std::vector<uint16_t> vote_camera_;    // per structure * kVoteSlots
  std::vector<float> vote_sum_;
  std::vector<uint32_t> vote_texels_;
  // per view
  const TmCandidate* candidates_ = nullptr;  // the view's (TmView::candidates), during choose()
  std::vector<uint16_t> proposal_;       // per record: this view's label before hysteresis
  // state, per atlas texel: the label a fade runs to, the one it runs from, views since it began
  std::vector<uint16_t> to_, from_;
  std::vector<uint8_t> age_;
  // The display state of each texel as one key (labels and fade age), and its row-wise min and
  // max over the window: a window whose min equals its max needs no gather.
  std::vector<uint64_t> key_, row_min_, row_max_;
  bool has_state_ = false;
};

// The built-in strategy `options.strategy` names; null for SeamStrategy::none.
std::shared_ptr<TmStrategy> make_seam_strategy(const SeamOptions& options);

// A texture-space blender for one asset under a seam strategy: blends t_n over the strategy's
// t_n_cameras, lets the strategy choose t_m (TmStrategy::choose), fills the gutters. The strategy
// keeps the temporal state between blend() calls. The asset must outlive it. Not thread-safe
// (blend() is itself multi-threaded); with the built-in strategies results do not depend on the
// thread count.
class SeamBlender {
 public:
  // A built-in strategy (seams.strategy not none).
  SeamBlender(const AssetView& asset, const BlendOptions& blend, const SeamOptions& seams);
  // Any strategy (not null); its prepare() runs here, for this asset.
  SeamBlender(const AssetView& asset, const BlendOptions& blend, std::shared_ptr<TmStrategy> strategy);

  // Blends the view of a viewer at `viewer` into `out` (resized as blend_view does). With
  // `temporal` null or disabled, the result depends on this view alone. ViewTexture::t_m_camera
  // is the camera with the largest share of each texel's t_m. When the strategy fails (status()),
  // `out` holds the view's t_n (and whatever t_m the strategy set), gutters filled.
  // `relief`: as blend_view's (runtime/relief.h).
  // `ranks`: as blend_view's (rankings kept between views; the same output).
  void blend(const glm::vec3& viewer, ViewTexture* out, const glm::vec3& unseen_colour,
             const TemporalOptions* temporal = nullptr, const ReliefRemap* relief = nullptr,
             RankCache* ranks = nullptr);
  // Forgets the temporal state (the next blend starts fresh).
  void reset() { strategy_->reset(); }
  // The strategy's error from prepare() or the last blend(); ok otherwise.
  const Status& status() const { return status_; }

  // Edge structures found for `cut` (0 otherwise), for reports and tests.
  size_t structure_count() const;
  TmStrategy& strategy() const { return *strategy_; }
  const BlendOptions& blend_options() const { return blend_; }  // k = the strategy's t_n cameras

 private:
  const AssetView& asset_;
  BlendOptions blend_;
  SeamNeighbourhood neighbourhood_;
  std::shared_ptr<TmStrategy> strategy_;
  std::vector<TmCandidate> candidates_;
  Status status_;
  bool prepared_ = false;
};

}  // namespace machtex
