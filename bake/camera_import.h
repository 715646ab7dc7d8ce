#pragma once
// Camera files from other tools, converted to machtex's camera model (runtime/camera.h) on the
// way in. read_cameras picks the reader by extension and content; each format is one reader.
//
// Middlebury multi-view stereo (`*_par.txt`, Seitz et al. 2006): the first line is the camera
// count, then one line per image: `name k11 k12 k13 k21 k22 k23 k31 k32 k33 r11 .. r33 t1 t2 t3`,
// P = K [R | t], R world-to-camera, image origin top-left, x right, y down. Its K has the centre
// of the top-left pixel at (0, 0), so cx and cy gain 0.5 (DESIGN.md "Conventions"); k12 is the
// skew. The camera is named after the image file without its extension.

#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

// Image paths are resolved against the file's folder; width and height come from the images'
// headers (no pixels are decoded). Errors name the file and line: a bad or disagreeing count, a
// line with too few or malformed numbers, a K whose last row is not (0, 0, 1), an R that is not a
// rotation, a missing or unreadable image, a repeated name.
Result<std::vector<Camera>> read_middlebury_cameras(const std::string& par_path);

// Any camera file machtex reads: the project's JSON (runtime/io/camera_json.h; a `.json` name or
// text starting with '{') or Middlebury (a file whose first line is a bare count, as `*_par.txt`).
// Errors name the file. New formats add one reader and one test here.
Result<std::vector<Camera>> read_cameras(const std::string& path);

}  // namespace machtex
