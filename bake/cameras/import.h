#pragma once
// Camera files from other tools, converted to machtex's camera model (runtime/camera.h) on the
// way in. read_cameras picks the reader by extension and content; each format is one reader.
//
// Middlebury multi-view stereo (`*_par.txt`, Seitz et al. 2006): the first line is the camera
// count, then one line per image: `name k11 k12 k13 k21 k22 k23 k31 k32 k33 r11 .. r33 t1 t2 t3`,
// P = K [R | t], R world-to-camera, image origin top-left, x right, y down. Its K has the centre
// of the top-left pixel at (0, 0), so cx and cy gain 0.5 (docs/method.md "Conventions"); k12 is the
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

// Writes a Middlebury file (cx, cy back to its pixel-centre convention; no distortion).
Status write_middlebury_cameras(const std::string& par_path, const std::vector<Camera>& cameras);

// Every camera format machtex reads and writes (bake/cameras/formats.h has the foreign ones).
enum class CameraFormat { json, colmap, nerf, bundler, middlebury };
const char* to_string(CameraFormat format);  // "json", "colmap", "nerf", "bundler", "middlebury"
bool parse_camera_format(const std::string& text, CameraFormat* out);

// The format of an existing camera path, from its name and content: a folder, or a COLMAP
// cameras/images .txt/.bin file -> colmap; `bundle.out` or a first line "# Bundle file" ->
// bundler; JSON with a "frames" array -> nerf, with "cameras" -> json; a first line that is a bare
// count -> middlebury. Errors name the path and list the formats.
Result<CameraFormat> detect_camera_format(const std::string& path);

// Reads any of the formats (`format` "auto" = detect_camera_format). Image paths come out
// resolved (absolute or relative to the working folder). Errors name the file.
Result<std::vector<Camera>> read_cameras(const std::string& path, const std::string& format = "auto");

// Writes `cameras` as `format`; "auto" picks it from the output name: a name ending in
// "transforms.json" -> nerf, other .json -> json, .out -> bundler, _par.txt -> middlebury, a
// folder (no extension) or cameras.txt -> colmap text. Errors name the file and what the format
// cannot store (e.g. skew in COLMAP, k3 in transforms.json).
Status write_cameras(const std::string& path, const std::vector<Camera>& cameras, const std::string& format = "auto");

}  // namespace machtex
