#include "geometry/mesh_io.h"

// OpenMesh's readers drive a BaseImporter; ours (MeshImporter below) records exactly what the file
// says, so faces that a halfedge mesh refuses (non-manifold fans, duplicates) survive into the plain
// Mesh. The readers trust their input more than we do (an ASCII stream that fails silently reads
// zeros; a truncated binary file can make them loop over garbage counts), so each format gets a
// cheap structural pre-check of its own before OpenMesh sees it. PLY, OFF, STL and OM are written
// here directly, because OpenMesh's writers export a halfedge mesh and so would split non-manifold
// faces apart.

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/Options.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/Mesh/BaseKernel.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <strings.h>
#include <unordered_map>
#include <unordered_set>

#include "geometry/detail/hashing.h"
#include "geometry/obj_io.h"
#include "runtime/file_util.h"

namespace machtex {

namespace {

constexpr const char* kKnownExtensions = ".obj .ply .off .stl .om";

// ------------------------------------------------------------------------------------------
// The importer: a flat record of vertices, their attributes and faces (vertex lists, or the
// halfedge loops of .om files from version 2.0 on).

class MeshImporter : public OpenMesh::IO::BaseImporter {
 public:
  using VH = OpenMesh::VertexHandle;
  using HH = OpenMesh::HalfedgeHandle;
  using FH = OpenMesh::FaceHandle;

  std::vector<glm::vec3> points;
  std::vector<glm::vec3> vertex_normals;  // filled lazily to points.size()
  std::vector<glm::vec2> vertex_uvs;
  std::vector<uint8_t> has_vertex_uv;
  std::vector<uint32_t> face_start{0};    // faces as vertex lists (CSR)
  std::vector<int> face_vertices;
  std::vector<glm::vec2> corner_uvs;      // parallel to face_vertices
  std::vector<uint8_t> has_corner_uv;
  // Halfedge topology (.om >= 2.0): halfedge 2k runs from edge k's first vertex to its second.
  std::vector<int> he_to, he_next, he_face;
  std::vector<glm::vec2> he_uv;
  std::vector<uint8_t> he_has_uv;
  std::vector<int> face_halfedge;
  size_t add_face_calls = 0;
  size_t empty_faces = 0;  // faces without a corner: what OFF's reader makes of unreadable input

  VH add_vertex(const OpenMesh::Vec3f& p) override {
    points.push_back({p[0], p[1], p[2]});
    return VH(int(points.size() - 1));
  }
  VH add_vertex(const OpenMesh::Vec3d& p) override {
    return add_vertex(OpenMesh::Vec3f(float(p[0]), float(p[1]), float(p[2])));
  }
  VH add_vertex() override { return add_vertex(OpenMesh::Vec3f(0.f, 0.f, 0.f)); }
  void set_point(VH v, const OpenMesh::Vec3f& p) override {
    if (valid(v)) points[size_t(v.idx())] = {p[0], p[1], p[2]};
  }

  HH add_edge(VH a, VH b) override {
    he_to.push_back(b.idx());
    he_to.push_back(a.idx());
    he_next.resize(he_to.size(), -1);
    he_face.resize(he_to.size(), -1);
    return HH(int(he_to.size() - 2));
  }
  void set_next(HH h, HH n) override {
    if (h.idx() >= 0 && size_t(h.idx()) < he_next.size()) he_next[size_t(h.idx())] = n.idx();
  }
  void set_face(HH h, FH f) override {
    if (h.idx() >= 0 && size_t(h.idx()) < he_face.size()) he_face[size_t(h.idx())] = f.idx();
  }
  FH add_face(HH h) override {
    ++add_face_calls;
    face_halfedge.push_back(h.idx());
    return FH(int(face_halfedge.size() - 1));
  }

  FH add_face(const VHandles& vs) override {
    ++add_face_calls;
    empty_faces += vs.empty();
    for (const VH& v : vs) face_vertices.push_back(v.idx());
    corner_uvs.resize(face_vertices.size());
    has_corner_uv.resize(face_vertices.size(), 0);
    face_start.push_back(uint32_t(face_vertices.size()));
    return FH(int(face_start.size() - 2));
  }

  void add_face_texcoords(FH f, VH first, const std::vector<OpenMesh::Vec2f>& uvs) override {
    if (f.idx() < 0 || size_t(f.idx()) + 1 >= face_start.size()) return;
    const size_t begin = face_start[size_t(f.idx())], n = face_start[size_t(f.idx()) + 1] - begin;
    size_t offset = 0;
    for (size_t k = 0; k < n; ++k)
      if (face_vertices[begin + k] == first.idx()) { offset = k; break; }
    for (size_t i = 0; i < uvs.size() && i < n; ++i) {
      const size_t c = begin + (offset + i) % n;
      corner_uvs[c] = {uvs[i][0], uvs[i][1]};
      has_corner_uv[c] = 1;
    }
  }
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_texcoord(HH h, const OpenMesh::Vec2f& t) override {
    if (h.idx() < 0) return;
    if (he_uv.size() <= size_t(h.idx())) {
      he_uv.resize(size_t(h.idx()) + 1);
      he_has_uv.resize(size_t(h.idx()) + 1, 0);
    }
    he_uv[size_t(h.idx())] = {t[0], t[1]};
    he_has_uv[size_t(h.idx())] = 1;
  }
  void set_texcoord(VH v, const OpenMesh::Vec2f& t) override {
    if (!valid(v)) return;
    vertex_uvs.resize(points.size());
    has_vertex_uv.resize(points.size(), 0);
    vertex_uvs[size_t(v.idx())] = {t[0], t[1]};
    has_vertex_uv[size_t(v.idx())] = 1;
  }
  void set_normal(VH v, const OpenMesh::Vec3f& n) override {
    if (!valid(v)) return;
    vertex_normals.resize(points.size(), glm::vec3(0.f));
    vertex_normals[size_t(v.idx())] = {n[0], n[1], n[2]};
  }
  void set_normal(VH v, const OpenMesh::Vec3d& n) override {
    set_normal(v, OpenMesh::Vec3f(float(n[0]), float(n[1]), float(n[2])));
  }

  // What the proxy does not carry: colours, status bits, face normals, texture indices, 3D uvs.
  void set_face_texindex(FH, int) override {}
  void set_halfedge(VH, HH) override {}
  void set_color(VH, const OpenMesh::Vec3uc&) override {}
  void set_color(VH, const OpenMesh::Vec4uc&) override {}
  void set_color(VH, const OpenMesh::Vec3f&) override {}
  void set_color(VH, const OpenMesh::Vec4f&) override {}
  void set_status(VH, const OpenMesh::Attributes::StatusInfo&) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(VH, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HH, const OpenMesh::Vec3f&) override {}
  void set_status(HH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FH, const OpenMesh::Vec3f&) override {}
  void set_normal(FH, const OpenMesh::Vec3d&) override {}
  void set_color(FH, const OpenMesh::Vec3uc&) override {}
  void set_color(FH, const OpenMesh::Vec4uc&) override {}
  void set_color(FH, const OpenMesh::Vec3f&) override {}
  void set_color(FH, const OpenMesh::Vec4f&) override {}
  void set_status(FH, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

  // The OM reader insists on a kernel (for named custom properties, which we never request).
  OpenMesh::BaseKernel* kernel() override { return &kernel_; }

  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return face_start.size() - 1 + face_halfedge.size(); }
  size_t n_edges() const override { return he_to.size() / 2; }

