// Seam strategies (runtime/seams.h): coherent single-source t_m over texel neighbourhoods, across
// chart borders through the seam map, with hysteresis and a cross-fade in time.

#include "runtime/seams.h"

#include <algorithm>
#include <cmath>

#include "runtime/check.h"
#include "runtime/detail/disjoint_sets.h"
#include "runtime/image.h"
#include "runtime/parallel.h"
#include "runtime/sample_codec.h"
#include "runtime/voxel_index.h"

namespace machtex {
namespace {

constexpr uint32_t kNoRecord = 0xffffffffu;
constexpr uint64_t kNoKey = ~uint64_t(0);  // key of a texel without a label
constexpr SeamStrategy kAllStrategies[] = {SeamStrategy::none, SeamStrategy::smooth, SeamStrategy::cut};
constexpr size_t kGrain = 8192;

uint16_t camera_of(const AssetView& a, uint32_t sample) {
  return a.encoding == SampleEncoding::srgb8 ? a.samples8[sample].camera : a.samples_half[sample].camera;
}

// Up to kSlots cameras with their shares; a camera beyond the last slot is dropped (it would need
// seven cameras in one neighbourhood).
constexpr int kSlots = 6;
struct Shares {
  int n = 0;
  uint16_t camera[kSlots];
  float share[kSlots];
  void add(uint16_t c, float w) {
    if (!(w > 0.f)) return;
    for (int i = 0; i < n; ++i)
      if (camera[i] == c) {
        share[i] += w;
        return;
      }
    if (n < kSlots) {
      camera[n] = c;
      share[n++] = w;
    }
  }
};

// |t_m| as a step of sRGB-encoded Rec. 709 luma.
float t_m_luma_step(const AssetView& a, size_t s) {
  if (a.encoding == SampleEncoding::srgb8) {
    const Sample8& x = a.samples8[s];
    return std::abs(luma709(x.t_m[0], x.t_m[1], x.t_m[2])) / 255.f;
  }
  glm::vec3 t_n, t_m;
  decode_half(a.samples_half[s], &t_n, &t_m);
  const glm::vec3 full = t_n + t_m;
  return std::abs(luma709(linear_to_srgb_fast(full.x), linear_to_srgb_fast(full.y), linear_to_srgb_fast(full.z)) -
                  luma709(linear_to_srgb_fast(t_n.x), linear_to_srgb_fast(t_n.y), linear_to_srgb_fast(t_n.z)));
}

}  // namespace

const char* to_string(SeamStrategy strategy) {
  switch (strategy) {
    case SeamStrategy::none: return "none";
    case SeamStrategy::smooth: return "smooth";
    case SeamStrategy::cut: return "cut";
  }
  return "unknown";
}

bool parse_seam_strategy(const std::string& text, SeamStrategy* out) {
  for (SeamStrategy s : kAllStrategies)
    if (text == to_string(s)) {
      *out = s;
      return true;
    }
  return false;
}

std::string seam_strategy_names(const char* separator) {
  std::string names;
  for (SeamStrategy s : kAllStrategies) names += (names.empty() ? "" : separator) + std::string(to_string(s));
  return names;
}

std::string mode_name(BlendMode mode, SeamStrategy strategy) {
  return strategy == SeamStrategy::none ? std::string(to_string(mode))
                                        : std::string(to_string(mode)) + "+" + to_string(strategy);
}

BuiltinSeams::BuiltinSeams(const SeamOptions& seams) : seams_(seams) {
  MACHTEX_CHECK(seams.strategy != SeamStrategy::none);
  if (!(seams_.radius >= 0.f) || !std::isfinite(seams_.radius)) seams_.radius = 0.f;
  seams_.cut_tile = std::max(1, seams_.cut_tile);
}

Status BuiltinSeams::prepare(const AssetView& asset, const SeamNeighbourhood& neighbourhood) {
  asset_ = &asset;
  has_state_ = false;
  to_.clear();
  const size_t n = size_t(asset.atlas_width) * asset.atlas_height;
  record_of_.assign(n, kNoRecord);
  for (size_t r = 0; r < asset.texels.size; ++r) record_of_[asset.texels[r].texel] = uint32_t(r);
  structure_.clear();
  structure_votes_.clear();
  if (asset.is_volume()) {
    build_volume_neighbourhoods();
    if (seams_.strategy == SeamStrategy::cut) build_volume_structures(edge_records());
    return Status::ok();
  }
  build_neighbourhoods(neighbourhood);
  if (seams_.strategy == SeamStrategy::cut) build_structures(neighbourhood);
  return Status::ok();
}

std::shared_ptr<TmStrategy> make_seam_strategy(const SeamOptions& options) {
  if (options.strategy == SeamStrategy::none) return nullptr;
  return std::make_shared<BuiltinSeams>(options);
}

SeamBlender::SeamBlender(const AssetView& asset, const BlendOptions& blend, const SeamOptions& seams)
    : SeamBlender(asset, blend, make_seam_strategy(seams)) {}

SeamBlender::SeamBlender(const AssetView& asset, const BlendOptions& blend, std::shared_ptr<TmStrategy> strategy)
    : asset_(asset), blend_(blend), neighbourhood_(asset), strategy_(std::move(strategy)) {
  MACHTEX_CHECK(strategy_ != nullptr);
  const int k = strategy_->t_n_cameras();
  if (k > 0) blend_.k = std::min(k, kMaxBlendCameras);
  if (asset.is_volume() && !dynamic_cast<const BuiltinSeams*>(strategy_.get()))
    status_ = Status::error(strategy_->name() + ": a strategy of one's own reads an atlas's neighbourhoods "
                            "(SeamNeighbourhood); a volume asset takes the built-in smooth or cut");
  else
    status_ = strategy_->prepare(asset, neighbourhood_);
  prepared_ = status_.is_ok();
}

size_t SeamBlender::structure_count() const {
  const auto* builtin = dynamic_cast<const BuiltinSeams*>(strategy_.get());
  return builtin ? builtin->structure_count() : 0;
}

void BuiltinSeams::build_neighbourhoods(const SeamNeighbourhood& neighbourhood) {
  reach_ = seams_.radius > 0.f ? int(std::ceil(seams_.radius)) : 0;
  const int side = 2 * reach_ + 1;
  const float sigma = std::max(seams_.radius * 0.5f, 1e-3f);
  kernel_.assign(size_t(side) * side, 0.f);
  for (int dy = -reach_; dy <= reach_; ++dy)
    for (int dx = -reach_; dx <= reach_; ++dx) {
      const float d2 = float(dx * dx + dy * dy);
      if (d2 <= seams_.radius * seams_.radius)
        kernel_[size_t(dy + reach_) * side + (dx + reach_)] = std::exp(-0.5f * d2 / (sigma * sigma));
    }
  const size_t records = asset_->texels.size;
  const int w = int(asset_->atlas_width), h = int(asset_->atlas_height);
  interior_.assign(records, 1);
  border_first_.assign(records + 1, 0);
  if (reach_ == 0) return;
  // Two passes: which records' windows leave their chart and how many taps they keep, then the
  // taps (through the seam map) in CSR order.
  std::vector<uint32_t> count(records, 0);
  auto visit = [&](size_t r, Tap* out) {
    const uint32_t t = asset_->texels[r].texel;
    const int x = int(t % uint32_t(w)), y = int(t / uint32_t(w));
    const uint32_t chart = neighbourhood.chart_at(x, y);
    uint32_t kept = 0;
    for (int dy = -reach_; dy <= reach_; ++dy)
      for (int dx = -reach_; dx <= reach_; ++dx) {
        const float k = kernel_[size_t(dy + reach_) * side + (dx + reach_)];
        if (k == 0.f) continue;
        uint32_t u;
        if (!neighbourhood.locate(chart, x + dx, y + dy, &u)) continue;
        if (out) out[kept] = Tap{u, k};
        ++kept;
      }
    return kept;
  };
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      const uint32_t t = asset_->texels[r].texel;
      const int x = int(t % uint32_t(w)), y = int(t / uint32_t(w));
      const uint32_t chart = neighbourhood.chart_at(x, y);
      bool inside = x >= reach_ && y >= reach_ && x + reach_ < w && y + reach_ < h;
      for (int dy = -reach_; inside && dy <= reach_; ++dy)
        for (int dx = -reach_; dx <= reach_; ++dx)
          if (kernel_[size_t(dy + reach_) * side + (dx + reach_)] != 0.f &&
              neighbourhood.chart_at(x + dx, y + dy) != chart) {
            inside = false;
            break;
          }
      interior_[r] = inside;
      if (!inside) count[r] = visit(r, nullptr);
    }
  });
  for (size_t r = 0; r < records; ++r) border_first_[r + 1] = border_first_[r] + count[r];
  border_taps_.resize(border_first_[records]);
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r)
      if (!interior_[r]) visit(r, border_taps_.data() + border_first_[r]);
  });
}

