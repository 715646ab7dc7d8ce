#include "common/mesh_generators.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace machtex::test {

namespace {

constexpr float kPi = 3.14159265358979323846f;

// splitmix64: a tiny deterministic generator, identical on every standard library.
struct Rng {
  uint64_t state;
  explicit Rng(uint64_t seed) : state(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) / float(1ull << 24); }  // [0, 1)
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  glm::vec3 unit_vector() {
    for (;;) {
      const glm::vec3 v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      const float l = glm::length(v);
      if (l > 0.1f && l <= 1.f) return v / l;
    }
  }
};

// A sum of plane waves: smooth, band-limited noise.
struct Waves {
  struct Wave {
    glm::vec3 direction;
    float frequency, phase, amplitude;
  };
  std::vector<Wave> waves;
  float operator()(const glm::vec3& p) const {
    float s = 0;
    for (const Wave& w : waves) s += w.amplitude * std::sin(w.frequency * glm::dot(w.direction, p) + w.phase);
    return s;
  }
};

// Octaves of `per_octave` random waves; octave o has frequency base * 2^o and amplitude
// amplitude * falloff^o.
Waves make_waves(Rng& rng, int octaves, int per_octave, float base_frequency, float amplitude,
                 float falloff, bool planar = false) {
  Waves w;
  for (int o = 0; o < octaves; ++o)
    for (int k = 0; k < per_octave; ++k) {
      glm::vec3 d = rng.unit_vector();
      if (planar) {
        d.z = 0;
        d = glm::length(d) > 1e-3f ? glm::normalize(d) : glm::vec3(1, 0, 0);
      }
      w.waves.push_back({d, base_frequency * float(1 << o) * rng.uniform(0.8f, 1.25f),
                         rng.uniform(0, 2 * kPi),
                         amplitude * std::pow(falloff, float(o)) / std::sqrt(float(per_octave))});
    }
  return w;
}

// Geometric normal (length = twice the area); local so the generators need only Mesh's inline
// members (every test suite compiles this file, not all of them link the geometry library).
glm::vec3 normal_of(const Mesh& m, size_t t) {
  return glm::cross(m.vertex(t, 1) - m.vertex(t, 0), m.vertex(t, 2) - m.vertex(t, 0));
}

// Orients every triangle outward from the origin (for star-shaped closed surfaces).
void orient_outward(Mesh* m) {
  for (size_t t = 0; t < m->triangle_count(); ++t) {
    const glm::vec3 c = (m->vertex(t, 0) + m->vertex(t, 1) + m->vertex(t, 2)) / 3.f;
    if (glm::dot(normal_of(*m, t), c) < 0) std::swap(m->indices[3 * t + 1], m->indices[3 * t + 2]);
  }
}

