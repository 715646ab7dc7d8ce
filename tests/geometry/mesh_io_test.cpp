// Mesh files by extension (geometry/mesh_io.h): one hand-written file per format with the same
// content (a pentagon that is fan-triangulated, a non-manifold fan of four faces on one edge, a
// duplicated face, an unreferenced vertex, normals and uvs where the format has them), exact
// write-then-read round trips, and bad input that must give a clear error, not a crash or noise
// on stderr.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/mesh_io.h"

namespace machtex {
namespace {

// ---- the shared fixture: 9 vertices, 5 faces --------------------------------------------------

const std::vector<glm::vec3> kPositions = {
    {0, 0, 0}, {1, 0, 0}, {1.5f, 1, 0}, {0.5f, 1.75f, 0}, {-0.5f, 1, 0},  // pentagon
    {0.5f, 0, 1}, {0.5f, 0, -1}, {0.5f, -1, 0},                            // fan blades on edge 0-1
    {9, 9, 9}};                                                            // unreferenced
// Faces in file order: the pentagon, three blades on edge 0-1, the first blade again.
const std::vector<std::vector<int>> kFaces = {{0, 1, 2, 3, 4}, {0, 1, 5}, {1, 0, 6}, {0, 1, 7}, {0, 1, 5}};
// The triangles that must come out (the pentagon fanned from its first corner).
const std::vector<std::array<int, 3>> kTriangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 1, 5},
                                                    {1, 0, 6}, {0, 1, 7}, {0, 1, 5}};

glm::vec3 normal_of(int v) { return glm::normalize(glm::vec3(0.25f * float(v), 1.f, 0.5f)); }
glm::vec2 file_uv_of(int v) { return {0.125f * float(v), 0.0625f * float(v)}; }  // bottom-left origin

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

template <class T>
void put(std::string* s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s->append(b, sizeof(T));
}

std::string fmt(float f) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", f);
  return b;
}

struct Expect {
  bool normals = false, uvs = false;
  bool unreferenced = true;  // the unreferenced vertex survives (not for OBJ and STL)
  size_t faces = 5, polygons = 1;
  const std::vector<std::array<int, 3>>* triangles = &kTriangles;
};

