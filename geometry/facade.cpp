// The built-in procedural scenes. The façade is a two-storey street front in the spirit of the
// building in Watson, O'Brien and Wright's figures: a plain wall whose edges come from the relief
// (recessed windows with frames and glazing bars, sills, hoods, pilasters, a string course, a
// stepped cornice, a balcony with a railing) plus one free-standing occluder (a lamp post). The
// recesses and the proud parts are exactly what a plane proxy gets wrong, so blending photos on
// the plane doubles their edges unless the blend is frequency-dependent.

#include "geometry/facade.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace machtex {

namespace {

// ---------------------------------------------------------------------------------------------
// Mesh building

void add_quad(Mesh* mesh, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c,
              const glm::vec3& d, const glm::vec3& outward, uint32_t material) {
  // The caller states which way the face looks; the winding follows, so that every triangle is
  // counter-clockwise seen from the front (mesh.h) whatever order the corners came in.
  glm::vec3 q[4] = {a, b, c, d};
  if (glm::dot(glm::cross(b - a, c - a), outward) < 0.f) std::swap(q[1], q[3]);
  const uint32_t base = uint32_t(mesh->positions.size());
  for (const glm::vec3& p : q) {
    mesh->positions.push_back(p);
    mesh->normals.push_back(outward);
  }
  for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) mesh->indices.push_back(base + i);
  mesh->materials.push_back(material);
  mesh->materials.push_back(material);
}

// Faces of a box, for leaving out the ones that lie against the wall, the ground or a neighbour.
enum BoxFace : unsigned {
  kNegX = 1, kPosX = 2, kNegY = 4, kPosY = 8, kNegZ = 16, kPosZ = 32,
};

void add_box(Mesh* mesh, const glm::vec3& lo, const glm::vec3& hi, uint32_t material,
             unsigned skip = 0) {
  const float x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
  if (!(skip & kNegX))
    add_quad(mesh, {x0, y0, z0}, {x0, y1, z0}, {x0, y1, z1}, {x0, y0, z1}, {-1, 0, 0}, material);
  if (!(skip & kPosX))
    add_quad(mesh, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1}, {1, 0, 0}, material);
  if (!(skip & kNegY))
    add_quad(mesh, {x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}, {0, -1, 0}, material);
  if (!(skip & kPosY))
    add_quad(mesh, {x0, y1, z0}, {x1, y1, z0}, {x1, y1, z1}, {x0, y1, z1}, {0, 1, 0}, material);
  if (!(skip & kNegZ))
    add_quad(mesh, {x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}, {0, 0, -1}, material);
  if (!(skip & kPosZ))
    add_quad(mesh, {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, {0, 0, 1}, material);
}

// A vertical prism with `sides` faces around (cx, cy) from z0 to z1, capped on top only (it
// stands on the ground).
void add_post(Mesh* mesh, float cx, float cy, float radius, float z0, float z1, int sides,
              uint32_t material) {
  const float step = 2.f * float(M_PI) / float(sides);
  for (int i = 0; i < sides; ++i) {
    const float a0 = step * float(i), a1 = step * float(i + 1), am = 0.5f * (a0 + a1);
    const glm::vec3 p0{cx + radius * std::cos(a0), cy + radius * std::sin(a0), z0};
    const glm::vec3 p1{cx + radius * std::cos(a1), cy + radius * std::sin(a1), z0};
    add_quad(mesh, p0, p1, {p1.x, p1.y, z1}, {p0.x, p0.y, z1},
             {std::cos(am), std::sin(am), 0.f}, material);
  }
  const uint32_t centre = uint32_t(mesh->positions.size());
  mesh->positions.push_back({cx, cy, z1});
  mesh->normals.push_back({0, 0, 1});
  for (int i = 0; i < sides; ++i) {
    const float a = step * float(i);
    mesh->positions.push_back({cx + radius * std::cos(a), cy + radius * std::sin(a), z1});
    mesh->normals.push_back({0, 0, 1});
  }
  for (int i = 0; i < sides; ++i) {
    mesh->indices.push_back(centre);
    mesh->indices.push_back(centre + 1 + uint32_t(i));
    mesh->indices.push_back(centre + 1 + uint32_t((i + 1) % sides));
    mesh->materials.push_back(material);
  }
}

