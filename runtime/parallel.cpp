#include "runtime/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace machtex {
namespace {

thread_local bool t_inside_parallel = false;

class Pool {
 public:
  ~Pool() { resize(0); }

  void resize(int workers) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (int(threads_.size()) == workers) return;
    stop_ = true;
    ++generation_;
    lock.unlock();
    wake_.notify_all();
    for (auto& t : threads_) t.join();
    lock.lock();
    threads_.clear();
    stop_ = false;
    const uint64_t start = generation_;
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this, start] { worker(start); });
  }

  int workers() {
    std::lock_guard<std::mutex> lock(mutex_);
    return int(threads_.size());
  }

  // The caller drains chunks too. Workers join while the job is open; once the caller has run
  // out of chunks it closes the job and waits only for the workers that joined, never for one
  // that has not woken up yet (on a loaded machine that can take a whole scheduler time slice).
  void run(size_t chunks, const std::function<void(size_t)>& chunk_body) {
    std::unique_lock<std::mutex> lock(mutex_);
    job_ = &chunk_body;
    chunk_count_ = chunks;
    next_chunk_ = 0;
    ++generation_;
    lock.unlock();
    wake_.notify_all();
    drain(&chunk_body, chunks);
    lock.lock();
    job_ = nullptr;
    done_.wait(lock, [this] { return inside_ == 0; });
  }

 private:
  void drain(const std::function<void(size_t)>* job, size_t chunk_count) {
    t_inside_parallel = true;
    for (;;) {
      size_t k = next_chunk_.fetch_add(1);
      if (k >= chunk_count) break;
      (*job)(k);
    }
    t_inside_parallel = false;
  }

  // `seen` is the generation at creation, taken under the lock, so a job posted before this
  // thread first runs is not missed.
  void worker(uint64_t seen) {
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (stop_) return;
      if (!job_) continue;  // the job closed before this thread woke up
      const std::function<void(size_t)>* job = job_;
      const size_t chunk_count = chunk_count_;
      ++inside_;
      lock.unlock();
      drain(job, chunk_count);
      lock.lock();
      if (--inside_ == 0) done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> threads_;
  const std::function<void(size_t)>* job_ = nullptr;
  size_t chunk_count_ = 0;
  std::atomic<size_t> next_chunk_{0};
  int inside_ = 0;  // workers draining the current job
  uint64_t generation_ = 0;
  bool stop_ = false;
};

std::mutex g_config_mutex;
int g_threads = 0;
std::mutex g_run_mutex;

Pool& pool() {
  static Pool p;
  return p;
}

int resolved_threads() {
  int n = g_threads;
  if (n <= 0) n = int(std::max(1u, std::thread::hardware_concurrency()));
  return n;
}

}  // namespace

void set_runtime_threads(int threads) {
  std::lock_guard<std::mutex> lock(g_config_mutex);
  g_threads = std::max(0, threads);
}

int runtime_threads() {
  std::lock_guard<std::mutex> lock(g_config_mutex);
  return resolved_threads();
}

void parallel_for(size_t count, size_t grain, const std::function<void(size_t, size_t)>& body) {
  if (count == 0) return;
  grain = std::max<size_t>(1, grain);
  const size_t chunks = (count + grain - 1) / grain;
  auto chunk_body = [&](size_t k) { body(k * grain, std::min(count, (k + 1) * grain)); };
  const int threads = runtime_threads();
  if (t_inside_parallel || threads <= 1 || chunks == 1) {
    for (size_t k = 0; k < chunks; ++k) chunk_body(k);
    return;
  }
  // One parallel_for at a time uses the pool; a concurrent caller from another thread waits.
  std::lock_guard<std::mutex> lock(g_run_mutex);
  pool().resize(threads - 1);
  pool().run(chunks, chunk_body);
}

}  // namespace machtex
