// The runtime's thread pool (runtime/parallel.h): fixed chunking, every index once, nesting,
// concurrent callers.

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "runtime/parallel.h"

namespace machtex {
namespace {

class ParallelFor : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override { set_runtime_threads(GetParam()); }
  void TearDown() override { set_runtime_threads(0); }
};

TEST_P(ParallelFor, VisitsEveryIndexOnceInTheDocumentedChunks) {
  EXPECT_EQ(runtime_threads(), GetParam());
  for (size_t count : {size_t(0), size_t(1), size_t(7), size_t(1000), size_t(100003)})
    for (size_t grain : {size_t(0), size_t(1), size_t(64), size_t(5000)}) {
      std::vector<std::atomic<int>> hits(count);
      std::mutex mutex;
      std::set<std::pair<size_t, size_t>> chunks;
      parallel_for(count, grain, [&](size_t begin, size_t end) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          chunks.insert({begin, end});
        }
        for (size_t i = begin; i < end; ++i) hits[i].fetch_add(1);
      });
      for (size_t i = 0; i < count; ++i) ASSERT_EQ(hits[i].load(), 1) << count << "/" << grain;
      const size_t g = grain == 0 ? 1 : grain;
      ASSERT_EQ(chunks.size(), (count + g - 1) / g);
      for (const auto& [b, e] : chunks) {
        ASSERT_EQ(b % g, 0u);
        ASSERT_EQ(e, std::min(count, b + g));
      }
    }
}

TEST_P(ParallelFor, NestedCallsRunAndFinish) {
  std::atomic<long> sum{0};
  parallel_for(16, 1, [&](size_t, size_t) {
    parallel_for(100, 10, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) sum += long(i);
    });
  });
  EXPECT_EQ(sum.load(), 16 * 4950);
}

TEST_P(ParallelFor, ConcurrentCallersFromTwoThreads) {
  std::atomic<long> a{0}, b{0};
  auto work = [](std::atomic<long>* out) {
    for (int rep = 0; rep < 50; ++rep)
      parallel_for(1000, 7, [&](size_t lo, size_t hi) { *out += long(hi - lo); });
  };
  std::thread t1(work, &a), t2(work, &b);
  t1.join();
  t2.join();
  EXPECT_EQ(a.load(), 50 * 1000);
  EXPECT_EQ(b.load(), 50 * 1000);
}

TEST_P(ParallelFor, UsesMoreThanOneThreadWhenAsked) {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  parallel_for(64, 1, [&](size_t, size_t) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::lock_guard<std::mutex> lock(mutex);
    ids.insert(std::this_thread::get_id());
  });
  EXPECT_LE(int(ids.size()), GetParam());
  if (GetParam() > 1) {
    EXPECT_GT(ids.size(), 1u);
  }
}

INSTANTIATE_TEST_SUITE_P(Threads, ParallelFor, ::testing::Values(1, 2, 4));

TEST(RuntimeThreads, ZeroMeansHardwareConcurrency) {
  set_runtime_threads(0);
  EXPECT_EQ(runtime_threads(), int(std::max(1u, std::thread::hardware_concurrency())));
  set_runtime_threads(-3);
  EXPECT_EQ(runtime_threads(), int(std::max(1u, std::thread::hardware_concurrency())));
  set_runtime_threads(0);
}

}  // namespace
}  // namespace machtex