std::vector<uint8_t> BuiltinSeams::edge_records() const {
  const size_t records = asset_->texels.size;
  std::vector<uint8_t> edge(records, 0);
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      float strongest = 0.f;
      for (uint64_t s = asset_->sample_offsets[r]; s < asset_->sample_offsets[r + 1]; ++s)
        strongest = std::max(strongest, t_m_luma_step(*asset_, size_t(s)));
      edge[r] = strongest > seams_.edge_threshold;
    }
  });
  return edge;
}

// Numbers the structures of `sets` over the edge records, in record order (deterministic ids).
static void number_structures(const std::vector<uint8_t>& edge, detail::DisjointSets& sets, std::vector<uint32_t>* structure,
                       std::vector<uint16_t>* votes) {
  structure->assign(edge.size(), kNoRecord);
  uint32_t structures = 0;
  for (size_t r = 0; r < edge.size(); ++r) {
    if (!edge[r]) continue;
    const uint32_t root = sets.find(uint32_t(r));
    if (root == r) (*structure)[r] = structures++;
    else (*structure)[r] = (*structure)[root];  // root < r: already numbered
  }
  votes->assign(structures, kNoCamera);
}

void BuiltinSeams::build_structures(const SeamNeighbourhood& neighbourhood) {
  // Edge structures: texels where some camera's t_m is a step above edge_threshold, joined with
  // their 8-neighbours of the same chart and the same tile (union-find, in record order so the
  // ids are deterministic).
  const size_t records = asset_->texels.size;
  const int w = int(asset_->atlas_width), h = int(asset_->atlas_height);
  const std::vector<uint8_t> edge = edge_records();
  detail::DisjointSets sets(records);
  const int tile = seams_.cut_tile;
  for (size_t r = 0; r < records; ++r) {
    if (!edge[r]) continue;
    const uint32_t t = asset_->texels[r].texel;
    const int x = int(t % uint32_t(w)), y = int(t / uint32_t(w));
    const uint32_t chart = neighbourhood.chart_at(x, y);
    const int forward[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (const auto& d : forward) {
      const int nx = x + d[0], ny = y + d[1];
      if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      if (nx / tile != x / tile || ny / tile != y / tile) continue;
      const uint32_t q = record_of_[size_t(ny) * w + nx];
      if (q == kNoRecord || !edge[q] || neighbourhood.chart_at(nx, ny) != chart) continue;
      sets.unite(uint32_t(r), q);
    }
  }
  number_structures(edge, sets, &structure_, &structure_votes_);
}

void BuiltinSeams::build_volume_neighbourhoods() {
  // The window's offsets within the ball of `radius` voxels, dz, then dy, then dx ascending, and
  // their Gaussian weights (the atlas kernel's, in 3D).
  reach_ = seams_.radius > 0.f ? int(std::ceil(seams_.radius)) : 0;
  const float sigma = std::max(seams_.radius * 0.5f, 1e-3f);
  const size_t records = asset_->texels.size;
  interior_.assign(records, 0);  // every record gathers its taps: there is no grid window
  border_first_.assign(records + 1, 0);
  border_taps_.clear();
  if (reach_ == 0) return;
  std::vector<std::pair<glm::ivec3, float>> offsets;
  for (int dz = -reach_; dz <= reach_; ++dz)
    for (int dy = -reach_; dy <= reach_; ++dy)
      for (int dx = -reach_; dx <= reach_; ++dx) {
        const float d2 = float(dx * dx + dy * dy + dz * dz);
        if (d2 <= seams_.radius * seams_.radius) offsets.push_back({{dx, dy, dz}, std::exp(-0.5f * d2 / (sigma * sigma))});
      }
  const VoxelIndex index(asset_->voxel_bricks);
  std::vector<uint32_t> count(records, 0);
  auto visit = [&](size_t r, Tap* out) {
    const glm::ivec3 v = index.voxel(r);
    uint32_t kept = 0;
    for (const auto& [d, k] : offsets) {
      const int64_t q = index.find(v + d);
      if (q < 0) continue;
      if (out) out[kept] = Tap{uint32_t(q), k};  // a volume's texel is its record
      ++kept;
    }
    return kept;
  };
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) count[r] = visit(r, nullptr);
  });
  for (size_t r = 0; r < records; ++r) border_first_[r + 1] = border_first_[r] + count[r];
  border_taps_.resize(border_first_[records]);
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) visit(r, border_taps_.data() + border_first_[r]);
  });
}