void add_quad(Mesh* m, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {  // a b c d counter-clockwise
  m->indices.insert(m->indices.end(), {a, b, c, a, c, d});
}

// Drops vertices no triangle uses.
void compact(Mesh* m) {
  std::vector<uint32_t> remap(m->positions.size(), UINT32_MAX);
  std::vector<glm::vec3> positions;
  for (uint32_t& i : m->indices) {
    if (remap[i] == UINT32_MAX) {
      remap[i] = uint32_t(positions.size());
      positions.push_back(m->positions[i]);
    }
    i = remap[i];
  }
  m->positions = std::move(positions);
}

// Appends a closed or open piece to `m`: `corners` and triangles on them, each wound so that its
// normal points away from `inside` (the pieces are convex, or a roof seen from below).
void append_piece(Mesh* m, const std::vector<glm::vec3>& corners, const std::vector<uint32_t>& triangles,
                  const glm::vec3& inside) {
  const uint32_t base = uint32_t(m->positions.size());
  m->positions.insert(m->positions.end(), corners.begin(), corners.end());
  for (size_t i = 0; i < triangles.size(); i += 3) {
    uint32_t a = base + triangles[i], b = base + triangles[i + 1], c = base + triangles[i + 2];
    const glm::vec3 pa = m->positions[a], pb = m->positions[b], pc = m->positions[c];
    if (glm::dot(glm::cross(pb - pa, pc - pa), (pa + pb + pc) / 3.f - inside) < 0) std::swap(b, c);
    m->indices.insert(m->indices.end(), {a, b, c});
  }
}

// A box around `centre` with half-extents `half` along `along` (unit, horizontal), y and their
// cross product: 8 corners, 12 triangles.
void append_box(Mesh* m, const glm::vec3& centre, const glm::vec3& along, const glm::vec3& half) {
  const glm::vec3 up(0, 1, 0), across = glm::cross(along, up);
  std::vector<glm::vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.push_back(centre + (i & 1 ? 1.f : -1.f) * half.x * along + (i & 2 ? 1.f : -1.f) * half.y * up +
                      (i & 4 ? 1.f : -1.f) * half.z * across);
  // Faces -along, +along, -y, +y, -across, +across, each a quad split in two.
  std::vector<uint32_t> triangles;
  for (const std::array<uint32_t, 4>& q : {std::array<uint32_t, 4>{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}})
    triangles.insert(triangles.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  append_piece(m, corners, triangles, centre);
}

// Corner k of a regular octagon of circumradius r around the y axis at height y (a flat side
// faces +z).
glm::vec3 octagon_corner(int k, float r, float y) {
  const float a = kPi / 8 + kPi / 4 * float(k % 8);
  return {r * std::sin(a), y, r * std::cos(a)};
}

// A closed octagonal prism from y0 to y1: 16 corners, 8 side quads and two caps fanned from
// one corner, 28 triangles.
void append_octagonal_prism(Mesh* m, float r, float y0, float y1) {
  std::vector<glm::vec3> corners;
  for (float y : {y0, y1})
    for (int k = 0; k < 8; ++k) corners.push_back(octagon_corner(k, r, y));
  std::vector<uint32_t> triangles;
  for (uint32_t k = 0; k < 8; ++k) {
    const uint32_t n = (k + 1) % 8;
    triangles.insert(triangles.end(), {k, n, 8 + n, k, 8 + n, 8 + k});
  }
  for (uint32_t cap : {0u, 8u})
    for (uint32_t k = 1; k + 1 < 8; ++k) triangles.insert(triangles.end(), {cap, cap + k, cap + k + 1});
  append_piece(m, corners, triangles, glm::vec3(0, (y0 + y1) / 2, 0));
}

}  // namespace

Mesh plane_grid(int nx, int ny, float width, float height) {
  nx = std::max(1, nx);
  ny = std::max(1, ny);
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.positions.push_back({width * i / nx, height * j / ny, 0.f});
  auto id = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) add_quad(&m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  return m;
}

Mesh box(float size) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back(size * glm::vec3(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)));
  m.indices = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
               2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  return m;
}

