#pragma once
// Helpers shared by the benchmark programs.

#include <sys/resource.h>

namespace machtex::bench {

// The process's peak resident set size so far, in MB (getrusage; Linux reports kilobytes). Run one
// benchmark per process for a figure of that benchmark alone.
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

}  // namespace machtex::bench
