// Sharded bakes on one machine (bake/sharded.h): `machtex bake --shard I/N` and `machtex merge`
// give the unsharded bake's bytes for any N and any order of parts; the commands of
// `machtex cluster slurm --emit-commands`, run by bash, do too; steps whose outputs are current are
// skipped; merge refuses parts of other bakes and missing or duplicated shards with one line
// naming the part; every bad argument is one clear line. Slurm itself: tests/cluster/.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "bake/part_file.h"
#include "bake/sharded.h"
#include "runtime/asset.h"
#include "common/facade_capture.h"
#include "common/test_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using test::expect_clean_failure;
using test::line_count;
using test::run_command;

const std::string kTool = MACHTEX_TOOL;

bool same_bytes(const std::string& a, const std::string& b) {
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  if (!fa || !fb) return false;
  return std::vector<char>(std::istreambuf_iterator<char>(fa), {}) ==
         std::vector<char>(std::istreambuf_iterator<char>(fb), {});
}

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The built-in façade (common/facade_capture.h) and its local bakes as the references.
class ShardedBake : public ::testing::Test {
 protected:
  static std::string dir_, proxy_, cameras_, local_, local_off_;

  static void SetUpTestSuite() {
    const test::FacadeCapture f =
        test::facade_capture(kTool, (fs::path(MACHTEX_BINARY_DIR) / "test-scratch" / "facade-capture").string());
    dir_ = f.dir;
    proxy_ = f.proxy;
    cameras_ = f.cameras;
    local_ = f.local;
    local_off_ = f.local_off;
  }
  static std::string bake_args() { return "--proxy " + proxy_ + " --cameras " + cameras_; }
  static std::string shard_cmd(const std::string& shard, const std::string& extra, const std::string& out) {
    return kTool + " bake " + bake_args() + " --shard " + shard + " " + extra + " --out " + out;
  }
  // The N samples parts of an --exposure off bake, dir/s1.part .. dir/sN.part.
  static void exposure_off_shards(const std::string& dir, int n, std::vector<std::string>* parts) {
    for (int i = 1; i <= n; ++i) {
      parts->push_back(dir + "/s" + std::to_string(i) + ".part");
      auto r = run_command(shard_cmd(std::to_string(i) + "/" + std::to_string(n), "--exposure off", parts->back()));
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
  }
  // The emitted commands of an N-shard bake of `out`, run by bash.
  static test::CommandResult emit_and_run(uint32_t shards, const std::string& out, const std::string& extra = "",
                                          const std::string& args = bake_args()) {
    const std::string script = out + ".sh";
    auto r = run_command(kTool + " cluster slurm --shards " + std::to_string(shards) + " --emit-commands " + script +
                         " " + extra + " -- " + args + " --out " + out);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("wrote 5 steps"), std::string::npos) << r.out;
    return run_command("bash " + script);
  }
  // 1 and 3 shards of the bake with `extra` arguments, run by bash, give `local`'s bytes.
  static void expect_shards_give(const std::string& dir, const std::string& name, const std::string& extra,
                                 const std::string& local) {
    for (uint32_t n : {1u, 3u}) {
      const std::string out = dir + "/" + name + std::to_string(n) + ".mtex";
      auto r = emit_and_run(n, out, "", bake_args() + " " + extra);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_TRUE(same_bytes(out, local)) << n << " shards: " << out << " differs from " << local;
    }
  }
};
std::string ShardedBake::dir_, ShardedBake::proxy_, ShardedBake::cameras_, ShardedBake::local_,
    ShardedBake::local_off_;

