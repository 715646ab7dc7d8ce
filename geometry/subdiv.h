#pragma once
// Subdivision surfaces as proxies (OpenSubdiv 3.5, Far): a coarse polygon cage refined
// uniformly to a triangle proxy, Catmull-Clark or Loop, with crease and corner sharpness, and
// the cage's face-varying UVs refined with OpenSubdiv's face-varying interpolation, so that one
// atlas laid on the cage's UVs serves every level. OpenSubdiv types stay in geometry/subdiv.cpp.
//
// Rules used (Sdc::Options): boundary vertices interpolate edges and corners
// (VTX_BOUNDARY_EDGE_AND_CORNER, the usual choice for open cages). Face-varying UVs, by
// default, are bilinear on every cage face (SubdivUvInterpolation::linear, FVAR_LINEAR_ALL): a
// surface point (cage face, u, v) gets the same UV at every level, so one atlas laid on the cage
// serves every level (UVs are continuous, not smooth, across cage edges
// inside a chart, which a texture atlas does not need). smooth_inside_charts
// (FVAR_LINEAR_BOUNDARIES) keeps chart borders linear, so charts stay where the packer put the
// cage's UV polygons and seams stay consistent, and smooths UVs inside charts: exact where the
// cage's UV layout is affine, but around an interior UV vertex of irregular valence a surface
// point's UV moves between levels by a few texels at coarse levels (halving per level).

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

// A polygon cage with optional face-varying UVs and sharpness tags.
struct SubdivCage {
  std::vector<glm::vec3> positions;
  std::vector<int> face_sizes;        // corners per face (>= 3)
  std::vector<int> face_vertices;     // sum(face_sizes) vertex indices, counter-clockwise
  std::vector<glm::vec2> uvs;         // face-varying values, origin top-left (may be empty)
  std::vector<int> face_uvs;          // per face corner, into `uvs` (empty, or one per corner;
                                      // empty with uvs.size() == positions.size(): per vertex)
  struct Crease { int a, b; float sharpness; };  // an edge (a, b) of the cage
  struct Corner { int vertex; float sharpness; };
  std::vector<Crease> creases;        // sharpness 0 (smooth) .. 10 (infinitely sharp)
  std::vector<Corner> corners;
};

// Reads a cage from OBJ: v, vt, f (polygons kept as polygons; v, v/vt, v//vn and v/vt/vn
// corners, negative indices; vn is ignored, OBJ's vt is flipped to the top-left origin) and
// OpenSubdiv's shape tags `t crease 2/1/0 a b sharpness` and `t corner 1/1/0 v sharpness`
// (0-based vertex indices, as in OpenSubdiv's regression shapes). Like OpenSubdiv's shapes, a
// crease tag with more vertices is a chain of edges and a corner tag may list several vertices,
// with one sharpness for all or one each; `t corner 1/0/1 v sharpness` (the sharpness as a
// string argument) is read too. Other tags (holes, interpolation rules) are ignored. UVs are
// kept only when every face corner has one. Errors name the file and line: malformed
// statements, indices out of range, faces with fewer than 3 corners, no faces.
Result<SubdivCage> read_cage(const std::string& path);

enum class SubdivScheme { catmull_clark, loop };
bool parse_subdiv_scheme(const std::string& text, SubdivScheme* out);  // "catmull-clark", "loop"

enum class SubdivUvInterpolation {
  linear,                // FVAR_LINEAR_ALL: bilinear per cage face, the same at every level
  smooth_inside_charts,  // FVAR_LINEAR_BOUNDARIES (see above)
};

struct SubdivOptions {
  SubdivScheme scheme = SubdivScheme::catmull_clark;
  int level = 2;             // uniform refinement levels, 0..8 (0 = the cage's faces,
                             // fan-triangulated; their corners still move to the limit if `limit`)
  float crease_angle = 0.f;  // degrees; cage edges whose two faces' normals differ by more than
                             // this become infinitely sharp creases (on top of the tags);
                             // 0 = tags only (a flat cage edge is 0 degrees, a cube edge 90)
  bool limit = true;         // move refined vertices (and their UVs) to the limit surface
  SubdivUvInterpolation uv_interpolation = SubdivUvInterpolation::linear;
  bool normals = true;       // per-vertex normals: the limit surface's (cross product of its
                             // tangents) with `limit`, else area-weighted triangle normals (also
                             // when the cage has an edge of more than two faces, where OpenSubdiv
                             // has no limit tangents: a warning says so, SubdivReport too)
  size_t memory_limit_mb = 0;  // refuse refinements estimated to need more; 0 = half the RAM
};

struct SubdivReport {
  size_t cage_faces = 0;
  size_t creases = 0, corners = 0;  // tagged and from crease_angle
  size_t triangles = 0;
  bool uvs = false;                 // the result carries the refined face-varying UVs
  bool limit_normals = false;       // the normals are the limit surface's (see SubdivOptions::normals)
  double seconds = 0;
  size_t estimated_mb = 0;          // the memory estimate checked against memory_limit_mb
};

// Where the output triangles lie on the cage, independent of the level: every output triangle
// refines one cage face, and its corners have coordinates in that face's parameter domain —
// the unit square for a quad (corner 0 at (0,0), then (1,0), (1,1), (0,1)), the triangle
// (0,0), (1,0), (0,1) for a triangle, and for an n-gon the regular n-gon inscribed in the unit
// square (corner k at (0.5 + 0.5 cos 2πk/n, 0.5 + 0.5 sin 2πk/n)). A point (face, u, v) is
// the same point of the subdivision surface at every level.
struct SubdivSurfaceParams {
  std::vector<uint32_t> cage_face;    // per output triangle
  std::vector<glm::vec2> corner_uv;   // 3 per output triangle, in the order of Mesh::indices
};

// Refines the cage. Triangles are counter-clockwise like the cage's faces (refined quads split
// along the diagonal from their corner 0); vertices are split where face-varying UVs differ
// (one output vertex per refined vertex and face-varying value). Errors (one message, naming
// the face, edge or vertex): a cage OpenSubdiv rejects (its topology error text), Loop on a
// cage with non-triangular faces, an index out of range, a face with fewer than 3 corners or
// one that uses a vertex twice, a crease on vertices that share no edge, a sharpness that is
// negative or not finite, a level out of range, or a result too large for memory.
Result<Mesh> refine_cage(const SubdivCage& cage, const SubdivOptions& options,
                         SubdivReport* report = nullptr, SubdivSurfaceParams* params = nullptr);

}  // namespace machtex
