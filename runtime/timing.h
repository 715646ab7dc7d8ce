#pragma once
// Wall-clock timing for reports and timings structs: one steady clock and one way to read it.

#include <chrono>

namespace machtex {

using Clock = std::chrono::steady_clock;

// Seconds from `start` to now.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace machtex
