// `machtex cluster slurm` through a real Slurm: a one-node cluster on this machine, started by
// the CTest fixture `slurm` (scripts/slurm_test_cluster.sh) with its slurm.conf in
// MACHTEX_SLURM_DIR. Sharded bakes of the built-in façade through it are the local bake's bytes;
// a failing shard stops the merge and --wait names it; resubmitting runs only what is missing.
// When the cluster did not come up, every test fails with the daemon's own log line.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "common/facade_capture.h"
#include "common/test_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using test::run_command;

const std::string kTool = MACHTEX_TOOL;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool same_bytes(const std::string& a, const std::string& b) {
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  if (!fa || !fb) return false;
  return std::vector<char>(std::istreambuf_iterator<char>(fa), {}) ==
         std::vector<char>(std::istreambuf_iterator<char>(fb), {});
}

class ClusterSlurm : public ::testing::Test {
 protected:
  static test::FacadeCapture facade_;
  static void SetUpTestSuite() {
    facade_ = test::facade_capture(kTool, (fs::path(MACHTEX_BINARY_DIR) / "test-scratch" / "facade-capture").string());
  }
  void SetUp() override {
    // The fixture's cluster: its slurm.conf, or the line saying why it is not up.
    const std::string env = read_text(std::string(MACHTEX_SLURM_DIR) + "/env");
    if (env.rfind("SLURM_CONF=", 0) != 0) {
      const std::string why = read_text(std::string(MACHTEX_SLURM_DIR) + "/error");
      FAIL() << "the test cluster is not up: "
             << (why.empty() ? "no " + std::string(MACHTEX_SLURM_DIR) + "/env (run through ctest, which starts it)"
                             : why);
    }
    std::string conf = env.substr(11);
    conf = conf.substr(0, conf.find('\n'));
    ::setenv("SLURM_CONF", conf.c_str(), 1);
  }
  static std::string submit(uint32_t shards, const std::string& args, const std::string& out) {
    return kTool + " cluster slurm --shards " + std::to_string(shards) + " --wait --time=10 -- " + args + " --out " + out;
  }
};
test::FacadeCapture ClusterSlurm::facade_;

class ClusterSlurmShards : public ClusterSlurm, public ::testing::WithParamInterface<uint32_t> {};

TEST_P(ClusterSlurmShards, TheMergedAssetIsTheLocalBakesBytes) {
  const uint32_t n = GetParam();
  const std::string dir = test::scratch_dir();
  const std::string out = dir + "/facade.mtex";
  auto r = run_command(submit(n, facade_.bake_args(), out));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Every step's job id printed, the sharded ones as arrays of every shard.
  const std::string all = n == 1 ? "1" : "1-" + std::to_string(n);
  for (const char* step : {"atlas", "reduce", "merge"})
    EXPECT_TRUE(std::regex_search(r.out, std::regex("  " + std::string(step) + " +job [0-9]+; log "))) << r.out;
  for (const char* step : {"exposure", "samples"})
    EXPECT_TRUE(std::regex_search(r.out, std::regex("  " + std::string(step) + " +job [0-9]+, shards " + all + "; logs ")))
        << r.out;
  EXPECT_NE(r.out.find("done: " + out), std::string::npos) << r.out;
  EXPECT_TRUE(same_bytes(out, facade_.local)) << n << " shards through Slurm differ from the local bake";
  // Logs stay, parts do not.
  const std::string work = dir + "/facade.parts";
  for (uint32_t i = 1; i <= n; ++i) EXPECT_TRUE(fs::exists(work + "/logs/samples-" + std::to_string(i) + ".log"));
  for (const auto& e : fs::directory_iterator(work)) EXPECT_NE(e.path().extension(), ".part") << e.path();
  // Submitted again, nothing is submitted.
  auto again = run_command(submit(n, facade_.bake_args(), out));
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("is up to date"), std::string::npos) << again.out;
  EXPECT_EQ(again.out.find("job "), std::string::npos) << again.out;
}

