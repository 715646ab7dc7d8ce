// The software rasteriser: clip in camera space (near plane and a guard band), project with the
// pinhole, snap to fixed point, bin into bands of rows, and fill each band with integer edge
// functions and the top-left rule; attributes are interpolated perspective-correctly (u/z, v/z
// and 1/z are affine in screen space), the texture is filtered bilinearly over proxy texels.
// The same per-pixel arithmetic runs whatever the band split, so the image does not depend on
// the thread count.

#include "runtime/rasterizer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "runtime/check.h"
#include "runtime/parallel.h"

namespace machtex {
namespace {

constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixel = int64_t(1) << kSubpixelBits;
// Guard band in pixels beyond each image side. Clipping against it keeps fixed-point coordinates
// (and edge-function products) far inside int64; its edges are outside the image, so they never
// decide a visible pixel.
constexpr double kGuardBand = 8192.0;
constexpr int kBandRows = 16;
constexpr int kMaxClipVertices = 3 + 5;  // each of the 5 planes adds at most one vertex

struct ClipVertex {
  glm::dvec3 p;   // camera space, metres
  glm::dvec2 uv;  // atlas uv
};

// A plane f(P) = dot(n, P) + d >= 0 in camera space.
struct ClipPlane {
  glm::dvec3 n;
  double d;
  double eval(const glm::dvec3& p) const { return glm::dot(n, p) + d; }
};

// Attribute f(p) = f0 + a (p.x - x0) + b (p.y - y0) over the screen, in pixels: 1/z, u/z and
// v/z are affine in screen space (perspective-correct interpolation). The planes come from the
// unsnapped vertex positions, so snapping only moves the coverage, never the attributes.
struct AttributePlane {
  double f0, a, b;
};

// A triangle ready to fill: fixed-point screen vertices with positive signed area, its
// attribute planes and value ranges, and its pixel bounding box (inclusive, inside the image).
struct SetupTriangle {
  int64_t x[3], y[3];
  int64_t bias[3];  // 0 for a top-left edge, 1 otherwise (edge i is opposite vertex i)
  double x0, y0;    // reference point of the planes (vertex 0, unsnapped), pixels
  AttributePlane iz, uz, vz;
  float iz_min, iz_max, u_min, u_max, v_min, v_max;
  int px0, px1, py0, py1;
};

int64_t floor_div(int64_t a, int64_t b) {
  int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

// Sutherland–Hodgman against one plane. The intersection on an edge that crosses the plane is
// always computed from its inside end, so two triangles sharing the edge get the same point.
int clip_polygon(const ClipVertex* in, int count, const ClipPlane& plane, ClipVertex* out) {
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % count];
    const double fa = plane.eval(a.p), fb = plane.eval(b.p);
    const bool ia = fa >= 0, ib = fb >= 0;
    if (ia) out[n++] = a;
    if (ia != ib) {
      const ClipVertex& inside = ia ? a : b;
      const ClipVertex& outside = ia ? b : a;
      const double fi = ia ? fa : fb, fo = ia ? fb : fa;
      const double t = fi / (fi - fo);
      out[n++] = {inside.p + t * (outside.p - inside.p), inside.uv + t * (outside.uv - inside.uv)};
    }
  }
  return n;
}

struct ScreenVertex {
  double sx, sy;   // pixels, unsnapped
  int64_t x, y;    // snapped, 1/256 pixel
  double iz, u, v;  // 1/z and uv
};

bool top_left(int64_t dx, int64_t dy) { return dy < 0 || (dy == 0 && dx > 0); }

AttributePlane attribute_plane(const ScreenVertex v[3], double f0, double f1, double f2) {
  const double ex1 = v[1].sx - v[0].sx, ey1 = v[1].sy - v[0].sy;
  const double ex2 = v[2].sx - v[0].sx, ey2 = v[2].sy - v[0].sy;
  const double det = ex1 * ey2 - ex2 * ey1;
  if (!(std::abs(det) > 1e-12)) return {f0, 0, 0};  // a sliver: the clamp to the range decides
  const double d1 = f1 - f0, d2 = f2 - f0;
  return {f0, (d1 * ey2 - d2 * ey1) / det, (ex1 * d2 - ex2 * d1) / det};
}

void setup_triangle(ScreenVertex a, ScreenVertex b, ScreenVertex c, int width, int height,
                    std::vector<SetupTriangle>* out) {
  int64_t area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (area == 0) return;
  if (area < 0) {
    std::swap(b, c);
    area = -area;
  }
  SetupTriangle t;
  const ScreenVertex v[3] = {a, b, c};
  for (int i = 0; i < 3; ++i) {
    t.x[i] = v[i].x;
    t.y[i] = v[i].y;
    const ScreenVertex& p = v[(i + 1) % 3];
    const ScreenVertex& q = v[(i + 2) % 3];
    t.bias[i] = top_left(q.x - p.x, q.y - p.y) ? 0 : 1;
  }
  t.x0 = a.sx;
  t.y0 = a.sy;
  t.iz = attribute_plane(v, a.iz, b.iz, c.iz);
  t.uz = attribute_plane(v, a.u * a.iz, b.u * b.iz, c.u * c.iz);
  t.vz = attribute_plane(v, a.v * a.iz, b.v * b.iz, c.v * c.iz);
  t.iz_min = float(std::min({a.iz, b.iz, c.iz}));
  t.iz_max = float(std::max({a.iz, b.iz, c.iz}));
  t.u_min = float(std::min({a.u, b.u, c.u}));
  t.u_max = float(std::max({a.u, b.u, c.u}));
  t.v_min = float(std::min({a.v, b.v, c.v}));
  t.v_max = float(std::max({a.v, b.v, c.v}));
  const int64_t half = kSubpixel / 2;
  const int64_t min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
  const int64_t min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
  // Pixels whose centre (256 x + 128) can lie inside.
  const int64_t x0 = std::max<int64_t>(0, -floor_div(-(min_x - half), kSubpixel));
  const int64_t x1 = std::min<int64_t>(width - 1, floor_div(max_x - half, kSubpixel));
  const int64_t y0 = std::max<int64_t>(0, -floor_div(-(min_y - half), kSubpixel));
  const int64_t y1 = std::min<int64_t>(height - 1, floor_div(max_y - half, kSubpixel));
  if (x0 > x1 || y0 > y1) return;
  t.px0 = int(x0);
  t.px1 = int(x1);
  t.py0 = int(y0);
  t.py1 = int(y1);
  out->push_back(t);
}

// Per-thread scratch, grown only (no allocation per view once sized).
struct Scratch {
  std::vector<SetupTriangle> triangles;
  std::vector<uint32_t> band_start;  // CSR: band b's triangles are band_tris[band_start[b]..[b+1])
  std::vector<uint32_t> band_tris;
};

struct TextureSampler {
  const ViewTexture& tex;
  glm::vec3 unseen;
  glm::vec3 texel(size_t i) const {
    const float* p = &tex.rgb[3 * i];
    return {p[0], p[1], p[2]};
  }
  // Seen and filled texels show their rgb; unseen ones the unseen colour.
  static bool shows_rgb(uint8_t state) { return ViewTexture::shows_seen(state) || ViewTexture::shows_filled(state); }
  glm::vec3 value(size_t i) const { return shows_rgb(tex.state[i]) ? texel(i) : unseen; }