void check_fixture(const std::string& path, const Expect& e) {
  SCOPED_TRACE(path);
  MeshReadReport rep;
  auto m = read_mesh(path, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  const auto& tris = *e.triangles;
  ASSERT_EQ(m->triangle_count(), tris.size());
  for (size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = m->indices[3 * t + size_t(k)];
      const int want = tris[t][size_t(k)];
      EXPECT_EQ(m->positions[i], kPositions[size_t(want)]) << "triangle " << t << " corner " << k;
      if (e.normals) {
        ASSERT_TRUE(m->has_normals());
        EXPECT_NEAR(glm::distance(m->normals[i], normal_of(want)), 0.f, 1e-6f);
      }
      if (e.uvs) {
        ASSERT_TRUE(m->has_uvs());
        EXPECT_NEAR(m->uvs[i].x, file_uv_of(want).x, 1e-6f);
        EXPECT_NEAR(m->uvs[i].y, 1.f - file_uv_of(want).y, 1e-6f) << "v flipped to the top-left origin";
      }
    }
  EXPECT_EQ(rep.faces, e.faces);
  EXPECT_EQ(rep.polygons, e.polygons);
  EXPECT_EQ(rep.triangles, tris.size());
  EXPECT_EQ(rep.duplicate_faces, 1u);
  EXPECT_EQ(rep.non_manifold_edges, 1u) << "edge 0-1 is in five triangles";
  EXPECT_EQ(rep.degenerate_faces, 0u);
  EXPECT_EQ(rep.unreferenced_vertices, e.unreferenced ? 1u : 0u);
  EXPECT_EQ(rep.normals, e.normals);
  EXPECT_EQ(rep.uvs, e.uvs);
  if (e.unreferenced) {
    // File vertex order is kept: indices mean what they meant in the file.
    ASSERT_GE(m->vertex_count(), kPositions.size());
    for (size_t v = 0; v < kPositions.size(); ++v) EXPECT_EQ(m->positions[v], kPositions[v]);
  }
  const std::string s = rep.summary();
  EXPECT_NE(s.find("1 duplicate faces"), std::string::npos) << s;
  EXPECT_NE(s.find("1 non-manifold edges"), std::string::npos) << s;
}

// ---- per format ---------------------------------------------------------------------------------

TEST(MeshIo, ReadsObj) {
  std::string t;
  for (const glm::vec3& p : kPositions) t += "v " + fmt(p.x) + " " + fmt(p.y) + " " + fmt(p.z) + "\n";
  for (int v = 0; v < 9; ++v) t += "vt " + fmt(file_uv_of(v).x) + " " + fmt(file_uv_of(v).y) + "\n";
  for (int v = 0; v < 9; ++v) {
    const glm::vec3 n = normal_of(v);
    t += "vn " + fmt(n.x) + " " + fmt(n.y) + " " + fmt(n.z) + "\n";
  }
  for (const auto& f : kFaces) {
    t += "f";
    for (int v : f) t += " " + std::to_string(v + 1) + "/" + std::to_string(v + 1) + "/" + std::to_string(v + 1);
    t += "\n";
  }
  const std::string path = test::scratch_dir() + "/fixture.obj";
  write_bytes(path, t);
  Expect e;
  e.normals = e.uvs = true;
  e.unreferenced = false;  // obj_io keeps only the corners faces use
  check_fixture(path, e);
}

std::string ply_header(const std::string& format, bool face_uvs) {
  std::string h = "ply\nformat " + format + " 1.0\ncomment hand-written\nelement vertex 9\n"
                  "property float x\nproperty float y\nproperty float z\n";
  if (!face_uvs) h += "property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n";
  h += "element face 5\nproperty list uchar int vertex_indices\n";
  if (face_uvs) h += "property list uchar float texcoord\n";
  return h + "end_header\n";
}

// The fixture as text lines: "x y z nx ny nz u v" per vertex, then "n i0 i1 ..." per face (the
// body of an ASCII PLY with normals and UVs, and of an STNOFF file).
std::string ascii_body() {
  std::string t;
  for (int v = 0; v < 9; ++v) {
    const glm::vec3 p = kPositions[size_t(v)], n = normal_of(v);
    t += fmt(p.x) + " " + fmt(p.y) + " " + fmt(p.z) + " " + fmt(n.x) + " " + fmt(n.y) + " " + fmt(n.z) + " " +
         fmt(file_uv_of(v).x) + " " + fmt(file_uv_of(v).y) + "\n";
  }
  for (const auto& f : kFaces) {
    t += std::to_string(f.size());
    for (int v : f) t += " " + std::to_string(v);
    t += "\n";
  }
  return t;
}

TEST(MeshIo, ReadsAsciiPly) {
  std::string t = ply_header("ascii", false);
  t += ascii_body();
  const std::string path = test::scratch_dir() + "/fixture.ply";
  write_bytes(path, t);
  Expect e;
  e.normals = e.uvs = true;
  check_fixture(path, e);
}

std::string binary_ply(bool truncate = false) {
  std::string t = ply_header("binary_little_endian", false);
  for (int v = 0; v < 9; ++v) {
    const glm::vec3 p = kPositions[size_t(v)], n = normal_of(v);
    for (float f : {p.x, p.y, p.z, n.x, n.y, n.z, file_uv_of(v).x, file_uv_of(v).y}) put(&t, f);
  }
  for (const auto& f : kFaces) {
    put(&t, uint8_t(f.size()));
    for (int v : f) put(&t, int32_t(v));
  }
  if (truncate) t.resize(t.size() - 10);
  return t;
}

TEST(MeshIo, ReadsBinaryPly) {
  const std::string path = test::scratch_dir() + "/fixture.ply";
  write_bytes(path, binary_ply());
  Expect e;
  e.normals = e.uvs = true;
  check_fixture(path, e);
}

TEST(MeshIo, PlyListPropertiesOpenMeshCannotSkipAreRefused) {
  // MeshLab's per-corner "texcoord" face list: OpenMesh 9.0's reader skips an unknown property as
  // a single scalar and so would misread every face after it. A clear error instead.
  std::string t = ply_header("ascii", true);
  for (const glm::vec3& p : kPositions) t += fmt(p.x) + " " + fmt(p.y) + " " + fmt(p.z) + "\n";
  for (size_t f = 0; f < kFaces.size(); ++f) {
    t += std::to_string(kFaces[f].size());
    for (int v : kFaces[f]) t += " " + std::to_string(v);
    t += " " + std::to_string(2 * kFaces[f].size());
    for (int v : kFaces[f]) t += " " + fmt(0.1f * float(f)) + " " + fmt(0.01f * float(v));
    t += "\n";
  }
  const std::string path = test::scratch_dir() + "/face_uvs.ply";
  write_bytes(path, t);
  auto m = read_mesh(path);
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.message().find("list property 'texcoord'"), std::string::npos) << m.message();
}

