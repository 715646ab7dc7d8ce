// Per-view blending in texture space: fitness weights (Buehler et al. 2001 ULR, and the
// Debevec-style angular k-best blend) and the blend modes nearest / linear / fdi (Watson,
// O'Brien, Wright §7.3; docs/method.md "Blending"). The rules that the paper and the README leave open
// are stated in blend.h.
//
// The inner loop is what the runtime's speed target is about (>= 30 views/s for a 1024^2 atlas
// with 8 cameras per texel on 2 cores). It streams the texel table, the offsets and the samples
// once, in order, in blocks of texels and three passes per block: (1) rank every camera by
// cos(theta) with one dot product and no square root or division (a small fixed-size insertion
// sort keeps the k+1 best; unrolled for k = 2); (2) exact penalties p = 1 - cos for those k+1;
// (3) weights and colours, branch-free for k = 2, decoding only the samples it blends (sRGB LUT,
// branch-light half conversion). Each output texel is written exactly once; nothing is
// allocated per view once the output has its size.

#include "runtime/blend.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#include "runtime/check.h"
#include "runtime/image.h"
#include "runtime/parallel.h"
#include "runtime/relief.h"

namespace machtex {

const char* to_string(BlendMode mode) {
  switch (mode) {
    case BlendMode::nearest: return "nearest";
    case BlendMode::linear: return "linear";
    case BlendMode::fdi: return "fdi";
    case BlendMode::fdi_paper: return "fdi-paper";
  }
  return "unknown";
}

const char* to_string(Weighting weighting) {
  switch (weighting) {
    case Weighting::ulr: return "ulr";
    case Weighting::angular: return "angular";
  }
  return "unknown";
}

constexpr BlendMode kAllModes[] = {BlendMode::nearest, BlendMode::linear, BlendMode::fdi, BlendMode::fdi_paper};

bool parse_blend_mode(const std::string& text, BlendMode* out) {
  for (BlendMode m : kAllModes)
    if (text == to_string(m)) {
      *out = m;
      return true;
    }
  return false;
}

std::string blend_mode_names(const char* separator) {
  std::string names;
  for (BlendMode m : kAllModes) names += (names.empty() ? "" : separator) + std::string(to_string(m));
  return names;
}

bool parse_weighting(const std::string& text, Weighting* out) {
  for (Weighting w : {Weighting::ulr, Weighting::angular})
    if (text == to_string(w)) {
      *out = w;
      return true;
    }
  return false;
}

size_t blend_bytes_read(const AssetView& asset) {
  const size_t sample_bytes =
      asset.encoding == SampleEncoding::srgb8 ? sizeof(Sample8) : sizeof(SampleHalf);
  return asset.texels.size * sizeof(TexelRecord) + asset.sample_offsets.size * sizeof(uint64_t) +
         asset.sample_count() * sample_bytes + asset.gutter.size * sizeof(GutterRecord);
}

namespace {

// What a blend kernel writes per texel: the colour of one of the user-facing modes (blend_view),
// or t_n alone with the two best t_m candidates (blend_t_n, for the seam strategies).
enum class Kernel : uint8_t { nearest, linear, fdi, fdi_paper, t_n_candidates };

constexpr float kInf = std::numeric_limits<float>::infinity();

int clamp_k(int k) { return std::clamp(k, 1, kMaxBlendCameras); }
// ULR's epsilon, kept positive so that 1 / max(p, eps) stays finite.
float clamp_epsilon(float eps) { return std::isfinite(eps) && eps > 1e-20f ? eps : 1e-20f; }

// The `cap` best items seen so far, best first; a stable insertion sort, so equal keys keep
// their arrival (camera) order. Either by a key (smaller is better: fitness_weights ranks
// penalties) or by a ratio key/den with den > 0 (larger is better: blend_view ranks cosines
// without dividing).
template <int kCapacity>
struct RankingOf {
  int n = 0;
  float key[kCapacity];
  float den[kCapacity];
  uint32_t item[kCapacity];

  inline void insert_ascending(int cap, float k, uint32_t i) {
    int j;
    if (n < cap) {
      j = n++;
    } else {
      if (!(k < key[cap - 1])) return;
      j = cap - 1;
    }
    while (j > 0 && key[j - 1] > k) {
      key[j] = key[j - 1];
      item[j] = item[j - 1];
      --j;
    }
    key[j] = k;
    item[j] = i;
  }

  inline void insert_descending_ratio(int cap, float num, float d, uint32_t i) {
    int j;
    if (n < cap) {
      j = n++;
    } else {
      if (!(num * den[cap - 1] > key[cap - 1] * d)) return;
      j = cap - 1;
    }
    while (j > 0 && key[j - 1] * d < num * den[j - 1]) {
      key[j] = key[j - 1];
      den[j] = den[j - 1];
      item[j] = item[j - 1];
      --j;
    }
    key[j] = num;
    den[j] = d;
    item[j] = i;
  }

