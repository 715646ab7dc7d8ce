#pragma once
// Proxy mesh files by extension: OBJ (geometry/obj_io.h), and through OpenMesh's readers PLY
// (ASCII and binary), OFF, STL (ASCII and binary) and OM. OpenMesh's readers feed a custom
// importer (OpenMesh::IO::BaseImporter) that writes straight into the plain Mesh, so faces a
// halfedge mesh would refuse (non-manifold fans, duplicated faces, complex vertices) are kept,
// and what was repaired is counted instead of silently dropped. Polygons are fan-triangulated;
// vertex normals and UVs are kept when the file has them (per-vertex or per face corner, the
// latter split into distinct vertices); uv origin top-left (docs/method.md "Conventions": v flipped where the
// format's origin is bottom-left).

#include <string>

#include "geometry/mesh.h"
#include "runtime/status.h"

namespace machtex {

struct MeshReadReport {
  std::string format;             // "obj", "ply", "off", "stl", "om"
  size_t faces = 0;               // faces in the file
  size_t polygons = 0;            // faces with more than three corners (fan-triangulated)
  size_t triangles = 0;           // triangles in the result
  size_t degenerate_faces = 0;    // fewer than three distinct vertices, or an index out of
                                  // range: dropped
  // The next two are counted on the result's triangles, positions welded by exact equality
  // (so a duplicated quad counts twice, and OBJ's split corners count as one vertex).
  size_t duplicate_faces = 0;     // triangles with the vertex set of an earlier one: kept
  size_t non_manifold_edges = 0;  // edges of more than two triangles: kept
  size_t unreferenced_vertices = 0;  // vertices no face uses: kept
  bool normals = false, uvs = false;  // attributes the result carries
  // One line for the user: what was read and what was repaired (empty counts left out).
  std::string summary() const;
};

// Known mesh extensions (lower-case, with the dot): .obj .ply .off .stl .om.
bool is_mesh_extension(const std::string& extension);

// Errors name the file: missing, unreadable, an unknown extension (listing the known ones), a
// reader failure (with OpenMesh's own words when it had any; OpenMesh's log streams are captured
// during the read, never printed), a truncated file (checked against the counts its header
// declares), a structure on which OpenMesh's reader would assert, loop without end or allocate
// what the file cannot hold (checked first, by reading the file as that reader will), no faces at
// all, non-finite coordinates. Vertices keep their file order (copies for
// distinct corner uvs are appended), so indices round-trip; STL has no indices and OpenMesh welds
// its corners by position. Thread-safe (OpenMesh's readers are serialised).
Result<Mesh> read_mesh(const std::string& path, MeshReadReport* report = nullptr);

// Writes by extension (.obj .ply .off .stl .om; PLY binary little-endian, STL binary, OM format
// version 1.2, whose faces are vertex lists), to a temporary name renamed into place. Every
// triangle is written as it is, non-manifold and duplicated ones too. Normals and UVs are
// written where the format holds them (PLY, OFF, OM, OBJ; STL holds neither).
Status write_mesh(const std::string& path, const Mesh& mesh);

}  // namespace machtex
