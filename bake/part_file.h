#pragma once
// Part files: what the steps of a sharded bake (sharded.h) hand each other through a folder on a
// shared filesystem. A part holds named binary chunks, each with a CRC-32, and a JSON header that
// lists them and says what the part holds and what it was made from. It is written to a
// temporary name and renamed into place (runtime/file_util.h), so a part that exists is whole;
// its header sits at the end, behind a fixed footer, so that reading it alone costs two small
// reads whatever the chunks' size (the restart checks read nothing else).
//
// Layout, little-endian:
//   0        "MTXPART" and a 0 byte; u32 format version (1); u32 0
//   16...    the chunks, each at a multiple of 64 bytes, zero padding between
//   H        the header: UTF-8 JSON, an object whose "chunks" lists {"name", "offset", "bytes",
//            "crc32"} (CRC-32 as runtime/asset.h's crc32)
//   end-32   the footer: u64 H, u64 header bytes, u32 CRC-32 of the header, u32 0, "MTXPEND" and
//            a 0 byte
// Readers check the magic numbers, the version, the file size, the header's CRC and JSON, that
// every chunk lies inside the file and (when a chunk is read) its CRC: a truncated, corrupt or
// foreign file is an error naming the path, never a crash.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "runtime/status.h"

namespace machtex {

constexpr uint32_t kPartFormatVersion = 1;

struct PartChunk {
  std::string name;
  uint64_t offset = 0;  // bytes from the file's start
  uint64_t bytes = 0;
  uint32_t crc32 = 0;
};

// Writes one part: chunks (whole, or in pieces between begin_chunk and end_chunk), then finish().
// Errors name the path. A writer destroyed before a successful finish() removes its temporary.
class PartWriter {
 public:
  static Result<PartWriter> create(const std::string& path);
  PartWriter(PartWriter&&) noexcept;
  PartWriter& operator=(PartWriter&&) = delete;
  ~PartWriter();

  Status add_chunk(const std::string& name, const void* data, size_t bytes);
  template <class T>
  Status add_chunk(const std::string& name, const std::vector<T>& values) {
    return add_chunk(name, values.data(), values.size() * sizeof(T));
  }
  Status begin_chunk(const std::string& name);
  Status append(const void* data, size_t bytes);
  Status end_chunk();
  // `header_json`: a JSON object's text, without "chunks" (added here). Writes the header and the
  // footer and renames the file into place. Returns the file's size in `file_bytes`.
  Status finish(const std::string& header_json, uint64_t* file_bytes = nullptr);

 private:
  PartWriter() = default;
  struct Impl;
  Impl* impl_ = nullptr;
};

// A part's header, read and checked (not its chunks).
struct PartFile {
  std::string path;
  std::string header;  // the JSON text, "chunks" included
  std::vector<PartChunk> chunks;
  uint64_t file_bytes = 0;
  const PartChunk* find(const std::string& name) const;
};
Result<PartFile> read_part(const std::string& path);

// Reads `chunk` (one of part.chunks) into `out` (chunk.bytes bytes) and checks its CRC.
Status read_chunk_into(const PartFile& part, const PartChunk& chunk, void* out);
// The chunk named `name` as an array of T (trivially copyable; the chunk's size must be a
// multiple of sizeof(T)), read straight into `values`. A missing chunk is an error naming it.
template <class T>
Status read_chunk(const PartFile& part, const std::string& name, std::vector<T>* values) {
  const PartChunk* chunk = part.find(name);
  if (!chunk) return Status::error(part.path + ": no chunk '" + name + "'");
  if (chunk->bytes % sizeof(T) != 0)
    return Status::error(part.path + ": chunk '" + name + "' has " + std::to_string(chunk->bytes) +
                         " bytes, not a whole number of records");
  values->resize(size_t(chunk->bytes / sizeof(T)));
  return read_chunk_into(part, *chunk, values->data());
}

// FNV-1a (64 bit) as 16 hex digits: the digests that identify bakes and parts.
std::string fnv1a_hex(const void* data, size_t bytes);
inline std::string fnv1a_hex(const std::string& text) { return fnv1a_hex(text.data(), text.size()); }

}  // namespace machtex
