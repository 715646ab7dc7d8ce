// `machtex split` through the command line: the five images and the summary on a good photo,
// and one clear line, a non-zero exit and no output for every bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/test_util.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

std::string tool() { return MACHTEX_TOOL; }

// A photo with a bright square on a dark gradient: strong edges and smooth areas.
std::string write_photo(const std::string& dir) {
  Image img(96, 64, 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 96; ++x) {
      const bool square = x >= 30 && x < 66 && y >= 16 && y < 48;
      img.set_rgb(x, y, square ? glm::vec3(0.8f, 0.7f, 0.5f) : glm::vec3(0.05f + 0.001f * x, 0.08f, 0.1f));
    }
  const std::string path = dir + "/photo.png";
  EXPECT_TRUE(write_image_linear(path, img));
  return path;
}

size_t line_count(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

bool folder_is_empty_or_absent(const std::string& dir) {
  std::error_code ec;
  return !fs::exists(dir, ec) || fs::is_empty(dir, ec);
}

TEST(SplitCli, WritesTheFigureImagesAndASummary) {
  const std::string dir = test::scratch_dir();
  const std::string photo = write_photo(dir);
  const std::string out = dir + "/out";
  const auto r = test::run_command(tool() + " split " + photo + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(line_count(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find("edges"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("region"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max |t_m|"), std::string::npos) << r.out;
  for (const char* name : {"t.png", "t_n.png", "t_m.png", "edges.png", "alpha.png"}) {
    auto img = read_image_linear(out + "/" + name);
    ASSERT_TRUE(img) << img.message();
    EXPECT_EQ(img->width, 96);
    EXPECT_EQ(img->height, 64);
  }
  // Only the five images, no temporaries.
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file();
  EXPECT_EQ(files, 5u);
  // t_m is mid-grey (zero) far from the square's edges and not near them; the edge map marks
  // the square's outline.
  auto t_m = read_image_linear(out + "/t_m.png", 3);
  auto edges = read_image_linear(out + "/edges.png", 1);
  ASSERT_TRUE(t_m && edges);
  const float grey = srgb_to_linear(128.f / 255.f);  // raw code 128 read back as sRGB
  EXPECT_NEAR(t_m->at(48, 32, 0), grey, 1e-3f);       // the square's centre: 16 px from its edges
  EXPECT_NEAR(t_m->at(2, 2, 1), grey, 1e-3f);
  EXPECT_GT(std::fabs(t_m->at(30, 32, 0) - grey), 0.05f);
  EXPECT_EQ(edges->at(48, 32), 0.f);
  EXPECT_GT(edges->at(29, 32) + edges->at(30, 32), 0.5f);
}

TEST(SplitCli, AcceptsParameters) {
  const std::string dir = test::scratch_dir();
  const std::string photo = write_photo(dir);
  auto r = test::run_command(tool() + " split " + photo + " --out " + dir + "/a --sigma-e 1 --threshold 0.02 "
                             "--sigma-g 3 --region 6 --feather 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/a/t_m.png"));
  r = test::run_command(tool() + " split " + photo + " --out " + dir + "/b --pixels-per-degree 40 --cutoff 4");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sigma_e 1.87"), std::string::npos) << r.out;
  // The old spelling of --edge-threshold still works, and says it is deprecated.
  r = test::run_command(tool() + " split " + photo + " --out " + dir + "/c --edge-threshold 0.02");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("deprecated"), std::string::npos) << r.err;
  const auto old = test::run_command(tool() + " split " + photo + " --out " + dir + "/d --threshold 0.02");
  EXPECT_EQ(old.exit_code, 0) << old.err;
  EXPECT_NE(old.err.find("--threshold is deprecated; use --edge-threshold"), std::string::npos) << old.err;
  auto a = read_image_linear(dir + "/c/t_m.png", 3), b = read_image_linear(dir + "/d/t_m.png", 3);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->pixels, b->pixels);
}

TEST(SplitCli, SplitsARealPhoto) {
  const std::string data = test::shared_data();
  const std::string real = data + "/dinoSparseRing/dinoSR0001.png";
  if (data.empty() || !fs::exists(real)) GTEST_SKIP() << "needs the shared data's dinoSparseRing photos";
  const std::string dir = test::scratch_dir();
  const auto r = test::run_command(tool() + " split " + real + " --out " + dir + "/dino");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/dino/t_n.png"));
  EXPECT_TRUE(fs::exists(dir + "/dino/t_m.png"));
}

void expect_clean_failure(const std::string& args, const std::string& out, const std::string& needle) {
  const auto r = test::run_command(tool() + " split " + args);
  EXPECT_NE(r.exit_code, 0) << args;
  EXPECT_EQ(line_count(r.err), 1u) << args << ": " << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  EXPECT_TRUE(folder_is_empty_or_absent(out)) << args;
  EXPECT_EQ(r.out, "") << args;
}

TEST(SplitCli, BadInputGivesOneLineAndNoOutput) {
  const std::string dir = test::scratch_dir();
  const std::string photo = write_photo(dir);
  const std::string out = dir + "/out";
  expect_clean_failure(dir + "/missing.png --out " + out, out, "missing.png: no such file");
  {
    std::ofstream(dir + "/garbage.png") << "this is not a PNG file\n";
  }
  expect_clean_failure(dir + "/garbage.png --out " + out, out, "garbage.png");
  expect_clean_failure(photo + " --out " + out + " --sigma-e 0", out, "--sigma-e: sigma_e");
  expect_clean_failure(photo + " --out " + out + " --edge-threshold nan", out, "--edge-threshold: edge_threshold");
  expect_clean_failure(photo + " --out " + out + " --region -3", out, "--region: region_radius");
  expect_clean_failure(photo + " --out " + out + " --pixels-per-degree 60", out, "--cutoff");
  expect_clean_failure(photo + " --out " + out + " --sigma-e abc", out, "sigma-e");
  expect_clean_failure(photo, out, "--out");
  // The output folder cannot be created: a file stands in its way.
  {
    std::ofstream(dir + "/blocker") << "x";
  }
  const auto r = test::run_command(tool() + " split " + photo + " --out " + dir + "/blocker/sub");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
}

}  // namespace
}  // namespace machtex