  // Bilinear over texels that carry a chart's colour (chart texels and the gutters dilated from
  // them), renormalised where some do not; `nearest_state` = the state of the nearest texel
  // (kEmpty outside the atlas).
  glm::vec3 sample(float u, float v, uint8_t* nearest_state) const {
    const int w = tex.width, h = tex.height;
    if (w <= 0 || h <= 0) {
      *nearest_state = ViewTexture::kEmpty;
      return unseen;
    }
    const float tx = u * float(w) - 0.5f, ty = v * float(h) - 0.5f;
    const float fx0 = std::floor(tx), fy0 = std::floor(ty);
    const float ax = tx - fx0, ay = ty - fy0;
    // Clamp before converting: uv far outside [0, 1] must not overflow int.
    const int ix = int(std::clamp(fx0, -2.f, float(w) + 1.f));
    const int iy = int(std::clamp(fy0, -2.f, float(h) + 1.f));
    const int nx = int(std::clamp(std::floor(u * float(w)), 0.f, float(w - 1)));
    const int ny = int(std::clamp(std::floor(v * float(h)), 0.f, float(h - 1)));
    const size_t nearest = size_t(ny) * w + nx;
    *nearest_state = tex.state[nearest];
    // Common case: all four texels inside the atlas and showing their rgb.
    if (ix >= 0 && iy >= 0 && ix + 1 < w && iy + 1 < h) {
      const size_t i00 = size_t(iy) * w + ix, i10 = i00 + 1, i01 = i00 + w, i11 = i01 + 1;
      const uint8_t* st = tex.state.data();
      if (shows_rgb(st[i00]) && shows_rgb(st[i10]) && shows_rgb(st[i01]) && shows_rgb(st[i11])) {
        const glm::vec3 top = texel(i00) + ax * (texel(i10) - texel(i00));
        const glm::vec3 bottom = texel(i01) + ax * (texel(i11) - texel(i01));
        return top + ay * (bottom - top);
      }
    }
    glm::vec3 sum(0.f);
    float weight = 0.f;
    for (int dy = 0; dy < 2; ++dy) {
      const int y = iy + dy;
      if (y < 0 || y >= h) continue;
      const float wy = dy ? ay : 1.f - ay;
      for (int dx = 0; dx < 2; ++dx) {
        const int x = ix + dx;
        if (x < 0 || x >= w) continue;
        const size_t i = size_t(y) * w + x;
        if (tex.state[i] == ViewTexture::kEmpty) continue;
        const float wgt = (dx ? ax : 1.f - ax) * wy;
        sum += wgt * value(i);
        weight += wgt;
      }
    }
    if (weight > 0.f) return sum * (1.f / weight);
    return tex.state[nearest] == ViewTexture::kEmpty ? unseen : value(nearest);
  }
  // fill_band's call: the pixel's uv decides.
  glm::vec3 sample(float u, float v, int, int, double, uint8_t* nearest_state) const { return sample(u, v, nearest_state); }
};

// A volume asset's blended voxels (runtime/voxel_index.h) at a point of the grid: the 8 voxels
// around it read trilinearly over those that show their rgb, renormalised (TextureSampler's rule in
// 3D); the nearest of the 8 that the band holds classifies the point, and decides its colour where
// none shows rgb. A point none of whose 8 is in the band takes the nearest voxel that shows rgb
// within `reach` voxels (its state classifies the point); beyond, it is a hole (unseen_colour,
// kEmpty).
struct VolumeLookup {
  const ViewTexture& tex;
  glm::vec3 unseen;
  const VoxelIndex& index;
  double reach;  // voxels
  VoxelIndex::BrickCache cache;  // per band: fill_band samples through its own copy