Mesh sphere(int subdivisions, float radius) {
  const float t = (1.f + std::sqrt(5.f)) / 2.f;
  Mesh m;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.indices = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2,
               10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5,
               2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
  for (glm::vec3& p : m.positions) p = glm::normalize(p);
  for (int s = 0; s < std::max(0, subdivisions); ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoint;
    auto mid = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      const uint32_t id = uint32_t(m.positions.size());
      m.positions.push_back(glm::normalize(m.positions[a] + m.positions[b]));
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<uint32_t> next;
    next.reserve(m.indices.size() * 4);
    for (size_t i = 0; i < m.indices.size(); i += 3) {
      const uint32_t a = m.indices[i], b = m.indices[i + 1], c = m.indices[i + 2];
      const uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    m.indices = std::move(next);
  }
  for (glm::vec3& p : m.positions) p *= radius;
  orient_outward(&m);
  return m;
}

Mesh torus(int major_segments, int minor_segments, float major_radius, float minor_radius) {
  const int nu = std::max(3, major_segments), nv = std::max(3, minor_segments);
  Mesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const float u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      const float r = major_radius + minor_radius * std::cos(v);
      m.positions.push_back({r * std::cos(u), r * std::sin(u), minor_radius * std::sin(v)});
    }
  auto id = [&](int i, int j) { return uint32_t((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) add_quad(&m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  return m;
}

Mesh bumpy_blob(int subdivisions, float amplitude, uint32_t seed) {
  Mesh m = sphere(subdivisions, 1.f);
  Rng rng(seed);
  const Waves w = make_waves(rng, 2, 4, 2.f, amplitude, 0.5f);
  for (glm::vec3& p : m.positions) p *= std::max(0.3f, 1.f + w(p));
  orient_outward(&m);
  return m;
}

Mesh triangle_soup(int pieces, uint32_t seed) {
  Rng rng(seed);
  Mesh m;
  for (int i = 0; i < pieces; ++i) {
    const glm::vec3 centre(rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(0, 10));
    const float size = rng.uniform(0.05f, 0.5f);
    glm::vec3 p[3];
    for (;;) {
      for (glm::vec3& q : p) q = centre + size * rng.unit_vector();
      const glm::vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      if (glm::length(n) > 0.2f * size * size) break;  // not a needle
    }
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
  }
  return m;
}

Mesh open_cylinder(int segments, int rings, float radius, float height, float sweep) {
  segments = std::max(1, segments);
  rings = std::max(1, rings);
  Mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const float a = sweep * i / segments;
      m.positions.push_back({radius * std::cos(a), radius * std::sin(a), height * j / rings});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (segments + 1) + i); };
  // Outward: the angle grows counter-clockwise around +z, z grows upward.
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) add_quad(&m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  return m;
}

Mesh nonmanifold_fan(int blades) {
  blades = std::max(3, blades);
  Mesh m;
  m.positions = {{0, 0, 0}, {0, 0, 1}};
  for (int b = 0; b < blades; ++b) {
    const float a = 2 * kPi * b / blades;
    const uint32_t c = uint32_t(m.positions.size());
    m.positions.push_back({std::cos(a), std::sin(a), 1.f});
    m.positions.push_back({std::cos(a), std::sin(a), 0.f});
    // Triangle (0, c, 1) lies on the shared edge 0-1.
    m.indices.insert(m.indices.end(), {0, c + 1, c, 0, c, 1});
  }
  // Two square pyramids, apex to apex at (3, 0, 0): a non-manifold vertex.
  const uint32_t apex = uint32_t(m.positions.size());
  m.positions.push_back({3, 0, 0});
  for (float dir : {-1.f, 1.f}) {
    const uint32_t base = uint32_t(m.positions.size());
    for (int k = 0; k < 4; ++k) {
      const float a = kPi / 2 * k;
      m.positions.push_back({3 + 0.5f * std::cos(a), 0.5f * std::sin(a), dir});
    }
    for (int k = 0; k < 4; ++k) m.indices.insert(m.indices.end(), {apex, base + uint32_t(k), base + uint32_t((k + 1) % 4)});
    m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
  }
  // Orient the pyramids outward from their own centres.
  for (size_t t = 2 * size_t(blades); t < m.triangle_count(); ++t) {
    const glm::vec3 c = (m.vertex(t, 0) + m.vertex(t, 1) + m.vertex(t, 2)) / 3.f;
    const glm::vec3 centre(3, 0, c.z > 0 ? 0.5f : -0.5f);
    if (glm::dot(normal_of(m, t), c - centre) < 0) std::swap(m.indices[3 * t + 1], m.indices[3 * t + 2]);
  }
  return m;
}

Mesh terrain_with_holes(int target_triangles, uint32_t seed) {
  const int cells = std::max(2, int(std::lround(std::sqrt(std::max(8, target_triangles) / 2.0))));
  const float size = 100.f, cell = size / cells;
  Rng rng(seed);
  const Waves hills = make_waves(rng, 5, 3, 2 * kPi / 60.f, 6.f, 0.4f, true);
  struct Hole {
    glm::vec2 centre;
    float radius;
  };
  std::vector<Hole> holes;
  for (int i = 0; i < 6; ++i) holes.push_back({{rng.uniform(10, 90), rng.uniform(10, 90)}, rng.uniform(3, 9)});
  Mesh m;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      const glm::vec3 p(cell * i, cell * j, 0.f);
      const float jitter = 0.03f * cell * rng.uniform(-1, 1);
      m.positions.push_back({p.x, p.y, hills(p) + jitter});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (cells + 1) + i); };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const glm::vec2 c(cell * (i + 0.5f), cell * (j + 0.5f));
      bool in_hole = false;
      for (const Hole& h : holes) in_hole |= glm::length(c - h.centre) < h.radius;
      if (!in_hole) add_quad(&m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
    }
  compact(&m);
  return m;
}

