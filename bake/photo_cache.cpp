#include "bake/photo_cache.h"

#include <filesystem>
#include <vector>

#include <OpenImageIO/imagecache.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "runtime/image.h"

namespace machtex {

struct PhotoCache::Impl {
  OIIO::ImageCache* cache = nullptr;
  std::vector<uint8_t> bytes;  // a band in the file's channels (8-bit files)
  std::vector<float> values;  // (other files)
};

PhotoCache::PhotoCache(size_t memory_mb) : impl_(std::make_unique<Impl>()) {
  impl_->cache = OIIO::ImageCache::create(/*shared=*/false);
  impl_->cache->attribute("max_memory_MB", float(memory_mb));
  // Untiled files (JPEG, PNG, most TIFFs) as full-width strips: a band of rows reads whole
  // strips, in file order.
  impl_->cache->attribute("autotile", 64);
  impl_->cache->attribute("autoscanline", 1);
  impl_->cache->attribute("max_open_files", 8);
  // Straight alpha, as read_image_linear reads it (colour not premultiplied).
  impl_->cache->attribute("unassociatedalpha", 1);
}

PhotoCache::~PhotoCache() { OIIO::ImageCache::destroy(impl_->cache); }

namespace {

// OIIO's message, on one line (it may hold several; the first says what is wrong).
std::string cache_error(OIIO::ImageCache* cache) {
  std::string e = cache->geterror();
  if (e.empty()) e = OIIO::geterror();
  const size_t newline = e.find('\n');
  return newline == std::string::npos ? e : e.substr(0, newline);
}

// As read_image_linear (image_read.cpp): float formats and files tagged linear are linear.
bool is_linear(const OIIO::ImageSpec& spec) {
  const std::string colorspace = spec.get_string_attribute("oiio:ColorSpace");
  return spec.format.is_floating_point() || colorspace == "Linear" || colorspace == "linear";
}

}  // namespace

Result<PhotoCache::Info> PhotoCache::info(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  OIIO::ImageSpec spec;
  if (!impl_->cache->get_imagespec(OIIO::ustring(path), spec, 0, 0, /*native=*/true)) {
    const std::string err = cache_error(impl_->cache);
    return Status::error(path + ": cannot read image" + (err.empty() ? "" : " (" + err + ")"));
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    return Status::error(path + ": image has no pixels");
  Info info;
  info.width = spec.width;
  info.height = spec.height;
  info.channels = spec.nchannels;
  info.has_alpha = spec.nchannels == 2 || spec.nchannels == 4;
  return info;
}

Status PhotoCache::read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha) {
  OIIO::ImageSpec spec;
  const OIIO::ustring name(path);
  if (!impl_->cache->get_imagespec(name, spec, 0, 0, /*native=*/true))
    return Status::error(path + ": cannot read image (" + cache_error(impl_->cache) + ")");
  const int w = spec.width, ch = spec.nchannels;
  if (y0 < 0 || y1 > spec.height || y0 >= y1) return Status::error(path + ": rows out of range");
  const size_t n = size_t(w) * size_t(y1 - y0);
  // The same conversions, in the same order, as read_image_linear and load_photos: the file's
  // values as float, sRGB to linear on every channel but the file's alpha channel, then RGB and
  // alpha. 8-bit files go through tables of OIIO's own uint8 -> float conversion (256 values).
  const bool linear = is_linear(spec);
  const int alpha_channel = spec.alpha_channel;
  const bool has_alpha = ch == 2 || ch == 4;
  const bool u8 = spec.format == OIIO::TypeDesc::UINT8;
  std::vector<uint8_t>& bytes = impl_->bytes;
  std::vector<float>& values = impl_->values;
  if (u8) bytes.resize(n * size_t(ch));
  else values.resize(n * size_t(ch));
  if (!impl_->cache->get_pixels(name, 0, 0, 0, w, y0, y1, 0, 1, 0, ch,
                                u8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT,
                                u8 ? static_cast<void*>(bytes.data()) : static_cast<void*>(values.data())))
    return Status::error(path + ": cannot decode image (" + cache_error(impl_->cache) + ")");
  float raw[256], lin[256];
  if (u8) {
    uint8_t all[256];
    for (int v = 0; v < 256; ++v) all[v] = uint8_t(v);
    OIIO::convert_pixel_values(OIIO::TypeDesc::UINT8, all, OIIO::TypeDesc::FLOAT, raw, 256);
    for (int v = 0; v < 256; ++v) lin[v] = linear ? raw[v] : srgb_to_linear(raw[v]);
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    float s[4];
    for (size_t p = r.begin(); p < r.end(); ++p) {
      for (int c = 0; c < ch && c < 4; ++c) {
        const size_t i = p * size_t(ch) + size_t(c);
        if (u8) s[c] = c == alpha_channel ? raw[bytes[i]] : lin[bytes[i]];
        else s[c] = linear || c == alpha_channel ? values[i] : srgb_to_linear(values[i]);
      }
      float* d = rgb + p * 3;
      if (ch >= 3) d[0] = s[0], d[1] = s[1], d[2] = s[2];
      else d[0] = d[1] = d[2] = s[0];
      if (alpha && has_alpha) alpha[p] = s[ch - 1] >= 0.5f;
    }
  });
  return Status::ok();
}

void PhotoCache::release(const std::string& path) {
  impl_->cache->invalidate(OIIO::ustring(path), /*force=*/true);
}

}  // namespace machtex
