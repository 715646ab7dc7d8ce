// `machtex bake` on large photo sets: photos read one at a time through the image cache
// (--cache-mb, --keep-split-mb), the free-space check before any photo is read (--keep-free),
// and their bad values: one line on stderr, a non-zero exit, no output.

#include <gtest/gtest.h>

#include <filesystem>

#include "bake/bake_fixture.h"
#include "common/test_util.h"
#include "geometry/obj_io.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using test::expect_clean_failure;

struct Capture {
  std::string dir, cameras, proxy;
};

Capture make_capture() {
  Capture f;
  f.dir = test::scratch_dir();
  std::vector<Camera> cams = test::plane_cameras(3, 120, 90);
  fs::create_directories(f.dir + "/photos");
  for (size_t i = 0; i < cams.size(); ++i) {
    Camera& c = cams[i];
    c.image = f.dir + "/photos/" + c.name + (i == 1 ? ".jpg" : ".png");
    EXPECT_TRUE(write_image_linear(c.image, test::photograph_plane(c, -1.f, 4.f, 3.f)));
  }
  f.cameras = f.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(f.cameras, cams));
  f.proxy = f.dir + "/proxy.obj";
  EXPECT_TRUE(write_obj(f.proxy, test::textured_plane(-1.f, 4.f, 3.f)));
  return f;
}

std::string bake(const Capture& f, const std::string& out) {
  return std::string(MACHTEX_TOOL) + " bake --proxy " + f.proxy + " --cameras " + f.cameras + " --out " + out;
}

TEST(BakeCommand, CacheAndKeptSplitPhotoSizesDoNotChangeTheAsset) {
  Capture f = make_capture();
  const std::string a = f.dir + "/a.mtex", b = f.dir + "/b.mtex", c = f.dir + "/c.mtex";
  auto r = test::run_command(bake(f, a));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_command(bake(f, b) + " --cache-mb 16 --keep-split-mb 0 --json " + f.dir + "/b.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_command(bake(f, c) + " --cache-mb 4096 --keep-split-mb 1 --keep-free 0.001");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto fa = read_file(a), fb = read_file(b), fc = read_file(c);
  ASSERT_TRUE(fa && fb && fc);
  EXPECT_EQ(*fa, *fb);
  EXPECT_EQ(*fa, *fc);
  auto json = read_text_file(f.dir + "/b.json");
  ASSERT_TRUE(json);
  EXPECT_NE(json->find("\"estimated_asset_bytes\""), std::string::npos);
}

TEST(BakeCommand, BadCacheSizesFailCleanly) {
  Capture f = make_capture();
  const std::string out = f.dir + "/out.mtex";
  for (const char* bad : {"0", "15", "-5", "abc", "12MB", "2000000", "''"})
    expect_clean_failure(test::run_command(bake(f, out) + " --cache-mb " + bad),
                         "--cache-mb must be a whole number of MiB from 16 to 1048576", out);
  for (const char* bad : {"-1", "x", "1.5"})
    expect_clean_failure(test::run_command(bake(f, out) + " --keep-split-mb " + bad),
                         "--keep-split-mb must be a whole number of MiB", out);
  for (const char* bad : {"-1", "lots", "nan", "inf"})
    expect_clean_failure(test::run_command(bake(f, out) + " --keep-free " + bad), "--keep-free must be a number of GB",
                         out);
}

// Not enough room for the asset (here: a terabyte to keep free): one line saying how much is
// needed and how much is free, before any photo is read, and nothing written.
TEST(BakeCommand, TooLittleFreeDiskFailsUpFront) {
  Capture f = make_capture();
  const std::string out = f.dir + "/out.mtex";
  auto r = test::run_command(bake(f, out) + " --keep-free 1000000 --json " + f.dir + "/report.json");
  expect_clean_failure(r, "machtex bake: needs about ", out, f.dir + "/report.json");
  EXPECT_NE(r.err.find("GB in " + f.dir + " (and 1000000 GB kept free), only "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" GB free"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("sampling"), std::string::npos) << "no photo was read";
}

}  // namespace
}  // namespace machtex
