#pragma once
// A small persistent thread pool for the runtime, on the standard library alone (the runtime may
// not link TBB). parallel_for splits [0, count) into fixed chunks of `grain` items, so the split
// does not depend on the thread count and per-chunk results can be combined deterministically.

#include <cstddef>
#include <functional>

namespace machtex {

// Number of worker threads used by parallel_for, including the calling thread. 0 = hardware
// concurrency. Takes effect for the next parallel_for call.
void set_runtime_threads(int threads);
int runtime_threads();

// Calls body(begin, end) for consecutive chunks of [0, count), each at most `grain` long, from up
// to runtime_threads() threads; returns when all are done. Chunk k is [k*grain, min((k+1)*grain,
// count)). Nested calls run serially on the calling thread.
void parallel_for(size_t count, size_t grain, const std::function<void(size_t, size_t)>& body);

}  // namespace machtex