TEST(MeshIo, ReadsOff) {
  std::string t = "STNOFF\n9 5 0\n";
  t += ascii_body();
  const std::string path = test::scratch_dir() + "/fixture.off";
  write_bytes(path, t);
  Expect e;
  e.normals = e.uvs = true;
  check_fixture(path, e);
}

// STL holds triangles only: the pentagon arrives as the three triangles of its fan.
TEST(MeshIo, ReadsAsciiStl) {
  std::string t = "solid fixture\n";
  for (const auto& tri : kTriangles) {
    t += "  facet normal 0 0 1\n    outer loop\n";
    for (int v : tri) {
      const glm::vec3 p = kPositions[size_t(v)];
      t += "      vertex " + fmt(p.x) + " " + fmt(p.y) + " " + fmt(p.z) + "\n";
    }
    t += "    endloop\n  endfacet\n";
  }
  t += "endsolid fixture\n";
  const std::string path = test::scratch_dir() + "/fixture.stl";
  write_bytes(path, t);
  Expect e;
  e.unreferenced = false;
  e.faces = kTriangles.size();
  e.polygons = 0;
  check_fixture(path, e);
}

std::string binary_stl(const std::string& header80) {
  std::string t = header80;
  t.resize(80, ' ');
  put(&t, uint32_t(kTriangles.size()));
  for (const auto& tri : kTriangles) {
    for (float f : {0.f, 0.f, 1.f}) put(&t, f);
    for (int v : tri)
      for (int k = 0; k < 3; ++k) put(&t, kPositions[size_t(v)][k]);
    put(&t, uint16_t(0));
  }
  return t;
}

TEST(MeshIo, ReadsBinaryStlEvenWhenItsHeaderSaysSolid) {
  for (const std::string header : {"binary fixture", "solid but binary, as many exporters write"}) {
    const std::string path = test::scratch_dir() + "/fixture.stl";
    write_bytes(path, binary_stl(header));
    Expect e;
    e.unreferenced = false;
    e.faces = kTriangles.size();
    e.polygons = 0;
    check_fixture(path, e);
  }
}

TEST(MeshIo, ReadsOm) {
  // OM format version 1.2, polygonal ('P'): chunks of vertex positions, normals, texcoords and
  // face topology (a 16-bit corner count and 32-bit indices per face), then the sentinel.
  std::string t = "OMP";
  put(&t, uint8_t((1 << 5) | 2));
  put(&t, uint32_t(9));
  put(&t, uint32_t(5));
  put(&t, uint32_t(0));
  auto chunk = [&](unsigned entity, unsigned type, bool is_float, unsigned dim, unsigned bits) {
    put(&t, uint16_t((entity << 2) | (type << 5) | (unsigned(is_float) << 10) | (dim << 11) | (bits << 14)));
  };
  chunk(0, 0, true, 2, 0);
  for (const glm::vec3& p : kPositions) put(&t, p.x), put(&t, p.y), put(&t, p.z);
  chunk(0, 1, true, 2, 0);
  for (int v = 0; v < 9; ++v) put(&t, normal_of(v).x), put(&t, normal_of(v).y), put(&t, normal_of(v).z);
  chunk(0, 2, true, 1, 0);
  for (int v = 0; v < 9; ++v) put(&t, file_uv_of(v).x), put(&t, file_uv_of(v).y);
  chunk(2, 7, false, 0, 2);
  for (const auto& f : kFaces) {
    put(&t, uint16_t(f.size()));
    for (int v : f) put(&t, int32_t(v));
  }
  chunk(7, 0, false, 0, 0);
  const std::string path = test::scratch_dir() + "/fixture.om";
  write_bytes(path, t);
  Expect e;
  e.normals = e.uvs = true;
  check_fixture(path, e);
}

