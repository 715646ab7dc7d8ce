#include "geometry/volume.h"

// OpenVDB (Museth 2013) as the proxy's volume backend. Meshing is tools::volumeToMesh (dual
// contouring of the narrow band, quads split here); the repair route is tools::meshToVolume
// (signed when the input is closed, else the unsigned distance shell around it with its enclosed
// cavities filled), then level-set morphology and mean-curvature flow (tools::LevelSetFilter).
// Every OpenVDB exception stops at this file's functions and comes back as a Status.

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/TopologyToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include <tbb/parallel_for.h>

#include "geometry/detail/hashing.h"
#include "runtime/file_util.h"
#include "runtime/timing.h"

namespace machtex {

namespace {

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// Half width of the narrow band, in voxels, of every level set built here.
constexpr float kHalfWidth = 3.f;
// Half thickness, in voxels, of the shell around an open mesh's unsigned distance.
constexpr float kShellVoxels = 1.f;

std::string format_number(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Triangles from volumeToMesh's output, quads split along their shorter diagonal.
Mesh polygons_to_mesh(const std::vector<openvdb::Vec3s>& points, const std::vector<openvdb::Vec3I>& triangles,
                      const std::vector<openvdb::Vec4I>& quads, bool flip) {
  Mesh m;
  m.positions.reserve(points.size());
  for (const openvdb::Vec3s& p : points) m.positions.push_back({p[0], p[1], p[2]});
  m.indices.reserve(3 * triangles.size() + 6 * quads.size());
  auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    m.indices.push_back(a);
    if (flip) std::swap(b, c);
    m.indices.push_back(b);
    m.indices.push_back(c);
  };
  for (const openvdb::Vec3I& t : triangles) tri(t[0], t[1], t[2]);
  for (const openvdb::Vec4I& q : quads) {
    const glm::vec3 &a = m.positions[q[0]], &b = m.positions[q[1]], &c = m.positions[q[2]], &d = m.positions[q[3]];
    if (glm::dot(a - c, a - c) <= glm::dot(b - d, b - d)) {
      tri(q[0], q[1], q[2]);
      tri(q[0], q[2], q[3]);
    } else {
      tri(q[0], q[1], q[3]);
      tri(q[1], q[2], q[3]);
    }
  }
  return m;
}

// volumeToMesh winds its polygons clockwise seen from outside (for level sets; it inverts
// non-level-set grids itself, so fog volumes come out the same way): reversed here. Checked by
// the tests (signed volume > 0 for a level-set sphere and a fog ball).
template <class GridT>
Mesh mesh_grid(const GridT& grid, double iso, double adaptivity) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, triangles, quads, iso, adaptivity);
  return polygons_to_mesh(points, triangles, quads, true);
}

std::string grid_list(const openvdb::GridPtrVec& grids) {
  std::string s;
  for (const openvdb::GridBase::Ptr& g : grids) {
    if (!s.empty()) s += ", ";
    s += "'" + g->getName() + "' (" + g->valueType() + ", " + openvdb::GridBase::gridClassToString(g->getGridClass()) + ")";
  }
  return s.empty() ? "none" : s;
}

bool is_float_grid(const openvdb::GridBase& g) {
  return g.isType<openvdb::FloatGrid>() || g.isType<openvdb::DoubleGrid>();
}

template <class GridT>
Result<Mesh> mesh_chosen_grid(const GridT& grid, const std::string& path, const VolumeMeshOptions& o,
                              bool level_set, VolumeReport* rep) {
  const std::string what = path + ": grid '" + grid.getName() + "'";
  if (grid.tree().activeVoxelCount() == 0 && grid.tree().activeTileCount() == 0)
    return Status::error(what + " is empty (no active voxels)");
  if (!level_set && !o.iso)
    return Status::error(what + " is a fog (density) volume: give the iso value to mesh it at");
  const double iso = o.iso ? double(*o.iso) : 0.0;
  if (!std::isfinite(iso)) return Status::error(what + ": the iso value is not finite");
  Mesh m = mesh_grid(grid, iso, std::clamp(double(o.adaptivity), 0.0, 1.0));
  if (m.triangle_count() == 0) {
    const auto mm = openvdb::tools::minMax(grid.tree());
    return Status::error(what + " has no surface at iso " + format_number(iso) + " (its active values range from " +
                         format_number(double(mm.min())) + " to " + format_number(double(mm.max())) + ")");
  }
  rep->level_set = level_set;
  rep->iso = float(iso);
  rep->voxel_size = grid.transform().voxelSize()[0];
  rep->active_voxels = size_t(grid.tree().activeVoxelCount());
  rep->triangles = m.triangle_count();
  return m;
}