TEST_F(ShardedBake, EmittedCommandsRunByBashGiveTheUnshardedBytesForAnyShardCount) {
  const std::string dir = test::scratch_dir();
  for (uint32_t n : {1u, 2u, 8u}) {
    const std::string out = dir + "/n" + std::to_string(n) + ".mtex";
    auto r = emit_and_run(n, out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(same_bytes(out, local_)) << n << " shards: " << out << " differs from the local bake";
    // The parts are removed after the merge; its record stays.
    const fs::path parts = dir + "/n" + std::to_string(n) + ".parts";
    for (const auto& e : fs::directory_iterator(parts))
      EXPECT_EQ(e.path().extension(), ".json") << e.path() << " left behind";
  }
}

TEST_F(ShardedBake, TheStepListsRunLineByLineAnywhereGiveTheSameBytes) {
  const std::string dir = test::scratch_dir();
  const std::string out = dir + "/lists.mtex", script = dir + "/lists.sh";
  auto r = run_command(kTool + " cluster slurm --shards 3 --emit-commands " + script + " -- " + bake_args() +
                       " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> lists;
  for (const auto& e : fs::directory_iterator(script + ".steps")) lists.push_back(e.path().string());
  std::sort(lists.begin(), lists.end());
  ASSERT_EQ(lists.size(), 5u);
  EXPECT_NE(lists[1].find("2-exposure.txt"), std::string::npos);
  const size_t expected_lines[] = {1, 3, 1, 3, 1};
  for (size_t k = 0; k < lists.size(); ++k) {
    std::ifstream in(lists[k]);
    size_t lines = 0;
    // As a farm runs them: each line alone, from another folder, the lines of a step in any order.
    std::vector<std::string> commands;
    for (std::string line; std::getline(in, line);) commands.push_back(line);
    std::reverse(commands.begin(), commands.end());
    for (const std::string& line : commands) {
      ++lines;
      std::ofstream(dir + "/line.sh") << line << "\n";
      auto run = run_command("cd / && bash " + dir + "/line.sh");
      ASSERT_EQ(run.exit_code, 0) << line << ": " << run.err;
    }
    EXPECT_EQ(lines, expected_lines[k]) << lists[k];
  }
  EXPECT_TRUE(same_bytes(out, local_));
}

TEST_F(ShardedBake, VolumeBakesShardedGiveTheUnshardedBytes) {
  // --texture-space volume: the atlas part carries the voxel grid and index in its frame, the
  // shards sample the voxels, the merge writes the volume asset: the unsharded bake's bytes.
  const std::string dir = test::scratch_dir();
  const std::string local = dir + "/local-volume.mtex";
  auto r = run_command(kTool + " bake " + bake_args() + " --texture-space volume --out " + local);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto asset = Asset::read(local);
  ASSERT_TRUE(asset) << asset.message();
  ASSERT_TRUE(asset->view().is_volume());
  expect_shards_give(dir, "volume", "--texture-space volume", local);
}

TEST_F(ShardedBake, WithReliefTheMergedAssetIsTheLocalBakesBytes) {
  // The atlas step estimates the heights from every photo; the shards sample on the displaced
  // surface; the merge carries the heights: the unsharded relief bake's bytes.
  const std::string dir = test::scratch_dir();
  const std::string local = dir + "/local-relief.mtex";
  auto r = run_command(kTool + " bake " + bake_args() + " --relief auto --out " + local);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto asset = Asset::read(local);
  ASSERT_TRUE(asset) << asset.message();
  ASSERT_TRUE(asset->view().has_relief()) << "the self-check kept no heights: nothing to compare";
  expect_shards_give(dir, "relief", "--relief auto", local);
  // A shard step without an atlas part estimates the heights itself: the same samples.
  std::vector<std::string> parts;
  for (int i = 1; i <= 2; ++i) {
    parts.push_back(dir + "/own" + std::to_string(i) + ".part");
    r = run_command(shard_cmd(std::to_string(i) + "/2", "--relief auto --exposure off", parts.back()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const std::string off_local = dir + "/local-relief-off.mtex", merged = dir + "/own.mtex";
  ASSERT_EQ(run_command(kTool + " bake " + bake_args() + " --relief auto --exposure off --out " + off_local).exit_code, 0);
  r = run_command(kTool + " merge " + parts[1] + " " + parts[0] + " --out " + merged);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(same_bytes(merged, off_local));
  // An atlas part made without relief is refused by a relief shard, with one line.
  const std::string plain_atlas = dir + "/plain-atlas.part";
  ASSERT_EQ(run_command(kTool + " bake " + bake_args() + " --atlas-only --out " + plain_atlas).exit_code, 0);
  expect_clean_failure(run_command(shard_cmd("1/2", "--relief auto --exposure off --atlas " + plain_atlas,
                                             dir + "/refused.part")),
                       "different bake", dir + "/refused.part");
}

TEST_F(ShardedBake, ExposureOffIsTheShardsThenMergeInAnyOrder) {
  const std::string dir = test::scratch_dir();
  std::vector<std::string> parts;
  ASSERT_NO_FATAL_FAILURE(exposure_off_shards(dir, 3, &parts));
  std::vector<std::string> order = {parts[2], parts[0], parts[1]};
  for (int k = 0; k < 2; ++k) {
    const std::string out = dir + "/merged" + std::to_string(k) + ".mtex";
    std::string cmd = kTool + " merge";
    for (const std::string& p : order) cmd += " " + p;
    auto r = run_command(cmd + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(same_bytes(out, local_off_)) << out;
    std::reverse(order.begin(), order.end());
  }
}

// The merge streams the samples block by block: any block size gives the same bytes, down to one
// word of texels per block.
TEST_F(ShardedBake, TheStreamedMergeGivesTheSameBytesForAnyBlockSize) {
  const std::string dir = test::scratch_dir();
  std::vector<std::string> parts;
  ASSERT_NO_FATAL_FAILURE(exposure_off_shards(dir, 3, &parts));
  for (uint64_t block : {uint64_t(1), uint64_t(777), uint64_t(1) << 40}) {
    const std::string out = dir + "/merged-" + std::to_string(block) + ".mtex";
    MergeOptions options;
    options.block_samples = block;
    MergeReport rep;
    const Status s = merge_samples_parts(parts, out, options, &rep);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_TRUE(same_bytes(out, local_off_)) << "block of " << block << " samples";
    EXPECT_GT(rep.samples, 0u);
    EXPECT_EQ(rep.file_bytes, fs::file_size(out));
  }
}

// A part whose samples or visibility bits were damaged after it was written (its chunk CRCs no
// longer match) fails the merge with one line naming the part and the chunk, and leaves no asset.
TEST_F(ShardedBake, TheMergeRefusesDamagedSamplesAndLeavesNoAsset) {
  const std::string dir = test::scratch_dir();
  std::vector<std::string> parts;
  ASSERT_NO_FATAL_FAILURE(exposure_off_shards(dir, 2, &parts));
  auto part = read_part(parts[1]);
  ASSERT_TRUE(part) << part.message();
  const PartChunk* samples = nullptr;
  const PartChunk* seen = nullptr;
  for (const PartChunk& c : part->chunks) {
    if (!samples && c.name.size() > 8 && c.name.substr(c.name.size() - 8) == ".samples" && c.bytes > 16) samples = &c;
    if (!seen && c.name.size() > 5 && c.name.substr(c.name.size() - 5) == ".seen" && c.bytes > 0) seen = &c;
  }
  ASSERT_TRUE(samples && seen);
  const std::string out = dir + "/merged.mtex";
  auto damaged = [&](const PartChunk& chunk, uint64_t at) {
    const std::string copy = dir + "/damaged-" + chunk.name + ".part";
    fs::copy_file(parts[1], copy, fs::copy_options::overwrite_existing);
    std::fstream f(copy, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(std::streamoff(chunk.offset + at));
    char byte = 0;
    f.read(&byte, 1);
    byte = char(byte ^ 0x10);  // a weight bit of a sample, or a visibility bit that stays within the atlas
    f.seekp(std::streamoff(chunk.offset + at));
    f.write(&byte, 1);
    return copy;
  };
  const std::string bad_samples = damaged(*samples, 7);
  expect_clean_failure(run_command(kTool + " merge " + parts[0] + " " + bad_samples + " --out " + out),
                       bad_samples + ": chunk '" + samples->name + "' checksum mismatch (corrupt)", out);
  const std::string bad_seen = damaged(*seen, 0);
  expect_clean_failure(run_command(kTool + " merge " + parts[0] + " " + bad_seen + " --out " + out),
                       bad_seen + ": chunk '" + seen->name + "' checksum mismatch (corrupt)", out);
}

TEST_F(ShardedBake, ShardsAreBalancedContiguousRangesCoveringEveryPhotoOnce) {
  const std::string dir = test::scratch_dir();
  size_t next = 0;
  for (int i = 1; i <= 3; ++i) {
    const std::string json = dir + "/s" + std::to_string(i) + ".json";
    auto r = run_command(shard_cmd(std::to_string(i) + "/3", "--exposure off --json " + json,
                                   dir + "/s" + std::to_string(i) + ".part"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream in(json);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string range = "\"cameras\": [\n    " + std::to_string(next) + ",\n    ";
    ASSERT_NE(text.find(range), std::string::npos) << text;
    const size_t end = std::stoul(text.substr(text.find(range) + range.size()));
    EXPECT_GE(end - next, 2u);  // 8 equal photos in 3 shards: 2 or 3 each
    EXPECT_LE(end - next, 3u);
    next = end;
  }
  EXPECT_EQ(next, 8u);
}

TEST_F(ShardedBake, ARerunSkipsWhatIsCurrentAndRemakesWhatAChangedPhotoFeeds) {
  const std::string dir = test::scratch_dir();
  // A copy of the capture, since a photo is touched.
  const std::string copy = dir + "/facade";
  fs::copy(fs::path(cameras_).parent_path(), copy, fs::copy_options::recursive);
  const std::string args = "--proxy " + copy + "/proxy.obj --cameras " + copy + "/cameras.json";
  const std::string out = dir + "/kept.mtex", first_asset = dir + "/first.mtex";
  auto first = emit_and_run(3, out, "--keep-parts", args);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  fs::copy_file(out, first_asset);
  // Everything current: every step says so.
  auto again = run_command("bash " + out + ".sh");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(count_of(again.out, "is up to date"), 1u + 3u + 1u + 3u + 1u) << again.out;
  // A photo of shard 2 (photos 3-5) touched (same pixels, newer time): its exposure part, the
  // gains and then every samples part (they read the gains) and the merge are remade; the atlas
  // and the other exposure parts are not.
  const fs::path photo = copy + "/photos/photo_05.png";
  fs::last_write_time(photo, fs::last_write_time(photo) + std::chrono::seconds(2));
  auto third = run_command("bash " + out + ".sh");
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_EQ(count_of(third.out, "is up to date"), 1u + 2u) << third.out;
  EXPECT_NE(third.out.find("shard 2/3 (cameras 3-5 of 8): exposure statistics"), std::string::npos) << third.out;
  EXPECT_TRUE(same_bytes(out, first_asset));
}

TEST_F(ShardedBake, MergeRefusesPartsOfOtherBakesAndMissingOrDuplicatedShards) {
  const std::string dir = test::scratch_dir();
  std::vector<std::string> p;
  for (int i = 1; i <= 3; ++i) {
    p.push_back(dir + "/s" + std::to_string(i) + ".part");
    ASSERT_EQ(run_command(shard_cmd(std::to_string(i) + "/3", "--exposure off", p.back())).exit_code, 0);
  }
  const std::string other = dir + "/other-2.part", two_of_four = dir + "/two-of-four.part";
  ASSERT_EQ(run_command(shard_cmd("2/3", "--exposure off --ray-offset 0.0123", other)).exit_code, 0);
  ASSERT_EQ(run_command(shard_cmd("2/4", "--exposure off", two_of_four)).exit_code, 0);
  const std::string out = dir + "/merged.mtex";
  auto merge = [&](const std::vector<std::string>& parts) {
    std::string cmd = kTool + " merge";
    for (const std::string& part : parts) cmd += " " + part;
    return run_command(cmd + " --out " + out);
  };
  expect_clean_failure(merge({p[0], p[2]}), "shard 2/3 is missing", out);
  expect_clean_failure(merge({p[0], p[1], p[1], p[2]}), p[1] + " duplicates shard 2/3", out);
  expect_clean_failure(merge({p[0], other, p[2]}), other + " is from a different bake than " + p[0], out);
  expect_clean_failure(merge({p[0], two_of_four, p[2]}), two_of_four + " is shard 2/4", out);
  // A truncated part and a file that is not a part.
  const std::string cut = dir + "/cut.part";
  fs::copy_file(p[1], cut);
  fs::resize_file(cut, fs::file_size(cut) - 100);
  expect_clean_failure(merge({p[0], cut, p[2]}), cut + ": not a machtex part file", out);
  const std::string text = dir + "/notes.part";
  std::ofstream(text) << "not a part\n";
  expect_clean_failure(merge({text, p[1], p[2]}), text + ": not a machtex part file", out);
  // And the good set merges.
  auto ok = merge(p);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(same_bytes(out, local_off_));
}

// Parts whose chunks and header are intact (their CRCs match) but whose header says impossible
// things: refused with one line naming the part, never a crash or a huge allocation.
TEST_F(ShardedBake, MergeRefusesPartsWithImpossibleHeaders) {
  const std::string dir = test::scratch_dir();
  const std::string out = dir + "/merged.mtex";
  auto craft = [&](const std::string& name, const std::string& origin) {
    const std::string path = dir + "/" + name;
    auto w = PartWriter::create(path);
    EXPECT_TRUE(w);
    EXPECT_TRUE(w->finish("{\"origin\": " + origin + ", \"content\": {}}"));
    return path;
  };
  const std::string head = R"({"kind": "samples", "machtex": ")" + std::string(machtex_version()) + R"(", "bake": {"key": "k"}, )";
  for (const auto& [name, origin, why] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"huge.part", head + R"("shard": [1, 4000000000]})", "not a machtex part file (shard 1/4000000000)"},
           {"zero.part", head + R"("shard": [0, 3]})", "not a machtex part file (shard 0/3)"},
           {"past.part", head + R"("shard": [4, 3]})", "not a machtex part file (shard 4/3)"},
           {"nobake.part", R"({"kind": "samples", "machtex": ")" + std::string(machtex_version()) +
                               R"(", "bake": 7, "shard": [1, 1]})", "not a machtex part file (no origin)"},
           {"old.part", R"({"kind": "samples", "machtex": "0.0.1", "bake": {}, "shard": [1, 1]})",
            "made by machtex 0.0.1"}}) {
    const std::string part = craft(name, origin);
    expect_clean_failure(run_command(kTool + " merge " + part + " --out " + out), part + ": " + why, out);
  }
  // A whole header with no samples behind it.
  const std::string empty = craft("empty.part", head + R"("shard": [1, 1], "parts": []})");
  expect_clean_failure(run_command(kTool + " merge " + empty + " --out " + out), empty + ": no chunk 'frame'", out);
}

TEST_F(ShardedBake, AMissingPhotoFailsItsShardAlone) {
  const std::string dir = test::scratch_dir();
  // A copy of the capture whose photo_03 (shard 2 of 3 holds photos 3-5) is gone.
  const std::string copy = dir + "/facade";
  fs::copy(fs::path(cameras_).parent_path(), copy, fs::copy_options::recursive);
  fs::remove(copy + "/photos/photo_03.png");
  auto shard = [&](const std::string& s, const std::string& out) {
    return run_command(kTool + " bake --proxy " + copy + "/proxy.obj --cameras " + copy +
                       "/cameras.json --exposure off --shard " + s + " --out " + out);
  };
  EXPECT_EQ(shard("1/3", dir + "/s1.part").exit_code, 0);
  expect_clean_failure(shard("2/3", dir + "/s2.part"), "photo_03.png: no such file (camera 'photo_03')", dir + "/s2.part");
  EXPECT_EQ(shard("3/3", dir + "/s3.part").exit_code, 0);
}

TEST_F(ShardedBake, BadArgumentsAreOneClearLine) {
  const std::string dir = test::scratch_dir();
  const std::string out = dir + "/x.part";
  for (const char* bad : {"0/3", "4/3", "2", "a/b", "1/0", "-1/3"})
    expect_clean_failure(run_command(shard_cmd(bad, "--exposure off", out)), "--shard: a shard is I/N", out);
  expect_clean_failure(run_command(shard_cmd("9/9", "--exposure off", out)), "9 shards but only 8 photos", out);
  expect_clean_failure(run_command(shard_cmd("1/2", "--exposure off --exposure-stats", out)),
                       "--exposure-stats is the first pass of exposure equalisation", out);
  expect_clean_failure(run_command(shard_cmd("1/2", "", out)), "--shard with --exposure auto takes two passes", out);
  expect_clean_failure(run_command(shard_cmd("1/2", "--exposure-gains " + dir + "/absent.part", out)),
                       dir + "/absent.part", out);
  expect_clean_failure(run_command(kTool + " bake " + bake_args() + " --exposure-stats --out " + out),
                       "give --shard I/N", out);
  const std::string cl = kTool + " cluster slurm ";
  const std::string script = dir + "/cmds.sh";
  expect_clean_failure(run_command(cl + "--shards 2 --emit-commands " + script + " " + bake_args() + " --out " + out),
                       "give the bake's arguments after --", script);
  expect_clean_failure(run_command(cl + "--emit-commands " + script + " -- " + bake_args() + " --out " + out),
                       "--shards N is required", script);
  expect_clean_failure(run_command(cl + "--shards 0 --emit-commands " + script + " -- " + bake_args() + " --out " + out),
                       "--shards must be a whole number from 1", script);
  expect_clean_failure(run_command(cl + "--shards 9 --emit-commands " + script + " -- " + bake_args() + " --out " + out),
                       "9 shards but only 8 photos", script);
  expect_clean_failure(run_command(cl + "--shards 2 --array=1-2 -- " + bake_args() + " --out " + out),
                       "sbatch option --array is set by machtex cluster slurm itself", script);
  expect_clean_failure(
      run_command(cl + "--shards 2 --wait --emit-commands " + script + " -- " + bake_args() + " --out " + out),
      "--emit-commands submits nothing", script);
  expect_clean_failure(
      run_command(cl + "--shards 2 --emit-commands " + script + " -- " + bake_args() + " --shard 1/2 --out " + out),
      "--shard is set by machtex cluster slurm itself", script);
  expect_clean_failure(run_command(cl + "--shards 2 --emit-commands " + script + " -- --proxy " + proxy_ +
                                   " --cameras " + dir + "/absent.json --out " + out),
                       dir + "/absent.json", script);
  // No Slurm on PATH: said so, nothing submitted.
  expect_clean_failure(
      run_command("PATH=/nonexistent " + cl + "--shards 2 -- " + bake_args() + " --out " + dir + "/y.mtex"),
      "sbatch is not on PATH", dir + "/y.mtex");
  EXPECT_FALSE(fs::exists(dir + "/y.parts"));
}

}  // namespace
}  // namespace machtex
