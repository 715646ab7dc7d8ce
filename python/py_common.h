#pragma once
// Shared helpers of the Python module's translation units: the exception, numpy views and
// copies, and the bookkeeping that lets arrays handed to a Python strategy point into C++ memory
// safely (the owner stack) and lets a Python strategy's exception travel back through the
// runtime as a Status and out again as itself (the pending error).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "runtime/image.h"
#include "runtime/io/draw_mesh.h"
#include "runtime/status.h"

namespace machtex::py {

namespace pyb = pybind11;

// machtex.Error: every failure machtex reports (a Status), with the message the command-line
// tools print (one line).
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
std::string one_line(const std::string& message);
[[noreturn]] void raise(const std::string& message);
// Raises the pending Python error of a strategy if there is one, else `status`'s message if it
// failed.
void check(const Status& status);
template <class T>
T take(Result<T> result) {
  if (!result) check(result.status());
  return std::move(result).value();
}

// The Python error a strategy raised inside a C++ call (kept until the call returns).
void set_pending_error(pyb::error_already_set&& error);
bool has_pending_error();
void raise_pending_error();  // rethrows it (and clears it) if there is one
void clear_pending_error();

// The Python objects a strategy's callbacks need: the one that owns the C++ memory it is being
// shown (a Playback, a SeamBlender, an Experiment: arrays handed to the strategy keep it alive)
// and the Python Asset being played. Set for the duration of a call by CallScope.
class CallScope {
 public:
  CallScope(pyb::handle owner, pyb::handle asset);
  ~CallScope();
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;
};
pyb::object current_owner();  // None outside a CallScope
pyb::object current_asset();  // None outside a CallScope

// A read-only numpy view of `count` records of `dtype` at `data` (itemsize = sizeof), with
// `shape` (default {count}), keeping `base` alive. Copies when base is None.
pyb::array view(const pyb::dtype& dtype, std::vector<pyb::ssize_t> shape, std::vector<pyb::ssize_t> strides,
                const void* data, pyb::handle base, bool writeable = false);
template <class T>
pyb::array view_of(const T* data, std::vector<pyb::ssize_t> shape, pyb::handle base, bool writeable = false) {
  std::vector<pyb::ssize_t> strides(shape.size());
  pyb::ssize_t s = sizeof(T);
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = s;
    s *= shape[i];
  }
  return view(pyb::dtype::of<T>(), std::move(shape), std::move(strides), data, base, writeable);
}
// A numpy array that takes over `values` (no copy), with `shape`.
template <class T>
pyb::array adopt(std::vector<T>&& values, std::vector<pyb::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  pyb::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return pyb::array_t<T>(shape, owned->data(), free_it);
}

// numpy -> Image (a copy; float32, C order): (H, W) or (H, W, C); `channels` > 0 requires that
// many (3 accepts (H, W, 3) only). `what` names the argument in errors.
Image to_image(const pyb::handle& array, int channels, const char* what);
// Image -> numpy (H, W, C), or (H, W) for one channel; takes over the pixels.
pyb::array from_image(Image&& image, bool squeeze_grey = true);
// A mask argument: None (empty = everywhere) or (H, W) of bool/integers, nonzero = inside.
std::vector<uint8_t> to_mask(const pyb::handle& array, int width, int height, const char* what);
pyb::array from_mask(std::vector<uint8_t>&& mask, int width, int height);

// The structured dtypes of runtime/ASSET_FORMAT.md's records (and blend.h's TmCandidate).
pyb::dtype texel_dtype();
pyb::dtype sample8_dtype();
pyb::dtype sample_half_dtype();
pyb::dtype seam_crossing_dtype();
pyb::dtype gutter_dtype();
pyb::dtype voxel_brick_dtype();
// A mesh of one's own for a volume asset (PlaybackOptions::mesh): None, or (positions (n, 3)
// float, indices (m, 3) integer), copied; a bad array raises machtex.Error.
std::shared_ptr<DrawMesh> draw_mesh_from(const pyb::object& mesh);
pyb::dtype candidate_dtype();

// A ProgressFn that cancels on Ctrl-C (PyErr_CheckSignals), so long calls stay interruptible.
// After the call, check_interrupt() raises the KeyboardInterrupt.
bool interrupted_progress(const char*, float);
void check_interrupt();

// The path of machtex tool `name` (module tool_path), or None.
pyb::object find_tool(const std::string& name);

void bind_asset(pyb::module_& m);
void bind_blend(pyb::module_& m);
void bind_strategy(pyb::module_& m);
void bind_eval(pyb::module_& m);

}  // namespace machtex::py
