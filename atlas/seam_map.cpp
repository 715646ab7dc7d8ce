// The seam map: crossing texels beyond every chart border, mapped across the border's 3D edge into
// the neighbouring chart (see seam_map.h).

#include "atlas/seam_map.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <numeric>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "runtime/detail/disjoint_sets.h"

namespace machtex {

namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
using Complex = std::complex<double>;

struct PositionKey {
  float x, y, z;
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash {
  size_t operator()(const PositionKey& k) const {
    uint32_t a, b, c;
    std::memcpy(&a, &k.x, 4);
    std::memcpy(&b, &k.y, 4);
    std::memcpy(&c, &k.z, 4);
    return (size_t(a) * 73856093u) ^ (size_t(b) * 19349663u) ^ (size_t(c) * 83492791u);
  }
};

struct Side {
  uint32_t triangle;
  uint8_t edge;  // edge k runs from corner k to corner k+1
};

// A border edge of a chart, in texel coordinates, with what lies across it.
struct BorderEdge {
  glm::dvec2 a0, a1;       // this chart's texel coordinates of the edge's endpoints
  glm::dvec2 opposite_a;   // the third corner of this side's triangle
  bool has_twin = false;
  uint32_t twin_chart = 0;
  glm::dvec2 b0, b1, opposite_b;  // the same endpoints in the twin's chart, its third corner
};

double cross2(const glm::dvec2& a, const glm::dvec2& b) { return a.x * b.y - a.y * b.x; }

double point_segment_distance2(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  double t = len2 > 0 ? glm::dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const glm::dvec2 d = a + t * ab - p;
  return glm::dot(d, d);
}

// Two uvs this close (per coordinate) count as the same: the corners of one chart that share a
// position carry equal uvs, up to float rounding.
constexpr float kSameUv = 1e-7f;
// A border edge shorter than this many texels (in either chart) has no direction to map a
// crossing by.
constexpr double kDegenerateEdge = 1e-9;
// Side of the cells, in texels, that a chart's border edges are bucketed in for the nearest-edge
// queries.
constexpr int kEdgeCell = 8;

// Sides of the mesh's edges, keyed by their two welded endpoints (smaller id in the high half).
using EdgeSides = std::unordered_map<uint64_t, std::vector<Side>>;

// The mesh's corners, uvs and welded positions, as the seam map reads them.
struct UvMesh {
  const Mesh& mesh;
  int width, height;
  std::vector<uint32_t> pos_id;  // per vertex: its welded position