  // Face f's corners as (vertex, uv, has uv); false when a halfedge loop is broken.
  struct Corner {
    int vertex;
    glm::vec2 uv;
    bool has_uv;
  };
  bool halfedge_face(size_t f, std::vector<Corner>* corners) const {
    corners->clear();
    const int start = face_halfedge[f];
    int h = start;
    for (size_t steps = 0; steps <= he_to.size(); ++steps) {
      if (h < 0 || size_t(h) >= he_to.size()) return false;
      const bool uv = size_t(h) < he_has_uv.size() && he_has_uv[size_t(h)];
      corners->push_back({he_to[size_t(h)], uv ? he_uv[size_t(h)] : glm::vec2(0.f), uv});
      h = he_next[size_t(h)];
      if (h == start) return true;
    }
    return false;
  }

 private:
  bool valid(VH v) const { return v.idx() >= 0 && size_t(v.idx()) < points.size(); }
  OpenMesh::BaseKernel kernel_;
};

// OpenMesh writes to its own multiplexed streams (omerr, omlog, omout), connected to the standard
// streams by default. During a read they go to a buffer instead, so stderr gets only our one-line
// errors, and the last thing OpenMesh said can go into the message.
class OpenMeshLogCapture {
 public:
  // OpenMesh's mostream::disconnect does not free what connect allocated, so the streams are
  // redirected once, for the life of the process (OpenMesh is only used for reading here, under
  // the read mutex), and each read starts with an empty buffer.
  OpenMeshLogCapture() {
    static std::once_flag once;
    std::call_once(once, [] {
      for (OpenMesh::mostream* s : {&omerr(), &omlog(), &omout()}) {
        s->disconnect(std::cerr);
        s->disconnect(std::clog);
        s->disconnect(std::cout);
        s->connect(buffer());
      }
    });
    flush();
    buffer().str("");
    buffer().clear();
  }
  // The last non-empty line OpenMesh printed, or "".
  std::string last_line() {
    flush();
    std::istringstream in(buffer().str());
    std::string line, last;
    while (std::getline(in, line)) {
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
      if (!line.empty()) last = line;
    }
    return last;
  }

 private:
  // Never destroyed: OpenMesh's streams may still flush into it during static destruction.
  static std::ostringstream& buffer() {
    static std::ostringstream* b = new std::ostringstream;
    return *b;
  }
  static void flush() {
    for (OpenMesh::mostream* s : {&omerr(), &omlog(), &omout()}) s->flush();
  }
};

// OpenMesh's reader singletons keep per-file state, and the log streams are global.
std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}

// ------------------------------------------------------------------------------------------
// Structural pre-checks.

struct PlyProperty {
  std::string name;
  int size = 0;        // bytes of a scalar, or of a list entry
  int count_size = 0;  // bytes of a list's count; 0 = not a list
  bool is_float = false;  // the scalar or list entry is a float or double
};
struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};
struct PlyHeader {
  std::string format;  // ascii, binary_little_endian, binary_big_endian
  std::vector<PlyElement> elements;
  size_t data_offset = 0;
  uint64_t count(const std::string& element) const {
    for (const PlyElement& e : elements)
      if (e.name == element) return e.count;
    return 0;
  }
};

bool ply_type_is_float(const std::string& t) {
  return t == "float" || t == "float32" || t == "double" || t == "float64";
}

int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// The header as OpenMesh's PLY reader scans it (_PLYReader_::can_u_read): a first line "ply",
// then whitespace-separated tokens up to the token "end_header" (not merely the text: a token
// "xend_header" does not end it); "comment" skips the rest of its line, the other keywords take
// their tokens. OpenMesh stops only at that token and never checks a conversion, so a header
// without it, or with a token it cannot convert (an element count "x"), would make it loop
// forever: such headers are refused here. Its binary body starts 12 bytes after the token before
// "end_header" (a newline, "end_header", a newline; 14 with "\r\n"), its ASCII body right after
// the token; data_offset is that byte, so that the checks below look at what OpenMesh will read.
Result<PlyHeader> parse_ply_header(const std::vector<uint8_t>& bytes, const std::string& path) {
  auto fail = [&](const std::string& what) { return Status::error(path + ": not a valid PLY file: " + what); };
  constexpr size_t kMaxHeaderBytes = 1u << 20;
  std::istringstream in(std::string(bytes.begin(), bytes.begin() + std::min(bytes.size(), kMaxHeaderBytes)));
  std::string line;
  std::getline(in, line);
  while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
  if (line != "ply" && line != "PLY") return fail("it does not start with 'ply'");
  PlyHeader h;
  std::string keyword;
  float version = 0;
  if (!(in >> keyword) || keyword != "format") return fail("no format line");
  if (!(in >> h.format >> version)) return fail("malformed format line");
  if (h.format != "ascii" && h.format != "binary_little_endian" && h.format != "binary_big_endian")
    return fail("unknown format '" + h.format + "'");
  static const char* const kKeywords[] = {"format", "comment", "obj_info", "element", "property", "end_header"};
  for (;;) {
    const std::streamoff before = in.tellg();
    if (!(in >> keyword)) return fail("no end_header line");
    if (keyword == "end_header") {
      if (h.format == "ascii") {
        const std::streamoff after = in.tellg();
        h.data_offset = after < 0 ? bytes.size() : size_t(after);
      } else {
        const size_t at = size_t(before);
        const bool crlf = at + 1 < bytes.size() && bytes[at] == '\r' && bytes[at + 1] == '\n';
        h.data_offset = at + (crlf ? 14 : 12);
        if (h.data_offset > bytes.size()) return fail("nothing after end_header");
      }
      break;
    }
    if (keyword == "comment") {
      std::getline(in, line);
    } else if (keyword == "obj_info") {
      // OpenMesh skips an unknown keyword one token at a time, so the words of this line would
      // be read as keywords if it does not skip the line as a comment; keep them harmless.
      std::getline(in, line);
      std::istringstream words(line);
      std::string word;
      while (words >> word)
        for (const char* k : kKeywords)
          if (word == k) return fail("a header keyword inside obj_info ('" + line + "')");
    } else if (keyword == "element") {
      PlyElement e;
      unsigned int count = 0;  // OpenMesh's type
      if (!(in >> e.name >> count)) return fail("malformed element line");
      e.count = count;
      h.elements.push_back(e);
    } else if (keyword == "property") {
      if (h.elements.empty()) return fail("a property before any element");
      std::string type;
      PlyProperty p;
      if (!(in >> type)) return fail("malformed property line");
      if (type == "list") {
        std::string count_type, item_type;
        if (!(in >> count_type >> item_type >> p.name)) return fail("malformed list property");
        p.count_size = ply_type_size(count_type);
        p.size = ply_type_size(item_type);
        p.is_float = ply_type_is_float(item_type);
        if (!p.count_size || !p.size)
          return fail("unknown list type in 'property list " + count_type + " " + item_type + " " + p.name + "'");
      } else {
        if (!(in >> p.name)) return fail("malformed property line");
        p.size = ply_type_size(type);
        p.is_float = ply_type_is_float(type);
        if (!p.size) return fail("unknown property type in 'property " + type + " " + p.name + "'");
      }
      // OpenMesh 9's PLY reader skips an unknown property as one scalar, so any other list (a
      // MeshLab "texcoord" per corner, say) would throw the rest of the file out of step.
      if (p.count_size && !(h.elements.back().name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index")))
        return Status::error(path + ": PLY list property '" + p.name + "' of element '" + h.elements.back().name +
                             "' is not supported (OpenMesh's reader cannot skip it)");
      h.elements.back().properties.push_back(p);
    } else {
      return fail("unknown header keyword '" + keyword + "'");
    }
  }
  // OpenMesh makes an item of an element without properties from nothing (a vertex at the
  // origin), so its count would be backed by no bytes at all.
  for (const PlyElement& e : h.elements)
    if (e.count > 0 && e.properties.empty())
      return fail("element '" + e.name + "' has " + std::to_string(e.count) + " items but no properties");
  return h;
}

uint64_t read_uint(const uint8_t* p, int size, bool big_endian) {
  uint64_t v = 0;
  for (int i = 0; i < size; ++i) v |= uint64_t(p[big_endian ? size - 1 - i : i]) << (8 * i);
  return v;
}

// The whitespace-separated tokens of an ASCII body, in the order `stream >> value` reads them.
// OpenMesh's ASCII readers never check a conversion: at a token that does not convert, their
// stream fails and every later value is zero or stale (a stale corner count it loops over), so
// the walks below require every token OpenMesh converts to convert completely.
struct AsciiTokens {
  const std::vector<uint8_t>& bytes;
  size_t at;
  bool next(std::string_view* token) {
    while (at < bytes.size() && std::isspace(bytes[at])) ++at;
    if (at >= bytes.size()) return false;
    const size_t begin = at;
    while (at < bytes.size() && !std::isspace(bytes[at])) ++at;
    *token = std::string_view(reinterpret_cast<const char*>(bytes.data()) + begin, at - begin);
    return true;
  }
  // What std::getline after such a read consumes: the rest of the line and its newline.
  void skip_line() {
    while (at < bytes.size() && bytes[at] != '\n') ++at;
    if (at < bytes.size()) ++at;
  }
  size_t remaining() const { return bytes.size() - std::min(at, bytes.size()); }
};

// A whole token as an integer (an optional sign, digits), within [lowest, highest].
bool integer_token(std::string_view t, int64_t lowest, int64_t highest, int64_t* value) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || end != t.data() + t.size() || v < lowest || v > highest) return false;
  *value = v;
  return true;
}
// A whole token as a number (integer or decimal, optionally with an exponent).
bool number_token(std::string_view t) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && end == t.data() + t.size();
}

