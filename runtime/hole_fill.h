#pragma once
// Hole filling in texture space: texels that no camera sees get a colour from their surface
// neighbourhood, continuing across chart borders through the asset's seam map, in low frequencies
// only (pull-push on the surface, Gortler et al., "The Lumigraph", SIGGRAPH 1996, §3.3, with
// cascadic multigrid smoothing), compiled once per asset into a fixed plan of weighted gathers.
// Filled texels are flagged (ViewTexture::kFilled, their gutters kGutterFilled) and never count as
// seen: metrics keep leaving them out of their masks.
//
// Guarantees: every filled value is a convex combination of seen values of the same view (within
// their range, channel by channel); the fill is deterministic and independent of the thread count;
// holes with no path to a seen texel through neighbours and seams stay kUnseen in the unseen colour.
// The algorithm, its properties, limits and cost: docs/holes.md.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"

namespace machtex {

// What a runtime does with texels no camera sees.
enum class HoleMode {
  fill,  // fill them from their neighbourhood (HoleFill; state kFilled): the default
  flag,  // leave them in the unseen colour (state kUnseen)
};
const char* to_string(HoleMode mode);  // "fill", "flag"
bool parse_hole_mode(const std::string& text, HoleMode* out);

// Texel records of the asset that no camera sees (empty sample range, flag kTexelUnseen): its
// holes. A property of the asset, the same for every view.
size_t unseen_texel_count(const AssetView& asset);

struct HoleFillOptions {
  int smoothing_passes = 4;  // Jacobi passes per level over the unseen nodes within that many
                             // neighbours of a seen one (< 0 is 0; 0 = the pull-push alone)
  int volume_smoothing_passes = 16;  // volume assets: Jacobi passes over all filled voxels after
                                     // the layer fill, which alone does not follow a gradient
                                     // (docs/holes.md "Volume assets"; < 0 is 0)
};

// The fill plan of one asset. Build it once (it reads the texel table, the charts and the seam
// map, not the samples), then apply() it to every view the asset is blended into. A volume asset
// (runtime/voxel_index.h) is filled over its voxels' 26 neighbours instead: layer by layer out
// from the seen voxels (each hole the mean of its neighbours nearer the seen ones, weighted by
// inverse distance), then volume_smoothing_passes Jacobi passes over the filled voxels; the same
// guarantees (convex combinations of seen values, deterministic, unreachable holes left unseen).
class HoleFill {
 public:
  // The asset must outlive this object.
  explicit HoleFill(const AssetView& asset, const HoleFillOptions& options = {});

  size_t hole_count() const { return hole_count_; }          // unseen_texel_count(asset)
  size_t fillable_count() const { return fill_texel_.size(); }  // holes apply() fills: those
                                                             // connected to a seen texel
  size_t tap_count() const;   // weighted taps one apply() evaluates (its arithmetic)
  size_t plan_bytes() const;  // memory held by the plan

  // Fills the holes of `texture`, a view of the asset as blend_view makes it (the atlas's size,
  // every record with samples kSeen): every fillable hole gets its colour (linear RGB), state
  // kFilled and t_m_camera kNoCamera; then the gutters are refilled (fill_gutter), so those of
  // filled texels become kGutterFilled. Other texels are left alone, so applying twice gives the
  // same texture. A texture of another size is a broken invariant (MACHTEX_CHECK).
  // Multi-threaded with runtime/parallel.h; no allocation once a thread has run it on this plan's size.
  void apply(ViewTexture* texture) const;

 private:
  struct Tap {
    uint32_t source;  // slot
    float weight;
  };

  void build_volume_plan();  // the constructor's route for a volume asset

  const AssetView& asset_;
  size_t hole_count_ = 0;
  // The plan: slots hold one linear RGB value each. Slots [0, gather_texel_.size()) are read
  // from the texture's seen texels; then stages of rows, each row writing one slot (a stage's
  // rows write consecutive slots) from taps on slots of earlier stages, or, in a stage repeated
  // as Jacobi passes, on the slots of its own rows; the fillable holes' values end in slots
  // [hole_slot_, hole_slot_ + fill_texel_.size()).
  std::vector<uint32_t> gather_texel_;
  std::vector<uint32_t> row_slot_;      // destination slot per row
  std::vector<uint32_t> row_taps_;      // CSR: row r's taps are [row_taps_[r], row_taps_[r + 1])
  std::vector<Tap> taps_;
  std::vector<uint32_t> stage_rows_;    // CSR: stage s's rows are [stage_rows_[s], stage_rows_[s + 1])
  std::vector<uint32_t> stage_repeat_;  // per stage: 1, or the Jacobi passes of a smoothing stage
  size_t slot_count_ = 0;
  uint32_t hole_slot_ = 0;
  int smoothing_passes_ = 0;
  std::vector<uint32_t> fill_texel_;  // atlas texel per fillable hole
};

}  // namespace machtex
