// The machtex Python module (docs/python.md "Python"): the runtime's texture space as numpy arrays, the
// blend, seam strategies written in Python, the rasteriser, the metrics, the built-in scenes and
// the evaluation harness. This file: the module, its exception and the shared helpers.

#include <Python.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <vector>

#include "py_common.h"
#include "runtime/parallel.h"

namespace machtex::py {

std::string one_line(const std::string& message) {
  std::string line = message;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

void raise(const std::string& message) { throw Error(one_line(message)); }

pyb::object find_tool(const std::string& name) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  const pyb::object file = pyb::module_::import("machtex").attr("__file__");
  if (!file.is_none()) candidates.push_back(fs::path(file.cast<std::string>()).parent_path() / "machtex.libs" / "bin" / name);
  candidates.push_back(fs::path(name == "machtex" ? MACHTEX_BUILD_TOOL : MACHTEX_BUILD_PLAYER));
  if (const char* path = std::getenv("PATH")) {
    std::string dirs = path;
    for (size_t start = 0; start <= dirs.size();) {
      const size_t end = std::min(dirs.find(':', start), dirs.size());
      if (end > start) candidates.push_back(fs::path(dirs.substr(start, end - start)) / name);
      start = end + 1;
    }
  }
  std::error_code ec;
  for (const fs::path& c : candidates)
    if (fs::is_regular_file(c, ec) && access(c.c_str(), X_OK) == 0) return pyb::str(c.string());
  return pyb::none();
}

namespace {
// Both are touched with the GIL held only.
std::optional<pyb::error_already_set>& pending() {
  static std::optional<pyb::error_already_set> error;
  return error;
}
struct Call {
  pyb::object owner, asset;
};
std::vector<Call>& calls() {
  static std::vector<Call> stack;
  return stack;
}
bool g_interrupted = false;
}  // namespace

void set_pending_error(pyb::error_already_set&& error) {
  if (!pending()) pending().emplace(std::move(error));
}
bool has_pending_error() { return pending().has_value(); }
void clear_pending_error() { pending().reset(); }
void raise_pending_error() {
  if (!pending()) return;
  pyb::error_already_set error = std::move(*pending());
  pending().reset();
  throw error;
}

void check(const Status& status) {
  raise_pending_error();
  check_interrupt();
  if (!status) raise(status.message());
}

CallScope::CallScope(pyb::handle owner, pyb::handle asset) {
  calls().push_back({pyb::reinterpret_borrow<pyb::object>(owner), pyb::reinterpret_borrow<pyb::object>(asset)});
}
CallScope::~CallScope() { calls().pop_back(); }
pyb::object current_owner() { return calls().empty() ? pyb::object(pyb::none()) : calls().back().owner; }
pyb::object current_asset() { return calls().empty() ? pyb::object(pyb::none()) : calls().back().asset; }

pyb::array view(const pyb::dtype& dtype, std::vector<pyb::ssize_t> shape, std::vector<pyb::ssize_t> strides,
                const void* data, pyb::handle base, bool writeable) {
  size_t count = 1;
  for (pyb::ssize_t s : shape) count *= size_t(s);
  pyb::array a;
  if (base.is_none() || data == nullptr || count == 0) {
    // A copy (or an empty array): numpy owns it.
    a = pyb::array(dtype, shape, strides);
    if (count && data) {
      pyb::array src(dtype, shape, strides, data, pyb::capsule(data, [](void*) {}));
      a = pyb::array(pyb::module_::import("numpy").attr("array")(src, pyb::arg("copy") = true));
    }
  } else {
    a = pyb::array(dtype, shape, strides, data, base);
  }
  if (!writeable) a.attr("setflags")(pyb::arg("write") = false);
  return a;
}

Image to_image(const pyb::handle& obj, int channels, const char* what) {
  auto a = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
  if (!a) raise(std::string(what) + ": expected an image array of numbers, (height, width) or (height, width, channels)");
  const int nd = int(a.ndim());
  if (nd != 2 && nd != 3) raise(std::string(what) + ": expected (height, width) or (height, width, channels), not " +
                                std::to_string(nd) + " dimension(s)");
  const int h = int(a.shape(0)), w = int(a.shape(1)), c = nd == 3 ? int(a.shape(2)) : 1;
  if (h < 1 || w < 1 || c < 1 || c > 4) raise(std::string(what) + ": an image needs height, width >= 1 and 1 to 4 channels");
  if (channels > 0 && c != channels)
    raise(std::string(what) + ": expected " + std::to_string(channels) + " channel(s), not " + std::to_string(c));
  Image img(w, h, c);
  std::memcpy(img.pixels.data(), a.data(), img.pixels.size() * sizeof(float));
  return img;
}

pyb::array from_image(Image&& image, bool squeeze_grey) {
  const pyb::ssize_t h = image.height, w = image.width, c = image.channels;
  if (c == 1 && squeeze_grey) return adopt(std::move(image.pixels), {h, w});
  return adopt(std::move(image.pixels), {h, w, c});
}

std::vector<uint8_t> to_mask(const pyb::handle& obj, int width, int height, const char* what) {
  if (obj.is_none()) return {};
  auto a = pyb::array_t<uint8_t, pyb::array::c_style | pyb::array::forcecast>::ensure(
      pyb::module_::import("numpy").attr("not_equal")(obj, 0));
  if (!a || a.ndim() != 2 || a.shape(0) != height || a.shape(1) != width)
    raise(std::string(what) + ": expected a (" + std::to_string(height) + ", " + std::to_string(width) +
          ") mask (nonzero = inside) or None");
  return std::vector<uint8_t>(a.data(), a.data() + a.size());
}

pyb::array from_mask(std::vector<uint8_t>&& mask, int width, int height) {
  pyb::array a = adopt(std::move(mask), {height, width});
  return a.attr("astype")("bool");
}

namespace {
pyb::dtype make_dtype(std::vector<std::pair<const char*, const char*>> fields, std::vector<int> offsets, int itemsize) {
  pyb::list names, formats, offs;
  for (size_t i = 0; i < fields.size(); ++i) {
    names.append(fields[i].first);
    formats.append(fields[i].second);
    offs.append(offsets[i]);
  }
  pyb::dict spec;
  spec["names"] = names;
  spec["formats"] = formats;
  spec["offsets"] = offs;
  spec["itemsize"] = itemsize;
  return pyb::dtype::from_args(spec);
}
}  // namespace

pyb::dtype texel_dtype() {
  return make_dtype({{"texel", "<u4"}, {"position", "(3,)<f4"}, {"normal", "(2,)<i2"}, {"flags", "<u2"}, {"reserved", "<u2"}},
                    {0, 4, 16, 20, 22}, 24);
}
pyb::dtype sample8_dtype() {
  return make_dtype({{"camera", "<u2"}, {"t_n", "(3,)u1"}, {"t_m", "(3,)i1"}, {"weight", "u1"}, {"reserved", "u1"}},
                    {0, 2, 5, 8, 9}, 10);
}
pyb::dtype sample_half_dtype() {
  return make_dtype({{"camera", "<u2"}, {"weight", "<u2"}, {"t_n", "(3,)<f2"}, {"t_m", "(3,)<f2"}}, {0, 2, 4, 10}, 16);
}
pyb::dtype seam_crossing_dtype() {
  return make_dtype({{"x", "<i4"}, {"y", "<i4"}, {"chart", "<u4"}, {"target_chart", "<u4"}, {"target", "(2,)<f4"},
                     {"rotation", "(2,)<f4"}},
                    {0, 4, 8, 12, 16, 24}, 32);
}
pyb::dtype gutter_dtype() { return make_dtype({{"texel", "<u4"}, {"source", "<u4"}}, {0, 4}, 8); }
pyb::dtype voxel_brick_dtype() {
  return make_dtype({{"x", "<i4"}, {"y", "<i4"}, {"z", "<i4"}, {"first", "<u4"}, {"occupancy", "(8,)<u8"}}, {0, 4, 8, 12, 16},
                    80);
}
pyb::dtype candidate_dtype() {
  return make_dtype({{"sample", "(2,)<u4"}, {"weight", "(2,)<f4"}, {"camera", "(2,)<u2"}, {"t_m", "(2,3)<f4"}},
                    {0, 8, 16, 20}, 44);
}

// py_common.h
std::shared_ptr<DrawMesh> draw_mesh_from(const pyb::object& mesh) {
  if (mesh.is_none()) return nullptr;
  if (!pyb::isinstance<pyb::tuple>(mesh) || pyb::len(mesh) != 2) raise("mesh: expected (positions (n, 3), indices (m, 3))");
  const pyb::tuple t = pyb::reinterpret_borrow<pyb::tuple>(mesh);
  auto p = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(t[0]);
  auto i = pyb::array_t<int64_t, pyb::array::c_style | pyb::array::forcecast>::ensure(t[1]);
  if (!p || p.ndim() != 2 || p.shape(1) != 3) raise("mesh: positions must be an (n, 3) array");
  if (!i || i.ndim() != 2 || i.shape(1) != 3 || i.shape(0) == 0) raise("mesh: indices must be an (m, 3) array, m > 0");
  auto out = std::make_shared<DrawMesh>();
  for (pyb::ssize_t v = 0; v < p.shape(0); ++v) {
    const glm::vec3 q(p.at(v, 0), p.at(v, 1), p.at(v, 2));
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) raise("mesh: position " + std::to_string(v) + " is not finite");
    out->positions.push_back(q);
  }
  for (pyb::ssize_t k = 0; k < i.size(); ++k) {
    const int64_t v = i.data()[k];
    if (v < 0 || v >= p.shape(0)) raise("mesh: index " + std::to_string(v) + " names no position");
    out->indices.push_back(uint32_t(v));
  }
  return out;
}

