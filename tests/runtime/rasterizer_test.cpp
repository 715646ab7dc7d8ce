// The software rasteriser (runtime/rasterizer.h): texture reproduction and orientation,
// perspective-correct interpolation against ray casting, depth test, near-plane clipping,
// coverage, and the top-left fill rule.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "runtime/parallel.h"
#include "runtime/rasterizer.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec2> uvs;
  std::vector<uint32_t> indices;
  MeshView view() const {
    return {{positions.data(), positions.size()}, {uvs.data(), uvs.size()}, {indices.data(), indices.size()}};
  }
  void add_quad(const glm::vec3 corners[4], const glm::vec2 uv[4]) {
    const uint32_t base = uint32_t(positions.size());
    for (int i = 0; i < 4; ++i) {
      positions.push_back(corners[i]);
      uvs.push_back(uv[i]);
    }
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) indices.push_back(base + i);
  }
};

// The plane proxy of the fixtures: x, z in [-1, 1] at y = 0, uv (0, 0) at (-1, 0, 1).
Mesh plane_mesh() {
  AssetData d;
  test::append_plane_mesh(&d);
  return {d.positions, d.uvs, d.indices};
}

ViewTexture make_texture(int w, int h, const std::function<glm::vec3(int, int)>& colour,
                         const std::function<uint8_t(int, int)>& state = nullptr) {
  ViewTexture t;
  t.width = w;
  t.height = h;
  t.rgb.resize(size_t(w) * h * 3);
  t.state.resize(size_t(w) * h);
  t.t_m_camera.assign(size_t(w) * h, 0);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const size_t k = size_t(j) * w + i;
      const glm::vec3 c = colour(i, j);
      t.rgb[3 * k] = c.x;
      t.rgb[3 * k + 1] = c.y;
      t.rgb[3 * k + 2] = c.z;
      t.state[k] = state ? state(i, j) : uint8_t(ViewTexture::kSeen);
    }
  return t;
}

// A texture whose colour is its texel centre's uv (r = u, g = v): bilinear interpolation
// reproduces uv exactly away from the atlas border.
ViewTexture uv_texture(int w, int h) {
  return make_texture(w, h, [w, h](int i, int j) {
    return glm::vec3((i + 0.5f) / float(w), (j + 0.5f) / float(h), 0.25f);
  });
}

Frame render(const Mesh& mesh, const ViewTexture& tex, const Camera& cam, RenderOptions o = {}) {
  Frame f;
  render_view(mesh.view(), tex, cam, o, &f);
  return f;
}

// Camera at distance d in front of the plane whose 64 x 64 pixels map 1:1 onto the 2 x 2 m quad.
Camera head_on_camera(int size, double d = 3.0) {
  const double hfov = 2.0 * std::atan(1.0 / d) * 180.0 / M_PI;
  return look_at_camera("head_on", size, size, hfov, glm::dvec3(0, -d, 0), glm::dvec3(0),
                        glm::dvec3(0, 0, 1));
}

// Ray-cast reference on the plane y = 0 through pixel (x, y)'s centre: uv and camera-space z.
bool ray_cast_plane(const Camera& cam, int x, int y, glm::dvec2* uv, double* z) {
  const glm::dvec3 o = cam.center();
  const glm::dvec3 d = cam.pixel_ray({x + 0.5, y + 0.5});
  if (std::abs(d.y) < 1e-12) return false;
  const double t = -o.y / d.y;
  if (t <= 0) return false;
  const glm::dvec3 p = o + t * d;
  if (std::abs(p.x) > 1 || std::abs(p.z) > 1) return false;
  *uv = {(p.x + 1) / 2, (1 - p.z) / 2};
  *z = cam.to_camera(p).z;
  return true;
}

double psnr(const Image& a, const ViewTexture& t) {
  double se = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) se += (a.pixels[i] - t.rgb[i]) * (a.pixels[i] - t.rgb[i]);
  const double mse = se / double(a.pixels.size());
  return mse == 0 ? 200.0 : 10.0 * std::log10(1.0 / mse);
}

