#pragma once
// Camera formats of structure-from-motion and NeRF tools (bake/cameras/import.h picks
// among them), converted on the way in to
// machtex's camera model (runtime/camera.h: x_c = R X + t, +z forward, +y down, pixel origin at
// the top-left corner of the top-left pixel) and back on the way out.
//
// - COLMAP sparse models: cameras.txt + images.txt, or cameras.bin + images.bin, in one folder.
//   Camera models SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV (COLMAP's
//   pixel convention is machtex's; its distortion models are OpenCV's radial/tangential/rational
//   terms). Images: world-to-camera quaternion (qw qx qy qz) and translation.
// - NeRF / instant-ngp transforms.json: camera_angle_x or fl_x/fl_y, cx/cy, w/h, k1 k2 p1 p2
//   (top level, or overridden per frame), per frame `file_path` and `transform_matrix`, a 4x4
//   camera-to-world matrix in OpenGL axes (+x right, +y up, looking down -z). cx, cy are read in
//   machtex's convention (image centre = w/2, h/2); a file without them gets the centre.
// - Bundler v0.3 bundle.out with its list.txt: per camera f k1 k2, R, t with the camera looking
//   down -z and +y up, pixel coordinates centred on the image; cameras with f = 0 (not
//   registered) are skipped and counted.
//
// Image paths: relative to the model's folder (COLMAP: `image_root`, by default the folder's
// parent `images/` when it exists, else the folder itself). Image sizes not in the file are read
// from the image headers. Errors name the file, the line or record, and the problem.

#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

// COLMAP: `path` is the model folder or one of its cameras/images files.
Result<std::vector<Camera>> read_colmap(const std::string& path, const std::string& image_root = "");
Status write_colmap_text(const std::string& folder, const std::vector<Camera>& cameras);

Result<std::vector<Camera>> read_nerf_transforms(const std::string& path);
Status write_nerf_transforms(const std::string& path, const std::vector<Camera>& cameras);

// Bundler: `path` is bundle.out; `list` its list.txt (default: list.txt beside it).
Result<std::vector<Camera>> read_bundler(const std::string& path, const std::string& list = "",
                                         size_t* skipped = nullptr);
Status write_bundler(const std::string& path, const std::vector<Camera>& cameras);

}  // namespace machtex