void BuiltinSeams::build_volume_structures(const std::vector<uint8_t>& edge) {
  // The atlas's rule over the voxels: edge records joined with their 26-neighbours in the same
  // cube of cut_tile voxels (the 13 neighbours after a voxel in (dz, dy, dx) order, so each pair
  // once).
  const VoxelIndex index(asset_->voxel_bricks);
  const int tile = seams_.cut_tile;
  auto tile_of = [tile](const glm::ivec3& v) {
    auto f = [tile](int c) { return c >= 0 ? c / tile : -((-c - 1) / tile) - 1; };
    return glm::ivec3(f(v.x), f(v.y), f(v.z));
  };
  detail::DisjointSets sets(edge.size());
  int64_t nb[26];
  for (size_t r = 0; r < edge.size(); ++r) {
    if (!edge[r]) continue;
    const glm::ivec3 v = index.voxel(r);
    index.neighbours(v, nb);
    for (int k = 13; k < 26; ++k) {
      const int64_t q = nb[k];
      if (q < 0 || !edge[size_t(q)] || tile_of(index.voxel(size_t(q))) != tile_of(v)) continue;
      sets.unite(uint32_t(r), uint32_t(q));
    }
  }
  number_structures(edge, sets, &structure_, &structure_votes_);
}

bool BuiltinSeams::t_m_of(size_t record, uint16_t camera, glm::vec3* t_m) const {
  const TmCandidate& c = candidates_[record];
  for (int j = 0; j < 2; ++j)
    if (c.camera[j] == camera && c.sample[j] != kNoSample) {
      *t_m = glm::vec3(c.t_m[j][0], c.t_m[j][1], c.t_m[j][2]);
      return true;
    }
  // Not among the two best (a neighbour's label, or the camera a fade runs from): the stored
  // samples, in ascending camera order.
  for (uint64_t s = asset_->sample_offsets[record]; s < asset_->sample_offsets[record + 1]; ++s) {
    const uint16_t cam = camera_of(*asset_, uint32_t(s));
    if (cam < camera) continue;
    if (cam > camera) break;
    glm::vec3 t_n;
    if (asset_->encoding == SampleEncoding::srgb8)
      decode_srgb8(asset_->samples8[s], &t_n, t_m);
    else
      decode_half(asset_->samples_half[s], &t_n, t_m);
    return true;
  }
  return false;
}

