#include "geometry/obj_io.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "runtime/file_util.h"

namespace machtex {

namespace {

struct Cursor {
  const char* p;
  const char* end;
  void skip_space() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  }
  bool at_line_end() const { return p >= end || *p == '\n' || *p == '#'; }
  bool read_float(float* out) {
    skip_space();
    // std::from_chars for float is available in GCC 11+.
    auto r = std::from_chars(p, end, *out);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
  bool read_int(long* out) {
    auto r = std::from_chars(p, end, *out);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
  void next_line() {
    while (p < end && *p != '\n') ++p;
    if (p < end) ++p;
  }
};

struct Corner {
  long v = 0, vt = 0, vn = 0;
  bool operator==(const Corner& o) const { return v == o.v && vt == o.vt && vn == o.vn; }
};
struct CornerHash {
  size_t operator()(const Corner& c) const {
    return size_t(c.v) * 73856093u ^ size_t(c.vt) * 19349663u ^ size_t(c.vn) * 83492791u;
  }
};

}  // namespace

Result<Mesh> parse_obj(const std::string& text, const std::string& name, ObjReadReport* report) {
  std::vector<glm::vec3> v;
  std::vector<glm::vec2> vt;
  std::vector<glm::vec3> vn;
  std::vector<Corner> corners;  // unique corners in order of first use
  std::unordered_map<Corner, uint32_t, CornerHash> corner_index;
  std::vector<uint32_t> indices;
  ObjReadReport rep;
  bool any_vt = false, any_vn = false, all_vt = true, all_vn = true;

  Cursor c{text.data(), text.data() + text.size()};
  size_t line = 0;
  auto fail = [&](const std::string& what) {
    return Status::error(name + ":" + std::to_string(line) + ": " + what);
  };
  std::vector<uint32_t> face;
  while (c.p < c.end) {
    ++line;
    c.skip_space();
    if (c.at_line_end()) { c.next_line(); continue; }
    const char* word = c.p;
    while (c.p < c.end && !std::isspace(static_cast<unsigned char>(*c.p))) ++c.p;
    const std::string_view key(word, size_t(c.p - word));
    if (key == "v") {
      glm::vec3 p;
      if (!c.read_float(&p.x) || !c.read_float(&p.y) || !c.read_float(&p.z)) return fail("malformed vertex");
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return fail("vertex is not finite");
      v.push_back(p);
    } else if (key == "vt") {
      glm::vec2 t;
      if (!c.read_float(&t.x) || !c.read_float(&t.y)) return fail("malformed texture coordinate");
      vt.push_back({t.x, 1.f - t.y});  // OBJ's origin is bottom-left
    } else if (key == "vn") {
      glm::vec3 n;
      if (!c.read_float(&n.x) || !c.read_float(&n.y) || !c.read_float(&n.z)) return fail("malformed normal");
      vn.push_back(n);
    } else if (key == "f") {
      face.clear();
      for (;;) {
        c.skip_space();
        if (c.at_line_end()) break;
        Corner k;
        if (!c.read_int(&k.v)) return fail("malformed face");
        if (c.p < c.end && *c.p == '/') {
          ++c.p;
          if (c.p < c.end && *c.p != '/') {
            if (!c.read_int(&k.vt)) return fail("malformed face texture index");
          }
          if (c.p < c.end && *c.p == '/') {
            ++c.p;
            if (!c.read_int(&k.vn)) return fail("malformed face normal index");
          }
        }
        auto resolve = [](long i, size_t n) -> long { return i < 0 ? long(n) + i + 1 : i; };
        k.v = resolve(k.v, v.size());
        if (k.v < 1 || size_t(k.v) > v.size()) return fail("face names a vertex that does not exist");
        if (k.vt != 0) {
          k.vt = resolve(k.vt, vt.size());
          if (k.vt < 1 || size_t(k.vt) > vt.size()) return fail("face names a texture coordinate that does not exist");
        }
        if (k.vn != 0) {
          k.vn = resolve(k.vn, vn.size());
          if (k.vn < 1 || size_t(k.vn) > vn.size()) return fail("face names a normal that does not exist");
        }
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
    // Other statements (o, g, s, usemtl, mtllib, l, p) carry nothing the proxy needs.
    c.next_line();
  }
  if (v.empty()) return Status::error(name + ": no vertices");

  Mesh mesh;
  mesh.positions.reserve(corners.size());
  const bool keep_uvs = any_vt && all_vt;
  const bool keep_normals = any_vn && all_vn;
  for (const Corner& k : corners) {
    mesh.positions.push_back(v[size_t(k.v - 1)]);
    if (keep_uvs) mesh.uvs.push_back(vt[size_t(k.vt - 1)]);
    if (keep_normals) mesh.normals.push_back(vn[size_t(k.vn - 1)]);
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