  UvMesh(const Mesh& m, int w, int h) : mesh(m), width(w), height(h), pos_id(m.positions.size()) {
    std::unordered_map<PositionKey, uint32_t, PositionHash> weld;
    weld.reserve(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const glm::vec3& p = mesh.positions[i];
      pos_id[i] = weld.emplace(PositionKey{p.x, p.y, p.z}, uint32_t(weld.size())).first->second;
    }
  }
  uint32_t corner(uint32_t t, int k) const { return mesh.indices[3 * size_t(t) + size_t(k % 3)]; }
  glm::dvec2 texel_uv(uint32_t vertex) const {
    return glm::dvec2(double(mesh.uvs[vertex].x) * width, double(mesh.uvs[vertex].y) * height);
  }
  // Two sides continue each other's uvs when both endpoints carry the same uv.
  bool same_uvs(const Side& s, const Side& o) const {
    const uint32_t s0 = corner(s.triangle, s.edge), s1 = corner(s.triangle, s.edge + 1);
    const uint32_t o0 = corner(o.triangle, o.edge), o1 = corner(o.triangle, o.edge + 1);
    auto close = [&](uint32_t i, uint32_t j) {
      return std::abs(mesh.uvs[i].x - mesh.uvs[j].x) <= kSameUv && std::abs(mesh.uvs[i].y - mesh.uvs[j].y) <= kSameUv;
    };
    // Adjacent triangles run a shared edge in opposite directions; match endpoints by position.
    if (pos_id[s0] == pos_id[o1] && pos_id[s1] == pos_id[o0]) return close(s0, o1) && close(s1, o0);
    return close(s0, o0) && close(s1, o1);
  }
  EdgeSides edge_sides() const {
    EdgeSides edges;
    const size_t tri_count = mesh.triangle_count();
    edges.reserve(tri_count * 2);
    for (uint32_t t = 0; t < tri_count; ++t)
      for (int k = 0; k < 3; ++k) {
        uint64_t a = pos_id[corner(t, k)], b = pos_id[corner(t, k + 1)];
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        edges[(a << 32) | b].push_back(Side{t, uint8_t(k)});
      }
    return edges;
  }
};

// Charts: the components of triangles joined by sides with the same uvs, numbered in order of
// their first triangle, into out->triangle_chart and out->chart_count.
void label_charts(const UvMesh& m, const EdgeSides& edges, SeamMapData* out) {
  const size_t tri_count = m.mesh.triangle_count();
  detail::DisjointSets uf(tri_count);
  for (auto& [key, sides] : edges)
    for (size_t i = 0; i < sides.size(); ++i)
      for (size_t j = i + 1; j < sides.size(); ++j)
        if (m.same_uvs(sides[i], sides[j])) uf.unite(sides[i].triangle, sides[j].triangle);
  out->triangle_chart.assign(tri_count, kNone);
  std::vector<uint32_t> root_chart(tri_count, kNone);
  for (uint32_t t = 0; t < tri_count; ++t) {
    const uint32_t r = uf.find(t);
    if (root_chart[r] == kNone) root_chart[r] = out->chart_count++;
    out->triangle_chart[t] = root_chart[r];
  }
}

// The border edges of every chart, in the edge map's order, with their twin across (the lowest
// other triangle on a non-manifold edge); counts them into out->seam_edges and boundary_edges.
std::vector<std::vector<BorderEdge>> border_edges(const UvMesh& m, const EdgeSides& edges, SeamMapData* out) {
  std::vector<std::vector<BorderEdge>> borders(out->chart_count);
  for (auto& [key, sides] : edges) {
    for (size_t i = 0; i < sides.size(); ++i) {
      const Side& s = sides[i];
      const uint32_t chart = out->triangle_chart[s.triangle];
      bool interior = false;
      const Side* twin = nullptr;
      for (size_t j = 0; j < sides.size(); ++j) {
        if (j == i) continue;
        const Side& o = sides[j];
        if (out->triangle_chart[o.triangle] == chart && m.same_uvs(s, o)) {
          interior = true;
          break;
        }
        if (!twin || o.triangle < twin->triangle) twin = &o;  // non-manifold: the lowest triangle
      }
      if (interior) continue;
      BorderEdge e;
      const uint32_t s0 = m.corner(s.triangle, s.edge), s1 = m.corner(s.triangle, s.edge + 1);
      e.a0 = m.texel_uv(s0);
      e.a1 = m.texel_uv(s1);
      e.opposite_a = m.texel_uv(m.corner(s.triangle, s.edge + 2));
      if (twin) {
        const uint32_t o0 = m.corner(twin->triangle, twin->edge), o1 = m.corner(twin->triangle, twin->edge + 1);
        // Match the twin's endpoints to ours by welded position.
        const bool reversed = m.pos_id[o0] == m.pos_id[s1];
        e.has_twin = true;
        e.twin_chart = out->triangle_chart[twin->triangle];
        e.b0 = m.texel_uv(reversed ? o1 : o0);
        e.b1 = m.texel_uv(reversed ? o0 : o1);
        e.opposite_b = m.texel_uv(m.corner(twin->triangle, twin->edge + 2));
        ++out->seam_edges;
      } else {
        ++out->boundary_edges;
      }
      borders[chart].push_back(e);
    }
  }
  return borders;
}

// A window of texel positions around one chart, `r` texels wider than its texels on every side
// (it may extend beyond the atlas: crossings there carry signed positions).
struct ChartWindow {
  int x0, y0, x1, y1;
  int w() const { return x1 - x0 + 1; }
  int h() const { return y1 - y0 + 1; }
};

ChartWindow chart_window(const std::vector<uint32_t>& own, int width, int height, int r) {
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  for (uint32_t t : own) {
    const int x = int(t % uint32_t(width)), y = int(t / uint32_t(width));
    x0 = std::min(x0, x); x1 = std::max(x1, x);
    y0 = std::min(y0, y); y1 = std::max(y1, y);
  }
  return {x0 - r, y0 - r, x1 + r, y1 + r};
}

// The crossing texel positions of chart c (texels `own`): those not in the chart within `radius`
// (r = its ceiling) of one of its texels, in the order the chart's border texels reach them.
std::vector<glm::ivec2> crossing_candidates(uint32_t c, const std::vector<uint32_t>& own,
                                            const std::vector<uint32_t>& chart_at, int width, int height,
                                            const ChartWindow& win, int r, double r2) {
  const int lw = win.w(), lh = win.h();
  std::vector<uint8_t> mark(size_t(lw) * lh, 0);  // 1 = chart texel, 2 = crossing candidate
  for (uint32_t t : own) mark[size_t(int(t / uint32_t(width)) - win.y0) * lw + (int(t % uint32_t(width)) - win.x0)] = 1;
  std::vector<glm::ivec2> candidates;
  for (uint32_t t : own) {
    const int x = int(t % uint32_t(width)), y = int(t / uint32_t(width));
    // Only texels on the chart's own border can be nearest to something outside it.
    bool edge_texel = false;
    for (int d = 0; d < 4 && !edge_texel; ++d) {
      const int nx = x + (d == 0) - (d == 1), ny = y + (d == 2) - (d == 3);
      edge_texel = nx < 0 || ny < 0 || nx >= width || ny >= height || chart_at[size_t(ny) * width + nx] != c;
    }
    if (!edge_texel) continue;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        if (double(dx * dx + dy * dy) > r2) continue;
        const int gx = x + dx, gy = y + dy;
        if (gx < win.x0 || gy < win.y0 || gx > win.x1 || gy > win.y1) continue;
        uint8_t& m = mark[size_t(gy - win.y0) * lw + (gx - win.x0)];
        if (m) continue;
        m = 2;
        candidates.push_back({gx, gy});
      }
  }
  return candidates;
}

// A chart's border edges bucketed on a grid of kEdgeCell-texel cells over its window.
struct EdgeGrid {
  const ChartWindow& win;
  int cw, ch;
  std::vector<std::vector<uint32_t>> cells;

