#pragma once
// Per-view blending in texture space (docs/method.md "Blending"; paper §3 and §7.3).
//
// For every texel of the asset, the cameras that see it are ranked by the penalty
// p_i = 1 - cos(theta_i), theta_i the angle at the texel between the viewer and camera i; the k
// best get fitness weights (Buehler's ULR or the angular k-best blend), multiplied by the sample's
// feathered border weight and normalised. The blend mode then combines t_n and t_m.
//
// Rules shared by every mode (docs/method.md "Blending" leaves these open; they are fixed here):
// - Ranking ties go to the lower camera index (samples are stored in ascending camera order).
// - p_t is the (k+1)-th smallest penalty, +inf when k or fewer cameras see the texel.
// - All-zero weight sum (every one of the k best has p_i = p_t, or zero border weight): the
//   best-ranked camera (smallest penalty) gets weight 1. Nothing is ever left black.
// - "best" and "second" are the cameras with the largest and second-largest *final* weight
//   (ties: the better-ranked). Without border feathering that is the smallest and second-smallest
//   penalty; near a photo's border the feathering can reorder them, which is what it is for.
// - fdi with no second camera of non-zero weight (one camera sees the texel, or k = 1) takes t_m
//   from the best camera alone (s = 1), so fdi == linear == nearest there.
// - With k = 2 the normalised weights satisfy w_best + w_second = 1, so fdi_share at width W = 1
//   equals w_best and fdi's t_m is exactly linear's; W -> inf gives the equal mix s = 1/2.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/asset.h"