// ---- round trips --------------------------------------------------------------------------------

// The fixture's triangles over its first 8 vertices, which are in first-use order (so even STL,
// which has no indices and is welded by position on reading, gives the same indices back).
Mesh fixture_mesh(bool attributes) {
  Mesh m;
  m.positions.assign(kPositions.begin(), kPositions.begin() + 8);
  for (const auto& t : kTriangles)
    for (int v : t) m.indices.push_back(uint32_t(v));
  if (attributes)
    for (int v = 0; v < 8; ++v) {
      m.normals.push_back(normal_of(v));
      m.uvs.push_back({file_uv_of(v).x, 0.75f - file_uv_of(v).y});
    }
  return m;
}

void expect_round_trip(const Mesh& m, const std::string& ext, bool attributes) {
  SCOPED_TRACE(ext);
  const std::string path = test::scratch_dir() + "/round_trip" + ext;
  ASSERT_TRUE(write_mesh(path, m).is_ok());
  MeshReadReport rep;
  auto back = read_mesh(path, &rep);
  ASSERT_TRUE(back.is_ok()) << back.message();
  EXPECT_EQ(rep.triangles, m.triangle_count());
  // OBJ is written by obj_io, whose reader numbers vertices in order of first use and whose
  // normals have 7 digits: compared corner by corner there, exactly everywhere else.
  const bool obj = ext == ".obj";
  if (!obj) {
    EXPECT_EQ(back->positions, m.positions);
    EXPECT_EQ(back->indices, m.indices);
  }
  ASSERT_EQ(back->triangle_count(), m.triangle_count());
  if (attributes) {
    ASSERT_TRUE(back->has_normals() && back->has_uvs());
  }
  for (size_t c = 0; c < m.indices.size(); ++c) {
    const uint32_t a = m.indices[c], b = back->indices[c];
    EXPECT_EQ(back->positions[b], m.positions[a]);
    if (!attributes) continue;
    if (obj) EXPECT_NEAR(glm::distance(back->normals[b], m.normals[a]), 0.f, 1e-6f);
    else EXPECT_EQ(back->normals[b], m.normals[a]);
    EXPECT_NEAR(back->uvs[b].x, m.uvs[a].x, 1e-7f);
    EXPECT_NEAR(back->uvs[b].y, m.uvs[a].y, 1e-7f);
  }
}

TEST(MeshIo, WriteThenReadIsExactForEveryFormat) {
  for (const std::string ext : {".obj", ".ply", ".off", ".om"}) {
    expect_round_trip(fixture_mesh(true), ext, true);
    // A generated non-manifold mesh with duplicated faces: every face survives.
    expect_round_trip(test::with_duplicate_faces(test::nonmanifold_fan(6), 3), ext, false);
  }
  expect_round_trip(fixture_mesh(false), ".stl", false);
}

TEST(MeshIo, WrittenNonManifoldAndDuplicateFacesAreCountedOnReading) {
  for (const std::string ext : {".ply", ".off", ".stl", ".om", ".obj"}) {
    const std::string path = test::scratch_dir() + "/fixture" + ext;
    ASSERT_TRUE(write_mesh(path, fixture_mesh(false)).is_ok());
    MeshReadReport rep;
    auto back = read_mesh(path, &rep);
    ASSERT_TRUE(back.is_ok()) << back.message();
    EXPECT_EQ(rep.format, ext.substr(1));
    EXPECT_EQ(rep.duplicate_faces, 1u) << ext;
    EXPECT_EQ(rep.non_manifold_edges, 1u) << ext;
  }
}

