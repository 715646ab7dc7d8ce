#pragma once
// File helpers on the standard library alone. Outputs are written to a temporary name beside the
// target and renamed into place, so an interrupted run never leaves a half-written file behind.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "runtime/status.h"

namespace machtex {

Result<std::vector<uint8_t>> read_file(const std::string& path);
Result<std::string> read_text_file(const std::string& path);

// A temporary path in the same folder as `path`, unique per host, process and call (so that
// two machines writing into one shared folder never share a temporary name).
std::string temporary_path_for(const std::string& path);
// Renames `temporary` onto `path`; removes `temporary` on failure. Either way it is no longer
// tracked (below).
Status commit_temporary(const std::string& temporary, const std::string& path);

// Temporaries being written: remove_tracked_temporaries() unlinks them, and only calls unlink,
// so that a signal handler may call it and a process stopped by SIGTERM (a batch system's time
// limit, a cancelled job) leaves no half-written file behind. At most 16 at once; more are
// written but not tracked.
void track_temporary(const std::string& temporary);
void untrack_temporary(const std::string& temporary);
void remove_tracked_temporaries();

Status write_file_atomically(const std::string& path, const void* data, size_t bytes);
inline Status write_file_atomically(const std::string& path, const std::string& text) {
  return write_file_atomically(path, text.data(), text.size());
}

// Creates the folder and its parents; ok when it exists already.
Status make_directories(const std::string& path);
// The folder part of a path ("a/b/c.json" -> "a/b"; "c.json" -> ".").
std::string parent_path(const std::string& path);
// `relative` resolved against folder `base` unless it is absolute.
std::string join_path(const std::string& base, const std::string& relative);
// The file name's extension with its dot, lower-cased ASCII ("a/B.PLY" -> ".ply"; "" when none).
std::string lower_extension(const std::string& path);

}  // namespace machtex
