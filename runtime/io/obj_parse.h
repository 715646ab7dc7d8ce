#pragma once
// The OBJ tokeniser shared by read_obj (triangle meshes, geometry/obj_io.h), read_cage
// (subdivision cages, geometry/subdiv.h) and read_draw_mesh (the meshes a player draws,
// runtime/io/draw_mesh.h): one pass over the text that keeps polygons as polygons and resolves
// negative indices. What each reader makes of the polygons (fans, or OpenSubdiv faces) is its own
// business. The standard library and GLM only.

#include <glm/glm.hpp>

#include <charconv>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/status.h"

namespace machtex::detail {

// A read position inside the OBJ text; statements end at '\n' or at a '#' comment.
struct ObjCursor {
  const char* p;
  const char* end;
  void skip_space() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  }
  bool at_line_end() const { return p >= end || *p == '\n' || *p == '#'; }
  bool read_float(float* out) {
    skip_space();
    auto r = std::from_chars(p, end, *out);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
  // No leading space is skipped: face corners are "v/vt/vn" with nothing between the parts.
  bool read_int(long* out) {
    auto r = std::from_chars(p, end, *out);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
  // The next run of non-space characters on this line; false at the line's end.
  bool read_word(std::string_view* out) {
    skip_space();
    if (at_line_end()) return false;
    const char* w = p;
    while (p < end && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n') ++p;
    *out = std::string_view(w, size_t(p - w));
    return true;
  }
  void next_line() {
    while (p < end && *p != '\n') ++p;
    if (p < end) ++p;
  }
};

// One face corner: 1-based indices into v, vt, vn after resolving negative ones; 0 = absent.
struct ObjCorner {
  long v = 0, vt = 0, vn = 0;
  bool operator==(const ObjCorner& o) const { return v == o.v && vt == o.vt && vn == o.vn; }
};

struct ObjPolygons {
  std::vector<glm::vec3> v;
  std::vector<glm::vec2> vt;  // v already flipped: origin top-left (docs/method.md "Conventions")
  std::vector<glm::vec3> vn;
  std::vector<ObjCorner> corners;    // the corners of every face, face after face
  std::vector<uint32_t> face_sizes;  // corners per face, as written (may be < 3)
  std::vector<uint32_t> face_lines;  // 1-based line of each face, for messages
};

// Called for every statement other than v, vt, vn and f (o, g, s, usemtl, t, ...), with the
// cursor just past the keyword and the statement's 1-based line. An error stops the parse; its
// message is prefixed with "name:line: ". Without a handler such statements are skipped.
using ObjStatementHandler =
    std::function<Status(std::string_view keyword, ObjCursor* rest, size_t line)>;

// Parses v, vt, vn and f. Errors ("name:line: what"): malformed numbers, non-finite vertices,
// face indices (v, vt, vn) that name an element not read so far. An empty file is not an
// error here; the callers decide.
Result<ObjPolygons> parse_obj_polygons(const std::string& text, const std::string& name,
                                       const ObjStatementHandler& other = {});

}  // namespace machtex::detail
