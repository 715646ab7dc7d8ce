// Chart segmentation by greedy chart growing, the approach of xatlas and of Sander et
// al., "Texture mapping progressive meshes" (SIGGRAPH 2001), with the cost terms of D-Charts
// (Julius, Kraevoy and Sheffer, "D-Charts: quasi-developable mesh segmentation", Eurographics
// 2005) in xatlas's form:
//   normal deviation   1 - n_t . N_chart                       (planar charts)
//   roundness          1 - (P^2/A)_before / (P^2/A)_after      (compact charts)
//   straightness       min(0, (l_out - l_in) / (l_out + l_in)) (fills notches, straight borders)
// A chart grows from its seed through a priority queue of candidate neighbours, cheapest first,
// costs re-evaluated lazily when popped, until no candidate is cheap enough or within the normal
// cone. The next seed is taken from the triangles the finished charts turned down, so charts tile
// the surface outward from the first ones instead of leaving slivers between far-apart seeds.
// Hard constraints keep every chart a consistently oriented manifold: no edge with three chart
// triangles, no duplicate faces, no edge traversed the same way by two chart triangles.
// Re-seeding rounds (max_iterations, default 3) move each seed to its chart's most interior
// triangle and regrow all charts at once from one queue, as D-Charts' Lloyd iterations do: the
// charts come out rounder and their borders straighter. Last, a majority filter over the labels
// smooths the borders (a triangle with more edges in a neighbouring chart moves there), and a
// chart enclosed by a single other chart is merged into it, so charts have no holes.

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>
#include <queue>
#include <vector>

#include "atlas/charts.h"

namespace machtex {

namespace {

constexpr uint32_t kNone = UINT32_MAX;
constexpr float kRejected = std::numeric_limits<float>::infinity();

struct ChartState {
  glm::dvec3 normal_sum{0};    // area-weighted
  glm::dvec3 centroid_sum{0};  // area-weighted
  double area = 0;
  double perimeter = 0;
  uint32_t triangles = 0;
};

struct Candidate {
  float cost;
  uint32_t triangle;
  uint32_t version;
  // std::priority_queue is a max-heap: "less" means costlier; ties by triangle, so the order is
  // fully determined.
  bool operator<(const Candidate& o) const {
    if (cost != o.cost) return cost > o.cost;
    return triangle > o.triangle;
  }
};

class Segmenter {
 public:
  Segmenter(const CleanMesh& mesh, const SegmentOptions& options)
      : mesh_(mesh), options_(options), n_(mesh.mesh.triangle_count()) {
    normal_.resize(n_);
    centroid_.resize(n_);
    area_.resize(n_);
    edge_length_.resize(3 * n_);
    for (size_t t = 0; t < n_; ++t) {
      const glm::dvec3 a(mesh.mesh.vertex(t, 0)), b(mesh.mesh.vertex(t, 1)), c(mesh.mesh.vertex(t, 2));
      const glm::dvec3 cr = glm::cross(b - a, c - a);
      const double l = glm::length(cr);
      area_[t] = 0.5 * l;
      normal_[t] = l > 0 ? glm::vec3(cr / l) : glm::vec3(0, 0, 1);
      centroid_[t] = (a + b + c) / 3.0;
      edge_length_[3 * t] = float(glm::length(b - a));
      edge_length_[3 * t + 1] = float(glm::length(c - b));
      edge_length_[3 * t + 2] = float(glm::length(a - c));
    }
    const float deviation = std::clamp(options.max_normal_deviation, 0.f, 89.f);
    cos_max_ = std::cos(double(deviation) * M_PI / 180.0);
    cos_compact_ = std::cos(kCompactnessAngle * M_PI / 180.0);
    cos_island_ = std::cos(std::min(89.0, 2.0 * double(deviation)) * M_PI / 180.0);
    cos_relaxed_ = std::cos(std::min(89.0, 1.5 * double(deviation)) * M_PI / 180.0);
    smooth_normals();
    chart_of_.assign(n_, kNone);
    version_.assign(n_, 0);
  }