void BuiltinSeams::vote_structures(bool use_state, float hysteresis) {
  const size_t records = asset_->texels.size;
  const size_t structures = structure_votes_.size();
  vote_camera_.assign(structures * kVoteSlots, kNoCamera);
  vote_sum_.assign(structures * kVoteSlots, 0.f);
  vote_texels_.assign(structures, 0);
  for (size_t r = 0; r < records; ++r) {
    const uint32_t id = structure_[r];
    if (id == kNoRecord) continue;
    const TmCandidate& c = candidates_[r];
    if (c.sample[0] == kNoSample) continue;
    ++vote_texels_[id];
    for (int j = 0; j < 2; ++j) {
      if (c.sample[j] == kNoSample) continue;
      const uint16_t cam = c.camera[j];
      uint16_t* cams = vote_camera_.data() + size_t(id) * kVoteSlots;
      float* sums = vote_sum_.data() + size_t(id) * kVoteSlots;
      for (int i = 0; i < kVoteSlots; ++i)
        if (cams[i] == cam || cams[i] == kNoCamera) {
          cams[i] = cam;
          sums[i] += c.weight[j];
          break;
        }
    }
  }
  for (size_t id = 0; id < structures; ++id) {
    const uint16_t* cams = vote_camera_.data() + id * kVoteSlots;
    const float* sums = vote_sum_.data() + id * kVoteSlots;
    int best = -1;
    float current_sum = 0.f;
    for (int i = 0; i < kVoteSlots && cams[i] != kNoCamera; ++i) {
      if (best < 0 || sums[i] > sums[best] || (sums[i] == sums[best] && cams[i] < cams[best])) best = i;
      if (cams[i] == structure_votes_[id]) current_sum = sums[i];
    }
    if (best < 0) {
      structure_votes_[id] = kNoCamera;
      continue;
    }
    const bool keep = use_state && structure_votes_[id] != kNoCamera && cams[best] != structure_votes_[id] &&
                      current_sum > 0.f && sums[best] - current_sum <= hysteresis * float(vote_texels_[id]);
    if (!keep) structure_votes_[id] = cams[best];
  }
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      const uint32_t id = structure_[r];
      if (id == kNoRecord || proposal_[r] == kNoCamera) continue;
      const uint16_t chosen = structure_votes_[id];
      const TmCandidate& c = candidates_[r];
      for (int j = 0; j < 2; ++j)
        if (c.sample[j] != kNoSample && c.weight[j] > 0.f && c.camera[j] == chosen)
          proposal_[r] = chosen;
    }
  });
}

