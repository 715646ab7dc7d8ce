// Hole filling. The algorithm, its properties and its cost are described once, in docs/holes.md.
//
// The constructor compiles the plan in steps: the texel graph and its active components ->
// the cluster levels -> per level, the push and smoothing rows of its unseen nodes -> the pull
// rows of the clusters those rows read -> slots in execution order. Apart from the union-finds
// and sorts, the work is split into fixed chunks (runtime/parallel.h), so the plan does not
// depend on the thread count.

#include "runtime/detail/disjoint_sets.h"
#include "runtime/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "runtime/check.h"
#include "runtime/parallel.h"
#include "runtime/voxel_index.h"

namespace machtex {

const char* to_string(HoleMode mode) {
  switch (mode) {
    case HoleMode::fill: return "fill";
    case HoleMode::flag: return "flag";
  }
  return "unknown";
}

bool parse_hole_mode(const std::string& text, HoleMode* out) {
  for (HoleMode m : {HoleMode::fill, HoleMode::flag})
    if (text == to_string(m)) {
      *out = m;
      return true;
    }
  return false;
}

size_t unseen_texel_count(const AssetView& asset) {
  size_t n = 0;
  for (size_t k = 0; k < asset.texels.size; ++k) n += asset.sample_offsets[k] == asset.sample_offsets[k + 1];
  return n;
}

namespace {

constexpr uint32_t kNone = 0xffffffffu;
constexpr int kNeighbours[8][2] = {{-1, -1}, {0, -1}, {1, -1}, {-1, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
// Push candidates farther than this many parent cells from the cell are left out (their Gaussian
// weight would be below 1e-4 of the parent's).
constexpr double kPushCutoff = 1.5;
constexpr double kPushSigma = 0.5;    // parent cells
constexpr double kSmoothSigma = 1.0;   // cubes of the level
constexpr double kSmoothCutoff = 2.0;  // cubes of the level
constexpr int kMaxTaps = 32;          // candidates per smoothing row, nearest first
constexpr int kMaxPushTaps = 4;       // candidates per push row: bilinear on a regular grid
// Candidates one row's weights are solved for: the size of the solver's scratch arrays, which
// kMaxTaps and kMaxPushTaps fit.
constexpr int kMaxRowCandidates = 64;
// Records or clusters per chunk of the parallel construction steps; fixed, so that the plan does
// not depend on the thread count.
constexpr size_t kBuildGrain = 4096;
// A cluster's summed normal shorter than this times its texel count: its normals cancel out
// (both sides of a thin piece), so it has no tangent plane to tilt the weights to.
constexpr double kCancelledNormal = 1e-6;

// The Newton solve of max_entropy_weights, offsets in units of the row's cube.
constexpr int kMaxNewtonIterations = 60;  // a bound on a row's cost; a solve still going fails
constexpr double kReproducedMean = 1e-10;  // a weighted mean this close to 0 reproduces the target
// Below this weighted mean the minimum is near: Newton converges quadratically there, and
// F's rounding would fool the line search, so full steps are taken.
constexpr double kFullStepMean = 1e-4;
constexpr double kArmijo = 1e-4;        // sufficient decrease the line search asks for, per unit slope
constexpr double kMinLineStep = 1e-8;   // a step halved below this finds no descent: no solution
constexpr double kMaxTilt = 1e3;        // |lambda| past this: F has no minimum (target on the hull)
// The y_i's covariance is singular, relative to its trace squared and absolutely: they are
// collinear (or coincide), and no tilt moves the weighted mean off their line.
constexpr double kCollinearDet = 1e-12;
constexpr double kSingularDet = 1e-30;

using detail::DisjointSets;

// A directed link between two nodes of one level.
struct Link {
  uint32_t a, b;
  bool operator<(const Link& o) const { return a != o.a ? a < o.a : b < o.b; }
  bool operator==(const Link& o) const { return a == o.a && b == o.b; }
};

// A cluster's cube and, inside it, the connected piece (its smallest node) it belongs to.
struct ClusterKey {
  int32_t x, y, z;
  uint32_t piece;
  bool operator<(const ClusterKey& o) const {
    if (x != o.x) return x < o.x;
    if (y != o.y) return y < o.y;
    if (z != o.z) return z < o.z;
    return piece < o.piece;
  }
  bool operator==(const ClusterKey& o) const { return x == o.x && y == o.y && z == o.z && piece == o.piece; }
};

// One level of clusters above the texel records.
struct Level {
  std::vector<uint32_t> first_child;  // CSR into `children` (nodes of the level below)
  std::vector<uint32_t> children;
  std::vector<uint32_t> parent;       // node of the level above (once it is built)
  std::vector<uint32_t> seen;         // seen texels in the cluster
  std::vector<uint32_t> count;        // texels in the cluster
  std::vector<glm::vec3> seen_mean;   // centroid of the seen texels (when seen > 0)
  std::vector<glm::vec3> mean;        // centroid of all texels
  std::vector<glm::vec3> normal;      // unit mean normal (0 when they cancel out)
  std::vector<uint32_t> first_neighbour;  // CSR into `neighbours`: clusters joined by texel links
  std::vector<uint32_t> neighbours;
  size_t size() const { return count.size(); }
};

// Weights w_i proportional to exp(log_prior_i + lambda . y_i) whose weighted mean of the y_i is
// 0 (maximum-entropy coordinates): Newton's method with a backtracking line search on the convex
// log-partition function F(lambda) = log sum exp(log_prior_i + lambda . y_i), whose gradient is
// that weighted mean. False when none is found: the origin is not inside the y_i's convex hull (F is
// then unbounded below) or the y_i are collinear.
bool max_entropy_weights(const glm::dvec2* y, const double* log_prior, int n, double* w) {
  auto log_partition = [&](const glm::dvec2& lambda, double* weights) {
    double top = -1e300;
    for (int i = 0; i < n; ++i) top = std::max(top, log_prior[i] + glm::dot(lambda, y[i]));
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      weights[i] = std::exp(log_prior[i] + glm::dot(lambda, y[i]) - top);
      sum += weights[i];
    }
    for (int i = 0; i < n; ++i) weights[i] /= sum;
    return top + std::log(sum);
  };
  double trial[kMaxRowCandidates];
  MACHTEX_CHECK_LE(n, kMaxRowCandidates);
  glm::dvec2 lambda(0.0);
  double f = log_partition(lambda, w);
  for (int iteration = 0; iteration < kMaxNewtonIterations; ++iteration) {
    glm::dvec2 mean(0.0);
    for (int i = 0; i < n; ++i) mean += w[i] * y[i];
    if (glm::length(mean) < kReproducedMean) return true;
    double cxx = 0, cxy = 0, cyy = 0;
    for (int i = 0; i < n; ++i) {
      const glm::dvec2 d = y[i] - mean;
      cxx += w[i] * d.x * d.x;
      cxy += w[i] * d.x * d.y;
      cyy += w[i] * d.y * d.y;
    }
    const double det = cxx * cyy - cxy * cxy;
    if (!(det > kCollinearDet * (cxx + cyy) * (cxx + cyy)) || !(det > kSingularDet)) return false;
    const glm::dvec2 step(-(cyy * mean.x - cxy * mean.y) / det, -(cxx * mean.y - cxy * mean.x) / det);
    const double slope = glm::dot(mean, step);  // < 0: a descent direction
    if (glm::length(mean) < kFullStepMean) {
      lambda += step;
      f = log_partition(lambda, w);
      continue;
    }
    double t = 1.0;
    for (;;) {
      const double ft = log_partition(lambda + t * step, trial);
      if (ft <= f + kArmijo * t * slope) {
        lambda += t * step;
        f = ft;
        std::copy(trial, trial + n, w);
        break;
      }
      t *= 0.5;
      if (t < kMinLineStep) return false;
    }
    if (glm::length(lambda) > kMaxTilt) return false;
  }
  return false;
}

struct NodeTap {
  uint32_t node;
  float weight;
};

// The weights of a row at `target` (unit `normal`, 0 = unknown) from candidates at `positions`
// with Gaussian prior of `sigma` metres: tilted to reproduce the target's position on its tangent
// plane when possible (max_entropy_weights, offsets in units of `scale`), else the prior.
void row_weights(const glm::vec3& target, const glm::vec3& normal, const glm::vec3* positions, int n,
                 double sigma, double scale, float* out) {
  double log_prior[kMaxRowCandidates], w[kMaxRowCandidates];
  glm::dvec2 y[kMaxRowCandidates];
  MACHTEX_CHECK_LE(n, kMaxRowCandidates);
  const glm::dvec3 t(target), nn(normal);
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 d = glm::dvec3(positions[i]) - t;
    log_prior[i] = -glm::dot(d, d) / (2.0 * sigma * sigma);
  }
  bool tilted = false;
  if (glm::length(nn) > 0.5) {  // a unit normal, not 0
    const glm::dvec3 axis = std::abs(nn.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(nn, axis)), v = glm::cross(nn, u);
    for (int i = 0; i < n; ++i) {
      const glm::dvec3 d = (glm::dvec3(positions[i]) - t) / scale;
      y[i] = glm::dvec2(glm::dot(d, u), glm::dot(d, v));
    }
    tilted = max_entropy_weights(y, log_prior, n, w);
  }
  if (!tilted) {  // the prior, normalised
    const double top = *std::max_element(log_prior, log_prior + n);
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += w[i] = std::exp(log_prior[i] - top);
    for (int i = 0; i < n; ++i) w[i] /= sum;
  }
  for (int i = 0; i < n; ++i) out[i] = float(w[i]);
}

// The texel graph of an asset (docs/holes.md "Algorithm") as a small value of sizes and pointers
// into the asset and TexelGraph's tables: its records are neighbours when they are 8-neighbours in
// one chart, or joined by a seam link. The loops of the construction copy it into a local, so that
// it stays in registers while they write (read through a reference, every store to the
// uint32_t tables they fill could change it).
struct TexelView {
  int width = 0, height = 0;
  bool seam_map = false;
  const TexelRecord* records = nullptr;
  const uint64_t* sample_offsets = nullptr;
  const uint32_t* charts = nullptr;      // chart per record (with a seam map)
  const glm::ivec2* xy = nullptr;        // atlas texel coordinates per record
  const uint32_t* record_at = nullptr;   // record per atlas texel, or kNone
  const uint32_t* first_link = nullptr;  // CSR into `links` (with a seam map)
  const Link* links = nullptr;

