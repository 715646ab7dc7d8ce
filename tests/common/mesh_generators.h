#pragma once
// Procedural test meshes for the atlas stages, their tests and benchmarks. Every generator is a
// pure, deterministic function of its arguments (the same seed gives the same mesh on every
// machine: no std:: distributions), returns an indexed triangle mesh wound counter-clockwise
// seen from the outside/front, in metres, with positions only (no normals or UVs) unless said.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "geometry/mesh.h"

namespace machtex::test {

// Flat nx x ny grid of quads (2 triangles each) over [0, width] x [0, height] in z = 0, facing +z.
Mesh plane_grid(int nx, int ny, float width = 1.f, float height = 1.f);

// Axis-aligned box [0, size]^3, 12 triangles, 8 shared vertices.
Mesh box(float size = 1.f);

// Icosphere: an icosahedron subdivided `subdivisions` times (20 * 4^s triangles), projected to
// the sphere of `radius` around the origin. Closed, manifold.
Mesh sphere(int subdivisions, float radius = 1.f);

// Torus around the z axis: major_segments x minor_segments quads. Closed, manifold, genus 1.
Mesh torus(int major_segments = 48, int minor_segments = 24, float major_radius = 1.f,
           float minor_radius = 0.35f);

// Icosphere displaced along its normal by a sum of a few smooth random waves (relative
// amplitude `amplitude` of the radius 1): a smooth, bumpy, closed blob.
Mesh bumpy_blob(int subdivisions = 4, float amplitude = 0.2f, uint32_t seed = 1);

// `pieces` disjoint triangles of random shape, size and orientation in a 10 m cube: no two share
// a vertex or an edge.
Mesh triangle_soup(int pieces = 1000, uint32_t seed = 1);

// A cylinder of `radius` around the z axis, `height` tall, cut open: it sweeps `sweep` radians
// (< 2 pi leaves a slit, so the surface is a developable sheet, a disk topologically).
// segments x rings quads.
Mesh open_cylinder(int segments = 48, int rings = 16, float radius = 1.f, float height = 2.f,
                   float sweep = 6.0f);

// Non-manifold on purpose: `blades` quads (2 triangles each) sharing one edge (the z axis from 0
// to 1), fanned around it like pages of a book, plus two pyramids touching at a single vertex
// (a non-manifold vertex).
Mesh nonmanifold_fan(int blades = 5);

// A terrain-like height-field sheet over a square with a few round holes: about
// `target_triangles` triangles (a grid of 2 * cells^2 minus the holes), gentle hills of a few
// octaves, 100 m across.
Mesh terrain_with_holes(int target_triangles, uint32_t seed = 1);

// A noisy, bumpy closed surface like a photogrammetry scan of a rock: a cube-sphere of about
// `target_triangles` triangles (12 * n^2), displaced by multi-octave smooth noise and a small
// per-vertex jitter (a fraction of the edge length). Radius about 1 m.
Mesh noisy_closed_surface(int target_triangles, uint32_t seed = 1);

// A stand-in for an architectural model such as the shared data's gazebo.obj, an octagonal garden
// pavilion 5.9 m across and 5.45 m tall, y up: a floor slab, eight pillars, two rails with three
// balusters between them on seven sides (the eighth is the entrance), a ring beam, a roof and a
// lantern on it, each part a separate piece: 706 triangles in 54 edge-connected components, 51 of
// them boxes. Every component is closed but the roof, an open sheet whose eaves are one boundary
// loop of 8 edges. Parts touch or pass through one another (the pillars stand on the slab, the
// rails run into the pillars, the lantern sits on the roof's flat top) without sharing a vertex.
// (gazebo.obj: 730 triangles, 56 components, 53 of them boxes, 8 boundary edges, all on its roof.)
Mesh pavilion();

// A 2 m cube around the origin whose six faces each map onto the whole UV square, so every texel
// is claimed by six faces (the shared data's cube.obj, a modeller's default cube, does the same):
// 24 vertices (in obj_text: 8 positions, 4 uvs), 12 triangles.
Mesh uv_cube();

// Modifiers for broken-input corpora.
// Appends a copy of every `every`-th triangle (same vertices, same winding).
Mesh with_duplicate_faces(const Mesh& mesh, int every = 7);
// Appends `count` zero-area triangles: collinear ones on existing vertices' positions, ones with
// a repeated vertex, and zero-length ones (all three corners at one position, as new vertices).
Mesh with_zero_area_faces(const Mesh& mesh, int count = 30);
// Splits every vertex into one copy per triangle corner (duplicate vertices everywhere).
Mesh unwelded(const Mesh& mesh);

struct NamedMesh {
  std::string name;
  Mesh mesh;
};
// The generated part of the atlas corpus, small enough for unit tests (at most ~8k triangles
// each): sphere, torus, bumpy blob, 1000-piece triangle soup, cut-open cylinder, non-manifold
// fan, duplicate faces, zero-area faces, an unwelded box, a terrain with holes, a noisy closed
// surface.
std::vector<NamedMesh> generated_corpus();

// Small OBJ files with the defects a mesh reader and the atlas's cleaning must survive, written
// here (not read from any data folder), each as (file name, OBJ text):
//   degenerate_edge.obj   a good triangle and one that repeats a vertex index (1 degenerate);
//   zero_length_edge.obj  a good triangle and one with two distinct vertices at one position
//                         (1 degenerate);
//   zero_area_face.obj    a single triangle of three collinear vertices (nothing usable);
//   duplicate_edge.obj    two triangles meeting along an edge whose vertices are duplicated
//                         (the same positions, other indices; nothing degenerate);
//   double_sided.obj      a quad and its reversed copy on vertices of their own (nothing
//                         degenerate).
std::vector<std::pair<std::string, std::string>> broken_obj_meshes();
// Writes them into `dir` (created); returns `dir`.
std::string write_broken_obj_meshes(const std::string& dir);

// OBJ text of `mesh`: one v per distinct position and one vt per distinct uv (so a corner names
// its position and its uv separately, as a modeller's export does), then the faces.
std::string obj_text(const Mesh& mesh);

// The OBJ files the mesh-file tests walk, generated: the broken meshes above, cube.obj
// (uv_cube()) and pavilion.obj (pavilion()), as (file name, OBJ text).
std::vector<std::pair<std::string, std::string>> generated_obj_meshes();

}  // namespace machtex::test
