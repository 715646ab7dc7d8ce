// Hole filling: a seam-aware pull-push (Gortler, Grzeszczuk, Szeliski and Cohen, "The Lumigraph",
// SIGGRAPH 1996, §3.3) compiled into a fixed plan of weighted gathers; the push and smoothing
// weights are maximum-entropy coordinates (Sukumar, "Construction of polygonal interpolants: a
// maximum entropy approach", IJNME 2004) on a Gaussian prior, so that they stay convex and
// reproduce linear functions. The stages and their properties are described in hole_fill.h.
//
// Construction, in order: the texel graph (8-neighbours within a chart, seam links through the
// crossings) and its components -> the cluster levels of the components that have both holes and
// seen texels, each level's links lifted from the one below -> per level, the push and smoothing
// rows of its unseen nodes -> pull rows, from the top down, for every cluster with seen texels
// that a row reads -> slots in execution order. Apart from the union-finds and sorts, the work is
// split into fixed chunks (runtime/parallel.h), so the plan does not depend on the thread count.

#include "runtime/detail/disjoint_sets.h"
#include "runtime/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "runtime/check.h"
#include "runtime/parallel.h"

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
  double trial[64];
  MACHTEX_CHECK_LE(n, 64);
  glm::dvec2 lambda(0.0);
  double f = log_partition(lambda, w);
  for (int iteration = 0; iteration < 60; ++iteration) {
    glm::dvec2 mean(0.0);
    for (int i = 0; i < n; ++i) mean += w[i] * y[i];
    if (glm::length(mean) < 1e-10) return true;
    double cxx = 0, cxy = 0, cyy = 0;
    for (int i = 0; i < n; ++i) {
      const glm::dvec2 d = y[i] - mean;
      cxx += w[i] * d.x * d.x;
      cxy += w[i] * d.x * d.y;
      cyy += w[i] * d.y * d.y;
    }
    const double det = cxx * cyy - cxy * cxy;
    if (!(det > 1e-12 * (cxx + cyy) * (cxx + cyy)) || !(det > 1e-30)) return false;
    const glm::dvec2 step(-(cyy * mean.x - cxy * mean.y) / det, -(cxx * mean.y - cxy * mean.x) / det);
    const double slope = glm::dot(mean, step);  // < 0: a descent direction
    if (glm::length(mean) < 1e-4) {
      // Close to the minimum Newton converges quadratically, and F's rounding would fool the
      // line search: take the full step.
      lambda += step;
      f = log_partition(lambda, w);
      continue;
    }
    double t = 1.0;
    for (;;) {
      const double ft = log_partition(lambda + t * step, trial);
      if (ft <= f + 1e-4 * t * slope) {
        lambda += t * step;
        f = ft;
        std::copy(trial, trial + n, w);
        break;
      }
      t *= 0.5;
      if (t < 1e-8) return false;
    }
    if (glm::length(lambda) > 1e3) return false;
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
  double log_prior[64], w[64];
  glm::dvec2 y[64];
  MACHTEX_CHECK_LE(n, 64);
  const glm::dvec3 t(target), nn(normal);
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 d = glm::dvec3(positions[i]) - t;
    log_prior[i] = -glm::dot(d, d) / (2.0 * sigma * sigma);
  }
  bool tilted = false;
  if (glm::length(nn) > 0.5) {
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

}  // namespace

