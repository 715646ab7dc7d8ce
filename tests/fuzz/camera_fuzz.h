#pragma once
// Shared by the camera format targets: the scratch folder holds two small photos, a.png and
// b.png (4x3), so that an input whose cameras name them gets past the image checks (existence,
// size) to the validation behind them. The seeds name them.

#include <cstdlib>
#include <string>
#include <vector>

#include "runtime/camera.h"
#include "runtime/check.h"
#include "runtime/image.h"
#include "runtime/io/image_io.h"
#include "tests/fuzz/fuzz_util.h"

namespace machtex::fuzz {

inline const std::string& camera_folder() {
  static const std::string folder = [] {
    const std::string path = ScratchFolder::path();
    for (const char* name : {"/a.png", "/b.png"})
      if (!write_image_raw8(path + name, Image(4, 3, 3, 0.5f))) std::abort();
    return path;
  }();
  return folder;
}

// What every camera reader promises: an error with a message, or valid cameras.
inline void check_cameras(const Result<std::vector<Camera>>& cameras) {
  report(cameras.is_ok() ? "read " + std::to_string(cameras->size()) + " cameras" : cameras.message());
  if (!cameras.is_ok()) {
    MACHTEX_CHECK(!cameras.message().empty());
    return;
  }
  MACHTEX_CHECK(!cameras->empty());
  for (const Camera& c : *cameras) MACHTEX_CHECK(validate(c).is_ok());
}

}  // namespace machtex::fuzz
