#include "bake/photo_cache.h"

#include "runtime/io/detail/image_plugin.h"

namespace machtex {

// The strips live in the image plugin (runtime/io/detail/image_plugin.h, OpenImageIO's
// ImageCache); when it cannot be loaded, every call gives its error.
struct PhotoCache::Impl {
  std::unique_ptr<detail::PhotoStrips> strips;
  Status unavailable = Status::ok();
};

PhotoCache::PhotoCache(size_t memory_mb) : impl_(std::make_unique<Impl>()) {
  auto plugin = detail::image_plugin();
  if (plugin) impl_->strips = (*plugin)->photo_strips(memory_mb);
  else impl_->unavailable = plugin.status();
}

PhotoCache::~PhotoCache() = default;

Result<PhotoCache::Info> PhotoCache::info(const std::string& path) {
  if (!impl_->strips) return Status::error(path + ": " + impl_->unavailable.message());
  auto got = impl_->strips->info(path);
  if (!got) return got.status();
  Info info;
  info.width = got->width;
  info.height = got->height;
  info.channels = got->channels;
  info.has_alpha = got->has_alpha;
  return info;
}

Status PhotoCache::read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha) {
  if (!impl_->strips) return Status::error(path + ": " + impl_->unavailable.message());
  return impl_->strips->read_rows(path, y0, y1, rgb, alpha);
}

void PhotoCache::release(const std::string& path) {
  if (impl_->strips) impl_->strips->release(path);
}

}  // namespace machtex
