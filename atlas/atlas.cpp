// Texel grid over the proxy (issue 2's first atlas): the mesh's UVs when valid, else a simple
// chart-growing, orthographic-projection, shelf-packing fallback. The automatic atlas with
// conformal charts and a seam map replaces the fallback in a later issue.

#include "atlas/atlas.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <numeric>
#include <queue>
#include <sstream>
#include <unordered_map>

#include "runtime/log.h"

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

// Calls fn(x, y, barycentric) for every texel centre inside the triangle (texel coordinates).
template <class Fn>
void for_each_texel(glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 p2, int width, int height, Fn&& fn) {
  double area = edge(p0, p1, p2);
  if (!(std::abs(area) > 0)) return;
  bool swapped = false;
  if (area < 0) {
    std::swap(p1, p2);
    area = -area;
    swapped = true;
  }
  const int x0 = std::max(0, int(std::floor(std::min({p0.x, p1.x, p2.x}) - 0.5)));
  const int x1 = std::min(width - 1, int(std::ceil(std::max({p0.x, p1.x, p2.x}) - 0.5)));
  const int y0 = std::max(0, int(std::floor(std::min({p0.y, p1.y, p2.y}) - 0.5)));
  const int y1 = std::min(height - 1, int(std::ceil(std::max({p0.y, p1.y, p2.y}) - 0.5)));
  const bool tl0 = is_top_left(p1, p2), tl1 = is_top_left(p2, p0), tl2 = is_top_left(p0, p1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const glm::dvec2 c(x + 0.5, y + 0.5);
      const double w0 = edge(p1, p2, c), w1 = edge(p2, p0, c), w2 = edge(p0, p1, c);
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      if ((w0 == 0 && !tl0) || (w1 == 0 && !tl1) || (w2 == 0 && !tl2)) continue;
      glm::dvec3 b(w0 / area, w1 / area, w2 / area);
      if (swapped) std::swap(b.y, b.z);
      fn(x, y, b);
    }
  }
}

glm::dvec2 texel_coords(const glm::vec2& uv, int width, int height) {
  return {double(uv.x) * width, double(uv.y) * height};
}

}  // namespace

std::vector<TexelSample> rasterize_texels(const Mesh& mesh, int width, int height, size_t* overlaps) {
  std::vector<int32_t> owner(size_t(width) * height, -1);
  std::vector<TexelSample> samples;
  size_t overlap_count = 0;
  const bool normals = mesh.has_normals();
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1], i2 = mesh.indices[3 * t + 2];
    const glm::vec3 fn = mesh.face_normal(t);
    const float fl = glm::length(fn);
    if (!(fl > 0)) continue;  // zero-area triangles own no texels
    const glm::vec3 face_n = fn / fl;
    for_each_texel(texel_coords(mesh.uvs[i0], width, height), texel_coords(mesh.uvs[i1], width, height),
                   texel_coords(mesh.uvs[i2], width, height), width, height,
                   [&](int x, int y, const glm::dvec3& b) {
                     const size_t k = size_t(y) * width + x;
                     if (owner[k] >= 0) {
                       ++overlap_count;
                       return;
                     }
                     owner[k] = int32_t(samples.size());
                     TexelSample s;
                     s.texel = uint32_t(k);
                     s.triangle = uint32_t(t);
                     s.barycentric = glm::vec3(b);
                     s.position = glm::vec3(b.x * glm::dvec3(mesh.positions[i0]) +
                                            b.y * glm::dvec3(mesh.positions[i1]) +
                                            b.z * glm::dvec3(mesh.positions[i2]));
                     glm::vec3 n = face_n;
                     if (normals) {
                       glm::vec3 vn = float(b.x) * mesh.normals[i0] + float(b.y) * mesh.normals[i1] +
                                      float(b.z) * mesh.normals[i2];
                       const float l = glm::length(vn);
                       // Vertex normals that disagree with the winding are not trusted.
                       if (l > 0 && glm::dot(vn, face_n) > 0) n = vn / l;
                     }
                     s.normal = n;
                     samples.push_back(s);
                   });
  }
  std::sort(samples.begin(), samples.end(),
            [](const TexelSample& a, const TexelSample& b) { return a.texel < b.texel; });
  if (overlaps) *overlaps = overlap_count;
  return samples;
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
  size_t overlaps = 0;
  rasterize_texels(mesh, width, height, &overlaps);
  if (overlaps) return Status::error(std::to_string(overlaps) + " texels are covered by more than one triangle");
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------
// Fallback atlas

