// The meshes a player draws (runtime/io/draw_mesh.h): positions and fan-triangulated faces of an
// OBJ file, corners by position alone; bad files refused with one line naming them.

#include <gtest/gtest.h>

#include "runtime/io/draw_mesh.h"

namespace machtex {
namespace {

TEST(DrawMesh, ReadsPositionsAndFansOfPolygons) {
  const auto m = parse_draw_mesh(
      "# a quad and a triangle\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "o quad\nf 1/1/1 2/1/1 3/1/1 4/1/1\n"
      "f -4 -2 -1\n",
      "m.obj");
  ASSERT_TRUE(m) << m.message();
  ASSERT_EQ(m->positions.size(), 4u);  // uvs and normals do not split vertices
  EXPECT_EQ(m->positions[2], glm::vec3(1, 1, 0));
  EXPECT_EQ(m->indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 2, 3}));
  const MeshView v = m->view();
  EXPECT_EQ(v.positions.size, 4u);
  EXPECT_EQ(v.uvs.size, 0u);
  EXPECT_EQ(v.indices.size, 9u);
}

TEST(DrawMesh, BadFilesAreRefusedWithOneLineNamingThem) {
  const std::pair<const char*, const char*> cases[] = {
      {"", "m.obj: no vertices"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", "m.obj: no face with three corners"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "m.obj:4: face names a vertex that does not exist"},
      {"v 0 0 nan\n", "m.obj:1: vertex is not finite"},
      {"v 0 x 0\n", "m.obj:1: malformed vertex"},
  };
  for (const auto& [text, message] : cases) {
    const auto m = parse_draw_mesh(text, "m.obj");
    ASSERT_FALSE(m) << text;
    EXPECT_EQ(m.message(), message);
  }
  const auto ply = read_draw_mesh("/tmp/m.ply");
  ASSERT_FALSE(ply);
  EXPECT_EQ(ply.message().rfind("/tmp/m.ply: not an .obj file", 0), 0u) << ply.message();
  const auto missing = read_draw_mesh("/nonexistent/m.OBJ");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("/nonexistent/m.OBJ"), std::string::npos) << missing.message();
  EXPECT_EQ(missing.message().find('\n'), std::string::npos);
}

}  // namespace
}  // namespace machtex
