#pragma once
// Helpers shared by the fuzz targets (tests/fuzz/README.md): a scratch folder of the process's
// own for readers that only read files, and the split of one input into several files.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace machtex::fuzz {

// Separates the files of a multi-file input (COLMAP's cameras + images, Bundler's bundle.out +
// list.txt). The targets' dictionaries hold it, so mutations can add and remove it.
inline constexpr std::string_view kFileSeparator = "\n--8<--\n";

// The first `count` files of an input: the bytes between separators (a missing one is empty;
// the last file runs to the input's end, separators included).
inline std::vector<std::string> split_files(const uint8_t* data, size_t size, size_t count) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> files;
  size_t at = 0;
  while (files.size() + 1 < count && at <= all.size()) {
    const size_t next = all.find(kFileSeparator, at);
    if (next == std::string_view::npos) break;
    files.emplace_back(all.substr(at, next - at));
    at = next + kFileSeparator.size();
  }
  files.emplace_back(at <= all.size() ? all.substr(at) : std::string_view());
  files.resize(count);
  return files;
}

// A fresh folder under the system's temporary folder, made on first use and removed when the
// process exits normally (libFuzzer leaves it behind only after a crash).
class ScratchFolder {
 public:
  static const std::string& path() {
    static ScratchFolder folder;
    return folder.path_;
  }
  // Writes `bytes` to path()/name (creating folders on the way) and returns the file's path.
  static std::string write(const std::string& name, std::string_view bytes) {
    const std::filesystem::path file = std::filesystem::path(path()) / name;
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
    // A new file, not the old one truncated: ext4 flushes a file truncated and rewritten to the
    // disk at once (auto_da_alloc), which would make the disk, not the reader, the bottleneck.
    std::filesystem::remove(file, ec);
    std::ofstream out(file, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return file.string();
  }

 private:
  ScratchFolder() {
    std::error_code ec;
    std::string pattern = (std::filesystem::temp_directory_path(ec) / "machtex-fuzz-XXXXXX").string();
    if (!mkdtemp(pattern.data())) std::abort();
    path_ = pattern;
  }
  ~ScratchFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string path_;
};

// True when the input names a system folder whose files can block or never end (/dev/stdin,
// /dev/zero, /proc/...). Readers that open the image files a camera file names would then hang
// on the input's behalf; such inputs are skipped rather than reported.
inline bool names_system_files(const uint8_t* data, size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  for (std::string_view folder : {"/dev", "/proc", "/sys", "/run"})
    if (all.find(folder) != std::string_view::npos) return true;
  return false;
}

// With MACHTEX_FUZZ_VERBOSE=1 in the environment, prints what the reader made of an input (its
// error, or what it read): for looking at a seed or a reproducer, never while fuzzing.
inline void report(const std::string& what) {
  static const bool verbose = [] {
    const char* v = std::getenv("MACHTEX_FUZZ_VERBOSE");
    return v && std::string_view(v) == "1";
  }();
  if (verbose) std::fprintf(stderr, "  %s\n", what.c_str());
}

}  // namespace machtex::fuzz
