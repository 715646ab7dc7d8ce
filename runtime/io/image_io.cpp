#include "runtime/io/image_io.h"

#include <algorithm>
#include <filesystem>
#include <memory>

#include <OpenImageIO/imageio.h>

#include "runtime/file_util.h"

namespace machtex {

namespace {

bool is_float_format(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == ".exr" || ext == ".hdr";
}

Status write_pixels(const std::string& path, const Image& img, bool encode_srgb) {
  if (img.empty()) return Status::error(path + ": cannot write an empty image");
  const bool as_float = is_float_format(path);
  const std::string tmp = temporary_path_for(path) + lower_extension(path);
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return Status::error(path + ": no image writer for this file type");
  OIIO::ImageSpec spec(img.width, img.height, img.channels, as_float ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
  if (!as_float && encode_srgb) spec.attribute("oiio:ColorSpace", "sRGB");
  if (img.channels == 2 || img.channels == 4) {
    spec.alpha_channel = img.channels - 1;
    spec.attribute("oiio:UnassociatedAlpha", 1);  // straight alpha: colour is written as it is
  }
  if (!out->open(tmp, spec)) {
    return Status::error(path + ": cannot create (" + out->geterror() + ")");
  }
  bool ok;
  if (as_float) {
    ok = out->write_image(OIIO::TypeDesc::FLOAT, img.pixels.data());
  } else {
    std::vector<uint8_t> bytes(img.pixels.size());
    for (size_t i = 0; i < bytes.size(); ++i) {
      const int c = int(i % img.channels);
      float v = std::clamp(img.pixels[i], 0.f, 1.f);
      // Alpha is never sRGB-encoded.
      if (encode_srgb && !(img.channels == 4 && c == 3)) {
        bytes[i] = linear_to_srgb8(v);
      } else {
        bytes[i] = uint8_t(v * 255.f + 0.5f);
      }
    }
    ok = out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
  }
  ok = out->close() && ok;
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return Status::error(path + ": write failed (" + out->geterror() + ")");
  }
  return commit_temporary(tmp, path);
}

}  // namespace

Status write_image_linear(const std::string& path, const Image& linear) {
  return write_pixels(path, linear, true);
}

Status write_image_raw8(const std::string& path, const Image& values) {
  return write_pixels(path, values, false);
}

}  // namespace machtex