// ------------------------------------------------------------------------------------------
// Mesh -> level set.


// The usable triangles of a mesh: finite, with area, welded by exact position, each vertex set
// once (a duplicate adds nothing to a distance field and would make a closed mesh look open).
struct CleanTriangles {
  std::vector<openvdb::Vec3s> points;  // world space
  std::vector<openvdb::Vec3I> triangles;
  double area = 0;
  bool closed = false;  // every edge in exactly two triangles
};

CleanTriangles clean_triangles(const Mesh& mesh) {
  CleanTriangles c;
  std::unordered_map<glm::vec3, uint32_t, detail::Vec3BitsHash> weld;
  std::vector<uint32_t> id(mesh.positions.size(), UINT32_MAX);
  auto finite = [](const glm::vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); };
  std::unordered_set<std::array<uint32_t, 3>, detail::Index3Hash> seen;
  std::unordered_map<uint64_t, uint32_t> edges;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    std::array<uint32_t, 3> v{};
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = mesh.indices[3 * t + size_t(k)];
      if (i >= mesh.positions.size() || !finite(mesh.positions[i])) { ok = false; break; }
      if (id[i] == UINT32_MAX) {
        auto [it, inserted] = weld.emplace(mesh.positions[i], uint32_t(c.points.size()));
        if (inserted) c.points.emplace_back(mesh.positions[i].x, mesh.positions[i].y, mesh.positions[i].z);
        id[i] = it->second;
      }
      v[size_t(k)] = id[i];
    }
    if (!ok || v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    const openvdb::Vec3d a(c.points[v[0]]), b(c.points[v[1]]), d(c.points[v[2]]);
    const double area = 0.5 * (b - a).cross(d - a).length();
    if (!(area > 0)) continue;
    std::array<uint32_t, 3> key = v;
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) continue;
    c.area += area;
    c.triangles.emplace_back(v[0], v[1], v[2]);
    for (int e = 0; e < 3; ++e) {
      uint32_t p = v[size_t(e)], q = v[size_t((e + 1) % 3)];
      if (p > q) std::swap(p, q);
      ++edges[(uint64_t(p) << 32) | q];
    }
  }
  c.closed = !c.triangles.empty() &&
             std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
  return c;
}

Status check_budget(const CleanTriangles& c, const RemeshOptions& o, const std::string& what) {
  // Surface voxels ~ area / h^2, times the band's thickness in voxels (both sides).
  const double h = o.voxel_size;
  const double band = 2.0 * (kHalfWidth + kShellVoxels) + 2.0 * double(o.close_radius) / h;
  const double estimate = c.area / (h * h) * band;
  if (o.max_voxels > 0 && estimate > double(o.max_voxels)) {
    const double suggested = std::sqrt(c.area * band / double(o.max_voxels));
    return Status::error(what + ": voxel size " + format_number(h) + " m would need about " + format_number(estimate) +
                         " narrow-band voxels for " + format_number(c.area) + " m^2 of surface (limit " +
                         format_number(double(o.max_voxels)) + "); use a voxel size of at least " +
                         format_number(suggested) + " m");
  }
  openvdb::BBoxd box;
  for (const openvdb::Vec3s& p : c.points) box.expand(openvdb::Vec3d(p));
  const double extent = std::max({box.extents()[0], box.extents()[1], box.extents()[2], 0.0});
  double far = 0;
  for (int k = 0; k < 3; ++k) far = std::max({far, std::abs(box.min()[k]), std::abs(box.max()[k])});
  if (extent / h > 1 << 24 || far / h > 1 << 28)
    return Status::error(what + ": voxel size " + format_number(h) + " m is too small for a mesh " +
                         format_number(extent) + " m across");
  return Status::ok();
}

using FloatGrid = openvdb::FloatGrid;