  // insert_descending_ratio for cap = 3 (k = 2), unrolled.
  inline void insert_descending_ratio3(float num, float d, uint32_t i) {
    if (n < 3) {
      insert_descending_ratio(3, num, d, i);
      return;
    }
    if (!(num * den[2] > key[2] * d)) return;
    if (num * den[1] > key[1] * d) {
      key[2] = key[1];
      den[2] = den[1];
      item[2] = item[1];
      if (num * den[0] > key[0] * d) {
        key[1] = key[0];
        den[1] = den[0];
        item[1] = item[0];
        key[0] = num;
        den[0] = d;
        item[0] = i;
      } else {
        key[1] = num;
        den[1] = d;
        item[1] = i;
      }
    } else {
      key[2] = num;
      den[2] = d;
      item[2] = i;
    }
  }
};
// k + 1 kept; and kRankSpare + 1 more for a RankCache, which measures the gaps after them (a type
// of its own: the larger arrays cost the plain pass 1.2% more instructions).
using Ranking = RankingOf<kMaxBlendCameras + 1>;
using WideRanking = RankingOf<kMaxBlendCameras + 2 + kRankSpare>;

// Fitness weights of the k best into w[0..m), m = min(k, n), from the penalties of the n ranked
// cameras (ascending, n <= k + 1) and the border weights of the first m; normalised, with the
// all-zero fallback of blend.h. Returns m.
//   ulr:     (1 - p_i/p_t) / max(p_i, eps)   angular: 1 - p_i/p_t
// computed as (p_t - p_i) [/ max(p_i, eps)], the common factor 1/p_t cancelling in the
// normalisation; with p_t = inf the factor (1 - p_i/p_t) is 1.
template <Weighting kWeighting>
inline int rank_weights(const float* penalty, int n, int k, const float* border, float eps, float* w) {
  const int m = std::min(k, n);
  const bool has_p_t = n > k;
  const float p_t = has_p_t ? penalty[k] : 0.f;
  float sum = 0.f;
  for (int j = 0; j < m; ++j) {
    const float p = penalty[j];
    // max(): p <= p_t by the ranking, up to rounding between the ranking key and the penalty.
    // p_t = 0 means every one of the k+1 best coincides with the viewer's direction: weight 0
    // here, and the fallback below picks the best-ranked.
    float f = has_p_t ? std::max(p_t - p, 0.f) : 1.f;
    if (kWeighting == Weighting::ulr) f /= std::max(p, eps);
    f *= border[j];
    w[j] = f;
    sum += f;
  }
  if (sum > 0.f && sum < kInf) {
    const float inv = 1.f / sum;
    for (int j = 0; j < m; ++j) w[j] *= inv;
  } else {
    for (int j = 0; j < m; ++j) w[j] = 0.f;
    if (m > 0) w[0] = 1.f;
  }
  return m;
}

// Largest final weight (ties: better rank) and the second largest non-zero one (-1 if none).
inline void best_two(const float* w, int m, int* best, int* second) {
  int b = 0;
  for (int j = 1; j < m; ++j)
    if (w[j] > w[b]) b = j;
  int s = -1;
  for (int j = 0; j < m; ++j)
    if (j != b && w[j] > 0.f && (s < 0 || w[j] > w[s])) s = j;
  *best = b;
  *second = s;
}

// Branch-light binary16 -> float for finite values (the reader rejects others): normals by
// re-biasing the exponent, subnormals (|h| < 2^-14) as an exact integer times 2^-24.
inline float half_bits_to_float(uint16_t h) {
  const uint32_t mag = h & 0x7fffu;
  float f;
  if (mag >= 0x0400u) {
    const uint32_t bits = (mag << 13) + (112u << 23);
    std::memcpy(&f, &bits, 4);
  } else {
    f = float(mag) * 0x1p-24f;
  }
  return (h & 0x8000u) ? -f : f;
}

// Per-encoding access to a sample's colour and border weight, in linear light. Matches
// decode_srgb8 / decode_half (runtime/sample_codec.h).
struct Codec8 {
  using Sample = Sample8;
  const float* lut;
  float border(const Sample8& s) const { return float(s.weight) * (1.f / 255.f); }
  glm::vec3 full(const Sample8& s) const {
    return {lut[int(s.t_n[0]) + s.t_m[0]], lut[int(s.t_n[1]) + s.t_m[1]],
            lut[int(s.t_n[2]) + s.t_m[2]]};
  }
  glm::vec3 t_n(const Sample8& s) const { return {lut[s.t_n[0]], lut[s.t_n[1]], lut[s.t_n[2]]}; }
  glm::vec3 t_m(const Sample8& s) const { return full(s) - t_n(s); }
};

struct CodecHalf {
  using Sample = SampleHalf;
  float border(const SampleHalf& s) const { return float(s.weight) * (1.f / 65535.f); }
  glm::vec3 t_n(const SampleHalf& s) const {
    return {half_bits_to_float(s.t_n[0]), half_bits_to_float(s.t_n[1]), half_bits_to_float(s.t_n[2])};
  }
  glm::vec3 t_m(const SampleHalf& s) const {
    return {half_bits_to_float(s.t_m[0]), half_bits_to_float(s.t_m[1]), half_bits_to_float(s.t_m[2])};
  }
  glm::vec3 full(const SampleHalf& s) const { return t_n(s) + t_m(s); }
};

struct BlendJob {
  const TexelRecord* texels;
  const uint64_t* offsets;
  const void* samples;
  size_t record_count;
  size_t texel_count;  // atlas width * height
  const glm::vec4* centres;      // C_i
  const glm::vec4* from_viewer;  // (C_i - V, |C_i - V|^2)
  glm::vec3 viewer;
  int k;
  float eps;
  float fdi_width;
  float inv_two_width;  // 1 / (2 fdi_width) when fdi_width > 0
  glm::vec3 unseen_colour;
  float* rgb;
  uint8_t* state;
  uint16_t* t_m_camera;
  TmCandidate* candidates;  // Kernel::t_n_candidates only
  // Relief (runtime/relief.h): record r shows record source[r]'s samples, weighted at
  // source_position[r]; null = every record its own at its own position.
  const uint32_t* source;
  const glm::vec3* source_position;
  // RankCache's arrays (null: rank every record), and per chunk the records reused.
  glm::vec3* rank_direction;
  float* rank_guard;
  uint16_t* rank_item;
  uint8_t* rank_count;
  std::atomic<size_t>* reused;
};

inline void write_empty(const BlendJob& job, size_t from, size_t to) {
  if (from >= to) return;
  std::fill(job.rgb + 3 * from, job.rgb + 3 * to, 0.f);
  std::fill(job.state + from, job.state + to, uint8_t(ViewTexture::kEmpty));
  std::fill(job.t_m_camera + from, job.t_m_camera + to, kNoCamera);
}

// Weights and colour of one texel for k = 2 (the paper's two-image cross-fade), without
// data-dependent branches: the same rules as rank_weights + best_two + the modes, written out for
// n = 1..3 ranked cameras (penalty ascending). Writes the texel's rgb and t_m_camera.
template <class Codec, Kernel kKernel, Weighting kWeighting>
inline void shade_pair(const BlendJob& job, const Codec& codec,
                       const typename Codec::Sample* const* sel, const float* penalty, int n,
                       size_t texel) {
  using Sample = typename Codec::Sample;
  const Sample& s0 = *sel[0];
  const Sample& s1 = *sel[n >= 2 ? 1 : 0];
  const float p0 = penalty[0], p1 = penalty[n >= 2 ? 1 : 0];
  const bool has_p_t = n == 3;
  const float p_t = penalty[has_p_t ? 2 : 0];
  // f_j = (1 - p_j/p_t) [/ max(p_j, eps)] * border_j up to a common factor; for two cameras
  // w0 = f0 / (f0 + f1) needs a single division once both are over a common denominator.
  float f0 = has_p_t ? std::max(p_t - p0, 0.f) : 1.f;
  float f1 = n < 2 ? 0.f : (has_p_t ? std::max(p_t - p1, 0.f) : 1.f);
  f0 *= codec.border(s0);
  f1 *= codec.border(s1);
  if (kWeighting == Weighting::ulr) {
    const float m0 = std::max(p0, job.eps), m1 = std::max(p1, job.eps);
    f0 *= m1;
    f1 *= m0;
  }
  const float sum = f0 + f1;
  const bool ok = sum > 0.f && sum < kInf;
  const float inv = 1.f / (ok ? sum : 1.f);
  const float w0 = ok ? f0 * inv : 1.f, w1 = ok ? f1 * inv : 0.f;
  const bool swap = w1 > w0;  // ties: the better-ranked
  const Sample& best = swap ? s1 : s0;
  glm::vec3 colour;
  if (kKernel == Kernel::nearest) {
    colour = codec.full(best);
  } else if (kKernel == Kernel::linear) {
    colour = w0 * codec.full(s0) + w1 * codec.full(s1);
  } else {
    const float w_best = swap ? w1 : w0, w_other = swap ? w0 : w1;
    // fdi_share with the division by 2W done once per view. No second camera of non-zero
    // weight: t_m from the best alone (blend.h).
    const float share =
        kKernel == Kernel::fdi_paper || !(w_other > 0.f)
            ? 1.f
            : (job.fdi_width > 0.f ? std::clamp(0.5f + (w_best - w_other) * job.inv_two_width, 0.f, 1.f)
                                   : fdi_share(w_best, w_other, 0.f));
    // sum w_j t_n,j + s t_m,best + (1 - s) t_m,other with t_m = full - t_n, gathered per
    // sample: sigma_j is sample j's share of t_m.
    const float sigma0 = swap ? 1.f - share : share, sigma1 = 1.f - sigma0;
    colour = (w0 - sigma0) * codec.t_n(s0) + sigma0 * codec.full(s0) + (w1 - sigma1) * codec.t_n(s1) +
             sigma1 * codec.full(s1);
  }
  float* out = job.rgb + 3 * texel;
  out[0] = colour.x;
  out[1] = colour.y;
  out[2] = colour.z;
  job.t_m_camera[texel] = best.camera;
}

// Texel records per block. blend_records works block by block in three passes (rank; exact
// penalties; weights and colours), so that the long sqrt/divide chains of one texel do not
// serialise the loop: within a pass the texels are independent and the CPU overlaps them.
constexpr int kBlock = 64;

constexpr int kRankCap = kMaxBlendCameras + 1;  // ranked cameras per texel, at most

// Passes 1 and 2 of blend_records are functions of their own for reading, but each
// instantiation of blend_records must still compile to one loop nest, as if they were written
// inline: several instantiations share a pass, so the compiler would otherwise keep it out of
// line. Pass 3 stays in blend_records: as a function of its own, even forced inline, GCC 12
// compiled the k > 2 kernels into 2% more instructions (callgrind).
#if defined(__GNUC__)
#define MACHTEX_BLEND_STEP inline __attribute__((always_inline))
#else
#define MACHTEX_BLEND_STEP inline
#endif

// One block's ranked cameras, between the passes (on blend_records' stack); texel t's j-th
// entry is at t * cap + j, cap = k + 1.
template <class Sample>
struct RankedBlock {
  int ranked[kBlock];                      // cameras kept per texel (<= cap; 0 = unseen)
  const Sample* chosen[kBlock * kRankCap];  // the ranked samples, best first
  float penalty[kBlock * kRankCap];
  glm::vec3 position[kBlock];              // x
  glm::vec3 to_viewer[kBlock];             // (V - x) / |V - x|
};

// The chord |a - c^| between the unit direction a from x to the viewer and the unit direction c^
// to camera i's centre: 2 sin(theta_i / 2), monotone in theta_i and, unlike acos of the cosine,
// precise at small angles.
inline float chord_to(const BlendJob& job, const glm::vec3& a, const glm::vec3& x, uint16_t camera) {
  const glm::vec4& centre = job.centres[camera];
  const glm::vec3 c(centre.x - x.x, centre.y - x.y, centre.z - x.z);
  const float cc = glm::dot(c, c);
  const glm::vec3 chord = a - c * (cc > 0.f ? 1.f / std::sqrt(cc) : 0.f);
  return std::sqrt(glm::dot(chord, chord));
}

// How far the direction to the viewer may move, as the chord |a - a_0|, before the camera at
// chord q_in (the worst kept) and the one at q_out >= q_in (the best left out) can trade places
// in the ranking with kRankTolerance to spare (blend.h): each camera's chord moves by at most
// |a - a_0| (the triangle inequality in R^3), and after a move of t = (q_out - q_in) / 2 - delta
// their cosines, 1 - q^2 / 2, still differ by (q_out'^2 - q_in'^2) / 2 >= 2 delta (q_in + delta),
// which is kRankTolerance for delta = tol / (q_in + sqrt(q_in^2 + 2 tol)). Less 1e-6 for the
// chords' own rounding. Negative: no move is safe.
inline float rank_move_bound(float q_in, float q_out) {
  const float delta = kRankTolerance / (q_in + std::sqrt(q_in * q_in + 2.f * kRankTolerance));
  return 0.5f * (q_out - q_in) - delta - 1e-6f;
}

// The ranking key of camera e = (C_i - V, |C_i - V|^2) for a record at distance `length` in
// unit direction `a` from the viewer: cos |cos| as num / den (rank_block).
struct Scorer {
  glm::vec3 a;
  float length, two_length, aa;
  inline void operator()(const glm::vec4& e, float* num, float* den) const {
    const float ae = a.x * e.x + a.y * e.y + a.z * e.z;
    const float d = ae + length;
    *num = d * std::abs(d);
    *den = std::max(two_length * ae + (e.w + aa), 1e-30f);
  }
};

// Ranks the n samples of one record into `ranking` (its `cap` best), keys as rank_block states.
// With `wide`, kRankSpare + 1 more, for the gaps a RankCache chooses from (remember_ranking).
template <class Sample, bool kPair, class R>
MACHTEX_BLEND_STEP void rank_samples(const BlendJob& job, const Sample* first, uint32_t n, const Scorer& score,
                                     int cap, bool wide, R* ranking) {
  ranking->n = 0;
  for (uint32_t s = 0; s < n; ++s) {
    float num, cc;
    score(job.from_viewer[first[s].camera], &num, &cc);
    if (kPair && !wide)
      ranking->insert_descending_ratio3(num, cc, s);
    else
      ranking->insert_descending_ratio(wide ? cap + kRankSpare + 1 : cap, num, cc, s);
  }
}

// Stores in the RankCache what record r's next views need from its wide ranking (cap +
// kRankSpare + 1 best of its n samples): the samples to rank again while the set of its `cap`
// best cannot have changed, and the turn that guards them. Any j = cap .. cap + kRankSpare best
// will do (the cap best are among them while no camera outside the j can pass one inside), so
// it keeps the j with the widest gap to the next camera; all n when they fit.
template <class Sample>
MACHTEX_BLEND_STEP void remember_ranking(const BlendJob& job, const glm::vec3& a, const glm::vec3& x,
                                         const Sample* first, uint32_t n, int cap, size_t r, const WideRanking* ranking) {
  int keep = ranking->n;
  float guard = std::numeric_limits<float>::infinity();  // every camera kept: no set can differ
  if (n > uint32_t(cap + kRankSpare)) {
    // The j whose gap to the next camera is widest (the tolerance matters at the margin only).
    float q[kRankSpare + 2];
    for (int j = 0; j < kRankSpare + 2; ++j) q[j] = chord_to(job, a, x, first[ranking->item[cap - 1 + j]].camera);
    int widest = 0;
    for (int j = 1; j <= kRankSpare; ++j)
      if (q[j + 1] - q[j] > q[widest + 1] - q[widest]) widest = j;
    keep = cap + widest;
    const float move = rank_move_bound(q[widest], q[widest + 1]);
    guard = move > 0.f ? move * move * (1.f - 1e-4f) : -1.f;
    if (!(move > 0.f)) keep = cap;
  }
  job.rank_direction[r] = a;
  job.rank_guard[r] = guard;
  job.rank_count[r] = uint8_t(keep);
  uint16_t* kept = job.rank_item + r * size_t(cap + kRankSpare);
  for (int j = 0; j < keep; ++j) {  // ascending sample index: the order the full pass meets them
    const uint16_t item = uint16_t(ranking->item[j]);
    int i = j;
    for (; i > 0 && kept[i - 1] > item; --i) kept[i] = kept[i - 1];
    kept[i] = item;
  }
}

// Pass 1: the `cap` best cameras of each of the `count` records from `block` on. cos(theta_i)
// needs neither acos nor a square root per camera: with a the unit direction to the viewer (at
// distance L) and c = C_i - x = e_i + L a, e_i = C_i - V, we have a.c = a.e_i + L and
// |c|^2 = |e_i|^2 + 2 L a.e_i + L^2, so one dot product per camera gives cos = a.c / |c|;
// (a.c) |a.c| / |c|^2 = cos |cos| is monotone in cos and compared as a ratio, without
// dividing. (Exact penalties for the k+1 best follow in pass 2.) With a RankCache, a record
// whose set cannot have changed (blend.h) scores only its kept samples. Returns the records
// reused.
template <class Sample, bool kPair, bool kCached, class R>
MACHTEX_BLEND_STEP size_t rank_block(const BlendJob& job, const Sample* samples, int cap, size_t block, int count,
                                     R* ranking, RankedBlock<Sample>* b) {
  size_t reused = 0;
  for (int t = 0; t < count; ++t) {
    const size_t r = block + size_t(t);
    const size_t src = job.source ? job.source[r] : r;
    const TexelRecord& rec = job.texels[r];
    const glm::vec3 x = job.source ? job.source_position[r] : glm::vec3(rec.position[0], rec.position[1], rec.position[2]);
    glm::vec3 a = job.viewer - x;
    const float aa = glm::dot(a, a);
    const float length = std::sqrt(aa);
    a *= aa > 0.f ? 1.f / length : 0.f;
    b->position[t] = x;
    b->to_viewer[t] = a;
    const Sample* first = samples + job.offsets[src];
    const uint32_t n = uint32_t(job.offsets[src + 1] - job.offsets[src]);
    const Scorer score{a, length, 2.f * length, aa};
    if constexpr (!kCached) {
      rank_samples<Sample, kPair>(job, first, n, score, cap, false, ranking);
    } else {
      const glm::vec3 turn = a - job.rank_direction[r];
      const uint16_t* kept = job.rank_item + r * size_t(cap + kRankSpare);
      if (glm::dot(turn, turn) < job.rank_guard[r]) {
        // The kept samples, in their order in the record: the full pass's keys and comparisons.
        ranking->n = 0;
        for (int j = 0; j < job.rank_count[r]; ++j) {
          float num, cc;
          score(job.from_viewer[first[kept[j]].camera], &num, &cc);
          if (kPair)
            ranking->insert_descending_ratio3(num, cc, kept[j]);
          else
            ranking->insert_descending_ratio(cap, num, cc, kept[j]);
        }
        ++reused;
      } else {
        rank_samples<Sample, kPair>(job, first, n, score, cap, true, ranking);
        remember_ranking(job, a, x, first, n, cap, r, ranking);
        ranking->n = std::min(ranking->n, cap);  // the k+1 best: the wide ranking's first
      }
    }
    b->ranked[t] = ranking->n;
    for (int j = 0; j < ranking->n; ++j) b->chosen[t * cap + j] = first + ranking->item[j];
  }
  return reused;
}

// Pass 2: exact penalties of the ranked cameras, p = 1 - cos = |a^ - c^|^2 / 2 for the unit
// directions (no cancellation at the small angles that matter most).
template <class Sample>
MACHTEX_BLEND_STEP void exact_penalties(const BlendJob& job, int cap, int count, RankedBlock<Sample>* b) {
  for (int t = 0; t < count; ++t) {
    const glm::vec3 x = b->position[t], a_unit = b->to_viewer[t];
    for (int j = 0; j < b->ranked[t]; ++j) {
      const glm::vec4& centre = job.centres[b->chosen[t * cap + j]->camera];
      const glm::vec3 c(centre.x - x.x, centre.y - x.y, centre.z - x.z);
      const float cc = glm::dot(c, c);
      const glm::vec3 diff = a_unit - c * (cc > 0.f ? 1.f / std::sqrt(cc) : 0.f);
      b->penalty[t * cap + j] = 0.5f * glm::dot(diff, diff);
    }
  }
}

// Records [begin, end), plus the empty texels before each record (and after the last one), so
// that every atlas texel is written exactly once per view whatever the chunking.
template <class Codec, Kernel kKernel, Weighting kWeighting, bool kPair>
void blend_records(const BlendJob& job, const Codec& codec, size_t begin, size_t end) {
  using Sample = typename Codec::Sample;
  const Sample* samples = static_cast<const Sample*>(job.samples);
  const int k = job.k;
  const int cap = k + 1;  // p_t is the (k+1)-th smallest penalty

  RankedBlock<Sample> b;
  float border[kMaxBlendCameras];
  float w[kMaxBlendCameras];
  Ranking ranking;
  WideRanking wide_ranking;
  size_t reused = 0;

  for (size_t block = begin; block < end; block += kBlock) {
    const int count = int(std::min<size_t>(kBlock, end - block));

    // The RankCache's pass apart, so that the plain one stays as tight as without it.
    if (job.rank_guard)
      reused += rank_block<Sample, kPair, true>(job, samples, cap, block, count, &wide_ranking, &b);
    else
      rank_block<Sample, kPair, false>(job, samples, cap, block, count, &ranking, &b);
    exact_penalties(job, cap, count, &b);

    // Pass 3: weights, the blend mode, the output (and the empty texels before each record).
    for (int t = 0; t < count; ++t) {
      const size_t r = block + size_t(t);
      const size_t texel = job.texels[r].texel;
      const size_t gap_begin = r == 0 ? 0 : size_t(job.texels[r - 1].texel) + 1;
      if (gap_begin < texel) write_empty(job, gap_begin, texel);
      float* out = job.rgb + 3 * texel;
      const int n = b.ranked[t];
      if (n == 0) {
        out[0] = job.unseen_colour.x;
        out[1] = job.unseen_colour.y;
        out[2] = job.unseen_colour.z;
        job.state[texel] = ViewTexture::kUnseen;
        job.t_m_camera[texel] = kNoCamera;
        if (kKernel == Kernel::t_n_candidates) job.candidates[r] = TmCandidate{{kNoSample, kNoSample}, {0.f, 0.f}, {kNoCamera, kNoCamera}, {}};
        continue;
      }
      const Sample* const* sel = b.chosen + t * cap;
      if (kPair) {
        shade_pair<Codec, kKernel, kWeighting>(job, codec, sel, b.penalty + t * cap, n, texel);
        job.state[texel] = ViewTexture::kSeen;
        continue;
      }
      const int m = std::min(k, n);
      for (int j = 0; j < m; ++j) border[j] = codec.border(*sel[j]);
      rank_weights<kWeighting>(b.penalty + t * cap, n, k, border, job.eps, w);
      int best, second;
      best_two(w, m, &best, &second);
      const Sample& sb = *sel[best];
      glm::vec3 colour;
      if (kKernel == Kernel::nearest) {
        colour = codec.full(sb);
      } else if (kKernel == Kernel::linear) {
        colour = glm::vec3(0.f);
        for (int j = 0; j < m; ++j)
          if (w[j] > 0.f) colour += w[j] * codec.full(*sel[j]);
      } else if (kKernel == Kernel::t_n_candidates) {
        colour = glm::vec3(0.f);
        for (int j = 0; j < m; ++j)
          if (w[j] > 0.f) colour += w[j] * codec.t_n(*sel[j]);
        TmCandidate& c = job.candidates[r];
        const glm::vec3 t_m_best = codec.t_m(sb);
        c.sample[0] = uint32_t(sel[best] - samples);
        c.weight[0] = w[best];
        c.camera[0] = sb.camera;
        c.t_m[0][0] = t_m_best.x;
        c.t_m[0][1] = t_m_best.y;
        c.t_m[0][2] = t_m_best.z;
        if (second < 0) {
          c.sample[1] = kNoSample;
          c.weight[1] = 0.f;
          c.camera[1] = kNoCamera;
          c.t_m[1][0] = c.t_m[1][1] = c.t_m[1][2] = 0.f;
        } else {
          const glm::vec3 t_m_second = codec.t_m(*sel[second]);
          c.sample[1] = uint32_t(sel[second] - samples);
          c.weight[1] = w[second];
          c.camera[1] = sel[second]->camera;
          c.t_m[1][0] = t_m_second.x;
          c.t_m[1][1] = t_m_second.y;
          c.t_m[1][2] = t_m_second.z;
        }
      } else if (kKernel == Kernel::fdi_paper) {
        if (second < 0) {
          colour = codec.full(sb);
        } else {
          const Sample& ss = *sel[second];
          const float inv = 1.f / (w[best] + w[second]);  // > 0: both weights are
          colour = (w[best] * inv) * codec.t_n(sb) + (w[second] * inv) * codec.t_n(ss) + codec.t_m(sb);
        }
      } else {
        colour = glm::vec3(0.f);
        for (int j = 0; j < m; ++j)
          if (w[j] > 0.f) colour += w[j] * codec.t_n(*sel[j]);
        if (second < 0) {
          colour += codec.t_m(sb);
        } else {
          const float share = fdi_share(w[best], w[second], job.fdi_width);
          colour += share * codec.t_m(sb) + (1.f - share) * codec.t_m(*sel[second]);
        }
      }
      out[0] = colour.x;
      out[1] = colour.y;
      out[2] = colour.z;
      job.state[texel] = ViewTexture::kSeen;
      // nearest and linear take t_m mostly from the largest weight; fdi's share s >= 1/2 always
      // favours it too.
      job.t_m_camera[texel] = sb.camera;
    }
  }
  if (end == job.record_count) write_empty(job, size_t(job.texels[end - 1].texel) + 1, job.texel_count);
  if (job.reused) job.reused->fetch_add(reused, std::memory_order_relaxed);
}

using RecordsFn = void (*)(const BlendJob&, size_t, size_t);

template <Kernel kKernel, Weighting kWeighting, bool kPair>
void run_srgb8(const BlendJob& job, size_t begin, size_t end) {
  blend_records<Codec8, kKernel, kWeighting, kPair>(job, Codec8{srgb8_to_linear_table()}, begin, end);
}
template <Kernel kKernel, Weighting kWeighting, bool kPair>
void run_half(const BlendJob& job, size_t begin, size_t end) {
  blend_records<CodecHalf, kKernel, kWeighting, kPair>(job, CodecHalf{}, begin, end);
}

template <Kernel kKernel, Weighting kWeighting>
RecordsFn pick(SampleEncoding encoding, bool pair) {
  if (encoding == SampleEncoding::srgb8)
    return pair ? &run_srgb8<kKernel, kWeighting, true> : &run_srgb8<kKernel, kWeighting, false>;
  return pair ? &run_half<kKernel, kWeighting, true> : &run_half<kKernel, kWeighting, false>;
}

template <Kernel kKernel>
RecordsFn pick(SampleEncoding encoding, Weighting weighting, bool pair) {
  return weighting == Weighting::ulr ? pick<kKernel, Weighting::ulr>(encoding, pair)
                                     : pick<kKernel, Weighting::angular>(encoding, pair);
}

RecordsFn pick(SampleEncoding encoding, Kernel kernel, Weighting weighting, int k) {
  const bool pair = k == 2;  // the unrolled two-camera kernels (not for the candidates)
  switch (kernel) {
    case Kernel::nearest: return pick<Kernel::nearest>(encoding, weighting, pair);
    case Kernel::linear: return pick<Kernel::linear>(encoding, weighting, pair);
    case Kernel::fdi: return pick<Kernel::fdi>(encoding, weighting, pair);
    case Kernel::fdi_paper: return pick<Kernel::fdi_paper>(encoding, weighting, pair);
    case Kernel::t_n_candidates: return pick<Kernel::t_n_candidates>(encoding, weighting, false);
  }
  return pick<Kernel::fdi>(encoding, weighting, pair);
}

Kernel kernel_of(BlendMode mode) {
  switch (mode) {
    case BlendMode::nearest: return Kernel::nearest;
    case BlendMode::linear: return Kernel::linear;
    case BlendMode::fdi: return Kernel::fdi;
    case BlendMode::fdi_paper: return Kernel::fdi_paper;
  }
  return Kernel::fdi;
}

// Records per parallel chunk: large enough that the pool's per-chunk cost vanishes, small
// enough that two cores balance on a 1024^2 atlas.
constexpr size_t kRecordGrain = 8192;

}  // namespace

void fitness_weights(const float* penalties, const float* border_weights, int count,
                     const BlendOptions& options, float* weights) {
  if (count <= 0) return;
  const int k = clamp_k(options.k);
  Ranking ranking;
  for (int i = 0; i < count; ++i) ranking.insert_ascending(k + 1, penalties[i], uint32_t(i));
  const int m = std::min(k, ranking.n);
  float border[kMaxBlendCameras], w[kMaxBlendCameras];
  for (int j = 0; j < m; ++j) border[j] = border_weights ? border_weights[ranking.item[j]] : 1.f;
  const float eps = clamp_epsilon(options.ulr_epsilon);
  if (options.weighting == Weighting::ulr)
    rank_weights<Weighting::ulr>(ranking.key, ranking.n, k, border, eps, w);
  else
    rank_weights<Weighting::angular>(ranking.key, ranking.n, k, border, eps, w);
  std::fill(weights, weights + count, 0.f);
  for (int j = 0; j < m; ++j) weights[ranking.item[j]] = w[j];
}

namespace {

}  // namespace

// RankCache's storage, sized for an asset and k (rankings forgotten when either changes).
struct RankCacheAccess {
  static void prepare(RankCache* c, const AssetView& asset, int k) {
    const size_t records = asset.texels.size;
    if (c->asset_ != asset.texels.data || c->records_ != records || c->k_ != k) {
      c->asset_ = asset.texels.data;
      c->k_ = k;
      c->direction_.assign(records, glm::vec3(0.f));
      c->guard_.assign(records, -1.f);  // rank every record on the first view
      c->item_.assign(records * size_t(k + 1 + kRankSpare), 0);
      c->count_.assign(records, 0);
      c->records_ = records;
    }
  }
  static void attach(RankCache* c, BlendJob* job, std::atomic<size_t>* reused) {
    job->rank_direction = c->direction_.data();
    job->rank_guard = c->guard_.data();
    job->rank_item = c->item_.data();
    job->rank_count = c->count_.data();
    job->reused = reused;
  }
  static void count(RankCache* c, size_t reused) {
    c->reused_ = reused;
    c->reranked_ = c->records_ - reused;
  }
};

namespace {

void blend_impl(const AssetView& asset, const glm::vec3& viewer, const BlendOptions& options, Kernel kernel,
                ViewTexture* out, TmCandidate* candidates, const glm::vec3& unseen_colour, const ReliefRemap* relief,
                RankCache* ranks) {
  MACHTEX_CHECK(out != nullptr);
  MACHTEX_CHECK(relief == nullptr || ranks == nullptr);
  MACHTEX_CHECK(relief == nullptr || (relief->source.size() == asset.texels.size &&
                                      relief->position.size() == asset.texels.size));
  const size_t texel_count = size_t(asset.atlas_width) * asset.atlas_height;
  out->width = int(asset.atlas_width);
  out->height = int(asset.atlas_height);
  out->rgb.resize(texel_count * 3);
  out->state.resize(texel_count);
  out->t_m_camera.resize(texel_count);

  // Camera centres in float, padded to 16 bytes; per thread, grown only when the camera count
  // grows (no allocation per view).
  static thread_local std::vector<glm::vec4> centres, from_viewer;
  centres.resize(asset.cameras.size());
  from_viewer.resize(asset.cameras.size());
  for (size_t i = 0; i < asset.cameras.size(); ++i) {
    const glm::vec3 c(asset.cameras[i].center());
    const glm::vec3 e = c - viewer;
    centres[i] = glm::vec4(c, 0.f);
    from_viewer[i] = glm::vec4(e, glm::dot(e, e));
  }

  BlendJob job;
  job.texels = asset.texels.data;
  job.offsets = asset.sample_offsets.data;
  job.samples = asset.encoding == SampleEncoding::srgb8 ? static_cast<const void*>(asset.samples8.data)
                                                       : static_cast<const void*>(asset.samples_half.data);
  job.record_count = asset.texels.size;
  job.texel_count = texel_count;
  job.centres = centres.data();
  job.from_viewer = from_viewer.data();
  job.viewer = viewer;
  job.k = clamp_k(options.k);
  job.eps = clamp_epsilon(options.ulr_epsilon);
  job.fdi_width = options.fdi_width;
  job.inv_two_width = options.fdi_width > 0.f ? 1.f / (2.f * options.fdi_width) : 0.f;
  job.unseen_colour = unseen_colour;
  job.rgb = out->rgb.data();
  job.state = out->state.data();
  job.t_m_camera = out->t_m_camera.data();
  job.candidates = candidates;
  job.source = relief ? relief->source.data() : nullptr;
  job.source_position = relief ? relief->position.data() : nullptr;
  job.rank_direction = nullptr;
  job.rank_guard = nullptr;
  job.rank_item = nullptr;
  job.rank_count = nullptr;
  job.reused = nullptr;
  std::atomic<size_t> reused{0};
  if (ranks) {
    RankCacheAccess::prepare(ranks, asset, job.k);
    RankCacheAccess::attach(ranks, &job, &reused);
  }

  if (job.record_count == 0) {
    write_empty(job, 0, texel_count);
    return;
  }
  const RecordsFn fn = pick(asset.encoding, kernel, options.weighting, job.k);
  parallel_for(job.record_count, kRecordGrain, [&](size_t begin, size_t end) { fn(job, begin, end); });
  if (ranks) RankCacheAccess::count(ranks, reused.load());
  // blend_t_n's caller adds t_m and fills the gutter once, when the colours are final.
  if (kernel != Kernel::t_n_candidates) fill_gutter(asset, out);
}

}  // namespace

void blend_view(const AssetView& asset, const glm::vec3& viewer, const BlendOptions& options,
                ViewTexture* out, const glm::vec3& unseen_colour, const ReliefRemap* relief, RankCache* ranks) {
  blend_impl(asset, viewer, options, kernel_of(options.mode), out, nullptr, unseen_colour, relief, ranks);
}

void blend_t_n(const AssetView& asset, const glm::vec3& viewer, const BlendOptions& options,
               ViewTexture* out, std::vector<TmCandidate>* candidates, const glm::vec3& unseen_colour,
               const ReliefRemap* relief, RankCache* ranks) {
  MACHTEX_CHECK(candidates != nullptr);
  MACHTEX_CHECK(asset.sample_count() < size_t(kNoSample));
  candidates->resize(asset.texels.size);
  blend_impl(asset, viewer, options, Kernel::t_n_candidates, out, candidates->data(), unseen_colour, relief, ranks);
}

void fill_gutter(const AssetView& asset, ViewTexture* tex) {
  MACHTEX_CHECK(tex != nullptr);
  MACHTEX_CHECK(tex->width == int(asset.atlas_width) && tex->height == int(asset.atlas_height));
  const GutterRecord* gutter = asset.gutter.data;
  const TexelRecord* texels = asset.texels.data;
  float* rgb = tex->rgb.data();
  uint8_t* state = tex->state.data();
  uint16_t* camera = tex->t_m_camera.data();
  parallel_for(asset.gutter.size, 4 * kRecordGrain, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const size_t to = gutter[i].texel, from = texels[gutter[i].source].texel;
      rgb[3 * to] = rgb[3 * from];
      rgb[3 * to + 1] = rgb[3 * from + 1];
      rgb[3 * to + 2] = rgb[3 * from + 2];
      camera[to] = camera[from];
      state[to] = ViewTexture::gutter_of(state[from]);
    }
  });
}

}  // namespace machtex