TEST(MeshIo, KnownExtensions) {
  for (const char* e : {".obj", ".ply", ".off", ".stl", ".om", ".PLY"}) EXPECT_TRUE(is_mesh_extension(e)) << e;
  for (const char* e : {".xyz", "", "ply", ".vdb", ".objx"}) EXPECT_FALSE(is_mesh_extension(e)) << e;
}

// ---- bad input ----------------------------------------------------------------------------------

void expect_error(const std::string& path, std::initializer_list<const char*> parts) {
  testing::internal::CaptureStderr();
  auto m = read_mesh(path);
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_FALSE(m.is_ok()) << path;
  EXPECT_NE(m.message().find(path), std::string::npos) << "the message names the file: " << m.message();
  for (const char* p : parts) EXPECT_NE(m.message().find(p), std::string::npos) << m.message();
  EXPECT_EQ(m.message().find('\n'), std::string::npos) << "one line: " << m.message();
  EXPECT_EQ(err, "") << "OpenMesh's log output must not reach stderr";
}

TEST(MeshIo, MissingFile) { expect_error(test::scratch_dir() + "/absent.ply", {"no such file"}); }

TEST(MeshIo, UnknownExtensionListsTheKnownOnes) {
  const std::string path = test::scratch_dir() + "/points.xyz";
  write_bytes(path, "0 0 0\n");
  expect_error(path, {"unknown mesh format '.xyz'", ".obj .ply .off .stl .om"});
  EXPECT_FALSE(write_mesh(path, fixture_mesh(false)).is_ok());
}

TEST(MeshIo, TruncatedBinaryPly) {
  const std::string path = test::scratch_dir() + "/truncated.ply";
  write_bytes(path, binary_ply(true));
  expect_error(path, {"truncated binary PLY", "face 4 of 5"});
}

TEST(MeshIo, TruncatedAsciiFilesAreCaught) {
  const std::string dir = test::scratch_dir();
  write_bytes(dir + "/short.off", "OFF\n9 5 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n2 2 2\n3 0 1 2\n");
  expect_error(dir + "/short.off", {"truncated OFF", "9 vertices and 5 faces"});
  write_bytes(dir + "/short.stl", binary_stl("binary").substr(0, 200));
  expect_error(dir + "/short.stl", {"truncated binary STL", "7 triangles"});
}