FloatGrid::Ptr mesh_to_grid(const CleanTriangles& c, float h, bool signed_distance) {
  const openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(double(h));
  std::vector<openvdb::Vec3s> index_points;
  index_points.reserve(c.points.size());
  for (const openvdb::Vec3s& p : c.points) index_points.push_back(openvdb::Vec3s(xform->worldToIndex(openvdb::Vec3d(p))));
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(index_points, c.triangles);
  if (signed_distance) {
    FloatGrid::Ptr g = openvdb::tools::meshToVolume<FloatGrid>(adapter, *xform, kHalfWidth, kHalfWidth, 0);
    g->setGridClass(openvdb::GRID_LEVEL_SET);
    return g;
  }
  // The unsigned distance minus the shell's half thickness: a level set whose inside is the
  // shell around the (open) surface.
  const float band = kHalfWidth + kShellVoxels;
  FloatGrid::Ptr g = openvdb::tools::meshToVolume<FloatGrid>(adapter, *xform, band, band,
                                                             openvdb::tools::UNSIGNED_DISTANCE_FIELD);
  const float shell = kShellVoxels * h;
  for (auto it = g->tree().beginValueOn(); it; ++it) it.setValue(*it - shell);
  openvdb::tools::changeBackground(g->tree(), g->background() - shell);
  g->setGridClass(openvdb::GRID_LEVEL_SET);
  return g;
}

// The solid behind a level set, as voxels: its inside (tools::interiorMask), closed
// morphologically by `close_voxels` (dilation then erosion with the same 3x3x3 cube, so holes
// and gaps up to about 2 * close_voxels voxels wide are bridged), with every enclosed cavity
// filled (a 6-connected flood fill from outside the active bounding box over a dense bit grid:
// what it cannot reach becomes solid; skipped, cavities left hollow, when that grid would exceed
// kMaxFillCells), then back to a narrow-band level set (tools::topologyToLevelSet). Used for
// shells (open or messy input), whose inside is a thin sheet, and whenever a close is asked for.
constexpr size_t kMaxFillCells = size_t(1) << 28;

void fill_mask_cavities(openvdb::BoolGrid& mask) {
  openvdb::CoordBBox box = mask.evalActiveVoxelBoundingBox();
  if (box.empty()) return;
  box.expand(1);
  const openvdb::Coord lo = box.min(), dim = box.dim();
  const size_t nx = size_t(dim.x()), ny = size_t(dim.y()), nz = size_t(dim.z());
  if (nx * ny * nz > kMaxFillCells) return;
  auto acc = mask.getAccessor();
  std::vector<uint8_t> outside(nx * ny * nz, 0);
  std::vector<size_t> stack;
  auto index = [&](size_t x, size_t y, size_t z) { return (z * ny + y) * nx + x; };
  auto push = [&](size_t x, size_t y, size_t z) {
    const size_t i = index(x, y, z);
    if (outside[i] || acc.isValueOn(lo + openvdb::Coord(int(x), int(y), int(z)))) return;
    outside[i] = 1;
    stack.push_back(i);
  };
  for (size_t z = 0; z < nz; ++z)
    for (size_t y = 0; y < ny; ++y)
      for (size_t x = 0; x < nx; ++x)
        if (x == 0 || y == 0 || z == 0 || x + 1 == nx || y + 1 == ny || z + 1 == nz) push(x, y, z);
  while (!stack.empty()) {
    const size_t i = stack.back();
    stack.pop_back();
    const size_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
    if (x > 0) push(x - 1, y, z);
    if (x + 1 < nx) push(x + 1, y, z);
    if (y > 0) push(x, y - 1, z);
    if (y + 1 < ny) push(x, y + 1, z);
    if (z > 0) push(x, y, z - 1);
    if (z + 1 < nz) push(x, y, z + 1);
  }
  for (size_t z = 1; z + 1 < nz; ++z)
    for (size_t y = 1; y + 1 < ny; ++y)
      for (size_t x = 1; x + 1 < nx; ++x)
        if (!outside[index(x, y, z)]) acc.setValueOn(lo + openvdb::Coord(int(x), int(y), int(z)), true);
}

FloatGrid::Ptr solid_level_set(const FloatGrid& g, int close_voxels) {
  openvdb::BoolGrid::Ptr mask = openvdb::tools::sdfInteriorMask(g);
  if (close_voxels > 0)
    openvdb::tools::dilateActiveValues(mask->tree(), close_voxels, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::EXPAND_TILES);
  fill_mask_cavities(*mask);
  if (close_voxels > 0)
    openvdb::tools::erodeActiveValues(mask->tree(), close_voxels, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                      openvdb::tools::EXPAND_TILES);
  mask->tree().prune();
  FloatGrid::Ptr ls = openvdb::tools::topologyToLevelSet(*mask, int(kHalfWidth), 0, 0, 1);
  ls->setTransform(g.transform().copy());
  ls->setGridClass(openvdb::GRID_LEVEL_SET);
  return ls;
}