Mesh noisy_closed_surface(int target_triangles, uint32_t seed) {
  const int n = std::max(1, int(std::lround(std::sqrt(std::max(12, target_triangles) / 12.0))));
  Rng rng(seed);
  const Waves bumps = make_waves(rng, 5, 4, 2.f, 0.15f, 0.5f);
  Mesh m;
  // Cube-sphere: grid points of the cube [0, n]^3's surface, shared along cube edges by their
  // integer coordinates; tan-warped so the cells are nearly uniform on the sphere.
  std::unordered_map<uint64_t, uint32_t> vertex_of;
  auto vertex = [&](int i, int j, int k) {
    const uint64_t key = (uint64_t(i) * (n + 1) + uint64_t(j)) * (n + 1) + uint64_t(k);
    auto [it, inserted] = vertex_of.emplace(key, uint32_t(m.positions.size()));
    if (inserted) {
      auto warp = [&](int c) { return std::tan(kPi / 4 * (2.f * c / n - 1.f)); };
      m.positions.push_back(glm::normalize(glm::vec3(warp(i), warp(j), warp(k))));
    }
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side <= n; side += n)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          auto at = [&](int u, int v) {
            int c[3];
            c[axis] = side;
            c[(axis + 1) % 3] = u;
            c[(axis + 2) % 3] = v;
            return vertex(c[0], c[1], c[2]);
          };
          add_quad(&m, at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b + 1));
        }
  const float edge = kPi / 2 / n;
  for (glm::vec3& p : m.positions) {
    const float r = 1.f + bumps(p) + 0.1f * edge * rng.uniform(-1, 1);
    p *= std::max(0.3f, r);
  }
  orient_outward(&m);
  return m;
}

Mesh with_duplicate_faces(const Mesh& mesh, int every) {
  Mesh m = mesh;
  m.materials.clear();
  every = std::max(1, every);
  for (size_t t = 0; t < mesh.triangle_count(); t += size_t(every))
    for (int k = 0; k < 3; ++k) m.indices.push_back(mesh.indices[3 * t + k]);
  return m;
}

Mesh with_zero_area_faces(const Mesh& mesh, int count) {
  Mesh m = mesh;
  m.normals.clear();
  m.uvs.clear();
  m.materials.clear();
  const uint32_t v = uint32_t(mesh.positions.size());
  for (int i = 0; i < count; ++i) {
    const uint32_t base = uint32_t(m.positions.size());
    switch (i % 3) {
      case 0: {  // repeated vertex
        const uint32_t a = v ? uint32_t(i) % v : base;
        if (!v) m.positions.push_back({0, 0, 0});
        m.indices.insert(m.indices.end(), {a, a, v ? (a + 1) % v : a});
        break;
      }
      case 1: {  // exactly collinear, distinct positions (integer coordinates add exactly)
        const glm::vec3 p(float(i), 50.f, -20.f);
        m.positions.insert(m.positions.end(), {p, p + glm::vec3(1, 0, 0), p + glm::vec3(3, 0, 0)});
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
        break;
      }
      default: {  // zero length: three distinct vertices at one position
        const glm::vec3 p(float(i), -50.f, 20.f);
        m.positions.insert(m.positions.end(), {p, p, p});
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
        break;
      }
    }
  }
  return m;
}