TEST(Rasterizer, HeadOnQuadReproducesTheTextureTheRightWayUp) {
  const int n = 64;
  // Asymmetric in both axes: a flip or transpose would show.
  const ViewTexture tex = make_texture(n, n, [](int i, int j) {
    return glm::vec3(i / 63.f, j / 63.f, ((i / 8 + j / 4) % 2) ? 0.9f : 0.1f);
  });
  const Camera cam = head_on_camera(n);
  for (int threads : {1, 2}) {
    set_runtime_threads(threads);
    const Frame f = render(plane_mesh(), tex, cam);
    set_runtime_threads(0);
    ASSERT_EQ(f.width, n);
    ASSERT_EQ(f.height, n);
    EXPECT_GT(psnr(f.color, tex), 60.0);
    // uv (0, 0) is the top-left pixel; u grows to the right, v downwards.
    EXPECT_NEAR(f.color.at(0, 0, 0), 0.f, 1e-4f);
    EXPECT_NEAR(f.color.at(0, 0, 1), 0.f, 1e-4f);
    EXPECT_NEAR(f.color.at(63, 0, 0), 1.f, 1e-4f);
    EXPECT_NEAR(f.color.at(0, 63, 1), 1.f, 1e-4f);
    for (size_t i = 0; i < f.proxy.size(); ++i) {
      ASSERT_EQ(f.proxy[i], 1);
      ASSERT_EQ(f.coverage[i], 1);
      ASSERT_NEAR(f.depth[i], 3.f, 1e-4f);
    }
  }
}

TEST(Rasterizer, InterpolationIsPerspectiveCorrect) {
  const int n = 128;
  const ViewTexture tex = uv_texture(n, n);
  // Grazing view: depth across the quad varies by a factor of several.
  const Camera cam = look_at_camera("oblique", 160, 120, 70.0, glm::dvec3(-2.2, -0.9, 0.5),
                                    glm::dvec3(0.2, 0, 0), glm::dvec3(0, 0, 1));
  const Frame f = render(plane_mesh(), tex, cam);
  int checked = 0;
  float zmin = 1e9f, zmax = 0.f;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::dvec2 uv;
      double z;
      const bool hit = ray_cast_plane(cam, x, y, &uv, &z);
      const size_t p = size_t(y) * cam.width + x;
      const double margin = 1.0 / n;
      if (!hit) continue;
      if (uv.x < margin || uv.x > 1 - margin || uv.y < margin || uv.y > 1 - margin) continue;
      ASSERT_EQ(f.proxy[p], 1) << x << "," << y;
      EXPECT_NEAR(f.color.at(x, y, 0), uv.x, 2e-4) << x << "," << y;
      EXPECT_NEAR(f.color.at(x, y, 1), uv.y, 2e-4) << x << "," << y;
      EXPECT_NEAR(f.depth[p], z, 1e-4 * z);
      zmin = std::min(zmin, f.depth[p]);
      zmax = std::max(zmax, f.depth[p]);
      ++checked;
    }
  EXPECT_GT(checked, 2000);
  EXPECT_GT(zmax / zmin, 2.5f) << "the view must be oblique enough for affine interpolation to fail";
  // Pixels whose ray misses the quad stay background.
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::dvec2 uv;
      double z;
      if (ray_cast_plane(cam, x, y, &uv, &z)) continue;
      const size_t p = size_t(y) * cam.width + x;
      EXPECT_EQ(f.proxy[p], 0);
      EXPECT_TRUE(std::isinf(f.depth[p]));
    }
}

TEST(Rasterizer, DepthTestKeepsTheNearerQuadWhateverTheOrder) {
  const int n = 64;
  // Left half of the atlas red, right half green.
  const ViewTexture tex = make_texture(n, n, [n](int i, int) {
    return i < n / 2 ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  });
  const glm::vec3 far_quad[4] = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};
  const glm::vec2 far_uv[4] = {{0.05f, 0.05f}, {0.45f, 0.05f}, {0.45f, 0.95f}, {0.05f, 0.95f}};
  const glm::vec3 near_quad[4] = {{-0.3f, -1, 0.3f}, {0.3f, -1, 0.3f}, {0.3f, -1, -0.3f}, {-0.3f, -1, -0.3f}};
  const glm::vec2 near_uv[4] = {{0.55f, 0.05f}, {0.95f, 0.05f}, {0.95f, 0.95f}, {0.55f, 0.95f}};
  const Camera cam = head_on_camera(n);
  for (int order = 0; order < 2; ++order) {
    Mesh m;
    if (order == 0) {
      m.add_quad(far_quad, far_uv);
      m.add_quad(near_quad, near_uv);
    } else {
      m.add_quad(near_quad, near_uv);
      m.add_quad(far_quad, far_uv);
    }
    const Frame f = render(m, tex, cam);
    EXPECT_EQ(f.color.rgb(32, 32), glm::vec3(0, 1, 0)) << "order " << order;
    EXPECT_NEAR(f.depth[32 * n + 32], 2.f, 1e-4f);
    EXPECT_EQ(f.color.rgb(3, 3), glm::vec3(1, 0, 0));
    EXPECT_NEAR(f.depth[3 * n + 3], 3.f, 1e-4f);
  }
}