  VolumeLookup(const ViewTexture& t, const glm::vec3& unseen_colour, const VoxelIndex& i, double reach_voxels)
      : tex(t), unseen(unseen_colour), index(i), reach(reach_voxels) {}

  glm::vec3 value(size_t record) const {
    const uint8_t st = tex.state[record];
    if (!TextureSampler::shows_rgb(st)) return unseen;
    const float* p = &tex.rgb[3 * record];
    return {p[0], p[1], p[2]};
  }
  // The record of the nearest voxel within `reach` of grid point g (voxel units, voxel (i, j, k)
  // centred at (i, j, k) + 0.5) that shows its rgb, the lower record on a tie; -1 when none.
  int64_t nearest_shown(const glm::dvec3& g) const {
    const int span = int(std::ceil(reach));
    const glm::ivec3 holder(int(std::floor(g.x)), int(std::floor(g.y)), int(std::floor(g.z)));
    int64_t best = -1;
    double best_d2 = reach * reach;
    for (int dz = -span; dz <= span; ++dz)
      for (int dy = -span; dy <= span; ++dy)
        for (int dx = -span; dx <= span; ++dx) {
          const glm::ivec3 v = holder + glm::ivec3(dx, dy, dz);
          const glm::dvec3 d = glm::dvec3(v) + 0.5 - g;
          const double d2 = glm::dot(d, d);
          if (d2 > best_d2) continue;
          const int64_t r = index.find(v);
          if (r < 0 || !TextureSampler::shows_rgb(tex.state[size_t(r)])) continue;
          if (d2 < best_d2 || best < 0 || r < best) best = r, best_d2 = d2;
        }
    return best;
  }
  static int floor_int(double v) {  // std::floor is a libm call on plain x86-64
    const int i = int(v);
    return i - (v < double(i));
  }
  // The rgb at grid point g (voxel units, voxel (i, j, k) covers [i, i + 1)) and its state.
  glm::vec3 sample_grid(const glm::dvec3& g, uint8_t* nearest_state) {
    const glm::dvec3 c = g - 0.5;  // trilinear between voxel centres
    const glm::ivec3 i0(floor_int(c.x), floor_int(c.y), floor_int(c.z));
    const glm::dvec3 a = c - glm::dvec3(i0);
    glm::vec3 sum(0.f);
    float weight = 0.f;
    int64_t cube[8];
    index.find_cube(i0, cube, &cache);
    // The nearest of the 8 that the band holds classifies the pixel: the holder when it is in the
    // band (the voxel holding a point is the one whose centre is nearest), else the band's voxel
    // nearest the point (a curved or oblique surface passes through voxels whose centre's nearest
    // surface point lies in a neighbour, which are not in the band).
    // (floor(g) is i0 or i0 + 1 per axis: the one past where a reaches 1/2.)
    int64_t nearest = cube[int(a.x >= 0.5) + 2 * int(a.y >= 0.5) + 4 * int(a.z >= 0.5)];
    if (nearest < 0) {
      double nearest_d2 = 0;
      for (int k = 0; k < 8; ++k) {
        if (cube[k] < 0) continue;
        const glm::dvec3 d = glm::dvec3(i0 + glm::ivec3(k & 1, (k >> 1) & 1, k >> 2)) + 0.5 - g;
        if (const double d2 = glm::dot(d, d); nearest < 0 || d2 < nearest_d2) nearest = cube[k], nearest_d2 = d2;
      }
    }
    const float wx[2] = {float(1 - a.x), float(a.x)}, wy[2] = {float(1 - a.y), float(a.y)},
                wz[2] = {float(1 - a.z), float(a.z)};
    for (int k = 0; k < 8; ++k) {
      const int64_t r = cube[k];
      if (r < 0 || !TextureSampler::shows_rgb(tex.state[size_t(r)])) continue;
      const float w = wx[k & 1] * wy[(k >> 1) & 1] * wz[k >> 2];
      const float* p = &tex.rgb[3 * size_t(r)];
      sum += w * glm::vec3(p[0], p[1], p[2]);
      weight += w;
    }
    if (nearest >= 0) {
      *nearest_state = tex.state[size_t(nearest)];
      return weight > 0.f ? sum * (1.f / weight) : value(size_t(nearest));
    }
    // Off the band: the nearest seen voxel within reach, else a hole.
    if (const int64_t near = reach > 0 ? nearest_shown(g) : -1; near >= 0) {
      *nearest_state = tex.state[size_t(near)];
      return value(size_t(near));
    }
    *nearest_state = uint8_t(ViewTexture::kEmpty);
    return unseen;
  }
};

// The lookup at each pixel's surface point, from its depth on the camera ray through the pixel's
// centre (render_volume_view).
struct VolumeSampler : VolumeLookup {
  // Pixel (x, y) at camera depth z shows the point start + z (base + (x + 0.5) ax + (y + 0.5) ay)
  // in grid units: the camera ray folded into the grid once.
  glm::dvec3 start, base, ax, ay;

