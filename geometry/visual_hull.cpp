// The visual hull (Laurentini 1994, "The visual hull concept for silhouette-based image
// understanding") carved hierarchically into a sparse OpenVDB level set.
//
// The field. Each view's silhouette gets a signed distance in pixels d_i (positive inside, exact
// Euclidean distance transform, Felzenszwalb & Huttenlocher 2012, measured between pixel centres
// and shifted by half a pixel so that d_i = 0 on the pixel border between object and background),
// sampled bilinearly at a point's projection and scaled to metres by depth / focal length: the
// distance to that view's viewing cone, measured across the ray. The hull's signed distance is
// approximated by the minimum over the views that see the point (exact near the surface where one
// cone is nearest, conservative elsewhere), and stored negated (OpenVDB: negative inside) in a
// narrow band of kHalfWidth voxels. Meshing it at 0 puts the surface between voxel centres where
// the silhouettes put it, not on a voxel staircase.
//
// The carving. The box is cut into 32^3-voxel blocks (in parallel), each split octree-fashion down
// to 8^3 (one OpenVDB leaf). A block's 8 corners are projected into every view still undecided for
// it; the bounding rectangle of the projections (which holds the whole block's projection, a box
// being convex and pinhole projection preserving that), widened by the narrow band in pixels,
// is looked up in the silhouette's summed-area table: all background (and inside the image) =
// the view carves the block away; all object = the view sees the block and lies deep inside it;
// entirely off the image or behind the camera = the view does not see it; otherwise the view stays
// undecided and the block is split. Only leaves straddling some silhouette border are evaluated
// voxel by voxel, so work and memory follow the hull's surface, not its volume.
//
// The automatic box: the point nearest to all optical axes, a cube around it reaching the farthest
// camera, carved conservatively (a cell survives unless some view proves it empty) at 64 cells,
// then again at 64 cells inside the survivors' bounds until they stop shrinking; the final box
// is those bounds plus the narrow band and two voxels. Only cells whose centre at least half of the views (and min_views)
// see count towards the box: since a view carves only inside its frame, two views whose viewing
// cones meet far from the object (opposite cameras: along the line joining them) keep that
// region where no third view looks, and narrow fields of view leave such spikes everywhere. They
// are part of the hull as defined, but not of the object: the box cuts them off.

#include "geometry/visual_hull.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>

#include "runtime/file_util.h"

namespace machtex {

struct HullGrid {
  openvdb::FloatGrid::Ptr grid;
};

namespace {

constexpr int kHalfWidth = 3;   // narrow band half width, voxels (OpenVDB's LEVEL_SET_HALF_WIDTH)
constexpr int kLeaf = 8;        // OpenVDB leaf size
constexpr int kTopBlock = 32;   // parallel work unit, voxels per side
constexpr int kCoarseCells = 64;
constexpr float kFar = 1e6f;    // "no boundary in this image", pixels

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// --- Euclidean distance transform ------------------------------------------------------------

// Squared distance along one line to the nearest seed of f (0 at seeds, kInf elsewhere): the lower
// envelope of the parabolas rooted at the seeds.
void squared_distance_1d(const float* f, int n, float* out, int* v, float* z) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;  // only seeds (finite values) root a parabola
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    float s;
    for (;;) {  // z[0] = -inf, so this stops at k = 0 at the latest
      const int p = v[k];
      s = ((f[q] + float(q) * float(q)) - (f[p] + float(p) * float(p))) / (2.f * float(q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(out, out + n, kInf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < float(q)) ++j;
    const float d = float(q - v[j]);
    out[q] = d * d + f[v[j]];
  }
}

// Squared distance (pixels^2) from every pixel centre to the nearest pixel with mask == want.
std::vector<float> squared_distance(const std::vector<uint8_t>& mask, int w, int h, uint8_t want) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> d(size_t(w) * h);
  for (size_t i = 0; i < d.size(); ++i) d[i] = (mask[i] != 0) == (want != 0) ? 0.f : kInf;
  const int n = std::max(w, h);
  std::vector<float> f(n), out(n), z(n + 1);
  std::vector<int> v(n);
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) f[y] = d[size_t(y) * w + x];
    squared_distance_1d(f.data(), h, out.data(), v.data(), z.data());
    for (int y = 0; y < h; ++y) d[size_t(y) * w + x] = out[y];
  }
  for (int y = 0; y < h; ++y) {
    float* row = d.data() + size_t(y) * w;
    std::copy(row, row + w, f.begin());
    squared_distance_1d(f.data(), w, row, v.data(), z.data());
  }
  return d;
}

