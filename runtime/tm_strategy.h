#pragma once
// The seam strategy interface: whatever chooses, per view, each texel's t_m under fdi.
//
// A seam strategy (runtime/seams.h) replaces fdi's per-texel t_m rule. The driver (SeamBlender,
// and through it the playback object) blends t_n over the strategy's t_n_cameras() (blend_t_n),
// hands the strategy that t_n texture with every texel record's two t_m candidates and their
// weights, the seam-map neighbourhood and whether state from earlier views may be used, and the
// strategy returns, through a TmOutput, each seen record's t_m (linear RGB, and the camera it
// mostly comes from) or its share between the two candidates. The driver then fills the gutters.
// The built-in strategies, `smooth` and `cut` (SeamStrategy, runtime/seams.h), are implementations
// of it like any other; a third-party strategy derives from TmStrategy and is handed to
// SeamBlender or Playback, with no change to the runtime.
//
// Threads: choose() is called from the thread that called SeamBlender::blend; it may use
// runtime/parallel.h itself. TmOutput::set and set_share are safe to call concurrently for
// distinct records.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/seam_filter.h"
#include "runtime/status.h"

namespace machtex {

struct TemporalOptions;  // runtime/seams.h

// What a strategy is handed for one view.
struct TmView {
  const AssetView& asset;
  const SeamNeighbourhood& neighbourhood;  // texel neighbourhoods through the seam map
  glm::vec3 viewer;                        // world position, metres
  // This view's t_n blend (blend_t_n over t_n_cameras): rgb = sum w_i t_n,i (linear), state,
  // t_m_camera = each texel's best camera. TmOutput adds t_m into this same texture (no copy),
  // so a strategy that reads t_n at texels other than the one it sets must read before it sets.
  const ViewTexture& t_n;
  // Per texel record (the asset's record order): the two best samples, their weights, cameras
  // and decoded t_m (blend.h TmCandidate); unseen records have sample[0] == kNoSample.
  const std::vector<TmCandidate>& candidates;
  // Temporal coherence for this view: null = none, the result must depend on this view alone
  // (a single render, or TemporalOptions::enabled false); otherwise the strategy may keep state
  // from the views before (until reset()).
  const TemporalOptions* temporal;
};

// Where a strategy writes its answer: either into the view's texture (the driver's, t_m added to
// t_n in place) or into per-record arrays (records() * 3 floats of t_m and records() cameras,
// set to 0 and each record's best camera on construction; for callers that want the answer
// itself, such as the Python module). Records the strategy does not set keep t_n alone (t_m 0)
// and the best camera; unseen records are never set.
class TmOutput {
 public:
  // Into `texture` (the view's t_n texture) for the records of `asset` and their `candidates`.
  TmOutput(const AssetView& asset, const std::vector<TmCandidate>& candidates, ViewTexture* texture);
  // Into `t_m` (records * 3) and `camera` (records) arrays, indexed by record.
  TmOutput(const AssetView& asset, const std::vector<TmCandidate>& candidates, float* t_m, uint16_t* camera);

  size_t records() const { return records_; }

  // Record `record` (at atlas texel `texel`, asset.texels[record].texel) takes t_m (linear RGB),
  // mostly from `camera`.
  void set(size_t record, uint32_t texel, const glm::vec3& t_m, uint16_t camera) {
    const size_t i = by_record_ ? record : texel;
    rgb_[3 * i] += t_m.x;
    rgb_[3 * i + 1] += t_m.y;
    rgb_[3 * i + 2] += t_m.z;
    camera_[i] = camera;
  }
  // Record `record` takes share `s` (in [0, 1]) of its best candidate's t_m and 1 - s of the
  // second's (all of the best's when it has no second); its camera is the larger share's.
  void set_share(size_t record, float s);

  // The whole answer at once, for records that are seen: t_m (records * 3, linear RGB) and, when
  // given, cameras (records; otherwise each record keeps its best camera). Or shares (records).
  // Multi-threaded. Values must be finite (shares in [0, 1]): the caller checks (check_t_m).
  void set_all(const float* t_m, const uint16_t* cameras);
  void set_all_shares(const float* shares);

 private:
  const AssetView& asset_;
  const std::vector<TmCandidate>& candidates_;
  size_t records_ = 0;
  bool by_record_ = false;
  float* rgb_ = nullptr;
  uint16_t* camera_ = nullptr;
};

// The first seen record whose t_m (records * 3) is not finite, or whose share is not in [0, 1]
// (shares: records), or records when there is none: for drivers that take answers from code they
// do not trust (the Python module).
size_t first_bad_t_m(const std::vector<TmCandidate>& candidates, const float* t_m);
size_t first_bad_share(const std::vector<TmCandidate>& candidates, const float* shares);

class TmStrategy {
 public:
  virtual ~TmStrategy() = default;

  // Its name in reports: fdi under strategy "smooth" is "fdi+smooth".
  virtual std::string name() const = 0;
  // Cameras the view's t_n is blended over (BlendOptions::k of blend_t_n); 0 = the blend's k.
  virtual int t_n_cameras() const { return 0; }
  // Called once by the driver before the first view of `asset` (both outlive the strategy's use
  // with them): precompute what depends on the asset alone. An error stops the driver (its
  // status(), and every view is then t_n alone).
  virtual Status prepare(const AssetView& asset, const SeamNeighbourhood& neighbourhood) { return Status::ok(); }
  // One view: set each seen record's t_m through `out`. An error is kept as the driver's status;
  // the view is then left as it stands (t_n plus whatever was set). A strategy serves one driver
  // at a time: it keeps that stream's state.
  virtual Status choose(const TmView& view, TmOutput* out) = 0;
  // Forgets the state kept between views (the next view starts fresh).
  virtual void reset() {}
};

}  // namespace machtex