  VolumeSampler(const ViewTexture& t, const glm::vec3& unseen_colour, const VoxelIndex& i, const VoxelGrid& grid,
                double reach_voxels, const Camera& c)
      : VolumeLookup(t, unseen_colour, i, reach_voxels) {
    const double inv = 1.0 / double(grid.voxel_size);
    const glm::dmat3 to_world = glm::transpose(c.R);
    const glm::dvec3 origin(grid.origin[0], grid.origin[1], grid.origin[2]);
    start = (-(to_world * c.t) - origin) * inv;
    ax = inv * (to_world * glm::dvec3(1.0 / c.fx, 0, 0));
    ay = inv * (to_world * glm::dvec3(-c.skew / (c.fx * c.fy), 1.0 / c.fy, 0));
    base = inv * (to_world * glm::dvec3(-c.cx / c.fx + c.skew * c.cy / (c.fx * c.fy), -c.cy / c.fy, 1.0));
  }

  glm::vec3 sample(float, float, int x, int y, double z, uint8_t* nearest_state) {
    return sample_grid(start + z * (base + (x + 0.5) * ax + (y + 0.5) * ay), nearest_state);
  }
};

template <class Sampler>
void fill_band(const Scratch& scratch, int band, const Sampler& shared, const RenderOptions& options, Frame* out) {
  Sampler sampler = shared;  // the band's own (a sampler may keep a cache)
  const int width = out->width;
  const int row0 = band * kBandRows, row1 = std::min(out->height, row0 + kBandRows);
  const float inf = std::numeric_limits<float>::infinity();
  for (int y = row0; y < row1; ++y) {
    float* c = out->color.row(y);
    for (int x = 0; x < width; ++x) {
      c[3 * x] = options.background.x;
      c[3 * x + 1] = options.background.y;
      c[3 * x + 2] = options.background.z;
    }
    const size_t base = size_t(y) * width;
    std::fill(out->proxy.begin() + base, out->proxy.begin() + base + width, uint8_t(0));
    std::fill(out->coverage.begin() + base, out->coverage.begin() + base + width, uint8_t(0));
    std::fill(out->filled.begin() + base, out->filled.begin() + base + width, uint8_t(0));
    std::fill(out->depth.begin() + base, out->depth.begin() + base + width, inf);
  }
  for (uint32_t k = scratch.band_start[band]; k < scratch.band_start[band + 1]; ++k) {
    const SetupTriangle& t = scratch.triangles[scratch.band_tris[k]];
    const int ya = std::max(t.py0, row0), yb = std::min(t.py1, row1 - 1);
    // Edge i runs from vertex i+1 to vertex i+2; E_i(p) = (q - p0) x (p - p0), >= 0 inside.
    int64_t ex[3], ey[3];
    for (int i = 0; i < 3; ++i) {
      const int a = (i + 1) % 3, b = (i + 2) % 3;
      ex[i] = t.x[b] - t.x[a];
      ey[i] = t.y[b] - t.y[a];
    }
    const int64_t px0 = int64_t(t.px0) * kSubpixel + kSubpixel / 2;
    for (int y = ya; y <= yb; ++y) {
      const int64_t py = int64_t(y) * kSubpixel + kSubpixel / 2;
      int64_t e[3];
      for (int i = 0; i < 3; ++i) {
        const int a = (i + 1) % 3;
        e[i] = ex[i] * (py - t.y[a]) - ey[i] * (px0 - t.x[a]);
      }
      const double dy = (y + 0.5) - t.y0;
      const double iz_row = t.iz.f0 + t.iz.b * dy, uz_row = t.uz.f0 + t.uz.b * dy,
                   vz_row = t.vz.f0 + t.vz.b * dy;
      const size_t base = size_t(y) * width;
      float* crow = out->color.row(y);
      for (int x = t.px0; x <= t.px1; ++x) {
        if (e[0] >= t.bias[0] && e[1] >= t.bias[1] && e[2] >= t.bias[2]) {
          const double dx = (x + 0.5) - t.x0;
          const double iz = std::clamp(iz_row + t.iz.a * dx, double(t.iz_min), double(t.iz_max));
          const double z_exact = 1.0 / iz;
          const float z = float(z_exact);
          const size_t p = base + x;
          if (z < out->depth[p]) {
            const float u = std::clamp(float((uz_row + t.uz.a * dx) * z_exact), t.u_min, t.u_max);
            const float v = std::clamp(float((vz_row + t.vz.a * dx) * z_exact), t.v_min, t.v_max);
            uint8_t nearest;
            const glm::vec3 colour = sampler.sample(u, v, x, y, z_exact, &nearest);
            out->depth[p] = z;
            out->proxy[p] = 1;
            out->coverage[p] = ViewTexture::shows_seen(nearest) ? 1 : 0;
            out->filled[p] = ViewTexture::shows_filled(nearest) ? 1 : 0;
            crow[3 * x] = colour.x;
            crow[3 * x + 1] = colour.y;
            crow[3 * x + 2] = colour.z;
          }
        }
        for (int i = 0; i < 3; ++i) e[i] -= ey[i] * kSubpixel;
      }
    }
  }
}

}  // namespace