void BuiltinSeams::update_labels(bool use_state, bool cut, float hysteresis) {
  parallel_for(asset_->texels.size, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      const uint32_t t = asset_->texels[r].texel;
      const uint16_t p = proposal_[r];
      const uint16_t current = to_[t];
      if (!use_state || p == kNoCamera || current == kNoCamera) {
        to_[t] = p;
        from_[t] = p;
        age_[t] = 255;
        continue;
      }
      if (age_[t] < 255) ++age_[t];
      if (p == current) continue;
      bool change = cut && structure_[r] != kNoRecord;  // structures had their hysteresis
      if (!change) {
        const TmCandidate& c = candidates_[r];
        float w_new = 0.f, w_current = 0.f;
        for (int j = 0; j < 2; ++j) {
          if (c.sample[j] == kNoSample) continue;
          if (c.camera[j] == p) w_new = c.weight[j];
          if (c.camera[j] == current) w_current = c.weight[j];
        }
        change = w_new - w_current > hysteresis;
      }
      if (change) {
        from_[t] = current;
        to_[t] = p;
        age_[t] = 1;
      }
    }
  });
}

void BuiltinSeams::uniform_keys(int fade, int w, int h) {
  parallel_for(size_t(w) * h, 1 << 16, [&](size_t b, size_t e) {
    for (size_t t = b; t < e; ++t)
      key_[t] = to_[t] == kNoCamera ? kNoKey
                                    : (uint64_t(to_[t]) << 32) |
                                          (fading(t, fade) ? (uint64_t(from_[t]) << 16) | (uint64_t(age_[t]) << 8) | 1u : 0u);
  });
  parallel_for(size_t(h), 16, [&](size_t yb, size_t ye) {
    for (size_t y = yb; y < ye; ++y) {
      const uint64_t* row = key_.data() + y * w;
      for (int x = 0; x < w; ++x) {
        uint64_t lo = kNoKey, hi = 0;
        for (int i = std::max(0, x - reach_); i <= std::min(w - 1, x + reach_); ++i) {
          lo = std::min(lo, row[i]);
          hi = std::max(hi, row[i]);
        }
        row_min_[y * w + x] = lo;
        row_max_[y * w + x] = hi;
      }
    }
  });
}

void BuiltinSeams::add_t_m(int fade, TmOutput* out) const {
  const int w = int(asset_->atlas_width);
  const int side = 2 * reach_ + 1;
  parallel_for(asset_->texels.size, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      const uint32_t t = asset_->texels[r].texel;
      if (to_[t] == kNoCamera) continue;
      const int x = int(t % uint32_t(w)), y = int(t / uint32_t(w));
      bool uniform = reach_ == 0;
      if (reach_ > 0 && interior_[r]) {
        uint64_t lo = kNoKey, hi = 0;
        for (int yy = y - reach_; yy <= y + reach_; ++yy) {
          lo = std::min(lo, row_min_[size_t(yy) * w + x]);
          hi = std::max(hi, row_max_[size_t(yy) * w + x]);
        }
        uniform = lo == hi && lo != kNoKey;
      }
      Shares shares;
      if (uniform) {
        const float a = fade_alpha(t, fade);
        shares.add(to_[t], a);
        if (a < 1.f) shares.add(from_[t], 1.f - a);
      } else {
        auto add_tap = [&](uint32_t u, float k) {
          if (to_[u] == kNoCamera) return;
          const float a = fade_alpha(u, fade);
          shares.add(to_[u], k * a);
          if (a < 1.f) shares.add(from_[u], k * (1.f - a));
        };
        if (interior_[r]) {
          for (int dy = -reach_; dy <= reach_; ++dy)
            for (int dx = -reach_; dx <= reach_; ++dx) {
              const float k = kernel_[size_t(dy + reach_) * side + (dx + reach_)];
              if (k != 0.f) add_tap(uint32_t(size_t(y + dy) * w + (x + dx)), k);
            }
        } else {
          for (uint32_t i = border_first_[r]; i < border_first_[r + 1]; ++i) add_tap(border_taps_[i].texel, border_taps_[i].weight);
        }
      }
      // Keep the cameras that see this texel.
      glm::vec3 t_m[kSlots];
      float total = 0.f;
      int kept = 0;
      for (int i = 0; i < shares.n; ++i) {
        if (!t_m_of(r, shares.camera[i], &t_m[kept])) continue;
        shares.camera[kept] = shares.camera[i];
        shares.share[kept] = shares.share[i];
        total += shares.share[i];
        ++kept;
      }
      if (!(total > 0.f)) {  // no neighbour's camera sees it: its own label
        if (!t_m_of(r, to_[t], &t_m[0])) continue;  // cannot happen: labels are the texel's cameras
        kept = 1;
        shares.camera[0] = to_[t];
        shares.share[0] = total = 1.f;
      }
      glm::vec3 tm(0.f);
      int best = 0;
      for (int i = 0; i < kept; ++i) {
        tm += (shares.share[i] / total) * t_m[i];
        if (shares.share[i] > shares.share[best]) best = i;
      }
      out->set(r, t, tm, shares.camera[best]);
    }
  });
}

