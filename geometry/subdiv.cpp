#include "geometry/subdiv.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/sdc/crease.h>
#include <opensubdiv/sdc/options.h>
#include <opensubdiv/sdc/types.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "runtime/io/obj_parse.h"
#include "runtime/file_util.h"
#include "runtime/log.h"
#include "runtime/timing.h"

namespace machtex {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

bool parse_subdiv_scheme(const std::string& text, SubdivScheme* out) {
  if (text == "catmull-clark" || text == "catmark") {
    *out = SubdivScheme::catmull_clark;
    return true;
  }
  if (text == "loop") {
    *out = SubdivScheme::loop;
    return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Reading cages

namespace {

// The arguments of one `t name ni/nf/ns ints... floats... strings...` tag.
struct ShapeTag {
  std::string name;
  std::vector<long> ints;
  std::vector<float> floats;
  std::vector<std::string> strings;
  size_t line = 0;
};

Status parse_tag(detail::ObjCursor* c, ShapeTag* tag) {
  std::string_view word;
  if (!c->read_word(&word)) return Status::error("tag without a name");
  tag->name = std::string(word);
  if (!c->read_word(&word)) return Status::error("tag '" + tag->name + "' without its argument counts");
  long counts[3] = {0, 0, 0};
  {
    detail::ObjCursor k{word.data(), word.data() + word.size()};
    for (int i = 0; i < 3; ++i) {
      if (i > 0) {
        if (k.p >= k.end || *k.p != '/') return Status::error("tag '" + tag->name + "': counts must read ni/nf/ns");
        ++k.p;
      }
      if (!k.read_int(&counts[i]) || counts[i] < 0 || counts[i] > 1000000)
        return Status::error("tag '" + tag->name + "': counts must read ni/nf/ns");
    }
    if (k.p != k.end) return Status::error("tag '" + tag->name + "': counts must read ni/nf/ns");
  }
  for (long i = 0; i < counts[0]; ++i) {
    long v;
    c->skip_space();
    if (!c->read_int(&v)) return Status::error("tag '" + tag->name + "': expected " + std::to_string(counts[0]) + " integers");
    tag->ints.push_back(v);
  }
  for (long i = 0; i < counts[1]; ++i) {
    float v;
    if (!c->read_float(&v)) return Status::error("tag '" + tag->name + "': expected " + std::to_string(counts[1]) + " numbers");
    tag->floats.push_back(v);
  }
  for (long i = 0; i < counts[2]; ++i) {
    if (!c->read_word(&word)) return Status::error("tag '" + tag->name + "': expected " + std::to_string(counts[2]) + " strings");
    tag->strings.emplace_back(word);
  }
  c->skip_space();
  if (!c->at_line_end()) return Status::error("tag '" + tag->name + "': more arguments than its counts say");
  return Status::ok();
}

// The sharpness values of a crease or corner tag: one for all elements, or one each. The
// `1/0/1` form carries a single sharpness as a string.
Status tag_sharpness(const ShapeTag& tag, size_t elements, std::vector<float>* out) {
  std::vector<float> s = tag.floats;
  if (s.empty() && tag.strings.size() == 1) {
    float v;
    const std::string& t = tag.strings[0];
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      return Status::error("tag '" + tag.name + "': sharpness '" + t + "' is not a number");
    s.push_back(v);
  }
  if (s.size() != 1 && s.size() != elements)
    return Status::error("tag '" + tag.name + "' needs one sharpness, or one per " +
                         (tag.name == "crease" ? "edge" : "vertex"));
  for (float v : s)
    if (!std::isfinite(v) || v < 0.f) return Status::error("tag '" + tag.name + "': sharpness must be a number >= 0");
  out->assign(elements, s[0]);
  if (s.size() == elements) *out = s;
  return Status::ok();
}

}  // namespace

Result<SubdivCage> read_cage(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return text.status();

  std::vector<ShapeTag> tags;  // applied after the parse, when the vertex count is known
  auto parsed = detail::parse_obj_polygons(*text, path, [&](std::string_view key, detail::ObjCursor* c, size_t line) {
    if (key != "t") return Status::ok();  // o, g, s, usemtl, mtllib, l, p: nothing a cage needs
    ShapeTag tag;
    MACHTEX_RETURN_IF_ERROR(parse_tag(c, &tag));
    tag.line = line;
    tags.push_back(std::move(tag));
    return Status::ok();
  });
  if (!parsed) return parsed.status();
  const detail::ObjPolygons& obj = *parsed;
  if (obj.v.empty()) return Status::error(path + ": no vertices");
  if (obj.face_sizes.empty()) return Status::error(path + ": no faces");

  SubdivCage cage;
  cage.positions = obj.v;
  bool all_vt = true;
  for (const detail::ObjCorner& k : obj.corners) all_vt = all_vt && k.vt != 0;
  for (size_t f = 0; f < obj.face_sizes.size(); ++f)
    if (obj.face_sizes[f] < 3)
      return Status::error(path + ":" + std::to_string(obj.face_lines[f]) + ": face has " +
                           std::to_string(obj.face_sizes[f]) + " corner" + (obj.face_sizes[f] == 1 ? "" : "s") +
                           "; a cage face needs at least 3");
  cage.face_sizes.assign(obj.face_sizes.begin(), obj.face_sizes.end());
  cage.face_vertices.reserve(obj.corners.size());
  for (const detail::ObjCorner& k : obj.corners) cage.face_vertices.push_back(int(k.v - 1));
  if (all_vt && !obj.vt.empty()) {
    cage.uvs = obj.vt;
    cage.face_uvs.reserve(obj.corners.size());
    for (const detail::ObjCorner& k : obj.corners) cage.face_uvs.push_back(int(k.vt - 1));
  }

  const long vertex_count = long(cage.positions.size());
  for (const ShapeTag& tag : tags) {
    auto fail = [&](const std::string& what) {
      return Status::error(path + ":" + std::to_string(tag.line) + ": " + what);
    };
    auto check_vertex = [&](long v) { return v >= 0 && v < vertex_count; };
    if (tag.name == "crease") {
      if (tag.ints.size() < 2) return fail("crease tag needs at least two vertices");
      std::vector<float> s;
      Status st = tag_sharpness(tag, tag.ints.size() - 1, &s);
      if (!st) return fail(st.message());
      for (size_t i = 0; i + 1 < tag.ints.size(); ++i) {
        if (!check_vertex(tag.ints[i]) || !check_vertex(tag.ints[i + 1]))
          return fail("crease names a vertex that does not exist (tag indices are 0-based; the cage has " +
                      std::to_string(vertex_count) + " vertices)");
        cage.creases.push_back({int(tag.ints[i]), int(tag.ints[i + 1]), s[i]});
      }
    } else if (tag.name == "corner") {
      if (tag.ints.empty()) return fail("corner tag needs a vertex");
      std::vector<float> s;
      Status st = tag_sharpness(tag, tag.ints.size(), &s);
      if (!st) return fail(st.message());
      for (size_t i = 0; i < tag.ints.size(); ++i) {
        if (!check_vertex(tag.ints[i]))
          return fail("corner names a vertex that does not exist (tag indices are 0-based; the cage has " +
                      std::to_string(vertex_count) + " vertices)");
        cage.corners.push_back({int(tag.ints[i]), s[i]});
      }
    }
    // Other tags (hole, interpolateboundary, facevaryingpropagatecorners, creasemethod, ...) are
    // not part of SubdivCage.
  }
  return cage;
}

// ---------------------------------------------------------------------------------------------
// Refinement

namespace {

// OpenSubdiv reports problems through process-wide callbacks. They are installed once and write
// into the calling thread's capture buffer, so concurrent refinements keep their messages apart
// (OpenSubdiv calls them on the thread that made the failing call).
thread_local std::string* t_osd_messages = nullptr;

void osd_error(Far::ErrorType, const char* message) {
  if (!t_osd_messages) return;
  if (!t_osd_messages->empty()) *t_osd_messages += "; ";
  *t_osd_messages += message;
}
void osd_warning(const char* message) { osd_error(Far::FAR_RUNTIME_ERROR, message); }

struct OsdMessages {
  std::string text;
  std::string* previous;
  OsdMessages() {
    static std::once_flag once;
    std::call_once(once, [] {
      Far::SetErrorCallback(osd_error);
      Far::SetWarningCallback(osd_warning);
    });
    previous = t_osd_messages;
    t_osd_messages = &text;
  }
  ~OsdMessages() { t_osd_messages = previous; }
  OsdMessages(const OsdMessages&) = delete;
  OsdMessages& operator=(const OsdMessages&) = delete;
};

// Primvar types in the shape PrimvarRefiner expects.
struct Point3 {
  float x, y, z;
  void Clear(void* = nullptr) { x = y = z = 0.f; }
  void AddWithWeight(const Point3& s, float w) {
    x += w * s.x;
    y += w * s.y;
    z += w * s.z;
  }
};
struct Point2 {
  float x, y;
  void Clear(void* = nullptr) { x = y = 0.f; }
  void AddWithWeight(const Point2& s, float w) {
    x += w * s.x;
    y += w * s.y;
  }
};

uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// Newell's normal of a polygon (unnormalised); robust for non-planar and concave faces.
glm::dvec3 polygon_normal(const SubdivCage& cage, size_t first, int size) {
  glm::dvec3 n(0.0);
  for (int i = 0; i < size; ++i) {
    const glm::dvec3 p = cage.positions[size_t(cage.face_vertices[first + size_t(i)])];
    const glm::dvec3 q = cage.positions[size_t(cage.face_vertices[first + size_t((i + 1) % size)])];
    n += glm::dvec3((p.y - q.y) * (p.z + q.z), (p.z - q.z) * (p.x + q.x), (p.x - q.x) * (p.y + q.y));
  }
  return n;
}

size_t default_memory_limit_mb() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 8192;
  return size_t(double(pages) * double(page) / 2.0 / (1024.0 * 1024.0));
}

// Bytes per face of the last level for everything refine_cage holds at its peak: OpenSubdiv's
// topology of all levels (a third more faces than the last), the refinement tables between
// them, the primvar buffers, and the output mesh. subdiv_bench measures about 500 (320 MB peak
// RSS for 640 k refined quads with UVs and limit normals); 700 leaves headroom.
constexpr double kBytesPerRefinedFace = 700.0;

// The parameter domain of a cage face with n corners (SubdivSurfaceParams).
glm::vec2 domain_corner(int k, int n) {
  if (n == 4) {
    static const glm::vec2 q[4] = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
    return q[k];
  }
  if (n == 3) {
    static const glm::vec2 t[3] = {{0.f, 0.f}, {1.f, 0.f}, {0.f, 1.f}};
    return t[k];
  }
  const double a = 2.0 * 3.14159265358979323846 * k / n;
  return {float(0.5 + 0.5 * std::cos(a)), float(0.5 + 0.5 * std::sin(a))};
}

struct Validated {
  std::vector<int> crease_pairs;     // 2 per crease
  std::vector<float> crease_weights;
  std::vector<int> corner_vertices;
  std::vector<float> corner_weights;
  std::vector<int> face_uvs;         // one per corner when the cage has UVs
  size_t refined_faces = 0;          // faces of the last level
  // The first cage edge shared by more than two faces (count 0: none), for limit_tangents_fit.
  int book_a = -1, book_b = -1, book_faces = 0;
};

// The faces of each cage edge (for crease_angle; keyed by edge_key) and each face's first corner.
struct EdgeFaces {
  int f0 = -1, f1 = -1, count = 0;
};
struct CageEdges {
  std::unordered_map<uint64_t, EdgeFaces> faces;
  std::vector<size_t> face_first;
};

// OpenSubdiv refuses vertices with more than 65535 incident edges or faces (Vtr's
// VALENCE_LIMIT), which a manifold cage never has but a non-manifold one can: a fan of
// many separate faces sharing one vertex.
constexpr size_t kValenceLimit = 65535;
// Deepest uniform refinement accepted (SubdivOptions::level): a level multiplies the faces by 4.
constexpr int kMaxLevel = 8;
// Limit normals that point more than acos(0.1) (about 84 degrees) away from the averaged
// triangle normals are taken for degenerate limit tangents, and the average is used.
constexpr float kMinLimitNormalAgreement = 0.1f;

// Vertices finite; faces of at least 3 corners (triangles for Loop) naming existing vertices.
// Returns the number of face corners in `corner_total`.
Status check_faces(const SubdivCage& cage, const SubdivOptions& options, size_t* corner_total_out) {
  const size_t nv = cage.positions.size();
  if (nv == 0) return Status::error("the cage has no vertices");
  if (cage.face_sizes.empty()) return Status::error("the cage has no faces");
  if (nv > size_t(INT32_MAX)) return Status::error("the cage has too many vertices");
  for (size_t i = 0; i < nv; ++i) {
    const glm::vec3& p = cage.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return Status::error("cage vertex " + std::to_string(i) + " is not finite");
  }
  size_t corner_total = 0;
  for (size_t f = 0; f < cage.face_sizes.size(); ++f) {
    const int n = cage.face_sizes[f];
    if (n < 3)
      return Status::error("cage face " + std::to_string(f) + " has " + std::to_string(n) +
                           " corners; a face needs at least 3");
    if (options.scheme == SubdivScheme::loop && n != 3)
      return Status::error("Loop subdivision needs a triangle cage, but face " + std::to_string(f) + " has " +
                           std::to_string(n) + " corners (use catmull-clark)");
    corner_total += size_t(n);
  }
  if (corner_total != cage.face_vertices.size())
    return Status::error("the cage's face sizes add up to " + std::to_string(corner_total) + " corners, but it lists " +
                         std::to_string(cage.face_vertices.size()) + " face vertices");
  // A face must not use a vertex twice: OpenSubdiv takes such a face (it is degenerate), but its
  // limit masks then index past their buffers (found by tests/fuzz/cage_fuzz).
  std::vector<size_t> last_face(nv, SIZE_MAX);
  size_t first = 0;
  for (size_t f = 0; f < cage.face_sizes.size(); ++f) {
    for (int k = 0; k < cage.face_sizes[f]; ++k) {
      const int v = cage.face_vertices[first + size_t(k)];
      if (v < 0 || size_t(v) >= nv)
        return Status::error("cage face " + std::to_string(f) + " names vertex " + std::to_string(v) +
                             ", but the cage has " + std::to_string(nv) + " vertices");
      if (last_face[size_t(v)] == f)
        return Status::error("cage face " + std::to_string(f) + " uses vertex " + std::to_string(v) +
                             " more than once; a face's corners must be distinct vertices");
      last_face[size_t(v)] = f;
    }
    first += size_t(cage.face_sizes[f]);
  }
  // Nor may a face repeat another's corners (in either orientation): OpenSubdiv takes a stack of
  // coincident faces as non-manifold edges, but its limit masks then write past their buffers
  // (found by tests/fuzz/cage_fuzz). Faces are keyed by their sorted corners.
  std::map<std::vector<int>, size_t> seen;
  first = 0;
  for (size_t f = 0; f < cage.face_sizes.size(); ++f) {
    std::vector<int> key(cage.face_vertices.begin() + std::ptrdiff_t(first),
                         cage.face_vertices.begin() + std::ptrdiff_t(first + size_t(cage.face_sizes[f])));
    first += size_t(cage.face_sizes[f]);
    std::sort(key.begin(), key.end());
    const auto [it, added] = seen.emplace(std::move(key), f);
    if (!added)
      return Status::error("cage face " + std::to_string(f) + " has the corners of face " + std::to_string(it->second) +
                           "; remove the duplicate face");
  }
  *corner_total_out = corner_total;
  return Status::ok();
}

// Face-varying UV indices, one per corner (empty without UVs): the cage's own, or its vertex
// indices when face_uvs is empty and there is one UV per vertex.
Status face_uv_indices(const SubdivCage& cage, size_t corner_total, std::vector<int>* out) {
  if (cage.uvs.empty()) {
    if (!cage.face_uvs.empty()) return Status::error("the cage has face UV indices but no UVs");
    return Status::ok();
  }
  if (!cage.face_uvs.empty()) {
    if (cage.face_uvs.size() != corner_total)
      return Status::error("the cage has " + std::to_string(cage.face_uvs.size()) + " face UV indices for " +
                           std::to_string(corner_total) + " face corners");
    for (size_t i = 0; i < corner_total; ++i)
      if (cage.face_uvs[i] < 0 || size_t(cage.face_uvs[i]) >= cage.uvs.size())
        return Status::error("cage face corner " + std::to_string(i) + " names UV " +
                             std::to_string(cage.face_uvs[i]) + ", but the cage has " +
                             std::to_string(cage.uvs.size()) + " UVs");
    *out = cage.face_uvs;
  } else if (cage.uvs.size() == cage.positions.size()) {
    *out = cage.face_vertices;
  } else {
    return Status::error("the cage has " + std::to_string(cage.uvs.size()) +
                         " UVs but no face UV indices (and not one UV per vertex)");
  }
  for (const glm::vec2& t : cage.uvs)
    if (!std::isfinite(t.x) || !std::isfinite(t.y)) return Status::error("the cage has a UV that is not finite");
  return Status::ok();
}

CageEdges cage_edges(const SubdivCage& cage, size_t corner_total) {
  CageEdges out;
  out.faces.reserve(corner_total);
  out.face_first.resize(cage.face_sizes.size());
  size_t first = 0;
  for (size_t f = 0; f < cage.face_sizes.size(); ++f) {
    out.face_first[f] = first;
    const int n = cage.face_sizes[f];
    for (int k = 0; k < n; ++k) {
      const int a = cage.face_vertices[first + size_t(k)], b = cage.face_vertices[first + size_t((k + 1) % n)];
      EdgeFaces& e = out.faces[edge_key(a, b)];
      if (e.count == 0) e.f0 = int(f);
      else if (e.count == 1) e.f1 = int(f);
      ++e.count;
    }
    first += size_t(n);
  }
  return out;
}

// An error for the first vertex over OpenSubdiv's valence limit.
Status check_valence(const SubdivCage& cage, const CageEdges& edges) {
  const size_t nv = cage.positions.size();
  std::vector<uint32_t> vertex_edges(nv, 0), vertex_faces(nv, 0);
  for (const auto& [key, e] : edges.faces) {
    const int a = int(key >> 32), b = int(key & 0xffffffffu);
    ++vertex_edges[size_t(a)];
    if (b != a) ++vertex_edges[size_t(b)];
  }
  for (int v : cage.face_vertices) ++vertex_faces[size_t(v)];
  for (size_t v = 0; v < nv; ++v)
    if (vertex_edges[v] > kValenceLimit || vertex_faces[v] > kValenceLimit)
      return Status::error("cage vertex " + std::to_string(v) + " has " + std::to_string(vertex_edges[v]) +
                           " edges and " + std::to_string(vertex_faces[v]) +
                           " faces (non-manifold); OpenSubdiv accepts at most " + std::to_string(kValenceLimit));
  return Status::ok();
}

// The creases: the tags (checked), then crease_angle; the largest sharpness wins per edge, and
// edges of sharpness 0 are left out.
Status crease_tags(const SubdivCage& cage, const SubdivOptions& options, const CageEdges& edges, Validated* out) {
  const size_t nv = cage.positions.size();
  std::unordered_map<uint64_t, float> crease;
  for (size_t i = 0; i < cage.creases.size(); ++i) {
    const SubdivCage::Crease& c = cage.creases[i];
    const std::string what = "crease " + std::to_string(i) + " (" + std::to_string(c.a) + "-" + std::to_string(c.b) + ")";
    if (c.a < 0 || c.b < 0 || size_t(c.a) >= nv || size_t(c.b) >= nv)
      return Status::error(what + " names a vertex that does not exist (the cage has " + std::to_string(nv) +
                           " vertices)");
    if (!std::isfinite(c.sharpness) || c.sharpness < 0.f)
      return Status::error(what + " has sharpness " + std::to_string(c.sharpness) + "; it must be >= 0");
    if (c.a == c.b || edges.faces.find(edge_key(c.a, c.b)) == edges.faces.end())
      return Status::error(what + " is not an edge of the cage");
    float& s = crease[edge_key(c.a, c.b)];
    s = std::max(s, std::min(c.sharpness, Sdc::Crease::SHARPNESS_INFINITE));
  }
  if (options.crease_angle > 0.f) {
    const double cos_limit = std::cos(double(options.crease_angle) * 3.14159265358979323846 / 180.0);
    for (const auto& [key, e] : edges.faces) {
      if (e.count != 2) continue;  // boundary and non-manifold edges have no single dihedral angle
      const glm::dvec3 n0 = polygon_normal(cage, edges.face_first[size_t(e.f0)], cage.face_sizes[size_t(e.f0)]);
      const glm::dvec3 n1 = polygon_normal(cage, edges.face_first[size_t(e.f1)], cage.face_sizes[size_t(e.f1)]);
      const double l = glm::length(n0) * glm::length(n1);
      if (!(l > 0.0)) continue;
      if (glm::dot(n0, n1) / l < cos_limit) crease[key] = Sdc::Crease::SHARPNESS_INFINITE;
    }
  }
  for (const auto& [key, s] : crease) {
    if (!(s > 0.f)) continue;
    out->crease_pairs.push_back(int(key >> 32));
    out->crease_pairs.push_back(int(key & 0xffffffffu));
    out->crease_weights.push_back(s);
  }
  return Status::ok();
}

// The corner tags (checked); the largest sharpness wins per vertex, and 0 is left out.
Status corner_tags(const SubdivCage& cage, Validated* out) {
  const size_t nv = cage.positions.size();
  std::unordered_map<int, float> corner;
  for (size_t i = 0; i < cage.corners.size(); ++i) {
    const SubdivCage::Corner& c = cage.corners[i];
    if (c.vertex < 0 || size_t(c.vertex) >= nv)
      return Status::error("corner " + std::to_string(i) + " names vertex " + std::to_string(c.vertex) +
                           ", but the cage has " + std::to_string(nv) + " vertices");
    if (!std::isfinite(c.sharpness) || c.sharpness < 0.f)
      return Status::error("corner " + std::to_string(i) + " (vertex " + std::to_string(c.vertex) + ") has sharpness " +
                           std::to_string(c.sharpness) + "; it must be >= 0");
    float& s = corner[c.vertex];
    s = std::max(s, std::min(c.sharpness, Sdc::Crease::SHARPNESS_INFINITE));
  }
  for (const auto& [v, s] : corner) {
    if (!(s > 0.f)) continue;
    out->corner_vertices.push_back(v);
    out->corner_weights.push_back(s);
  }
  return Status::ok();
}

Status check_level(const SubdivOptions& options) {
  if (options.level < 0 || options.level > kMaxLevel)
    return Status::error("subdivision level " + std::to_string(options.level) + " is out of range 0.." +
                         std::to_string(kMaxLevel));
  return Status::ok();
}

// The size of the result, checked against the index types and the memory limit: Catmull-Clark
// makes an n-gon into n quads, then 4 per level; Loop makes 4 triangles of one per level.
Status check_refined_size(const SubdivCage& cage, const SubdivOptions& options, size_t corner_total,
                          Validated* out) {
  MACHTEX_RETURN_IF_ERROR(check_level(options));
  double faces = 0;
  if (options.level == 0) faces = double(cage.face_sizes.size());
  else if (options.scheme == SubdivScheme::loop) faces = double(cage.face_sizes.size()) * std::pow(4.0, options.level);
  else faces = double(corner_total) * std::pow(4.0, options.level - 1);
  const double triangles = options.level == 0 ? double(corner_total) : faces * (options.scheme == SubdivScheme::loop ? 1 : 2);
  out->refined_faces = size_t(faces);
  const double mb = faces * kBytesPerRefinedFace / (1024.0 * 1024.0);
  const size_t limit_mb = options.memory_limit_mb ? options.memory_limit_mb : default_memory_limit_mb();
  if (triangles * 3 > double(UINT32_MAX) || faces * 4 > double(INT32_MAX) || mb > double(limit_mb))
    return Status::error("level " + std::to_string(options.level) + " of this " +
                         std::to_string(cage.face_sizes.size()) + "-face cage makes " +
                         std::to_string(size_t(triangles)) + " triangles and needs about " +
                         std::to_string(size_t(mb)) + " MB; the limit is " + std::to_string(limit_mb) +
                         " MB (lower the level)");
  return Status::ok();
}

// Checks the cage against the options and gathers what OpenSubdiv's descriptor needs besides
// the faces; errors name the element and what is wrong with it.
Status validate_and_tag(const SubdivCage& cage, const SubdivOptions& options, Validated* out) {
  size_t corner_total = 0;
  MACHTEX_RETURN_IF_ERROR(check_faces(cage, options, &corner_total));
  MACHTEX_RETURN_IF_ERROR(face_uv_indices(cage, corner_total, &out->face_uvs));
  const CageEdges edges = cage_edges(cage, corner_total);
  MACHTEX_RETURN_IF_ERROR(check_valence(cage, edges));
  for (const auto& [key, e] : edges.faces)
    if (e.count > 2 && (out->book_faces == 0 || key < edge_key(out->book_a, out->book_b))) {
      out->book_a = int(key >> 32);
      out->book_b = int(key & 0xffffffffu);
      out->book_faces = e.count;
    }
  MACHTEX_RETURN_IF_ERROR(crease_tags(cage, options, edges, out));
  MACHTEX_RETURN_IF_ERROR(corner_tags(cage, out));
  return check_refined_size(cage, options, corner_total, out);
}

// OpenSubdiv's refiner for the cage, refined uniformly to options.level; errors carry
// OpenSubdiv's own messages (collected in `messages`).
Result<std::unique_ptr<Far::TopologyRefiner>> build_refiner(const SubdivCage& cage, const SubdivOptions& options,
                                                            const Validated& tags, const OsdMessages& messages) {
  Far::TopologyDescriptor desc;
  desc.numVertices = int(cage.positions.size());
  desc.numFaces = int(cage.face_sizes.size());
  desc.numVertsPerFace = cage.face_sizes.data();
  desc.vertIndicesPerFace = cage.face_vertices.data();
  desc.numCreases = int(tags.crease_weights.size());
  desc.creaseVertexIndexPairs = tags.crease_pairs.data();
  desc.creaseWeights = tags.crease_weights.data();
  desc.numCorners = int(tags.corner_weights.size());
  desc.cornerVertexIndices = tags.corner_vertices.data();
  desc.cornerWeights = tags.corner_weights.data();
  Far::TopologyDescriptor::FVarChannel uv_channel;
  if (!tags.face_uvs.empty()) {
    uv_channel.numValues = int(cage.uvs.size());
    uv_channel.valueIndices = tags.face_uvs.data();
    desc.numFVarChannels = 1;
    desc.fvarChannels = &uv_channel;
  }
  Sdc::Options sdc;
  sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  sdc.SetFVarLinearInterpolation(options.uv_interpolation == SubdivUvInterpolation::linear
                                     ? Sdc::Options::FVAR_LINEAR_ALL
                                     : Sdc::Options::FVAR_LINEAR_BOUNDARIES);  // see subdiv.h
  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  const Factory::Options factory_options(
      options.scheme == SubdivScheme::loop ? Sdc::SCHEME_LOOP : Sdc::SCHEME_CATMARK, sdc);

  std::unique_ptr<Far::TopologyRefiner> refiner(Factory::Create(desc, factory_options));
  if (!refiner)
    return Status::error("OpenSubdiv rejected the cage: " +
                         (messages.text.empty() ? std::string("no reason given") : messages.text));
  const int level = options.level;
  if (level > 0) {
    Far::TopologyRefiner::UniformOptions uniform(level);
    uniform.fullTopologyInLastLevel = true;  // PrimvarRefiner::Limit needs it
    refiner->RefineUniform(uniform);
  }
  if (refiner->GetMaxLevel() != level)
    return Status::error("OpenSubdiv did not refine the cage to level " + std::to_string(level) + ": " +
                         (messages.text.empty() ? std::string("no reason given") : messages.text));
  return refiner;
}

// Whether PrimvarRefiner::Limit may compute tangents. It sizes its mask buffers for at most as
// many faces per vertex as the last level's largest valence (the most edges at a vertex, or
// corners of a face), which a manifold surface never exceeds. A vertex on an edge that more than
// two faces share can have more faces than that, and Catmull-Clark's tangent masks (which weigh
// every face) then write past the buffers (found by tests/fuzz/cage_fuzz); Loop's weigh no faces.
// The position masks stay safe: OpenSubdiv gives such vertices the crease or corner rule, whose
// position masks weigh no faces. The bound here is the true one or below it, so a `true` is safe.
bool limit_tangents_fit(const Far::TopologyRefiner& refiner, const SubdivOptions& options, const Validated& tags) {
  if (tags.book_faces == 0 || options.scheme == SubdivScheme::loop) return true;
  const Far::TopologyLevel& last = refiner.GetLevel(refiner.GetMaxLevel());
  int valence = 0;
  for (int v = 0; v < last.GetNumVertices(); ++v) valence = std::max(valence, last.GetVertexEdges(v).size());
  for (int f = 0; f < last.GetNumFaces(); ++f) valence = std::max(valence, last.GetFaceVertices(f).size());
  for (int v = 0; v < last.GetNumVertices(); ++v)
    if (last.GetVertexFaces(v).size() > valence) return false;
  return true;
}

// The vertex data of the last level: positions (vertex interpolation) and UVs (face-varying,
// when the cage has them), level by level, then moved to the limit surface with `limit`, with
// the limit normals (cross product of the limit tangents; unnormalised) when `tangents` is set.
struct RefinedPrimvars {
  std::vector<Point3> pos;
  std::vector<Point2> uv;
  std::vector<Point3> limit_normal;  // empty without limit normals
};

RefinedPrimvars refine_primvars(const Far::TopologyRefiner& refiner, const SubdivCage& cage,
                                const SubdivOptions& options, bool has_uvs, bool tangents) {
  const Far::PrimvarRefiner primvars(refiner);
  RefinedPrimvars out;
  std::vector<Point3>& pos = out.pos;
  std::vector<Point2>& uv = out.uv;
  std::vector<Point3> next_pos;
  pos.resize(cage.positions.size());
  for (size_t i = 0; i < cage.positions.size(); ++i)
    pos[i] = {cage.positions[i].x, cage.positions[i].y, cage.positions[i].z};
  std::vector<Point2> next_uv;
  if (has_uvs) {
    uv.resize(cage.uvs.size());
    for (size_t i = 0; i < cage.uvs.size(); ++i) uv[i] = {cage.uvs[i].x, cage.uvs[i].y};
  }
  for (int l = 1; l <= options.level; ++l) {
    const Far::TopologyLevel& child = refiner.GetLevel(l);
    next_pos.resize(size_t(child.GetNumVertices()));
    const Point3* src = pos.data();
    Point3* dst = next_pos.data();
    primvars.Interpolate(l, src, dst);
    pos.swap(next_pos);
    if (has_uvs) {
      next_uv.resize(size_t(child.GetNumFVarValues(0)));
      const Point2* src_uv = uv.data();
      Point2* dst_uv = next_uv.data();
      primvars.InterpolateFaceVarying(l, src_uv, dst_uv, 0);
      uv.swap(next_uv);
    }
  }
  if (!options.limit) return out;
  std::vector<Point3> limit_pos(pos.size());
  const Point3* src = pos.data();
  Point3* dst = limit_pos.data();
  if (tangents) {
    std::vector<Point3> du(pos.size()), dv(pos.size());
    Point3* dst_du = du.data();
    Point3* dst_dv = dv.data();
    primvars.Limit(src, dst, dst_du, dst_dv);
    out.limit_normal.resize(pos.size());
    for (size_t i = 0; i < pos.size(); ++i) {
      const glm::vec3 n = glm::cross(glm::vec3(du[i].x, du[i].y, du[i].z), glm::vec3(dv[i].x, dv[i].y, dv[i].z));
      out.limit_normal[i] = {n.x, n.y, n.z};
    }
  } else {
    primvars.Limit(src, dst);
  }
  pos.swap(limit_pos);
  if (has_uvs) {
    std::vector<Point2> limit_uv(uv.size());
    const Point2* src_uv = uv.data();
    Point2* dst_uv = limit_uv.data();
    primvars.LimitFaceVarying(src_uv, dst_uv, 0);
    uv.swap(limit_uv);
  }
  return out;
}

// Cage-face parameters of every face corner of every level (SubdivSurfaceParams), down to the
// last: a child vertex sits at its parent vertex, the midpoint of its parent edge or the centroid
// of its parent face, in the parent face's domain, so following the child faces down the levels
// needs no knowledge of OpenSubdiv's ordering conventions. `face_origin` gets the cage face of
// every last-level face, `corner_param` the parameters of its corners, face by face.
void face_parameters(const Far::TopologyRefiner& refiner, const SubdivCage& cage, const SubdivOptions& options,
                     std::vector<uint32_t>* face_origin_out, std::vector<glm::vec2>* corner_param_out) {
  std::vector<uint32_t>& face_origin = *face_origin_out;   // per face of the current level
  std::vector<glm::vec2>& corner_param = *corner_param_out;  // per face corner of the current level
  const Far::TopologyLevel& base = refiner.GetLevel(0);
  face_origin.resize(size_t(base.GetNumFaces()));
  corner_param.reserve(cage.face_vertices.size());
  for (int f = 0; f < base.GetNumFaces(); ++f) {
    face_origin[size_t(f)] = uint32_t(f);
    const int n = base.GetFaceVertices(f).size();
    for (int k = 0; k < n; ++k) corner_param.push_back(domain_corner(k, n));
  }
  std::vector<uint32_t> next_origin;
  std::vector<glm::vec2> next_param;
  std::vector<int> child_first(size_t(base.GetNumFaces()) + 1);  // corner offsets per face
  std::vector<std::pair<int, glm::vec2>> local;  // child vertex -> parameter, for one parent face
  for (int l = 0; l < options.level; ++l) {
    const Far::TopologyLevel& parent = refiner.GetLevel(l);
    const Far::TopologyLevel& child = refiner.GetLevel(l + 1);
    // Offsets of the parent faces' corners in corner_param.
    child_first.assign(size_t(parent.GetNumFaces()) + 1, 0);
    for (int f = 0; f < parent.GetNumFaces(); ++f)
      child_first[size_t(f) + 1] = child_first[size_t(f)] + parent.GetFaceVertices(f).size();
    next_origin.assign(size_t(child.GetNumFaces()), 0);
    std::vector<int> child_corner_first(size_t(child.GetNumFaces()) + 1, 0);
    for (int f = 0; f < child.GetNumFaces(); ++f)
      child_corner_first[size_t(f) + 1] = child_corner_first[size_t(f)] + child.GetFaceVertices(f).size();
    next_param.assign(size_t(child_corner_first.back()), glm::vec2(0.f));
    for (int f = 0; f < parent.GetNumFaces(); ++f) {
      const auto fv = parent.GetFaceVertices(f);
      const auto fe = parent.GetFaceEdges(f);
      const int n = fv.size();
      const glm::vec2* p = &corner_param[size_t(child_first[size_t(f)])];
      local.clear();
      glm::vec2 centre(0.f);
      for (int k = 0; k < n; ++k) {
        local.push_back({parent.GetVertexChildVertex(fv[k]), p[k]});
        centre += p[k];
        // Face-edge k joins face-vertices k and k + 1 (Vtr's convention).
        local.push_back({parent.GetEdgeChildVertex(fe[k]), 0.5f * (p[k] + p[(k + 1) % n])});
      }
      if (options.scheme == SubdivScheme::catmull_clark) local.push_back({parent.GetFaceChildVertex(f), centre / float(n)});
      const auto children = parent.GetFaceChildFaces(f);
      for (int c = 0; c < children.size(); ++c) {
        const int cf = children[c];
        next_origin[size_t(cf)] = face_origin[size_t(f)];
        const auto cv = child.GetFaceVertices(cf);
        for (int k = 0; k < cv.size(); ++k) {
          glm::vec2 q(0.f);
          for (const auto& [vertex, param] : local)
            if (vertex == cv[k]) { q = param; break; }
          next_param[size_t(child_corner_first[size_t(cf)] + k)] = q;
        }
      }
    }
    face_origin.swap(next_origin);
    corner_param.swap(next_param);
  }
}

// The output mesh's topology: one vertex per (refined vertex, face-varying value), whose
// refined vertex and value `out_vertex` and `out_value` receive; triangles fanned from corner 0
// of each last-level face, with their SubdivSurfaceParams when `params` is given.
Mesh fan_triangles(const Far::TopologyLevel& last, const SubdivOptions& options, bool has_uvs,
                   const std::vector<uint32_t>& face_origin, const std::vector<glm::vec2>& corner_param,
                   SubdivSurfaceParams* params, std::vector<int>* out_vertex, std::vector<int>* out_value) {
  Mesh mesh;
  const int nv = last.GetNumVertices();
  std::vector<int> first_out(size_t(nv), -1), next_out;
  auto output_vertex = [&](int v, int value) -> uint32_t {
    for (int o = first_out[size_t(v)]; o >= 0; o = next_out[size_t(o)])
      if ((*out_value)[size_t(o)] == value) return uint32_t(o);
    const int o = int(out_vertex->size());
    out_vertex->push_back(v);
    out_value->push_back(value);
    next_out.push_back(first_out[size_t(v)]);
    first_out[size_t(v)] = o;
    return uint32_t(o);
  };
  const size_t faces = size_t(last.GetNumFaces());
  mesh.indices.reserve(faces * (options.level == 0 ? 3 : (options.scheme == SubdivScheme::loop ? 3 : 6)));
  if (params) {
    params->cage_face.clear();
    params->corner_uv.clear();
  }
  std::vector<uint32_t> corner_out;
  int corner_offset = 0;
  for (size_t f = 0; f < faces; ++f) {
    const auto fv = last.GetFaceVertices(int(f));
    const int n = fv.size();
    corner_out.resize(size_t(n));
    if (has_uvs) {
      const auto fu = last.GetFaceFVarValues(int(f), 0);
      for (int k = 0; k < n; ++k) corner_out[size_t(k)] = output_vertex(fv[k], fu[k]);
    } else {
      for (int k = 0; k < n; ++k) corner_out[size_t(k)] = output_vertex(fv[k], 0);
    }
    for (int k = 1; k + 1 < n; ++k) {
      mesh.indices.push_back(corner_out[0]);
      mesh.indices.push_back(corner_out[size_t(k)]);
      mesh.indices.push_back(corner_out[size_t(k + 1)]);
      if (params) {
        params->cage_face.push_back(face_origin[f]);
        params->corner_uv.push_back(corner_param[size_t(corner_offset)]);
        params->corner_uv.push_back(corner_param[size_t(corner_offset + k)]);
        params->corner_uv.push_back(corner_param[size_t(corner_offset + k + 1)]);
      }
    }
    corner_offset += n;
  }
  return mesh;
}

// Unit normals of the output vertices: the limit normal where there is one and it agrees with
// the area-weighted triangle normals of its refined vertex, else those (limit tangents vanish or
// turn sideways at some sharp corners and crease ends).
void vertex_normals(const std::vector<Point3>& limit_normal, int refined_vertices, const std::vector<int>& out_vertex,
                    Mesh* mesh) {
  std::vector<glm::vec3> average(size_t(refined_vertices), glm::vec3(0.f));
  for (size_t t = 0; t < mesh->triangle_count(); ++t) {
    const glm::vec3 n = mesh->face_normal(t);
    for (int k = 0; k < 3; ++k) average[size_t(out_vertex[mesh->indices[3 * t + size_t(k)]])] += n;
  }
  mesh->normals.resize(out_vertex.size());
  for (size_t o = 0; o < out_vertex.size(); ++o) {
    const size_t v = size_t(out_vertex[o]);
    glm::vec3 n = average[v];
    if (!limit_normal.empty()) {
      const glm::vec3 l(limit_normal[v].x, limit_normal[v].y, limit_normal[v].z);
      const float ll = glm::length(l), la = glm::length(n);
      if (ll > 0.f && std::isfinite(ll) && (la == 0.f || glm::dot(l, n) > kMinLimitNormalAgreement * ll * la)) n = l;
    }
    const float len = glm::length(n);
    mesh->normals[o] = len > 0.f ? n / len : glm::vec3(0.f, 0.f, 1.f);
  }
}

}  // namespace

Result<Mesh> refine_cage(const SubdivCage& cage, const SubdivOptions& options, SubdivReport* report,
                         SubdivSurfaceParams* params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.scheme != SubdivScheme::catmull_clark && options.scheme != SubdivScheme::loop)
    return Status::error("unknown subdivision scheme " + std::to_string(int(options.scheme)) +
                         " (catmull-clark or loop)");
  MACHTEX_RETURN_IF_ERROR(check_level(options));
  if (!(options.crease_angle >= 0.f && options.crease_angle <= 180.f))
    return Status::error("crease angle " + std::to_string(options.crease_angle) + " is not between 0 and 180 degrees");
  Validated tags;
  MACHTEX_RETURN_IF_ERROR(validate_and_tag(cage, options, &tags));
  const bool has_uvs = !tags.face_uvs.empty();

  OsdMessages messages;
  Result<std::unique_ptr<Far::TopologyRefiner>> refiner = build_refiner(cage, options, tags, messages);
  if (!refiner) return refiner.status();
  bool tangents = options.limit && options.normals;
  if (tangents && !limit_tangents_fit(**refiner, options, tags)) {
    tangents = false;
    log_warning("cage edge " + std::to_string(tags.book_a) + "-" + std::to_string(tags.book_b) + " is shared by " +
                std::to_string(tags.book_faces) +
                " faces: OpenSubdiv has no limit tangents there, so the normals are the refined triangles' averages");
  }
  const RefinedPrimvars primvars = refine_primvars(**refiner, cage, options, has_uvs, tangents);
  if (!messages.text.empty()) log_warning("OpenSubdiv: " + messages.text);
  std::vector<uint32_t> face_origin;
  std::vector<glm::vec2> corner_param;
  if (params) face_parameters(**refiner, cage, options, &face_origin, &corner_param);

  const Far::TopologyLevel& last = (*refiner)->GetLevel(options.level);
  std::vector<int> out_vertex, out_value;
  Mesh mesh = fan_triangles(last, options, has_uvs, face_origin, corner_param, params, &out_vertex, &out_value);
  mesh.positions.resize(out_vertex.size());
  for (size_t o = 0; o < out_vertex.size(); ++o) {
    const Point3& p = primvars.pos[size_t(out_vertex[o])];
    mesh.positions[o] = {p.x, p.y, p.z};
  }
  if (has_uvs) {
    mesh.uvs.resize(out_vertex.size());
    for (size_t o = 0; o < out_vertex.size(); ++o) {
      const Point2& t = primvars.uv[size_t(out_value[o])];
      mesh.uvs[o] = {t.x, t.y};
    }
  }
  if (options.normals) vertex_normals(primvars.limit_normal, last.GetNumVertices(), out_vertex, &mesh);

  if (report) {
    report->cage_faces = cage.face_sizes.size();
    report->creases = tags.crease_weights.size();
    report->corners = tags.corner_weights.size();
    report->triangles = mesh.triangle_count();
    report->uvs = has_uvs;
    report->limit_normals = tangents;
    report->estimated_mb = size_t(double(tags.refined_faces) * kBytesPerRefinedFace / (1024.0 * 1024.0));
    report->seconds = seconds_since(t0);
  }
  return mesh;
}

}  // namespace machtex