  uint32_t chart(uint32_t k) const { return seam_map ? charts[k] : 0u; }
  bool seen(uint32_t k) const { return sample_offsets[k] != sample_offsets[size_t(k) + 1]; }
  glm::vec3 position(uint32_t k) const {
    const float* p = records[k].position;
    return glm::vec3(p[0], p[1], p[2]);
  }
  glm::vec3 normal(uint32_t k) const { return decode_normal_oct(records[k].normal); }

  // The record at (x, y) when it belongs to chart c, else kNone.
  uint32_t chart_record(int x, int y, uint32_t c) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return kNone;
    const uint32_t r = record_at[size_t(y) * width + x];
    return r != kNone && chart(r) == c ? r : kNone;
  }

  template <class Visit>
  void for_each_neighbour(uint32_t k, Visit&& visit) const {
    const int x = xy[k].x, y = xy[k].y;
    const uint32_t c = chart(k);
    for (const auto& d : kNeighbours) {
      const uint32_t r = chart_record(x + d[0], y + d[1], c);
      if (r != kNone) visit(r);
    }
    if (seam_map)
      for (uint32_t n = first_link[k]; n < first_link[k + 1]; ++n) visit(links[n].b);
  }
};

// The tables of the texel graph of an asset, and their view.
class TexelGraph {
 public:
  explicit TexelGraph(const AssetView& asset) : asset_(asset), records_(asset.texels.size) {
    texel_xy_.resize(records_);
    for (uint32_t k = 0; k < records_; ++k) {
      const uint32_t t = asset.texels[k].texel;
      texel_xy_[k] = glm::ivec2(int(t % asset.atlas_width), int(t / asset.atlas_width));
    }
    record_at_.assign(size_t(asset.atlas_width) * asset.atlas_height, kNone);
    for (uint32_t k = 0; k < records_; ++k) record_at_[asset.texels[k].texel] = k;
    view_.width = int(asset.atlas_width);
    view_.height = int(asset.atlas_height);
    view_.seam_map = !asset.texel_charts.empty();
    view_.records = asset.texels.data;
    view_.sample_offsets = asset.sample_offsets.data;
    view_.charts = asset.texel_charts.data;
    view_.xy = texel_xy_.data();
    view_.record_at = record_at_.data();
    if (view_.seam_map) link_seams(view_);
    std::sort(links_.begin(), links_.end());
    links_.erase(std::unique(links_.begin(), links_.end()), links_.end());
    first_link_.assign(view_.seam_map ? records_ + 1 : 0, 0);
    for (const Link& l : links_) ++first_link_[l.a + 1];
    for (size_t k = 0; k < records_ && view_.seam_map; ++k) first_link_[k + 1] += first_link_[k];
    view_.first_link = first_link_.data();
    view_.links = links_.data();
  }
  TexelGraph(const TexelGraph&) = delete;  // the view points into the tables
  TexelGraph& operator=(const TexelGraph&) = delete;