  // Scanned and noisy surfaces have per-triangle normals that scatter by several degrees around
  // the surface's: charts grown on raw normals get ragged borders and holes wherever a
  // triangle's noise crosses the cone. Growth reads normals averaged with the edge neighbours that
  // lie within the cone (a bilateral filter, so creases stay sharp), twice.
  void smooth_normals() {
    std::vector<glm::vec3> next(n_);
    for (int pass = 0; pass < 2; ++pass) {
      for (uint32_t t = 0; t < n_; ++t) {
        glm::dvec3 sum = glm::dvec3(normal_[t]) * area_[t];
        for (uint32_t i = mesh_.edge_offsets[3 * t]; i < mesh_.edge_offsets[3 * t + 3]; ++i) {
          const uint32_t u = mesh_.edge_neighbours[i];
          if (glm::dot(normal_[u], normal_[t]) >= cos_max_) sum += glm::dvec3(normal_[u]) * area_[u];
        }
        const double l = glm::length(sum);
        next[t] = l > 0 ? glm::vec3(sum / l) : normal_[t];
      }
      normal_.swap(next);
    }
  }

  std::vector<uint32_t> run(uint32_t* chart_count) {
    // First seeds of each connected piece: largest triangles first (planar faces of CAD-like
    // models are few and large), ties by index.
    std::vector<uint32_t> order(n_);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return area_[a] > area_[b]; });
    grow_all(order, {});
    for (int iteration = 1; iteration < options_.max_iterations; ++iteration) {
      std::vector<uint32_t> seeds = interior_seeds();
      std::fill(chart_of_.begin(), chart_of_.end(), kNone);
      charts_.clear();
      grow_all(order, seeds);
    }
    smooth_borders();
    merge_islands();
    // Renumber without the charts that the smoothing emptied, in order of creation.
    std::vector<uint32_t> renumber(charts_.size(), kNone);
    uint32_t count = 0;
    for (uint32_t c = 0; c < charts_.size(); ++c)
      if (charts_[c].triangles > 0) renumber[c] = count++;
    for (uint32_t& c : chart_of_) c = renumber[c];
    *chart_count = count;
    return chart_of_;
  }

 private:
  uint32_t neighbours_begin(uint32_t t, int k) const { return mesh_.edge_offsets[3 * t + k]; }
  uint32_t neighbours_end(uint32_t t, int k) const { return mesh_.edge_offsets[3 * t + k + 1]; }

  // True when triangle u traverses the welded edge (a -> b) in that direction.
  bool traverses(uint32_t u, uint32_t a, uint32_t b) const {
    const uint32_t* v = &mesh_.mesh.indices[3 * size_t(u)];
    return (v[0] == a && v[1] == b) || (v[1] == a && v[2] == b) || (v[2] == a && v[0] == b);
  }

  // Cost of adding triangle t to chart c, kRejected when a hard constraint forbids it. Also
  // returns the boundary change (l_out - l_in) for add().
  // Cone for evaluate(): the option's, relaxed (notches and holes), island merging, or none
  // (only to recompute the perimeter change when undoing).
  enum Cone { kStrict, kRelaxed, kIsland, kUnconstrained };

