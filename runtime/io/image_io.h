#pragma once
// Image files through OpenImageIO, kept behind this header (no OIIO types outside), shared by the
// baker's tools and by the player, which writes its frames through it. OpenImageIO lives in a
// plugin loaded on the first call (runtime/io/detail/image_plugin.h): a process that reads and
// writes no image never maps it. Where the plugin cannot be loaded every call returns an error
// naming the file, the plugin and why.
// Reading decodes to linear-light float: 8/16-bit files are taken as sRGB-encoded unless their
// metadata says linear; float formats are linear; alpha is never decoded. Writing encodes sRGB for
// 8/16-bit formats and writes linear floats for EXR, through a temporary file renamed into place.
// A 2- or 4-channel image's last channel is straight (not premultiplied) alpha, as PNG and TIFF
// store it.

#include <string>

#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

// channels: 0 = keep the file's (grey, RGB, RGBA), or 1, 3 or 4 to convert.
Result<Image> read_image_linear(const std::string& path, int channels = 0);
// Image size without decoding the pixels.
Status read_image_size(const std::string& path, int* width, int* height);

// Writes a linear-light image: PNG/JPEG/TIFF sRGB-encoded 8-bit, EXR as float.
Status write_image_linear(const std::string& path, const Image& linear);
// Writes values as they are (already encoded, or data such as masks), 8-bit, clamped to [0, 1].
Status write_image_raw8(const std::string& path, const Image& values);

}  // namespace machtex
