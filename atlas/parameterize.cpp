// Chart parameterisation.
//
// Per chart: an orthographic projection onto the plane of the chart's average normal when every
// triangle lies within a few degrees of it (distortion <= 1/cos of that angle); otherwise least
// squares conformal maps (Levy, Petitjean, Ray and Maillot, "Least squares conformal maps for
// automatic texture atlas generation", SIGGRAPH 2002) with two pinned vertices far apart, solved
// as sparse normal equations by a simplicial LDL^T factorisation. Every chart is then rescaled so
// its uv area equals its surface area (consistent texel density across charts), turned so its
// principal axis lies along s, and checked on its final float coordinates: no triangle with
// non-positive signed area, no two triangles overlapping in their interiors (exact orientation
// predicates, the separating-axis criterion, a uniform grid to find candidate pairs), and, for
// conformal charts, area-weighted distortion and density spread within the options' limits. A
// chart that fails is split in two by growing regions from two far-apart seeds (Dijkstra over
// triangle adjacency, two sources) and each half redone, down to single triangles, which are laid
// out isometrically and always pass.

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "atlas/charts.h"
#include "atlas/detail/orient2d.h"

namespace machtex {

namespace {

constexpr uint32_t kNone = UINT32_MAX;
// Pieces larger than this are split before solving: a direct factorisation of hundreds of
// thousands of unknowns costs more than it buys (such a chart would fail the limits anyway).
constexpr size_t kMaxSolveTriangles = 200000;

struct Context {
  const CleanMesh& mesh;
  const ParameterizeOptions& options;
  std::vector<glm::dvec3> normal;  // unit, per triangle
  std::vector<double> area;        // per triangle, m^2
  double cos_orthographic = 1;
};

// Totals over charts, combined in chart order.
struct Tally {
  size_t orthographic = 0, conformal = 0, splits = 0, single = 0;
  double weight = 0, distortion = 0, log_density = 0, log_density_sq = 0;
  void add(const Tally& o) {
    orthographic += o.orthographic;
    conformal += o.conformal;
    splits += o.splits;
    single += o.single;
    weight += o.weight;
    distortion += o.distortion;
    log_density += o.log_density;
    log_density_sq += o.log_density_sq;
  }
};

// A connected set of triangles with local vertex numbering and triangle adjacency.
struct Piece {
  std::vector<uint32_t> triangles;     // sorted, CleanMesh ids
  std::vector<uint32_t> vertices;      // sorted welded ids
  std::vector<uint32_t> corner;        // 3 per triangle: index into `vertices`
  std::vector<uint32_t> adj_offsets;   // triangle adjacency inside the piece (local indices)
  std::vector<uint32_t> adj;
};

void build_adjacency(const Context& ctx, Piece* p) {
  const size_t m = p->triangles.size();
  p->adj_offsets.assign(m + 1, 0);
  p->adj.clear();
  for (size_t i = 0; i < m; ++i) {
    const uint32_t t = p->triangles[i];
    for (uint32_t e = ctx.mesh.edge_offsets[3 * t]; e < ctx.mesh.edge_offsets[3 * t + 3]; ++e) {
      const uint32_t u = ctx.mesh.edge_neighbours[e];
      const auto it = std::lower_bound(p->triangles.begin(), p->triangles.end(), u);
      if (it != p->triangles.end() && *it == u) p->adj.push_back(uint32_t(it - p->triangles.begin()));
    }
    p->adj_offsets[i + 1] = uint32_t(p->adj.size());
  }
}

void build_vertices(const Context& ctx, Piece* p) {
  const std::vector<uint32_t>& idx = ctx.mesh.mesh.indices;
  p->vertices.clear();
  for (uint32_t t : p->triangles)
    for (int k = 0; k < 3; ++k) p->vertices.push_back(idx[3 * size_t(t) + k]);
  std::sort(p->vertices.begin(), p->vertices.end());
  p->vertices.erase(std::unique(p->vertices.begin(), p->vertices.end()), p->vertices.end());
  p->corner.resize(3 * p->triangles.size());
  for (size_t i = 0; i < p->triangles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      p->corner[3 * i + k] = uint32_t(
          std::lower_bound(p->vertices.begin(), p->vertices.end(), idx[3 * size_t(p->triangles[i]) + k]) -
          p->vertices.begin());
}

// Connected components of the piece's adjacency, as sorted triangle lists (in order of their
// smallest triangle).
std::vector<std::vector<uint32_t>> components(const Piece& p) {
  const size_t m = p.triangles.size();
  std::vector<uint32_t> label(m, kNone);
  std::vector<std::vector<uint32_t>> out;
  std::vector<uint32_t> stack;
  for (size_t s = 0; s < m; ++s) {
    if (label[s] != kNone) continue;
    const uint32_t c = uint32_t(out.size());
    out.emplace_back();
    label[s] = c;
    stack.push_back(uint32_t(s));
    while (!stack.empty()) {
      const uint32_t i = stack.back();
      stack.pop_back();
      out[c].push_back(p.triangles[i]);
      for (uint32_t a = p.adj_offsets[i]; a < p.adj_offsets[i + 1]; ++a)
        if (label[p.adj[a]] == kNone) {
          label[p.adj[a]] = c;
          stack.push_back(p.adj[a]);
        }
    }
    std::sort(out[c].begin(), out[c].end());
  }
  return out;
}

glm::dvec3 centroid(const Context& ctx, uint32_t t) {
  return (glm::dvec3(ctx.mesh.mesh.vertex(t, 0)) + glm::dvec3(ctx.mesh.mesh.vertex(t, 1)) +
          glm::dvec3(ctx.mesh.mesh.vertex(t, 2))) / 3.0;
}

// Dijkstra over the piece's adjacency (centroid distances) from one or two sources. With two,
// `label` receives which source each triangle is closer to; regions grown this way are
// connected (each triangle joins the region of its shortest-path parent).
std::vector<double> dijkstra(const Piece& p, const std::vector<glm::dvec3>& c,
                             const std::vector<uint32_t>& sources, std::vector<uint8_t>* label) {
  const size_t m = p.triangles.size();
  std::vector<double> dist(m, std::numeric_limits<double>::infinity());
  if (label) label->assign(m, 0);
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (size_t s = 0; s < sources.size(); ++s) {
    dist[sources[s]] = 0;
    if (label) (*label)[sources[s]] = uint8_t(s);
    heap.push({0.0, sources[s]});
  }
  while (!heap.empty()) {
    const auto [d, i] = heap.top();
    heap.pop();
    if (d > dist[i]) continue;
    for (uint32_t a = p.adj_offsets[i]; a < p.adj_offsets[i + 1]; ++a) {
      const uint32_t j = p.adj[a];
      const double nd = d + glm::length(c[i] - c[j]);
      if (nd < dist[j]) {
        dist[j] = nd;
        if (label) (*label)[j] = (*label)[i];
        heap.push({nd, j});
      }
    }
  }
  return dist;
}

// Splits a connected piece into two connected halves grown from two far-apart triangles.
void split_in_two(const Context& ctx, const Piece& p, std::vector<uint32_t>* a, std::vector<uint32_t>* b) {
  const size_t m = p.triangles.size();
  std::vector<glm::dvec3> c(m);
  for (size_t i = 0; i < m; ++i) c[i] = centroid(ctx, p.triangles[i]);
  auto farthest = [&](const std::vector<double>& dist, uint32_t exclude) {
    uint32_t best = exclude == 0 ? 1 : 0;
    for (uint32_t i = 0; i < m; ++i)
      if (i != exclude && std::isfinite(dist[i]) && dist[i] > dist[best]) best = i;
    return best;
  };
  const uint32_t s1 = farthest(dijkstra(p, c, {0}, nullptr), kNone);
  const uint32_t s2 = farthest(dijkstra(p, c, {s1}, nullptr), s1);
  std::vector<uint8_t> label;
  dijkstra(p, c, {s1, s2}, &label);
  a->clear();
  b->clear();
  for (size_t i = 0; i < m; ++i) (label[i] ? b : a)->push_back(p.triangles[i]);
}

// ---------------------------------------------------------------------------------------------
// Layouts (double precision, per local vertex)

bool orthographic(const Context& ctx, const Piece& p, std::vector<glm::dvec2>* uv, bool* planar) {
  glm::dvec3 n(0);
  for (uint32_t t : p.triangles) n += ctx.normal[t] * ctx.area[t];
  const double l = glm::length(n);
  if (!(l > 0)) return false;
  n /= l;
  *planar = true;
  for (uint32_t t : p.triangles)
    if (glm::dot(ctx.normal[t], n) < ctx.cos_orthographic) {
      *planar = false;
      return false;
    }
  const glm::dvec3 helper = std::abs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(helper, n)), v = glm::cross(n, u);  // u x v = n
  uv->resize(p.vertices.size());
  for (size_t i = 0; i < p.vertices.size(); ++i) {
    const glm::dvec3 q(ctx.mesh.mesh.positions[p.vertices[i]]);
    (*uv)[i] = {glm::dot(q, u), glm::dot(q, v)};
  }
  return true;
}

// LSCM: per triangle with corners z_j in its own orthonormal frame, the conformality residual
// sum_j W_j U_j / sqrt(2 A) with W_j = z_{j+2} - z_{j+1} (complex), U_j = u_j + i v_j, split
// into real and imaginary rows; the identity map (and every similarity) has zero residual, and
// holomorphic (orientation-preserving) maps are the ones favoured. Two vertices are pinned.
bool lscm(const Context& ctx, const Piece& p, std::vector<glm::dvec2>* uv) {
  const size_t n = p.vertices.size();
  if (n < 3) return false;
  const std::vector<glm::vec3>& pos = ctx.mesh.mesh.positions;
  glm::dvec3 mean(0);
  for (uint32_t v : p.vertices) mean += glm::dvec3(pos[v]);
  mean /= double(n);
  auto farthest_from = [&](const glm::dvec3& q) {
    size_t best = 0;
    double best_d = -1;
    for (size_t i = 0; i < n; ++i) {
      const double d = glm::length(glm::dvec3(pos[p.vertices[i]]) - q);
      if (d > best_d) best_d = d, best = i;
    }
    return best;
  };
  const size_t pin_a = farthest_from(mean);
  const size_t pin_b = farthest_from(glm::dvec3(pos[p.vertices[pin_a]]));
  if (pin_a == pin_b) return false;
  const double pin_distance = glm::length(glm::dvec3(pos[p.vertices[pin_b]]) - glm::dvec3(pos[p.vertices[pin_a]]));
  if (!(pin_distance > 0)) return false;
  // Unknowns: (u, v) of every free vertex, interleaved.
  std::vector<int> column(n);
  int free_count = 0;
  for (size_t i = 0; i < n; ++i) column[i] = (i == pin_a || i == pin_b) ? -1 : free_count++;
  const glm::dvec2 pinned_a(0, 0), pinned_b(pin_distance, 0);
  auto pinned = [&](size_t i) { return i == pin_a ? pinned_a : pinned_b; };

  const int dim = 2 * free_count;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(p.triangles.size() * 2 * 21);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dim);
  for (size_t i = 0; i < p.triangles.size(); ++i) {
    const uint32_t t = p.triangles[i];
    const glm::dvec3 p0(ctx.mesh.mesh.vertex(t, 0)), p1(ctx.mesh.mesh.vertex(t, 1)), p2(ctx.mesh.mesh.vertex(t, 2));
    const glm::dvec3 e = p1 - p0;
    const double l01 = glm::length(e);
    const glm::dvec3 x = e / l01, y = glm::cross(ctx.normal[t], x);
    const glm::dvec2 z[3] = {{0, 0}, {l01, 0}, {glm::dot(p2 - p0, x), glm::dot(p2 - p0, y)}};
    const double twice_area = l01 * z[2].y;
    if (!(twice_area > 0)) return false;
    const double s = 1.0 / std::sqrt(twice_area);
    double coeff[2][6];  // rows (re, im) x variables (u0, v0, u1, v1, u2, v2)
    for (int j = 0; j < 3; ++j) {
      const glm::dvec2 w = (z[(j + 2) % 3] - z[(j + 1) % 3]) * s;
      coeff[0][2 * j] = w.x;
      coeff[0][2 * j + 1] = -w.y;
      coeff[1][2 * j] = w.y;
      coeff[1][2 * j + 1] = w.x;
    }
    int var_column[6];
    double var_value[6];
    for (int j = 0; j < 3; ++j) {
      const size_t local = p.corner[3 * i + j];
      const int c = column[local];
      for (int d = 0; d < 2; ++d) {
        var_column[2 * j + d] = c < 0 ? -1 : 2 * c + d;
        var_value[2 * j + d] = c < 0 ? pinned(local)[d] : 0;
      }
    }
    for (int r = 0; r < 2; ++r)
      for (int a = 0; a < 6; ++a) {
        if (var_column[a] < 0) continue;
        for (int b = 0; b < 6; ++b) {
          const double v = coeff[r][a] * coeff[r][b];
          if (var_column[b] < 0) rhs[var_column[a]] -= v * var_value[b];
          else if (var_column[b] <= var_column[a]) triplets.emplace_back(var_column[a], var_column[b], v);
        }
      }
  }
  Eigen::SparseMatrix<double> normal_matrix(dim, dim);
  normal_matrix.setFromTriplets(triplets.begin(), triplets.end());
  triplets = {};
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver(normal_matrix);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd x = solver.solve(rhs);
  if (solver.info() != Eigen::Success) return false;
  uv->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const int c = column[i];
    (*uv)[i] = c < 0 ? pinned(i) : glm::dvec2(x[2 * c], x[2 * c + 1]);
    if (!std::isfinite((*uv)[i].x) || !std::isfinite((*uv)[i].y)) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Finishing and checking

// Singular values of the Jacobian of the map from the triangle (in its own plane) to uv.
// Returns false when the uv triangle is degenerate or flipped.
bool jacobian_singular_values(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2,
                              const glm::dvec2& q0, const glm::dvec2& q1, const glm::dvec2& q2,
                              double* s_max, double* s_min) {
  const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
  const double l1 = glm::length(e1);
  const glm::dvec3 x = e1 / l1;
  const glm::dvec3 nrm = glm::cross(e1, e2);
  const glm::dvec3 y = glm::normalize(glm::cross(nrm, x));
  const double x2 = l1, x3 = glm::dot(e2, x), y3 = glm::dot(e2, y);
  const glm::dvec2 d2 = q1 - q0, d3 = q2 - q0;
  // J [x2 x3; 0 y3] = [d2 d3]
  const double inv = 1.0 / (x2 * y3);
  const double a = d2.x * y3 * inv, b = (-d2.x * x3 + d3.x * x2) * inv;
  const double c = d2.y * y3 * inv, d = (-d2.y * x3 + d3.y * x2) * inv;
  const double det = a * d - b * c;
  const double e = (a + d) / 2, f = (a - d) / 2, g = (c + b) / 2, h = (c - b) / 2;
  const double q = std::sqrt(e * e + h * h), r = std::sqrt(f * f + g * g);
  *s_max = q + r;
  *s_min = std::abs(q - r);
  return det > 0 && *s_min > 0 && std::isfinite(*s_max);
}

// Interiors of two counter-clockwise, non-degenerate triangles intersect iff no edge of either
// has the whole other triangle on its outer closed side (separating axis theorem for convex
// polygons: the Minkowski difference's edges are parallel to the triangles' edges).
bool interiors_overlap(const glm::vec2* a, const glm::vec2* b) {
  auto separates = [](const glm::vec2* s, const glm::vec2* o) {
    for (int i = 0; i < 3; ++i) {
      const glm::vec2 &p = s[i], &q = s[(i + 1) % 3];
      bool all_outside = true;
      for (int j = 0; j < 3 && all_outside; ++j)
        all_outside = detail::orient2d_sign(p.x, p.y, q.x, q.y, o[j].x, o[j].y) <= 0;
      if (all_outside) return true;
    }
    return false;
  };
  return !separates(a, b) && !separates(b, a);
}

// True when some two triangles overlap in their interiors. `uv`: 3 per triangle, all CCW.
bool self_overlaps(const std::vector<glm::vec2>& uv) {
  const size_t m = uv.size() / 3;
  if (m < 2) return false;
  std::vector<glm::vec2> lo(m), hi(m);
  glm::vec2 box_lo(std::numeric_limits<float>::max()), box_hi(-std::numeric_limits<float>::max());
  double area = 0;
  for (size_t i = 0; i < m; ++i) {
    lo[i] = glm::min(uv[3 * i], glm::min(uv[3 * i + 1], uv[3 * i + 2]));
    hi[i] = glm::max(uv[3 * i], glm::max(uv[3 * i + 1], uv[3 * i + 2]));
    box_lo = glm::min(box_lo, lo[i]);
    box_hi = glm::max(box_hi, hi[i]);
    area += double(hi[i].x - lo[i].x) * double(hi[i].y - lo[i].y);
  }
  const double w = double(box_hi.x) - box_lo.x, h = double(box_hi.y) - box_lo.y;
  // Cells about the size of an average triangle's bounding box, at most ~2 m cells.
  double cell = std::sqrt(std::max(area / double(m), 1e-300));
  cell = std::max({cell, w / 4096.0, h / 4096.0, std::sqrt(w * h / (2.0 * m + 16))});
  if (!(cell > 0) || !std::isfinite(cell)) cell = 1;
  const int gx = std::max(1, std::min(4096, int(w / cell) + 1));
  const int gy = std::max(1, std::min(4096, int(h / cell) + 1));
  auto cell_x = [&](float v) { return std::clamp(int((double(v) - box_lo.x) / cell), 0, gx - 1); };
  auto cell_y = [&](float v) { return std::clamp(int((double(v) - box_lo.y) / cell), 0, gy - 1); };
  std::vector<uint32_t> start(size_t(gx) * gy + 1, 0);
  for (size_t i = 0; i < m; ++i)
    for (int y = cell_y(lo[i].y); y <= cell_y(hi[i].y); ++y)
      for (int x = cell_x(lo[i].x); x <= cell_x(hi[i].x); ++x) ++start[size_t(y) * gx + x + 1];
  for (size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  std::vector<uint32_t> items(start.back());
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < m; ++i)
    for (int y = cell_y(lo[i].y); y <= cell_y(hi[i].y); ++y)
      for (int x = cell_x(lo[i].x); x <= cell_x(hi[i].x); ++x) items[fill[size_t(y) * gx + x]++] = uint32_t(i);
  for (int y = 0; y < gy; ++y)
    for (int x = 0; x < gx; ++x) {
      const size_t c = size_t(y) * gx + x;
      for (uint32_t a = start[c]; a < start[c + 1]; ++a)
        for (uint32_t b = a + 1; b < start[c + 1]; ++b) {
          const uint32_t i = items[a], j = items[b];
          // Bounding boxes that only touch cannot hold overlapping interiors.
          if (lo[i].x >= hi[j].x || lo[j].x >= hi[i].x || lo[i].y >= hi[j].y || lo[j].y >= hi[i].y) continue;
          // Test each pair once: in the cell holding the low corner of the boxes' intersection.
          if (cell_x(std::max(lo[i].x, lo[j].x)) != x || cell_y(std::max(lo[i].y, lo[j].y)) != y) continue;
          if (interiors_overlap(&uv[3 * i], &uv[3 * j])) return true;
        }
    }
  return false;
}

// Scales (uv area = surface area), turns (principal axis along s), moves (box at the origin),
// converts to float, validates. Fills `chart` and `tally` on success.
bool finish(const Context& ctx, const Piece& p, std::vector<glm::dvec2> uv, bool conformal, Chart* chart,
            Tally* tally) {
  const size_t m = p.triangles.size();
  double uv_area = 0, surface_area = 0;
  for (size_t i = 0; i < m; ++i) {
    const glm::dvec2 a = uv[p.corner[3 * i]], b = uv[p.corner[3 * i + 1]], c = uv[p.corner[3 * i + 2]];
    uv_area += 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
    surface_area += ctx.area[p.triangles[i]];
  }
  if (!(uv_area > 0) || !(surface_area > 0)) return false;
  const double scale = std::sqrt(surface_area / uv_area);
  glm::dvec2 mean(0);
  for (const glm::dvec2& q : uv) mean += q;
  mean /= double(uv.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const glm::dvec2& q : uv) {
    const glm::dvec2 d = q - mean;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  const double ca = std::cos(angle) * scale, sa = std::sin(angle) * scale;
  glm::dvec2 lo(std::numeric_limits<double>::max());
  for (glm::dvec2& q : uv) {
    const glm::dvec2 d = q - mean;
    q = {ca * d.x + sa * d.y, -sa * d.x + ca * d.y};
    lo = glm::min(lo, q);
  }
  chart->triangles = p.triangles;
  chart->uv.resize(3 * m);
  chart->conformal = conformal;
  for (size_t i = 0; i < m; ++i)
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2 q = uv[p.corner[3 * i + k]] - lo;
      chart->uv[3 * i + k] = glm::vec2(float(q.x), float(q.y));
      if (!std::isfinite(chart->uv[3 * i + k].x) || !std::isfinite(chart->uv[3 * i + k].y)) return false;
    }
  // Flips, exactly on the float coordinates; then quality, then overlaps (the costliest).
  Tally t;
  for (size_t i = 0; i < m; ++i) {
    const glm::vec2* q = &chart->uv[3 * i];
    if (detail::orient2d_sign(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y) <= 0) return false;
    const uint32_t tri = p.triangles[i];
    double s_max = 0, s_min = 0;
    if (!jacobian_singular_values(glm::dvec3(ctx.mesh.mesh.vertex(tri, 0)), glm::dvec3(ctx.mesh.mesh.vertex(tri, 1)),
                                  glm::dvec3(ctx.mesh.mesh.vertex(tri, 2)), glm::dvec2(q[0]), glm::dvec2(q[1]),
                                  glm::dvec2(q[2]), &s_max, &s_min))
      return false;
    const double w = ctx.area[tri];
    const double log_density = 0.5 * std::log(s_max * s_min);
    t.weight += w;
    t.distortion += w * (s_max / s_min);
    t.log_density += w * log_density;
    t.log_density_sq += w * log_density * log_density;
  }
  if (conformal) {
    const double distortion = t.distortion / t.weight;
    const double mean_log = t.log_density / t.weight;
    const double spread = std::sqrt(std::max(0.0, t.log_density_sq / t.weight - mean_log * mean_log));
    if (ctx.options.max_chart_distortion > 0 && distortion > ctx.options.max_chart_distortion) return false;
    if (ctx.options.max_chart_density_spread > 0 && spread > ctx.options.max_chart_density_spread) return false;
  }
  if (self_overlaps(chart->uv)) return false;
  (conformal ? t.conformal : t.orthographic) = 1;
  tally->add(t);
  return true;
}

// One triangle, isometrically: its longest edge along s from the origin, the opposite corner
// above it, so the signed area is positive in float as well (cross = length * height > 0).
Chart single_triangle(const Context& ctx, uint32_t t, Tally* tally) {
  const glm::dvec3 p[3] = {glm::dvec3(ctx.mesh.mesh.vertex(t, 0)), glm::dvec3(ctx.mesh.mesh.vertex(t, 1)),
                           glm::dvec3(ctx.mesh.mesh.vertex(t, 2))};
  int k = 0;
  double longest = -1;
  for (int j = 0; j < 3; ++j) {
    const double l = glm::length(p[(j + 1) % 3] - p[j]);
    if (l > longest) longest = l, k = j;
  }
  const glm::dvec3 a = p[k], b = p[(k + 1) % 3], c = p[(k + 2) % 3];
  const glm::dvec3 x = (b - a) / longest;
  const double cx = glm::dot(c - a, x);
  const double cy = glm::length(glm::cross(b - a, c - a)) / longest;
  Chart chart;
  chart.triangles = {t};
  chart.uv.resize(3);
  // Shift so the box starts at 0 (cx may be negative only by rounding).
  const double shift = std::min(0.0, cx);
  chart.uv[k] = glm::vec2(float(-shift), 0.f);
  chart.uv[(k + 1) % 3] = glm::vec2(float(longest - shift), 0.f);
  chart.uv[(k + 2) % 3] = glm::vec2(float(cx - shift), float(cy));
  chart.conformal = false;
  Tally s;
  s.orthographic = 1;
  s.single = 1;
  s.weight = ctx.area[t];
  s.distortion = ctx.area[t];  // isometric
  tally->add(s);
  return chart;
}

void parameterize_chart(const Context& ctx, std::vector<uint32_t> triangles, std::vector<Chart>* out,
                        Tally* tally) {
  // Pieces are processed depth-first, first half first, so the output order is fixed.
  std::vector<std::vector<uint32_t>> work;
  work.push_back(std::move(triangles));
  Piece p;
  std::vector<glm::dvec2> uv;
  while (!work.empty()) {
    p.triangles = std::move(work.back());
    work.pop_back();
    if (p.triangles.empty()) continue;
    if (p.triangles.size() == 1) {
      out->push_back(single_triangle(ctx, p.triangles[0], tally));
      continue;
    }
    build_adjacency(ctx, &p);
    std::vector<std::vector<uint32_t>> parts = components(p);
    if (parts.size() > 1) {
      for (size_t i = parts.size(); i-- > 0;) work.push_back(std::move(parts[i]));
      continue;
    }
    build_vertices(ctx, &p);
    Chart chart;
    bool planar = false;
    if (orthographic(ctx, p, &uv, &planar) && finish(ctx, p, uv, false, &chart, tally)) {
      out->push_back(std::move(chart));
      continue;
    }
    if (p.triangles.size() <= kMaxSolveTriangles && lscm(ctx, p, &uv) && finish(ctx, p, uv, true, &chart, tally)) {
      out->push_back(std::move(chart));
      continue;
    }
    std::vector<uint32_t> a, b;
    split_in_two(ctx, p, &a, &b);
    ++tally->splits;
    work.push_back(std::move(b));
    work.push_back(std::move(a));
  }
}

}  // namespace

Result<std::vector<Chart>> parameterize_charts(const CleanMesh& mesh,
                                               const std::vector<uint32_t>& chart_of_triangle,
                                               uint32_t chart_count,
                                               const ParameterizeOptions& options,
                                               ParameterizeReport* report) {
  const size_t n = mesh.mesh.triangle_count();
  if (chart_of_triangle.size() != n)
    return Status::error("parameterize: " + std::to_string(chart_of_triangle.size()) +
                         " chart ids for " + std::to_string(n) + " triangles");
  if (mesh.edge_offsets.size() != 3 * n + 1)
    return Status::error("parameterize: the mesh has no edge adjacency (use clean_mesh)");
  for (uint32_t c : chart_of_triangle)
    if (c >= chart_count)
      return Status::error("parameterize: chart id " + std::to_string(c) + " is not below the chart count " +
                           std::to_string(chart_count));
  try {
    Context ctx{mesh, options, {}, {}, 1};
    ctx.normal.resize(n);
    ctx.area.resize(n);
    for (size_t t = 0; t < n; ++t) {
      const glm::dvec3 a(mesh.mesh.vertex(t, 0)), b(mesh.mesh.vertex(t, 1)), c(mesh.mesh.vertex(t, 2));
      const glm::dvec3 cr = glm::cross(b - a, c - a);
      const double l = glm::length(cr);
      ctx.area[t] = 0.5 * l;
      ctx.normal[t] = l > 0 ? cr / l : glm::dvec3(0, 0, 1);
      if (!(l > 0)) return Status::error("parameterize: triangle " + std::to_string(t) + " has no area");
    }
    ctx.cos_orthographic = std::cos(std::clamp(double(options.orthographic_max_deviation), 0.0, 89.0) * M_PI / 180.0);

    // Triangles per chart (counting sort keeps them ascending).
    std::vector<uint32_t> offset(size_t(chart_count) + 1, 0);
    for (uint32_t c : chart_of_triangle) ++offset[c + 1];
    for (size_t c = 0; c < chart_count; ++c) offset[c + 1] += offset[c];
    std::vector<uint32_t> by_chart(n);
    {
      std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
      for (uint32_t t = 0; t < n; ++t) by_chart[fill[chart_of_triangle[t]]++] = t;
    }
    // Largest charts first, so the long ones do not finish last on one thread.
    std::vector<uint32_t> order(chart_count);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return offset[a + 1] - offset[a] > offset[b + 1] - offset[b]; });
    std::vector<std::vector<Chart>> results(chart_count);
    std::vector<Tally> tallies(chart_count);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, chart_count, 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const uint32_t c = order[i];
        std::vector<uint32_t> tris(by_chart.begin() + offset[c], by_chart.begin() + offset[c + 1]);
        parameterize_chart(ctx, std::move(tris), &results[c], &tallies[c]);
      }
    });
    std::vector<Chart> charts;
    Tally total;
    for (uint32_t c = 0; c < chart_count; ++c) {
      total.add(tallies[c]);
      for (Chart& chart : results[c]) charts.push_back(std::move(chart));
    }
    if (report) {
      report->charts = charts.size();
      report->orthographic = total.orthographic;
      report->conformal = total.conformal;
      report->splits = total.splits;
      report->single_triangle = total.single;
      if (total.weight > 0) {
        report->conformal_distortion = total.distortion / total.weight;
        const double mean_log = total.log_density / total.weight;
        report->density_spread = std::sqrt(std::max(0.0, total.log_density_sq / total.weight - mean_log * mean_log));
      }
    }
    return charts;
  } catch (const std::exception& e) {
    return Status::error(std::string("parameterize: ") + e.what());
  }
}

}  // namespace machtex