  EdgeGrid(const ChartWindow& w, const std::vector<BorderEdge>& be)
      : win(w), cw(w.w() / kEdgeCell + 1), ch(w.h() / kEdgeCell + 1), cells(size_t(cw) * ch) {
    const int x0 = win.x0, y0 = win.y0;
    for (uint32_t i = 0; i < be.size(); ++i) {
      const glm::dvec2 lo = glm::min(be[i].a0, be[i].a1), hi = glm::max(be[i].a0, be[i].a1);
      const int cx0 = std::clamp(int(std::floor((lo.x - x0) / kEdgeCell)), 0, cw - 1);
      const int cx1 = std::clamp(int(std::floor((hi.x - x0) / kEdgeCell)), 0, cw - 1);
      const int cy0 = std::clamp(int(std::floor((lo.y - y0) / kEdgeCell)), 0, ch - 1);
      const int cy1 = std::clamp(int(std::floor((hi.y - y0) / kEdgeCell)), 0, ch - 1);
      for (int cy = cy0; cy <= cy1; ++cy)
        for (int cx = cx0; cx <= cx1; ++cx) cells[size_t(cy) * cw + cx].push_back(i);
    }
  }

  // The edge nearest to p among those in the cells within (r + 2) texels of p's cell (the first
  // found on ties), or null.
  const BorderEdge* nearest(const glm::dvec2& p, int r, const std::vector<BorderEdge>& be) const {
    const int reach = (r + 2) / kEdgeCell + 1;
    const int gcx = std::clamp(int((p.x - win.x0) / kEdgeCell), 0, cw - 1);
    const int gcy = std::clamp(int((p.y - win.y0) / kEdgeCell), 0, ch - 1);
    double best = std::numeric_limits<double>::infinity();
    const BorderEdge* found = nullptr;
    for (int cy = std::max(0, gcy - reach); cy <= std::min(ch - 1, gcy + reach); ++cy)
      for (int cx = std::max(0, gcx - reach); cx <= std::min(cw - 1, gcx + reach); ++cx)
        for (uint32_t i : cells[size_t(cy) * cw + cx]) {
          const double d = point_segment_distance2(p, be[i].a0, be[i].a1);
          if (d < best) { best = d; found = &be[i]; }
        }
    return found;
  }
};

// The crossing of texel position g of chart c across border edge e (seam_map.h, step 3); false
// when e has no twin or no length, or the target falls outside the atlas.
bool cross_edge(const glm::ivec2& g, uint32_t c, const BorderEdge& e, int width, int height, SeamCrossing* out) {
  const glm::dvec2 p(g.x + 0.5, g.y + 0.5);
  if (!e.has_twin) return false;
  const Complex a0(e.a0.x, e.a0.y), a1(e.a1.x, e.a1.y);
  const Complex b0(e.b0.x, e.b0.y), b1(e.b1.x, e.b1.y);
  if (std::abs(a1 - a0) < kDegenerateEdge || std::abs(b1 - b0) < kDegenerateEdge) return false;
  // Across the edge, the twin's third corner must land opposite ours; if the plain
  // similarity puts them on the same side, the twin chart is mirrored: reflect.
  const double side_a = cross2(e.a1 - e.a0, e.opposite_a - e.a0);
  const double side_b = cross2(e.b1 - e.b0, e.opposite_b - e.b0);
  const bool mirrored = side_a * side_b > 0;
  Complex w = (Complex(p.x, p.y) - a0) / (a1 - a0);
  if (mirrored) w = std::conj(w);
  const Complex target = b0 + w * (b1 - b0);
  const double tx = target.real(), ty = target.imag();
  if (!(tx >= 0 && ty >= 0 && tx < width && ty < height)) return false;
  // A target beyond B's own border (near a vertex where more charts meet) is kept: reading
  // it follows B's crossings onwards (runtime/seam_filter.h).
  Complex rot = (b1 - b0) / (a1 - a0);
  rot /= std::abs(rot);
  SeamCrossing& sg = *out;
  sg.x = g.x;
  sg.y = g.y;
  sg.chart = c;
  sg.target_chart = e.twin_chart;
  sg.target[0] = float(tx);
  sg.target[1] = float(ty);
  sg.rotation[0] = float(rot.real());
  sg.rotation[1] = float(rot.imag());
  return true;
}

}  // namespace