// --- Per-view lookup tables ------------------------------------------------------------------

struct ViewData {
  const Camera* camera = nullptr;
  int width = 0, height = 0;
  double focal = 0;       // pixels per unit of normalised image coordinate
  double pad = 0;         // footprint padding, pixels (lens distortion bends the box's edges)
  std::vector<uint32_t> sat;  // (width + 1) * (height + 1) summed-area table of the mask
  std::vector<float> sdf;     // signed distance to the silhouette border, pixels, + inside
  size_t inside_pixels = 0;

  uint32_t count(int x0, int y0, int x1, int y1) const {  // inclusive, clipped by the caller
    const size_t s = size_t(width) + 1;
    return sat[(y1 + 1) * s + x1 + 1] - sat[y0 * s + x1 + 1] - sat[(y1 + 1) * s + x0] + sat[y0 * s + x0];
  }
  // Bilinear sample at continuous image coordinates (pixel centres at +0.5).
  float sample(double u, double v) const {
    const double x = std::clamp(u - 0.5, 0.0, double(width - 1));
    const double y = std::clamp(v - 0.5, 0.0, double(height - 1));
    const int x0 = std::min(int(x), width - 2 < 0 ? 0 : width - 2);
    const int y0 = std::min(int(y), height - 2 < 0 ? 0 : height - 2);
    const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
    const float fx = float(x - x0), fy = float(y - y0);
    const float* r0 = sdf.data() + size_t(y0) * width;
    const float* r1 = sdf.data() + size_t(y1) * width;
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
  }
};

ViewData make_view_data(const SilhouetteView& view) {
  ViewData d;
  d.camera = &view.camera;
  d.width = view.camera.width;
  d.height = view.camera.height;
  d.focal = 0.5 * (std::fabs(view.camera.fx) + std::fabs(view.camera.fy));
  d.pad = view.camera.distortion.is_identity() ? 0.0 : 2.0;
  const int w = d.width, h = d.height;
  d.sat.assign(size_t(w + 1) * (h + 1), 0);
  for (int y = 0; y < h; ++y) {
    uint32_t run = 0;
    for (int x = 0; x < w; ++x) {
      run += view.inside[size_t(y) * w + x] != 0;
      d.sat[size_t(y + 1) * (w + 1) + x + 1] = d.sat[size_t(y) * (w + 1) + x + 1] + run;
    }
  }
  d.inside_pixels = d.sat.back();
  const std::vector<float> to_background = squared_distance(view.inside, w, h, 0);
  const std::vector<float> to_object = squared_distance(view.inside, w, h, 1);
  d.sdf.resize(size_t(w) * h);
  for (size_t i = 0; i < d.sdf.size(); ++i) {
    const float s = view.inside[i] ? std::sqrt(to_background[i]) - 0.5f : -(std::sqrt(to_object[i]) - 0.5f);
    d.sdf[i] = std::isfinite(s) ? s : (view.inside[i] ? kFar : -kFar);
  }
  return d;
}

// How one view sees an axis-aligned world box.
enum class Cover : uint8_t {
  unseen,     // behind the camera or entirely off the image
  inside,     // on the image, every point deeper inside the silhouette than the margin
  outside,    // on the image, every point farther outside the silhouette than the margin
  undecided,
};

