#pragma once
// The project's camera file (JSON), docs/cameras.md "Camera file (JSON)". Image paths inside the file are
// relative to the file's folder; read_camera_json resolves them, write_camera_json writes them
// relative to the output file's folder when they lie below it.
//
// {"cameras": [{"name": "photo_00", "image": "photos/photo_00.png", "width": 1024, "height": 768,
//               "K": [[fx, skew, cx], [0, fy, cy], [0, 0, 1]],
//               "R": [[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]],   world-to-camera
//               "t": [t1, t2, t3],
//               "distortion": {"k1": 0, "k2": 0, "p1": 0, "p2": 0, "k3": 0, ...}}]}  (optional)

#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex {

struct CameraSet {
  std::vector<Camera> cameras;
  std::string folder;  // the folder the file was read from (image paths are resolved against it)
};

// Parses and validates (every key present with the right type, finite numbers, R orthonormal,
// unique names). Errors name the file, the camera and the key.
Result<CameraSet> read_camera_json(const std::string& path);
Result<CameraSet> parse_camera_json(const std::string& text, const std::string& name,
                                    const std::string& folder);
Status write_camera_json(const std::string& path, const std::vector<Camera>& cameras);

// Index of the camera called `name`, or -1.
int find_camera(const std::vector<Camera>& cameras, const std::string& name);

}  // namespace machtex