Status BuiltinSeams::choose(const TmView& view, TmOutput* out) {
  if (asset_ != &view.asset)
    return Status::error(name() + ": prepare() it for this asset before the first view");
  candidates_ = view.candidates.data();
  const size_t records = asset_->texels.size;
  const int w = int(asset_->atlas_width), h = int(asset_->atlas_height);
  const size_t n = size_t(w) * h;
  const TemporalOptions* temporal = view.temporal;
  const bool stateful = temporal != nullptr && temporal->enabled;
  const bool use_state = stateful && has_state_ && to_.size() == n;
  const int fade = stateful ? std::clamp(temporal->fade_views, 1, 255) : 1;
  const float hysteresis = stateful ? std::max(0.f, temporal->hysteresis) : 0.f;
  if (to_.size() != n) {
    to_.assign(n, kNoCamera);
    from_.assign(n, kNoCamera);
    age_.assign(n, 255);
    key_.assign(n, kNoKey);
    row_min_.assign(n, kNoKey);
    row_max_.assign(n, kNoKey);
  }
  proposal_.resize(records);

  // 1. This view's label: the best camera of each texel.
  parallel_for(records, kGrain, [&](size_t b, size_t e) {
    for (size_t r = b; r < e; ++r) {
      proposal_[r] = candidates_[r].camera[0];
    }
  });
  // 2. cut: every structure takes the camera of the largest summed weight over it (with
  // hysteresis on the structure's sum when stateful), its texels follow where that camera is
  // one of their two best.
  const bool cut = seams_.strategy == SeamStrategy::cut;
  if (cut && !structure_votes_.empty()) vote_structures(use_state, hysteresis);
  // 3. Temporal state: hysteresis on each texel's label, and the fade of a change.
  update_labels(use_state, cut, hysteresis);
  has_state_ = stateful;
  // 4. Keys for the uniform test: a neighbourhood whose texels all show the same thing (one
  // label, or one fade at one age) needs no gather. Row-wise min and max over the window's width.
  if (reach_ > 0 && !asset_->is_volume()) uniform_keys(fade, w, h);  // a volume gathers every window
  // 5. t_m: each texel's label cross-faded over its neighbourhood (restricted to cameras that
  // see it), plus the running fades.
  add_t_m(fade, out);
  candidates_ = nullptr;
  return Status::ok();
}

void SeamBlender::blend(const glm::vec3& viewer, ViewTexture* out, const glm::vec3& unseen_colour,
                        const TemporalOptions* temporal, const ReliefRemap* relief, RankCache* ranks) {
  MACHTEX_CHECK(out != nullptr);
  blend_t_n(asset_, viewer, blend_, out, &candidates_, unseen_colour, relief, ranks);
  if (prepared_) {
    const bool stateful = temporal != nullptr && temporal->enabled;
    const TmView view{asset_, neighbourhood_, viewer, *out, candidates_, stateful ? temporal : nullptr};
    TmOutput t_m(asset_, candidates_, out);
    status_ = strategy_->choose(view, &t_m);
  }
  fill_gutter(asset_, out);
}

}  // namespace machtex