bool interrupted_progress(const char*, float) {
  if (g_interrupted) return false;
  // Only a thread that holds the GIL (the caller's, which keeps it during machtex calls) asks;
  // worker threads must not wait for it.
  if (!PyGILState_Check()) return true;
  if (PyErr_CheckSignals() != 0) {
    g_interrupted = true;
    return false;
  }
  return true;
}

void check_interrupt() {
  if (!g_interrupted) return;
  g_interrupted = false;
  throw pyb::error_already_set();
}

}  // namespace machtex::py

PYBIND11_MODULE(machtex, m) {
  namespace mp = machtex::py;
  m.doc() =
      "machtex: view-dependent texture mapping with frequency-dependent interpolation, in texture space.\n\n"
      "The runtime's texture space as numpy arrays (zero-copy views of a loaded asset), the per-view\n"
      "blend (nearest, linear, fdi, fdi-paper), seam strategies written in Python (subclass\n"
      "SeamStrategy), the playback object, the software rasteriser, the Mach band metric and the other\n"
      "figures, capture of the built-in scenes and the evaluation harness (experiment), with the same\n"
      "code as the C++ tools. Conventions (docs/method.md 'Conventions'): metres; colours in linear light\n"
      "unless a name says sRGB; atlas texel (x, y) has index y * atlas_width + x, row 0 at the top;\n"
      "cameras in the OpenCV/COLMAP convention. Every failure machtex detects raises machtex.Error\n"
      "with the one-line message the command-line tools print.";
  static pybind11::exception<mp::Error> error(m, "Error", PyExc_RuntimeError);
  error.doc() = "A failure machtex reports: a missing or corrupt file, a bad option or array, a strategy's bad answer.";
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const mp::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  m.attr("__version__") = MACHTEX_VERSION;  // the project's one version (CMakeLists.txt)
  m.def(
      "tool_path",
      [](const std::string& name) -> pybind11::object {
        if (name != "machtex" && name != "machtex-play") mp::raise("tool_path: 'machtex' or 'machtex-play', not '" + name + "'");
        return mp::find_tool(name);
      },
      pybind11::arg("name") = "machtex",
      "The path of a machtex tool ('machtex' or 'machtex-play'), or None: next to the installed module\n"
      "(machtex.libs/bin, where pip puts them), in the build tree the module was built in, or on PATH.");
  m.def("set_threads", &machtex::set_runtime_threads, pybind11::arg("threads"),
        "Worker threads of the runtime's and the metrics' loops (0 = all cores). Results never depend on it.");
  m.def("threads", &machtex::runtime_threads, "Worker threads in use.");
  mp::bind_asset(m);
  mp::bind_blend(m);
  mp::bind_strategy(m);
  mp::bind_eval(m);
}
