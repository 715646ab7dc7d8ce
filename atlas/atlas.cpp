// Texel grid over the proxy: the mesh's UVs when valid, else the automatic atlas
// (clean -> segment -> parameterise -> pack, atlas/charts.h), then texel rasterisation and the
// gutter map.

#include "atlas/atlas.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <cmath>
#include <numeric>
#include <queue>
#include <sstream>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "atlas/detail/conservative_raster.h"
#include "atlas/detail/huge_pages.h"
#include "runtime/log.h"
#include "runtime/timing.h"

namespace machtex {

bool parse_uv_policy(const std::string& text, UvPolicy* out) {
  if (text == "auto") *out = UvPolicy::automatic;
  else if (text == "keep") *out = UvPolicy::keep;
  else if (text == "generate") *out = UvPolicy::generate;
  else return false;
  return true;
}

namespace {

// 2D edge function: twice the signed area of (a, b, p).
inline double edge(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// Top-left rule for a triangle wound with positive area in texel space (x right, y down):
// a texel centre exactly on an edge belongs to the triangle only for "top" or "left" edges.
inline bool is_top_left(const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 d = b - a;
  return (d.y == 0 && d.x < 0) || d.y > 0;
}

// The texel centres a triangle (texel coordinates) contains under the top-left rule, as one run
// per row: calls fn(y, x_begin, x_end) for every row y in [row_begin, row_end) and inside the
// image with the texels [x_begin, x_end) of that row whose centres are inside. Each edge function
// evaluated in floating point is monotonic along a row (every operation in it rounds
// monotonically), so each edge's test holds on a prefix or a suffix of the row and all three on
// one interval; its ends are estimated from the edges' crossings with the row and settled by the
// per-centre test itself, so a run holds exactly the centres that test accepts.
template <class Fn>
void for_each_centre_run(glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 p2, int width, int height, int row_begin,
                         int row_end, Fn&& fn) {
  const double area = edge(p0, p1, p2);
  if (!(std::abs(area) > 0)) return;
  if (area < 0) std::swap(p1, p2);
  const double min_x = std::min({p0.x, p1.x, p2.x}), max_x = std::max({p0.x, p1.x, p2.x});
  const double min_y = std::min({p0.y, p1.y, p2.y}), max_y = std::max({p0.y, p1.y, p2.y});
  if (!std::isfinite(min_x) || !std::isfinite(max_x) || !std::isfinite(min_y) || !std::isfinite(max_y)) return;
  const int x0 = std::max(0, int(std::floor(std::max(min_x - 0.5, -1.0))));
  const int x1 = std::min(width - 1, int(std::ceil(std::min(max_x - 0.5, double(width)))));
  const int y0 = std::max(row_begin, int(std::floor(std::max(min_y - 0.5, -1.0))));
  const int y1 = std::min({height - 1, row_end - 1, int(std::ceil(std::min(max_y - 0.5, double(height))))});
  if (x0 > x1) return;
  struct Edge {
    glm::dvec2 a, b;
    bool top_left;
  };
  const Edge edges[3] = {{p1, p2, is_top_left(p1, p2)}, {p2, p0, is_top_left(p2, p0)}, {p0, p1, is_top_left(p0, p1)}};
  for (int y = y0; y <= y1; ++y) {
    const double cy = y + 0.5;
    int lo = x0, hi = x1;  // inclusive
    for (const Edge& e : edges) {
      auto inside = [&](int x) {
        const double w = edge(e.a, e.b, glm::dvec2(x + 0.5, cy));
        return !(w < 0) && !(w == 0 && !e.top_left);
      };
      const double dy = e.b.y - e.a.y;
      if (dy == 0) {  // the same all along the row
        if (!inside(lo)) lo = hi + 1;
      } else {
        // The centre column where the edge crosses the row, clamped to the candidates.
        const double cross = e.a.x + (e.b.x - e.a.x) * (cy - e.a.y) / dy - 0.5;
        const double at = std::clamp(cross, double(lo) - 1, double(hi) + 1);
        if (dy < 0) {  // inside from the crossing rightwards
          int x = std::max(lo, int(std::ceil(at)));
          while (x > lo && inside(x - 1)) --x;
          while (x <= hi && !inside(x)) ++x;
          lo = x;
        } else {  // inside up to the crossing
          int x = std::min(hi, int(std::floor(at)));
          while (x < hi && inside(x + 1)) ++x;
          while (x >= lo && !inside(x)) --x;
          hi = x;
        }
      }
      if (lo > hi) break;
    }
    if (lo <= hi) fn(y, lo, hi + 1);
  }
}

glm::dvec2 texel_coords(const glm::vec2& uv, int width, int height) {
  return {double(uv.x) * width, double(uv.y) * height};
}

}  // namespace

namespace {

constexpr uint32_t kNoTriangle = UINT32_MAX;
// Texel rows per band: the unit of parallel work of the texel rasterisation.
constexpr int kBandRows = 16;

// Per band of kBandRows rows, the triangles (ascending) whose texel-centre rows reach into it.
struct TriangleBands {
  std::vector<uint32_t> offsets;    // bands + 1
  std::vector<uint32_t> triangles;  // of band b: triangles[offsets[b] .. offsets[b + 1])
};

TriangleBands triangle_bands(const Mesh& mesh, int width, int height) {
  const size_t n = mesh.triangle_count(), bands = (size_t(height) + kBandRows - 1) / kBandRows;
  std::vector<std::pair<int, int>> range(n, {0, -1});  // bands [first, last]
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t < r.end(); ++t) {
      if (!(mesh.area(t) > 0)) continue;  // zero-area triangles own no texels
      double lo = 1e300, hi = -1e300;
      for (int k = 0; k < 3; ++k) {
        const double y = texel_coords(mesh.uvs[mesh.indices[3 * t + size_t(k)]], width, height).y;
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
      if (!(lo <= hi) || hi < 0.5 || lo > height - 0.5) continue;
      const int y0 = std::max(0, int(std::floor(std::max(lo - 0.5, -1.0))));
      const int y1 = std::min(height - 1, int(std::ceil(hi - 0.5)));
      if (y0 <= y1) range[t] = {y0 / kBandRows, y1 / kBandRows};
    }
  });
  TriangleBands out;
  out.offsets.assign(bands + 1, 0);
  for (const auto& [first, last] : range)
    for (int b = first; b <= last; ++b) ++out.offsets[size_t(b) + 1];
  for (size_t b = 0; b < bands; ++b) out.offsets[b + 1] += out.offsets[b];
  out.triangles.resize(out.offsets[bands]);
  std::vector<uint32_t> next(out.offsets.begin(), out.offsets.end() - 1);
  for (size_t t = 0; t < n; ++t)
    for (int b = range[t].first; b <= range[t].second; ++b) out.triangles[next[size_t(b)]++] = uint32_t(t);
  return out;
}

// Calls fn(triangle, y, x_begin, x_end) for the centre runs (for_each_centre_run) of every
// triangle in band b, triangles ascending.
template <class Fn>
void for_each_run_in_band(const Mesh& mesh, const TriangleBands& bands, size_t b, int width, int height, Fn&& fn) {
  const int row_begin = int(b) * kBandRows, row_end = std::min(height, row_begin + kBandRows);
  for (uint32_t i = bands.offsets[b]; i < bands.offsets[b + 1]; ++i) {
    const uint32_t t = bands.triangles[i];
    const uint32_t i0 = mesh.indices[3 * size_t(t)], i1 = mesh.indices[3 * size_t(t) + 1],
                   i2 = mesh.indices[3 * size_t(t) + 2];
    for_each_centre_run(texel_coords(mesh.uvs[i0], width, height), texel_coords(mesh.uvs[i1], width, height),
                        texel_coords(mesh.uvs[i2], width, height), width, height, row_begin, row_end,
                        [&](int y, int xa, int xb) { fn(t, y, xa, xb); });
  }
}

// Per texel centre, the lowest-numbered triangle that contains it (top-left rule), or
// kNoTriangle; `claims` counts (triangle, centre) pairs. Parallel over bands of rows, each
// visiting its triangles in ascending order, so the first to claim a centre is the lowest
// whatever the thread count.
detail::HugeArray<uint32_t> claim_texels(const Mesh& mesh, int width, int height, size_t* claims) {
  detail::HugeArray<uint32_t> owner(size_t(width) * size_t(height), kNoTriangle);
  const TriangleBands bands = triangle_bands(mesh, width, height);
  std::atomic<size_t> total{0};
  tbb::parallel_for(size_t(0), bands.offsets.size() - 1, [&](size_t b) {
    size_t local = 0;
    for_each_run_in_band(mesh, bands, b, width, height, [&](uint32_t t, int y, int xa, int xb) {
      local += size_t(xb - xa);
      uint32_t* row = owner.data() + size_t(y) * size_t(width);
      for (int x = xa; x < xb; ++x)
        if (row[x] == kNoTriangle) row[x] = t;
    });
    total += local;
  });
  *claims = total;
  return owner;
}

// Texels per call of fill_samples: its per-texel arrays stay in L1.
constexpr int kSampleChunk = 64;

// The samples of texels (x .. x + n - 1, y), all owned by triangle t, into out[0 .. n). Written as
// loops over arrays of the texels (the compiler vectorises them); every value is computed by the
// same operations in the same order as one texel at a time: barycentrics from the edge functions
// divided by the area, the position and the normal interpolated with them.
void fill_samples(const Mesh& mesh, bool normals, uint32_t t, int width, int height, int x, int y, int n,
                  TexelSample* out) {
  const uint32_t i0 = mesh.indices[3 * size_t(t)], i1 = mesh.indices[3 * size_t(t) + 1],
                 i2 = mesh.indices[3 * size_t(t) + 2];
  const glm::dvec2 p0 = texel_coords(mesh.uvs[i0], width, height), p1 = texel_coords(mesh.uvs[i1], width, height),
                   p2 = texel_coords(mesh.uvs[i2], width, height);
  const glm::dvec3 q0(mesh.positions[i0]), q1(mesh.positions[i1]), q2(mesh.positions[i2]);
  const double area = edge(p0, p1, p2);
  const glm::vec3 fn = mesh.face_normal(t);
  const float fl = glm::length(fn);
  const glm::vec3 face_n = fl > 0 ? fn / fl : glm::vec3(0);
  const double cy = double(y) + 0.5;
  // edge(a, b, c) = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), per texel c.
  const glm::dvec2 a[3] = {p1, p2, p0}, e[3] = {p2, p0, p1};
  double bary[3][kSampleChunk];
  for (int k = 0; k < 3; ++k) {
    const double dx = e[k].x - a[k].x, dy = e[k].y - a[k].y, along = dx * (cy - a[k].y), ax = a[k].x;
    for (int i = 0; i < n; ++i) bary[k][i] = (along - dy * ((double(x + i) + 0.5) - ax)) / area;
  }
  float fb[3][kSampleChunk], pos[3][kSampleChunk], nrm[3][kSampleChunk];
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < n; ++i) fb[k][i] = float(bary[k][i]);
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < n; ++i) pos[c][i] = float(bary[0][i] * q0[c] + bary[1][i] * q1[c] + bary[2][i] * q2[c]);
  if (normals) {
    const glm::vec3 n0 = mesh.normals[i0], n1 = mesh.normals[i1], n2 = mesh.normals[i2];
    float vn[3][kSampleChunk];
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < n; ++i) vn[c][i] = fb[0][i] * n0[c] + fb[1][i] * n1[c] + fb[2][i] * n2[c];
    for (int i = 0; i < n; ++i) {
      const float l = std::sqrt(vn[0][i] * vn[0][i] + vn[1][i] * vn[1][i] + vn[2][i] * vn[2][i]);
      const float d = vn[0][i] * face_n.x + vn[1][i] * face_n.y + vn[2][i] * face_n.z;
      // Vertex normals that disagree with the winding are not trusted.
      const bool trusted = l > 0 && d > 0;
      for (int c = 0; c < 3; ++c) nrm[c][i] = trusted ? vn[c][i] / l : face_n[c];
    }
  } else {
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < n; ++i) nrm[c][i] = face_n[c];
  }
  const uint32_t first = uint32_t(size_t(y) * size_t(width) + size_t(x));
  for (int i = 0; i < n; ++i) {
    TexelSample& s = out[i];
    s.texel = first + uint32_t(i);
    s.triangle = t;
    s.barycentric = {fb[0][i], fb[1][i], fb[2][i]};
    s.position = {pos[0][i], pos[1][i], pos[2][i]};
    s.normal = {nrm[0][i], nrm[1][i], nrm[2][i]};
  }
}

}  // namespace