TEST(MeshIo, GarbageWithPlyExtension) {
  std::string junk;
  uint32_t x = 12345;
  for (int i = 0; i < 4096; ++i) junk.push_back(char((x = x * 1664525u + 1013904223u) >> 24));
  const std::string dir = test::scratch_dir();
  write_bytes(dir + "/garbage.ply", junk);
  expect_error(dir + "/garbage.ply", {"not a valid PLY file"});
  // A header that never ends would make OpenMesh's header parser spin: refused first.
  write_bytes(dir + "/endless.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  expect_error(dir + "/endless.ply", {"no end_header"});
  write_bytes(dir + "/garbage.om", junk);
  expect_error(dir + "/garbage.om", {"not a valid OM file"});
  write_bytes(dir + "/garbage.off", junk);
  expect_error(dir + "/garbage.off", {"not a valid OFF file"});
  write_bytes(dir + "/empty.stl", "");
  expect_error(dir + "/empty.stl", {"empty"});
}

TEST(MeshIo, FileWithoutFaces) {
  const std::string dir = test::scratch_dir();
  write_bytes(dir + "/points.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  expect_error(dir + "/points.ply", {"no faces", "3 vertices"});
  // Faces that are all degenerate leave none either, and say so.
  write_bytes(dir + "/degenerate.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 0 1\n3 0 1 7\n");
  expect_error(dir + "/degenerate.off", {"no faces", "2 degenerate faces"});
}

TEST(MeshIo, NonFiniteCoordinates) {
  const std::string dir = test::scratch_dir();
  std::string ply = binary_ply();
  const size_t at = ply.find("end_header\n") + 11 + 4 * (8 * 2 + 1);  // vertex 2's y
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&ply[at], &nan, 4);
  write_bytes(dir + "/nan.ply", ply);
  expect_error(dir + "/nan.ply", {"vertex 2", "non-finite"});
  write_bytes(dir + "/nan_ascii.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expect_error(dir + "/nan_ascii.ply", {"not finite"});
  write_bytes(dir + "/nan.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n");
  expect_error(dir + "/nan.off", {"not finite"});
  write_bytes(dir + "/nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  expect_error(dir + "/nan.obj", {"not finite"});
  std::string stl = binary_stl("binary");
  std::memcpy(&stl[84 + 50 * 3 + 12 + 4], &nan, 4);
  write_bytes(dir + "/nan.stl", stl);
  expect_error(dir + "/nan.stl", {"triangle 3", "non-finite"});
}

void expect_read_and_round_trip(const std::string& path, const std::string& scratch);

TEST(MeshIo, MeshFilesAreReadWithTheirRepairsCounted) {
  // The generated files (broken meshes, cube, pavilion), and the shared data's when it is present.
  const std::string scratch = test::scratch_dir();
  const std::set<std::string> names = {"duplicate_edge.obj", "double_sided.obj", "zero_area_face.obj",
                                       "cube.obj",           "pavilion.obj",     "gazebo.obj"};
  size_t read = 0;
  for (const std::string& path : test::mesh_files(scratch + "/meshes")) {
    if (!names.count(std::filesystem::path(path).filename().string())) continue;
    expect_read_and_round_trip(path, scratch);
    ++read;
  }
  EXPECT_EQ(read, test::shared_data().empty() ? 5u : 10u);  // gazebo.obj stands where pavilion.obj does
}

// Reads `path` (its repairs reported), writes it as PLY into `scratch` and reads that back
// unchanged.
void expect_read_and_round_trip(const std::string& path, const std::string& scratch) {
  SCOPED_TRACE(path);
  MeshReadReport rep;
  auto m = read_mesh(path, &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_GT(m->triangle_count(), 0u);
  EXPECT_FALSE(rep.summary().empty());
  // Written as PLY and read back, nothing changes.
  const std::string ply = scratch + "/copy.ply";
  ASSERT_TRUE(write_mesh(ply, *m).is_ok());
  MeshReadReport rep2;
  auto back = read_mesh(ply, &rep2);
  ASSERT_TRUE(back.is_ok()) << back.message();
  EXPECT_EQ(back->indices, m->indices);
  EXPECT_EQ(rep2.duplicate_faces, rep.duplicate_faces);
  EXPECT_EQ(rep2.non_manifold_edges, rep.non_manifold_edges);
}

// ---- inputs the fuzz targets found (tests/fuzz/README.md); the corpus holds each one as found --

TEST(MeshIo, PlyHeadersOpenMeshWouldNeverFinishAreRefused) {
  // ply_fuzz, corpus/ply/timeout-773a9464...: "end_header" glued to the token before it. The old
  // check found the text; OpenMesh looks for the token, read past the end and spun forever.
  const std::string dir = test::scratch_dir();
  const std::string start = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n";
  write_bytes(dir + "/glued.ply", start + "property float yend_header\n");
  expect_error(dir + "/glued.ply", {"not a valid PLY file", "no end_header"});
  // A count OpenMesh cannot convert leaves its stream failed, and its header loop never ends.
  write_bytes(dir + "/count.ply", "ply\nformat ascii 1.0\nelement vertex three\nproperty float x\nend_header\n");
  expect_error(dir + "/count.ply", {"malformed element line"});
  // OpenMesh reads the words of an obj_info line as keywords.
  write_bytes(dir + "/info.ply", start + "obj_info property float y\nend_header\n");
  expect_error(dir + "/info.ply", {"obj_info"});
  // An element without properties: OpenMesh would make its 4 billion vertices out of nothing.
  write_bytes(dir + "/empty_element.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\nend_header\n");
  expect_error(dir + "/empty_element.ply", {"no properties"});
}

TEST(MeshIo, CornerCountsTheFileCannotHoldAreRefused) {
  // off_fuzz, corpus/off/oom-46b55a17...: a face of 1294967295 corners in a 90-byte file made
  // OpenMesh allocate 2 GiB for its corner list.
  const std::string dir = test::scratch_dir();
  write_bytes(dir + "/corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1294967295 0 1 2\n");
  expect_error(dir + "/corners.off", {"OFF face 0 has 1294967295 corners", "more than the rest of the file"});
  std::string off = "OFF BINARY\n";
  for (uint32_t v : {3u, 1u, 0u}) put(&off, v);
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(&off, f);
  for (uint32_t v : {4000000000u, 0u, 1u, 2u}) put(&off, v);
  write_bytes(dir + "/corners_binary.off", off);
  expect_error(dir + "/corners_binary.off", {"truncated binary OFF", "face 0 has 4000000000 corners"});
  // A corner count OpenMesh's stream reads as 4294967295, and a token it cannot read at all.
  write_bytes(dir + "/negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n-1 0 1 2\n");
  expect_error(dir + "/negative.off", {"'-1' is not a corner count"});
  write_bytes(dir + "/word.off", "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
  expect_error(dir + "/word.off", {"OFF vertex 1", "'zero' is not a number"});
  // The same in ASCII PLY.
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                          "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n";
  write_bytes(dir + "/corners.ply", ply + "1294967295 0 1 2\n");
  expect_error(dir + "/corners.ply", {"face 0 of 1 declares 1294967295 entries"});
  write_bytes(dir + "/short.ply", ply + "3 0 1\n");
  expect_error(dir + "/short.ply", {"truncated ASCII PLY", "face 0 of 1"});
}

TEST(MeshIo, OmChunksOpenMeshWouldAssertOnAreRefused) {
  // om_fuzz, corpus/om/crash-4e2204bb...: a vertex position chunk of 1D vectors. OpenMesh's reader
  // asserts that positions are 3D, and Debian's build aborts on it.
  auto om = [](uint32_t vertices, uint32_t faces, uint8_t version) {
    std::string t = "OMT";
    put(&t, version);
    put(&t, vertices);
    put(&t, faces);
    put(&t, uint32_t(0));
    return t;
  };
  auto chunk = [](std::string* t, unsigned entity, unsigned type, bool is_float, unsigned dim, unsigned bits) {
    put(t, uint16_t((entity << 2) | (type << 5) | (unsigned(is_float) << 10) | (dim << 11) | (bits << 14)));
  };
  const std::string dir = test::scratch_dir();
  std::string t = om(3, 1, (1 << 5) | 2);
  chunk(&t, 0, 0, true, 0, 0);  // positions, 1D
  for (int i = 0; i < 3; ++i) put(&t, float(i));
  t += std::string(24, '\0');  // as long as 3 positions would be (a shorter file is truncated)
  write_bytes(dir + "/positions_1d.om", t);
  expect_error(dir + "/positions_1d.om", {"not a valid OM file", "1D positions", "only as 3D"});
  // Texture coordinates must be 2D, colours 3D.
  t = om(3, 1, (1 << 5) | 2);
  chunk(&t, 0, 2, true, 2, 0);
  t += std::string(3 * 12, '\0');
  write_bytes(dir + "/uv_3d.om", t);
  expect_error(dir + "/uv_3d.om", {"3D texture coordinates"});
  // A chunk that runs past the end of the file: 3 positions of 12 bytes in 20.
  t = om(3, 1, (1 << 5) | 2);
  chunk(&t, 0, 0, true, 2, 0);
  t += std::string(20, '\0');
  write_bytes(dir + "/short.om", t);
  expect_error(dir + "/short.om", {"truncated OM file", "chunk 0"});
  // A custom property of an OM 2.2 file goes into the importer's empty kernel, where OpenMesh's
  // own size assertion fails.
  t = om(3, 1, (2 << 5) | 2);
  chunk(&t, 0, 6, false, 0, 0);
  put(&t, uint32_t(0));
  t += std::string(24, '\0');
  write_bytes(dir + "/custom.om", t);
  expect_error(dir + "/custom.om", {"custom property", "OM 2.2"});
}

}  // namespace
}  // namespace machtex
