// The standard-library file helpers: path pieces and atomic writes.

#include <gtest/gtest.h>

#include <filesystem>

#include "common/test_util.h"
#include "runtime/file_util.h"

namespace machtex {
namespace {

TEST(FileUtil, PathPieces) {
  EXPECT_EQ(lower_extension("a/b/Mesh.PLY"), ".ply");
  EXPECT_EQ(lower_extension("photo.tar.GZ"), ".gz");
  EXPECT_EQ(lower_extension("folder.d/noext"), "");
  EXPECT_EQ(lower_extension(""), "");
  EXPECT_EQ(parent_path("a/b/c.json"), "a/b");
  EXPECT_EQ(parent_path("c.json"), ".");
  EXPECT_EQ(join_path("a/b", "../c.png"), "a/c.png");
  EXPECT_EQ(join_path("a/b", "/abs/c.png"), "/abs/c.png");
}

TEST(FileUtil, AtomicWriteLeavesOnlyTheTarget) {
  const std::string dir = test::scratch_dir();
  const std::string path = dir + "/out.txt";
  ASSERT_TRUE(write_file_atomically(path, std::string("first")));
  ASSERT_TRUE(write_file_atomically(path, std::string("second")));
  auto text = read_text_file(path);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text, "second");
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u) << "no temporary left behind";
  EXPECT_FALSE(read_text_file(dir + "/missing.txt"));
}

}  // namespace
}  // namespace machtex