namespace {

// Sizes `out`, clips, projects and bins `mesh`'s triangles into the thread's scratch; then each
// band is filled through `sampler`.
template <class Sampler>
void draw(const MeshView& mesh, const Sampler& sampler, const ViewTexture& texture, const Camera& camera,
          const RenderOptions& options, Frame* out) {
  MACHTEX_CHECK(out != nullptr);
  const bool uvs = mesh.uvs.size > 0;  // a volume's sampler reads none
  if (uvs) MACHTEX_CHECK_EQ(mesh.positions.size, mesh.uvs.size);
  MACHTEX_CHECK_EQ(texture.rgb.size(), size_t(texture.width) * texture.height * 3);
  MACHTEX_CHECK_EQ(texture.state.size(), size_t(texture.width) * texture.height);
  const int width = std::max(0, camera.width), height = std::max(0, camera.height);
  const size_t pixels = size_t(width) * height;
  out->width = width;
  out->height = height;
  out->color.width = width;
  out->color.height = height;
  out->color.channels = 3;
  out->color.pixels.resize(pixels * 3);
  out->proxy.resize(pixels);
  out->coverage.resize(pixels);
  out->filled.resize(pixels);
  out->depth.resize(pixels);
  if (pixels == 0) return;

  static thread_local Scratch scratch;
  scratch.triangles.clear();

  const double near = std::max(double(options.near_plane), 1e-6);
  const double g = kGuardBand;
  const ClipPlane planes[5] = {
      {{0, 0, 1}, -near},
      {{camera.fx, camera.skew, camera.cx + g}, 0},
      {{-camera.fx, -camera.skew, width + g - camera.cx}, 0},
      {{0, camera.fy, camera.cy + g}, 0},
      {{0, -camera.fy, height + g - camera.cy}, 0},
  };
  auto project = [&](const ClipVertex& v) {
    const double iz = 1.0 / v.p.z;
    const double sx = (camera.fx * v.p.x + camera.skew * v.p.y) * iz + camera.cx;
    const double sy = camera.fy * v.p.y * iz + camera.cy;
    return ScreenVertex{sx, sy, std::llround(sx * double(kSubpixel)), std::llround(sy * double(kSubpixel)),
                        iz, v.uv.x, v.uv.y};
  };

  const size_t triangle_count = mesh.indices.size / 3;
  for (size_t tri = 0; tri < triangle_count; ++tri) {
    ClipVertex poly[2][kMaxClipVertices + 1];
    int n = 3;
    bool all_inside = true;
    for (int i = 0; i < 3; ++i) {
      const uint32_t index = mesh.indices[3 * tri + i];
      MACHTEX_CHECK_LT(size_t(index), mesh.positions.size);
      poly[0][i] = {camera.to_camera(glm::dvec3(mesh.positions[index])), uvs ? glm::dvec2(mesh.uvs[index]) : glm::dvec2(0)};
    }
    for (const ClipPlane& plane : planes)
      for (int i = 0; i < 3; ++i) all_inside = all_inside && plane.eval(poly[0][i].p) >= 0;
    int cur = 0;
    if (!all_inside) {
      for (const ClipPlane& plane : planes) {
        n = clip_polygon(poly[cur], n, plane, poly[1 - cur]);
        cur = 1 - cur;
        if (n < 3) break;
      }
      if (n < 3) continue;
    }
    ScreenVertex s[kMaxClipVertices + 1];
    for (int i = 0; i < n; ++i) s[i] = project(poly[cur][i]);
    for (int i = 1; i + 1 < n; ++i) setup_triangle(s[0], s[i], s[i + 1], width, height, &scratch.triangles);
  }

  // Bin into bands of rows (each triangle listed, in mesh order, in every band it touches).
  const int bands = (height + kBandRows - 1) / kBandRows;
  scratch.band_start.assign(size_t(bands) + 1, 0);
  for (const SetupTriangle& t : scratch.triangles)
    for (int b = t.py0 / kBandRows; b <= t.py1 / kBandRows; ++b) ++scratch.band_start[b + 1];
  for (int b = 0; b < bands; ++b) scratch.band_start[b + 1] += scratch.band_start[b];
  scratch.band_tris.resize(scratch.band_start[bands]);
  {
    // Reuse band_start as fill cursors, then restore it.
    for (uint32_t i = 0; i < scratch.triangles.size(); ++i) {
      const SetupTriangle& t = scratch.triangles[i];
      for (int b = t.py0 / kBandRows; b <= t.py1 / kBandRows; ++b) scratch.band_tris[scratch.band_start[b]++] = i;
    }
    for (int b = bands; b > 0; --b) scratch.band_start[b] = scratch.band_start[b - 1];
    scratch.band_start[0] = 0;
  }

  const Scratch& shared = scratch;  // the band workers read the caller's scratch
  parallel_for(size_t(bands), 1, [&](size_t begin, size_t end) {
    for (size_t b = begin; b < end; ++b) fill_band(shared, int(b), sampler, options, out);
  });
}

}  // namespace