HoleFill::HoleFill(const AssetView& asset, const HoleFillOptions& options)
    : asset_(asset), smoothing_passes_(std::max(0, options.smoothing_passes)) {
  const size_t records = asset.texels.size;
  hole_count_ = unseen_texel_count(asset);
  stage_rows_.push_back(0);
  row_taps_.push_back(0);
  if (hole_count_ == 0 || hole_count_ == records) return;  // nothing to fill, or nothing to fill from

  const int width = int(asset.atlas_width), height = int(asset.atlas_height);
  const bool seam_map = !asset.texel_charts.empty();
  auto chart = [&](uint32_t k) { return seam_map ? asset.texel_charts[k] : 0u; };
  auto seen = [&](uint32_t k) { return asset.sample_offsets[k] != asset.sample_offsets[size_t(k) + 1]; };
  auto position = [&](uint32_t k) {
    const float* p = asset.texels[k].position;
    return glm::vec3(p[0], p[1], p[2]);
  };
  std::vector<glm::ivec2> texel_xy(records);
  for (uint32_t k = 0; k < records; ++k) {
    const uint32_t t = asset.texels[k].texel;
    texel_xy[k] = glm::ivec2(int(t % asset.atlas_width), int(t / asset.atlas_width));
  }
  auto texel_x = [&](uint32_t k) { return texel_xy[k].x; };
  auto texel_y = [&](uint32_t k) { return texel_xy[k].y; };

  std::vector<uint32_t> record_at(size_t(width) * height, kNone);
  for (uint32_t k = 0; k < records; ++k) record_at[asset.texels[k].texel] = k;
  // The record at (x, y) when it belongs to chart c, else kNone.
  auto chart_record = [&](int x, int y, uint32_t c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return kNone;
    const uint32_t r = record_at[size_t(y) * width + x];
    return r != kNone && chart(r) == c ? r : kNone;
  };

  // Seam links between texels of different charts: the texels of the target chart around the
  // point where the crossing of an off-chart neighbour lands.
  std::vector<Link> links0;
  if (seam_map)
    for (uint32_t k = 0; k < records; ++k) {
      const int x = texel_x(k), y = texel_y(k);
      const uint32_t c = chart(k);
      for (const auto& d : kNeighbours) {
        if (chart_record(x + d[0], y + d[1], c) != kNone) continue;
        SeamCrossing key{};
        key.chart = c;
        key.x = x + d[0];
        key.y = y + d[1];
        const SeamCrossing* g = std::lower_bound(asset.seam_crossings.begin(), asset.seam_crossings.end(), key, seam_crossing_less);
        if (g == asset.seam_crossings.end() || g->chart != c || g->x != key.x || g->y != key.y) continue;
        const float fx = g->target[0] - 0.5f, fy = g->target[1] - 0.5f;
        const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
        const float ax = fx - float(x0), ay = fy - float(y0);
        for (int j = 0; j < 2; ++j)
          for (int i = 0; i < 2; ++i) {
            if ((i ? ax : 1 - ax) * (j ? ay : 1 - ay) <= 0.f) continue;
            const uint32_t t = chart_record(x0 + i, y0 + j, g->target_chart);
            if (t == kNone || t == k) continue;
            links0.push_back({k, t});
            links0.push_back({t, k});
          }
      }
    }
  std::sort(links0.begin(), links0.end());
  links0.erase(std::unique(links0.begin(), links0.end()), links0.end());
  std::vector<uint32_t> first_link(seam_map ? records + 1 : 0, 0);  // CSR into links0
  for (const Link& l : links0) ++first_link[l.a + 1];
  for (size_t k = 0; k < records && seam_map; ++k) first_link[k + 1] += first_link[k];
  // The texel graph: 8-neighbours within a chart, and the seam links.
  auto for_each_texel_neighbour = [&](uint32_t k, auto&& visit) {
    const int x = texel_x(k), y = texel_y(k);
    const uint32_t c = chart(k);
    for (const auto& d : kNeighbours) {
      const uint32_t r = chart_record(x + d[0], y + d[1], c);
      if (r != kNone) visit(r);
    }
    if (seam_map)
      for (uint32_t n = first_link[k]; n < first_link[k + 1]; ++n) visit(links0[n].b);
  };
  DisjointSets components(records);
  for (uint32_t k = 0; k < records; ++k) for_each_texel_neighbour(k, [&](uint32_t r) { components.unite(k, r); });

  // Only components with both holes and seen texels take part.
  std::vector<uint8_t> has_hole(records, 0), has_seen(records, 0);
  for (uint32_t k = 0; k < records; ++k) (seen(k) ? has_seen : has_hole)[components.find(k)] = 1;
  std::vector<uint8_t> active(records, 0);
  std::vector<uint32_t> active_records, holes;
  size_t active_components = 0;
  glm::dvec3 origin(1e300);
  for (uint32_t k = 0; k < records; ++k) {
    const uint32_t root = components.find(k);
    active[k] = has_hole[root] && has_seen[root];
    if (!active[k]) continue;
    active_components += root == k;
    active_records.push_back(k);
    if (!seen(k)) holes.push_back(k);
    origin = glm::min(origin, glm::dvec3(position(k)));
  }
  if (holes.empty()) return;

  // Texel spacing in metres, measured (the asset's texel_size is informative only).
  double spacing = 0;
  size_t pairs = 0;
  for (uint32_t k : active_records) {
    const uint32_t r = chart_record(texel_x(k) + 1, texel_y(k), chart(k));
    if (r == kNone) continue;
    spacing += glm::length(glm::dvec3(position(r)) - glm::dvec3(position(k)));
    ++pairs;
  }
  spacing = pairs > 0 && spacing > 0 ? spacing / double(pairs) : (asset.texel_size > 0 ? asset.texel_size : 1.0);
  // Cube borders half a texel off the first texel centres, so that a flat, axis-aligned chart's
  // texels do not sit on them.
  origin -= glm::dvec3(0.5 * spacing);

  // The cluster hierarchy: levels[0] stands for the records (only `parent` is stored for it). A
  // cluster of level l + 1 is a connected piece (through the links of level l) of the nodes of
  // level l whose centroids fall in one world-space cube of side spacing * 2^(l+1): the
  // surface's own pull-push pyramid, which straddles chart borders wherever seams join them.
  std::vector<Level> levels(1);
  levels[0].parent.assign(records, kNone);
  auto node_seen = [&](size_t l, uint32_t i) -> uint32_t { return l == 0 ? uint32_t(seen(i)) : levels[l].seen[i]; };
  auto node_count = [&](size_t l, uint32_t i) -> uint32_t { return l == 0 ? 1u : levels[l].count[i]; };
  auto node_mean = [&](size_t l, uint32_t i) { return l == 0 ? position(i) : levels[l].mean[i]; };
  auto node_seen_mean = [&](size_t l, uint32_t i) { return l == 0 ? position(i) : levels[l].seen_mean[i]; };
  auto node_normal = [&](size_t l, uint32_t i) {
    return l == 0 ? decode_normal_oct(asset.texels[i].normal) : levels[l].normal[i];
  };
  // Where a node's value stands: the centroid of the texels it averages.
  auto node_value_position = [&](size_t l, uint32_t i) {
    return node_seen(l, i) > 0 ? node_seen_mean(l, i) : node_mean(l, i);
  };
  auto for_each_neighbour = [&](size_t l, uint32_t i, auto&& visit) {
    if (l == 0) return for_each_texel_neighbour(i, visit);
    const Level& lv = levels[l];
    for (uint32_t n = lv.first_neighbour[i]; n < lv.first_neighbour[i + 1]; ++n) visit(lv.neighbours[n]);
  };
  std::vector<ClusterKey> key;
  std::vector<std::pair<ClusterKey, uint32_t>> keyed;
  constexpr size_t kBuildGrain = 4096;
  for (size_t l = 0;; ++l) {
    const size_t n_nodes = l == 0 ? records : levels[l].size();
    const size_t item_count = l == 0 ? active_records.size() : n_nodes;
    auto item = [&](size_t n) { return l == 0 ? active_records[n] : uint32_t(n); };
    const double cell = spacing * std::ldexp(1.0, int(l) + 1);
    key.assign(n_nodes, ClusterKey{0, 0, 0, kNone});
    parallel_for(item_count, kBuildGrain, [&](size_t begin, size_t end) {
      for (size_t n = begin; n < end; ++n) {
        const uint32_t i = item(n);
        const glm::dvec3 c = glm::clamp(glm::floor((glm::dvec3(node_mean(l, i)) - origin) / cell), 0.0, 1e9);
        key[i] = {int32_t(c.x), int32_t(c.y), int32_t(c.z), 0};
      }
    });
    DisjointSets pieces(n_nodes);
    for (size_t n = 0; n < item_count; ++n) {
      const uint32_t i = item(n);
      for_each_neighbour(l, i, [&](uint32_t j) {
        if (j > i && key[j].x == key[i].x && key[j].y == key[i].y && key[j].z == key[i].z) pieces.unite(i, j);
      });
    }
    keyed.resize(item_count);
    for (size_t n = 0; n < item_count; ++n) {
      const uint32_t i = item(n);
      key[i].piece = pieces.find(i);
      keyed[n] = {key[i], i};
    }
    std::sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
      return a.first < b.first || (a.first == b.first && a.second < b.second);
    });
    // The clusters: runs of equal keys, their children in (key, node) order.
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
    if (l > 0) levels[l].parent.assign(n_nodes, kNone);
    parallel_for(clusters, kBuildGrain, [&](size_t begin, size_t end) {
      for (size_t node = begin; node < end; ++node) {
        uint32_t seen_sum = 0, count_sum = 0;
        glm::dvec3 seen_acc(0.0), acc(0.0), normal_acc(0.0);
        for (uint32_t m = next.first_child[node]; m < next.first_child[node + 1]; ++m) {
          const uint32_t c = keyed[m].second;
          next.children[m] = c;
          levels[l].parent[c] = uint32_t(node);
          const uint32_t sc = node_seen(l, c), cnt = node_count(l, c);
          seen_sum += sc;
          count_sum += cnt;
          if (sc > 0) seen_acc += double(sc) * glm::dvec3(node_seen_mean(l, c));
          acc += double(cnt) * glm::dvec3(node_mean(l, c));
          normal_acc += double(cnt) * glm::dvec3(node_normal(l, c));
        }
        next.seen[node] = seen_sum;
        next.count[node] = count_sum;
        next.seen_mean[node] = seen_sum > 0 ? glm::vec3(seen_acc / double(seen_sum)) : glm::vec3(0.f);
        next.mean[node] = glm::vec3(acc / double(count_sum));
        const double len = glm::length(normal_acc);
        next.normal[node] = len > 1e-6 * count_sum ? glm::vec3(normal_acc / len) : glm::vec3(0.f);
      }
    });
    // Clusters are neighbours when texels of theirs are: per cluster, its children's
    // neighbours' clusters, each once. Chunks of clusters in parallel, joined in order.
    struct Chunk {
      std::vector<uint32_t> count, neighbours;
    };
    std::vector<Chunk> chunks((clusters + kBuildGrain - 1) / kBuildGrain);
    parallel_for(clusters, kBuildGrain, [&](size_t begin, size_t end) {
      Chunk& out = chunks[begin / kBuildGrain];
      std::vector<uint32_t> row;
      for (size_t c = begin; c < end; ++c) {
        row.clear();
        for (uint32_t m = next.first_child[c]; m < next.first_child[c + 1]; ++m)
          for_each_neighbour(l, next.children[m], [&](uint32_t j) {
            const uint32_t b = levels[l].parent[j];
            if (b != uint32_t(c)) row.push_back(b);
          });
        std::sort(row.begin(), row.end());
        row.erase(std::unique(row.begin(), row.end()), row.end());
        out.count.push_back(uint32_t(row.size()));
        out.neighbours.insert(out.neighbours.end(), row.begin(), row.end());
      }
    });
    next.first_neighbour.assign(1, 0);
    for (const Chunk& chunk : chunks) {
      for (uint32_t n : chunk.count) next.first_neighbour.push_back(next.first_neighbour.back() + n);
      next.neighbours.insert(next.neighbours.end(), chunk.neighbours.begin(), chunk.neighbours.end());
    }
    const bool top = clusters == active_components;  // every component is one cluster
    levels.push_back(std::move(next));
    MACHTEX_CHECK_LT(levels.size(), size_t(64));
    if (top) break;
  }
  const size_t top = levels.size() - 1;
  levels[top].parent.assign(levels[top].size(), kNone);
  for (uint32_t i = 0; i < levels[top].size(); ++i) MACHTEX_CHECK_GT(levels[top].seen[i], 0u);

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
  auto nearest_candidates = [&](const glm::vec3& target, size_t level, double cutoff, int cap, RowScratch* r) {
    r->ranked.clear();
    for (size_t m = 0; m < r->candidates.size(); ++m) {
      const uint32_t c = r->candidates[m];
      const double d = glm::length(glm::dvec3(node_value_position(level, c)) - glm::dvec3(target));
      if (m == 0 || d <= cutoff) r->ranked.push_back({m == 0 ? -1.0 : d, c});
    }
    std::sort(r->ranked.begin(), r->ranked.end());
    size_t kept = 0;
    r->positions.clear();
    for (size_t m = 0; m < r->ranked.size() && kept < size_t(cap); ++m) {
      const uint32_t c = r->ranked[m].second;
      if (m > 0 && (c == r->ranked[0].second || c == r->ranked[m - 1].second)) continue;
      r->candidates[kept++] = c;
      r->positions.push_back(node_value_position(level, c));
    }
    return kept;
  };

  // Rows of every node with no seen texel, level by level (they are all read: a hole at level 0,
  // a cluster of holes above, read by its children's push rows and its neighbours' smoothing):
  // push, a convex combination of its parent and the parent's neighbours; then, for the nodes
  // within smoothing_passes neighbours of a seen one (the band where the data enter at this
  // scale; a hole region narrower than twice that is smoothed whole), Jacobi passes over their
  // neighbours of the same level. The band's nodes come first, so both stages write consecutive
  // slots. Rows are built in parallel chunks joined in order.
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
  std::vector<RowSet> push(levels.size()), smooth(levels.size());
  std::vector<uint32_t> hops, frontier, next_frontier, order;
  for (size_t l = 0; l < top; ++l) {
    const size_t count = l == 0 ? records : levels[l].size();
    const double cell = spacing * std::ldexp(1.0, int(l));  // this level's cube, metres
    // Hops from the nearest seen node, breadth first over the unseen ones, up to the band.
    const uint32_t band = uint32_t(smoothing_passes_);
    hops.assign(count, kNone);
    frontier.clear();
    for (uint32_t i = 0; i < count; ++i)
      if ((l > 0 || active[i]) && node_seen(l, i) > 0) {
        hops[i] = 0;
        frontier.push_back(i);
      }
    for (uint32_t h = 1; h <= band && !frontier.empty(); ++h) {
      next_frontier.clear();
      for (uint32_t i : frontier)
        for_each_neighbour(l, i, [&](uint32_t q) {
          if (hops[q] == kNone) {
            hops[q] = h;
            next_frontier.push_back(q);
          }
        });
      frontier.swap(next_frontier);
    }
    order.clear();
    for (int pass = 0; pass < 2; ++pass)
      for (uint32_t i = 0; i < count; ++i)
        if ((l > 0 || active[i]) && node_seen(l, i) == 0 && (hops[i] != kNone) == (pass == 0)) order.push_back(i);
    std::vector<std::pair<RowSet, RowSet>> chunks((order.size() + kBuildGrain - 1) / kBuildGrain);
    parallel_for(order.size(), kBuildGrain, [&](size_t begin, size_t end) {
      RowSet& push_rows = chunks[begin / kBuildGrain].first;
      RowSet& smooth_rows = chunks[begin / kBuildGrain].second;
      RowScratch r;
      for (size_t n = begin; n < end; ++n) {
        const uint32_t i = order[n];
        const glm::vec3 x = node_mean(l, i), normal = node_normal(l, i);
        const uint32_t p = levels[l].parent[i];
        r.candidates.assign(1, p);
        for_each_neighbour(l + 1, p, [&](uint32_t q) { r.candidates.push_back(q); });
        size_t kept = nearest_candidates(x, l + 1, kPushCutoff * 2 * cell, kMaxPushTaps, &r);
        r.weights.resize(kept);
        row_weights(x, normal, r.positions.data(), int(kept), kPushSigma * 2 * cell, 2 * cell, r.weights.data());
        push_rows.add(i, r, kept);
        if (hops[i] == kNone) continue;
        r.candidates.clear();
        for_each_neighbour(l, i, [&](uint32_t q) { r.candidates.push_back(q); });
        kept = nearest_candidates(x, l, kSmoothCutoff * cell, kMaxTaps, &r);
        r.weights.resize(kept);
        row_weights(x, normal, r.positions.data(), int(kept), kSmoothSigma * cell, cell, r.weights.data());
        smooth_rows.add(i, r, kept);
      }
    });
    for (const auto& chunk : chunks) {
      push[l].append(chunk.first);
      smooth[l].append(chunk.second);
    }
    push[l].close();
    smooth[l].close();
  }
  // need[l][i]: node i of level l (with seen texels) is read by some row, so it needs a pull row.
  std::vector<std::vector<uint8_t>> need(levels.size());
  need[0].assign(records, 0);
  for (size_t l = 1; l < levels.size(); ++l) need[l].assign(levels[l].size(), 0);
  for (size_t l = 0; l < top; ++l) {
    for (const NodeTap& t : push[l].taps) need[l + 1][t.node] = 1;
    for (const NodeTap& t : smooth[l].taps) need[l][t.node] = 1;
  }
  MACHTEX_CHECK_EQ(push[0].node.size(), holes.size());

  // Pull rows from the top down: every needed cluster with seen texels averages its seen children.
  std::vector<RowSet> pull(levels.size());
  for (size_t l = top; l >= 1; --l) {
    const Level& lv = levels[l];
    for (uint32_t i = 0; i < lv.size(); ++i) {
      if (!need[l][i] || lv.seen[i] == 0) continue;
      RowSet& rows = pull[l];
      rows.node.push_back(i);
      rows.first_tap.push_back(uint32_t(rows.taps.size()));
      for (uint32_t c = lv.first_child[i]; c < lv.first_child[i + 1]; ++c) {
        const uint32_t child = lv.children[c];
        const uint32_t sc = node_seen(l - 1, child);
        if (sc == 0) continue;
        rows.taps.push_back({child, float(double(sc) / double(lv.seen[i]))});
        need[l - 1][child] = 1;
      }
    }
    pull[l].first_tap.push_back(uint32_t(pull[l].taps.size()));
  }

  // Slots in execution order: gathered seen texels, pull levels 1..top, then from level top-1
  // down to 0 the push (new slots; the holes' last, contiguous) and the smoothing passes (over
  // the same slots).
  std::vector<std::vector<uint32_t>> slot(levels.size());
  slot[0].assign(records, kNone);
  for (size_t l = 1; l < levels.size(); ++l) slot[l].assign(levels[l].size(), kNone);
  for (uint32_t k = 0; k < records; ++k)
    if (need[0][k] && seen(k)) {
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