namespace {

struct Chart {
  std::vector<uint32_t> triangles;
  std::vector<glm::dvec2> corner_uv;  // 3 per triangle, texel units, chart-local
  glm::dvec2 size{0};                 // extent in texels
  glm::ivec2 offset{0};               // placement in the atlas
};

struct PositionKey {
  float x, y, z;
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash {
  size_t operator()(const PositionKey& k) const {
    uint32_t a, b, c;
    std::memcpy(&a, &k.x, 4); std::memcpy(&b, &k.y, 4); std::memcpy(&c, &k.z, 4);
    return size_t(a) * 73856093u ^ size_t(b) * 19349663u ^ size_t(c) * 83492791u;
  }
};

// Triangle adjacency over welded positions (so split vertices do not cut charts).
std::vector<std::vector<uint32_t>> triangle_neighbours(const Mesh& mesh) {
  std::unordered_map<PositionKey, uint32_t, PositionHash> weld;
  std::vector<uint32_t> id(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    id[i] = weld.emplace(PositionKey{p.x, p.y, p.z}, uint32_t(weld.size())).first->second;
  }
  std::unordered_map<uint64_t, std::vector<uint32_t>> edges;
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      uint64_t a = id[mesh.indices[3 * t + k]], b = id[mesh.indices[3 * t + (k + 1) % 3]];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      edges[(a << 32) | b].push_back(uint32_t(t));
    }
  std::vector<std::vector<uint32_t>> nb(mesh.triangle_count());
  for (auto& [key, tris] : edges)
    for (uint32_t a : tris)
      for (uint32_t b : tris)
        if (a != b) nb[a].push_back(b);
  for (auto& v : nb) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return nb;
}

// Orthographic projection of the chart's triangles onto the plane of its area-weighted normal,
// in texel units, aligned with the principal axes of its points.
void project_chart(const Mesh& mesh, float texel_size, Chart* chart) {
  glm::dvec3 n(0);
  for (uint32_t t : chart->triangles) n += glm::dvec3(mesh.face_normal(t));
  if (glm::length(n) < 1e-30) n = glm::dvec3(0, 0, 1);
  n = glm::normalize(n);
  glm::dvec3 a = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  glm::dvec3 u = glm::normalize(glm::cross(a, n)), v = glm::cross(n, u);
  // Principal axes in the plane.
  std::vector<glm::dvec2> pts;
  for (uint32_t t : chart->triangles)
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p(mesh.positions[mesh.indices[3 * t + k]]);
      pts.push_back({glm::dot(p, u), glm::dot(p, v)});
    }
  glm::dvec2 mean(0);
  for (auto& p : pts) mean += p;
  mean /= double(pts.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (auto& p : pts) {
    const glm::dvec2 d = p - mean;
    sxx += d.x * d.x; sxy += d.x * d.y; syy += d.y * d.y;
  }
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  const double ca = std::cos(angle), sa = std::sin(angle);
  glm::dvec2 lo(1e300), hi(-1e300);
  chart->corner_uv.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const glm::dvec2 d = pts[i] - mean;
    // Image rows grow downward: negate the second axis so the chart image is not mirrored. A
    // triangle counter-clockwise from the front then has negative edge() area in texel space.
    const glm::dvec2 q(ca * d.x + sa * d.y, -(-sa * d.x + ca * d.y));
    chart->corner_uv[i] = q / double(texel_size);
    lo = glm::min(lo, chart->corner_uv[i]);
    hi = glm::max(hi, chart->corner_uv[i]);
  }
  for (auto& q : chart->corner_uv) q -= lo;
  chart->size = hi - lo;
}