void render_view(const MeshView& mesh, const ViewTexture& texture, const Camera& camera,
                 const RenderOptions& options, Frame* out) {
  MACHTEX_CHECK_EQ(mesh.positions.size, mesh.uvs.size);
  draw(mesh, TextureSampler{texture, options.unseen_colour}, texture, camera, options, out);
}

std::vector<glm::vec3> sample_volume(const ViewTexture& texture, const VoxelIndex& index, const VoxelGrid& grid,
                                     Span<glm::vec3> points, const RenderOptions& options) {
  VolumeLookup lookup(texture, options.unseen_colour, index, double(options.volume_reach));
  const glm::dvec3 origin(grid.origin[0], grid.origin[1], grid.origin[2]);
  const double inv = 1.0 / double(grid.voxel_size);
  std::vector<glm::vec3> out(points.size);
  uint8_t state;
  for (size_t i = 0; i < points.size; ++i) out[i] = lookup.sample_grid((glm::dvec3(points[i]) - origin) * inv, &state);
  return out;
}

void render_volume_view(const MeshView& mesh, const ViewTexture& texture, const VoxelIndex& index,
                        const VoxelGrid& grid, const Camera& camera, const RenderOptions& options, Frame* out) {
  MACHTEX_CHECK_EQ(texture.rgb.size() / 3, size_t(texture.width) * texture.height);
  MACHTEX_CHECK_LE(index.voxel_count(), texture.state.size());
  const VolumeSampler sampler(texture, options.unseen_colour, index, grid, double(options.volume_reach), camera);
  draw(mesh, sampler, texture, camera, options, out);
}

void render_asset_view(const AssetView& asset, const MeshView& mesh, const ViewTexture& texture, const Camera& camera,
                       const RenderOptions& options, Frame* out) {
  if (!asset.is_volume()) return render_view(mesh, texture, camera, options, out);
  const VoxelIndex index(asset.voxel_bricks);
  render_volume_view(mesh, texture, index, asset.voxel_grid, camera, options, out);
}

}  // namespace machtex