// Walks an ASCII PLY body as OpenMesh reads it: per item, one token per scalar property, and
// for a list its count and that many entries. Every item the header declares must be there: a
// count larger than what follows would have OpenMesh loop over it (a face of 4 billion corners
// in 40 bytes of file).
Status check_ascii_ply(const std::vector<uint8_t>& bytes, const PlyHeader& h, const std::string& path) {
  AsciiTokens in{bytes, h.data_offset};
  for (const PlyElement& e : h.elements) {
    for (uint64_t i = 0; i < e.count; ++i) {
      auto where = [&] { return e.name + " " + std::to_string(i) + " of " + std::to_string(e.count); };
      for (const PlyProperty& p : e.properties) {
        auto value = [&](bool is_float) -> Status {
          std::string_view t;
          if (!in.next(&t))
            return Status::error(path + ": truncated ASCII PLY: " + where() + " runs past the end of the file");
          int64_t unused;
          if (is_float ? !number_token(t) : !integer_token(t, INT64_MIN, INT64_MAX, &unused))
            return Status::error(path + ": ASCII PLY: " + where() + ": '" + std::string(t) + "' is not " +
                                 (is_float ? "a number" : "an integer") + " (property '" + p.name + "')");
          return Status::ok();
        };
        if (!p.count_size) {
          MACHTEX_RETURN_IF_ERROR(value(p.is_float));
          continue;
        }
        std::string_view t;
        if (!in.next(&t))
          return Status::error(path + ": truncated ASCII PLY: " + where() + " runs past the end of the file");
        int64_t n = 0;
        const int64_t highest = p.count_size >= 4 ? int64_t(UINT32_MAX) : (int64_t(1) << (8 * p.count_size)) - 1;
        if (!integer_token(t, 0, highest, &n))
          return Status::error(path + ": ASCII PLY: " + where() + ": list count '" + std::string(t) + "' is not a count");
        if (uint64_t(n) > in.remaining() / 2)  // at least a digit and a space per entry
          return Status::error(path + ": truncated ASCII PLY: " + where() + " declares " + std::to_string(n) +
                               " entries, more than the rest of the file holds");
        for (int64_t k = 0; k < n; ++k) MACHTEX_RETURN_IF_ERROR(value(p.is_float));
      }
    }
  }
  return Status::ok();
}