TEST(Rasterizer, ClipsTrianglesCrossingTheNearPlane) {
  // Camera at the origin looking along +z (+y down); a floor at y = 1 running from behind the
  // camera (z = -2) to z = 10. Two of its vertices are behind the camera.
  Camera cam;
  cam.name = "floor";
  cam.width = 64;
  cam.height = 64;
  cam.fx = cam.fy = 32;
  cam.cx = cam.cy = 32;
  const glm::dvec3 a(-5, 1, -2), b(5, 1, -2), c(0, 1, 10);
  Mesh m;
  m.positions = {glm::vec3(a), glm::vec3(b), glm::vec3(c)};
  m.uvs = {{0, 0}, {1, 0}, {0.5f, 1}};
  m.indices = {0, 1, 2};
  const ViewTexture tex = uv_texture(256, 256);
  for (float near : {0.01f, 2.f}) {
    RenderOptions o;
    o.near_plane = near;
    const Frame f = render(m, tex, cam, o);
    int drawn = 0, checked = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        const size_t p = size_t(y) * 64 + x;
        // Reference: intersect the pixel ray with y = 1, barycentrics in the xz plane.
        const glm::dvec3 d((x + 0.5 - 32) / 32, (y + 0.5 - 32) / 32, 1);
        bool inside = false;
        glm::dvec2 uv(0);
        double z = 0;
        if (d.y > 0) {
          const glm::dvec3 hit = d / d.y;
          z = hit.z;
          const glm::dvec2 pa(a.x, a.z), pb(b.x, b.z), pc(c.x, c.z), q(hit.x, hit.z);
          auto cross = [](glm::dvec2 u, glm::dvec2 v) { return u.x * v.y - u.y * v.x; };
          const double area = cross(pb - pa, pc - pa);
          const double la = cross(pb - q, pc - q) / area, lb = cross(pc - q, pa - q) / area,
                       lc = 1 - la - lb;
          const double slack = 1e-3;  // away from the edges, where the fill rule decides
          inside = la > slack && lb > slack && lc > slack && z > near * (1 + 1e-3);
          const bool outside = la < -slack || lb < -slack || lc < -slack || z < near * (1 - 1e-3);
          uv = la * glm::dvec2(0, 0) + lb * glm::dvec2(1, 0) + lc * glm::dvec2(0.5, 1);
          if (outside) {
            EXPECT_EQ(f.proxy[p], 0) << x << "," << y << " near " << near;
          }
        } else {
          EXPECT_EQ(f.proxy[p], 0) << x << "," << y;
        }
        drawn += f.proxy[p];
        if (!inside) continue;
        ASSERT_EQ(f.proxy[p], 1) << x << "," << y << " near " << near;
        EXPECT_NEAR(f.depth[p], z, 1e-4 * z);
        if (uv.x > 0.01 && uv.x < 0.99 && uv.y > 0.01 && uv.y < 0.99) {
          EXPECT_NEAR(f.color.at(x, y, 0), uv.x, 1e-3) << x << "," << y;
          EXPECT_NEAR(f.color.at(x, y, 1), uv.y, 1e-3) << x << "," << y;
          ++checked;
        }
      }
    EXPECT_GT(drawn, 300) << "near " << near;
    EXPECT_GT(checked, 200) << "near " << near;
    if (near == 2.f) {
      // z < 2 on the floor is below row 48 (y_pixel = 32 + 32 / z): clipped away.
      for (int x = 0; x < 64; ++x) EXPECT_EQ(f.proxy[60 * 64 + x], 0);
    } else {
      EXPECT_EQ(f.proxy[60 * 64 + 32], 1);
    }
  }
}