// An opening in the wall (window or door), x0..x1 by z0..z1 on the plane y = 0.
struct Opening {
  float x0, x1, z0, z1;
  int columns;    // panes across (glazing bars between them); 0 = a door leaf, no glazing
  int rows;       // panes down
  bool sill;      // a stone sill below it
};

std::vector<Opening> facade_openings() {
  std::vector<Opening> o;
  for (float cx : {-3.875f, 3.875f}) {
    o.push_back({cx - 0.75f, cx + 0.75f, 0.9f, 2.7f, 2, 3, true});   // ground-floor windows
    o.push_back({cx - 0.75f, cx + 0.75f, 4.2f, 6.4f, 2, 3, true});   // first-floor windows
  }
  o.push_back({-0.7f, 0.7f, 0.f, 2.6f, 0, 0, false});                // the street door
  o.push_back({-0.75f, 0.75f, 3.65f, 6.4f, 2, 4, false});            // French window (balcony)
  return o;
}

// Sorted, de-duplicated coordinates.
std::vector<float> unique_sorted(std::vector<float> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// Coordinates of `grid` strictly inside (a, b), with a and b at the ends.
std::vector<float> split_between(const std::vector<float>& grid, float a, float b) {
  std::vector<float> s{a};
  for (float g : grid)
    if (g > a && g < b) s.push_back(g);
  s.push_back(b);
  return s;
}

// The wall's front face with its openings, the recess reveals and the glass / door leaves. The
// wall is cut on the grid of all opening coordinates and the reveals and backs are cut on the
// same grid, so every edge is shared exactly by its two triangles and no ray slips through a
// T-junction crack into the building.
void add_wall_with_openings(Mesh* mesh, const FacadeDimensions& dim,
                            const std::vector<Opening>& openings) {
  std::vector<float> xs{dim.min_x, dim.max_x}, zs{dim.min_z, dim.max_z};
  for (const Opening& o : openings) {
    xs.push_back(o.x0); xs.push_back(o.x1);
    zs.push_back(o.z0); zs.push_back(o.z1);
  }
  xs = unique_sorted(xs);
  zs = unique_sorted(zs);
  auto inside_opening = [&](float x, float z) {
    for (const Opening& o : openings)
      if (x > o.x0 && x < o.x1 && z > o.z0 && z < o.z1) return true;
    return false;
  };
  const glm::vec3 front{0, -1, 0};
  for (size_t i = 0; i + 1 < xs.size(); ++i)
    for (size_t j = 0; j + 1 < zs.size(); ++j) {
      const float xa = xs[i], xb = xs[i + 1], za = zs[j], zb = zs[j + 1];
      if (inside_opening(0.5f * (xa + xb), 0.5f * (za + zb))) continue;
      add_quad(mesh, {xa, 0, za}, {xb, 0, za}, {xb, 0, zb}, {xa, 0, zb}, front, kMaterialWall);
    }

  const float d = dim.recess_depth;
  for (const Opening& o : openings) {
    const std::vector<float> sx = split_between(xs, o.x0, o.x1);
    const std::vector<float> sz = split_between(zs, o.z0, o.z1);
    for (size_t j = 0; j + 1 < sz.size(); ++j) {  // left and right reveals face into the opening
      add_quad(mesh, {o.x0, 0, sz[j]}, {o.x0, d, sz[j]}, {o.x0, d, sz[j + 1]}, {o.x0, 0, sz[j + 1]},
               {1, 0, 0}, kMaterialReveal);
      add_quad(mesh, {o.x1, 0, sz[j]}, {o.x1, d, sz[j]}, {o.x1, d, sz[j + 1]}, {o.x1, 0, sz[j + 1]},
               {-1, 0, 0}, kMaterialReveal);
    }
    for (size_t i = 0; i + 1 < sx.size(); ++i) {  // head (faces down) and floor (faces up)
      add_quad(mesh, {sx[i], 0, o.z1}, {sx[i + 1], 0, o.z1}, {sx[i + 1], d, o.z1}, {sx[i], d, o.z1},
               {0, 0, -1}, kMaterialReveal);
      add_quad(mesh, {sx[i], 0, o.z0}, {sx[i + 1], 0, o.z0}, {sx[i + 1], d, o.z0}, {sx[i], d, o.z0},
               {0, 0, 1}, kMaterialReveal);
    }
    const uint32_t back = o.columns == 0 ? kMaterialDoor : kMaterialGlass;
    for (size_t i = 0; i + 1 < sx.size(); ++i)
      for (size_t j = 0; j + 1 < sz.size(); ++j)
        add_quad(mesh, {sx[i], d, sz[j]}, {sx[i + 1], d, sz[j]}, {sx[i + 1], d, sz[j + 1]},
                 {sx[i], d, sz[j + 1]}, front, back);
  }
}

// Frame and glazing bars, set back inside the recess against the glass (their fronts at
// y = d - depth), so that they parallax against the wall plane the proxy models.
void add_frame(Mesh* mesh, const Opening& o, float d) {
  const float fw = 0.07f;                       // frame member width
  const float y0 = d - 0.08f, y1 = d;           // frame depth
  const unsigned against_glass = kPosY;
  add_box(mesh, {o.x0, y0, o.z0}, {o.x0 + fw, y1, o.z1}, kMaterialFrame, against_glass | kNegX);
  add_box(mesh, {o.x1 - fw, y0, o.z0}, {o.x1, y1, o.z1}, kMaterialFrame, against_glass | kPosX);
  add_box(mesh, {o.x0 + fw, y0, o.z1 - fw}, {o.x1 - fw, y1, o.z1}, kMaterialFrame,
          against_glass | kNegX | kPosX | kPosZ);
  if (o.z0 > 0.f)
    add_box(mesh, {o.x0 + fw, y0, o.z0}, {o.x1 - fw, y1, o.z0 + fw}, kMaterialFrame,
            against_glass | kNegX | kPosX | kNegZ);
  const float bw = 0.045f;                      // glazing bar width
  const float by0 = d - 0.06f;                  // bars slightly shallower than the frame
  const float ix0 = o.x0 + fw, ix1 = o.x1 - fw;
  const float iz0 = (o.z0 > 0.f ? o.z0 + fw : o.z0), iz1 = o.z1 - fw;
  if (o.columns == 0) {
    // The door: a mid rail and a muntin that split the leaf into panels.
    const float zm = o.z0 + 0.45f * (o.z1 - o.z0);
    add_box(mesh, {ix0, y0, zm - 0.06f}, {ix1, y1, zm + 0.06f}, kMaterialFrame,
            against_glass | kNegX | kPosX);
    const float xm = 0.5f * (o.x0 + o.x1);
    add_box(mesh, {xm - 0.05f, y0, iz0}, {xm + 0.05f, y1, zm - 0.06f}, kMaterialFrame,
            against_glass | kNegZ | kPosZ);
    add_box(mesh, {xm - 0.05f, y0, zm + 0.06f}, {xm + 0.05f, y1, iz1}, kMaterialFrame,
            against_glass | kNegZ | kPosZ);
    return;
  }
  for (int c = 1; c < o.columns; ++c) {
    const float x = ix0 + (ix1 - ix0) * float(c) / float(o.columns);
    add_box(mesh, {x - 0.5f * bw, by0, iz0}, {x + 0.5f * bw, y1, iz1}, kMaterialFrame,
            against_glass | kNegZ | kPosZ);
  }
  for (int r = 1; r < o.rows; ++r) {
    const float z = iz0 + (iz1 - iz0) * float(r) / float(o.rows);
    add_box(mesh, {ix0, by0, z - 0.5f * bw}, {ix1, y1, z + 0.5f * bw}, kMaterialFrame,
            against_glass | kNegX | kPosX);
  }
}

// The balcony in front of the French window: a stone slab and an iron railing.
void add_balcony(Mesh* mesh, const FacadeDimensions& dim) {
  const float bx = 1.6f, by = -dim.balcony_depth, z0 = 3.45f, z1 = 3.65f;
  add_box(mesh, {-bx, by, z0}, {bx, 0, z1}, kMaterialTrim, kPosY);
  const float top = z1 + 1.0f, rail = 0.05f, post = 0.05f, bar = 0.022f;
  const float rx = bx - 0.05f, ry = by + 0.05f;  // the railing's outline, inset on the slab
  // Corner posts, top and bottom rails along the front and both sides.
  for (float sx : {-1.f, 1.f})
    add_box(mesh, {sx * rx - 0.5f * post, ry - 0.5f * post, z1},
            {sx * rx + 0.5f * post, ry + 0.5f * post, top}, kMaterialRailing, kNegZ);
  for (float z : {top - rail, z1 + 0.1f}) {
    add_box(mesh, {-rx, ry - 0.5f * rail, z}, {rx, ry + 0.5f * rail, z + rail}, kMaterialRailing,
            kNegX | kPosX);
    for (float sx : {-1.f, 1.f})
      add_box(mesh, {sx * rx - 0.5f * rail, ry + 0.5f * post, z}, {sx * rx + 0.5f * rail, 0, z + rail},
              kMaterialRailing, kPosY);
  }
  // Balusters every 12.5 cm.
  const float spacing = 0.125f;
  const int front_count = int(std::floor(2.f * rx / spacing));
  for (int i = 1; i < front_count; ++i) {
    const float x = -rx + float(i) * (2.f * rx) / float(front_count);
    add_box(mesh, {x - 0.5f * bar, ry - 0.5f * bar, z1}, {x + 0.5f * bar, ry + 0.5f * bar, top - rail},
            kMaterialRailing, kNegZ | kPosZ);
  }
  const int side_count = int(std::floor(-ry / spacing));
  for (float sx : {-1.f, 1.f})
    for (int i = 1; i < side_count; ++i) {
      const float y = ry + float(i) * (-ry) / float(side_count);
      add_box(mesh, {sx * rx - 0.5f * bar, y - 0.5f * bar, z1},
              {sx * rx + 0.5f * bar, y + 0.5f * bar, top - rail}, kMaterialRailing, kNegZ | kPosZ);
    }
}

void add_lamp_post(Mesh* mesh, const FacadeDimensions& dim) {
  const glm::vec3 p = dim.lamp_post;
  const float h = dim.lamp_post_height;
  add_box(mesh, {p.x - 0.15f, p.y - 0.15f, 0.f}, {p.x + 0.15f, p.y + 0.15f, 0.5f}, kMaterialLampPost, kNegZ);
  add_post(mesh, p.x, p.y, 0.07f, 0.5f, h, 8, kMaterialLampPost);
  add_box(mesh, {p.x - 0.14f, p.y - 0.14f, h}, {p.x + 0.14f, p.y + 0.14f, h + 0.4f}, kMaterialLampGlass, kNegZ);
  add_box(mesh, {p.x - 0.19f, p.y - 0.19f, h + 0.4f}, {p.x + 0.19f, p.y + 0.19f, h + 0.48f}, kMaterialLampPost);
}

// The rest of the building behind the façade (sides, roof, back) closes it, so no ray that gets
// past the wall's outline sees into an open shell.
void add_building_shell(Mesh* mesh, const FacadeDimensions& dim) {
  const float depth = 10.f;
  const float x0 = dim.min_x, x1 = dim.max_x, z0 = dim.min_z, z1 = dim.max_z;
  add_quad(mesh, {x0, 0, z0}, {x0, depth, z0}, {x0, depth, z1}, {x0, 0, z1}, {-1, 0, 0}, kMaterialSideWall);
  add_quad(mesh, {x1, 0, z0}, {x1, depth, z0}, {x1, depth, z1}, {x1, 0, z1}, {1, 0, 0}, kMaterialSideWall);
  add_quad(mesh, {x0, 0, z1}, {x1, 0, z1}, {x1, depth, z1}, {x0, depth, z1}, {0, 0, 1}, kMaterialSideWall);
  add_quad(mesh, {x0, depth, z0}, {x1, depth, z0}, {x1, depth, z1}, {x0, depth, z1}, {0, 1, 0}, kMaterialSideWall);
}

void add_ground(Mesh* mesh) {
  const float r = 60.f;
  add_quad(mesh, {-r, -r, 0}, {r, -r, 0}, {r, 0, 0}, {-r, 0, 0}, {0, 0, 1}, kMaterialGround);
}

void build_relief(Mesh* mesh, const FacadeDimensions& dim) {
  const std::vector<Opening> openings = facade_openings();
  add_wall_with_openings(mesh, dim, openings);
  for (const Opening& o : openings) add_frame(mesh, o, dim.recess_depth);

  // Sills below the windows and hoods above every opening, 8-10 cm proud.
  for (const Opening& o : openings) {
    if (o.sill)
      add_box(mesh, {o.x0 - 0.1f, -0.08f, o.z0 - 0.08f}, {o.x1 + 0.1f, 0.f, o.z0}, kMaterialTrim, kPosY);
    add_box(mesh, {o.x0 - 0.12f, -0.1f, o.z1 + 0.1f}, {o.x1 + 0.12f, 0.f, o.z1 + 0.25f}, kMaterialTrim, kPosY);
  }
  // Pilasters framing the three bays, from the street to the cornice.
  const float pd = -dim.pilaster_depth, cornice_z = 7.0f;
  for (float cx : {-5.75f, -2.0f, 2.0f, 5.75f})
    add_box(mesh, {std::max(cx - 0.25f, dim.min_x), pd, 0.f},
            {std::min(cx + 0.25f, dim.max_x), 0.f, cornice_z}, kMaterialTrim, kPosY | kNegZ);
  // String course between the storeys (runs into the outer pilasters, hidden there).
  add_box(mesh, {-5.9f, -0.06f, 3.3f}, {5.9f, 0.f, 3.45f}, kMaterialTrim, kPosY | kNegX | kPosX);
  // Stepped cornice: fascia, main projection, crown; a plain parapet above it to z = 8.
  add_box(mesh, {dim.min_x, -0.12f, cornice_z}, {dim.max_x, 0.f, 7.15f}, kMaterialTrim, kPosY);
  add_box(mesh, {dim.min_x, -dim.cornice_depth, 7.15f}, {dim.max_x, 0.f, 7.45f}, kMaterialTrim, kPosY);
  add_box(mesh, {dim.min_x, -0.16f, 7.45f}, {dim.max_x, 0.f, 7.55f}, kMaterialTrim, kPosY);
  add_balcony(mesh, dim);
  add_lamp_post(mesh, dim);
}

// ---------------------------------------------------------------------------------------------
// Albedo

// A deterministic hash of two integers to [0, 1).
float hash01(int a, int b) {
  uint32_t h = uint32_t(a) * 0x8da6b343u ^ uint32_t(b) * 0xd8163841u;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return float(h >> 8) * (1.f / 16777216.f);
}

// Smooth render: only very gentle, long-wavelength variation (metres), so the wall itself has no
// edges and the façade's edges stay sparse.
glm::vec3 plaster(const glm::vec3& p) {
  const float v = 1.f + 0.025f * std::sin(0.9f * p.x + 0.3f) * std::sin(0.7f * p.z + 1.1f) +
                  0.015f * std::sin(0.45f * p.x - 0.8f * p.z + 0.4f);
  return glm::vec3(0.70f, 0.62f, 0.50f) * v;
}

// Running-bond brick: courses of 9 cm (7 cm brick + 2 cm mortar), bricks 25 cm long (23 + 2).
// Mortar joints of 2 cm stay resolvable in the photographs (about 1.2 cm per pixel at 10 m).
glm::vec3 brick(const glm::vec3& p) {
  const float course = 0.09f, joint = 0.02f, length = 0.25f;
  const float zc = p.z / course;
  const int row = int(std::floor(zc));
  const float xc = (p.x + (row & 1 ? 0.5f * length : 0.f)) / length;
  const int column = int(std::floor(xc));
  const float fz = (zc - float(row)) * course, fx = (xc - float(column)) * length;
  if (fz < joint || fx < joint) return {0.58f, 0.56f, 0.52f};
  const float shade = 0.8f + 0.35f * hash01(row, column);
  const float hue = hash01(column + 7919, row);
  return glm::vec3(0.46f + 0.06f * hue, 0.2f, 0.12f + 0.03f * hue) * shade;
}

float smoothstep01(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

bool in_rect(float x, float z, float x0, float x1, float z0, float z1) {
  return x >= x0 && x < x1 && z >= z0 && z < z1;
}

// The flat scene's painting: sharp-edged panels, stripes and shapes on a smoothly varying ground,
// so a correctness check sees both edges and smooth regions with nothing but texture.
glm::vec3 flat_painting(const glm::vec3& p) {
  const float x = p.x, z = p.z;
  glm::vec3 c = glm::mix(glm::vec3(0.62f, 0.56f, 0.46f), glm::vec3(0.45f, 0.52f, 0.58f),
                         smoothstep01(-6.f, 6.f, x)) *
                (1.f + 0.06f * std::sin(0.5f * z + 0.3f * x));
  if (in_rect(x, z, -5.2f, -2.6f, 4.6f, 7.2f)) c = {0.45f, 0.10f, 0.08f};
  if (in_rect(x, z, 2.4f, 5.4f, 4.4f, 7.3f)) c = {0.08f, 0.12f, 0.30f};
  if (in_rect(x, z, 2.8f, 5.0f, 4.8f, 6.9f))
    c = glm::vec3(0.72f, 0.72f, 0.74f) * (0.9f + 0.1f * smoothstep01(4.8f, 6.9f, z));
  const float dx = x - 0.f, dz = z - 5.6f;
  if (dx * dx + dz * dz < 1.1f * 1.1f) c = {0.75f, 0.55f, 0.12f};
  if (in_rect(x, z, -5.4f, 5.4f, 0.6f, 1.6f) && std::fmod(x + 6.f, 0.5f) < 0.25f)
    c = {0.12f, 0.12f, 0.12f};
  if (in_rect(x, z, -4.8f, -1.6f, 2.0f, 3.6f)) {
    const int i = int(std::floor((x + 4.8f) / 0.4f)), j = int(std::floor((z - 2.0f) / 0.4f));
    c = ((i + j) & 1) ? glm::vec3(0.85f, 0.85f, 0.82f) : glm::vec3(0.15f, 0.18f, 0.20f);
  }
  if (in_rect(x, z, 1.0f, 5.0f, 2.0f, 3.6f) && std::fmod(x + z + 12.f, 0.45f) < 0.2f)
    c = {0.15f, 0.40f, 0.20f};
  // A triangle between the checkerboard and the diagonal stripes.
  if (z >= 2.0f && z < 3.6f && std::abs(x) < 1.2f * (3.6f - z) / 1.6f) c = {0.60f, 0.25f, 0.50f};
  // Thin painted lines (5 cm).
  if (in_rect(x, z, -5.6f, 5.6f, 3.9f, 3.95f)) c = {0.10f, 0.10f, 0.12f};
  if (in_rect(x, z, -1.9f, -1.85f, 4.3f, 7.4f) || in_rect(x, z, 1.85f, 1.9f, 4.3f, 7.4f))
    c = {0.10f, 0.10f, 0.12f};
  return c;
}

glm::vec3 ground(const glm::vec3& p) {
  // Pavement in front of the wall, a light kerb, then asphalt; gentle variation only.
  const float v = 1.f + 0.03f * std::sin(0.35f * p.x + 0.2f * p.y);
  if (p.y > -3.0f) return glm::vec3(0.36f, 0.35f, 0.33f) * v;
  if (p.y > -3.2f) return glm::vec3(0.55f, 0.54f, 0.50f);
  return glm::vec3(0.10f, 0.10f, 0.11f) * v;
}

}  // namespace

const char* to_string(SceneKind kind) {
  switch (kind) {
    case SceneKind::facade: return "facade";
    case SceneKind::facade_brick: return "facade-brick";
    case SceneKind::flat: return "flat";
    case SceneKind::facade_levels: return "facade-levels";
    case SceneKind::facade_specular: return "facade-specular";
    case SceneKind::facade_light: return "facade-light";
  }
  return "unknown";
}

bool parse_scene_kind(const std::string& name, SceneKind* kind) {
  for (SceneKind k : {SceneKind::facade, SceneKind::facade_brick, SceneKind::flat, SceneKind::facade_levels,
                      SceneKind::facade_specular, SceneKind::facade_light})
    if (name == to_string(k)) {
      *kind = k;
      return true;
    }
  return false;
}

const char* scene_kind_names() { return "facade|facade-brick|flat|facade-levels|facade-specular|facade-light"; }

ProceduralScene build_scene(SceneKind kind) {
  ProceduralScene s;
  s.kind = kind;
  s.name = to_string(kind);
  const FacadeDimensions& dim = s.dimensions;

  if (kind == SceneKind::flat) {
    add_quad(&s.geometry, {dim.min_x, 0, dim.min_z}, {dim.max_x, 0, dim.min_z},
             {dim.max_x, 0, dim.max_z}, {dim.min_x, 0, dim.max_z}, {0, -1, 0}, kMaterialWall);
  } else {
    build_relief(&s.geometry, dim);
  }
  add_building_shell(&s.geometry, dim);
  add_ground(&s.geometry);

  // Proxy: corners in the order bottom-left, bottom-right, top-right, top-left.
  Mesh& q = s.proxy;
  q.positions = {{dim.min_x, 0, dim.min_z}, {dim.max_x, 0, dim.min_z},
                 {dim.max_x, 0, dim.max_z}, {dim.min_x, 0, dim.max_z}};
  q.normals.assign(4, glm::vec3(0, -1, 0));
  q.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  q.indices = {0, 1, 2, 0, 2, 3};

  // Sun from the upper left, in front of the wall: elevation about 44 degrees, 34 degrees left
  // of the wall's normal. A 0.25 m recess then shadows about 0.17 m of its left side and 0.29 m
  // under its head, a pilaster 0.13 m of wall to its right, the cornice a band of about 0.12 m
  // (and its own fascia), the balcony 0.9 m of wall, and the lamp post throws a long shadow
  // across the pavement and onto the wall left of the door.
  s.to_sun = glm::normalize(glm::vec3(-0.40f, -0.60f, 0.70f));
  // Exposure: the brightest lit surfaces (sill tops, albedo 0.76, cos 0.70) reach
  // 0.76 * (1.15 * 0.70 + 0.24) = 0.79 linear (0.90 sRGB); lit white frames 0.77, lit plaster 0.65.
  s.sun_radiance = glm::vec3(1.15f, 1.12f, 1.06f);
  s.ambient = glm::vec3(0.22f, 0.24f, 0.28f);
  s.sky_horizon = {0.55f, 0.65f, 0.80f};
  s.sky_zenith = {0.22f, 0.35f, 0.62f};
  s.look_target = {0.5f * (dim.min_x + dim.max_x), 0.f, 0.5f * (dim.min_z + dim.max_z)};

  switch (kind) {
    case SceneKind::facade_levels:
      s.photo_layout = PhotoLayout::street_and_upper_floors;
      break;
    case SceneKind::facade_specular:
      // A satin finish on the plaster (wall and reveals) and the stone trim. Seen from the photos
      // and the path, n.h on the open wall runs from about 0.6 (cameras on the left, far from the
      // sun's mirror direction) to almost 1 (on the right, looking up at the top storey, which is
      // near it), so the lobe adds 0 to at most 0.17 linear to lit plaster (0.63), about 0.05 on
      // average: a sheen that visibly moves with the viewer without dominating the albedo. The
      // brightest lit trim then reaches about 0.86 linear (0.93 sRGB), below clipping.
      s.specular_strength = 0.15f;
      s.specular_exponent = 16.f;
      s.specular_materials = (1u << kMaterialWall) | (1u << kMaterialReveal) | (1u << kMaterialTrim);
      break;
    case SceneKind::facade_light:
      // Eight factors within +-20% with mean 1, in an order that does not follow the azimuth, and
      // neighbouring photographs at least 10% apart. The brightest (1.2) takes the lit sill tops to
      // 0.76 * (1.2 * 1.15 * 0.70 + 0.22) = 0.90 linear (0.95 sRGB): nothing clips.
      s.photo_sun_scales = {0.95f, 1.20f, 0.80f, 1.10f, 0.85f, 1.15f, 0.90f, 1.05f};
      break;
    case SceneKind::facade:
    case SceneKind::facade_brick:
    case SceneKind::flat:
      break;
  }
  return s;
}

glm::vec3 scene_albedo(const ProceduralScene& scene, uint32_t material, const glm::vec3& p) {
  switch (material) {
    case kMaterialWall:
      switch (scene.kind) {
        case SceneKind::facade: return plaster(p);
        case SceneKind::facade_brick: return brick(p);
        case SceneKind::flat: return flat_painting(p);
        case SceneKind::facade_levels:
        case SceneKind::facade_specular:
        case SceneKind::facade_light: return plaster(p);
      }
      return plaster(p);
    case kMaterialTrim: return {0.76f, 0.73f, 0.66f};
    case kMaterialFrame: return {0.82f, 0.82f, 0.80f};
    case kMaterialGlass: return {0.05f, 0.06f, 0.08f};
    case kMaterialReveal: return plaster(p) * 0.95f;
    case kMaterialDoor: return {0.30f, 0.16f, 0.08f};
    case kMaterialRailing: return {0.05f, 0.05f, 0.05f};
    case kMaterialLampPost: return {0.06f, 0.11f, 0.08f};
    case kMaterialLampGlass: return {0.80f, 0.78f, 0.62f};
    case kMaterialGround: return ground(p);
    case kMaterialSideWall: return glm::vec3(0.55f, 0.50f, 0.42f);
    default: return {1.f, 0.f, 1.f};
  }
}

glm::vec3 scene_sky(const ProceduralScene& scene, const glm::vec3& direction) {
  const float up = std::clamp(direction.z, 0.f, 1.f);
  return glm::mix(scene.sky_horizon, scene.sky_zenith, std::sqrt(up));
}

float scene_specular(const ProceduralScene& scene, uint32_t material, const glm::vec3& normal,
                     const glm::vec3& to_viewer) {
  if (!(scene.specular_strength > 0.f) || material >= 32u || !(scene.specular_materials & (1u << material)))
    return 0.f;
  const glm::vec3 half = scene.to_sun + to_viewer;
  const float length = glm::length(half);
  if (!(length > 1e-6f)) return 0.f;  // viewer exactly opposite the sun
  const float cos_half = glm::dot(normal, half) / length;
  return cos_half > 0.f ? scene.specular_strength * std::pow(cos_half, scene.specular_exponent) : 0.f;
}

float photo_sun_scale(const ProceduralScene& scene, int photo_index) {
  if (scene.photo_sun_scales.empty() || photo_index < 0) return 1.f;
  return scene.photo_sun_scales[size_t(photo_index) % scene.photo_sun_scales.size()];
}

}  // namespace machtex