glm::vec3 sample_normal(const Mesh& mesh, uint32_t triangle, const glm::vec3& b) {
  const glm::vec3 fn = mesh.face_normal(triangle);
  const float fl = glm::length(fn);
  const glm::vec3 face_n = fl > 0 ? fn / fl : glm::vec3(0);
  if (!mesh.has_normals()) return face_n;
  const uint32_t* idx = &mesh.indices[3 * size_t(triangle)];
  const glm::vec3 n0 = mesh.normals[idx[0]], n1 = mesh.normals[idx[1]], n2 = mesh.normals[idx[2]];
  const glm::vec3 vn(b[0] * n0[0] + b[1] * n1[0] + b[2] * n2[0], b[0] * n0[1] + b[1] * n1[1] + b[2] * n2[1],
                     b[0] * n0[2] + b[1] * n1[2] + b[2] * n2[2]);
  const float l = std::sqrt(vn[0] * vn[0] + vn[1] * vn[1] + vn[2] * vn[2]);
  const float d = vn[0] * face_n.x + vn[1] * face_n.y + vn[2] * face_n.z;
  return l > 0 && d > 0 ? vn / l : face_n;  // vertex normals that disagree with the winding are not trusted
}

namespace {

// The samples of rasterize_texels and, when given, width * height flags (`valid`: 1 where a
// texel has a sample) and the triangle of each texel's sample or kNoTriangle (`texel_triangle`).
std::vector<TexelSample> texel_samples(const Mesh& mesh, int width, int height, size_t* overlaps,
                                       std::vector<uint8_t>* valid,
                                       detail::HugeArray<uint32_t>* texel_triangle = nullptr) {
  size_t claims = 0;
  detail::HugeArray<uint32_t> owner = claim_texels(mesh, width, height, &claims);
  // Samples in texel order: count per band of rows, then fill each band's share in parallel.
  const size_t bands = (size_t(height) + kBandRows - 1) / kBandRows;
  const size_t texel_count = size_t(width) * size_t(height);
  if (valid) valid->resize(texel_count);
  std::vector<size_t> offset(bands + 1, 0);
  tbb::parallel_for(size_t(0), bands, [&](size_t b) {
    size_t count = 0;
    const size_t begin = b * kBandRows * size_t(width), end = std::min(texel_count, (b + 1) * kBandRows * size_t(width));
    for (size_t k = begin; k < end; ++k) count += owner[k] != kNoTriangle;
    if (valid)
      for (size_t k = begin; k < end; ++k) (*valid)[k] = owner[k] != kNoTriangle;
    offset[b + 1] = count;
  });
  for (size_t b = 0; b < bands; ++b) offset[b + 1] += offset[b];
  if (overlaps) *overlaps = claims - offset[bands];
  std::vector<TexelSample> samples;
  detail::assign_on_huge_pages(&samples, offset[bands], TexelSample{});
  const bool normals = mesh.has_normals();
  tbb::parallel_for(size_t(0), bands, [&](size_t b) {
    size_t out = offset[b];
    const int row_begin = int(b) * kBandRows, row_end = std::min(height, row_begin + kBandRows);
    for (int y = row_begin; y < row_end; ++y) {
      const uint32_t* row = owner.data() + size_t(y) * size_t(width);
      for (int x = 0; x < width;) {
        const uint32_t t = row[x];
        if (t == kNoTriangle) {
          ++x;
          continue;
        }
        int run_end = x + 1;
        while (run_end < width && row[run_end] == t) ++run_end;
        for (; x < run_end;) {
          const int n = std::min(kSampleChunk, run_end - x);
          fill_samples(mesh, normals, t, width, height, x, y, n, samples.data() + out);
          out += size_t(n);
          x += n;
        }
      }
    }
  });
  if (texel_triangle) *texel_triangle = std::move(owner);
  return samples;
}

}  // namespace