TEST(Rasterizer, CoverageExcludesUnseenTexelsAndFilteringStaysOnTheProxy) {
  const int n = 64;
  const glm::vec3 unseen(1, 0, 1);
  // Columns < 24 seen (red), 24..39 unseen, >= 40 seen; rows < 8 not on the proxy, with a
  // garbage green colour that must never bleed in (red and the unseen colour have no green).
  const ViewTexture tex = make_texture(
      n, n, [](int, int j) { return j < 8 ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0); },
      [](int i, int j) -> uint8_t {
        if (j < 8) return ViewTexture::kEmpty;
        return (i >= 24 && i < 40) ? ViewTexture::kUnseen : ViewTexture::kSeen;
      });
  RenderOptions o;
  o.unseen_colour = unseen;
  const Camera cam = head_on_camera(n, 3.0);
  // A quarter texel off the texel centres, so that bilinear filtering mixes neighbours.
  Camera shifted = cam;
  shifted.cx += 0.25;
  shifted.cy += 0.25;
  for (const Camera& c : {cam, shifted}) {
    const Frame f = render(plane_mesh(), tex, c, o);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const size_t p = size_t(y) * n + x;
        if (!f.proxy[p]) continue;
        const glm::vec3 col = f.color.rgb(x, y);
        ASSERT_EQ(col.y, 0.f) << "an empty texel leaked into the filter at " << x << "," << y;
        // The nearest texel decides coverage.
        const glm::dvec2 uv((x + 0.5 - (c.cx - 32)) / 64.0, (y + 0.5 - (c.cy - 32)) / 64.0);
        const int ti = std::clamp(int(std::floor(uv.x * 64)), 0, 63), tj = std::clamp(int(std::floor(uv.y * 64)), 0, 63);
        const bool seen = tj >= 8 && !(ti >= 24 && ti < 40);
        ASSERT_EQ(f.coverage[p], seen ? 1 : 0) << x << "," << y;
        if (tj < 8 && y < 7) {
          EXPECT_EQ(col, unseen) << "no proxy texel: drawn in the unseen colour";
        }
        if (x >= 26 && x < 38 && y > 10) {
          EXPECT_EQ(col, unseen);
        }
        if ((x < 22 || x > 41) && y > 10) {
          EXPECT_EQ(col, glm::vec3(1, 0, 0));
        }
      }
  }
}

TEST(Rasterizer, FilledHolesAreDrawnInTheirColourAndMaskedApartFromCoverage) {
  const int n = 64;
  const glm::vec3 unseen(1, 0, 1), seen_colour(1, 0, 0), filled_colour(0, 0, 1);
  // Columns < 20 seen, 20..35 filled holes, 36..43 unseen, >= 44 gutter texels repeating a filled
  // hole; rows < 8 not on the proxy.
  auto state_of = [](int i, int j) -> uint8_t {
    if (j < 8) return ViewTexture::kEmpty;
    if (i < 20) return ViewTexture::kSeen;
    if (i < 36) return ViewTexture::kFilled;
    if (i < 44) return ViewTexture::kUnseen;
    return ViewTexture::kGutterFilled;
  };
  const ViewTexture tex = make_texture(
      n, n,
      [&](int i, int j) {
        const uint8_t s = state_of(i, j);
        return ViewTexture::shows_seen(s) ? seen_colour
                                          : (ViewTexture::shows_filled(s) ? filled_colour : glm::vec3(0, 1, 0));
      },
      state_of);
  RenderOptions o;
  o.unseen_colour = unseen;
  const Camera cam = head_on_camera(n, 3.0);
  Camera shifted = cam;  // a quarter texel off the centres: bilinear filtering mixes neighbours
  shifted.cx += 0.25;
  shifted.cy += 0.25;
  for (const Camera& c : {cam, shifted}) {
    const Frame f = render(plane_mesh(), tex, c, o);
    ASSERT_EQ(f.filled.size(), f.coverage.size());
    size_t filled = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const size_t p = size_t(y) * n + x;
        if (!f.proxy[p]) {
          ASSERT_EQ(f.filled[p], 0);
          continue;
        }
        const glm::dvec2 uv((x + 0.5 - (c.cx - 32)) / 64.0, (y + 0.5 - (c.cy - 32)) / 64.0);
        const int ti = std::clamp(int(std::floor(uv.x * 64)), 0, 63), tj = std::clamp(int(std::floor(uv.y * 64)), 0, 63);
        const uint8_t nearest = state_of(ti, tj);
        ASSERT_EQ(f.filled[p], ViewTexture::shows_filled(nearest) ? 1 : 0) << x << "," << y;
        ASSERT_EQ(f.coverage[p], ViewTexture::shows_seen(nearest) ? 1 : 0) << x << "," << y;
        ASSERT_FALSE(f.filled[p] && f.coverage[p]);
        filled += f.filled[p];
        const glm::vec3 col = f.color.rgb(x, y);
        ASSERT_EQ(col.y, 0.f) << "the garbage colour of an unseen texel leaked in at " << x << "," << y;
        if (y > 10 && ((x >= 22 && x < 34) || x >= 46)) {
          EXPECT_EQ(col, filled_colour) << "a filled hole shows its rgb, at " << x << "," << y;
        }
        if (y > 10 && x >= 38 && x < 42) {
          EXPECT_EQ(col, unseen);
        }
      }
    EXPECT_GT(filled, size_t(20 * 50));
  }
}