struct LevelSet {
  FloatGrid::Ptr grid;
  bool signed_distance = false;
};

Result<LevelSet> build_level_set(const Mesh& mesh, const RemeshOptions& o, const std::string& what,
                                 bool force_unsigned = false) {
  if (!(o.voxel_size > 0) || !std::isfinite(o.voxel_size))
    return Status::error(what + ": voxel size must be > 0 (got " + format_number(o.voxel_size) + ")");
  if (!(o.close_radius >= 0) || !std::isfinite(o.close_radius))
    return Status::error(what + ": close radius must be >= 0");
  const CleanTriangles c = clean_triangles(mesh);
  if (c.triangles.empty())
    return Status::error(what + ": no usable triangle (all " + std::to_string(mesh.triangle_count()) +
                         " are degenerate, out of range or not finite)");
  MACHTEX_RETURN_IF_ERROR(check_budget(c, o, what));
  LevelSet ls;
  ls.signed_distance = c.closed && !force_unsigned;
  ls.grid = mesh_to_grid(c, o.voxel_size, ls.signed_distance);
  // A shell (open input) or a close: through the voxel solid (solid_level_set). The cavities
  // are filled between the dilation and the erosion: once the dilation has plugged a hole, the
  // inside is enclosed and becomes solid, so the erosion cannot reopen the plug.
  if (!ls.signed_distance || o.close_radius > 0)
    ls.grid = solid_level_set(*ls.grid, int(std::ceil(o.close_radius / o.voxel_size)));
  openvdb::tools::LevelSetFilter<FloatGrid> filter(*ls.grid);
  for (int i = 0; i < o.smooth_iterations; ++i) filter.meanCurvature();
  return ls;
}

template <class F>
auto guarded(const std::string& what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const openvdb::Exception& e) {
    return Status::error(what + ": OpenVDB: " + e.what());
  } catch (const std::bad_alloc&) {
    return Status::error(what + ": out of memory");
  } catch (const std::exception& e) {
    return Status::error(what + ": " + e.what());
  }
}

// The grid of `path` that `name` names, or (empty) the file's only float grid, or its first level
// set when it has several; checked to hold float or double values.
Result<openvdb::GridBase::Ptr> read_chosen_grid(const std::string& path, const std::string& grid_name) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  openvdb::io::File file(path);
  try {
    file.open(false);
  } catch (const openvdb::Exception& e) {
    return Status::error(path + ": not a readable VDB file (" + std::string(e.what()) + ")");
  }
  const openvdb::GridPtrVecPtr metadata = file.readAllGridMetadata();
  std::string name = grid_name;
  if (name.empty()) {
    std::vector<openvdb::GridBase::Ptr> floats, level_sets;
    for (const auto& g : *metadata)
      if (is_float_grid(*g)) {
        floats.push_back(g);
        if (g->getGridClass() == openvdb::GRID_LEVEL_SET) level_sets.push_back(g);
      }
    if (floats.size() == 1) name = floats[0]->getName();
    else if (!level_sets.empty()) name = level_sets[0]->getName();
    else if (floats.empty())
      return Status::error(path + ": no float grid to mesh (grids: " + grid_list(*metadata) + ")");
    else
      return Status::error(path + ": several float grids and no level set: name one (grids: " + grid_list(*metadata) +
                           ")");
  }
  const auto named = std::find_if(metadata->begin(), metadata->end(),
                                  [&](const openvdb::GridBase::Ptr& g) { return g->getName() == name; });
  if (named == metadata->end())
    return Status::error(path + ": no grid named '" + name + "' (grids: " + grid_list(*metadata) + ")");
  if (!is_float_grid(**named))
    return Status::error(path + ": grid '" + name + "' holds " + (*named)->valueType() +
                         " values, not float: only float level sets and fog volumes can be meshed");
  openvdb::GridBase::Ptr base = file.readGrid(name);
  file.close();
  return base;
}

}  // namespace

