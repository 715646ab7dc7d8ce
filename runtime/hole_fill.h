#pragma once
// Hole filling in texture space: texels that no camera sees get a colour from
// their surface neighbourhood, continuing across chart borders through the asset's seam map, so
// that the back of an object or the strip behind an occluder is drawn in plausible colours
// instead of the unseen colour. Filled texels are flagged (ViewTexture::kFilled, their gutters
// kGutterFilled) and never count as seen: metrics keep leaving them out of their masks.
//
// Algorithm: pull-push (Gortler et al., "The Lumigraph", SIGGRAPH 1996, §3.3) on the surface
// rather than on the atlas image, with the smoothing of a cascadic multigrid (Bornemann and
// Deuflhard, "The cascadic multigrid method for elliptic problems", 1996) at every level, so
// that it approximates the harmonic (diffusion) fill; compiled once per asset into a fixed plan
// of weighted gathers.
// - The texel graph: texels are neighbours when they are 8-neighbours in one chart, or when a
//   seam crossing (runtime/asset.h SeamCrossing: a texel just off chart A continues in chart B at a
//   given point) of one lands next to the other. Filling runs per connected component of it.
// - Clusters: a node of level l + 1 is a connected piece (through the links of level l) of the
//   level-l nodes whose centroids fall in one world-space cube of side 2^(l+1) texels. The cubes
//   straddle chart borders wherever seams join the charts, which is what lets a chart no camera
//   sees (the back of an object) take its neighbours' colours at every scale; a pyramid per
//   chart would fill its interior with one colour, its neighbours' mean. Levels are built until
//   every component is one cluster.
// - Pull: a cluster's value is the mean of the seen texels in it, its position their centroid.
// - Push, from the top down: a node with no seen texel takes a convex combination of its
//   parent and the parent's neighbours, the 4 nearest: Gaussian weights on the world distance
//   (sigma half a parent cube) tilted to maximum-entropy coordinates (Sukumar, "Construction of
//   polygonal interpolants: a maximum entropy approach", IJNME 2004), so that their weighted
//   centroid is the node's own on its tangent plane (on a regular grid: bilinear).
// - Smoothing: at every level, `smoothing_passes` Jacobi passes (the same kind of weights over
//   the node's neighbours, seen ones held fixed) over the unseen nodes within that many
//   neighbours of a seen one: the band where the data enter at that scale. A hole narrower than
//   about twice that is smoothed whole at some level; deeper in, the push interpolates the
//   smoothed coarser levels.
// Everything but the colours is independent of the view (the hole set is fixed per asset), so
// the constructor does the geometry once and apply() only runs the plan.
//
// Properties. Every filled value is a convex combination of seen values of the same view (it
// lies within their range, channel by channel: a maximum principle); the plan is fixed, so the
// fill is deterministic and independent of the thread count; a linear function of the surface
// position is reproduced to rounding inside holes enclosed by seen texels on flat, isometric
// charts, across seams between such charts too.
//
// Limits. The fill is smooth: it fills in low frequencies only, never texture or edges; far from
// the seen texels (deep in a whole unseen chart) it relaxes towards the mean of its
// surroundings, as a harmonic fill does. Holes with no path to a seen texel through neighbours
// and seams (an island chart without a seam map, or an asset nothing is seen in) are not filled:
// they stay kUnseen in the unseen colour. Near open boundaries, and where a node's candidates do
// not surround it, the weights fall back to the plain Gaussian ones: still convex, no longer
// exact for linear functions.
//
// Cost (tests/bench/hole_fill_bench.cpp measures it against blend_view in the same run).
// Construction: union-finds, a sort per level and a small Newton solve per row, so O(n log n)
// in the texels of the components with holes; a temporary table of 4 bytes per atlas texel;
// nothing when the asset has no holes. The plan: 80
// to 160 bytes per hole. apply(): about 10 weighted taps per hole deep inside a hole (its push,
// a third more for the coarser levels), about 40 in the smoothing band, a read of every seen
// texel that a pull or a smoothing row needs, then fill_gutter: about half a blend_view on the
// sphere, 5% of one on the plane.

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
};

// The fill plan of one asset. Build it once (it reads the texel table, the charts and the seam
// map, not the samples), then apply() it to every view the asset is blended into.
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