// Pixel masks of a mesh drawn whole and one triangle at a time.
struct Masks {
  std::vector<uint8_t> whole;
  std::vector<std::vector<uint8_t>> single;
};
Masks draw_masks(const Mesh& m, const Camera& cam) {
  const ViewTexture tex = uv_texture(8, 8);
  Masks out;
  out.whole = render(m, tex, cam).proxy;
  for (size_t t = 0; t < m.indices.size() / 3; ++t) {
    Mesh one = m;
    one.indices = {m.indices[3 * t], m.indices[3 * t + 1], m.indices[3 * t + 2]};
    out.single.push_back(render(one, tex, cam).proxy);
  }
  return out;
}

// Every pixel of the whole drawing is drawn by exactly one of the triangles.
void expect_exact_partition(const Masks& masks) {
  for (size_t p = 0; p < masks.whole.size(); ++p) {
    int count = 0;
    for (const auto& s : masks.single) count += s[p];
    ASSERT_LE(count, 1) << "pixel " << p << " drawn twice";
    ASSERT_EQ(count, masks.whole[p]) << "pixel " << p;
  }
}

Camera pixel_camera() {
  Camera cam;
  cam.name = "pixels";
  cam.width = cam.height = 64;
  cam.fx = cam.fy = 100;
  cam.cx = cam.cy = 32;
  return cam;
}
// World point on z = 1 that projects to pixel coordinates (px, py) of pixel_camera().
glm::vec3 at_pixel(double px, double py) { return glm::vec3((px - 32) / 100, (py - 32) / 100, 1); }

TEST(Rasterizer, TopLeftRuleDrawsSharedEdgesExactlyOnce) {
  // A square whose corners and diagonals pass exactly through pixel centres: the fill rule alone
  // decides those pixels. Left and top edges are in, right and bottom out: 40 x 40 pixels.
  const Camera cam = pixel_camera();
  const glm::vec3 A = at_pixel(10.5, 10.5), B = at_pixel(50.5, 10.5), C = at_pixel(50.5, 50.5),
                  D = at_pixel(10.5, 50.5);
  const std::vector<std::vector<uint32_t>> triangulations = {
      {0, 1, 2, 0, 2, 3},  // diagonal A-C
      {0, 2, 1, 0, 3, 2},  // same, other winding
      {0, 1, 3, 1, 2, 3},  // diagonal B-D
      {3, 1, 0, 3, 2, 1},  // mixed windings
  };
  for (const auto& indices : triangulations) {
    Mesh m;
    m.positions = {A, B, C, D};
    m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    m.indices = indices;
    const Masks masks = draw_masks(m, cam);
    expect_exact_partition(masks);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        ASSERT_EQ(masks.whole[size_t(y) * 64 + x], (x >= 10 && x < 50 && y >= 10 && y < 50) ? 1 : 0)
            << x << "," << y;
  }
}