Mesh pavilion() {
  constexpr float kSlab = 0.35f;          // floor slab thickness; its top is the floor
  constexpr float kEaves = kSlab + 3.4f;  // pillar tops, ring beam top, roof edge
  constexpr float kPillarRadius = 2.35f;  // octagon the pillars' axes stand on
  Mesh m;
  append_octagonal_prism(&m, 2.8f, 0, kSlab);
  for (int k = 0; k < 8; ++k) {
    const glm::vec3 base = octagon_corner(k, kPillarRadius, 0);
    const glm::vec3 tangent = glm::normalize(glm::vec3(base.z, 0, -base.x));
    append_box(&m, base + glm::vec3(0, (kSlab + kEaves) / 2, 0), tangent, {0.13f, (kEaves - kSlab) / 2, 0.13f});
  }
  // Side k runs from pillar k to pillar k + 1; side 7 faces +z and is left open.
  for (int k = 0; k < 8; ++k) {
    const glm::vec3 a = octagon_corner(k, kPillarRadius, 0), b = octagon_corner(k + 1, kPillarRadius, 0);
    const glm::vec3 along = glm::normalize(b - a), middle = (a + b) / 2.f;
    const float half_length = glm::length(b - a) / 2;
    append_box(&m, middle + glm::vec3(0, kEaves - 0.125f, 0), along, {half_length, 0.125f, 0.1f});
    if (k == 7) continue;
    constexpr float kLowRail = kSlab + 0.35f, kHighRail = kSlab + 0.95f;
    for (float y : {kLowRail, kHighRail}) append_box(&m, middle + glm::vec3(0, y, 0), along, {half_length, 0.04f, 0.05f});
    for (float t : {0.25f, 0.5f, 0.75f})
      append_box(&m, a + t * (b - a) + glm::vec3(0, (kLowRail + kHighRail) / 2, 0), along,
                 {0.04f, (kHighRail - kLowRail) / 2, 0.04f});
  }
  // The roof: two sloping bands of 8 quads over the eaves, closed at the top by a flat octagon,
  // open below.
  std::vector<glm::vec3> roof;
  for (const glm::vec2& ring : {glm::vec2(3.2f, kEaves), glm::vec2(1.9f, kEaves + 0.8f), glm::vec2(0.9f, kEaves + 1.25f)})
    for (int k = 0; k < 8; ++k) roof.push_back(octagon_corner(k, ring.x, ring.y));
  std::vector<uint32_t> triangles;
  for (uint32_t band = 0; band < 2; ++band)
    for (uint32_t k = 0; k < 8; ++k) {
      const uint32_t lo = 8 * band, hi = lo + 8, n = (k + 1) % 8;
      triangles.insert(triangles.end(), {lo + k, lo + n, hi + n, lo + k, hi + n, hi + k});
    }
  for (uint32_t k = 1; k + 1 < 8; ++k) triangles.insert(triangles.end(), {16, 16 + k, 16 + k + 1});
  append_piece(&m, roof, triangles, glm::vec3(0, kEaves - 10, 0));
  append_octagonal_prism(&m, 0.6f, kEaves + 1.25f, kEaves + 1.7f);
  return m;
}

Mesh uv_cube() {
  Mesh m;
  // Face by face (axis, side): corners counter-clockwise seen from outside, uv (0,0) (1,0) (1,1)
  // (0,1) on each.
  for (int axis = 0; axis < 3; ++axis)
    for (float side : {-1.f, 1.f}) {
      glm::vec3 n(0), u(0), v(0);
      n[axis] = side;
      u[(axis + 1) % 3] = side;
      v[(axis + 2) % 3] = 1;
      const uint32_t base = uint32_t(m.positions.size());
      for (const glm::vec2& q : {glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(1, 1), glm::vec2(0, 1)}) {
        m.positions.push_back(n + (2 * q.x - 1) * u + (2 * q.y - 1) * v);
        m.uvs.push_back(q);
      }
      add_quad(&m, base, base + 1, base + 2, base + 3);
    }
  return m;
}

std::vector<NamedMesh> generated_corpus() {
  std::vector<NamedMesh> c;
  c.push_back({"sphere", sphere(3)});
  c.push_back({"torus", torus(48, 24)});
  c.push_back({"bumpy_blob", bumpy_blob(4)});
  c.push_back({"triangle_soup", triangle_soup(1000)});
  c.push_back({"open_cylinder", open_cylinder()});
  c.push_back({"nonmanifold_fan", nonmanifold_fan(5)});
  c.push_back({"duplicate_faces", with_duplicate_faces(sphere(2), 5)});
  c.push_back({"zero_area_faces", with_zero_area_faces(torus(24, 12), 30)});
  c.push_back({"unwelded_box", unwelded(box())});
  c.push_back({"terrain", terrain_with_holes(8000)});
  c.push_back({"noisy_surface", noisy_closed_surface(8000)});
  return c;
}

