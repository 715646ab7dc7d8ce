#include "runtime/io/obj_parse.h"

#include <cctype>
#include <cmath>

namespace machtex {

namespace detail {

Result<ObjPolygons> parse_obj_polygons(const std::string& text, const std::string& name,
                                       const ObjStatementHandler& other) {
  ObjPolygons out;
  ObjCursor c{text.data(), text.data() + text.size()};
  size_t line = 0;
  auto fail = [&](const std::string& what) {
    return Status::error(name + ":" + std::to_string(line) + ": " + what);
  };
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
      out.v.push_back(p);
    } else if (key == "vt") {
      glm::vec2 t;
      if (!c.read_float(&t.x) || !c.read_float(&t.y)) return fail("malformed texture coordinate");
      out.vt.push_back({t.x, 1.f - t.y});  // OBJ's origin is bottom-left
    } else if (key == "vn") {
      glm::vec3 n;
      if (!c.read_float(&n.x) || !c.read_float(&n.y) || !c.read_float(&n.z)) return fail("malformed normal");
      out.vn.push_back(n);
    } else if (key == "f") {
      uint32_t size = 0;
      for (;;) {
        c.skip_space();
        if (c.at_line_end()) break;
        ObjCorner k;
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
        // Negative indices count back from the elements read so far, not from the file's end.
        auto resolve = [](long i, size_t n) -> long { return i < 0 ? long(n) + i + 1 : i; };
        k.v = resolve(k.v, out.v.size());
        if (k.v < 1 || size_t(k.v) > out.v.size()) return fail("face names a vertex that does not exist");
        if (k.vt != 0) {
          k.vt = resolve(k.vt, out.vt.size());
          if (k.vt < 1 || size_t(k.vt) > out.vt.size())
            return fail("face names a texture coordinate that does not exist");
        }
        if (k.vn != 0) {
          k.vn = resolve(k.vn, out.vn.size());
          if (k.vn < 1 || size_t(k.vn) > out.vn.size()) return fail("face names a normal that does not exist");
        }
        out.corners.push_back(k);
        ++size;
      }
      out.face_sizes.push_back(size);
      out.face_lines.push_back(uint32_t(line));
    } else if (other) {
      Status s = other(key, &c, line);
      if (!s) return fail(s.message());
    }
    c.next_line();
  }
  return out;
}

}  // namespace detail

}  // namespace machtex
