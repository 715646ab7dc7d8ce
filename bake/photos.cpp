#include "bake/photos.h"

#include <tbb/parallel_for.h>

#include <filesystem>

#include "bake/silhouette.h"
#include "runtime/io/image_io.h"

namespace machtex {

namespace {

// RGB from an image of 1-4 channels; a 2- or 4-channel image's last channel is its alpha, which
// goes to `alpha` (>= 0.5 usable) when it is given.
Image to_rgb(const Image& img, std::vector<uint8_t>* alpha) {
  const int ch = img.channels;
  const bool has_alpha = ch == 2 || ch == 4;
  if (alpha) alpha->clear();
  if (has_alpha && alpha) alpha->resize(img.pixel_count());
  Image rgb(img.width, img.height, 3);
  for (size_t p = 0; p < img.pixel_count(); ++p) {
    const float* s = &img.pixels[p * size_t(ch)];
    float* d = &rgb.pixels[p * 3];
    if (ch >= 3) d[0] = s[0], d[1] = s[1], d[2] = s[2];
    else d[0] = d[1] = d[2] = s[0];
    if (has_alpha && alpha) (*alpha)[p] = s[ch - 1] >= 0.5f;
  }
  return rgb;
}

}  // namespace

Result<std::vector<Image>> load_photos(const std::vector<Camera>& cameras,
                                       std::vector<std::vector<uint8_t>>* alpha_masks) {
  std::vector<Image> photos(cameras.size());
  std::vector<Status> status(cameras.size());
  for (const Camera& c : cameras)
    if (c.image.empty()) return Status::error("camera '" + c.name + "' names no image");
  if (alpha_masks) alpha_masks->assign(cameras.size(), {});
  tbb::parallel_for(size_t(0), cameras.size(), [&](size_t i) {
    const Camera& c = cameras[i];
    auto img = read_image_linear(c.image, alpha_masks ? 0 : 3);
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
    if (img->channels == 3) photos[i] = std::move(*img);
    else photos[i] = to_rgb(*img, alpha_masks ? &(*alpha_masks)[i] : nullptr);
  });
  for (const Status& s : status)
    if (!s) return s;
  return photos;
}

std::vector<std::vector<uint8_t>> intersect_masks(std::vector<std::vector<uint8_t>> a,
                                                  const std::vector<std::vector<uint8_t>>& b) {
  if (b.empty()) return a;
  if (a.empty()) a.resize(b.size());
  for (size_t i = 0; i < b.size() && i < a.size(); ++i) {
    if (b[i].empty()) continue;
    if (a[i].empty()) {
      a[i] = b[i];
      continue;
    }
    for (size_t p = 0; p < a[i].size() && p < b[i].size(); ++p) a[i][p] = a[i][p] && b[i][p];
  }
  return a;
}

std::string mask_path_for(const Camera& camera, const std::string& folder) {
  namespace fs = std::filesystem;
  const fs::path image(camera.image);
  fs::path path = fs::path(folder) / image.filename();
  std::error_code ec;
  if (!fs::exists(path, ec)) path = fs::path(folder) / (image.stem().string() + ".png");
  return path.string();
}

Result<std::vector<std::vector<uint8_t>>> load_masks(const std::vector<Camera>& cameras, const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return Status::error(folder + ": no such mask folder");
  std::vector<std::vector<uint8_t>> masks(cameras.size());
  std::vector<Status> status(cameras.size());
  tbb::parallel_for(size_t(0), cameras.size(), [&](size_t i) {
    const Camera& c = cameras[i];
    const fs::path path = mask_path_for(c, folder);
    std::error_code e;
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