Cover classify(const ViewData& v, const glm::dvec3& lo, const glm::dvec3& hi, double margin) {
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300, zmin = 1e300;
  int behind = 0;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
    glm::dvec2 px;
    double z;
    if (!v.camera->project(p, &px, &z)) {
      ++behind;
      continue;
    }
    u0 = std::min(u0, px.x);
    u1 = std::max(u1, px.x);
    v0 = std::min(v0, px.y);
    v1 = std::max(v1, px.y);
    zmin = std::min(zmin, z);
  }
  if (behind == 8) return Cover::unseen;
  if (behind > 0) return Cover::undecided;
  u0 -= v.pad;
  v0 -= v.pad;
  u1 += v.pad;
  v1 += v.pad;
  if (u1 < 0 || v1 < 0 || u0 >= v.width || v0 >= v.height) return Cover::unseen;
  if (u0 < 0 || v0 < 0 || u1 >= v.width || v1 >= v.height) {
    // Partly off the image. When no object pixel lies in the part on it, every point the view
    // sees is carved by it: for the points that survive it is as if the view did not see them.
    // (Only for the conservative pass: the fine pass must still carve the seen ones.)
    if (margin > 0) return Cover::undecided;
    const int x0 = std::max(0, int(std::floor(u0))), x1 = std::min(v.width - 1, int(std::floor(u1)));
    const int y0 = std::max(0, int(std::floor(v0))), y1 = std::min(v.height - 1, int(std::floor(v1)));
    return v.count(x0, y0, x1, y1) == 0 ? Cover::unseen : Cover::undecided;
  }
  // The band in pixels at the nearest corner, plus two pixels for the half-pixel offset and the
  // bilinear sampling of the distance field.
  const double m = margin > 0 ? margin * v.focal / zmin + 2.0 : 0.0;
  if (m > 1e6) return Cover::undecided;
  const int x0 = std::max(0, int(std::floor(u0 - m))), x1 = std::min(v.width - 1, int(std::floor(u1 + m)));
  const int y0 = std::max(0, int(std::floor(v0 - m))), y1 = std::min(v.height - 1, int(std::floor(v1 + m)));
  const uint32_t n = v.count(x0, y0, x1, y1);
  if (n == 0) return Cover::outside;
  if (n == uint32_t(x1 - x0 + 1) * uint32_t(y1 - y0 + 1)) return Cover::inside;
  return Cover::undecided;
}

// Sorts a block's views: returns false when one of them carves the whole block away, else fills
// `keep` with the undecided ones and adds the ones that see it whole to `*seen`.
bool triage(const std::vector<ViewData>& views, const std::vector<int>& candidates, const glm::dvec3& lo,
            const glm::dvec3& hi, double margin, std::vector<int>* keep, int* seen) {
  keep->clear();
  for (int i : candidates) {
    switch (classify(views[size_t(i)], lo, hi, margin)) {
      case Cover::outside: return false;
      case Cover::inside: ++*seen; break;
      case Cover::undecided: keep->push_back(i); break;
      case Cover::unseen: break;
    }
  }
  return true;
}

// --- The conservative coarse pass (automatic box) ----------------------------------------------

struct CoarseGrid {
  glm::dvec3 origin;  // corner of cell (0, 0, 0)
  double cell = 0;
  glm::ivec3 dims{0};
};

void coarse_block(const std::vector<ViewData>& views, const CoarseGrid& g, int min_views, int box_views,
                  glm::ivec3 lo, int size, const std::vector<int>& candidates, int seen, Bounds3* out) {
  const glm::ivec3 hi = glm::min(lo + glm::ivec3(size), g.dims);
  if (hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z) return;
  const glm::dvec3 wlo = g.origin + glm::dvec3(lo) * g.cell, whi = g.origin + glm::dvec3(hi) * g.cell;
  std::vector<int> keep;
  if (!triage(views, candidates, wlo, whi, 0.0, &keep, &seen)) return;
  if (seen + int(keep.size()) < min_views) return;
  if (keep.empty() || size == 1) {
    // Views that see the cell's centre (the undecided ones may see only a corner of it).
    const glm::dvec3 centre = 0.5 * (wlo + whi);
    int seen_centre = seen;
    for (int i : keep) {
      const ViewData& v = views[size_t(i)];
      glm::dvec2 px;
      seen_centre += v.camera->project(centre, &px) && px.x >= 0 && px.y >= 0 && px.x < v.width && px.y < v.height;
    }
    if (seen_centre < box_views) return;
    out->add(glm::vec3(wlo));
    out->add(glm::vec3(whi));
    return;
  }
  const int half = size / 2;
  for (int c = 0; c < 8; ++c)
    coarse_block(views, g, min_views, box_views, lo + glm::ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * half, half,
                 keep, seen, out);
}