  float evaluate(uint32_t t, uint32_t c, double* perimeter_change = nullptr, Cone cone = kStrict) const {
    const ChartState& chart = charts_[c];
    const glm::dvec3 axis = glm::normalize(chart.normal_sum);
    const double d = glm::dot(glm::dvec3(normal_[t]), axis);
    const double cos_limit = cone == kStrict ? cos_max_ : cone == kRelaxed ? cos_relaxed_ : cone == kIsland ? cos_island_ : -2.0;
    if (!(d >= cos_limit)) return kRejected;
    if (cone == kUnconstrained) {
      double l_in = 0, l_out = 0;
      for (int k = 0; k < 3; ++k) {
        bool in_chart = false;
        for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i)
          in_chart |= chart_of_[mesh_.edge_neighbours[i]] == c;
        (in_chart ? l_in : l_out) += edge_length_[3 * t + k];
      }
      if (perimeter_change) *perimeter_change = l_out - l_in;
      return 0;
    }
    if (options_.max_chart_area > 0 && chart.area + area_[t] > options_.max_chart_area) return kRejected;
    if (options_.max_chart_triangles > 0 && chart.triangles + 1 > uint32_t(options_.max_chart_triangles))
      return kRejected;
    double l_in = 0, l_out = 0;
    uint32_t previous_neighbour = kNone;
    const uint32_t* v = &mesh_.mesh.indices[3 * size_t(t)];
    for (int k = 0; k < 3; ++k) {
      uint32_t in_chart = 0, neighbour = kNone;
      for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
        const uint32_t u = mesh_.edge_neighbours[i];
        if (chart_of_[u] != c) continue;
        ++in_chart;
        neighbour = u;
      }
      if (in_chart >= 2) return kRejected;  // the edge would carry three chart triangles
      if (in_chart == 1) {
        // A neighbour on two edges is a duplicate face; one crossing the edge in the same
        // direction is wound the other way (or folded onto t): either overlaps in any chart.
        if (neighbour == previous_neighbour && previous_neighbour != kNone) return kRejected;
        if (traverses(neighbour, v[k], v[(k + 1) % 3])) return kRejected;
        previous_neighbour = neighbour;
        l_in += edge_length_[3 * t + k];
      } else {
        l_out += edge_length_[3 * t + k];
      }
    }
    if (!(l_in > 0)) return kRejected;  // only edge-connected growth
    const double new_perimeter = chart.perimeter + l_out - l_in;
    const double new_area = chart.area + area_[t];
    double roundness = 0;
    if (chart.perimeter > 0 && chart.area > 0 && new_perimeter > 0 && new_area > 0) {
      const double before = chart.perimeter * chart.perimeter / chart.area;
      const double after = new_perimeter * new_perimeter / new_area;
      roundness = 1.0 - before / after;
    }
    const double straightness = std::min(0.0, (l_out - l_in) / (l_out + l_in));
    // D-Charts' compactness: pi d^2 / A, d the distance to the chart's centroid, 1 on the rim of
    // a round chart of the same area; only the excess over 1 costs, so it limits arms and
    // elongation rather than size. Flat triangles pay nothing (a long planar face is a fine
    // chart); the term grows in with the deviation up to kCompactnessAngle.
    const glm::dvec3 centre = chart.centroid_sum / chart.area;
    const double r2 = glm::dot(centroid_[t] - centre, centroid_[t] - centre);
    const double bend = std::min(1.0, (1.0 - d) / (1.0 - cos_compact_));
    const double compactness = bend * std::max(0.0, M_PI * r2 / new_area - 1.0);
    if (perimeter_change) *perimeter_change = l_out - l_in;
    return float(options_.normal_weight * (1.0 - d) + options_.roundness_weight * roundness +
                 options_.straightness_weight * straightness + options_.compactness_weight * compactness);
  }

  // Border smoothing, a majority filter over chart labels: a triangle with more edges in a
  // neighbouring chart than in its own moves there when the constraints allow (the normal cone
  // relaxed by half, since such a triangle fills a notch or a hole). A triangle with at most one
  // edge in its own chart is a leaf of it, so its chart stays edge-connected; single-triangle
  // charts wedged between others (left by the frontier seeding) are absorbed the same way.
  void smooth_borders() {
    for (int pass = 0; pass < kSmoothingPasses; ++pass) {
      size_t moved = 0;
      for (uint32_t t = 0; t < n_; ++t) {
        const uint32_t own = chart_of_[t];
        uint32_t edges_own = 0;
        uint32_t candidate[3], edges_in[3];
        int candidates = 0;
        for (int k = 0; k < 3; ++k) {
          bool in_own = false;
          uint32_t seen[kMaxEdgeFan];
          int seen_count = 0;
          for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
            const uint32_t c = chart_of_[mesh_.edge_neighbours[i]];
            if (c == own) {
              in_own = true;
              continue;
            }
            if (std::find(seen, seen + seen_count, c) != seen + seen_count) continue;
            seen[seen_count++] = c;
            int j = 0;
            while (j < candidates && candidate[j] != c) ++j;
            if (j == candidates) {
              if (candidates == 3) continue;
              candidate[candidates] = c;
              edges_in[candidates++] = 0;
            }
            ++edges_in[j];
          }
          edges_own += in_own;
        }
        if (edges_own > 1) continue;
        // The neighbour with most edges, ties to the lower chart id.
        int best = -1;
        for (int j = 0; j < candidates; ++j)
          if (edges_in[j] > edges_own && (best < 0 || edges_in[j] > edges_in[best] ||
                                          (edges_in[j] == edges_in[best] && candidate[j] < candidate[best])))
            best = j;
        if (best < 0 || (edges_own == 1 && edges_in[best] < 2)) continue;
        const uint32_t target = candidate[best];
        double change = 0;
        if (evaluate(t, target, &change, kRelaxed) == kRejected) continue;
        remove(t, own);
        add(t, target, change);
        ++moved;
      }
      if (moved == 0) break;
    }
  }

  // A chart enclosed by one other chart (all its edges shared with it, none on the mesh's
  // border) is a bump the cone turned away; left alone it leaves a hole in the enclosing chart
  // (wasted atlas space, a seam around it). It joins the enclosing chart when every triangle
  // passes the hard constraints with the cone widened to twice the limit; otherwise it stays.
  void merge_islands() {
    const size_t chart_total = charts_.size();
    std::vector<uint32_t> enclosing(chart_total, kNone);
    std::vector<uint8_t> excluded(chart_total, 0);
    for (uint32_t t = 0; t < n_; ++t) {
      const uint32_t x = chart_of_[t];
      for (int k = 0; k < 3; ++k) {
        if (neighbours_begin(t, k) == neighbours_end(t, k)) excluded[x] = 1;  // open edge
        for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
          const uint32_t c = chart_of_[mesh_.edge_neighbours[i]];
          if (c == x) continue;
          if (enclosing[x] == kNone) enclosing[x] = c;
          else if (enclosing[x] != c) excluded[x] = 1;
        }
      }
    }
    // Triangles per chart.
    std::vector<uint32_t> start(chart_total + 1, 0), members(n_);
    for (uint32_t t = 0; t < n_; ++t) ++start[chart_of_[t] + 1];
    for (size_t c = 0; c < chart_total; ++c) start[c + 1] += start[c];
    {
      std::vector<uint32_t> fill(start.begin(), start.end() - 1);
      for (uint32_t t = 0; t < n_; ++t) members[fill[chart_of_[t]]++] = t;
    }
    std::vector<uint32_t> queue, moved;
    for (uint32_t x = 0; x < chart_total; ++x) {
      const uint32_t b = enclosing[x];
      if (excluded[x] || b == kNone || excluded[b] == 2 || charts_[x].triangles == 0 ||
          charts_[x].area > charts_[b].area)
        continue;
      // Breadth-first from the enclosing chart inward, so every move is edge-connected.
      queue.clear();
      moved.clear();
      for (uint32_t i = start[x]; i < start[x + 1]; ++i) {
        const uint32_t t = members[i];
        for (uint32_t e = mesh_.edge_offsets[3 * t]; e < mesh_.edge_offsets[3 * t + 3]; ++e)
          if (chart_of_[mesh_.edge_neighbours[e]] == b) {
            queue.push_back(t);
            break;
          }
      }
      bool ok = true;
      for (size_t q = 0; q < queue.size() && ok; ++q) {
        const uint32_t t = queue[q];
        if (chart_of_[t] != x) continue;
        double change = 0;
        if (evaluate(t, b, &change, kIsland) == kRejected) {
          ok = false;
          break;
        }
        remove(t, x);
        add(t, b, change);
        moved.push_back(t);
        for (uint32_t e = mesh_.edge_offsets[3 * t]; e < mesh_.edge_offsets[3 * t + 3]; ++e)
          if (chart_of_[mesh_.edge_neighbours[e]] == x) queue.push_back(mesh_.edge_neighbours[e]);
      }
      if (ok && charts_[x].triangles == 0) {
        excluded[x] = 2;  // merged away; nothing may merge into it any more
        continue;
      }
      for (size_t i = moved.size(); i-- > 0;) {  // undo, latest first
        double change = 0;
        remove(moved[i], b);
        chart_of_[moved[i]] = kNone;
        evaluate(moved[i], x, &change, kUnconstrained);
        add(moved[i], x, change);
      }
    }
  }

  void remove(uint32_t t, uint32_t c) {
    ChartState& chart = charts_[c];
    double l_in = 0, l_out = 0;
    for (int k = 0; k < 3; ++k) {
      bool in_chart = false;
      for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i)
        in_chart |= mesh_.edge_neighbours[i] != t && chart_of_[mesh_.edge_neighbours[i]] == c;
      (in_chart ? l_in : l_out) += edge_length_[3 * t + k];
    }
    chart.normal_sum -= glm::dvec3(normal_[t]) * area_[t];
    chart.centroid_sum -= centroid_[t] * area_[t];
    chart.area -= area_[t];
    chart.perimeter += l_in - l_out;
    --chart.triangles;
    chart_of_[t] = kNone;
  }

  void add(uint32_t t, uint32_t c, double perimeter_change) {
    chart_of_[t] = c;
    ChartState& chart = charts_[c];
    chart.normal_sum += glm::dvec3(normal_[t]) * area_[t];
    chart.centroid_sum += centroid_[t] * area_[t];
    chart.area += area_[t];
    chart.perimeter += perimeter_change;
    ++chart.triangles;
  }

  uint32_t new_chart(uint32_t seed) {
    const uint32_t c = uint32_t(charts_.size());
    charts_.emplace_back();
    chart_of_[seed] = c;
    ChartState& chart = charts_.back();
    chart.normal_sum = glm::dvec3(normal_[seed]) * std::max(area_[seed], 1e-300);
    chart.centroid_sum = centroid_[seed] * area_[seed];
    chart.area = area_[seed];
    chart.perimeter = double(edge_length_[3 * seed]) + edge_length_[3 * seed + 1] + edge_length_[3 * seed + 2];
    chart.triangles = 1;
    return c;
  }

  void push_neighbours(uint32_t t, uint32_t c, std::priority_queue<Candidate>* heap) {
    for (int k = 0; k < 3; ++k)
      for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
        const uint32_t u = mesh_.edge_neighbours[i];
        if (chart_of_[u] != kNone) continue;
        const float cost = evaluate(u, c);
        if (cost == kRejected || cost > options_.max_cost) {
          frontier_.push_back(u);
          continue;
        }
        heap->push({cost, u, ++version_[u]});
      }
  }

  // Grows charts one after another. With `seeds`, all of those charts are grown together first
  // (one shared queue, each candidate tagged by the chart it would join), then the leftovers are
  // charted one by one as usual.
  void grow_all(const std::vector<uint32_t>& order, const std::vector<uint32_t>& seeds) {
    frontier_.clear();
    if (!seeds.empty()) grow_together(seeds);
    size_t next = 0;
    std::priority_queue<Candidate> heap;
    for (;;) {
      uint32_t seed = kNone;
      while (!frontier_.empty()) {
        const uint32_t t = frontier_.front();
        frontier_.pop_front();
        if (chart_of_[t] == kNone) {
          seed = t;
          break;
        }
      }
      if (seed == kNone) {
        while (next < order.size() && chart_of_[order[next]] != kNone) ++next;
        if (next == order.size()) break;
        seed = order[next];
      }
      const uint32_t c = new_chart(seed);
      push_neighbours(seed, c, &heap);
      while (!heap.empty()) {
        const Candidate e = heap.top();
        heap.pop();
        if (e.version != version_[e.triangle] || chart_of_[e.triangle] != kNone) continue;
        double change = 0;
        const float cost = evaluate(e.triangle, c, &change);
        if (cost == kRejected || cost > options_.max_cost) {
          frontier_.push_back(e.triangle);
          continue;
        }
        // Lazy re-evaluation: the chart changed since this cost was computed; when it got
        // noticeably worse and others may now be cheaper, queue it again at its new cost.
        if (cost > e.cost + kRequeueTolerance && !heap.empty() && cost > heap.top().cost) {
          heap.push({cost, e.triangle, ++version_[e.triangle]});
          continue;
        }
        add(e.triangle, c, change);
        push_neighbours(e.triangle, c, &heap);
      }
    }
  }

  // All seeded charts grow at once from one queue (D-Charts' region growing after re-seeding).
  void grow_together(const std::vector<uint32_t>& seeds) {
    struct Tagged {
      float cost;
      uint32_t triangle, chart, version;
      bool operator<(const Tagged& o) const {
        if (cost != o.cost) return cost > o.cost;
        if (triangle != o.triangle) return triangle > o.triangle;
        return chart > o.chart;
      }
    };
    std::priority_queue<Tagged> heap;
    auto push_around = [&](uint32_t t, uint32_t c) {
      for (int k = 0; k < 3; ++k)
        for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
          const uint32_t u = mesh_.edge_neighbours[i];
          if (chart_of_[u] != kNone) continue;
          const float cost = evaluate(u, c);
          if (cost == kRejected || cost > options_.max_cost) continue;
          heap.push({cost, u, c, charts_[c].triangles});
        }
    };
    for (uint32_t s : seeds)
      if (chart_of_[s] == kNone) new_chart(s);
    for (uint32_t c = 0; c < charts_.size(); ++c) push_around(seeds[c], c);
    while (!heap.empty()) {
      const Tagged e = heap.top();
      heap.pop();
      if (chart_of_[e.triangle] != kNone) continue;
      double change = 0;
      const float cost = evaluate(e.triangle, e.chart, &change);
      if (cost == kRejected || cost > options_.max_cost) continue;
      if (e.version != charts_[e.chart].triangles && cost > e.cost + kRequeueTolerance &&
          !heap.empty() && cost > heap.top().cost) {
        heap.push({cost, e.triangle, e.chart, charts_[e.chart].triangles});
        continue;
      }
      add(e.triangle, e.chart, change);
      push_around(e.triangle, e.chart);
    }
    for (uint32_t t = 0; t < n_; ++t)
      if (chart_of_[t] != kNone)
        for (int k = 0; k < 3; ++k)
          for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i)
            if (chart_of_[mesh_.edge_neighbours[i]] == kNone) frontier_.push_back(mesh_.edge_neighbours[i]);
  }

  // Per chart, the triangle farthest (in edge hops) from the chart's border: the next seed.
  std::vector<uint32_t> interior_seeds() const {
    std::vector<uint32_t> depth(n_, kNone);
    std::vector<uint32_t> queue;
    queue.reserve(n_);
    for (uint32_t t = 0; t < n_; ++t) {
      bool border = false;
      for (int k = 0; k < 3 && !border; ++k) {
        bool inside = false;
        for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i)
          inside |= chart_of_[mesh_.edge_neighbours[i]] == chart_of_[t];
        border = !inside;
      }
      if (border) {
        depth[t] = 0;
        queue.push_back(t);
      }
    }
    for (size_t q = 0; q < queue.size(); ++q) {
      const uint32_t t = queue[q];
      for (int k = 0; k < 3; ++k)
        for (uint32_t i = neighbours_begin(t, k); i < neighbours_end(t, k); ++i) {
          const uint32_t u = mesh_.edge_neighbours[i];
          if (depth[u] != kNone || chart_of_[u] != chart_of_[t]) continue;
          depth[u] = depth[t] + 1;
          queue.push_back(u);
        }
    }
    std::vector<uint32_t> seed(charts_.size(), kNone);
    for (uint32_t t = 0; t < n_; ++t) {
      uint32_t& s = seed[chart_of_[t]];
      if (s == kNone || depth[t] > depth[s]) s = t;
    }
    return seed;
  }

  static constexpr float kRequeueTolerance = 0.01f;
  static constexpr int kSmoothingPasses = 4;
  static constexpr double kCompactnessAngle = 10.0;  // degrees

  const CleanMesh& mesh_;
  const SegmentOptions& options_;
  const size_t n_;
  std::vector<glm::vec3> normal_;
  std::vector<glm::dvec3> centroid_;
  std::vector<double> area_;
  std::vector<float> edge_length_;
  double cos_max_ = 0, cos_relaxed_ = 0, cos_compact_ = 0, cos_island_ = 0;
  std::vector<uint32_t> chart_of_;
  std::vector<uint32_t> version_;
  std::vector<ChartState> charts_;
  std::deque<uint32_t> frontier_;
};

}  // namespace

std::vector<uint32_t> segment_charts(const CleanMesh& mesh, const SegmentOptions& options,
                                     uint32_t* chart_count) {
  uint32_t count = 0;
  std::vector<uint32_t> chart_of;
  if (mesh.mesh.triangle_count() > 0 && mesh.edge_offsets.size() == 3 * mesh.mesh.triangle_count() + 1) {
    Segmenter segmenter(mesh, options);
    chart_of = segmenter.run(&count);
  } else {
    // No adjacency (a CleanMesh not made by clean_mesh): every triangle its own chart.
    chart_of.resize(mesh.mesh.triangle_count());
    std::iota(chart_of.begin(), chart_of.end(), 0u);
    count = uint32_t(chart_of.size());
  }
  if (chart_count) *chart_count = count;
  return chart_of;
}

}  // namespace machtex