  const AssetView& asset() const { return asset_; }
  size_t size() const { return records_; }
  const TexelView& view() const { return view_; }

 private:
  // The seam links, both ways: from a record to the texels of the target chart around the point
  // where the crossing of one of its off-chart neighbours lands (those with bilinear weight > 0).
  void link_seams(const TexelView g) {
    for (uint32_t k = 0; k < records_; ++k) {
      const int x = g.xy[k].x, y = g.xy[k].y;
      const uint32_t c = g.chart(k);
      for (const auto& d : kNeighbours) {
        if (g.chart_record(x + d[0], y + d[1], c) != kNone) continue;
        SeamCrossing key{};
        key.chart = c;
        key.x = x + d[0];
        key.y = y + d[1];
        const SeamCrossing* s = std::lower_bound(asset_.seam_crossings.begin(), asset_.seam_crossings.end(), key, seam_crossing_less);
        if (s == asset_.seam_crossings.end() || s->chart != c || s->x != key.x || s->y != key.y) continue;
        const float fx = s->target[0] - 0.5f, fy = s->target[1] - 0.5f;
        const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
        const float ax = fx - float(x0), ay = fy - float(y0);
        for (int j = 0; j < 2; ++j)
          for (int i = 0; i < 2; ++i) {
            if ((i ? ax : 1 - ax) * (j ? ay : 1 - ay) <= 0.f) continue;
            const uint32_t t = g.chart_record(x0 + i, y0 + j, s->target_chart);
            if (t == kNone || t == k) continue;
            links_.push_back({k, t});
            links_.push_back({t, k});
          }
      }
    }
  }

  const AssetView& asset_;
  size_t records_;
  std::vector<glm::ivec2> texel_xy_;
  std::vector<uint32_t> record_at_;   // per atlas texel: its record, or kNone
  std::vector<Link> links_;           // seam links, sorted, each once
  std::vector<uint32_t> first_link_;  // CSR into links_ (empty without a seam map)
  TexelView view_;
};

// The records that take part: those of the texel graph's components with both holes and seen
// texels.
struct ActiveRecords {
  std::vector<uint8_t> active;     // per record
  std::vector<uint32_t> records;   // the active ones, in order
  std::vector<uint32_t> holes;     // the active unseen ones, in order
  size_t components = 0;
  glm::dvec3 lower{1e300};         // the least corner of their positions' bounding box
};

ActiveRecords find_active_records(const TexelGraph& graph) {
  const size_t records = graph.size();
  const TexelView g = graph.view();
  DisjointSets components(records);
  for (uint32_t k = 0; k < records; ++k) g.for_each_neighbour(k, [&](uint32_t r) { components.unite(k, r); });
  std::vector<uint8_t> has_hole(records, 0), has_seen(records, 0);
  for (uint32_t k = 0; k < records; ++k) (g.seen(k) ? has_seen : has_hole)[components.find(k)] = 1;
  ActiveRecords out;
  out.active.assign(records, 0);
  for (uint32_t k = 0; k < records; ++k) {
    const uint32_t root = components.find(k);
    out.active[k] = has_hole[root] && has_seen[root];
    if (!out.active[k]) continue;
    out.components += root == k;
    out.records.push_back(k);
    if (!g.seen(k)) out.holes.push_back(k);
    out.lower = glm::min(out.lower, glm::dvec3(g.position(k)));
  }
  return out;
}

// The texel spacing in metres, measured between horizontal neighbours of the active records (the
// asset's texel_size is informative only, and the fallback).
double texel_spacing(const TexelGraph& graph, const std::vector<uint32_t>& active_records) {
  const TexelView g = graph.view();
  double spacing = 0;
  size_t pairs = 0;
  for (uint32_t k : active_records) {
    const uint32_t r = g.chart_record(g.xy[k].x + 1, g.xy[k].y, g.chart(k));
    if (r == kNone) continue;
    spacing += glm::length(glm::dvec3(g.position(r)) - glm::dvec3(g.position(k)));
    ++pairs;
  }
  const float texel_size = graph.asset().texel_size;
  return pairs > 0 && spacing > 0 ? spacing / double(pairs) : (texel_size > 0 ? texel_size : 1.0);
}

// The cluster levels (docs/holes.md "Algorithm", Clusters): levels[0] stands for the records (only
// its `parent` is stored), the last level has one cluster per active component. Node i of level l is
// a record at l = 0, a cluster above.
struct Pyramid {
  TexelView texels;     // level 0
  size_t records = 0;   // nodes of level 0
  std::vector<Level> levels;