Result<Mesh> mesh_volume_file(const std::string& path, const VolumeMeshOptions& options, VolumeReport* report) {
  initialize_openvdb();
  const auto t0 = Clock::now();
  return guarded(path, [&]() -> Result<Mesh> {
    auto chosen = read_chosen_grid(path, options.grid);
    if (!chosen) return chosen.status();
    const openvdb::GridBase::Ptr base = *chosen;
    VolumeReport rep;
    rep.grid = base->getName();
    const bool level_set = base->getGridClass() == openvdb::GRID_LEVEL_SET;
    Result<Mesh> mesh = Status::error("internal");
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(base))
      mesh = mesh_chosen_grid(*f, path, options, level_set, &rep);
    else
      mesh = mesh_chosen_grid(*openvdb::gridPtrCast<openvdb::DoubleGrid>(base), path, options, level_set, &rep);
    if (!mesh) return mesh.status();
    rep.seconds = seconds_since(t0);
    if (report) *report = rep;
    return mesh;
  });
}

namespace {

// A voxel's surface point at `off` voxels from its centre lies in the voxel (half-open cube).
bool in_voxel(const glm::dvec3& off) {
  return off.x >= -0.5 && off.x < 0.5 && off.y >= -0.5 && off.y < 0.5 && off.z >= -0.5 && off.z < 0.5;
}

// The error for about `estimate` voxels at `h` m beyond `max_voxels` (0: no limit), naming a size that fits.
Status voxel_budget(const std::string& what, double estimate, double h, size_t max_voxels) {
  if (max_voxels == 0 || estimate <= double(max_voxels)) return Status::ok();
  return Status::error(what + ": about " + std::to_string(size_t(estimate)) + " voxels at " + format_number(h) +
                       " m exceed the budget of " + std::to_string(max_voxels) + "; a voxel size of " +
                       format_number(h * std::sqrt(estimate / double(max_voxels)) * 1.01) + " m would fit");
}

void sort_zyx(std::vector<SurfaceVoxel>* voxels) {
  std::sort(voxels->begin(), voxels->end(),
            [](const SurfaceVoxel& a, const SurfaceVoxel& b) { return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x); });
}

// The point of triangle (a, b, c) nearest p (Ericson, Real-Time Collision Detection, 5.1.5).
glm::dvec3 closest_on_triangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

Result<std::vector<SurfaceVoxel>> surface_voxels(const Mesh& mesh, float voxel_size, size_t max_voxels) {
  initialize_openvdb();
  const std::string what = "surface voxels";
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    return Status::error(what + ": voxel size must be > 0 (got " + format_number(voxel_size) + ")");
  return guarded(what, [&]() -> Result<std::vector<SurfaceVoxel>> {
    const double h = voxel_size;
    // The usable triangles, in index space, and the mesh triangle of each.
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<uint32_t> source;
    double area = 0;
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1], i2 = mesh.indices[3 * t + 2];
      if (i0 >= mesh.positions.size() || i1 >= mesh.positions.size() || i2 >= mesh.positions.size()) continue;
      const glm::dvec3 a(mesh.positions[i0]), b(mesh.positions[i1]), c(mesh.positions[i2]);
      const double twice = glm::length(glm::cross(b - a, c - a));
      if (!(twice > 0) || !std::isfinite(twice)) continue;
      area += 0.5 * twice;
      const uint32_t base = uint32_t(points.size());
      for (const glm::dvec3& p : {a, b, c}) points.push_back(openvdb::Vec3s(float(p.x / h), float(p.y / h), float(p.z / h)));
      triangles.push_back(openvdb::Vec3I(base, base + 1, base + 2));
      source.push_back(uint32_t(t));
    }
    if (triangles.empty())
      return Status::error(what + ": no usable triangle (all " + std::to_string(mesh.triangle_count()) +
                           " are degenerate, out of range or not finite)");
    // About 1.5 voxels per voxel_size^2 of surface (one layer, thicker where it is oblique).
    MACHTEX_RETURN_IF_ERROR(voxel_budget(what, 1.5 * area / (h * h) + double(triangles.size()), h, max_voxels));
    const openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(h);
    openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(points, triangles);
    openvdb::Int32Grid::Ptr nearest = openvdb::Int32Grid::create(-1);
    openvdb::util::NullInterrupter interrupt;
    openvdb::tools::meshToVolume<FloatGrid>(interrupt, adapter, *xform, 2.f, 2.f,
                                            openvdb::tools::UNSIGNED_DISTANCE_FIELD, nearest.get());
    std::vector<SurfaceVoxel> out;
    for (auto it = nearest->tree().cbeginValueOn(); it; ++it) {
      const int32_t prim = *it;
      if (prim < 0 || size_t(prim) >= triangles.size()) continue;
      const openvdb::Coord ijk = it.getCoord();
      const glm::dvec3 centre = h * glm::dvec3(ijk.x(), ijk.y(), ijk.z());
      const uint32_t t = source[size_t(prim)];
      const glm::dvec3 q = closest_on_triangle(centre, glm::dvec3(mesh.vertex(t, 0)), glm::dvec3(mesh.vertex(t, 1)),
                                               glm::dvec3(mesh.vertex(t, 2)));
      const glm::dvec3 off = (q - centre) / h;
      if (!in_voxel(off)) continue;
      out.push_back({ijk.x(), ijk.y(), ijk.z(), t, glm::vec3(q)});
    }
    sort_zyx(&out);
    return out;
  });
}