// Walks a binary PLY body: every element item must fit in the file, and positions be finite.
Status check_binary_ply(const std::vector<uint8_t>& bytes, const PlyHeader& h, const std::string& path) {
  const bool big = h.format == "binary_big_endian";
  size_t at = h.data_offset;
  for (const PlyElement& e : h.elements) {
    for (uint64_t i = 0; i < e.count; ++i) {
      for (const PlyProperty& p : e.properties) {
        auto truncated = [&] {
          return Status::error(path + ": truncated binary PLY: " + e.name + " " + std::to_string(i) + " of " +
                               std::to_string(e.count) + " runs past the end of the file (" +
                               std::to_string(bytes.size()) + " bytes)");
        };
        uint64_t n = 1;
        if (p.count_size) {
          if (at + size_t(p.count_size) > bytes.size()) return truncated();
          n = read_uint(&bytes[at], p.count_size, big);
          at += size_t(p.count_size);
        }
        if (n * uint64_t(p.size) > bytes.size() - std::min(at, bytes.size())) return truncated();
        if (e.name == "vertex" && !p.count_size && p.size == 4 && (p.name == "x" || p.name == "y" || p.name == "z")) {
          uint32_t bits = uint32_t(read_uint(&bytes[at], 4, big));
          float f;
          std::memcpy(&f, &bits, 4);
          if (!std::isfinite(f))
            return Status::error(path + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
        }
        at += size_t(n * uint64_t(p.size));
      }
    }
  }
  return Status::ok();
}

// ASCII readers turn "nan" into a failed stream and zeros from there on; refuse such files first.
Status check_ascii_finite(const std::vector<uint8_t>& bytes, size_t from, const std::string& path) {
  std::string token;
  for (size_t i = from; i <= bytes.size(); ++i) {
    const char c = i < bytes.size() ? char(bytes[i]) : ' ';
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (!token.empty()) {
        std::string t = token;
        std::transform(t.begin(), t.end(), t.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
        if (t[0] == '+' || t[0] == '-') t.erase(0, 1);
        if (t.rfind("nan", 0) == 0 || t.rfind("inf", 0) == 0)
          return Status::error(path + ": a coordinate is not finite ('" + token + "')");
        token.clear();
      }
    } else if (token.size() < 16) {
      token += c;
    }
  }
  return Status::ok();
}

struct OffHeader {
  bool binary = false;
  bool texcoords = false, colours = false, normals = false;  // the [ST][C][N] prefixes
  uint64_t vertices = 0, faces = 0;
};

// The first line as OpenMesh's OFF reader reads it (_OFFReader_::can_u_read):
// [ST][C][N][4][n]OFF, then " BINARY" for a binary body; the prefixes say which vertex
// attributes follow the coordinates. The body is then walked as OpenMesh will read it, because
// OpenMesh reserves for and loops over whatever counts it reads: an ASCII body a token at a time
// (3 coordinates, 3 more with N, then the rest of the line; per face a corner count, that many
// indices, with C the rest of the line), a binary one as 32-bit values (per vertex 3 floats, 3
// more with N, 3 colour ints with C, 2 floats with ST; per face a count and the indices).
Result<OffHeader> parse_off_header(const std::vector<uint8_t>& bytes, const std::string& path) {
  auto fail = [&](const std::string& what) { return Status::error(path + ": not a valid OFF file: " + what); };
  const std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const size_t eol = all.find('\n');
  const std::string_view first = all.substr(0, eol == std::string_view::npos ? all.size() : eol);
  if (first.size() > 1000) return fail("it does not start with an OFF keyword");
  OffHeader h;
  size_t p = 0, left = first.size() + (eol == std::string_view::npos ? 0 : 1);  // as istream::gcount
  auto at = [&](size_t k) { return p + k < first.size() ? first[p + k] : '\0'; };
  if (left > 1 && at(0) == 'S' && at(1) == 'T') h.texcoords = true, p += 2, left -= 2;
  if (left > 0 && at(0) == 'C') h.colours = true, ++p, --left;
  if (left > 0 && at(0) == 'N') h.normals = true, ++p, --left;
  if (left > 0 && (at(0) == '4' || at(0) == 'n')) return fail("4D vertices are not supported");
  if (left < 3 || at(0) != 'O' || at(1) != 'F' || at(2) != 'F') return fail("it does not start with an OFF keyword");
  p += 4;
  left = left >= 4 ? left - 4 : 0;
  h.binary = left >= 6 && p + 6 <= first.size() && first.substr(p, 6) == "BINARY";
  if (eol == std::string_view::npos) return fail("no vertex and face counts");
  const size_t body = eol + 1;
  if (h.binary) {
    if (bytes.size() < body + 12) return fail("no vertex and face counts");
    h.vertices = read_uint(&bytes[body], 4, false);
    h.faces = read_uint(&bytes[body + 4], 4, false);
    const uint64_t vertex_bytes = 12 + (h.normals ? 12 : 0) + (h.colours ? 12 : 0) + (h.texcoords ? 8 : 0);
    auto truncated = [&](const std::string& where) {
      return Status::error(path + ": truncated binary OFF: it declares " + std::to_string(h.vertices) +
                           " vertices and " + std::to_string(h.faces) + " faces" + where);
    };
    size_t at_byte = body + 12;
    if (h.vertices * vertex_bytes + h.faces * 4 > bytes.size() - at_byte) return truncated("");
    at_byte += size_t(h.vertices * vertex_bytes);
    for (uint64_t f = 0; f < h.faces; ++f) {
      if (bytes.size() - at_byte < 4) return truncated(", face " + std::to_string(f) + " is missing");
      const uint64_t n = read_uint(&bytes[at_byte], 4, false);
      at_byte += 4;
      if (n > (bytes.size() - at_byte) / 4)
        return truncated(", face " + std::to_string(f) + " has " + std::to_string(n) + " corners, more than the file holds");
      at_byte += size_t(4 * n);
    }
    return h;
  }
  AsciiTokens in{bytes, body};
  std::string_view t;
  int64_t counts[3] = {0, 0, 0};  // vertices, faces, edges (unused), as OpenMesh's unsigned ints
  for (int64_t& c : counts)
    if (!in.next(&t) || !integer_token(t, 0, UINT32_MAX, &c)) return fail("no vertex and face counts");
  h.vertices = uint64_t(counts[0]);
  h.faces = uint64_t(counts[1]);
  // At least "x y z\n" per vertex and "n\n" per face.
  if (h.vertices * 6 + h.faces * 2 > bytes.size() - body)
    return Status::error(path + ": truncated OFF: it declares " + std::to_string(h.vertices) + " vertices and " +
                         std::to_string(h.faces) + " faces, more than the file can hold");
  MACHTEX_RETURN_IF_ERROR(check_ascii_finite(bytes, body, path));
  // OpenMesh's reader is line-oriented and repeats the last face past the end of the file:
  // one non-empty line per vertex and per face must be there.
  uint64_t lines = 0;
  bool content = false;
  for (size_t i = body; i < bytes.size(); ++i) {
    if (bytes[i] == '\n') {
      lines += content;
      content = false;
    } else if (!std::isspace(bytes[i])) {
      content = true;
    }
  }
  lines += content;
  if (lines < 1 + h.vertices + h.faces)
    return Status::error(path + ": truncated OFF: it declares " + std::to_string(h.vertices) + " vertices and " +
                         std::to_string(h.faces) + " faces, the file has " + std::to_string(lines - std::min<uint64_t>(lines, 1)) +
                         " lines of them");
  for (uint64_t v = 0; v < h.vertices; ++v) {
    for (int k = 0; k < (h.normals ? 6 : 3); ++k) {
      if (!in.next(&t)) return Status::error(path + ": truncated OFF: vertex " + std::to_string(v) + " is incomplete");
      if (!number_token(t))
        return Status::error(path + ": OFF vertex " + std::to_string(v) + ": '" + std::string(t) + "' is not a number");
    }
    in.skip_line();  // colours and texture coordinates, read from the line by themselves
  }
  for (uint64_t f = 0; f < h.faces; ++f) {
    const std::string where = path + ": OFF face " + std::to_string(f);
    int64_t n = 0;
    if (!in.next(&t)) return Status::error(path + ": truncated OFF: face " + std::to_string(f) + " is missing");
    if (!integer_token(t, 0, UINT32_MAX, &n)) return Status::error(where + ": '" + std::string(t) + "' is not a corner count");
    if (uint64_t(n) > in.remaining() / 2)  // at least a digit and a space per index
      return Status::error(where + " has " + std::to_string(n) + " corners, more than the rest of the file holds");
    for (int64_t k = 0; k < n; ++k) {
      int64_t index = 0;
      if (!in.next(&t)) return Status::error(path + ": truncated OFF: face " + std::to_string(f) + " is incomplete");
      if (!integer_token(t, 0, UINT32_MAX, &index))
        return Status::error(where + ": '" + std::string(t) + "' is not a vertex index");
    }
    if (h.colours) in.skip_line();
  }
  return h;
}

// Walks the chunks of an OM file as OpenMesh's OM reader (_OMReader_::read_binary) consumes
// them. That reader asserts on chunks whose dimension it does not expect (abort() on a 1D vertex
// position, say, in Debian's build), reads a custom property of a version 2.2 file into the
// importer's kernel, where its size assertion fails, and loops over declared counts whatever
// the file holds. So every chunk must have the dimension its kind asserts, fit in the file, and
// custom chunks of 2.2 files are refused. Chunk header bits (OMFormat.hh): 0 reserved, 1 named,
// 2-4 entity, 5-8 type, 9 signed, 10 float, 11-13 dimension - 1, 14-15 size code.
Status check_om(const std::vector<uint8_t>& b, const std::string& path) {
  auto fail = [&](const std::string& what) { return Status::error(path + ": not a valid OM file: " + what); };
  const char mesh = char(b[2]);
  const unsigned version = b[3];
  const uint64_t counts[8] = {read_uint(&b[4], 4, false),       // 0 vertex
                              1,                                // 1 mesh
                              read_uint(&b[8], 4, false),       // 2 face
                              0,
                              read_uint(&b[12], 4, false),      // 4 edge
                              0,
                              2 * read_uint(&b[12], 4, false),  // 6 halfedge
                              0};
  constexpr unsigned kVersion2_0 = 2 << 5, kVersion2_1 = (2 << 5) | 1;
  enum { kPos = 0, kNormal = 1, kTexcoord = 2, kStatus = 3, kColor = 4, kCustom = 6, kTopology = 7 };
  size_t at = 16;
  for (int chunk = 0; b.size() - at >= 2; ++chunk) {
    const unsigned h = unsigned(read_uint(&b[at], 2, false));
    at += 2;
    const bool named = (h >> 1) & 1, is_float = (h >> 10) & 1;
    const unsigned entity = (h >> 2) & 7, type = (h >> 5) & 15, dims = ((h >> 11) & 7) + 1, bits = (h >> 14) & 3;
    const std::string where = "chunk " + std::to_string(chunk);
    if (named) {
      if (at >= b.size()) return fail(where + " is truncated");
      at += 1 + size_t(b[at]);  // the property name: a length byte and the characters
      if (at > b.size()) return fail(where + " is truncated");
    }
    if (entity == 7) return Status::ok();                          // the sentinel: the end
    if (entity == 3 || entity == 5) return Status::ok();           // OpenMesh stops with an error
    const uint64_t n = counts[entity];
    const uint64_t scalar = is_float ? (uint64_t(1) << bits) : (uint64_t(4) << bits);  // OMFormat::scalar_size
    const uint64_t index = uint64_t(1) << bits;  // Chunk::Integer_Size: 1, 2, 4 or 8 bytes
    auto need_dims = [&](unsigned d, const char* what) -> Status {
      if (dims != d)
        return fail(where + " holds " + std::to_string(dims) + "D " + what + "; OpenMesh reads them only as " +
                    std::to_string(d) + "D");
      return Status::ok();
    };
    uint64_t bytes = n * dims * scalar;  // what OpenMesh skips of a chunk it does not know
    if (type == kCustom) {
      if (version > kVersion2_1) return fail(where + " is a custom property of an OM 2.2 file, which is not supported");
      if (b.size() - at < 4) return fail(where + " is truncated");
      bytes = 4 + read_uint(&b[at], 4, false);  // the block size, then the block
    } else if (type == kStatus && entity != 1) {
      MACHTEX_RETURN_IF_ERROR(need_dims(1, "status bits"));
      bytes = n * 4;
    } else if (entity == 0) {  // vertices
      if (type == kPos || type == kNormal) {
        if (bits <= 1) MACHTEX_RETURN_IF_ERROR(need_dims(3, type == kPos ? "positions" : "normals"));
        bytes = bits == 0 ? n * 12 : bits == 1 ? n * 24 : 0;
      } else if (type == kTexcoord) {
        MACHTEX_RETURN_IF_ERROR(need_dims(2, "texture coordinates"));
        bytes = n * 8;
      } else if (type == kColor) {
        MACHTEX_RETURN_IF_ERROR(need_dims(3, "colours"));
        bytes = n * 3;
      } else if (type == kTopology) {
        bytes = n * index;
      }
    } else if (entity == 2) {  // faces
      if (type == kTopology && version < kVersion2_0) {
        if (mesh == 'P') {
          bytes = 0;
          for (uint64_t f = 0; f < n; ++f) {
            if (b.size() - at - bytes < 2) return fail(where + " (faces) is truncated at face " + std::to_string(f));
            const uint64_t corners = read_uint(&b[at + bytes], 2, false);
            bytes += 2 + corners * index;
            if (bytes > b.size() - at) return fail(where + " (faces) is truncated at face " + std::to_string(f));
          }
        } else {
          bytes = n * (mesh == 'T' ? 3 : 4) * index;
        }
      } else if (type == kTopology) {
        bytes = n * index;
      } else if (type == kNormal) {
        MACHTEX_RETURN_IF_ERROR(need_dims(3, "face normals"));
        bytes = bits == 0 ? n * 12 : bits == 1 ? n * 24 : 0;
      } else if (type == kColor) {
        MACHTEX_RETURN_IF_ERROR(need_dims(3, "face colours"));
        bytes = n * 3;
      }
    } else if (entity == 6 && type == kTopology) {  // halfedges: next, to-vertex, face of both halves
      bytes = counts[4] * 6 * index;
    } else if (entity == 6 && type == kTexcoord) {  // face corner uvs, one float pair per halfedge
      MACHTEX_RETURN_IF_ERROR(need_dims(2, "texture coordinates"));
      bytes = n * 8;
    }
    if (bytes > b.size() - at)
      return Status::error(path + ": truncated OM file: " + where + " needs " + std::to_string(bytes) + " bytes, " +
                           std::to_string(b.size() - at) + " are left");
    at += size_t(bytes);
  }
  return Status::ok();
}

// ------------------------------------------------------------------------------------------
// From the importer's record to the plain Mesh.


Result<Mesh> to_mesh(const MeshImporter& im, bool vertex_uvs, bool vertex_normals, const std::string& path,
                     MeshReadReport* rep) {
  const size_t nv = im.points.size();
  std::vector<std::vector<MeshImporter::Corner>> faces;
  faces.reserve(im.n_faces());
  for (size_t f = 0; f + 1 < im.face_start.size(); ++f) {
    std::vector<MeshImporter::Corner> c;
    for (uint32_t k = im.face_start[f]; k < im.face_start[f + 1]; ++k)
      c.push_back({im.face_vertices[k], im.corner_uvs[k], im.has_corner_uv[k] != 0});
    faces.push_back(std::move(c));
  }
  std::vector<MeshImporter::Corner> loop;
  for (size_t f = 0; f < im.face_halfedge.size(); ++f) {
    if (!im.halfedge_face(f, &loop)) loop.clear();  // broken loop: a degenerate face
    faces.push_back(loop);
  }
  rep->faces = faces.size();

  const bool have_vertex_uvs = vertex_uvs && im.has_vertex_uv.size() == nv &&
                               std::all_of(im.has_vertex_uv.begin(), im.has_vertex_uv.end(), [](uint8_t b) { return b; });
  bool corner_uvs = !faces.empty();
  bool any_corner_uv = false;
  for (const auto& f : faces)
    for (const auto& c : f) {
      any_corner_uv |= c.has_uv;
      corner_uvs &= c.has_uv;
    }
  corner_uvs &= any_corner_uv;

  Mesh mesh;
  mesh.positions = im.points;
  const bool normals = vertex_normals && im.vertex_normals.size() == nv && nv > 0;
  if (normals) mesh.normals = im.vertex_normals;
  const bool uvs = corner_uvs || have_vertex_uvs;
  // Every uv origin these formats use is bottom-left (OpenGL's); the proxy's is top-left.
  auto flip = [](glm::vec2 t) { return glm::vec2(t.x, 1.f - t.y); };
  std::vector<uint8_t> uv_set;
  if (uvs) {
    mesh.uvs.assign(nv, glm::vec2(0.f));
    uv_set.assign(nv, 0);
    if (have_vertex_uvs)
      for (size_t v = 0; v < nv; ++v) mesh.uvs[v] = flip(im.vertex_uvs[v]), uv_set[v] = 1;
  }
  // Corner uvs: the first uv a vertex meets is its own, every other distinct one gets a copy.
  std::unordered_map<uint64_t, uint32_t> split;  // (vertex, uv index) -> copy
  std::vector<glm::vec2> uv_list;
  std::unordered_map<uint64_t, uint32_t> uv_index;
  auto corner_vertex = [&](const MeshImporter::Corner& c) -> uint32_t {
    const uint32_t v = uint32_t(c.vertex);
    if (!corner_uvs) return v;
    const glm::vec2 t = flip(c.uv);
    if (!uv_set[v]) {
      mesh.uvs[v] = t;
      uv_set[v] = 1;
      return v;
    }
    if (mesh.uvs[v] == t) return v;
    uint64_t bits = 0;
    std::memcpy(&bits, &t, 8);
    const uint32_t ti = uv_index.emplace(bits, uint32_t(uv_index.size())).first->second;
    const uint64_t key = (uint64_t(v) << 32) | ti;
    auto it = split.find(key);
    if (it != split.end()) return it->second;
    const uint32_t copy = uint32_t(mesh.positions.size());
    mesh.positions.push_back(mesh.positions[v]);
    if (normals) mesh.normals.push_back(mesh.normals[v]);
    mesh.uvs.push_back(t);
    split.emplace(key, copy);
    return copy;
  };

  std::vector<uint8_t> used(nv, 0);
  std::vector<MeshImporter::Corner> clean;
  for (const auto& f : faces) {
    clean.clear();
    bool in_range = true;
    for (const auto& c : f) {
      if (c.vertex < 0 || size_t(c.vertex) >= nv) in_range = false;
      else if (clean.empty() || clean.back().vertex != c.vertex) clean.push_back(c);
    }
    while (clean.size() > 1 && clean.front().vertex == clean.back().vertex) clean.pop_back();
    if (!in_range || clean.size() < 3) {
      ++rep->degenerate_faces;
      continue;
    }
    if (clean.size() > 3) ++rep->polygons;
    std::vector<uint32_t> ids;
    for (const auto& c : clean) {
      ids.push_back(corner_vertex(c));
      used[size_t(c.vertex)] = 1;
    }
    for (size_t i = 1; i + 1 < ids.size(); ++i) {
      mesh.indices.push_back(ids[0]);
      mesh.indices.push_back(ids[i]);
      mesh.indices.push_back(ids[i + 1]);
    }
  }
  rep->unreferenced_vertices = size_t(std::count(used.begin(), used.end(), 0));
  return mesh;
}

// Counts, on positions welded by exact equality, triangles that repeat an earlier triangle's vertex
// set and edges shared by more than two triangles.
void count_topology(const Mesh& mesh, MeshReadReport* rep) {
  std::unordered_map<glm::vec3, uint32_t, detail::Vec3BitsHash> weld;
  std::vector<uint32_t> id(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    id[v] = weld.emplace(mesh.positions[v], uint32_t(weld.size())).first->second;
  std::unordered_set<std::array<uint32_t, 3>, detail::Index3Hash> seen;
  std::unordered_map<uint64_t, uint32_t> edge_faces;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    std::array<uint32_t, 3> k{id[mesh.indices[3 * t]], id[mesh.indices[3 * t + 1]], id[mesh.indices[3 * t + 2]]};
    for (int e = 0; e < 3; ++e) {
      uint32_t a = k[size_t(e)], b = k[size_t((e + 1) % 3)];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      ++edge_faces[(uint64_t(a) << 32) | b];
    }
    std::sort(k.begin(), k.end());
    if (!seen.insert(k).second) ++rep->duplicate_faces;
  }
  for (const auto& [edge, n] : edge_faces) rep->non_manifold_edges += n > 2;
}

Result<Mesh> read_with_openmesh(const std::string& path, const std::string& format, MeshReadReport* rep) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  const std::vector<uint8_t>& b = *bytes;
  if (b.empty()) return Status::error(path + ": the file is empty");

  uint64_t declared_vertices = 0, declared_faces = 0;
  bool declared = false;
  bool stl_binary = false;
  if (format == "ply") {
    auto h = parse_ply_header(b, path);
    if (!h) return h.status();
    if (h->format == "ascii") {
      MACHTEX_RETURN_IF_ERROR(check_ascii_finite(b, h->data_offset, path));
      MACHTEX_RETURN_IF_ERROR(check_ascii_ply(b, *h, path));
    } else {
      MACHTEX_RETURN_IF_ERROR(check_binary_ply(b, *h, path));
    }
    declared_vertices = h->count("vertex");
    declared_faces = h->count("face");
    declared = true;
  } else if (format == "off") {
    auto h = parse_off_header(b, path);
    if (!h) return h.status();
    declared_vertices = h->vertices;
    declared_faces = h->faces;
    declared = true;
  } else if (format == "stl") {
    size_t first = 0;
    while (first < b.size() && std::isspace(b[first])) ++first;
    const bool solid = b.size() - first >= 5 && strncasecmp(reinterpret_cast<const char*>(&b[first]), "solid", 5) == 0;
    const uint64_t n = b.size() >= 84 ? read_uint(&b[80], 4, false) : 0;
    // Binary when the size matches the triangle count exactly, even if the 80-byte header starts
    // with "solid" (many exporters write that); ASCII when it starts with "solid" otherwise.
    if (b.size() >= 84 && 84 + 50 * n == b.size()) {
      stl_binary = true;
      declared_faces = n;
    } else if (solid) {
      MACHTEX_RETURN_IF_ERROR(check_ascii_finite(b, 0, path));
      // The faces OpenMesh's ASCII reader will see: lines with "outer" or "OUTER".
      std::istringstream lines(std::string(b.begin(), b.end()));
      std::string line;
      while (std::getline(lines, line))
        declared_faces += line.find("outer") != std::string::npos || line.find("OUTER") != std::string::npos;
    } else if (b.size() >= 84) {
      return Status::error(path + ": truncated binary STL: the header declares " + std::to_string(n) +
                           " triangles (" + std::to_string(84 + 50 * n) + " bytes), the file has " +
                           std::to_string(b.size()) + " bytes");
    } else {
      return Status::error(path + ": not a valid STL file: too short for binary STL and not ASCII ('solid')");
    }
    if (stl_binary)
      for (uint64_t t = 0; t < n; ++t)
        for (int k = 0; k < 9; ++k) {
          const uint32_t bits = uint32_t(read_uint(&b[84 + 50 * t + 12 + 4 * size_t(k)], 4, false));
          float f;
          std::memcpy(&f, &bits, 4);
          if (!std::isfinite(f))
            return Status::error(path + ": triangle " + std::to_string(t) + " has a non-finite coordinate");
        }
  } else if (format == "om") {
    if (b.size() < 16 || b[0] != 'O' || b[1] != 'M' || (b[2] != 'T' && b[2] != 'Q' && b[2] != 'P'))
      return Status::error(path + ": not a valid OM file: no 'OM' magic number");
    declared_vertices = read_uint(&b[4], 4, false);
    declared_faces = read_uint(&b[8], 4, false);
    if (declared_vertices * 12 > b.size())
      return Status::error(path + ": truncated OM file: it declares " + std::to_string(declared_vertices) + " vertices");
    MACHTEX_RETURN_IF_ERROR(check_om(b, path));
    declared = true;
  }

  MeshImporter im;
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexNormal;
  opt += OpenMesh::IO::Options::VertexTexCoord;
  opt += OpenMesh::IO::Options::FaceTexCoord;
  bool ok = false;
  std::string said;
  {
    std::lock_guard<std::mutex> lock(openmesh_mutex());
    OpenMeshLogCapture capture;
    try {
      if (format == "stl") {
        // Through a stream, so that our binary/ASCII decision holds.
        std::istringstream in(std::string(b.begin(), b.end()), std::ios::binary);
        if (stl_binary) opt += OpenMesh::IO::Options::Binary;
        ok = OpenMesh::IO::IOManager().read(in, ".stl", im, opt);
      } else {
        ok = OpenMesh::IO::IOManager().read(path, im, opt);
      }
    } catch (const std::exception& e) {
      ok = false;
      said = e.what();
    }
    if (said.empty()) said = capture.last_line();
  }
  if (!ok)
    return Status::error(path + ": OpenMesh's " + format + " reader could not read it" +
                         (said.empty() ? std::string() : " (" + said + ")"));
  if (declared && im.points.size() < declared_vertices)
    return Status::error(path + ": truncated: the header declares " + std::to_string(declared_vertices) +
                         " vertices, " + std::to_string(im.points.size()) + " were read");
  if (declared && im.add_face_calls < declared_faces && format != "om")
    return Status::error(path + ": truncated: the header declares " + std::to_string(declared_faces) +
                         " faces, " + std::to_string(im.add_face_calls) + " were read");

  // OFF's reader loops over the declared face count whatever the stream says; past the end of
  // the file every read fails and yields a face without corners.
  if (format == "off" && im.empty_faces)
    return Status::error(path + ": truncated or malformed: " + std::to_string(im.empty_faces) + " of the " +
                         std::to_string(declared_faces) + " declared faces could not be read");
  auto mesh = to_mesh(im, opt.vertex_has_texcoord(), opt.vertex_has_normal(), path, rep);
  if (!mesh) return mesh.status();
  if (format == "stl") {
    // OpenMesh drops STL triangles whose corners weld together before they reach the importer.
    rep->faces = size_t(declared_faces);
    rep->degenerate_faces += size_t(declared_faces) - std::min<size_t>(size_t(declared_faces), im.add_face_calls);
  }
  return mesh;
}

