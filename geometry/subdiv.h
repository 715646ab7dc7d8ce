#pragma once
// Subdivision surfaces as proxies (OpenSubdiv 3.5, Far): a coarse polygon cage refined
// uniformly to a triangle proxy, Catmull-Clark or Loop, with crease and corner sharpness, and
// the cage's face-varying UVs refined with OpenSubdiv's face-varying interpolation, so that one
// atlas laid on the cage's UVs serves every level. OpenSubdiv types stay in geometry/subdiv.cpp.

#include <glm/glm.hpp>

#include <string>
#include <vector>

#include "runtime/status.h"
#include "geometry/mesh.h"

namespace machtex {

// A polygon cage with optional face-varying UVs and sharpness tags.
struct SubdivCage {
  std::vector<glm::vec3> positions;
  std::vector<int> face_sizes;        // corners per face (>= 3)
  std::vector<int> face_vertices;     // sum(face_sizes) vertex indices, counter-clockwise
  std::vector<glm::vec2> uvs;         // face-varying values, origin top-left (may be empty)
  std::vector<int> face_uvs;          // per face corner, into `uvs` (empty, or one per corner)
  struct Crease { int a, b; float sharpness; };  // an edge (a, b) of the cage
  struct Corner { int vertex; float sharpness; };
  std::vector<Crease> creases;
  std::vector<Corner> corners;
};

// Reads a cage from OBJ: v, vt, f (polygons kept as polygons) and OpenSubdiv's shape tags
// `t crease 2/1/0 a b sharpness` and `t corner 1/0/1 v sharpness` (0-based vertex indices, as in
// OpenSubdiv's example shapes). Errors name the file and line.
Result<SubdivCage> read_cage(const std::string& path);

enum class SubdivScheme { catmull_clark, loop };
bool parse_subdiv_scheme(const std::string& text, SubdivScheme* out);  // "catmull-clark", "loop"

struct SubdivOptions {
  SubdivScheme scheme = SubdivScheme::catmull_clark;
  int level = 2;             // uniform refinement levels, 0..8 (0 = the cage, triangulated)
  float crease_angle = 0.f;  // degrees; cage edges whose faces meet at a larger dihedral angle
                             // become infinitely sharp creases (on top of the tags); 0 = tags only
  bool limit = true;         // move refined vertices to the limit surface
};

struct SubdivReport {
  size_t cage_faces = 0;
  size_t creases = 0, corners = 0;  // tagged and from crease_angle
  size_t triangles = 0;
  bool uvs = false;                 // the result carries the refined face-varying UVs
  double seconds = 0;
};

// Refines the cage. Triangles are counter-clockwise like the cage's faces; vertices are split
// where face-varying UVs differ. Errors (one message): a cage OpenSubdiv rejects (its topology
// error text), Loop on a cage with non-triangular faces, an index out of range, a level out of
// range, or a result too large for memory.
Result<Mesh> refine_cage(const SubdivCage& cage, const SubdivOptions& options,
                         SubdivReport* report = nullptr);

}  // namespace machtex
