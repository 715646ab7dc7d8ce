#pragma once
// Photographs read through OpenImageIO's ImageCache, for bakes over photo sets too large to hold
// decoded (pipeline.h, bake_proxy_from_files). Rows are decoded on demand into a cache of
// full-width strips (64 rows; untiled files such as JPEG are read scanline by scanline) whose
// memory the caller bounds; a photo's strips and file handle are dropped once it is done
// (release). The values are exactly load_photos' (photos.h): linear light (8/16-bit files taken
// as sRGB-encoded unless their metadata says linear), RGB (grey replicated), and the last channel
// of a 2- or 4-channel file its alpha, usable where >= 0.5. No OIIO type appears here: the cache
// lives in the image plugin (runtime/io/detail/image_plugin.h), loaded with the first PhotoCache.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "runtime/status.h"

namespace machtex {

class PhotoCache {
 public:
  // memory_mb: the cache's limit in MiB (OIIO's max_memory_MB; it keeps at least one strip of
  // every file it reads from, so a tiny limit only costs re-decoding).
  explicit PhotoCache(size_t memory_mb = 256);
  ~PhotoCache();
  PhotoCache(const PhotoCache&) = delete;
  PhotoCache& operator=(const PhotoCache&) = delete;

  struct Info {
    int width = 0, height = 0;
    int channels = 0;        // in the file
    bool has_alpha = false;  // 2 or 4 channels
  };
  // The file's size and channels from its header, without decoding pixels. Errors as
  // read_image_linear's: "PATH: no such file", "PATH: cannot read image (...)",
  // "PATH: image has no pixels".
  Result<Info> info(const std::string& path);

  // Rows [y0, y1) (0 <= y0 < y1 <= height) as linear-light RGB into `rgb` (width * (y1 - y0) * 3
  // floats) and, when `alpha` is given and the file has alpha, 1 = usable / 0 into `alpha`
  // (width * (y1 - y0) bytes; left untouched without alpha). Error: "PATH: cannot decode image
  // (...)".
  Status read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha = nullptr);

  // Drops the file's cached strips and closes it.
  void release(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace machtex