size_t overlapping_texels(const Mesh& mesh, int width, int height) {
  // Claims minus claimed centres, per band from the union of its runs: no per-texel work.
  const TriangleBands bands = triangle_bands(mesh, width, height);
  std::atomic<size_t> total{0};
  tbb::parallel_for(size_t(0), bands.offsets.size() - 1, [&](size_t b) {
    std::vector<std::pair<int64_t, int64_t>> runs;  // [begin, end) as texel indices
    size_t claims = 0;
    for_each_run_in_band(mesh, bands, b, width, height, [&](uint32_t, int y, int xa, int xb) {
      claims += size_t(xb - xa);
      runs.emplace_back(int64_t(y) * width + xa, int64_t(y) * width + xb);
    });
    std::sort(runs.begin(), runs.end());
    int64_t covered = 0, end = INT64_MIN;
    for (const auto& [a, z] : runs) {
      if (z <= end) continue;
      covered += z - std::max(a, end);
      end = z;
    }
    total += claims - size_t(covered);
  });
  return total;
}

std::vector<TexelSample> rasterize_texels(const Mesh& mesh, int width, int height, size_t* overlaps) {
  return texel_samples(mesh, width, height, overlaps, nullptr);
}

void resolution_for_uvs(const Mesh& mesh, float texel_size, int* width, int* height) {
  double su = 0, sv = 0, total = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1], i2 = mesh.indices[3 * t + 2];
    const glm::dvec3 e1 = glm::dvec3(mesh.positions[i1]) - glm::dvec3(mesh.positions[i0]);
    const glm::dvec3 e2 = glm::dvec3(mesh.positions[i2]) - glm::dvec3(mesh.positions[i0]);
    const glm::dvec2 d1 = glm::dvec2(mesh.uvs[i1]) - glm::dvec2(mesh.uvs[i0]);
    const glm::dvec2 d2 = glm::dvec2(mesh.uvs[i2]) - glm::dvec2(mesh.uvs[i0]);
    const double det = d1.x * d2.y - d2.x * d1.y;
    const double area = 0.5 * glm::length(glm::cross(e1, e2));
    if (!(std::abs(det) > 1e-20) || !(area > 0)) continue;
    // J = [e1 e2] * inverse([d1 d2]): columns dP/du and dP/dv.
    const glm::dvec3 dpdu = (e1 * d2.y - e2 * d1.y) / det;
    const glm::dvec3 dpdv = (e2 * d1.x - e1 * d2.x) / det;
    su += area * glm::length(dpdu);
    sv += area * glm::length(dpdv);
    total += area;
  }
  if (!(total > 0) || !(texel_size > 0)) {
    *width = *height = 0;
    return;
  }
  *width = std::max(1, int(std::ceil(su / total / texel_size)));
  *height = std::max(1, int(std::ceil(sv / total / texel_size)));
}