namespace machtex {

enum class BlendMode {
  nearest,  // the best camera's full sample t_n + t_m
  linear,   // sum w_i (t_n,i + t_m,i)       (Debevec / Buehler)
  fdi,      // sum w_i t_n,i + t_m cross-faded between the two best over width W
  // The paper's own scheme (§7.3, §10), kept as a baseline: t_n cross-faded between the two
  // highest-weighted cameras only, (w_b t_n,b + w_s t_n,s) / (w_b + w_s), and t_m from the best
  // alone (no t_m cross-fade; W is ignored). With k = 2 it equals fdi at W = 0; with k > 2 the
  // cameras beyond the two best are dropped, which is where its "second-best image" seams come
  // from. One camera: its full sample.
  fdi_paper,
};
enum class Weighting {
  ulr,      // Buehler et al. 2001: (1 - p_i/p_t) / max(p_i, eps), epipole-consistent
  angular,  // Debevec-style k-best: 1 - p_i/p_t
};
const char* to_string(BlendMode mode);  // "nearest", "linear", "fdi", "fdi-paper"
const char* to_string(Weighting weighting);
bool parse_blend_mode(const std::string& text, BlendMode* out);
// Every mode's name, separated by `separator` ("nearest, linear, fdi, fdi-paper"), for messages.
std::string blend_mode_names(const char* separator = ", ");
bool parse_weighting(const std::string& text, Weighting* out);

constexpr int kMaxBlendCameras = 16;  // upper bound on BlendOptions::k (fixed-size selection)

struct BlendOptions {
  BlendMode mode = BlendMode::fdi;
  Weighting weighting = Weighting::ulr;
  int k = 2;               // cameras blended per texel (the paper's two-image cross-fade);
                           // clamped to [1, kMaxBlendCameras]
  float fdi_width = 0.3f;  // W in normalised weight; 0 = t_m from the best camera only
  float ulr_epsilon = 1e-4f;  // ULR's epsilon on the penalty (avoids division by zero)
};

// The view's atlas texture. Texel state: 0 = not on the proxy (outside every chart),
// 1 = seen (blended), 2 = unseen (no camera sees it; drawn in `unseen_colour`), 3 and 4 = a
// gutter texel (asset GutterRecord) repeating the rgb and t_m_camera of a seen (3) or unseen (4)
// chart texel: the charts dilated outward, so that plain bilinear sampling of `rgb` near a chart
// border reads only that chart; 5 = a hole, an unseen texel whose colour was filled in from its
// neighbourhood (runtime/hole_fill.h), and 6 = a gutter texel repeating one. Metrics count kSeen
// texels only; filled texels are drawn but never counted as seen.
struct ViewTexture {
  enum State : uint8_t {
    kEmpty = 0, kSeen = 1, kUnseen = 2, kGutterSeen = 3, kGutterUnseen = 4, kFilled = 5, kGutterFilled = 6
  };
  // Whether a texel carries a chart's colour (its own or, in a gutter, a neighbour's).
  static bool has_colour(uint8_t state) { return state != kEmpty; }
  // Whether a texel shows a seen surface point (its own or its gutter source's).
  static bool shows_seen(uint8_t state) { return state == kSeen || state == kGutterSeen; }
  // Whether a texel shows a hole filled from its neighbourhood (its own or its gutter source's).
  static bool shows_filled(uint8_t state) { return state == kFilled || state == kGutterFilled; }
  // The gutter state that repeats a chart texel of state `source`.
  static uint8_t gutter_of(uint8_t source) {
    return shows_seen(source) ? kGutterSeen : (shows_filled(source) ? kGutterFilled : kGutterUnseen);
  }
  int width = 0;
  int height = 0;
  std::vector<float> rgb;           // linear light, width * height * 3
  std::vector<uint8_t> state;       // width * height
  std::vector<uint16_t> t_m_camera; // width * height: camera t_m mostly comes from (0xffff: none)
};

constexpr uint16_t kNoCamera = 0xffff;

struct ReliefRemap;  // runtime/relief.h

// Incremental ranking: the k+1 best cameras of every texel record, kept from the view that
// ranked them, so that the next views rank again only the texels whose set can have changed.
// Bound: the ranking by cos theta_i is the ranking by the chord q_i = |a - c_i| between the unit
// direction a from the texel's point x to the viewer and the unit direction c_i to camera i
// (cos = 1 - q^2 / 2). The c_i do not move with the viewer, so when a moves to a', every q_i
// moves by at most |a' - a| (the triangle inequality). With q_in the chord of the worst camera a
// texel keeps and q_out that of the best it leaves out, at the view that ranked it, no camera
// from outside can pass one inside while |a' - a| < (q_out - q_in) / 2 less a margin that keeps
// their cosines kRankTolerance apart (the rounding allowance of the ranking's float keys). The
// texel stores a, the kept samples and that bound squared; each later view compares |a' - a|^2
// with it and ranks again only where it fails. A texel keeps the j best, j = k+1 .. k+1+kRankSpare,
// with the widest gap after them (the k+1 best are among them), or all its cameras when they fit,
// which never need ranking again. Kept texels score only those and rank them with the full pass's
// keys and comparisons, so the output is the full re-blend's, bit for bit. Used without relief
// (a relief march moves x and the record shown per view).
constexpr float kRankTolerance = 1e-4f;  // in cos theta: ~1000x the rounding of the keys at scene scales
constexpr int kRankSpare = 1;  // cameras a texel may keep beyond the k+1 best
// A RankCache serves one asset at a time (it recognises a new texel table or k and starts over,
// but not an asset freed and another read into the same memory: clear() it when you switch).
class RankCache {
 public:
  // Forgets every ranking (the next view ranks every texel).
  void clear() { records_ = 0; }
  // Of the last view blended through this cache: records whose ranking was reused / ranked again.
  size_t reused() const { return reused_; }
  size_t reranked() const { return reranked_; }