// True when two triangles of the chart claim one texel centre or a triangle is flipped.
bool chart_overlaps(const Chart& chart) {
  const int w = int(std::ceil(chart.size.x)) + 2, h = int(std::ceil(chart.size.y)) + 2;
  if (double(w) * h > 64e6) return true;  // absurdly large: split
  std::vector<uint8_t> claimed(size_t(w) * h, 0);
  bool overlap = false;
  for (size_t i = 0; i < chart.triangles.size() && !overlap; ++i) {
    const glm::dvec2 a = chart.corner_uv[3 * i] + 1.0, b = chart.corner_uv[3 * i + 1] + 1.0,
                     c = chart.corner_uv[3 * i + 2] + 1.0;
    if (edge(a, b, c) > 0) return true;  // flipped (see project_chart)
    for_each_texel(a, b, c, w, h, [&](int x, int y, const glm::dvec3&) {
      uint8_t& m = claimed[size_t(y) * w + x];
      if (m) overlap = true;
      m = 1;
    });
  }
  return overlap;
}

}  // namespace

namespace {

Result<Atlas> generate_atlas(const Mesh& mesh, const AtlasOptions& options) {
  const size_t tri_count = mesh.triangle_count();
  std::vector<glm::vec3> normals(tri_count);
  std::vector<double> areas(tri_count);
  size_t degenerate = 0;
  for (size_t t = 0; t < tri_count; ++t) {
    glm::vec3 n = mesh.face_normal(t);
    areas[t] = 0.5 * glm::length(n);
    normals[t] = areas[t] > 0 ? glm::normalize(n) : glm::vec3(0);
    if (!(areas[t] > 0)) ++degenerate;
  }
  if (degenerate == tri_count) return Status::error("atlas: every triangle has zero area");
  if (degenerate) log_warning("atlas: " + std::to_string(degenerate) + " zero-area triangles get no texels");

  // Grow charts from the largest unassigned triangle over near-coplanar neighbours.
  const auto nb = triangle_neighbours(mesh);
  std::vector<uint32_t> order(tri_count);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return areas[a] > areas[b]; });
  const float cos_limit = std::cos(options.chart_angle * float(M_PI) / 180.f);
  std::vector<int32_t> chart_of(tri_count, -1);
  std::vector<Chart> charts;
  for (uint32_t seed : order) {
    if (chart_of[seed] >= 0 || !(areas[seed] > 0)) continue;
    Chart chart;
    const int32_t id = int32_t(charts.size());
    std::queue<uint32_t> q;
    q.push(seed);
    chart_of[seed] = id;
    while (!q.empty()) {
      const uint32_t t = q.front();
      q.pop();
      chart.triangles.push_back(t);
      for (uint32_t o : nb[t]) {
        if (chart_of[o] >= 0 || !(areas[o] > 0)) continue;
        if (glm::dot(normals[o], normals[seed]) < cos_limit) continue;
        chart_of[o] = id;
        q.push(o);
      }
    }
    std::sort(chart.triangles.begin(), chart.triangles.end());
    charts.push_back(std::move(chart));
  }
  // Zero-area triangles join a one-triangle chart of their own (they own no texels).
  std::vector<Chart> final_charts;
  for (Chart& c : charts) {
    project_chart(mesh, options.texel_size, &c);
    if (c.triangles.size() > 1 && chart_overlaps(c)) {
      for (uint32_t t : c.triangles) {
        Chart single;
        single.triangles = {t};
        project_chart(mesh, options.texel_size, &single);
        final_charts.push_back(std::move(single));
      }
    } else {
      final_charts.push_back(std::move(c));
    }
  }
  for (size_t t = 0; t < tri_count; ++t)
    if (!(areas[t] > 0)) {
      Chart single;
      single.triangles = {uint32_t(t)};
      single.corner_uv.assign(3, glm::dvec2(0));
      final_charts.push_back(std::move(single));
    }

  // Shelf packing, tallest first. Each chart occupies its extent rounded up plus padding.
  const int pad = std::max(0, options.padding);
  double total_area = 0;
  int widest = 0;
  for (const Chart& c : final_charts) {
    const int w = int(std::ceil(c.size.x)) + 1 + pad, h = int(std::ceil(c.size.y)) + 1 + pad;
    total_area += double(w) * h;
    widest = std::max(widest, w);
  }
  const int atlas_w = std::max(widest + pad, int(std::ceil(std::sqrt(total_area) * 1.05)) + pad);
  std::vector<size_t> by_height(final_charts.size());
  std::iota(by_height.begin(), by_height.end(), size_t(0));
  std::stable_sort(by_height.begin(), by_height.end(), [&](size_t a, size_t b) {
    return final_charts[a].size.y > final_charts[b].size.y;
  });
  int x = pad, y = pad, shelf = 0;
  for (size_t i : by_height) {
    Chart& c = final_charts[i];
    const int w = int(std::ceil(c.size.x)) + 1, h = int(std::ceil(c.size.y)) + 1;
    if (x + w + pad > atlas_w) {
      x = pad;
      y += shelf + pad;
      shelf = 0;
    }
    c.offset = {x, y};
    x += w + pad;
    shelf = std::max(shelf, h);
  }
  const int atlas_h = y + shelf + pad;
  if (atlas_w > options.max_size || atlas_h > options.max_size) {
    std::ostringstream os;
    os << "atlas: " << atlas_w << "x" << atlas_h << " texels at texel size " << options.texel_size
       << " m exceeds the maximum " << options.max_size << "; use a larger --texel-size";
    return Status::error(os.str());
  }

  Atlas atlas;
  atlas.width = atlas_w;
  atlas.height = atlas_h;
  atlas.texel_size = options.texel_size;
  atlas.generated_uvs = true;
  Mesh& out = atlas.mesh;
  const bool normals_in = mesh.has_normals();
  const bool materials_in = mesh.materials.size() == tri_count;
  std::vector<uint32_t> triangle_order;
  std::vector<std::array<uint32_t, 3>> new_indices(tri_count);
  for (const Chart& c : final_charts) {
    // Vertices are shared inside a chart and split between charts.
    std::unordered_map<uint32_t, uint32_t> local;
    for (size_t i = 0; i < c.triangles.size(); ++i) {
      const uint32_t t = c.triangles[i];
      for (int k = 0; k < 3; ++k) {
        const uint32_t src = mesh.indices[3 * t + k];
        auto [it, inserted] = local.emplace(src, uint32_t(out.positions.size()));
        if (inserted) {
          out.positions.push_back(mesh.positions[src]);
          if (normals_in) out.normals.push_back(mesh.normals[src]);
          const glm::dvec2 q = c.corner_uv[3 * i + k] + glm::dvec2(c.offset) + 0.5;
          out.uvs.push_back(glm::vec2(float(q.x / atlas_w), float(q.y / atlas_h)));
        }
        new_indices[t][k] = it->second;
      }
    }
  }
  // Keep the input's triangle order, so triangle ids stay meaningful to the caller.
  for (size_t t = 0; t < tri_count; ++t)
    for (int k = 0; k < 3; ++k) out.indices.push_back(new_indices[t][k]);
  if (materials_in) out.materials = mesh.materials;
  return atlas;
}

}  // namespace