Status check_uvs(const Mesh& mesh, int width, int height) {
  if (!mesh.has_uvs()) return Status::error("the mesh has no texture coordinates");
  for (const glm::vec2& uv : mesh.uvs)
    if (uv.x < -1e-6f || uv.x > 1 + 1e-6f || uv.y < -1e-6f || uv.y > 1 + 1e-6f)
      return Status::error("texture coordinates leave [0, 1]");
  // Orientation: the area-weighted majority sign of the UV triangles is "front"; a triangle of
  // the other sign is flipped, one of zero UV area (with non-zero surface area) is collapsed.
  double positive = 0, negative = 0;
  std::vector<double> signed_area(mesh.triangle_count());
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const glm::dvec2 a = texel_coords(mesh.uvs[mesh.indices[3 * t]], width, height);
    const glm::dvec2 b = texel_coords(mesh.uvs[mesh.indices[3 * t + 1]], width, height);
    const glm::dvec2 c = texel_coords(mesh.uvs[mesh.indices[3 * t + 2]], width, height);
    signed_area[t] = edge(a, b, c);
    (signed_area[t] > 0 ? positive : negative) += std::abs(signed_area[t]);
  }
  const double front = positive >= negative ? 1.0 : -1.0;
  size_t flipped = 0, collapsed = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    if (!(mesh.area(t) > 0)) continue;
    if (signed_area[t] == 0) ++collapsed;
    else if (signed_area[t] * front < 0) ++flipped;
  }
  if (flipped) return Status::error(std::to_string(flipped) + " triangles are flipped in UV space");
  if (collapsed) return Status::error(std::to_string(collapsed) + " triangles have zero UV area");
  const size_t overlaps = overlapping_texels(mesh, width, height);
  if (overlaps) return Status::error(std::to_string(overlaps) + " texels are covered by more than one triangle");
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------
// Charts of a UV layout, gutters