  size_t top() const { return levels.size() - 1; }
  size_t node_count(size_t l) const { return l == 0 ? records : levels[l].size(); }
  uint32_t seen(size_t l, uint32_t i) const { return l == 0 ? uint32_t(texels.seen(i)) : levels[l].seen[i]; }
  uint32_t texel_count(size_t l, uint32_t i) const { return l == 0 ? 1u : levels[l].count[i]; }
  glm::vec3 mean(size_t l, uint32_t i) const { return l == 0 ? texels.position(i) : levels[l].mean[i]; }
  glm::vec3 seen_mean(size_t l, uint32_t i) const { return l == 0 ? texels.position(i) : levels[l].seen_mean[i]; }
  glm::vec3 normal(size_t l, uint32_t i) const { return l == 0 ? texels.normal(i) : levels[l].normal[i]; }
  // Where a node's value stands: the centroid of the texels it averages.
  glm::vec3 value_position(size_t l, uint32_t i) const { return seen(l, i) > 0 ? seen_mean(l, i) : mean(l, i); }
  // Loops pass a local copy of `texels` as g (see TexelView).
  template <class Visit>
  void for_each_neighbour(const TexelView& g, size_t l, uint32_t i, Visit&& visit) const {
    if (l == 0) return g.for_each_neighbour(i, visit);
    const Level& lv = levels[l];
    for (uint32_t n = lv.first_neighbour[i]; n < lv.first_neighbour[i + 1]; ++n) visit(lv.neighbours[n]);
  }
};

// The nodes of level l that are clustered: the active records at level 0, every cluster above.
struct LevelNodes {
  const std::vector<uint32_t>* records;  // null above level 0
  size_t size;
  uint32_t operator[](size_t n) const { return records ? (*records)[n] : uint32_t(n); }
};

// The key of each of `nodes` (at level l, cubes of side `cell` metres from `origin`), and the
// nodes sorted by (key, node): runs of equal keys are the clusters of level l + 1.
void cluster_keys(const Pyramid& pyramid, size_t l, const LevelNodes& nodes, const glm::dvec3& origin, double cell,
                  std::vector<ClusterKey>* key_out, std::vector<std::pair<ClusterKey, uint32_t>>* keyed) {
  std::vector<ClusterKey>& key = *key_out;
  const size_t n_nodes = pyramid.node_count(l);
  key.assign(n_nodes, ClusterKey{0, 0, 0, kNone});
  parallel_for(nodes.size, kBuildGrain, [&](size_t begin, size_t end) {
    for (size_t n = begin; n < end; ++n) {
      const uint32_t i = nodes[n];
      const glm::dvec3 c = glm::clamp(glm::floor((glm::dvec3(pyramid.mean(l, i)) - origin) / cell), 0.0, 1e9);
      key[i] = {int32_t(c.x), int32_t(c.y), int32_t(c.z), 0};
    }
  });
  DisjointSets pieces(n_nodes);
  const TexelView g = pyramid.texels;
  for (size_t n = 0; n < nodes.size; ++n) {
    const uint32_t i = nodes[n];
    pyramid.for_each_neighbour(g, l, i, [&](uint32_t j) {
      if (j > i && key[j].x == key[i].x && key[j].y == key[i].y && key[j].z == key[i].z) pieces.unite(i, j);
    });
  }
  keyed->resize(nodes.size);
  for (size_t n = 0; n < nodes.size; ++n) {
    const uint32_t i = nodes[n];
    key[i].piece = pieces.find(i);
    (*keyed)[n] = {key[i], i};
  }
  std::sort(keyed->begin(), keyed->end(), [](const auto& a, const auto& b) {
    return a.first < b.first || (a.first == b.first && a.second < b.second);
  });
}

// The clusters of level l + 1 from the sorted keyed nodes of level l: their children in (key,
// node) order, their counts, centroids and mean normals; sets the parents of level l.
Level gather_clusters(Pyramid* pyramid, size_t l, const std::vector<std::pair<ClusterKey, uint32_t>>& keyed) {
  Level next;
  for (size_t n = 0; n < keyed.size(); ++n)
    if (n == 0 || !(keyed[n].first == keyed[n - 1].first)) next.first_child.push_back(uint32_t(n));
  next.first_child.push_back(uint32_t(keyed.size()));
  const size_t clusters = next.first_child.size() - 1;
  next.children.resize(keyed.size());
  next.seen.resize(clusters);
  next.count.resize(clusters);
  next.seen_mean.resize(clusters);
  next.mean.resize(clusters);
  next.normal.resize(clusters);
  std::vector<uint32_t>& parent = pyramid->levels[l].parent;
  if (l > 0) parent.assign(pyramid->node_count(l), kNone);
  const Pyramid& p = *pyramid;
  parallel_for(clusters, kBuildGrain, [&](size_t begin, size_t end) {
    for (size_t node = begin; node < end; ++node) {
      uint32_t seen_sum = 0, count_sum = 0;
      glm::dvec3 seen_acc(0.0), acc(0.0), normal_acc(0.0);
      for (uint32_t m = next.first_child[node]; m < next.first_child[node + 1]; ++m) {
        const uint32_t c = keyed[m].second;
        next.children[m] = c;
        parent[c] = uint32_t(node);
        const uint32_t sc = p.seen(l, c), cnt = p.texel_count(l, c);
        seen_sum += sc;
        count_sum += cnt;
        if (sc > 0) seen_acc += double(sc) * glm::dvec3(p.seen_mean(l, c));
        acc += double(cnt) * glm::dvec3(p.mean(l, c));
        normal_acc += double(cnt) * glm::dvec3(p.normal(l, c));
      }
      next.seen[node] = seen_sum;
      next.count[node] = count_sum;
      next.seen_mean[node] = seen_sum > 0 ? glm::vec3(seen_acc / double(seen_sum)) : glm::vec3(0.f);
      next.mean[node] = glm::vec3(acc / double(count_sum));
      const double len = glm::length(normal_acc);
      next.normal[node] = len > kCancelledNormal * count_sum ? glm::vec3(normal_acc / len) : glm::vec3(0.f);
    }
  });
  return next;
}

// The neighbours of the clusters `next` of level l + 1: clusters are neighbours when texels of
// theirs are, so per cluster its children's neighbours' clusters, each once. Chunks of clusters
// in parallel, joined in order.
void link_clusters(const Pyramid& pyramid, size_t l, Level* next) {
  struct Chunk {
    std::vector<uint32_t> count, neighbours;
  };
  const size_t clusters = next->size();
  const std::vector<uint32_t>& parent = pyramid.levels[l].parent;
  std::vector<Chunk> chunks((clusters + kBuildGrain - 1) / kBuildGrain);
  parallel_for(clusters, kBuildGrain, [&](size_t begin, size_t end) {
    Chunk& out = chunks[begin / kBuildGrain];
    const TexelView g = pyramid.texels;
    std::vector<uint32_t> row;
    for (size_t c = begin; c < end; ++c) {
      row.clear();
      for (uint32_t m = next->first_child[c]; m < next->first_child[c + 1]; ++m)
        pyramid.for_each_neighbour(g, l, next->children[m], [&](uint32_t j) {
          const uint32_t b = parent[j];
          if (b != uint32_t(c)) row.push_back(b);
        });
      std::sort(row.begin(), row.end());
      row.erase(std::unique(row.begin(), row.end()), row.end());
      out.count.push_back(uint32_t(row.size()));
      out.neighbours.insert(out.neighbours.end(), row.begin(), row.end());
    }
  });
  next->first_neighbour.assign(1, 0);
  for (const Chunk& chunk : chunks) {
    for (uint32_t n : chunk.count) next->first_neighbour.push_back(next->first_neighbour.back() + n);
    next->neighbours.insert(next->neighbours.end(), chunk.neighbours.begin(), chunk.neighbours.end());
  }
}

// The levels above the active records, built until every active component is one cluster.
// Cubes have side spacing * 2^(l+1) at level l + 1 and their borders lie half a texel off the
// least texel centre, so that a flat, axis-aligned chart's texels do not sit on them.
Pyramid build_pyramid(const TexelGraph& graph, const ActiveRecords& active, double spacing) {
  Pyramid pyramid{graph.view(), graph.size(), std::vector<Level>(1)};
  pyramid.levels[0].parent.assign(graph.size(), kNone);
  const glm::dvec3 origin = active.lower - glm::dvec3(0.5 * spacing);
  std::vector<ClusterKey> key;
  std::vector<std::pair<ClusterKey, uint32_t>> keyed;
  for (size_t l = 0;; ++l) {
    const LevelNodes nodes{l == 0 ? &active.records : nullptr, l == 0 ? active.records.size() : pyramid.node_count(l)};
    cluster_keys(pyramid, l, nodes, origin, spacing * std::ldexp(1.0, int(l) + 1), &key, &keyed);
    Level next = gather_clusters(&pyramid, l, keyed);
    link_clusters(pyramid, l, &next);
    const bool top = next.size() == active.components;
    pyramid.levels.push_back(std::move(next));
    MACHTEX_CHECK_LT(pyramid.levels.size(), size_t(64));
    if (top) break;
  }
  Level& top = pyramid.levels.back();
  top.parent.assign(top.size(), kNone);
  for (uint32_t i = 0; i < top.size(); ++i) MACHTEX_CHECK_GT(top.seen[i], 0u);
  return pyramid;
}

// A row's candidates and weights, per thread.
struct RowScratch {
  std::vector<uint32_t> candidates;
  std::vector<glm::vec3> positions;
  std::vector<float> weights;
  std::vector<std::pair<double, uint32_t>> ranked;
};

// Keeps the distinct candidates (nodes of `level`) within `cutoff` metres of `target`, the
// first one always, at most `cap`, nearest first (ties: the lower node), their value positions
// in `positions`. Returns how many are kept (at the front of `candidates`).
size_t nearest_candidates(const Pyramid& pyramid, const glm::vec3& target, size_t level, double cutoff, int cap,
                          RowScratch* r) {
  r->ranked.clear();
  for (size_t m = 0; m < r->candidates.size(); ++m) {
    const uint32_t c = r->candidates[m];
    const double d = glm::length(glm::dvec3(pyramid.value_position(level, c)) - glm::dvec3(target));
    if (m == 0 || d <= cutoff) r->ranked.push_back({m == 0 ? -1.0 : d, c});
  }
  std::sort(r->ranked.begin(), r->ranked.end());
  size_t kept = 0;
  r->positions.clear();
  for (size_t m = 0; m < r->ranked.size() && kept < size_t(cap); ++m) {
    const uint32_t c = r->ranked[m].second;
    if (m > 0 && (c == r->ranked[0].second || c == r->ranked[m - 1].second)) continue;
    r->candidates[kept++] = c;
    r->positions.push_back(pyramid.value_position(level, c));
  }
  return kept;
}

// The row at x (unit `normal`, 0 = unknown) over the candidates in r (nodes of `level`): keeps
// the nearest (nearest_candidates) and solves their weights (row_weights, prior `sigma`, offsets
// in units of `scale`) into r->weights. Returns how many are kept.
size_t weigh_row(const Pyramid& pyramid, const glm::vec3& x, const glm::vec3& normal, size_t level, double cutoff,
                 int cap, double sigma, double scale, RowScratch* r) {
  const size_t kept = nearest_candidates(pyramid, x, level, cutoff, cap, r);
  r->weights.resize(kept);
  row_weights(x, normal, r->positions.data(), int(kept), sigma, scale, r->weights.data());
  return kept;
}

// Rows of one stage, in CSR form: row r writes node[r] from taps [first_tap[r], first_tap[r + 1]).
struct RowSet {
  std::vector<uint32_t> node;
  std::vector<uint32_t> first_tap;  // CSR into taps (one entry per row; closed by `close`)
  std::vector<NodeTap> taps;
  void add(uint32_t n, const RowScratch& r, size_t kept) {
    node.push_back(n);
    first_tap.push_back(uint32_t(taps.size()));
    for (size_t m = 0; m < kept; ++m) taps.push_back({r.candidates[m], r.weights[m]});
  }
  void append(const RowSet& o) {
    const uint32_t base = uint32_t(taps.size());
    node.insert(node.end(), o.node.begin(), o.node.end());
    for (uint32_t t : o.first_tap) first_tap.push_back(base + t);
    taps.insert(taps.end(), o.taps.begin(), o.taps.end());
  }
  void close() { first_tap.push_back(uint32_t(taps.size())); }
};

// Reused between levels by unseen_nodes.
struct BandScratch {
  std::vector<uint32_t> frontier, next_frontier;
};

// The unseen nodes of level l that take part, those of the smoothing band (within `band` hops of
// a seen node, breadth first over the unseen ones) first, each part in node order; `hops` gets
// every node's hops, kNone outside the band.
void unseen_nodes(const Pyramid& pyramid, size_t l, const std::vector<uint8_t>& active, uint32_t band,
                  std::vector<uint32_t>* hops, std::vector<uint32_t>* order, BandScratch* s) {
  const size_t count = pyramid.node_count(l);
  hops->assign(count, kNone);
  s->frontier.clear();
  for (uint32_t i = 0; i < count; ++i)
    if ((l > 0 || active[i]) && pyramid.seen(l, i) > 0) {
      (*hops)[i] = 0;
      s->frontier.push_back(i);
    }
  const TexelView g = pyramid.texels;
  for (uint32_t h = 1; h <= band && !s->frontier.empty(); ++h) {
    s->next_frontier.clear();
    for (uint32_t i : s->frontier)
      pyramid.for_each_neighbour(g, l, i, [&](uint32_t q) {
        if ((*hops)[q] == kNone) {
          (*hops)[q] = h;
          s->next_frontier.push_back(q);
        }
      });
    s->frontier.swap(s->next_frontier);
  }
  order->clear();
  for (int pass = 0; pass < 2; ++pass)
    for (uint32_t i = 0; i < count; ++i)
      if ((l > 0 || active[i]) && pyramid.seen(l, i) == 0 && ((*hops)[i] != kNone) == (pass == 0)) order->push_back(i);
}

// The push row of every node in `order` (level l, cubes of `cell` metres) and the smoothing row of
// those in the band (hops != kNone). Parallel chunks joined in order.
void unseen_rows(const Pyramid& pyramid, size_t l, double cell, const std::vector<uint32_t>& order,
                 const std::vector<uint32_t>& hops, RowSet* push, RowSet* smooth) {
  std::vector<std::pair<RowSet, RowSet>> chunks((order.size() + kBuildGrain - 1) / kBuildGrain);
  parallel_for(order.size(), kBuildGrain, [&](size_t begin, size_t end) {
    RowSet& push_rows = chunks[begin / kBuildGrain].first;
    RowSet& smooth_rows = chunks[begin / kBuildGrain].second;
    const TexelView g = pyramid.texels;
    RowScratch r;
    for (size_t n = begin; n < end; ++n) {
      const uint32_t i = order[n];
      const glm::vec3 x = pyramid.mean(l, i), normal = pyramid.normal(l, i);
      const uint32_t p = pyramid.levels[l].parent[i];
      r.candidates.assign(1, p);
      pyramid.for_each_neighbour(g, l + 1, p, [&](uint32_t q) { r.candidates.push_back(q); });
      push_rows.add(i, r, weigh_row(pyramid, x, normal, l + 1, kPushCutoff * 2 * cell, kMaxPushTaps,
                                    kPushSigma * 2 * cell, 2 * cell, &r));
      if (hops[i] == kNone) continue;
      r.candidates.clear();
      pyramid.for_each_neighbour(g, l, i, [&](uint32_t q) { r.candidates.push_back(q); });
      smooth_rows.add(i, r, weigh_row(pyramid, x, normal, l, kSmoothCutoff * cell, kMaxTaps, kSmoothSigma * cell,
                                      cell, &r));
    }
  });
  for (const auto& chunk : chunks) {
    push->append(chunk.first);
    smooth->append(chunk.second);
  }
  push->close();
  smooth->close();
}

// The pull rows, from the top down, of every cluster with seen texels that some row reads: the
// mean of its seen children. need[l][i] starts as "node i of level l is read by a push or
// smoothing row" and ends with the pull rows' reads added.
std::vector<RowSet> pull_rows(const Pyramid& pyramid, const std::vector<RowSet>& push, const std::vector<RowSet>& smooth,
                              std::vector<std::vector<uint8_t>>* need_out) {
  const size_t top = pyramid.top();
  std::vector<std::vector<uint8_t>>& need = *need_out;
  need.resize(pyramid.levels.size());
  for (size_t l = 0; l <= top; ++l) need[l].assign(pyramid.node_count(l), 0);
  for (size_t l = 0; l < top; ++l) {
    for (const NodeTap& t : push[l].taps) need[l + 1][t.node] = 1;
    for (const NodeTap& t : smooth[l].taps) need[l][t.node] = 1;
  }
  std::vector<RowSet> pull(pyramid.levels.size());
  for (size_t l = top; l >= 1; --l) {
    const Level& lv = pyramid.levels[l];
    RowSet& rows = pull[l];
    for (uint32_t i = 0; i < lv.size(); ++i) {
      if (!need[l][i] || lv.seen[i] == 0) continue;
      rows.node.push_back(i);
      rows.first_tap.push_back(uint32_t(rows.taps.size()));
      for (uint32_t c = lv.first_child[i]; c < lv.first_child[i + 1]; ++c) {
        const uint32_t child = lv.children[c];
        const uint32_t sc = pyramid.seen(l - 1, child);
        if (sc == 0) continue;
        rows.taps.push_back({child, float(double(sc) / double(lv.seen[i]))});
        need[l - 1][child] = 1;
      }
    }
    rows.close();
  }
  return pull;
}

}  // namespace

