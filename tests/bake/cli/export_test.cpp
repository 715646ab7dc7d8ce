// `machtex export`: the folder it writes (scene.glb, the player), --force, and every bad input:
// one stderr line, a non-zero exit, and nothing half-written left behind.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/test_util.h"
#include "runtime/asset.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/runtime_fixtures.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

std::string tool() { return std::string(MACHTEX_TOOL); }

// A small asset file in `dir`.
std::string write_fixture_asset(const std::string& dir) {
  test::PlaneAssetSpec spec;
  spec.width = 24;
  spec.height = 16;
  const std::string path = dir + "/plane.mtex";
  EXPECT_TRUE(write_asset(path, test::make_plane_asset(spec)));
  return path;
}

// Nothing but what was there before: no staging or set-aside folders beside `out`.
void expect_no_leftovers(const std::string& out) {
  const fs::path parent = fs::path(out).parent_path();
  for (const auto& e : fs::directory_iterator(parent)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".partial-"), std::string::npos) << name;
    EXPECT_EQ(name.find(".old-"), std::string::npos) << name;
  }
}

TEST(ExportCommand, WritesTheGlbAndThePlayer) {
  const std::string dir = test::scratch_dir();
  const std::string asset = write_fixture_asset(dir);
  const std::string out = dir + "/web";
  auto r = test::run_command(tool() + " export " + asset + " --out " + out + " --json " + dir + "/export.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("scene.glb"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out + "/scene.glb"));
  EXPECT_TRUE(fs::exists(out + "/index.html"));
  auto glb = read_file(out + "/scene.glb");
  ASSERT_TRUE(glb);
  ASSERT_GT(glb->size(), 20u);
  EXPECT_EQ(std::memcmp(glb->data(), "glTF", 4), 0);
  auto json = read_text_file(dir + "/export.json");
  ASSERT_TRUE(json);
  EXPECT_NE(json->find("\"glb_bytes\""), std::string::npos);
  expect_no_leftovers(out);
  // The same export again is the same file, byte for byte.
  auto again = test::run_command(tool() + " export " + asset + " --out " + dir + "/web2");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(*read_file(dir + "/web2/scene.glb"), *glb);
}

TEST(ExportCommand, ForceReplacesAFolderAndAnEmptyOneIsUsed) {
  const std::string dir = test::scratch_dir();
  const std::string asset = write_fixture_asset(dir);
  const std::string out = dir + "/web";
  fs::create_directories(out);
  ASSERT_EQ(test::run_command(tool() + " export " + asset + " --out " + out).exit_code, 0) << "an empty folder is fine";
  std::ofstream(out + "/stale.txt") << "old";
  auto refused = test::run_command(tool() + " export " + asset + " --out " + out);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("not empty"), std::string::npos) << refused.err;
  EXPECT_TRUE(fs::exists(out + "/stale.txt")) << "a refused export leaves the folder alone";
  auto forced = test::run_command(tool() + " export " + asset + " --out " + out + " --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_FALSE(fs::exists(out + "/stale.txt")) << "--force replaces the contents";
  EXPECT_TRUE(fs::exists(out + "/scene.glb"));
  expect_no_leftovers(out);
}

TEST(ExportCommand, BadInputGivesOneLineAndWritesNothing) {
  const std::string dir = test::scratch_dir();
  const std::string asset = write_fixture_asset(dir);
  const std::string out = dir + "/web";
  const std::string exp = tool() + " export ";
  auto bytes = *read_file(asset);

  // A corrupt asset (a flipped byte inside a chunk) and a newer format version.
  std::vector<uint8_t> corrupt = bytes;
  corrupt[corrupt.size() - 40] ^= 0xff;
  ASSERT_TRUE(write_file_atomically(dir + "/corrupt.mtex", corrupt.data(), corrupt.size()));
  test::expect_clean_failure(test::run_command(exp + dir + "/corrupt.mtex --out " + out), "corrupt.mtex", out);
  std::vector<uint8_t> newer = bytes;
  const uint32_t version = kAssetFormatVersion + 1;
  std::memcpy(&newer[8], &version, 4);
  const uint32_t crc = crc32(newer.data(), 60);
  std::memcpy(&newer[60], &crc, 4);
  ASSERT_TRUE(write_file_atomically(dir + "/newer.mtex", newer.data(), newer.size()));
  test::expect_clean_failure(test::run_command(exp + dir + "/newer.mtex --out " + out), "newer", out);
  test::expect_clean_failure(test::run_command(exp + dir + "/missing.mtex --out " + out), "missing.mtex", out);

  // An output that is a file, bad flags, and not enough disk.
  std::ofstream(dir + "/file") << "x";
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + dir + "/file"), "not a folder", out);
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + out + " --k 9"), "at most 8", out);
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + out + " --mode blurry"), "--mode", out);
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + out + " --png-level 11"), "--png-level", out);
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + out + " --rows-per-page 0"), "--rows-per-page",
                             out);
  test::expect_clean_failure(test::run_command(exp + asset + " --out " + out + " --keep-free 1e9"), "free", out);
  expect_no_leftovers(out);
}

