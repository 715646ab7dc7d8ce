#pragma once
// The image file plugin: OpenImageIO behind a table of functions, in a module of its own
// (libmachtex_image_oiio.so, runtime/io/image_oiio.cpp) that runtime/io/image_io.cpp loads the first
// time an image file is read or written. Debian's OpenImageIO brings about 260 libraries (OpenCV,
// FFmpeg, GStreamer, GDAL, ...): linked into every tool they cost each process 0.3 s and about
// 120 MiB before main(), also the ones that read no image (machtex merge, info, export, the Python
// module opening an asset). Not installed as a header: the plugin and its two callers
// (image_io.cpp, bake/photo_cache.cpp) are built together, with one compiler and standard library,
// so the table passes C++ types.
//
// The plugin sits beside libmachtex_runtime_io.so (the build tree's runtime/io/, an install's
// lib/, the pip package's machtex.libs/); MACHTEX_IMAGE_PLUGIN names another file. A static
// build of the image IO (the fuzz targets) links it in and defines MACHTEX_IMAGE_OIIO_LINKED.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex::detail {

// Rows of photographs decoded on demand into a bounded cache of strips: bake/photo_cache.h
// (PhotoCache) states the contract, which this implements.
class PhotoStrips {
 public:
  virtual ~PhotoStrips() = default;
  struct Info {
    int width = 0, height = 0, channels = 0;
    bool has_alpha = false;
  };
  virtual Result<Info> info(const std::string& path) = 0;
  virtual Status read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha) = 0;
  virtual void release(const std::string& path) = 0;
};

constexpr int kImagePluginVersion = 1;

// The plugin's functions: runtime/io/image_io.h's four, and PhotoCache's backend.
struct ImagePlugin {
  int version = kImagePluginVersion;
  Result<Image> (*read_image_linear)(const std::string& path, int channels) = nullptr;
  Status (*read_image_size)(const std::string& path, int* width, int* height) = nullptr;
  Status (*write_image_linear)(const std::string& path, const Image& linear) = nullptr;
  Status (*write_image_raw8)(const std::string& path, const Image& values) = nullptr;
  std::unique_ptr<PhotoStrips> (*photo_strips)(size_t memory_mb) = nullptr;
};

// The plugin, loaded on the first call (thread-safe; later calls return the same). When it cannot
// be loaded: an error naming the file and the loader's reason, the same on every call.
Result<const ImagePlugin*> image_plugin();

}  // namespace machtex::detail

// The plugin's one exported symbol.
extern "C" const machtex::detail::ImagePlugin* machtex_image_plugin_v1();