HoleFill::HoleFill(const AssetView& asset, const HoleFillOptions& options)
    : asset_(asset),
      smoothing_passes_(std::max(0, asset.is_volume() ? options.volume_smoothing_passes : options.smoothing_passes)) {
  const size_t records = asset.texels.size;
  hole_count_ = unseen_texel_count(asset);
  stage_rows_.push_back(0);
  row_taps_.push_back(0);
  if (hole_count_ == 0 || hole_count_ == records) return;  // nothing to fill, or nothing to fill from
  if (asset.is_volume()) {
    build_volume_plan();
    return;
  }

  const TexelGraph graph(asset);
  const ActiveRecords active = find_active_records(graph);
  if (active.holes.empty()) return;
  const double spacing = texel_spacing(graph, active.records);
  const Pyramid pyramid = build_pyramid(graph, active, spacing);
  const size_t top = pyramid.top();

  // Rows of every node with no seen texel, level by level (they are all read: a hole at level 0,
  // a cluster of holes above, read by its children's push rows and its neighbours' smoothing).
  // The band's nodes come first, so both stages write consecutive slots.
  std::vector<RowSet> push(pyramid.levels.size()), smooth(pyramid.levels.size());
  std::vector<uint32_t> hops, order;
  BandScratch band_scratch;
  for (size_t l = 0; l < top; ++l) {
    unseen_nodes(pyramid, l, active.active, uint32_t(smoothing_passes_), &hops, &order, &band_scratch);
    unseen_rows(pyramid, l, spacing * std::ldexp(1.0, int(l)), order, hops, &push[l], &smooth[l]);
  }
  MACHTEX_CHECK_EQ(push[0].node.size(), active.holes.size());
  std::vector<std::vector<uint8_t>> need;
  const std::vector<RowSet> pull = pull_rows(pyramid, push, smooth, &need);

  // Slots in execution order: gathered seen texels, pull levels 1..top, then from level top-1
  // down to 0 the push (new slots; the holes' last, contiguous) and the smoothing passes (over
  // the same slots).
  std::vector<std::vector<uint32_t>> slot(pyramid.levels.size());
  for (size_t l = 0; l <= top; ++l) slot[l].assign(pyramid.node_count(l), kNone);
  for (uint32_t k = 0; k < records; ++k)
    if (need[0][k] && graph.view().seen(k)) {
      slot[0][k] = uint32_t(gather_texel_.size());
      gather_texel_.push_back(asset.texels[k].texel);
    }
  slot_count_ = gather_texel_.size();
  auto emit = [&](const RowSet& rows, size_t level, size_t source_level, uint32_t repeat) {
    if (rows.node.empty()) return;
    for (size_t r = 0; r < rows.node.size(); ++r) {
      uint32_t& s = slot[level][rows.node[r]];
      if (repeat == 1) s = uint32_t(slot_count_++);  // a new value; repeated stages refine one
      MACHTEX_CHECK(s != kNone);
      MACHTEX_CHECK(r == 0 || s == row_slot_.back() + 1);  // a stage writes consecutive slots
      row_slot_.push_back(s);
      for (uint32_t t = rows.first_tap[r]; t < rows.first_tap[r + 1]; ++t) {
        const uint32_t source = slot[source_level][rows.taps[t].node];
        MACHTEX_CHECK(source != kNone);
        taps_.push_back({source, rows.taps[t].weight});
      }
      row_taps_.push_back(uint32_t(taps_.size()));
    }
    stage_rows_.push_back(uint32_t(row_slot_.size()));
    stage_repeat_.push_back(repeat);
  };
  for (size_t l = 1; l <= top; ++l) emit(pull[l], l, l - 1, 1);
  for (size_t l = top; l-- > 0;) {
    if (l == 0) hole_slot_ = uint32_t(slot_count_);
    emit(push[l], l, l + 1, 1);
    emit(smooth[l], l, l, uint32_t(smoothing_passes_));
  }
  for (uint32_t k : push[0].node) fill_texel_.push_back(asset.texels[k].texel);  // band first
  MACHTEX_CHECK_LT(slot_count_, size_t(kNone));
}

