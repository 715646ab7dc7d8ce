// `machtex atlas` through the command line: the UV-mapped mesh, one chart image per page, the
// checkerboard rendering and the figures (stdout and --json) on good meshes, and one clear line
// on stderr, a non-zero exit and no output for every bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/atlas.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
using test::line_count;

namespace fs = std::filesystem;

std::string tool() { return MACHTEX_TOOL; }

std::string write_mesh(const std::string& dir, const std::string& name, const Mesh& m) {
  const std::string path = dir + "/" + name;
  EXPECT_TRUE(write_obj(path, m));
  return path;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str(), nullptr, false);
}


TEST(AtlasCli, WritesMeshChartImagesCheckerboardAndFigures) {
  const std::string dir = test::scratch_dir();
  const std::string mesh = write_mesh(dir, "blob.obj", test::bumpy_blob(3));
  const std::string out = dir + "/out", json = dir + "/figures.json";
  const auto r = test::run_command(tool() + " atlas --mesh " + mesh + " --resolution 512 --json " + json + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // a mesh without UVs is no reason for a warning
  for (const char* key : {"charts", "page", "utilisation", "distortion", "density spread", "overlapping", "flipped"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " missing from: " << r.out;

  const nlohmann::json j = read_json(json);
  ASSERT_FALSE(j.is_discarded());
  for (const char* key : {"charts", "pages", "utilization", "conformal_distortion", "density_spread",
                          "overlapping_texels", "flipped_triangles", "seconds"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["pages"].get<int>(), 1);
  EXPECT_EQ(j["width"].get<int>(), 512);
  EXPECT_EQ(j["page_height"].get<int>(), 512);
  EXPECT_EQ(j["overlapping_texels"].get<int>(), 0);
  EXPECT_EQ(j["flipped_triangles"].get<int>(), 0);
  EXPECT_GT(j["utilization"].get<double>(), 0.3);
  EXPECT_LE(j["utilization"].get<double>(), 1.0);
  EXPECT_GE(j["conformal_distortion"].get<double>(), 1.0);
  EXPECT_GT(j["charts"].get<int>(), 1);

  // The mesh comes back with UVs that are a valid atlas at that resolution.
  auto m = read_obj(out + "/atlas.obj");
  ASSERT_TRUE(m) << m.message();
  ASSERT_TRUE(m->has_uvs());
  EXPECT_TRUE(check_uvs(*m, 512, 512)) << check_uvs(*m, 512, 512).message();
  auto charts = read_image_linear(out + "/charts_0.png");
  ASSERT_TRUE(charts) << charts.message();
  EXPECT_EQ(charts->width, 512);
  EXPECT_EQ(charts->height, 512);
  EXPECT_FALSE(fs::exists(out + "/charts_1.png"));
  auto checker = read_image_linear(out + "/checker.png", 3);
  ASSERT_TRUE(checker) << checker.message();
  // The rendering shows the mesh: both checker tones appear, and not only the background.
  size_t light = 0, dark = 0;
  for (int y = 0; y < checker->height; ++y)
    for (int x = 0; x < checker->width; ++x) {
      const float v = checker->at(x, y, 0);
      light += v > 0.7f;
      dark += v < 0.1f;
    }
  EXPECT_GT(light, 2000u);
  EXPECT_GT(dark, 2000u);
}

TEST(AtlasCli, TexelSizeAndSeveralPages) {
  const std::string dir = test::scratch_dir();
  const std::string mesh = write_mesh(dir, "sphere.obj", test::sphere(3));
  const std::string out = dir + "/out", json = dir + "/figures.json";
  // A unit sphere (12.6 m^2) at 2 cm per texel needs ~31k chart texels: several 96^2 pages.
  const auto r = test::run_command(tool() + " atlas --mesh " + mesh + " --texel-size 0.02 --max-size 96 --padding 3 --json " +
                                   json + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = read_json(json);
  ASSERT_FALSE(j.is_discarded());
  const int pages = j["pages"].get<int>();
  EXPECT_GT(pages, 1);
  EXPECT_LE(j["width"].get<int>(), 96);
  EXPECT_LE(j["page_height"].get<int>(), 96);
  EXPECT_NEAR(j["texel_size"].get<double>(), 0.02, 1e-9);
  EXPECT_EQ(j["padding"].get<int>(), 3);
  EXPECT_EQ(j["overlapping_texels"].get<int>(), 0);
  EXPECT_EQ(j["flipped_triangles"].get<int>(), 0);
  for (int p = 0; p < pages; ++p) EXPECT_TRUE(fs::exists(out + "/charts_" + std::to_string(p) + ".png")) << p;
  EXPECT_FALSE(fs::exists(out + "/charts_" + std::to_string(pages) + ".png"));
  auto m = read_obj(out + "/atlas.obj");
  ASSERT_TRUE(m) << m.message();
  const Status uvs = check_uvs(*m, j["width"].get<int>(), j["page_height"].get<int>() * pages);
  EXPECT_TRUE(uvs) << uvs.message();
}

// The mesh files (common/test_util.h mesh_files) named `name`: the generated one, and the shared
// data's when present.
std::vector<std::string> mesh_files_named(const std::string& dir, const std::string& name) {
  std::vector<std::string> paths;
  for (const std::string& path : test::mesh_files(dir))
    if (fs::path(path).filename() == name) paths.push_back(path);
  return paths;
}

TEST(AtlasCli, OverlappingUvsAutoRegeneratesWithOneWarningKeepFails) {
  const std::string dir = test::scratch_dir();
  const std::vector<std::string> cubes = mesh_files_named(dir + "/meshes", "cube.obj");
  ASSERT_EQ(cubes.size(), test::shared_data().empty() ? 1u : 2u);
  for (size_t i = 0; i < cubes.size(); ++i) {
    const std::string& cube = cubes[i];
    SCOPED_TRACE(cube);
    const std::string out = dir + "/" + std::to_string(i);
    const auto r = test::run_command(tool() + " atlas --mesh " + cube + " --out " + out + "/auto");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("more than one triangle"), std::string::npos) << r.err;
    expect_clean_failure(test::run_command(tool() + " atlas --mesh " + cube + " --uv keep --out " + out + "/keep"),
                         "cannot keep the mesh's UVs", out + "/keep");
  }
}

TEST(AtlasCli, Pavilion) {
  // The generated pavilion.obj, and the shared gazebo.obj it stands in for when present.
  const std::string dir = test::scratch_dir();
  std::vector<std::string> meshes = mesh_files_named(dir + "/meshes", "pavilion.obj");
  const std::string data = test::shared_data();
  if (!data.empty()) meshes.push_back(data + "/meshes/gazebo.obj");
  for (const std::string& mesh : meshes) {
    SCOPED_TRACE(mesh);
    const std::string name = fs::path(mesh).stem().string();
    const auto r = test::run_command(tool() + " atlas --mesh " + mesh + " --json " + dir + "/" + name + ".json --out " +
                                     dir + "/" + name);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = read_json(dir + "/" + name + ".json");
    ASSERT_FALSE(j.is_discarded());
    EXPECT_EQ(j["overlapping_texels"].get<int>(), 0);
    EXPECT_EQ(j["flipped_triangles"].get<int>(), 0);
    EXPECT_EQ(j["width"].get<int>(), 1024);  // the default resolution
    std::printf("%s: %s\n", name.c_str(), r.out.c_str());
  }
}

TEST(AtlasCli, BadInputsFailCleanly) {
  const std::string dir = test::scratch_dir();
  const std::string good = write_mesh(dir, "good.obj", test::sphere(1));
  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.indices = {0, 1, 2};
  const std::string degenerate = write_mesh(dir, "degenerate.obj", flat);
  std::ofstream(dir + "/mesh.xyz") << "1 2 3\n";
  std::ofstream(dir + "/broken.ply") << "ply\n";
  const std::string out = dir + "/out", json = dir + "/out.json";
  struct Case {
    std::string name, args, needle;
  };
  const std::vector<Case> cases = {
      {"missing file", "--mesh " + dir + "/absent.obj", "no such file"},
      {"unknown format", "--mesh " + dir + "/mesh.xyz", "unknown mesh format"},
      {"broken ply", "--mesh " + dir + "/broken.ply", "not a valid PLY file"},
      {"nothing usable", "--mesh " + degenerate, "zero area"},
      {"both sizes", "--mesh " + good + " --texel-size 0.01 --resolution 256", "not both"},
      {"zero texel size", "--mesh " + good + " --texel-size 0", "--texel-size"},
      {"negative texel size", "--mesh " + good + " --texel-size -1", "--texel-size"},
      {"zero resolution", "--mesh " + good + " --resolution 0", "--resolution"},
      {"negative padding", "--mesh " + good + " --padding -1", "--padding"},
      {"zero max size", "--mesh " + good + " --max-size 0", "--max-size"},
      {"resolution over max size", "--mesh " + good + " --resolution 512 --max-size 256", "--max-size"},
      {"unknown uv policy", "--mesh " + good + " --uv sometimes", "--uv"},
      {"keep without uvs", "--mesh " + good + " --uv keep", "no texture coordinates"},
      {"chart larger than a page", "--mesh " + good + " --texel-size 0.0001 --max-size 64", "texel size"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    expect_clean_failure(test::run_command(tool() + " atlas " + c.args + " --json " + json + " --out " + out), c.needle,
                         out, json);
  }
}

}  // namespace
}  // namespace machtex