// ------------------------------------------------------------------------------------------
// Writers.

void put_u32(std::string* out, uint32_t v) {
  char b[4];
  for (int i = 0; i < 4; ++i) b[i] = char((v >> (8 * i)) & 0xff);
  out->append(b, 4);
}
void put_u16(std::string* out, uint16_t v) {
  out->push_back(char(v & 0xff));
  out->push_back(char(v >> 8));
}
void put_f32(std::string* out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  put_u32(out, v);
}

std::string ply_bytes(const Mesh& m) {
  const bool n = m.has_normals(), t = m.has_uvs();
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by machtex\n";
  out += "element vertex " + std::to_string(m.vertex_count()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (n) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (t) out += "property float u\nproperty float v\n";
  out += "element face " + std::to_string(m.triangle_count()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    for (int k = 0; k < 3; ++k) put_f32(&out, m.positions[v][k]);
    if (n) for (int k = 0; k < 3; ++k) put_f32(&out, m.normals[v][k]);
    if (t) put_f32(&out, m.uvs[v].x), put_f32(&out, 1.f - m.uvs[v].y);
  }
  for (size_t f = 0; f < m.triangle_count(); ++f) {
    out.push_back(char(3));
    for (int k = 0; k < 3; ++k) put_u32(&out, m.indices[3 * f + size_t(k)]);
  }
  return out;
}

std::string off_bytes(const Mesh& m) {
  const bool n = m.has_normals(), t = m.has_uvs();
  std::string out = std::string(t ? "ST" : "") + (n ? "N" : "") + "OFF\n";
  out += std::to_string(m.vertex_count()) + " " + std::to_string(m.triangle_count()) + " 0\n";
  char buf[192];
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const glm::vec3& p = m.positions[v];
    int len = std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g", p.x, p.y, p.z);
    out.append(buf, size_t(len));
    if (n) {
      len = std::snprintf(buf, sizeof buf, " %.9g %.9g %.9g", m.normals[v].x, m.normals[v].y, m.normals[v].z);
      out.append(buf, size_t(len));
    }
    if (t) {
      len = std::snprintf(buf, sizeof buf, " %.9g %.9g", m.uvs[v].x, 1.0 - double(m.uvs[v].y));
      out.append(buf, size_t(len));
    }
    out += '\n';
  }
  for (size_t f = 0; f < m.triangle_count(); ++f) {
    const int len = std::snprintf(buf, sizeof buf, "3 %u %u %u\n", m.indices[3 * f], m.indices[3 * f + 1],
                                  m.indices[3 * f + 2]);
    out.append(buf, size_t(len));
  }
  return out;
}