void HoleFill::build_volume_plan() {
  // A volume's record r is texel r. Layers out from the seen voxels over the 26 neighbours
  // (breadth first, in record order within a layer: deterministic); each hole of layer d reads its
  // neighbours of layers < d with weights 1 / |offset|, normalised, then every filled voxel is
  // smoothed over all its seen or filled neighbours (Jacobi, smoothing_passes_ times).
  const AssetView& a = asset_;
  const size_t records = a.texels.size;
  const VoxelIndex index(a.voxel_bricks);
  auto seen = [&](size_t r) { return a.sample_offsets[r + 1] > a.sample_offsets[r]; };
  std::vector<uint32_t> layer(records, kNone);
  std::vector<uint32_t> frontier, next, holes;  // holes in layer order
  for (uint32_t r = 0; r < records; ++r)
    if (seen(r)) layer[r] = 0, frontier.push_back(r);
  int64_t nb[26];
  for (uint32_t d = 1; !frontier.empty(); ++d) {
    next.clear();
    for (const uint32_t r : frontier) {
      index.neighbours(index.voxel(r), nb);
      for (const int64_t q : nb)
        if (q >= 0 && layer[size_t(q)] == kNone) {
          layer[size_t(q)] = d;
          next.push_back(uint32_t(q));
        }
    }
    std::sort(next.begin(), next.end());
    holes.insert(holes.end(), next.begin(), next.end());
    frontier.swap(next);
  }
  if (holes.empty()) return;
  // The weight of each of the 26 offsets, in neighbours()'s order (dz, dy, dx over -1..1, centre left out).
  float offset_weight[26];
  for (int i = 0, k = 0; i < 27; ++i) {
    if (i == 13) continue;
    const int dx = i % 3 - 1, dy = (i / 3) % 3 - 1, dz = i / 9 - 1;
    offset_weight[k++] = 1.f / std::sqrt(float(dx * dx + dy * dy + dz * dz));
  }
  // Slots: the seen neighbours of holes (gathered), then the holes in layer order.
  std::vector<uint32_t> slot(records, kNone);
  for (const uint32_t h : holes) {
    index.neighbours(index.voxel(h), nb);
    for (const int64_t q : nb)
      if (q >= 0 && layer[size_t(q)] == 0 && slot[size_t(q)] == kNone) {
        slot[size_t(q)] = uint32_t(gather_texel_.size());
        gather_texel_.push_back(uint32_t(q));
      }
  }
  hole_slot_ = uint32_t(gather_texel_.size());
  for (size_t i = 0; i < holes.size(); ++i) slot[holes[i]] = hole_slot_ + uint32_t(i);
  slot_count_ = size_t(hole_slot_) + holes.size();
  // One row per hole: taps on the neighbours `take` accepts, their weights normalised.
  auto add_row = [&](uint32_t h, const auto& take) {
    row_slot_.push_back(slot[h]);
    index.neighbours(index.voxel(h), nb);
    const size_t first = taps_.size();
    float total = 0.f;
    for (int k = 0; k < 26; ++k)
      if (nb[k] >= 0 && take(uint32_t(nb[k]))) {
        taps_.push_back({slot[size_t(nb[k])], offset_weight[k]});
        total += offset_weight[k];
      }
    for (size_t t = first; t < taps_.size(); ++t) taps_[t].weight /= total;
    row_taps_.push_back(uint32_t(taps_.size()));
  };
  for (size_t begin = 0; begin < holes.size();) {  // a stage per layer
    const uint32_t d = layer[holes[begin]];
    size_t end = begin;
    while (end < holes.size() && layer[holes[end]] == d) add_row(holes[end++], [&](uint32_t q) { return layer[q] < d; });
    stage_rows_.push_back(uint32_t(row_slot_.size()));
    stage_repeat_.push_back(1);
    begin = end;
  }
  if (smoothing_passes_ > 0) {
    for (const uint32_t h : holes) add_row(h, [&](uint32_t q) { return layer[q] != kNone; });
    stage_rows_.push_back(uint32_t(row_slot_.size()));
    stage_repeat_.push_back(uint32_t(smoothing_passes_));
  }
  fill_texel_ = holes;  // texel r is record r
}