 private:
  friend struct RankCacheAccess;
  const void* asset_ = nullptr;  // what the rankings are of: the asset's texel table, k
  size_t records_ = 0;
  int k_ = 0;
  std::vector<glm::vec3> direction_;  // a_0 per record (0: not ranked yet)
  std::vector<float> guard_;          // reuse while |a - a_0|^2 < guard (negative: never, inf: always)
  std::vector<uint16_t> item_;        // per record k+1+kRankSpare entries: the kept samples' index in its list, ascending
  std::vector<uint8_t> count_;        // entries of item_ in use per record
  size_t reused_ = 0, reranked_ = 0;
};

// Blends the asset for a viewer at world position `viewer` (metres) into `out`, then fills the
// asset's gutter texels from their sources. Every atlas texel is written (rgb, state, t_m_camera), so `out` may be reused across views and assets; its
// vectors are resized only when the atlas size changes (no allocation per view otherwise).
// Unseen texels get `unseen_colour` (linear RGB), empty texels 0. Multi-threaded with
// runtime/parallel.h; the result does not depend on the thread count. Samples must be valid as
// the asset reader guarantees (finite halves, t_n + t_m in 0..255).
// `relief` (optional, runtime/relief.h: march_relief for this viewer and asset): each record shows
// the samples of the record its viewer ray meets on the displaced surface, weighted there.
// `ranks` (optional, not with `relief`): rankings kept between views (RankCache); the output is
// the same with or without it.
void blend_view(const AssetView& asset, const glm::vec3& viewer, const BlendOptions& options,
                ViewTexture* out, const glm::vec3& unseen_colour = glm::vec3(1, 0, 1),
                const ReliefRemap* relief = nullptr, RankCache* ranks = nullptr);

// The t_m candidates of one texel record for the seam strategies (runtime/seams.h): the samples
// of the largest and second-largest final weight (ties and fallbacks as above) and those weights.
constexpr uint32_t kNoSample = 0xffffffffu;
struct TmCandidate {
  uint32_t sample[2];  // index into the asset's sample array; sample[1] = kNoSample: no second
  float weight[2];     // normalised fitness weights (weight[1] = 0 without a second)
  uint16_t camera[2];  // their cameras (kNoCamera without)
  float t_m[2][3];     // their t_m, linear light (0 without)
};

// The t_n half of a blend, for callers that choose t_m themselves (runtime/seams.h): like
// blend_view with every texel's rgb = sum w_i t_n,i over the k best (options.mode is ignored),
// and `candidates` (resized to the asset's texel record count, in record order) receives each
// seen record's two best samples; unseen records get {kNoSample, kNoSample}. t_m_camera is the
// best camera. Gutters are NOT filled (the caller adds t_m first, then calls fill_gutter). Needs fewer than 2^32 - 1 samples (MACHTEX_CHECK).
void blend_t_n(const AssetView& asset, const glm::vec3& viewer, const BlendOptions& options,
               ViewTexture* out, std::vector<TmCandidate>* candidates,
               const glm::vec3& unseen_colour = glm::vec3(1, 0, 1), const ReliefRemap* relief = nullptr,
               RankCache* ranks = nullptr);

// Fills the asset's gutter texels of a blended texture (the atlas's size) from their sources;
// blend_view calls it. For textures made otherwise (a filtered copy, say).
void fill_gutter(const AssetView& asset, ViewTexture* texture);

// Bytes of asset data one blend_view call reads (texel table, offsets and samples): the figure
// to compare against memory bandwidth.
size_t blend_bytes_read(const AssetView& asset);

// The fitness weights of one texel, exposed for tests and tools: `penalties` of the cameras that
// see it (in camera order, which breaks ties) and their border weights in [0, 1] (nullptr = all
// 1) -> `weights` (same order, zero outside the k best, non-negative, summing to 1 when
// count > 0; see the fallback rule above). blend_view applies the same rule (it ranks by cosine
// and evaluates the weights in another order, so the two agree to float rounding).
void fitness_weights(const float* penalties, const float* border_weights, int count,
                     const BlendOptions& options, float* weights);

// s in the fdi rule (docs/method.md "Blending"): the share of the best camera's t_m,
// s = clamp(0.5 + (w_best - w_second) / (2 W), 0, 1); W <= 0 is the step function (nearest t_m,
// 1/2 on an exact tie).
inline float fdi_share(float w_best, float w_second, float width) {
  if (width <= 0.f) return w_best > w_second ? 1.f : (w_best == w_second ? 0.5f : 0.f);
  return glm::clamp(0.5f + (w_best - w_second) / (2.f * width), 0.f, 1.f);
}

}  // namespace machtex
