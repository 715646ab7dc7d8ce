#include "bake/part_file.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "runtime/asset.h"
#include "runtime/check.h"
#include "runtime/file_util.h"

namespace machtex {

namespace {

constexpr char kMagic[8] = {'M', 'T', 'X', 'P', 'A', 'R', 'T', 0};
constexpr char kEndMagic[8] = {'M', 'T', 'X', 'P', 'E', 'N', 'D', 0};
constexpr uint64_t kAlign = 64;
constexpr size_t kFooterBytes = 32;
constexpr uint64_t kMaxHeaderBytes = uint64_t(1) << 30;

void put_u32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
void put_u64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }
uint32_t get_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
uint64_t get_u64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace

struct PartWriter::Impl {
  std::string path, tmp;
  std::ofstream out;
  uint64_t at = 0;
  std::vector<PartChunk> chunks;
  bool in_chunk = false;
  bool finished = false;

  Status write(const void* data, size_t bytes) {
    out.write(static_cast<const char*>(data), std::streamsize(bytes));
    if (!out) return Status::error(path + ": write failed (disk full?)");
    at += bytes;
    return Status::ok();
  }
  Status pad() {
    static const char zeros[kAlign] = {};
    const uint64_t to = (at + kAlign - 1) / kAlign * kAlign;
    return to > at ? write(zeros, size_t(to - at)) : Status::ok();
  }
  void discard() {
    if (finished) return;
    out.close();
    untrack_temporary(tmp);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    finished = true;
  }
};

Result<PartWriter> PartWriter::create(const std::string& path) {
  PartWriter w;
  w.impl_ = new Impl;
  Impl& m = *w.impl_;
  m.path = path;
  m.tmp = temporary_path_for(path);
  track_temporary(m.tmp);
  m.out.open(m.tmp, std::ios::binary | std::ios::trunc);
  if (!m.out) {
    const std::string why = std::strerror(errno);
    m.discard();
    return Status::error(path + ": cannot create (" + why + ")");
  }
  uint8_t head[16] = {};
  std::memcpy(head, kMagic, 8);
  put_u32(head + 8, kPartFormatVersion);
  MACHTEX_RETURN_IF_ERROR(m.write(head, sizeof head));
  return w;
}

PartWriter::PartWriter(PartWriter&& other) noexcept : impl_(other.impl_) { other.impl_ = nullptr; }

PartWriter::~PartWriter() {
  if (!impl_) return;
  impl_->discard();
  delete impl_;
}

Status PartWriter::begin_chunk(const std::string& name) {
  MACHTEX_CHECK(!impl_->in_chunk && !impl_->finished);
  MACHTEX_RETURN_IF_ERROR(impl_->pad());
  impl_->chunks.push_back({name, impl_->at, 0, 0});
  impl_->in_chunk = true;
  return Status::ok();
}

Status PartWriter::append(const void* data, size_t bytes) {
  MACHTEX_CHECK(impl_->in_chunk);
  PartChunk& c = impl_->chunks.back();
  c.crc32 = crc32(data, bytes, c.crc32);
  c.bytes += bytes;
  return impl_->write(data, bytes);
}

Status PartWriter::end_chunk() {
  MACHTEX_CHECK(impl_->in_chunk);
  impl_->in_chunk = false;
  return Status::ok();
}

Status PartWriter::add_chunk(const std::string& name, const void* data, size_t bytes) {
  MACHTEX_RETURN_IF_ERROR(begin_chunk(name));
  MACHTEX_RETURN_IF_ERROR(append(data, bytes));
  return end_chunk();
}

Status PartWriter::finish(const std::string& header_json, uint64_t* file_bytes) {
  Impl& m = *impl_;
  MACHTEX_CHECK(!m.in_chunk && !m.finished);
  nlohmann::json header = nlohmann::json::parse(header_json, nullptr, false);
  MACHTEX_CHECK(header.is_object());
  nlohmann::json chunks = nlohmann::json::array();
  for (const PartChunk& c : m.chunks)
    chunks.push_back({{"name", c.name}, {"offset", c.offset}, {"bytes", c.bytes}, {"crc32", c.crc32}});
  header["chunks"] = std::move(chunks);
  const std::string text = header.dump(1) + "\n";
  MACHTEX_RETURN_IF_ERROR(m.pad());
  const uint64_t header_offset = m.at;
  MACHTEX_RETURN_IF_ERROR(m.write(text.data(), text.size()));
  uint8_t footer[kFooterBytes] = {};
  put_u64(footer, header_offset);
  put_u64(footer + 8, text.size());
  put_u32(footer + 16, crc32(text.data(), text.size()));
  std::memcpy(footer + 24, kEndMagic, 8);
  MACHTEX_RETURN_IF_ERROR(m.write(footer, sizeof footer));
  m.out.flush();
  m.out.close();
  if (!m.out) {
    m.discard();
    return Status::error(m.path + ": write failed (disk full?)");
  }
  m.finished = true;
  if (file_bytes) *file_bytes = m.at;
  return commit_temporary(m.tmp, m.path);
}

const PartChunk* PartFile::find(const std::string& name) const {
  for (const PartChunk& c : chunks)
    if (c.name == name) return &c;
  return nullptr;
}

Result<PartFile> read_part(const std::string& path) {
  PartFile part;
  part.path = path;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open (" + std::strerror(errno) + ")");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) return Status::error(path + ": cannot read its size");
  part.file_bytes = uint64_t(size);
  auto not_a_part = [&](const std::string& why) { return Status::error(path + ": not a machtex part file (" + why + ")"); };
  if (part.file_bytes < 16 + kFooterBytes) return not_a_part("too short");
  uint8_t head[16];
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(head), sizeof head)) return Status::error(path + ": read failed");
  if (std::memcmp(head, kMagic, 8) != 0) return not_a_part("no MTXPART magic");
  if (get_u32(head + 8) != kPartFormatVersion)
    return Status::error(path + ": part format version " + std::to_string(get_u32(head + 8)) + ", this machtex reads " +
                         std::to_string(kPartFormatVersion));
  uint8_t footer[kFooterBytes];
  in.seekg(std::streamoff(part.file_bytes - kFooterBytes));
  if (!in.read(reinterpret_cast<char*>(footer), sizeof footer)) return Status::error(path + ": read failed");
  if (std::memcmp(footer + 24, kEndMagic, 8) != 0) return not_a_part("no end marker: truncated?");
  const uint64_t header_offset = get_u64(footer), header_bytes = get_u64(footer + 8);
  if (header_bytes > kMaxHeaderBytes || header_offset < 16 || header_offset > part.file_bytes ||
      header_offset + header_bytes + kFooterBytes != part.file_bytes)
    return not_a_part("the footer does not locate a header");
  part.header.resize(size_t(header_bytes));
  in.seekg(std::streamoff(header_offset));
  if (!in.read(part.header.data(), std::streamsize(header_bytes))) return Status::error(path + ": read failed");
  if (crc32(part.header.data(), part.header.size()) != get_u32(footer + 16)) return Status::error(path + ": header checksum mismatch (corrupt)");
  const nlohmann::json header = nlohmann::json::parse(part.header, nullptr, false);
  if (!header.is_object() || !header.contains("chunks") || !header["chunks"].is_array()) return not_a_part("no chunk list");
  for (const nlohmann::json& c : header["chunks"]) {
    PartChunk chunk;
    if (!c.is_object() || !c.contains("name") || !c["name"].is_string() || !c.contains("offset") ||
        !c["offset"].is_number_unsigned() || !c.contains("bytes") || !c["bytes"].is_number_unsigned() ||
        !c.contains("crc32") || !c["crc32"].is_number_unsigned())
      return not_a_part("a malformed chunk entry");
    chunk.name = c["name"].get<std::string>();
    chunk.offset = c["offset"].get<uint64_t>();
    chunk.bytes = c["bytes"].get<uint64_t>();
    chunk.crc32 = c["crc32"].get<uint32_t>();
    if (chunk.offset < 16 || chunk.offset > header_offset || chunk.bytes > header_offset - chunk.offset)
      return Status::error(path + ": chunk '" + chunk.name + "' lies outside the file (truncated or corrupt)");
    part.chunks.push_back(std::move(chunk));
  }
  return part;
}

Status read_chunk_into(const PartFile& part, const PartChunk& chunk, void* out) {
  std::ifstream in(part.path, std::ios::binary);
  if (!in) return Status::error(part.path + ": cannot open (" + std::strerror(errno) + ")");
  in.seekg(std::streamoff(chunk.offset));
  if (chunk.bytes > 0 && !in.read(static_cast<char*>(out), std::streamsize(chunk.bytes)))
    return Status::error(part.path + ": chunk '" + chunk.name + "' cannot be read (truncated?)");
  if (crc32(out, size_t(chunk.bytes)) != chunk.crc32)
    return Status::error(part.path + ": chunk '" + chunk.name + "' checksum mismatch (corrupt)");
  return Status::ok();
}

std::string fnv1a_hex(const void* data, size_t bytes) {
  uint64_t h = 14695981039346656037ull;
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace machtex