namespace {

constexpr uint32_t kNone = UINT32_MAX;

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Charts of the mesh's own UVs: components of triangles that share a vertex (OBJ splits a
// position with several uvs into several vertices, so these are the UV islands).
std::vector<uint32_t> uv_charts(const Mesh& mesh, uint32_t* chart_count) {
  std::vector<uint32_t> parent(mesh.vertex_count());
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int k = 1; k < 3; ++k) {
      const uint32_t a = find_root(parent, mesh.indices[3 * t]), b = find_root(parent, mesh.indices[3 * t + k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<uint32_t> id(mesh.vertex_count(), kNone), chart(mesh.triangle_count());
  uint32_t count = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t r = find_root(parent, mesh.indices[3 * t]);
    if (id[r] == kNone) id[r] = count++;
    chart[t] = id[r];
  }
  *chart_count = count;
  return chart;
}

// i / width for i < 2^32 and width <= 2^16 by a multiplication: (i * ceil(2^48 / width)) >> 48
// errs by less than i / 2^48 <= 2^-16 <= 1 / width, so the floor is exact.
struct RowOf {
  uint64_t magic = 0;
  uint32_t width = 1;
  explicit RowOf(uint32_t w) : magic(((uint64_t(1) << 48) + w - 1) / w), width(w) {}
  uint32_t operator()(uint32_t i) const {
    return width <= (1u << 16) ? uint32_t((unsigned __int128)i * magic >> 48) : i / width;
  }
};

// A window of texels as bit rows (bit x % 64 of word x / 64 of a row is texel x), for finding
// the texels next to a set without visiting the neighbours of every texel.
struct BitRows {
  int width = 0, rows = 0, words = 0;
  std::vector<uint64_t> bits;

  // Bit set where pred(texel index in the window) holds.
  template <class Pred>
  void assign(int w, int r, Pred&& pred) {
    width = w;
    rows = r;
    words = (w + 63) / 64;
    bits.assign(size_t(words) * size_t(r), 0);
    for (int y = 0; y < r; ++y)
      for (int word = 0; word < words; ++word) {
        const int x0 = word * 64, n = std::min(64, w - x0);
        const size_t first = size_t(y) * size_t(w) + size_t(x0);
        uint64_t v = 0;
        for (int b = 0; b < n; ++b) v |= uint64_t(pred(first + size_t(b)) ? 1 : 0) << b;
        bits[size_t(y) * words + size_t(word)] = v;
      }
  }
  // Bit set where bytes[texel index] is 1 (bytes are 0 or 1).
  void assign_bytes(int w, int r, const uint8_t* bytes) {
    assign(w, r, [](size_t) { return false; });
    for (int y = 0; y < r; ++y)
      for (int word = 0; word < words; ++word) {
        const int x0 = word * 64, n = std::min(64, w - x0);
        const uint8_t* b = bytes + size_t(y) * size_t(w) + size_t(x0);
        uint64_t v = 0;
        int i = 0;
        for (; i + 8 <= n; i += 8) {  // eight 0/1 bytes to eight bits
          uint64_t e;
          std::memcpy(&e, b + i, 8);
          e |= e >> 7;
          e |= e >> 14;
          e |= e >> 28;
          v |= (e & 0xff) << i;
        }
        for (; i < n; ++i) v |= uint64_t(b[i] != 0) << i;
        bits[size_t(y) * words + size_t(word)] = v;
      }
  }
  void set(int x, int y) { bits[size_t(y) * words + size_t(x >> 6)] |= 1ull << (x & 63); }
  // The texels of the window not in the set.
  BitRows complement() const {
    BitRows out = *this;
    for (int y = 0; y < rows; ++y) {
      uint64_t* o = out.bits.data() + size_t(y) * words;
      for (int w = 0; w < words; ++w) o[w] = ~o[w];
      if (width % 64) o[words - 1] &= (1ull << (width % 64)) - 1;
    }
    return out;
  }
  // The texels of the set not in `other` (same shape).
  BitRows minus(const BitRows& other) const {
    BitRows out = *this;
    for (size_t i = 0; i < bits.size(); ++i) out.bits[i] &= ~other.bits[i];
    return out;
  }
  // Every texel with one of the set's texels among its 8 neighbours or itself (a 3 x 3 dilation
  // clipped to the window).
  BitRows dilated() const {
    BitRows h = *this, out = *this;
    for (int y = 0; y < rows; ++y) {
      const uint64_t* r = bits.data() + size_t(y) * words;
      uint64_t* o = h.bits.data() + size_t(y) * words;
      for (int w = 0; w < words; ++w) {
        const uint64_t left = (r[w] << 1) | (w > 0 ? r[w - 1] >> 63 : 0);
        const uint64_t right = (r[w] >> 1) | (w + 1 < words ? r[w + 1] << 63 : 0);
        o[w] = r[w] | left | right;
      }
      if (width % 64) o[words - 1] &= (1ull << (width % 64)) - 1;
    }
    for (int y = 0; y < rows; ++y)
      for (int w = 0; w < words; ++w) {
        uint64_t v = h.bits[size_t(y) * words + size_t(w)];
        if (y > 0) v |= h.bits[size_t(y - 1) * words + size_t(w)];
        if (y + 1 < rows) v |= h.bits[size_t(y + 1) * words + size_t(w)];
        out.bits[size_t(y) * words + size_t(w)] = v;
      }
    return out;
  }
  // Calls fn(texel index) for every set bit of rows [y0, y1) where `also` (same shape) is set
  // too, ascending.
  template <class Fn>
  void for_each_and(const BitRows& also, int y0, int y1, Fn&& fn) const {
    for (int y = y0; y < y1; ++y)
      for (int w = 0; w < words; ++w) {
        uint64_t v = bits[size_t(y) * words + size_t(w)] & also.bits[size_t(y) * words + size_t(w)];
        while (v) {
          fn(size_t(y) * size_t(width) + size_t(w) * 64 + size_t(__builtin_ctzll(v)));
          v &= v - 1;
        }
      }
  }
};

// Triangles by the gutter windows' pages their rows touch.
std::vector<std::vector<uint32_t>> triangles_by_page(const Mesh& mesh, int page_height, int pages) {
  const double grid_h = double(page_height) * pages;
  std::vector<std::vector<uint32_t>> on_page(static_cast<size_t>(pages));
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k < 3; ++k) {
      const double y = double(mesh.uvs[mesh.indices[3 * t + size_t(k)]].y) * grid_h;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    const int p0 = std::clamp(int(std::floor(lo / page_height)), 0, pages - 1);
    const int p1 = std::clamp(int(std::floor(hi / page_height)), 0, pages - 1);
    for (int p = p0; p <= p1; ++p) on_page[size_t(p)].push_back(uint32_t(t));
  }
  return on_page;
}

// Step 1 of the gutter map over window rows [y0, y0 + rows) of page p: each texel's chart, that
// of the triangle owning its centre, then of the first triangle of this and the neighbouring
// pages that touches it (conservative rasterisation).
void claim_window(const Mesh& mesh, const std::vector<uint32_t>& triangle_chart,
                  const std::vector<std::vector<uint32_t>>& on_page, const detail::HugeArray<uint32_t>& texel_triangle,
                  int width, int page_height, int pages, int p, int y0, int rows, detail::HugeArray<uint32_t>* owner) {
  const double grid_h = double(page_height) * pages;
  const size_t window = size_t(width) * size_t(rows), base = size_t(y0) * size_t(width);
  for (size_t i = 0; i < window; ++i) {
    const uint32_t t = texel_triangle[base + i];
    (*owner)[i] = t == kNoTriangle ? kNone : triangle_chart[t];
  }
  for (int q = std::max(0, p - 1); q <= std::min(pages - 1, p + 1); ++q)
    for (uint32_t t : on_page[size_t(q)]) {
      glm::dvec2 c[3];
      for (int k = 0; k < 3; ++k) {
        const glm::vec2& uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
        c[k] = {double(uv.x) * width, double(uv.y) * grid_h - y0};
      }
      const uint32_t chart = triangle_chart[t];
      detail::conservative_rows(c[0], c[1], c[2], 0.0, [&](int y, int x0, int x1) {
        if (y < 0 || y >= rows) return;
        for (int x = std::max(0, x0); x < std::min(width, x1); ++x) {
          uint32_t& o = (*owner)[size_t(y) * width + size_t(x)];
          if (o == kNone) o = chart;
        }
      });
    }
}

// Step 3 of the gutter map: the wavefront from `frontier` (valid texels, their own sources) that
// gives every claimed texel that is not valid (`valid`: the window's bytes) the nearest valid
// texel of its chart. Each round's texels in ascending order, each once: marked in bit rows as
// they are reached, then collected row by row over the rows reached.
void run_wave(const detail::HugeArray<uint32_t>& owner, const uint8_t* valid, int width, int rows,
              std::vector<uint32_t>* frontier, BitRows* marks, detail::HugeArray<uint32_t>* source) {
  const RowOf row_of{uint32_t(width)};
  marks->assign(width, rows, [](size_t) { return false; });
  while (!frontier->empty()) {
    int mark_lo = rows, mark_hi = -1;
    for (uint32_t i : *frontier) {
      const uint32_t s = (*source)[i], chart = owner[i];
      const int64_t sy = row_of(s), sx = int64_t(s) - sy * width;
      const int y = int(row_of(i)), x = int(i - uint32_t(y) * uint32_t(width));
      for (int v = std::max(0, y - 1); v <= std::min(rows - 1, y + 1); ++v)
        for (int u = std::max(0, x - 1); u <= std::min(width - 1, x + 1); ++u) {
          const uint32_t j = uint32_t(size_t(v) * width + size_t(u));
          if (j == i || valid[j] || owner[j] != chart) continue;
          if ((*source)[j] != kNone) {
            const int64_t d = (u - sx) * (u - sx) + (v - sy) * (v - sy);
            const uint32_t o = (*source)[j], o_row = row_of(o);
            const int64_t ox = u - (int64_t(o) - int64_t(o_row) * width), oy = v - int64_t(o_row);
            if (ox * ox + oy * oy <= d) continue;
          }
          (*source)[j] = s;
          marks->bits[size_t(v) * marks->words + size_t(u >> 6)] |= 1ull << (u & 63);
          mark_lo = std::min(mark_lo, v);
          mark_hi = std::max(mark_hi, v);
        }
    }
    frontier->clear();
    for (int v = mark_lo; v <= mark_hi; ++v)
      for (int w = 0; w < marks->words; ++w) {
        uint64_t& m = marks->bits[size_t(v) * marks->words + size_t(w)];
        for (uint64_t b = m; b; b &= b - 1)
          frontier->push_back(uint32_t(size_t(v) * width + size_t(w) * 64 + size_t(__builtin_ctzll(b))));
        m = 0;
      }
  }
}

// The gutter map, one window of rows at a time (a page and `padding` + 2 rows of its neighbours
// on either side, so the gutter rows between stacked pages are shared like any other gutter;
// only the page's own rows are emitted):
//   1. every texel a chart's triangles touch (conservative rasterisation) belongs to that chart,
//      a valid texel to the chart of the triangle that owns its centre;
//   2. the charts grow by `padding` rings of 8-neighbours into unclaimed texels (a square
//      dilation: Chebyshev distance), the first chart to arrive keeping a texel;
//   3. from the valid texels a wavefront over 8-neighbours carries, to every claimed texel that
//      is not valid, the valid texel of its own chart nearest to it (Euclidean distance, improved
//      as the wave passes, as in brushfire distance transforms).
// The texels next to a set (where a ring or the wave starts) are found with bit rows, and each
// round of the wave visits its texels in ascending order, so only the texels near chart borders
// are visited one by one.
std::vector<GutterTexel> gutter_texels(const Mesh& mesh, const std::vector<uint32_t>& triangle_chart, int width,
                                       int page_height, int pages, const detail::HugeArray<uint32_t>& texel_triangle,
                                       const std::vector<uint8_t>& valid, int padding) {
  std::vector<GutterTexel> gutter;
  const int grid_rows = page_height * pages;
  const int halo = std::min(page_height, padding + 2);
  const std::vector<std::vector<uint32_t>> on_page = triangles_by_page(mesh, page_height, pages);
  std::vector<uint32_t> frontier, next;
  BitRows claimed, gutter_bits, valid_bits, marks;
  for (int p = 0; p < pages; ++p) {
    // Window rows [y0, y1) of the grid; the page is rows [p * page_height, (p + 1) * page_height).
    const int y0 = std::max(0, p * page_height - halo), y1 = std::min(grid_rows, (p + 1) * page_height + halo);
    const int rows = y1 - y0;
    const size_t window = size_t(width) * size_t(rows), base = size_t(y0) * size_t(width);
    detail::HugeArray<uint32_t> owner(window, kNone), source(window, kNone);
    claim_window(mesh, triangle_chart, on_page, texel_triangle, width, page_height, pages, p, y0, rows, &owner);
    const RowOf row_of{uint32_t(width)};
    auto for_neighbours = [&](uint32_t i, auto&& fn) {
      const int y = int(row_of(i)), x = int(i - uint32_t(y) * uint32_t(width));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if ((dx || dy) && u >= 0 && v >= 0 && u < width && v < rows) fn(uint32_t(size_t(v) * width + size_t(u)));
        }
    };
    // Only claimed texels next to unclaimed ones can grow.
    auto has_neighbour = [&](uint32_t i, auto&& pred) {
      bool any = false;
      for_neighbours(i, [&](uint32_t j) { any = any || pred(j); });
      return any;
    };
    // The claimed texels next to unclaimed ones: claimed and in the unclaimed set's dilation.
    frontier.clear();
    claimed.assign(width, rows, [&](size_t i) { return owner[i] != kNone; });
    claimed.for_each_and(claimed.complement().dilated(), 0, rows, [&](size_t i) { frontier.push_back(uint32_t(i)); });
    for (int ring = 0; ring < padding && !frontier.empty(); ++ring) {
      next.clear();
      for (uint32_t i : frontier)
        for_neighbours(i, [&](uint32_t j) {
          if (owner[j] != kNone) return;
          owner[j] = owner[i];
          next.push_back(j);
          const uint32_t v = row_of(j);
          claimed.set(int(j - v * uint32_t(width)), int(v));
        });
      frontier.swap(next);
    }
    // Nearest valid texel of the same chart. The wave starts from the valid texels next to a
    // claimed texel of their chart that is not valid: found among the valid texels in the
    // dilation of all claimed texels that are not valid (gutter_bits).
    frontier.clear();
    valid_bits.assign_bytes(width, rows, valid.data() + base);  // valid texels are all claimed
    gutter_bits = claimed.minus(valid_bits);
    valid_bits.for_each_and(gutter_bits.dilated(), 0, rows, [&](size_t i) {
      if (has_neighbour(uint32_t(i), [&](uint32_t j) { return !valid[base + j] && owner[j] == owner[i]; })) {
        source[i] = uint32_t(i);
        frontier.push_back(uint32_t(i));
      }
    });
    run_wave(owner, valid.data() + base, width, rows, &frontier, &marks, &source);
    const int own = p * page_height - y0;
    gutter_bits.for_each_and(gutter_bits, own, own + page_height, [&](size_t i) {
      if (source[i] != kNone) gutter.push_back({uint32_t(base + i), uint32_t(base + source[i])});
    });
  }
  return gutter;
}