std::string stl_bytes(const Mesh& m) {
  // The 80-byte header must not start with "solid", or readers take the file for ASCII.
  std::string out = "binary STL written by machtex";
  out.resize(80, ' ');
  put_u32(&out, uint32_t(m.triangle_count()));
  for (size_t f = 0; f < m.triangle_count(); ++f) {
    const glm::vec3 fn = m.face_normal(f);
    const float len = glm::length(fn);
    const glm::vec3 nrm = len > 0 ? fn / len : glm::vec3(0.f);
    for (int k = 0; k < 3; ++k) put_f32(&out, nrm[k]);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) put_f32(&out, m.vertex(f, c)[k]);
    put_u16(&out, 0);
  }
  return out;
}

// OM format version 1.2: the last one whose face topology is a vertex list per face (2.x stores
// halfedge loops, which cannot hold a non-manifold fan). OpenMesh's reader reads every version.
std::string om_bytes(const Mesh& m) {
  auto chunk = [](unsigned entity, unsigned type, bool is_float, unsigned dim, unsigned bits) {
    return uint16_t((entity << 2) | (type << 5) | (unsigned(is_float) << 10) | (dim << 11) | (bits << 14));
  };
  std::unordered_set<uint64_t> edges;
  for (size_t f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.indices[3 * f + size_t(k)], b = m.indices[3 * f + size_t((k + 1) % 3)];
      if (a > b) std::swap(a, b);
      edges.insert((uint64_t(a) << 32) | b);
    }
  std::string out = "OMT";
  out.push_back(char((1 << 5) | 2));
  put_u32(&out, uint32_t(m.vertex_count()));
  put_u32(&out, uint32_t(m.triangle_count()));
  put_u32(&out, uint32_t(edges.size()));
  put_u16(&out, chunk(0, 0, true, 2, 0));  // vertex positions, 3 x float32
  for (const glm::vec3& p : m.positions) for (int k = 0; k < 3; ++k) put_f32(&out, p[k]);
  if (m.has_normals()) {
    put_u16(&out, chunk(0, 1, true, 2, 0));
    for (const glm::vec3& n : m.normals) for (int k = 0; k < 3; ++k) put_f32(&out, n[k]);
  }
  if (m.has_uvs()) {
    put_u16(&out, chunk(0, 2, true, 1, 0));
    for (const glm::vec2& t : m.uvs) put_f32(&out, t.x), put_f32(&out, 1.f - t.y);
  }
  put_u16(&out, chunk(2, 7, false, 0, 2));  // face topology, int32 vertex indices
  for (uint32_t i : m.indices) put_u32(&out, i);
  put_u16(&out, chunk(7, 0, false, 0, 0));  // sentinel
  return out;
}

}  // namespace

