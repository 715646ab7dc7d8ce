#pragma once
// Image writing for the player and the tools, through OpenImageIO kept behind this header (no OIIO
// types outside). Writing encodes sRGB for 8/16-bit formats and writes linear floats for EXR; writes
// go through a temporary file renamed into place. A 2- or 4-channel image's last channel is straight
// (not premultiplied) alpha. Reading photographs is the baker's business
// (bake/image_read.h): the runtime only ever writes images.

#include <string>

#include "runtime/image.h"
#include "runtime/status.h"

namespace machtex {

// Writes a linear-light image: PNG/JPEG/TIFF sRGB-encoded 8-bit, EXR as float.
Status write_image_linear(const std::string& path, const Image& linear);
// Writes values as they are (already encoded, or data such as masks), 8-bit, clamped to [0, 1].
Status write_image_raw8(const std::string& path, const Image& values);

}  // namespace machtex
