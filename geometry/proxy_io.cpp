#include "geometry/proxy_io.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "geometry/mesh_io.h"
#include "runtime/file_util.h"
#include "runtime/log.h"
#include "runtime/timing.h"

namespace machtex {

namespace {

std::string format(const char* fmt, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

Result<Mesh> load_proxy(const std::string& path, const ProxyOptions& options, ProxyReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  const std::string ext = lower_extension(path);
  ProxyReport rep;
  Result<Mesh> mesh = Status::error("not loaded");
  if (ext == ".vdb") {
    if (options.subdiv) return Status::error(path + ": subdivision refines a polygon cage, not a volume");
    VolumeReport vr;
    mesh = mesh_volume_file(path, options.volume, &vr);
    if (!mesh) return mesh.status();
    rep.kind = "volume";
    rep.level_set = vr.level_set;
    rep.voxel_size = vr.voxel_size;
    rep.summary = "grid '" + vr.grid + "' (" + (vr.level_set ? "level set" : "fog") + "), iso " +
                  format("%g", vr.iso) + ", voxel " + format("%g m", vr.voxel_size) + ", " +
                  std::to_string(vr.active_voxels) + " active voxels";
  } else if (options.subdiv) {
    if (ext != ".obj") return Status::error(path + ": subdivision cages are read from .obj files, not '" + ext + "'");
    auto cage = read_cage(path);
    if (!cage) return cage.status();
    SubdivOptions so;
    so.scheme = *options.subdiv;
    so.level = options.subdiv_level;
    so.crease_angle = options.crease_angle;
    SubdivReport sr;
    mesh = refine_cage(*cage, so, &sr);
    if (!mesh) return Status::error(path + ": " + mesh.message());
    rep.kind = "subdivision";
    rep.summary = std::string(so.scheme == SubdivScheme::loop ? "Loop" : "Catmull-Clark") + " level " +
                  std::to_string(so.level) + " of a " + std::to_string(sr.cage_faces) + "-face cage, " +
                  std::to_string(sr.creases) + " creases, " + std::to_string(sr.corners) + " corners" +
                  (sr.uvs ? ", face-varying UVs refined" : "");
  } else {
    if (!is_mesh_extension(ext))
      return Status::error(path + ": unknown mesh format '" + ext + "' (supported: .obj .ply .off .stl .om .vdb)");
    MeshReadReport mr;
    mesh = read_mesh(path, &mr);
    if (!mesh) return mesh.status();
    rep.kind = "mesh";
    rep.summary = mr.summary();
    if (mr.degenerate_faces || mr.duplicate_faces || mr.non_manifold_edges)
      log_warning(path + ": " + mr.summary());
  }
  if (options.remesh.voxel_size > 0) {
    RemeshReport rr;
    auto fixed = remesh(*mesh, options.remesh, &rr);
    if (!fixed) return Status::error(path + ": remesh: " + fixed.message());
    rep.kind += "+remesh";
    rep.level_set = false;
    rep.summary += "; remeshed at " + format("%g m", options.remesh.voxel_size) + ": " +
                   std::to_string(rr.input_triangles) + " -> " + std::to_string(rr.triangles) + " triangles";
    mesh = std::move(fixed);
  } else if (options.remesh.voxel_size < 0) {
    return Status::error("the remesh voxel size must be a positive number of metres");
  }
  if (mesh->triangle_count() == 0) return Status::error(path + ": the mesh has no faces");
  size_t with_area = 0;
  for (size_t t = 0; t < mesh->triangle_count(); ++t) with_area += mesh->area(t) > 0;
  if (with_area == 0) return Status::error(path + ": every face has zero area");
  rep.triangles = mesh->triangle_count();
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return mesh;
}

}  // namespace machtex
