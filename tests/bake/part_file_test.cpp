// Part files (bake/part_file.h): what is written reads back exactly, and every truncation,
// flipped byte or foreign file is an error naming the path, never a crash or a wrong read.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include "bake/part_file.h"
#include "common/test_util.h"
#include "runtime/file_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

std::vector<uint8_t> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void put_bytes(const std::string& path, const std::vector<uint8_t>& bytes, size_t count) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(count));
}

// A part with a whole chunk, a chunk written in pieces and an empty one.
std::string write_sample_part(const std::string& dir, std::vector<float>* floats, std::vector<uint32_t>* words) {
  floats->resize(1000);
  std::iota(floats->begin(), floats->end(), 0.5f);
  words->resize(333);
  for (size_t i = 0; i < words->size(); ++i) (*words)[i] = uint32_t(i * 2654435761u);
  const std::string path = dir + "/sample.part";
  auto writer = PartWriter::create(path);
  EXPECT_TRUE(writer) << writer.message();
  EXPECT_TRUE(writer->add_chunk("floats", *floats));
  EXPECT_TRUE(writer->begin_chunk("words"));
  EXPECT_TRUE(writer->append(words->data(), 100 * sizeof(uint32_t)));
  EXPECT_TRUE(writer->append(words->data() + 100, (words->size() - 100) * sizeof(uint32_t)));
  EXPECT_TRUE(writer->end_chunk());
  EXPECT_TRUE(writer->add_chunk("empty", nullptr, 0));
  uint64_t file_bytes = 0;
  Status s = writer->finish(R"({"kind": "test", "note": "a sample"})", &file_bytes);
  EXPECT_TRUE(s) << s.message();
  EXPECT_EQ(file_bytes, fs::file_size(path));
  return path;
}

TEST(PartFile, WhatIsWrittenReadsBackExactly) {
  const std::string dir = test::scratch_dir();
  std::vector<float> floats;
  std::vector<uint32_t> words;
  const std::string path = write_sample_part(dir, &floats, &words);
  auto part = read_part(path);
  ASSERT_TRUE(part) << part.message();
  ASSERT_EQ(part->chunks.size(), 3u);
  for (const PartChunk& c : part->chunks) EXPECT_EQ(c.offset % 64, 0u) << c.name;
  EXPECT_NE(part->header.find("\"note\""), std::string::npos);
  std::vector<float> f;
  std::vector<uint32_t> w;
  std::vector<uint8_t> e;
  ASSERT_TRUE(read_chunk(*part, "floats", &f));
  ASSERT_TRUE(read_chunk(*part, "words", &w));
  ASSERT_TRUE(read_chunk(*part, "empty", &e));
  EXPECT_EQ(f, floats);
  EXPECT_EQ(w, words);
  EXPECT_TRUE(e.empty());
  Status missing = read_chunk(*part, "nothing", &e);
  EXPECT_FALSE(missing);
  EXPECT_NE(missing.message().find("no chunk 'nothing'"), std::string::npos) << missing.message();
  // 1000 floats are not a whole number of 3-float records.
  struct Three {
    float v[3];
  };
  std::vector<Three> threes;
  Status odd = read_chunk(*part, "floats", &threes);
  EXPECT_FALSE(odd);
  EXPECT_NE(odd.message().find("not a whole number of records"), std::string::npos) << odd.message();
  // Nothing else is left in the folder: the temporary was renamed into place.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(PartFile, EveryTruncationIsAnErrorNamingThePath) {
  const std::string dir = test::scratch_dir();
  std::vector<float> floats;
  std::vector<uint32_t> words;
  const std::vector<uint8_t> whole = bytes_of(write_sample_part(dir, &floats, &words));
  const std::string cut = dir + "/cut.part";
  for (size_t n = 0; n < whole.size(); n += (n < 64 || n + 64 > whole.size()) ? 1 : 61) {
    put_bytes(cut, whole, n);
    auto part = read_part(cut);
    ASSERT_FALSE(part) << "read " << n << " of " << whole.size() << " bytes as a whole part";
    EXPECT_EQ(part.message().rfind(cut + ": ", 0), 0u) << part.message();
    EXPECT_EQ(part.message().find('\n'), std::string::npos) << part.message();
  }
}

TEST(PartFile, EveryFlippedByteIsCaughtBeforeItIsUsed) {
  const std::string dir = test::scratch_dir();
  std::vector<float> floats;
  std::vector<uint32_t> words;
  const std::vector<uint8_t> whole = bytes_of(write_sample_part(dir, &floats, &words));
  const std::string bad = dir + "/bad.part";
  size_t caught_at_header = 0, caught_at_chunk = 0, padding = 0;
  for (size_t i = 0; i < whole.size(); i += (i < 16 || i + 700 > whole.size()) ? 1 : 13) {
    std::vector<uint8_t> flipped = whole;
    flipped[i] ^= 0x5a;
    put_bytes(bad, flipped, flipped.size());
    auto part = read_part(bad);
    if (!part) {
      EXPECT_EQ(part.message().rfind(bad + ": ", 0), 0u) << part.message();
      ++caught_at_header;
      continue;
    }
    // The header survived: the flip is in a chunk (its CRC catches it) or in zero padding.
    bool all_read = true;
    std::vector<uint8_t> data;
    for (const PartChunk& c : part->chunks) {
      Status s = read_chunk(*part, c.name, &data);
      if (!s) {
        EXPECT_NE(s.message().find("checksum mismatch"), std::string::npos) << s.message();
        all_read = false;
      }
    }
    if (all_read) {
      EXPECT_EQ(whole[i], 0) << "byte " << i << " flipped and nothing noticed";
      ++padding;
    } else {
      ++caught_at_chunk;
    }
  }
  EXPECT_GT(caught_at_header, 0u);
  EXPECT_GT(caught_at_chunk, 0u);
}

TEST(PartFile, ForeignFilesAreNotParts) {
  const std::string dir = test::scratch_dir();
  const std::string text = dir + "/notes.txt";
  ASSERT_TRUE(write_file_atomically(text, std::string(200, 'x')));
  auto part = read_part(text);
  ASSERT_FALSE(part);
  EXPECT_NE(part.message().find("not a machtex part file"), std::string::npos) << part.message();
  auto none = read_part(dir + "/absent.part");
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("no such file"), std::string::npos) << none.message();
}

TEST(PartFile, AWriterNotFinishedLeavesNothing) {
  const std::string dir = test::scratch_dir();
  {
    auto writer = PartWriter::create(dir + "/unfinished.part");
    ASSERT_TRUE(writer);
    std::vector<float> v(4096, 1.f);
    ASSERT_TRUE(writer->add_chunk("v", v));
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 0);
  auto nowhere = PartWriter::create(dir + "/no/such/folder/x.part");
  ASSERT_FALSE(nowhere);
  EXPECT_NE(nowhere.message().find(dir + "/no/such/folder/x.part"), std::string::npos) << nowhere.message();
}

}  // namespace
}  // namespace machtex
