#pragma once
// Texture-space relief: parallax over the asset's height field (runtime/asset.h AssetData::heights,
// chunks HGHT and HPAG in runtime/ASSET_FORMAT.md). Per view, march_relief finds for every texel
// record r the first point where the viewer's ray through r's proxy point meets the displaced
// surface p + h n, marching in texture space as parallax occlusion mapping does, and gives a remap:
// record r shows record source[r]'s samples, blended with weights computed at position[r].
// blend_view and blend_t_n take it, so every blend mode, the seam strategies and hole filling work
// unchanged: a crossing on a record no camera sees keeps the record's own samples, so the set of
// seen records (and the hole-fill plan) does not change. As the viewer leaves the cameras'
// directions the march turns toward them (ReliefOptions::fade_start, fade_end), so that a view from
// far below or beside the capture cannot tear; across chart borders it continues through the seam
// map as far as it reaches, else it stops at the chart's border.
// The march, its bounds and the turn: docs/relief.md "Parallax".

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "runtime/asset.h"

namespace machtex {

struct ReliefOptions {
  bool enabled = true;   // march when the asset has heights (false: play it as the bare proxy)
  int max_steps = 8;     // linear steps along a ray's footprint, at most (one per 2 texels below that)
  int refine_steps = 4;  // bisection steps after the first step below the height field
  float min_cos = 0.2f;  // the view ray's |cos| to the normal is clamped to at least this, so that
                         // grazing views march a bounded footprint (about 5x the height range)
  // The turn toward the cameras' directions (docs/relief.md), degrees from the nearest camera
  // direction: the viewer's own direction within fade_start (about the spacing of a capture's
  // neighbouring photos), the cameras' beyond fade_end. fade_end <= 0: always the viewer's.
  float fade_start = 10.f;
  float fade_end = 25.f;
};
// "on" / "off".
bool parse_relief_switch(const std::string& text, bool* out);

class SeamNeighbourhood;

// What the march needs of an asset, built once (it depends on the asset alone): the record of every
// atlas texel, each record's texel-space gradient of world position (from its chart neighbours),
// the seam neighbourhood. Empty (has_relief() false) for an asset without heights. The asset must
// outlive it.
class ReliefField {
 public:
  explicit ReliefField(const AssetView& asset);
  ~ReliefField();
  ReliefField(ReliefField&&) noexcept;
  ReliefField& operator=(ReliefField&&) noexcept;

  bool has_relief() const { return has_relief_; }
  const AssetView& asset() const { return *asset_; }
  // The displaced surface point of record r: position + h * normal.
  glm::vec3 displaced(size_t record) const { return displaced_[record]; }
  // What a march of record r reads besides the heights (the glTF export hands these to the
  // browser player, runtime/web/EXTENSION.md "Relief"): its unit normal, its texel-space frame
  // (a tangential world offset dp moves the texel coordinates by (grad_x . dp, grad_y . dp); both
  // zero where the record has no frame and never marches) and its chart (0 without a seam map).
  glm::vec3 normal(size_t record) const { return normal_[record]; }
  glm::vec3 grad_x(size_t record) const { return grad_x_[record]; }
  glm::vec3 grad_y(size_t record) const { return grad_y_[record]; }
  uint32_t chart(size_t record) const { return chart_[record]; }
  // True when the march continues across chart borders through the seam map (the asset has
  // texel charts); false for a single-chart atlas, where it stops at the atlas's proxy texels.
  bool crosses_seams() const { return seams_ != nullptr; }
  // Bytes the field holds (the per-record tables and the texel -> record map).
  size_t bytes() const;
  // Records that can move (a non-zero height within a tile of them).
  size_t active_count() const { return active_.size(); }

