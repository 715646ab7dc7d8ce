#pragma once
// Reading images through OpenImageIO, kept behind this header (no OIIO types outside). Pixels are
// decoded to linear-light float: 8/16-bit files are taken as sRGB-encoded unless their metadata
// says linear; float formats are linear; alpha is never decoded. Alpha is straight (colour is not
// premultiplied), as PNG and TIFF store it.

#include <string>

#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

// channels: 0 = keep the file's (grey, RGB, RGBA), or 1, 3 or 4 to convert.
Result<Image> read_image_linear(const std::string& path, int channels = 0);
// Image size without decoding the pixels.
Status read_image_size(const std::string& path, int* width, int* height);

}  // namespace machtex
