#include "bake/image_read.h"

#include <filesystem>
#include <memory>

#include <OpenImageIO/imageio.h>

namespace machtex {

Status read_image_size(const std::string& path, int* width, int* height) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  auto in = OIIO::ImageInput::open(path);
  if (!in) return Status::error(path + ": cannot read image (" + OIIO::geterror() + ")");
  *width = in->spec().width;
  *height = in->spec().height;
  in->close();
  return Status::ok();
}

Result<Image> read_image_linear(const std::string& path, int channels) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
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