  // ---- Read-only views for exporters (runtime/io/gltf_export.cpp hands the browser player what
  // the march reads; runtime/web/EXTENSION.md "Relief"). They change nothing of the march. ----
  // The seam neighbourhood the march's probes go through (SeamNeighbourhood::locate); nullptr
  // when it does not cross seams (crosses_seams() false).
  const SeamNeighbourhood* seam_neighbourhood() const { return seams_.get(); }
  // ---- end of the exporters' views ----

 private:
  friend void march_relief(const ReliefField&, const glm::vec3&, const ReliefOptions&, struct ReliefRemap*);
  friend void march_records(const ReliefField&, const glm::vec3&, const ReliefOptions&, const std::vector<uint32_t>&,
                            std::vector<uint32_t>*);
  friend class ReliefMarcher;
  void build_tiles();
  const AssetView* asset_;
  bool has_relief_ = false;
  int width_ = 0, height_ = 0, page_height_ = 0;
  std::vector<int32_t> record_at_;      // per atlas texel: its record, -1 off the proxy
  // Per atlas texel, what a march step reads (one load) and what a crossing there shows (the same
  // cache line): its record's height (NaN off the proxy) and its record (-1 off the proxy and where
  // no camera sees the record).
  struct Cell {
    float h;
    int32_t seen_record;
  };
  std::vector<Cell> cells_;
  std::vector<uint32_t> chart_;         // per record (all 0 without a seam map)
  std::vector<glm::vec3> normal_;       // per record, unit
  std::vector<glm::vec3> displaced_;    // per record
  std::vector<glm::vec3> grad_x_, grad_y_;  // per record: texel offset = (grad_x . dp, grad_y . dp)
  std::vector<glm::vec2> centre_;       // per record: its texel's centre, texel coordinates
  std::vector<uint32_t> page_;          // per record: its page (the bounds a march starts from)
  // Height bounds per 8-texel tile, each over its 3 x 3 tile neighbourhood: a conservative bound on
  // the heights within a tile of any point of the tile.
  static constexpr int kTileShift = 3;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<glm::vec2> bounds_;  // (min, max)
  std::vector<uint32_t> active_;   // the records whose tile bound is not (0, 0): the only ones that march
  // The fade (per tile): the point it is measured from (the record nearest the tile's centre) and
  // the cameras that see a texel of the tile (fade_cameras_[fade_offsets_[t] .. fade_offsets_[t+1])).
  std::vector<glm::vec3> fade_point_;
  std::vector<uint8_t> fade_has_point_;
  std::vector<uint32_t> fade_offsets_;
  std::vector<uint16_t> fade_cameras_;
  std::vector<glm::vec3> camera_centres_;
  std::unique_ptr<SeamNeighbourhood> seams_;
};

// A view's remap of the texel records (see the top of this file). Resized to the record count.
struct ReliefRemap {
  std::vector<uint32_t> source;     // per record: the record whose samples the view shows there
  std::vector<glm::vec3> position;  // per record: the surface point shown, where weights are computed
  size_t moved = 0;                 // records whose source is another record
  float mean_fade = 1.f;            // the mean share of the viewer's direction (alpha) over the
                                    // records that can move
  const void* identity_of = nullptr;  // the field whose still records this remap already holds
};

// Marches every record's ray from `viewer` (world, metres) into `out` (reused across views: no
// allocation once sized, and records that cannot move are written once). Multi-threaded
// (runtime/parallel.h), independent of the thread count. A field without relief, or relief off,
// gives the identity (every record its own source at its displaced point).
void march_relief(const ReliefField& field, const glm::vec3& viewer, const ReliefOptions& options,
                  ReliefRemap* out);

// march_relief's source records for `records` alone (indices of texel records), into `sources`
// (resized): what a view shows at those records, for a caller that samples a view (the bake's
// self-check). A field without relief, or relief off, gives every record itself.
void march_records(const ReliefField& field, const glm::vec3& viewer, const ReliefOptions& options,
                   const std::vector<uint32_t>& records, std::vector<uint32_t>* sources);

}  // namespace machtex
