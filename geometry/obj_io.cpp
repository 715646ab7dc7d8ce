#include "geometry/obj_io.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "runtime/io/obj_parse.h"
#include "runtime/file_util.h"

namespace machtex {

namespace {

struct CornerHash {
  size_t operator()(const detail::ObjCorner& c) const {
    return size_t(c.v) * 73856093u ^ size_t(c.vt) * 19349663u ^ size_t(c.vn) * 83492791u;
  }
};

}  // namespace

Result<Mesh> parse_obj(const std::string& text, const std::string& name, ObjReadReport* report) {
  // Statements other than v, vt, vn, f (o, g, s, usemtl, mtllib, l, p) carry nothing the proxy
  // needs.
  auto parsed = detail::parse_obj_polygons(text, name);
  if (!parsed) return parsed.status();
  const detail::ObjPolygons& obj = *parsed;
  if (obj.v.empty()) return Status::error(name + ": no vertices");

  std::vector<detail::ObjCorner> corners;  // unique corners in order of first use
  std::unordered_map<detail::ObjCorner, uint32_t, CornerHash> corner_index;
  std::vector<uint32_t> indices;
  ObjReadReport rep;
  bool any_vt = false, any_vn = false, all_vt = true, all_vn = true;
  std::vector<uint32_t> face;
  size_t next = 0;
  for (const uint32_t size : obj.face_sizes) {
    face.clear();
    for (uint32_t i = 0; i < size; ++i) {
      const detail::ObjCorner& k = obj.corners[next++];
      // UVs and normals are kept only when every corner has them.
      if (k.vt) any_vt = true; else all_vt = false;
      if (k.vn) any_vn = true; else all_vn = false;
      auto [it, inserted] = corner_index.emplace(k, uint32_t(corners.size()));
      if (inserted) corners.push_back(k);
      face.push_back(it->second);
    }
    ++rep.polygons;
    if (face.size() < 3) {
      ++rep.degenerate_faces;
    } else {
      for (size_t i = 1; i + 1 < face.size(); ++i) {
        indices.push_back(face[0]);
        indices.push_back(face[i]);
        indices.push_back(face[i + 1]);
      }
    }
  }

  Mesh mesh;
  mesh.positions.reserve(corners.size());
  const bool keep_uvs = any_vt && all_vt;
  const bool keep_normals = any_vn && all_vn;
  for (const detail::ObjCorner& k : corners) {
    mesh.positions.push_back(obj.v[size_t(k.v - 1)]);
    if (keep_uvs) mesh.uvs.push_back(obj.vt[size_t(k.vt - 1)]);
    if (keep_normals) mesh.normals.push_back(obj.vn[size_t(k.vn - 1)]);
  }
  mesh.indices = std::move(indices);
  rep.triangles = mesh.triangle_count();
  if (report) *report = rep;
  return mesh;
}
Result<Mesh> read_obj(const std::string& path, ObjReadReport* report) {
  auto text = read_text_file(path);
  if (!text) return text.status();
  return parse_obj(*text, path, report);
}

Status write_obj(const std::string& path, const Mesh& mesh) {
  MACHTEX_RETURN_IF_ERROR(validate(mesh, path));
  std::string out;
  out.reserve(mesh.positions.size() * 40 + mesh.indices.size() * 12);
  out += "# written by machtex\n";
  char buf[128];
  for (const glm::vec3& p : mesh.positions) {
    int n = std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    out.append(buf, size_t(n));
  }
  const bool uvs = mesh.has_uvs(), normals = mesh.has_normals();
  if (uvs)
    for (const glm::vec2& t : mesh.uvs) {
      int n = std::snprintf(buf, sizeof buf, "vt %.9g %.9g\n", t.x, 1.0 - t.y);
      out.append(buf, size_t(n));
    }
  if (normals)
    for (const glm::vec3& q : mesh.normals) {
      int n = std::snprintf(buf, sizeof buf, "vn %.7g %.7g %.7g\n", q.x, q.y, q.z);
      out.append(buf, size_t(n));
    }
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = mesh.indices[3 * t + k] + 1;
      int n;
      if (uvs && normals) n = std::snprintf(buf, sizeof buf, " %u/%u/%u", i, i, i);
      else if (uvs) n = std::snprintf(buf, sizeof buf, " %u/%u", i, i);
      else if (normals) n = std::snprintf(buf, sizeof buf, " %u//%u", i, i);
      else n = std::snprintf(buf, sizeof buf, " %u", i);
      out.append(buf, size_t(n));
    }
    out += '\n';
  }
  return write_file_atomically(path, out);
}

}  // namespace machtex