Mesh unwelded(const Mesh& mesh) {
  Mesh m;
  for (uint32_t i : mesh.indices) {
    m.indices.push_back(uint32_t(m.positions.size()));
    m.positions.push_back(mesh.positions[i]);
  }
  m.materials = mesh.materials;
  return m;
}

std::vector<std::pair<std::string, std::string>> broken_obj_meshes() {
  return {
      {"degenerate_edge.obj",
       "# a triangle that names one vertex twice, beside a good one\n"
       "v 0 0 0\nv 2 0 0\nv 2 0 -2\nv 0 0.5 -2\n"
       "f 1 2 3\nf 1 1 3\n"},
      {"zero_length_edge.obj",
       "# vertices 1 and 2 coincide: the second triangle has an edge of length 0\n"
       "v 0 0 0\nv 0 0 0\nv 2 0 -2\nv 2 0.5 0\n"
       "f 1 4 3\nf 1 2 3\n"},
      {"zero_area_face.obj",
       "# three collinear vertices\n"
       "v -2 0 0\nv 0.5 0 0\nv 3 0 0\n"
       "f 1 2 3\n"},
      {"duplicate_edge.obj",
       "# the edge from (0,0,0) to (2,0,-2) twice, on vertices of each triangle's own\n"
       "v 0 0 0\nv 2 0 0\nv 2 0 -2\nv 0 0 0\nv 2 0 -2\nv 0 1 -2\n"
       "f 1 2 3\nf 4 5 6\n"},
      {"double_sided.obj",
       "# a quad, and the same quad reversed on its own vertices\n"
       "v 0 0 0\nv 2 0 0\nv 2 0 -2\nv 0 0 -2\nv 0 0 0\nv 2 0 0\nv 2 0 -2\nv 0 0 -2\n"
       "f 1 2 3\nf 1 3 4\nf 7 6 5\nf 8 7 5\n"},
  };
}

std::string obj_text(const Mesh& mesh) {
  std::string text;
  char line[96];
  // Distinct values numbered in order of first use, 1-based as OBJ counts.
  auto number = [&](auto& seen, const auto& value, auto&& write) {
    auto [it, inserted] = seen.emplace(value, uint32_t(seen.size() + 1));
    if (inserted) write(value);
    return it->second;
  };
  std::map<std::array<float, 3>, uint32_t> positions;
  std::map<std::array<float, 2>, uint32_t> uvs;
  std::vector<uint32_t> position_of(mesh.positions.size()), uv_of(mesh.has_uvs() ? mesh.positions.size() : 0);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    position_of[i] = number(positions, std::array<float, 3>{p.x, p.y, p.z}, [&](const std::array<float, 3>& q) {
      std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", double(q[0]), double(q[1]), double(q[2]));
      text += line;
    });
  }
  for (size_t i = 0; i < uv_of.size(); ++i) {
    const glm::vec2& uv = mesh.uvs[i];
    // OBJ's vt origin is bottom-left, the mesh's top-left.
    uv_of[i] = number(uvs, std::array<float, 2>{uv.x, 1 - uv.y}, [&](const std::array<float, 2>& q) {
      std::snprintf(line, sizeof line, "vt %.9g %.9g\n", double(q[0]), double(q[1]));
      text += line;
    });
  }
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    text += "f";
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = mesh.indices[3 * t + size_t(k)];
      text += " " + std::to_string(position_of[i]);
      if (!uv_of.empty()) text += "/" + std::to_string(uv_of[i]);
    }
    text += "\n";
  }
  return text;
}

std::vector<std::pair<std::string, std::string>> generated_obj_meshes() {
  std::vector<std::pair<std::string, std::string>> files = broken_obj_meshes();
  files.push_back({"cube.obj", obj_text(uv_cube())});
  files.push_back({"pavilion.obj", obj_text(pavilion())});
  return files;
}

std::string write_broken_obj_meshes(const std::string& dir) {
  std::filesystem::create_directories(dir);
  for (const auto& [name, text] : broken_obj_meshes()) std::ofstream(dir + "/" + name, std::ios::binary) << text;
  return dir;
}

}  // namespace machtex::test