// Metres per unit uv, area-weighted, of the mesh's UVs over a width x height grid: the texel
// size the layout has.
float uv_texel_size(const Mesh& mesh, int width, int height) {
  double surface = 0, texels = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const glm::dvec2 a = texel_coords(mesh.uvs[mesh.indices[3 * t]], width, height);
    const glm::dvec2 b = texel_coords(mesh.uvs[mesh.indices[3 * t + 1]], width, height);
    const glm::dvec2 c = texel_coords(mesh.uvs[mesh.indices[3 * t + 2]], width, height);
    surface += mesh.area(t);
    texels += 0.5 * std::abs(edge(a, b, c));
  }
  return texels > 0 ? float(std::sqrt(surface / texels)) : 0.f;
}

// ---------------------------------------------------------------------------------------------
// Generated atlas


Result<Atlas> generate_atlas(const Mesh& mesh, const AtlasOptions& options, const ProgressFn& progress) {
  auto cancelled = [&](float f) { return progress && !progress("atlas", f); };
  auto t0 = Clock::now();
  auto clean = clean_mesh(mesh);
  if (!clean) return Status::error("atlas: " + clean.message());
  const CleanReport& cr = clean->report;
  if (cr.degenerate_triangles || cr.invalid_triangles) {
    std::ostringstream os;
    os << "atlas: dropped " << cr.degenerate_triangles + cr.invalid_triangles << " of " << cr.input_triangles
       << " triangles (" << cr.degenerate_triangles << " degenerate, " << cr.invalid_triangles << " invalid)";
    log_warning(os.str());
  }
  const double clean_s = seconds_since(t0);
  if (cancelled(0.1f)) return Status::error("atlas: cancelled");
  t0 = Clock::now();
  uint32_t chart_count = 0;
  const std::vector<uint32_t> chart_of = segment_charts(*clean, options.segment, &chart_count);
  const double segment_s = seconds_since(t0);
  if (cancelled(0.3f)) return Status::error("atlas: cancelled");
  t0 = Clock::now();
  ParameterizeReport preport;
  auto charts = parameterize_charts(*clean, chart_of, chart_count, options.parameterize, &preport);
  if (!charts) return Status::error("atlas: " + charts.message());
  const double parameterize_s = seconds_since(t0);
  if (cancelled(0.6f)) return Status::error("atlas: cancelled");
  t0 = Clock::now();
  PackOptions po;
  po.texel_size = options.texel_size;
  po.resolution = options.resolution;
  po.padding = options.padding;
  po.max_size = options.max_size;
  po.rotate = options.rotate_charts;
  ProgressFn pack_progress;
  if (progress) pack_progress = [&](const char* stage, float f) { return progress(stage, f); };
  auto packed = pack_charts(*charts, po, pack_progress);
  const size_t kept = clean->source_triangle.size();
  if (!packed) return Status::error("atlas: " + packed.message());
  {
    std::ostringstream os;
    os << "atlas: " << kept << " triangles, " << chart_count << " segments -> " << charts->size() << " charts ("
       << preport.orthographic << " orthographic, " << preport.conformal << " conformal, " << preport.splits
       << " splits); " << packed->pages << " page(s) of " << packed->width << "x" << packed->height
       << " at " << packed->texel_size << " m per texel; clean " << clean_s << " s, segment " << segment_s
       << " s, parameterise " << parameterize_s << " s, pack " << seconds_since(t0) << " s";
    log_info(os.str());
  }

  Atlas atlas;
  atlas.timings.clean = clean_s;
  atlas.timings.segment = segment_s;
  atlas.timings.parameterize = parameterize_s;
  atlas.width = packed->width;
  atlas.page_height = packed->height;
  atlas.pages = packed->pages;
  atlas.height = packed->height * packed->pages;
  atlas.texel_size = packed->texel_size;
  atlas.padding = options.padding;
  atlas.generated_uvs = true;
  atlas.chart_count = uint32_t(charts->size());
  atlas.source_triangle = clean->source_triangle;
  atlas.triangle_chart.assign(kept, kNone);
  Mesh& out = atlas.mesh;
  const bool normals = mesh.has_normals();
  std::vector<std::array<uint32_t, 3>> corners(kept);
  // Vertices are shared inside a chart (one per input vertex and chart) and split between
  // charts; `stamp` marks the chart that last used an input vertex.
  std::vector<uint32_t> stamp(mesh.vertex_count(), kNone), vertex_id(mesh.vertex_count(), kNone);
  const double inv_ts = 1.0 / double(packed->texel_size);
  const double grid_w = atlas.width, grid_h = atlas.height;
  for (size_t c = 0; c < charts->size(); ++c) {
    const Chart& chart = (*charts)[c];
    const ChartPlacement& pl = packed->placements[c];
    const glm::dmat2 m(pl.transform);
    const glm::dvec2 offset = glm::dvec2(pl.offset) + glm::dvec2(0, double(pl.page) * atlas.page_height);
    for (size_t i = 0; i < chart.triangles.size(); ++i) {
      const uint32_t t = chart.triangles[i];
      if (t >= kept || atlas.triangle_chart[t] != kNone)
        return Status::error("atlas: internal: chart " + std::to_string(c) + " lists triangle " +
                             std::to_string(t) + " out of range or twice");
      atlas.triangle_chart[t] = uint32_t(c);
      const uint32_t src = clean->source_triangle[t];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.indices[3 * size_t(src) + size_t(k)];
        const glm::dvec2 q = offset + m * glm::dvec2(chart.uv[3 * i + size_t(k)]) * inv_ts;
        const glm::vec2 uv(float(q.x / grid_w), float(q.y / grid_h));
        if (stamp[v] != uint32_t(c) || out.uvs[vertex_id[v]] != uv) {
          stamp[v] = uint32_t(c);
          vertex_id[v] = uint32_t(out.positions.size());
          out.positions.push_back(mesh.positions[v]);
          if (normals) out.normals.push_back(mesh.normals[v]);
          out.uvs.push_back(uv);
        }
        corners[t][size_t(k)] = vertex_id[v];
      }
    }
  }
  for (size_t t = 0; t < kept; ++t)
    if (atlas.triangle_chart[t] == kNone)
      return Status::error("atlas: internal: triangle " + std::to_string(t) + " is in no chart");
  out.indices.reserve(3 * kept);
  for (const auto& tri : corners) out.indices.insert(out.indices.end(), tri.begin(), tri.end());
  if (clean->mesh.materials.size() == kept) out.materials = clean->mesh.materials;
  atlas.timings.pack = seconds_since(t0);  // packing and the atlas mesh
  return atlas;
}

}  // namespace

