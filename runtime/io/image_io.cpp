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

// The image file at `path`, or why there is none. OpenImageIO, given a folder, tries every
// format's reader on it, and libheif's asks for a buffer of the folder's bogus stream size and
// clears it (over 10 s in the sanitizer build). A name with a NUL byte is cut short there by the
// system and names another file or folder (its prefix), so it is refused outright.
Status check_image_file(const std::string& path) {
  if (path.find('\0') != std::string::npos) {
    std::string shown = path;
    std::replace(shown.begin(), shown.end(), '\0', '?');
    return Status::error(shown + ": the image path contains a NUL byte");
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  if (!std::filesystem::is_regular_file(path, ec)) return Status::error(path + ": not an image file (a folder?)");
  return Status::ok();
}

}  // namespace

Status write_image_linear(const std::string& path, const Image& linear) {
  return write_pixels(path, linear, true);
}

Status write_image_raw8(const std::string& path, const Image& values) {
  return write_pixels(path, values, false);
}

Status read_image_size(const std::string& path, int* width, int* height) {
  MACHTEX_RETURN_IF_ERROR(check_image_file(path));
  auto in = OIIO::ImageInput::open(path);
  if (!in) return Status::error(path + ": cannot read image (" + OIIO::geterror() + ")");
  *width = in->spec().width;
  *height = in->spec().height;
  in->close();
  return Status::ok();
}

Result<Image> read_image_linear(const std::string& path, int channels) {
  MACHTEX_RETURN_IF_ERROR(check_image_file(path));
  // Colour exactly as stored: no premultiplication by alpha (PNG and TIFF store straight alpha;
  // OIIO would otherwise associate it, darkening or zeroing what lies under transparent pixels).
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    std::string err = OIIO::geterror();
    return Status::error(path + ": cannot read image" + (err.empty() ? "" : " (" + err + ")"));
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    return Status::error(path + ": image has no pixels");
  Image file(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, file.pixels.data())) {
    return Status::error(path + ": cannot decode image (" + in->geterror() + ")");
  }
  const bool is_float = spec.format.is_floating_point();
  const std::string colorspace = spec.get_string_attribute("oiio:ColorSpace");
  const bool linear = is_float || colorspace == "Linear" || colorspace == "linear";
  in->close();
  const int alpha = spec.alpha_channel;
  if (!linear) {
    for (size_t i = 0; i < file.pixels.size(); ++i)
      if (int(i % file.channels) != alpha) file.pixels[i] = srgb_to_linear(file.pixels[i]);
  }
  const int want = channels == 0 ? file.channels : channels;
  if (want == file.channels) return file;
  if (want != 1 && want != 3 && want != 4) return Status::error(path + ": unsupported channel request");
  Image out(file.width, file.height, want);
  for (size_t p = 0; p < file.pixel_count(); ++p) {
    const float* s = &file.pixels[p * file.channels];
    float rgb[3], a = 1.f;
    if (file.channels >= 3) {
      rgb[0] = s[0]; rgb[1] = s[1]; rgb[2] = s[2];
      if (file.channels >= 4) a = s[3];
    } else {
      rgb[0] = rgb[1] = rgb[2] = s[0];
      if (file.channels == 2) a = s[1];
    }
    float* d = &out.pixels[p * want];
    if (want == 1) {
      d[0] = luma709(rgb[0], rgb[1], rgb[2]);
    } else {
      d[0] = rgb[0]; d[1] = rgb[1]; d[2] = rgb[2];
      if (want == 4) d[3] = a;
    }
  }
  return out;
}

}  // namespace machtex
