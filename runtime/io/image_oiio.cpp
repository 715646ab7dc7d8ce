// The image file plugin (runtime/io/detail/image_plugin.h): image files and the photographs'
// strip cache through OpenImageIO. Reading and writing as runtime/io/image_io.h says; the strip
// cache as bake/photo_cache.h says.

#include <algorithm>
#include <filesystem>
#include <memory>
#include <vector>

#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "runtime/file_util.h"
#include "runtime/io/detail/image_plugin.h"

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

Status oiio_write_image_linear(const std::string& path, const Image& linear) {
  return write_pixels(path, linear, true);
}

Status oiio_write_image_raw8(const std::string& path, const Image& values) {
  return write_pixels(path, values, false);
}

Status oiio_read_image_size(const std::string& path, int* width, int* height) {
  MACHTEX_RETURN_IF_ERROR(check_image_file(path));
  auto in = OIIO::ImageInput::open(path);
  if (!in) return Status::error(path + ": cannot read image (" + OIIO::geterror() + ")");
  *width = in->spec().width;
  *height = in->spec().height;
  in->close();
  return Status::ok();
}

Result<Image> oiio_read_image_linear(const std::string& path, int channels) {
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

// OIIO's message, on one line (it may hold several; the first says what is wrong).
std::string cache_error(OIIO::ImageCache* cache) {
  std::string e = cache->geterror();
  if (e.empty()) e = OIIO::geterror();
  const size_t newline = e.find('\n');
  return newline == std::string::npos ? e : e.substr(0, newline);
}

// As read_image_linear: float formats and files tagged linear are linear.
bool is_linear(const OIIO::ImageSpec& spec) {
  const std::string colorspace = spec.get_string_attribute("oiio:ColorSpace");
  return spec.format.is_floating_point() || colorspace == "Linear" || colorspace == "linear";
}

// PhotoCache's backend over OIIO's ImageCache: untiled files (JPEG, PNG, most TIFFs) as
// full-width strips of 64 rows, in file order.
class OiioPhotoStrips final : public detail::PhotoStrips {
 public:
  explicit OiioPhotoStrips(size_t memory_mb) : cache_(OIIO::ImageCache::create(/*shared=*/false)) {
    cache_->attribute("max_memory_MB", float(memory_mb));
    cache_->attribute("autotile", 64);
    cache_->attribute("autoscanline", 1);
    cache_->attribute("max_open_files", 8);
    // Straight alpha, as read_image_linear reads it (colour not premultiplied).
    cache_->attribute("unassociatedalpha", 1);
  }
  ~OiioPhotoStrips() override { OIIO::ImageCache::destroy(cache_); }

  Result<Info> info(const std::string& path) override {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
    OIIO::ImageSpec spec;
    if (!cache_->get_imagespec(OIIO::ustring(path), spec, 0, 0, /*native=*/true)) {
      const std::string err = cache_error(cache_);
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

  Status read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha) override;

  void release(const std::string& path) override { cache_->invalidate(OIIO::ustring(path), /*force=*/true); }

 private:
  OIIO::ImageCache* cache_;
  std::vector<uint8_t> bytes_;  // a band in the file's channels (8-bit files)
  std::vector<float> values_;   // (other files)
};

Status OiioPhotoStrips::read_rows(const std::string& path, int y0, int y1, float* rgb, uint8_t* alpha) {
  OIIO::ImageSpec spec;
  const OIIO::ustring name(path);
  if (!cache_->get_imagespec(name, spec, 0, 0, /*native=*/true))
    return Status::error(path + ": cannot read image (" + cache_error(cache_) + ")");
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
  if (u8) bytes_.resize(n * size_t(ch));
  else values_.resize(n * size_t(ch));
  if (!cache_->get_pixels(name, 0, 0, 0, w, y0, y1, 0, 1, 0, ch, u8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT,
                          u8 ? static_cast<void*>(bytes_.data()) : static_cast<void*>(values_.data())))
    return Status::error(path + ": cannot decode image (" + cache_error(cache_) + ")");
  float raw[256], lin[256];
  if (u8) {
    uint8_t all[256];
    for (int v = 0; v < 256; ++v) all[v] = uint8_t(v);
    OIIO::convert_pixel_values(OIIO::TypeDesc::UINT8, all, OIIO::TypeDesc::FLOAT, raw, 256);
    for (int v = 0; v < 256; ++v) lin[v] = linear ? raw[v] : srgb_to_linear(raw[v]);
  }
  const std::vector<uint8_t>& bytes = bytes_;
  const std::vector<float>& values = values_;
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

std::unique_ptr<detail::PhotoStrips> oiio_photo_strips(size_t memory_mb) {
  return std::make_unique<OiioPhotoStrips>(memory_mb);
}

}  // namespace

}  // namespace machtex

extern "C" const machtex::detail::ImagePlugin* machtex_image_plugin_v1() {
  static const machtex::detail::ImagePlugin plugin = [] {
    machtex::detail::ImagePlugin p;
    p.read_image_linear = machtex::oiio_read_image_linear;
    p.read_image_size = machtex::oiio_read_image_size;
    p.write_image_linear = machtex::oiio_write_image_linear;
    p.write_image_raw8 = machtex::oiio_write_image_raw8;
    p.photo_strips = machtex::oiio_photo_strips;
    return p;
  }();
  return &plugin;
}
