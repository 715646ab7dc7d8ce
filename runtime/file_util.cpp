#include "runtime/file_util.h"

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <unistd.h>

namespace machtex {

namespace fs = std::filesystem;

Result<std::vector<uint8_t>> read_file(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Status::error(path + ": no such file");
  if (fs::is_directory(path, ec)) return Status::error(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open (" + std::strerror(errno) + ")");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) return Status::error(path + ": cannot read its size");
  in.seekg(0, std::ios::beg);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    return Status::error(path + ": read failed");
  return bytes;
}

Result<std::string> read_text_file(const std::string& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  return std::string(bytes->begin(), bytes->end());
}

std::string temporary_path_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  static const std::string host = [] {
    char name[256] = {};
    if (::gethostname(name, sizeof name - 1) != 0 || name[0] == 0) return std::string("host");
    std::string h(name);
    for (char& c : h)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
    return h;
  }();
  return path + ".tmp-" + host + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

namespace {

// Fixed storage, so that the signal-time walk allocates nothing: a slot is `claimed` by a
// tracker, then `ready` once its path is in place; the walk reads ready slots only.
struct TrackedTemporary {
  std::atomic<bool> claimed{false};
  std::atomic<bool> ready{false};
  char path[4096] = {};
};
TrackedTemporary g_tracked[16];

}  // namespace

void track_temporary(const std::string& temporary) {
  if (temporary.size() >= sizeof(g_tracked[0].path)) return;
  for (TrackedTemporary& t : g_tracked) {
    if (t.claimed.exchange(true)) continue;
    std::memcpy(t.path, temporary.c_str(), temporary.size() + 1);
    t.ready.store(true);
    return;
  }
}

void untrack_temporary(const std::string& temporary) {
  for (TrackedTemporary& t : g_tracked)
    if (t.ready.load() && temporary == t.path) {
      t.ready.store(false);
      t.claimed.store(false);
      return;
    }
}

void remove_tracked_temporaries() {
  for (TrackedTemporary& t : g_tracked)
    if (t.ready.load()) ::unlink(t.path);
}

Status commit_temporary(const std::string& temporary, const std::string& path) {
  untrack_temporary(temporary);
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) {
    fs::remove(temporary, ec);
    return Status::error(path + ": cannot move the finished file into place");
  }
  return Status::ok();
}

Status write_file_atomically(const std::string& path, const void* data, size_t bytes) {
  const std::string tmp = temporary_path_for(path);
  track_temporary(tmp);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      untrack_temporary(tmp);
      return Status::error(path + ": cannot create (" + std::strerror(errno) + ")");
    }
    out.write(static_cast<const char*>(data), std::streamsize(bytes));
    out.flush();
    if (!out) {
      out.close();
      untrack_temporary(tmp);
      std::error_code ec;
      fs::remove(tmp, ec);
      return Status::error(path + ": write failed (disk full?)");
    }
  }
  return commit_temporary(tmp, path);
}

Status make_directories(const std::string& path) {
  std::error_code ec;
  if (path.empty()) return Status::ok();
  fs::create_directories(path, ec);
  if (ec && !fs::is_directory(path))
    return Status::error(path + ": cannot create folder (" + ec.message() + ")");
  return Status::ok();
}

std::string parent_path(const std::string& path) {
  fs::path p = fs::path(path).parent_path();
  return p.empty() ? std::string(".") : p.string();
}

std::string join_path(const std::string& base, const std::string& relative) {
  fs::path r(relative);
  if (r.is_absolute()) return relative;
  return (fs::path(base) / r).lexically_normal().string();
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace machtex