Result<Atlas> build_atlas(const Mesh& mesh, const AtlasOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate(mesh, "atlas"));
  if (mesh.triangle_count() == 0) return Status::error("atlas: the mesh has no triangles");
  if (!(options.texel_size > 0) || !std::isfinite(options.texel_size))
    return Status::error("atlas: the texel size must be a positive number of metres");

  Result<Atlas> result = Status::error("atlas: not built");
  std::string why;
  if (options.uv != UvPolicy::generate) {
    int w = 0, h = 0;
    Status usable = Status::ok();
    if (!mesh.has_uvs()) {
      usable = Status::error("the mesh has no texture coordinates");
    } else {
      resolution_for_uvs(mesh, options.texel_size, &w, &h);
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
      atlas.height = h;
      atlas.texel_size = options.texel_size;
      atlas.mesh = mesh;
      result = std::move(atlas);
    } else if (options.uv == UvPolicy::keep) {
      return Status::error("atlas: cannot keep the mesh's UVs: " + usable.message());
    } else {
      why = usable.message();
    }
  }
  if (!result) {
    result = generate_atlas(mesh, options);
    if (!result) return result;
    if (!why.empty()) {
      result->uv_note = why;
      log_warning("atlas: generating an atlas because " + why);
    }
  }
  Atlas& atlas = *result;
  atlas.texels = rasterize_texels(atlas.mesh, atlas.width, atlas.height);
  atlas.valid.assign(size_t(atlas.width) * atlas.height, 0);
  for (const TexelSample& s : atlas.texels) atlas.valid[s.texel] = 1;
  if (atlas.texels.empty()) return Status::error("atlas: no texel centre falls on the mesh");
  return result;
}

}  // namespace machtex