// Volume assets (ASSET_FORMAT.md "Volume assets"): `machtex info` describes them, `render` and
// `machtex-play` play them (a seam strategy too), `export` writes them drawn on a mesh of one's
// own (this one has none: without --mesh it is refused with one line, a non-zero exit and nothing
// written), and --mesh on an atlas asset is refused.
TEST(VolumeAssetTools, InfoDescribesOneExportDrawsItOnAMesh) {
  const std::string dir = test::scratch_dir();
  const std::string asset = dir + "/volume.mtex";
  ASSERT_TRUE(write_asset(asset, test::volume_asset(test::sphere_shell(5.f, glm::vec3(0.f)))));
  ASSERT_TRUE(write_camera_json(dir + "/cameras.json", test::arc_cameras(2)));
  auto info = test::run_command(tool() + " info " + asset + " --json " + dir + "/info.json");
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("volume: "), std::string::npos) << info.out;
  EXPECT_NE(read_file(dir + "/info.json")->size(), 0u);
  // The sphere's octahedron (volume_asset's grid: voxel (0, 0, 0) at (-1, -2, 0.5), 1 cm voxels).
  std::ofstream(dir + "/octahedron.obj") << "v -0.95 -2 0.5\nv -1.05 -2 0.5\nv -1 -1.95 0.5\nv -1 -2.05 0.5\n"
                                            "v -1 -2 0.55\nv -1 -2 0.45\n"
                                            "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
  const std::string exp = tool() + " export " + asset + " --out " + dir + "/web";
  test::expect_clean_failure(test::run_command(exp), "no mesh to draw; give one (--mesh)", dir + "/web");
  test::expect_clean_failure(test::run_command(exp + " --mesh " + dir + "/missing.obj"), "missing.obj", dir + "/web");
  test::expect_clean_failure(test::run_command(exp + " --mesh " + dir + "/octahedron.obj --volume-reach -1"),
                             "--volume-reach", dir + "/web");
  test::expect_clean_failure(test::run_command(exp + " --mesh " + dir + "/octahedron.obj --volume-reach 9"),
                             "--volume-reach must be at most 8 voxel sizes for the browser player, not 9", dir + "/web");
  const auto exported = test::run_command(exp + " --mesh " + dir + "/octahedron.obj");
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/web/scene.glb"));
  test::expect_clean_failure(
      test::run_command(tool() + " export " + write_fixture_asset(dir) + " --out " + dir + "/web2 --mesh " + dir + "/octahedron.obj"),
      "--mesh plays volume assets only", dir + "/web2");
  // The seam strategies play over the voxels' neighbours.
  const auto played = test::run_command(std::string(MACHTEX_PLAYER) + " " + asset + " --cameras " + dir +
                                        "/cameras.json --mode fdi --seams smooth --out " + dir + "/play");
  EXPECT_EQ(played.exit_code, 0) << played.err;
}

}  // namespace
}  // namespace machtex
