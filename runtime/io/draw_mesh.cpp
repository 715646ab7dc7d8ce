#include "runtime/io/draw_mesh.h"

#include <cctype>

#include "runtime/file_util.h"
#include "runtime/io/obj_parse.h"

namespace machtex {

Result<DrawMesh> parse_draw_mesh(const std::string& text, const std::string& name) {
  auto parsed = detail::parse_obj_polygons(text, name);
  if (!parsed) return parsed.status();
  const detail::ObjPolygons& obj = *parsed;
  if (obj.v.empty()) return Status::error(name + ": no vertices");
  DrawMesh mesh;
  mesh.positions = obj.v;  // corners name vertices by position alone: no splitting by vt or vn
  size_t next = 0;
  for (const uint32_t size : obj.face_sizes) {
    const detail::ObjCorner* face = obj.corners.data() + next;
    next += size;
    for (uint32_t i = 1; i + 1 < size; ++i)
      for (const uint32_t c : {0u, i, i + 1}) mesh.indices.push_back(uint32_t(face[c].v - 1));
  }
  if (mesh.indices.empty()) return Status::error(name + ": no face with three corners");
  return mesh;
}

Result<DrawMesh> read_draw_mesh(const std::string& path) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".obj")
    return Status::error(path + ": not an .obj file (players read OBJ meshes; `machtex render --mesh` reads obj, ply, "
                                "off, stl and om)");
  auto text = read_text_file(path);
  if (!text) return text.status();
  return parse_draw_mesh(*text, path);
}

}  // namespace machtex