TEST(Rasterizer, RandomFansHaveNoGapsAndNoOverlaps) {
  // A fan of triangles around a centre, vertices snapped to quarter pixels so that edges often
  // pass through pixel centres.
  const Camera cam = pixel_camera();
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-6, 6);
  for (int trial = 0; trial < 20; ++trial) {
    Mesh m;
    const double cx = 32 + jitter(rng) * 0.25, cy = 32 + jitter(rng) * 0.25;
    m.positions.push_back(at_pixel(cx, cy));
    m.uvs.push_back({0.5f, 0.5f});
    const int spokes = 5 + trial % 7;
    for (int s = 0; s < spokes; ++s) {
      const double a = 2 * M_PI * s / spokes;
      const double r = 20 + jitter(rng);
      m.positions.push_back(at_pixel(std::round((cx + r * std::cos(a)) * 4) / 4, std::round((cy + r * std::sin(a)) * 4) / 4));
      m.uvs.push_back({0.5f, 0.5f});
    }
    for (int s = 0; s < spokes; ++s) {
      const uint32_t i = 1 + uint32_t(s), j = 1 + uint32_t((s + 1) % spokes);
      if (trial % 2) m.indices.insert(m.indices.end(), {0u, i, j});
      else m.indices.insert(m.indices.end(), {j, i, 0u});
    }
    const Masks masks = draw_masks(m, cam);
    expect_exact_partition(masks);
    // No holes: every pixel whose centre is well inside the fan (inside the inscribed circle of
    // the polygon) is drawn.
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) < 8) {
          ASSERT_EQ(masks.whole[size_t(y) * 64 + x], 1);
        }
  }
}

TEST(Rasterizer, ResultIsIndependentOfTheThreadCount) {
  const ViewTexture tex = make_texture(96, 80, [](int i, int j) {
    return glm::vec3(std::sin(i * 0.3f) * 0.5f + 0.5f, j / 79.f, ((i + j) % 7) / 7.f);
  });
  Mesh m = plane_mesh();
  const glm::vec3 quad[4] = {{-0.5f, -0.5f, 0.4f}, {0.6f, -0.7f, 0.5f}, {0.5f, -0.4f, -0.6f}, {-0.6f, -0.2f, -0.3f}};
  const glm::vec2 uv[4] = {{0.1f, 0.1f}, {0.9f, 0.2f}, {0.8f, 0.9f}, {0.2f, 0.7f}};
  m.add_quad(quad, uv);
  const Camera cam = look_at_camera("c", 200, 150, 65.0, glm::dvec3(-1.5, -2.5, 0.8), glm::dvec3(0.1, 0, 0),
                                    glm::dvec3(0, 0, 1));
  set_runtime_threads(1);
  const Frame one = render(m, tex, cam);
  set_runtime_threads(2);
  const Frame two = render(m, tex, cam);
  set_runtime_threads(0);
  EXPECT_EQ(one.color.pixels, two.color.pixels);
  EXPECT_EQ(one.depth, two.depth);
  EXPECT_EQ(one.proxy, two.proxy);
  EXPECT_EQ(one.coverage, two.coverage);
  int drawn = 0;
  for (uint8_t p : one.proxy) drawn += p;
  EXPECT_GT(drawn, 5000);
}

TEST(Rasterizer, ReusesTheFrameAndClearsIt) {
  const ViewTexture tex = uv_texture(16, 16);
  const Camera cam = head_on_camera(64);
  Frame f;
  render_view(plane_mesh().view(), tex, cam, {}, &f);
  const float* data = f.color.pixels.data();
  // Nothing to draw: the reused frame must be cleared to the background.
  Mesh empty;
  RenderOptions o;
  o.background = {0.2f, 0.3f, 0.4f};
  render_view(empty.view(), tex, cam, o, &f);
  EXPECT_EQ(f.color.pixels.data(), data);
  for (size_t p = 0; p < f.proxy.size(); ++p) {
    ASSERT_EQ(f.proxy[p], 0);
    ASSERT_EQ(f.coverage[p], 0);
    ASSERT_TRUE(std::isinf(f.depth[p]));
  }
  EXPECT_EQ(f.color.rgb(5, 5), o.background);
}

TEST(Rasterizer, GeometryBehindTheCameraOrFarOffScreenIsSafe) {
  const ViewTexture tex = uv_texture(16, 16);
  const Camera cam = head_on_camera(64);
  Mesh m;
  // Entirely behind the camera; huge and crossing every frustum plane; degenerate.
  m.positions = {{-1, -10, 1}, {1, -10, 1}, {0, -10, -1},
                 {-1e5f, -2.99f, 1e5f}, {1e5f, -2.99f, 1e5f}, {0, 50, -1e5f},
                 {0, 0, 0}, {0, 0, 0}, {1, 0, 0}};
  m.uvs.assign(m.positions.size(), glm::vec2(0.5f));
  m.indices = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const Frame f = render(m, tex, cam);
  int drawn = 0;
  for (uint8_t v : f.proxy) drawn += v;
  EXPECT_GT(drawn, 0);
  for (float v : f.color.pixels) ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace machtex