namespace {

// level_set_surface_voxels over one grid type (float or double values).
template <class GridT>
Result<std::vector<SurfaceVoxel>> level_set_voxels(const GridT& grid, const std::string& what, double h,
                                                   size_t max_voxels) {
  const openvdb::Vec3d scale = grid.transform().voxelSize();
  const double g = scale[0];
  if (!(std::abs(scale[1] - g) <= 1e-9 * g && std::abs(scale[2] - g) <= 1e-9 * g) || !grid.transform().isLinear())
    return Status::error(what + " has non-uniform or non-linear voxels; only uniform level sets are read");
  // The band's half width in metres (a level set's background value): the asset's voxel centres
  // within sqrt(3)/2 voxel of the surface need a signed distance there, with a gradient beside.
  const double band = std::abs(double(grid.background()));
  const double need = 0.87 * h + g;
  if (!(band >= need))
    return Status::error(what + ": its narrow band (+-" + format_number(band) + " m) is thinner than a voxel of " +
                         format_number(h) + " m needs; a voxel size up to " + format_number(std::max(0.0, (band - g) / 0.87)) +
                         " m fits, or rebuild the level set with a wider band");
  const double area_estimate = double(grid.tree().activeVoxelCount()) * g * g / (2.0 * band / g);
  MACHTEX_RETURN_IF_ERROR(voxel_budget(what, 1.5 * area_estimate / (h * h), h, max_voxels));
  using LeafT = typename GridT::TreeType::LeafNodeType;
  std::vector<const LeafT*> leaves;
  for (auto it = grid.tree().cbeginLeaf(); it; ++it) leaves.push_back(it.getLeaf());
  std::vector<std::vector<SurfaceVoxel>> found(leaves.size());
  const double reach = 0.87 * (h + g) * 1.05;  // grid voxels whose cube can hold a kept centre
  tbb::parallel_for(size_t(0), leaves.size(), [&](size_t l) {
    typename GridT::ConstAccessor acc = grid.getConstAccessor();
    openvdb::tools::GridSampler<typename GridT::ConstAccessor, openvdb::tools::BoxSampler> phi(acc, grid.transform());
    auto gradient = [&](const glm::dvec3& p) {
      const double d = 0.5 * g;
      glm::dvec3 out;
      for (int a = 0; a < 3; ++a) {
        openvdb::Vec3d lo(p.x, p.y, p.z), hi(p.x, p.y, p.z);
        lo[a] -= d;
        hi[a] += d;
        out[a] = (double(phi.wsSample(hi)) - double(phi.wsSample(lo))) / (2.0 * d);
      }
      return out;
    };
    for (auto it = leaves[l]->cbeginValueOn(); it; ++it) {
      if (!(std::abs(double(*it)) <= reach)) continue;
      const openvdb::Vec3d w = grid.transform().indexToWorld(it.getCoord());
      // The asset's voxel centres h * (i, j, k) inside this grid voxel's cube [w - g/2, w + g/2).
      glm::ivec3 lo, hi;
      for (int a = 0; a < 3; ++a) {
        lo[a] = int(std::ceil((w[a] - 0.5 * g) / h));
        hi[a] = int(std::ceil((w[a] + 0.5 * g) / h));  // exclusive
      }
      for (int z = lo.z; z < hi.z; ++z)
        for (int y = lo.y; y < hi.y; ++y)
          for (int x = lo.x; x < hi.x; ++x) {
            const glm::dvec3 c = h * glm::dvec3(x, y, z);
            const double d0 = double(phi.wsSample(openvdb::Vec3d(c.x, c.y, c.z)));
            if (!(std::abs(d0) <= 0.87 * h)) continue;  // the nearest surface point is farther than the voxel reaches
            glm::dvec3 p = c;
            double d = d0;
            glm::dvec3 n(0);
            for (int step = 0; step < 2; ++step) {
              n = gradient(p);
              const double n2 = glm::dot(n, n);
              if (!(n2 > 1e-12)) break;
              p -= (d / n2) * n;
              d = double(phi.wsSample(openvdb::Vec3d(p.x, p.y, p.z)));
            }
            const glm::dvec3 off = (p - c) / h;
            if (!in_voxel(off)) continue;
            n = gradient(p);
            const double len = glm::length(n);
            if (!(len > 1e-6)) continue;
            found[l].push_back({x, y, z, 0u, glm::vec3(p), glm::vec3(n / len)});
          }
    }
  });
  std::vector<SurfaceVoxel> out;
  for (std::vector<SurfaceVoxel>& f : found) out.insert(out.end(), f.begin(), f.end());
  sort_zyx(&out);
  if (out.empty()) return Status::error(what + " has no surface voxel at " + format_number(h) + " m");
  return out;
}

}  // namespace

