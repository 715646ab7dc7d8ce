#include "bake/photos.h"

#include <tbb/parallel_for.h>

#include "runtime/io/image_io.h"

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

}  // namespace machtex
