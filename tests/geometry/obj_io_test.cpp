// The OBJ reader and writer: round trips with uvs (and OBJ's flipped v), triangulation,
// negative indices, errors that name the line, and the mesh files (generated, and the shared
// data's when present).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <utility>

#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/facade.h"
#include "geometry/obj_io.h"
#include "runtime/file_util.h"

namespace machtex {
namespace {

Mesh textured_quad() {
  Mesh m;
  m.positions = {{-1, 0, 0}, {1, 0, 0}, {1, 0, 2}, {-1, 0, 2}};
  m.normals.assign(4, glm::vec3(0, -1, 0));
  m.uvs = {{0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}, {0.25f, 0.125f}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

TEST(ObjIo, RoundTripKeepsPositionsUvsNormalsAndTriangles) {
  const std::string path = test::scratch_dir() + "/quad.obj";
  const Mesh m = textured_quad();
  ASSERT_TRUE(write_obj(path, m).is_ok());
  auto back = read_obj(path);
  ASSERT_TRUE(back.is_ok()) << back.message();
  ASSERT_EQ(back->triangle_count(), m.triangle_count());
  ASSERT_TRUE(back->has_uvs());
  ASSERT_TRUE(back->has_normals());
  // Vertices may be renumbered; compare corner by corner.
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.indices[3 * t + k], b = back->indices[3 * t + k];
      EXPECT_EQ(back->positions[b], m.positions[a]);
      EXPECT_FLOAT_EQ(back->uvs[b].x, m.uvs[a].x);
      EXPECT_FLOAT_EQ(back->uvs[b].y, m.uvs[a].y);
      EXPECT_EQ(back->normals[b], m.normals[a]);
    }
}

TEST(ObjIo, WriterFlipsVForObjBottomLeftOrigin) {
  const std::string path = test::scratch_dir() + "/quad.obj";
  ASSERT_TRUE(write_obj(path, textured_quad()).is_ok());
  auto text = read_text_file(path);
  ASSERT_TRUE(text.is_ok());
  // uv (0.25, 0.125) in the top-left convention is vt 0.25 0.875 in OBJ.
  EXPECT_NE(text->find("vt 0.25 0.875"), std::string::npos) << *text;
  EXPECT_NE(text->find("vt 0 0\n"), std::string::npos) << *text;
}

TEST(ObjIo, ReaderFlipsV) {
  auto m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 0.75\nf 1/1 2/2 3/3\n", "t.obj");
  ASSERT_TRUE(m.is_ok()) << m.message();
  ASSERT_TRUE(m->has_uvs());
  EXPECT_FLOAT_EQ(m->uvs[m->indices[0]].y, 1.f);
  EXPECT_FLOAT_EQ(m->uvs[m->indices[2]].y, 0.25f);
}

TEST(ObjIo, PolygonsAreFanTriangulated) {
  ObjReadReport rep;
  auto m = parse_obj("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 1 2 3\n", "p.obj", &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_EQ(rep.polygons, 2u);
  EXPECT_EQ(rep.triangles, 4u);
  EXPECT_EQ(m->triangle_count(), 4u);
  // A convex pentagon's fan covers its area exactly: 0.5 * |sum of cross products|.
  float area = 0;
  for (size_t t = 0; t < 3; ++t) area += m->area(t);
  EXPECT_NEAR(area, 2.5f, 1e-5f);  // shoelace area of the pentagon
  for (size_t t = 0; t < 3; ++t) EXPECT_GT(m->face_normal(t).z, 0.f) << "winding kept";
}

TEST(ObjIo, NegativeIndicesCountFromTheEnd) {
  auto a = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", "neg.obj");
  auto b = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "pos.obj");
  ASSERT_TRUE(a.is_ok()) << a.message();
  ASSERT_TRUE(b.is_ok());
  ASSERT_EQ(a->triangle_count(), 1u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a->vertex(0, k), b->vertex(0, k));
  // Relative to the vertices read so far, not the whole file.
  auto c = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -1 -2 -3\n", "neg2.obj");
  ASSERT_TRUE(c.is_ok()) << c.message();
  EXPECT_EQ(c->vertex(1, 0), glm::vec3(5, 5, 5));
}

TEST(ObjIo, MalformedLinesNameTheLine) {
  struct Case {
    const char* text;
    const char* line;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0\n", "bad.obj:2:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n", "bad.obj:5:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2/5 3/5\n", "bad.obj:4:"},
      {"v 0 0 0\nvt 0.5\n", "bad.obj:2:"},
      {"v 0 nan 0\n", "bad.obj:1:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "bad.obj:4:"},
  };
  for (const Case& c : cases) {
    auto m = parse_obj(c.text, "bad.obj");
    ASSERT_FALSE(m.is_ok()) << c.text;
    EXPECT_EQ(m.message().rfind(c.line, 0), 0u) << m.message();
  }
  EXPECT_FALSE(parse_obj("", "empty.obj").is_ok());
  EXPECT_FALSE(parse_obj("# only a comment\n", "empty.obj").is_ok());
  EXPECT_FALSE(read_obj(test::scratch_dir() + "/missing.obj").is_ok());
}

TEST(ObjIo, DegenerateFacesAreCountedNotFatal) {
  ObjReadReport rep;
  auto m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 1 2 3\n", "deg.obj", &rep);
  ASSERT_TRUE(m.is_ok()) << m.message();
  EXPECT_EQ(rep.degenerate_faces, 1u);
  EXPECT_EQ(m->triangle_count(), 1u);
}

TEST(ObjIo, MeshFilesLoadOrFailCleanly) {
  const std::string dir = test::scratch_dir() + "/meshes";
  const std::vector<std::string> files = test::mesh_files(dir);
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    ObjReadReport rep;
    auto m = read_obj(path, &rep);
    if (!m.is_ok()) {
      EXPECT_NE(m.message().find(std::filesystem::path(path).filename().string()), std::string::npos) << m.message();
      continue;
    }
    EXPECT_TRUE(validate(*m, path).is_ok());
    EXPECT_EQ(rep.triangles, m->triangle_count());
  }
  // The generated meshes come back corner by corner as they were made.
  for (const auto& [name, made] : {std::pair{"pavilion.obj", test::pavilion()}, std::pair{"cube.obj", test::uv_cube()}}) {
    SCOPED_TRACE(name);
    auto back = read_obj(dir + "/" + name);
    ASSERT_TRUE(back.is_ok()) << back.message();
    ASSERT_EQ(back->triangle_count(), made.triangle_count());
    ASSERT_EQ(back->has_uvs(), made.has_uvs());
    for (size_t t = 0; t < made.triangle_count(); ++t)
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(back->vertex(t, k), made.vertex(t, k));
        if (made.has_uvs()) {
          ASSERT_EQ(back->uvs[back->indices[3 * t + k]], made.uvs[made.indices[3 * t + k]]);
        }
      }
  }
  const std::string data = test::shared_data();
  if (data.empty()) return;
  EXPECT_GE(files.size(), test::generated_obj_meshes().size() + 6);  // the shared meshes were walked too
  auto gazebo = read_obj(data + "/meshes/gazebo.obj");
  ASSERT_TRUE(gazebo.is_ok()) << gazebo.message();
  EXPECT_GT(gazebo->triangle_count(), 500u);
}

TEST(ObjIo, SceneProxyRoundTrips) {
  const std::string path = test::scratch_dir() + "/proxy.obj";
  const ProceduralScene s = build_scene(SceneKind::facade);
  ASSERT_TRUE(write_obj(path, s.proxy).is_ok());
  auto back = read_obj(path);
  ASSERT_TRUE(back.is_ok()) << back.message();
  ASSERT_EQ(back->triangle_count(), 2u);
  for (size_t t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(back->vertex(t, k), s.proxy.vertex(t, k));
      EXPECT_EQ(back->uvs[back->indices[3 * t + k]], s.proxy.uvs[s.proxy.indices[3 * t + k]]);
    }
}

TEST(ObjIo, WriteRefusesAnInvalidMeshAndLeavesNothing) {
  const std::string dir = test::scratch_dir();
  Mesh bad = textured_quad();
  bad.indices.push_back(42);
  bad.indices.push_back(0);
  bad.indices.push_back(1);
  EXPECT_FALSE(write_obj(dir + "/bad.obj", bad).is_ok());
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.obj"));
  EXPECT_FALSE(write_obj(dir + "/no/such/folder/x.obj", textured_quad()).is_ok());
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
}  // namespace machtex
