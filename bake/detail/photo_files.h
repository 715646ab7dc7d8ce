#pragma once
// Photos read from their files for the streamed bakes: bake_proxy_from_files over every camera,
// and each step of a sharded bake (sharded.h) over its own. Every header and mask file of the
// cameras is checked up front; then a photo is read when it is asked for, in bands through the
// image cache, split (frequency_split_rows) and masked, one at a time.

#include <memory>
#include <string>
#include <vector>

#include "bake/baker.h"
#include "bake/photo_cache.h"
#include "bake/relief.h"
#include "bake/pipeline.h"
#include "runtime/camera.h"
#include "runtime/status.h"

namespace machtex::detail {

// 8-bit sRGB luma of linear RGB pixels (`channels` floats each; 1 channel = grey).
LumaImage luma_of(const float* rgb, int width, int height, int channels);

class PhotoFiles {
 public:
  // Checks cameras [begin, end): each names an image that exists, decodes and has its camera's
  // size and, with a mask folder, has a mask file there. Errors name the file and the camera.
  static Result<std::unique_ptr<PhotoFiles>> open(const std::vector<Camera>& cameras, size_t begin, size_t end,
                                                   const PhotoFileOptions& files, const BakeOptions& options);

  // Camera i's photo (begin <= i < end), split and masked: its alpha channel (when it has one
  // and alpha masks are on) and its folder mask, intersected as intersect_masks does.
  Status read_split(size_t i, SplitPhoto* photo);
  // Camera i's photo as 8-bit sRGB luma (for the relief sweep, bake/relief.h), read in bands.
  Status read_luma(size_t i, LumaImage* out);

  size_t alpha_masks() const { return alpha_masks_; }  // cameras of the range masked by alpha
  bool masked() const { return alpha_masks_ > 0 || !files_.mask_folder.empty(); }

 private:
  PhotoFiles(const std::vector<Camera>& cameras, const PhotoFileOptions& files, const BakeOptions& options)
      : cameras_(cameras), files_(files), options_(options), cache_(files.cache_mb) {}
  const std::vector<Camera>& cameras_;
  PhotoFileOptions files_;
  BakeOptions options_;
  PhotoCache cache_;
  std::vector<bool> has_alpha_;  // per camera (false outside the range)
  size_t alpha_masks_ = 0;
  std::vector<uint8_t> alpha_;   // the photo's alpha mask, reused
};

}  // namespace machtex::detail