std::string MeshReadReport::summary() const {
  std::string s = format + ": " + std::to_string(faces) + (faces == 1 ? " face" : " faces");
  if (polygons) s += " (" + std::to_string(polygons) + " polygons fan-triangulated)";
  s += " -> " + std::to_string(triangles) + " triangles";
  if (normals || uvs) s += std::string(", with ") + (normals ? "normals" : "") + (normals && uvs ? " and " : "") + (uvs ? "uvs" : "");
  if (degenerate_faces) s += "; dropped " + std::to_string(degenerate_faces) + " degenerate faces";
  std::vector<std::string> kept;
  if (duplicate_faces) kept.push_back(std::to_string(duplicate_faces) + " duplicate faces");
  if (non_manifold_edges) kept.push_back(std::to_string(non_manifold_edges) + " non-manifold edges");
  if (unreferenced_vertices) kept.push_back(std::to_string(unreferenced_vertices) + " unreferenced vertices");
  for (size_t i = 0; i < kept.size(); ++i) s += (i == 0 ? "; kept " : ", ") + kept[i];
  return s;
}

bool is_mesh_extension(const std::string& extension) {
  const std::string e = lower_extension("x" + extension);
  return e == ".obj" || e == ".ply" || e == ".off" || e == ".stl" || e == ".om";
}