INSTANTIATE_TEST_SUITE_P(Shards, ClusterSlurmShards, ::testing::Values(1u, 3u, 4u));

TEST_F(ClusterSlurm, AFailingShardStopsTheMergeAndResubmittingRunsOnlyWhatIsMissing) {
  const std::string dir = test::scratch_dir();
  const std::string copy = dir + "/facade";
  fs::copy(fs::path(facade_.cameras).parent_path(), copy, fs::copy_options::recursive);
  const std::string args = "--proxy " + copy + "/proxy.obj --cameras " + copy + "/cameras.json";
  const std::string local = dir + "/local.mtex", out = dir + "/sharded.mtex", work = dir + "/sharded.parts";
  ASSERT_EQ(run_command(kTool + " bake " + args + " --out " + local).exit_code, 0);
  // Shard 2 of 3 holds photos 3-5: without photo_04 its exposure step fails.
  const std::string photo = copy + "/photos/photo_04.png", aside = dir + "/photo_04.png";
  fs::rename(photo, aside);
  auto failed = run_command(submit(3, args, out));
  EXPECT_EQ(failed.exit_code, 1) << failed.out << failed.err;
  EXPECT_NE(failed.err.find("shard 2/3 of exposure statistics (job "), std::string::npos) << failed.err;
  EXPECT_NE(failed.err.find(work + "/logs/exposure-2.log ends:"), std::string::npos) << failed.err;
  EXPECT_NE(failed.err.find("photo_04.png: no such file (camera 'photo_04')"), std::string::npos) << failed.err;
  EXPECT_EQ(failed.err.find("shard 1/3"), std::string::npos) << failed.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(work + "/logs/merge.log")) << "the merge ran";
  EXPECT_FALSE(fs::exists(work + "/logs/samples-1.log")) << "the sampling pass ran";
  for (const auto& e : fs::directory_iterator(work))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path() << " left behind";
  // Fixed and submitted again: the atlas and shards 1 and 3 of the first pass are not run again.
  fs::rename(aside, photo);
  auto fixed = run_command(submit(3, args, out));
  ASSERT_EQ(fixed.exit_code, 0) << fixed.out << fixed.err;
  EXPECT_TRUE(std::regex_search(fixed.out, std::regex("  atlas +up to date"))) << fixed.out;
  EXPECT_TRUE(std::regex_search(fixed.out, std::regex("  exposure +job [0-9]+, shards 2 \\(1,3 up to date\\)")))
      << fixed.out;
  EXPECT_TRUE(same_bytes(out, local));
}

// The fixture's own failure: a daemon that cannot start is reported with its own log line, and
// nothing of the attempt keeps running.
TEST(SlurmTestCluster, ADaemonThatCannotStartIsReportedWithItsOwnLogLine) {
  const std::string dir = test::scratch_dir();
  fs::create_directories(dir + "/bin");
  const std::string fake = dir + "/bin/slurmctld";
  std::ofstream(fake) << "#!/bin/sh\necho 'slurmctld: fatal: Unable to bind listen port 6817: Address in use' >&2\nexit 1\n";
  fs::permissions(fake, fs::perms::owner_all);
  auto r = run_command("PATH=" + dir + "/bin:$PATH bash " + MACHTEX_SOURCE_DIR + "/scripts/slurm_test_cluster.sh start " +
                       dir + "/cluster");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("slurmctld did not start; " + dir +
                       "/cluster/logs/slurmctld.out: slurmctld: fatal: Unable to bind listen port 6817"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(dir + "/cluster/error"), r.err);
  // munged was started (its log says so) and is stopped again.
  EXPECT_FALSE(read_text(dir + "/cluster/logs/munged.log").empty());
  EXPECT_NE(run_command("pgrep -f " + dir + "/cluster/munge/[m]unge.key").exit_code, 0) << "munged was left running";
}

}  // namespace
}  // namespace machtex