SeamMapData build_seam_map(const Mesh& mesh, int width, int height,
                           const std::vector<TexelSample>& texels, const SeamMapOptions& options) {
  SeamMapData out;
  out.radius = options.radius;
  const size_t tri_count = mesh.triangle_count();
  if (tri_count == 0 || !mesh.has_uvs() || width <= 0 || height <= 0) return out;

  const UvMesh m(mesh, width, height);
  const EdgeSides edges = m.edge_sides();
  label_charts(m, edges, &out);
  const uint32_t charts = out.chart_count;

  // Texel ownership.
  out.texel_chart.resize(texels.size());
  std::vector<uint32_t> chart_at(size_t(width) * height, kNone);
  std::vector<std::vector<uint32_t>> chart_texels(charts);
  for (size_t i = 0; i < texels.size(); ++i) {
    const uint32_t c = out.triangle_chart[texels[i].triangle];
    out.texel_chart[i] = c;
    chart_at[texels[i].texel] = c;
    chart_texels[c].push_back(texels[i].texel);
  }
  const std::vector<std::vector<BorderEdge>> borders = border_edges(m, edges, &out);

  // Crossings, per chart in parallel (each chart's list is independent; merged in chart order).
  const float radius = std::max(0.f, options.radius);
  const int r = int(std::ceil(radius));
  const double r2 = double(radius) * double(radius);
  std::vector<std::vector<SeamCrossing>> per_chart(charts);
  tbb::parallel_for(uint32_t(0), charts, [&](uint32_t c) {
    const std::vector<uint32_t>& own = chart_texels[c];
    if (own.empty() || borders[c].empty() || r == 0) return;
    const ChartWindow win = chart_window(own, width, height, r);
    const std::vector<glm::ivec2> candidates = crossing_candidates(c, own, chart_at, width, height, win, r, r2);
    const std::vector<BorderEdge>& be = borders[c];
    const EdgeGrid grid(win, be);
    std::vector<SeamCrossing>& crossings = per_chart[c];
    for (const glm::ivec2& g : candidates) {
      const BorderEdge* nearest = grid.nearest(glm::dvec2(g.x + 0.5, g.y + 0.5), r, be);
      SeamCrossing sg;
      if (nearest && cross_edge(g, c, *nearest, width, height, &sg)) crossings.push_back(sg);
    }
    std::sort(crossings.begin(), crossings.end(), seam_crossing_less);
  });
  size_t total = 0;
  for (const auto& g : per_chart) total += g.size();
  out.crossings.reserve(total);
  for (const auto& g : per_chart) out.crossings.insert(out.crossings.end(), g.begin(), g.end());
  return out;
}

}  // namespace machtex