Result<Atlas> build_atlas(const Mesh& mesh, const AtlasOptions& options, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  MACHTEX_RETURN_IF_ERROR(validate(mesh, "atlas"));
  if (mesh.triangle_count() == 0) return Status::error("atlas: the mesh has no triangles");
  if (!(options.texel_size >= 0) || !std::isfinite(options.texel_size) ||
      (options.texel_size == 0 && options.resolution <= 0))
    return Status::error("atlas: the texel size must be a positive number of metres (or give a resolution)");
  if (options.resolution < 0) return Status::error("atlas: the resolution must be a positive number of texels");
  if (options.max_size <= 0) return Status::error("atlas: the maximum page size must be a positive number of texels");
  if (options.padding < 0) return Status::error("atlas: the padding must not be negative");
  if (options.texel_size == 0 && options.resolution > options.max_size)
    return Status::error("atlas: the resolution " + std::to_string(options.resolution) +
                         " exceeds the maximum page size " + std::to_string(options.max_size));

  Result<Atlas> result = Status::error("atlas: not built");
  std::string why;
  if (options.uv != UvPolicy::generate) {
    int w = 0, h = 0;
    Status usable = Status::ok();
    if (!mesh.has_uvs()) {
      usable = Status::error("the mesh has no texture coordinates");
    } else {
      if (options.texel_size > 0) resolution_for_uvs(mesh, options.texel_size, &w, &h);
      else w = h = options.resolution;
      if (w == 0 || h == 0) usable = Status::error("the texture coordinates have no area");
      else if (w > options.max_size || h > options.max_size)
        usable = Status::error("the texture coordinates need " + std::to_string(w) + "x" +
                               std::to_string(h) + " texels at this texel size, over the maximum " +
                               std::to_string(options.max_size));
      else usable = check_uvs(mesh, w, h);
    }
    if (usable) {
      Atlas atlas;
      atlas.width = w;
      atlas.height = atlas.page_height = h;
      atlas.pages = 1;
      atlas.texel_size = options.texel_size > 0 ? options.texel_size : uv_texel_size(mesh, w, h);
      atlas.mesh = mesh;
      atlas.source_triangle.resize(mesh.triangle_count());
      std::iota(atlas.source_triangle.begin(), atlas.source_triangle.end(), 0u);
      atlas.triangle_chart = uv_charts(mesh, &atlas.chart_count);
      result = std::move(atlas);
    } else if (options.uv == UvPolicy::keep) {
      return Status::error("atlas: cannot keep the mesh's UVs: " + usable.message());
    } else {
      why = usable.message();
    }
  }
  if (!result) {
    result = generate_atlas(mesh, options, progress);
    if (!result) return result;
    if (!why.empty()) {
      result->uv_note = why;
      // A mesh without UVs is the usual case; UVs that cannot be used deserve a warning.
      if (mesh.has_uvs()) log_warning("atlas: generating an atlas because " + why);
      else log_info("atlas: generating an atlas because " + why);
    }
  }
  Atlas& atlas = *result;
  const auto t0 = std::chrono::steady_clock::now();
  detail::HugeArray<uint32_t> texel_triangle;
  atlas.texels = texel_samples(atlas.mesh, atlas.width, atlas.height, nullptr, &atlas.valid, &texel_triangle);
  if (atlas.texels.empty()) return Status::error("atlas: no texel centre falls on the mesh");
  const double raster_s = seconds_since(t0);
  atlas.gutter = gutter_texels(atlas.mesh, atlas.triangle_chart, atlas.width, atlas.page_height, atlas.pages,
                               texel_triangle, atlas.valid, std::max(atlas.padding, 1));
  const auto end = std::chrono::steady_clock::now();
  atlas.timings.texels = std::chrono::duration<double>(end - t0).count();
  atlas.timings.gutter = atlas.timings.texels - raster_s;
  atlas.timings.total = std::chrono::duration<double>(end - start).count();
  log_info("atlas: " + std::to_string(atlas.texels.size()) + " texels in " + std::to_string(raster_s) + " s, " +
           std::to_string(atlas.gutter.size()) + " gutter texels in " + std::to_string(atlas.timings.gutter) +
           " s");
  return result;
}

}  // namespace machtex
