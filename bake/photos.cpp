#include "bake/photos.h"

#include <tbb/parallel_for.h>

#include <filesystem>

#include "bake/silhouette.h"
#include "bake/image_read.h"

namespace machtex {

Result<std::vector<Image>> load_photos(const std::vector<Camera>& cameras) {
  std::vector<Image> photos(cameras.size());
  std::vector<Status> status(cameras.size());
  for (const Camera& c : cameras)
    if (c.image.empty()) return Status::error("camera '" + c.name + "' names no image");
  tbb::parallel_for(size_t(0), cameras.size(), [&](size_t i) {
    const Camera& c = cameras[i];
    auto img = read_image_linear(c.image, 3);
    if (!img) {
      status[i] = Status::error(img.message() + " (camera '" + c.name + "')");
      return;
    }
    if (img->width != c.width || img->height != c.height) {
      status[i] = Status::error(c.image + ": image is " + std::to_string(img->width) + "x" +
                                std::to_string(img->height) + " but camera '" + c.name + "' says " +
                                std::to_string(c.width) + "x" + std::to_string(c.height));
      return;
    }
    photos[i] = std::move(*img);
  });
  for (const Status& s : status)
    if (!s) return s;
  return photos;
}

Result<std::vector<std::vector<uint8_t>>> load_masks(const std::vector<Camera>& cameras, const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return Status::error(folder + ": no such mask folder");
  std::vector<std::vector<uint8_t>> masks(cameras.size());
  std::vector<Status> status(cameras.size());
  tbb::parallel_for(size_t(0), cameras.size(), [&](size_t i) {
    const Camera& c = cameras[i];
    const fs::path image(c.image);
    fs::path path = fs::path(folder) / image.filename();
    std::error_code e;
    if (!fs::exists(path, e)) path = fs::path(folder) / (image.stem().string() + ".png");
    if (!fs::exists(path, e)) {
      status[i] = Status::error(path.string() + ": no such file (mask of camera '" + c.name + "')");
      return;
    }
    auto mask = read_silhouette_mask(path.string(), c);
    if (!mask) {
      status[i] = mask.status();
      return;
    }
    masks[i] = std::move(*mask);
  });
  for (const Status& s : status)
    if (!s) return s;
  return masks;
}

}  // namespace machtex