// Bounds of the cells of `region` (kCoarseCells along its longest side) that no view proves empty
// and whose centre at least `box_views` views see.
Bounds3 coarse_survivors(const std::vector<ViewData>& views, const Bounds3& region, int min_views, int box_views) {
  CoarseGrid g;
  const glm::dvec3 ext = glm::dvec3(region.extent());
  g.cell = std::max({ext.x, ext.y, ext.z}) / kCoarseCells;
  g.origin = glm::dvec3(region.min);
  g.dims = glm::max(glm::ivec3(glm::ceil(ext / g.cell)), glm::ivec3(1));
  std::vector<int> all(views.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  Bounds3 out;
  coarse_block(views, g, min_views, box_views, glm::ivec3(0), kCoarseCells, all, 0, &out);
  return out;
}

// The starting region of the automatic box: a cube around the point nearest to every optical
// axis (least squares), reaching the farthest camera centre.
Bounds3 initial_region(const std::vector<SilhouetteView>& views) {
  glm::dmat3 A(0.0);
  glm::dvec3 b(0.0), mean(0.0), mean_forward(0.0);
  for (const SilhouetteView& v : views) {
    const glm::dvec3 c = v.camera.center(), d = v.camera.forward();
    const glm::dmat3 M = glm::dmat3(1.0) - glm::outerProduct(d, d);
    A += M;
    b += M * c;
    mean += c;
    mean_forward += d;
  }
  mean /= double(views.size());
  double spread = 0;
  for (const SilhouetteView& v : views) spread = std::max(spread, glm::length(v.camera.center() - mean));
  glm::dvec3 target;
  const double det = glm::determinant(A);
  if (views.size() >= 2 && std::fabs(det) > 1e-6 * std::pow(double(views.size()), 3)) {
    target = glm::inverse(A) * b;
  } else {
    // Parallel axes (a forward-facing capture): somewhere ahead, a few times the rig's size.
    const double ahead = std::max(1.0, 4.0 * spread);
    target = mean + glm::normalize(mean_forward + glm::dvec3(1e-12)) * ahead;
  }
  double radius = 0;
  for (const SilhouetteView& v : views) radius = std::max(radius, glm::length(v.camera.center() - target));
  radius = std::max(radius, 1e-3);
  Bounds3 r;
  r.add(glm::vec3(target - glm::dvec3(radius)));
  r.add(glm::vec3(target + glm::dvec3(radius)));
  return r;
}

// --- The fine pass -------------------------------------------------------------------------

struct FineGrid {
  glm::dvec3 origin;  // centre of voxel (0, 0, 0)
  double voxel = 0;
  glm::ivec3 dims{0};
  double band = 0;    // metres
  int min_views = 2;
};

struct LeafOut {
  openvdb::Coord origin;
  std::array<float, kLeaf * kLeaf * kLeaf> value;  // x-major like openvdb::LeafNode (x, y, z)
  std::array<uint8_t, kLeaf * kLeaf * kLeaf> active;
};

struct BlockOut {
  std::vector<LeafOut> leaves;
  std::vector<openvdb::CoordBBox> inside;  // blocks wholly inside the hull
  size_t occupied = 0;
};

// Voxels [lo, hi) of the leaf at `leaf_lo`: the signed distance at every centre, from the views
// in `keep` (the `seen` others see it whole and lie deep inside).
void evaluate_voxels(const std::vector<ViewData>& views, const FineGrid& g, glm::ivec3 lo, glm::ivec3 hi,
                     const std::vector<int>& keep, int seen, glm::ivec3 leaf_lo, LeafOut* leaf, size_t* active,
                     size_t* inside) {
  const double band = g.band;
  for (int x = lo.x; x < hi.x; ++x)
    for (int y = lo.y; y < hi.y; ++y)
      for (int z = lo.z; z < hi.z; ++z) {
        const glm::dvec3 p = g.origin + glm::dvec3(x, y, z) * g.voxel;
        int s = seen;
        // Metres, + inside: the hull intersected with the box (its faces half a voxel inside the
        // outermost voxel centres), so that a hull reaching the box is closed by it.
        const int to_face = std::min({x, y, z, g.dims.x - 1 - x, g.dims.y - 1 - y, g.dims.z - 1 - z});
        double d = std::min(band, (to_face - 0.5) * g.voxel);
        for (int i : keep) {
          const ViewData& v = views[size_t(i)];
          glm::dvec2 px;
          double depth;
          if (!v.camera->project(p, &px, &depth)) continue;
          if (px.x < 0 || px.y < 0 || px.x >= v.width || px.y >= v.height) continue;
          ++s;
          d = std::min(d, double(v.sample(px.x, px.y)) * depth / v.focal);
          if (d <= -band) break;
        }
        if (s < g.min_views || d <= -band) continue;  // carved: background value
        const int k = ((x - leaf_lo.x) * kLeaf + (y - leaf_lo.y)) * kLeaf + (z - leaf_lo.z);
        leaf->value[size_t(k)] = float(-std::min(d, band));
        if (d < band) {
          leaf->active[size_t(k)] = 1;
          ++*active;
        }
        if (d > 0) ++*inside;
      }
}

void fine_block(const std::vector<ViewData>& views, const FineGrid& g, glm::ivec3 lo, int size,
                const std::vector<int>& candidates, int seen, BlockOut* out) {
  const glm::ivec3 hi = glm::min(lo + glm::ivec3(size), g.dims);
  if (hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z) return;
  // The block's voxel centres span [lo, hi - 1].
  const glm::dvec3 wlo = g.origin + glm::dvec3(lo) * g.voxel, whi = g.origin + glm::dvec3(hi - 1) * g.voxel;
  std::vector<int> keep;
  if (!triage(views, candidates, wlo, whi, g.band, &keep, &seen)) return;
  if (seen + int(keep.size()) < g.min_views) return;
  // Blocks near the grid's border are evaluated voxel by voxel: the box closes the hull there.
  const bool near_border = glm::any(glm::lessThan(lo, glm::ivec3(kHalfWidth + 2))) ||
                           glm::any(glm::greaterThan(hi, g.dims - (kHalfWidth + 2)));
  if (keep.empty() && !near_border) {
    out->inside.emplace_back(openvdb::Coord(lo.x, lo.y, lo.z), openvdb::Coord(hi.x - 1, hi.y - 1, hi.z - 1));
    out->occupied += size_t(hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
    return;
  }
  if (size > kLeaf) {
    const int half = size / 2;
    for (int c = 0; c < 8; ++c)
      fine_block(views, g, lo + glm::ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * half, half, keep, seen, out);
    return;
  }
  LeafOut leaf;
  leaf.origin = openvdb::Coord(lo.x, lo.y, lo.z);
  leaf.value.fill(float(g.band));
  leaf.active.fill(0);
  size_t active = 0, inside = 0;
  // The leaf's eight 4^3 octants are triaged once more before the voxels are visited.
  constexpr int kHalf = kLeaf / 2;
  std::vector<int> sub_keep;
  for (int c = 0; c < 8; ++c) {
    const glm::ivec3 slo = lo + glm::ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * kHalf;
    const glm::ivec3 shi = glm::min(slo + kHalf, hi);
    if (shi.x <= slo.x || shi.y <= slo.y || shi.z <= slo.z) continue;
    int sub_seen = seen;
    if (!triage(views, keep, g.origin + glm::dvec3(slo) * g.voxel, g.origin + glm::dvec3(shi - 1) * g.voxel, g.band,
                &sub_keep, &sub_seen))
      continue;
    if (sub_seen + int(sub_keep.size()) < g.min_views) continue;
    evaluate_voxels(views, g, slo, shi, sub_keep, sub_seen, lo, &leaf, &active, &inside);
  }
  out->occupied += inside;
  if (active == 0 && inside == 0) return;
  if (active == 0 && inside == size_t(hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z)) {
    out->inside.emplace_back(leaf.origin, openvdb::Coord(hi.x - 1, hi.y - 1, hi.z - 1));
    return;
  }
  out->leaves.push_back(leaf);
}

// Triangles from volumeToMesh's quads and triangles, oriented outward (positive signed volume).
Mesh to_mesh(const std::vector<openvdb::Vec3s>& points, const std::vector<openvdb::Vec3I>& triangles,
             const std::vector<openvdb::Vec4I>& quads) {
  Mesh m;
  m.positions.reserve(points.size());
  for (const auto& p : points) m.positions.emplace_back(p.x(), p.y(), p.z());
  m.indices.reserve(3 * triangles.size() + 6 * quads.size());
  for (const auto& t : triangles) m.indices.insert(m.indices.end(), {t[0], t[1], t[2]});
  for (const auto& q : quads) m.indices.insert(m.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  double volume = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    volume += glm::dot(glm::dvec3(m.vertex(t, 0)), glm::cross(glm::dvec3(m.vertex(t, 1)), glm::dvec3(m.vertex(t, 2))));
  if (volume < 0)
    for (size_t t = 0; t < m.triangle_count(); ++t) std::swap(m.indices[3 * t + 1], m.indices[3 * t + 2]);
  return m;
}

Status validate_inputs(const std::vector<SilhouetteView>& views, const HullOptions& options) {
  if (views.empty()) return Status::error("visual hull: no views");
  if (options.resolution < 8 || options.resolution > 4096)
    return Status::error("visual hull: resolution must be in [8, 4096], not " + std::to_string(options.resolution));
  if (options.min_views < 1)
    return Status::error("visual hull: min_views must be at least 1, not " + std::to_string(options.min_views));
  if (!(options.adaptivity >= 0.f && options.adaptivity <= 1.f))
    return Status::error("visual hull: adaptivity must be in [0, 1]");
  if (!options.box.empty()) {
    const glm::vec3 e = options.box.extent();
    if (!std::isfinite(e.x + e.y + e.z) || !(std::min({e.x, e.y, e.z}) > 0.f))
      return Status::error("visual hull: the box must have a positive, finite size on every axis");
  }
  for (const SilhouetteView& v : views) {
    MACHTEX_RETURN_IF_ERROR(validate(v.camera));
    if (v.inside.size() != size_t(v.camera.width) * size_t(v.camera.height))
      return Status::error("visual hull: view '" + v.camera.name + "': mask has " + std::to_string(v.inside.size()) +
                           " pixels but the camera is " + std::to_string(v.camera.width) + "x" +
                           std::to_string(v.camera.height));
  }
  return Status::ok();
}

std::string empty_views(const std::vector<ViewData>& data, const std::vector<SilhouetteView>& views) {
  std::string names;
  size_t n = 0;
  for (size_t i = 0; i < data.size(); ++i)
    if (data[i].inside_pixels == 0) {
      if (n < 4) names += (n ? ", '" : "'") + views[i].camera.name + "'";
      ++n;
    }
  if (n == 0) return "";
  return " (" + std::to_string(n) + " view" + (n == 1 ? "" : "s") + " with an empty silhouette: " + names +
         (n > 4 ? ", ..." : "") + ")";
}

Result<VisualHull> carve(const std::vector<SilhouetteView>& views, const HullOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<ViewData> data(views.size());
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) { data[i] = make_view_data(views[i]); });
  const int min_views = std::min<int>(options.min_views, int(views.size()));
  if (options.min_views > int(views.size()))
    return Status::error("visual hull: min_views is " + std::to_string(options.min_views) + " but there are only " +
                         std::to_string(views.size()) + " views");
  const std::string carve_error = "visual hull: the silhouettes carve everything away: no point lies inside "
                                  "the silhouette of every view that sees it and is seen by at least " +
                                  std::to_string(min_views) + " views" + empty_views(data, views);

  // The box, and the voxel grid inside it.
  Bounds3 box = options.box;
  FineGrid g;
  g.min_views = min_views;
  if (box.empty()) {
    const Bounds3 region = initial_region(views);
    const int box_views = std::max(min_views, (int(views.size()) + 1) / 2);
    Bounds3 b = coarse_survivors(data, region, min_views, box_views);
    if (b.empty()) return Status::error(carve_error);
    // Again inside the survivors (plus a cell) until the box stops shrinking: finer cells tell
    // more exactly which views see them.
    for (int pass = 0; pass < 8; ++pass) {
      const float cell = std::max({b.extent().x, b.extent().y, b.extent().z}) / kCoarseCells;
      Bounds3 grown = b;
      grown.min -= glm::vec3(cell);
      grown.max += glm::vec3(cell);
      const Bounds3 next = coarse_survivors(data, grown, min_views, box_views);
      if (next.empty()) return Status::error(carve_error);
      const glm::vec3 before = b.extent(), after = next.extent();
      b = next;
      if (after.x + after.y + after.z > 0.98f * (before.x + before.y + before.z)) break;
    }
    const glm::vec3 e = b.extent();
    const int pad = kHalfWidth + 2;
    g.voxel = double(std::max({e.x, e.y, e.z})) / double(std::max(1, options.resolution - 2 * pad));
    box.min = b.min - glm::vec3(float(pad * g.voxel));
    box.max = b.max + glm::vec3(float(pad * g.voxel));
  } else {
    const glm::vec3 e = box.extent();
    g.voxel = double(std::max({e.x, e.y, e.z})) / options.resolution;
    bool seen = false;
    for (const ViewData& v : data)
      seen = seen || classify(v, glm::dvec3(box.min), glm::dvec3(box.max), 0.0) != Cover::unseen;
    if (!seen) return Status::error("visual hull: no view sees the box (or any object pixel in it)");
  }
  const auto box_done = std::chrono::steady_clock::now();
  const glm::dvec3 ext = glm::dvec3(box.extent());
  g.dims = glm::max(glm::ivec3(glm::round(ext / g.voxel)), glm::ivec3(1));
  g.origin = glm::dvec3(box.min) + 0.5 * g.voxel;
  g.band = kHalfWidth * g.voxel;

  // Carve, one top block per task.
  const glm::ivec3 blocks = (g.dims + kTopBlock - 1) / kTopBlock;
  const size_t block_count = size_t(blocks.x) * blocks.y * blocks.z;
  std::vector<int> all(views.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  tbb::enumerable_thread_specific<BlockOut> outputs;
  tbb::parallel_for(size_t(0), block_count, [&](size_t b) {
    const glm::ivec3 lo = glm::ivec3(int(b % blocks.x), int(b / blocks.x % blocks.y), int(b / blocks.x / blocks.y)) *
                          kTopBlock;
    fine_block(data, g, lo, kTopBlock, all, 0, &outputs.local());
  }, tbb::simple_partitioner());

  // Assemble the level set.
  auto grid = openvdb::FloatGrid::create(float(g.band));
  grid->setName("hull");
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto transform = openvdb::math::Transform::createLinearTransform(g.voxel);
  transform->postTranslate(openvdb::Vec3d(g.origin.x, g.origin.y, g.origin.z));
  grid->setTransform(transform);
  openvdb::FloatTree& tree = grid->tree();
  size_t occupied = 0;
  for (BlockOut& out : outputs) {
    occupied += out.occupied;
    for (const openvdb::CoordBBox& bb : out.inside) tree.fill(bb, -float(g.band), false);
  }
  for (BlockOut& out : outputs)
    for (const LeafOut& l : out.leaves) {
      openvdb::FloatTree::LeafNodeType* leaf = tree.touchLeaf(l.origin);
      for (openvdb::Index k = 0; k < openvdb::FloatTree::LeafNodeType::SIZE; ++k) {
        if (l.active[k]) leaf->setValueOn(k, l.value[k]);
        else leaf->setValueOff(k, l.value[k]);
      }
    }
  if (occupied == 0) return Status::error(carve_error);
  tree.prune();

  const auto carve_done = std::chrono::steady_clock::now();
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0, double(options.adaptivity));

  VisualHull hull;
  hull.mesh = to_mesh(points, triangles, quads);
  if (hull.mesh.triangle_count() == 0) return Status::error(carve_error);
  hull.report.box = box;
  hull.report.voxel_size = g.voxel;
  hull.report.dims = g.dims;
  hull.report.occupied_voxels = occupied;
  hull.report.triangles = hull.mesh.triangle_count();
  auto hg = std::make_shared<HullGrid>();
  hg->grid = grid;
  hull.grid = std::move(hg);
  const auto done = std::chrono::steady_clock::now();
  hull.report.seconds = std::chrono::duration<double>(done - start).count();
  hull.report.box_seconds = std::chrono::duration<double>(box_done - start).count();
  hull.report.carve_seconds = std::chrono::duration<double>(carve_done - box_done).count();
  hull.report.mesh_seconds = std::chrono::duration<double>(done - carve_done).count();
  return hull;
}

}  // namespace

Result<VisualHull> carve_visual_hull(const std::vector<SilhouetteView>& views, const HullOptions& options) {
  MACHTEX_RETURN_IF_ERROR(validate_inputs(views, options));
  initialize_openvdb();
  try {
    return carve(views, options);
  } catch (const openvdb::Exception& e) {
    return Status::error(std::string("visual hull: OpenVDB: ") + e.what());
  } catch (const std::bad_alloc&) {
    return Status::error("visual hull: out of memory");
  } catch (const std::exception& e) {
    return Status::error(std::string("visual hull: ") + e.what());
  }
}

Status write_hull_vdb(const std::string& path, const VisualHull& hull) {
  if (!hull.grid || !hull.grid->grid) return Status::error(path + ": the hull has no grid");
  initialize_openvdb();
  const std::string tmp = temporary_path_for(path);
  try {
    openvdb::io::File file(tmp);
    openvdb::GridCPtrVec grids{hull.grid->grid};
    file.write(grids);
    file.close();
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    return Status::error(path + ": cannot write (" + e.what() + ")");
  }
  return commit_temporary(tmp, path);
}

}  // namespace machtex