Result<std::vector<SurfaceVoxel>> level_set_surface_voxels(const std::string& path, const VolumeMeshOptions& options,
                                                           float voxel_size, size_t max_voxels) {
  initialize_openvdb();
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    return Status::error(path + ": surface voxels: voxel size must be > 0 (got " + format_number(voxel_size) + ")");
  return guarded(path, [&]() -> Result<std::vector<SurfaceVoxel>> {
    auto chosen = read_chosen_grid(path, options.grid);
    if (!chosen) return chosen.status();
    const openvdb::GridBase::Ptr base = *chosen;
    const std::string what = path + ": grid '" + base->getName() + "'";
    if (base->getGridClass() != openvdb::GRID_LEVEL_SET)
      return Status::error(what + " is not a level set: its surface voxels need a signed distance (mesh it instead)");
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) return level_set_voxels(*f, what, voxel_size, max_voxels);
    return level_set_voxels(*openvdb::gridPtrCast<openvdb::DoubleGrid>(base), what, voxel_size, max_voxels);
  });
}

Result<Mesh> remesh(const Mesh& mesh, const RemeshOptions& options, RemeshReport* report) {
  initialize_openvdb();
  const auto t0 = Clock::now();
  const std::string what = "remesh";
  return guarded(what, [&]() -> Result<Mesh> {
    auto ls = build_level_set(mesh, options, what);
    if (!ls) return ls.status();
    const double adaptivity = std::clamp(double(options.adaptivity), 0.0, 1.0);
    Mesh out = mesh_grid(*ls->grid, 0.0, adaptivity);
    if (out.triangle_count() == 0 && ls->signed_distance) {
      // A closed mesh whose inside the signed sweep could not tell (self-intersections, a mesh
      // thinner than a voxel): its unsigned shell instead.
      ls = build_level_set(mesh, options, what, true);
      if (!ls) return ls.status();
      out = mesh_grid(*ls->grid, 0.0, adaptivity);
    }
    if (out.triangle_count() == 0)
      return Status::error(what + ": the level set at voxel size " + format_number(options.voxel_size) +
                           " m has no surface (is the mesh smaller than a voxel?)");
    if (report) {
      report->input_triangles = mesh.triangle_count();
      report->triangles = out.triangle_count();
      report->active_voxels = size_t(ls->grid->tree().activeVoxelCount());
      report->seconds = seconds_since(t0);
    }
    return out;
  });
}

Status write_level_set(const std::string& path, const Mesh& mesh, float voxel_size, const std::string& grid) {
  initialize_openvdb();
  return guarded(path, [&]() -> Status {
    RemeshOptions o;
    o.voxel_size = voxel_size;
    auto ls = build_level_set(mesh, o, path);
    if (!ls) return ls.status();
    ls->grid->setName(grid);
    const std::string tmp = temporary_path_for(path);
    try {
      openvdb::io::File file(tmp);
      file.write({ls->grid});
      file.close();
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw;
    }
    return commit_temporary(tmp, path);
  });
}

}  // namespace machtex