size_t HoleFill::tap_count() const {
  size_t taps = gather_texel_.size() + fill_texel_.size();
  for (size_t s = 0; s + 1 < stage_rows_.size(); ++s)
    taps += size_t(stage_repeat_[s]) * (row_taps_[stage_rows_[s + 1]] - row_taps_[stage_rows_[s]]);
  return taps;
}

size_t HoleFill::plan_bytes() const {
  return sizeof(uint32_t) * (gather_texel_.size() + row_slot_.size() + row_taps_.size() + stage_rows_.size() +
                             stage_repeat_.size() + fill_texel_.size()) +
         sizeof(Tap) * taps_.size();
}

void HoleFill::apply(ViewTexture* texture) const {
  MACHTEX_CHECK(texture != nullptr);
  MACHTEX_CHECK_EQ(texture->width, int(asset_.atlas_width));
  MACHTEX_CHECK_EQ(texture->height, int(asset_.atlas_height));
  const size_t texels = size_t(asset_.atlas_width) * asset_.atlas_height;
  MACHTEX_CHECK_EQ(texture->rgb.size(), 3 * texels);
  MACHTEX_CHECK_EQ(texture->state.size(), texels);
  MACHTEX_CHECK_EQ(texture->t_m_camera.size(), texels);
  if (fill_texel_.empty()) return;

  // Per thread, grown only. Bound to references: a worker thread naming a thread_local would
  // get its own.
  static thread_local std::vector<float> tls_values, tls_pass;
  std::vector<float>& values = tls_values;
  std::vector<float>& pass = tls_pass;
  values.resize(3 * slot_count_);
  constexpr size_t kGrain = 4096;
  float* v = values.data();
  const float* rgb = texture->rgb.data();
  parallel_for(gather_texel_.size(), 4 * kGrain, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const float* src = rgb + 3 * size_t(gather_texel_[i]);
      v[3 * i] = src[0];
      v[3 * i + 1] = src[1];
      v[3 * i + 2] = src[2];
    }
  });
  auto run_rows = [v](const uint32_t* first_tap, const Tap* taps, size_t begin, size_t end, float* out) {
    for (size_t r = begin; r < end; ++r) {
      float a0 = 0, a1 = 0, a2 = 0;
      for (uint32_t t = first_tap[r]; t < first_tap[r + 1]; ++t) {
        const float* s = v + 3 * size_t(taps[t].source);
        const float w = taps[t].weight;
        a0 += w * s[0];
        a1 += w * s[1];
        a2 += w * s[2];
      }
      out[3 * r] = a0;
      out[3 * r + 1] = a1;
      out[3 * r + 2] = a2;
    }
  };
  for (size_t s = 0; s + 1 < stage_rows_.size(); ++s) {
    const size_t first = stage_rows_[s], rows = stage_rows_[s + 1] - first;
    const uint32_t* first_tap = row_taps_.data() + first;
    // Rows of a stage write consecutive slots. A repeated stage (Jacobi smoothing) reads the
    // slots it writes: each pass goes to `pass` first.
    float* out = v + 3 * size_t(row_slot_[first]);
    if (stage_repeat_[s] == 1) {
      parallel_for(rows, kGrain, [&](size_t begin, size_t end) { run_rows(first_tap, taps_.data(), begin, end, out); });
      continue;
    }
    pass.resize(3 * rows);
    for (uint32_t k = 0; k < stage_repeat_[s]; ++k) {
      parallel_for(rows, kGrain, [&](size_t begin, size_t end) {
        run_rows(first_tap, taps_.data(), begin, end, pass.data());
      });
      std::copy(pass.begin(), pass.end(), out);
    }
  }
  const size_t holes = fill_texel_.size();
  float* dst = texture->rgb.data();
  uint8_t* state = texture->state.data();
  uint16_t* camera = texture->t_m_camera.data();
  const float* filled = v + 3 * size_t(hole_slot_);
  parallel_for(holes, 4 * kGrain, [&](size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      const size_t t = fill_texel_[f];
      dst[3 * t] = filled[3 * f];
      dst[3 * t + 1] = filled[3 * f + 1];
      dst[3 * t + 2] = filled[3 * f + 2];
      state[t] = ViewTexture::kFilled;
      camera[t] = kNoCamera;
    }
  });
  fill_gutter(asset_, texture);
}

}  // namespace machtex