Result<Mesh> read_mesh(const std::string& path, MeshReadReport* report) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return Status::error(path + ": is a folder, not a mesh file");
  const std::string ext = lower_extension(path);
  if (!is_mesh_extension(ext))
    return Status::error(path + ": unknown mesh format '" + ext + "' (known: " + kKnownExtensions + ")");
  MeshReadReport rep;
  rep.format = ext.substr(1);
  Result<Mesh> mesh = Status::error("internal");
  if (ext == ".obj") {
    auto text = read_text_file(path);
    if (!text) return text.status();
    ObjReadReport obj;
    mesh = parse_obj(*text, path, &obj);
    rep.faces = obj.polygons;
    rep.degenerate_faces = obj.degenerate_faces;
    // obj_io counts faces and triangles; the faces with more than three corners are counted here.
    std::istringstream lines(*text);
    std::string line, word;
    while (std::getline(lines, line)) {
      std::istringstream words(line);
      if (!(words >> word) || word != "f") continue;
      size_t corners = 0;
      while (words >> word && word[0] != '#') ++corners;
      rep.polygons += corners > 3;
    }
  } else {
    mesh = read_with_openmesh(path, rep.format, &rep);
  }
  if (!mesh) return mesh.status();
  if (mesh->triangle_count() == 0)
    return Status::error(path + ": no faces (" + std::to_string(mesh->vertex_count()) + " vertices" +
                         (rep.degenerate_faces ? ", " + std::to_string(rep.degenerate_faces) + " degenerate faces" : "") + ")");
  for (size_t v = 0; v < mesh->positions.size(); ++v) {
    const glm::vec3& p = mesh->positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return Status::error(path + ": vertex " + std::to_string(v) + " has a non-finite coordinate");
  }
  if (!mesh->normals.empty())
    for (const glm::vec3& n : mesh->normals)
      if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z)) {
        mesh->normals.clear();  // unusable normals are dropped, the geometry is still good
        break;
      }
  MACHTEX_RETURN_IF_ERROR(validate(*mesh, path));
  rep.triangles = mesh->triangle_count();
  rep.normals = mesh->has_normals();
  rep.uvs = mesh->has_uvs();
  count_topology(*mesh, &rep);
  if (report) *report = rep;
  return mesh;
}

Status write_mesh(const std::string& path, const Mesh& mesh) {
  const std::string ext = lower_extension(path);
  if (!is_mesh_extension(ext))
    return Status::error(path + ": unknown mesh format '" + ext + "' (known: " + kKnownExtensions + ")");
  if (ext == ".obj") return write_obj(path, mesh);
  MACHTEX_RETURN_IF_ERROR(validate(mesh, path));
  if (mesh.vertex_count() > 0xffffffffull || mesh.triangle_count() > 0xffffffffull)
    return Status::error(path + ": too many vertices or triangles for the format");
  std::string bytes;
  if (ext == ".ply") bytes = ply_bytes(mesh);
  else if (ext == ".off") bytes = off_bytes(mesh);
  else if (ext == ".stl") bytes = stl_bytes(mesh);
  else bytes = om_bytes(mesh);
  return write_file_atomically(path, bytes);
}

}  // namespace machtex
