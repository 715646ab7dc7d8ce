#include "bake/silhouette.h"

#include <cmath>

#include "bake/image_filters.h"
#include "runtime/io/image_io.h"

namespace machtex {

namespace {

Status check_size(const std::string& path, const Image& img, const Camera& camera) {
  if (img.width == camera.width && img.height == camera.height) return Status::ok();
  return Status::error(path + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                       " but camera '" + camera.name + "' says " + std::to_string(camera.width) + "x" +
                       std::to_string(camera.height));
}

}  // namespace

Status validate(const SilhouetteOptions& o) {
  if (!(o.threshold >= 0.f && o.threshold < 1.f)) return Status::error("threshold must be in [0, 1)");
  if (o.dilate < 0) return Status::error("dilate must not be negative");
  if (o.erode < 0) return Status::error("erode must not be negative");
  return Status::ok();
}

std::vector<uint8_t> dilate_disc(const std::vector<uint8_t>& mask, int width, int height, int radius) {
  std::vector<uint8_t> out(mask.size());
  if (radius <= 0) {
    for (size_t i = 0; i < mask.size(); ++i) out[i] = mask[i] != 0;
    return out;
  }
  const std::vector<float> d = distance_transform(mask, width, height, float(radius) + 1.f);
  for (size_t i = 0; i < mask.size(); ++i) out[i] = d[i] <= float(radius);
  return out;
}

std::vector<uint8_t> erode_disc(const std::vector<uint8_t>& mask, int width, int height, int radius) {
  std::vector<uint8_t> background(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) background[i] = mask[i] == 0;
  const std::vector<uint8_t> grown = dilate_disc(background, width, height, radius);
  std::vector<uint8_t> out(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) out[i] = !grown[i];
  return out;
}

std::vector<uint8_t> threshold_silhouette(const Image& photo, const SilhouetteOptions& o) {
  std::vector<uint8_t> mask(photo.pixel_count());
  const int colour = photo.channels >= 3 ? 3 : 1;
  // Compare in linear light against the threshold decoded once: the same decision as encoding
  // every pixel (the transfer function is monotonic), for luma up to its definition on encoded
  // values, which is kept here.
  const float linear_threshold = srgb_to_linear(o.threshold);
  for (size_t p = 0; p < mask.size(); ++p) {
    const float* px = &photo.pixels[p * size_t(photo.channels)];
    if (colour == 1) {
      mask[p] = px[0] > linear_threshold;
    } else if (o.channel == SilhouetteChannel::max) {
      mask[p] = std::max({px[0], px[1], px[2]}) > linear_threshold;
    } else {
      mask[p] = luma709(linear_to_srgb(px[0]), linear_to_srgb(px[1]), linear_to_srgb(px[2])) > o.threshold;
    }
  }
  mask = dilate_disc(mask, photo.width, photo.height, o.dilate);
  return erode_disc(mask, photo.width, photo.height, o.erode);
}

Result<std::vector<uint8_t>> photo_silhouette(const std::string& path, const Camera& camera,
                                              const SilhouetteOptions& options) {
  auto photo = read_image_linear(path);
  if (!photo) return Status::error(photo.message() + " (camera '" + camera.name + "')");
  MACHTEX_RETURN_IF_ERROR(check_size(path, *photo, camera));
  return threshold_silhouette(*photo, options);
}

Result<std::vector<uint8_t>> read_silhouette_mask(const std::string& path, const Camera& camera) {
  auto img = read_image_linear(path);
  if (!img) return Status::error(img.message() + " (mask of camera '" + camera.name + "')");
  MACHTEX_RETURN_IF_ERROR(check_size(path, *img, camera));
  std::vector<uint8_t> mask(img->pixel_count(), 0);
  const int colour = img->channels == 4 ? 3 : img->channels == 2 ? 1 : img->channels;  // alpha ignored
  for (size_t p = 0; p < mask.size(); ++p)
    for (int c = 0; c < colour; ++c)
      if (img->pixels[p * size_t(img->channels) + c] > 0.f) mask[p] = 1;
  return mask;
}

}  // namespace machtex
