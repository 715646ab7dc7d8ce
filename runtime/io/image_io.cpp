// image_io.h through the image file plugin (runtime/io/detail/image_plugin.h), loaded on the first
// image read or write; and the loader itself.

#include "runtime/io/image_io.h"

#include "runtime/io/detail/image_plugin.h"

#ifndef MACHTEX_IMAGE_OIIO_LINKED
#include <dlfcn.h>

#include <climits>
#include <cstdlib>
#endif

namespace machtex {

namespace detail {

namespace {

#ifdef MACHTEX_IMAGE_OIIO_LINKED
Result<const ImagePlugin*> load_plugin() { return machtex_image_plugin_v1(); }
#else
constexpr const char* kPluginFile = "libmachtex_image_oiio.so";
constexpr const char* kPluginSymbol = "machtex_image_plugin_v1";

// The plugin's file: MACHTEX_IMAGE_PLUGIN, else beside the library (or executable) holding this
// code, by its absolute path (the loader may have found it through a relative search path).
std::string plugin_path() {
  if (const char* forced = std::getenv("MACHTEX_IMAGE_PLUGIN"); forced && *forced) return forced;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&plugin_path), &info) && info.dli_fname) {
    char resolved[PATH_MAX];
    const std::string self = realpath(info.dli_fname, resolved) ? resolved : info.dli_fname;
    const size_t slash = self.rfind('/');
    if (slash != std::string::npos) return self.substr(0, slash + 1) + kPluginFile;
  }
  return kPluginFile;  // the loader's own search
}

Result<const ImagePlugin*> load_plugin() {
  const std::string path = plugin_path();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    return Status::error("image files: cannot load the image plugin " + path + " (" + (why ? why : "no reason given") +
                         ")");
  }
  using Entry = const ImagePlugin* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, kPluginSymbol));
  const ImagePlugin* plugin = entry ? entry() : nullptr;
  if (!plugin || plugin->version != kImagePluginVersion) {
    dlclose(handle);
    return Status::error("image files: " + path + " is not this build's image plugin (no " + kPluginSymbol +
                         " of version " + std::to_string(kImagePluginVersion) + ")");
  }
  return plugin;  // never unloaded: OpenImageIO keeps threads and statics until the process ends
}
#endif

}  // namespace

Result<const ImagePlugin*> image_plugin() {
  static const Result<const ImagePlugin*> plugin = load_plugin();  // once, thread-safe
  return plugin;
}

}  // namespace detail

Result<Image> read_image_linear(const std::string& path, int channels) {
  auto plugin = detail::image_plugin();
  if (!plugin) return Status::error(path + ": " + plugin.message());
  return (*plugin)->read_image_linear(path, channels);
}

Status read_image_size(const std::string& path, int* width, int* height) {
  auto plugin = detail::image_plugin();
  if (!plugin) return Status::error(path + ": " + plugin.message());
  return (*plugin)->read_image_size(path, width, height);
}

Status write_image_linear(const std::string& path, const Image& linear) {
  auto plugin = detail::image_plugin();
  if (!plugin) return Status::error(path + ": " + plugin.message());
  return (*plugin)->write_image_linear(path, linear);
}

Status write_image_raw8(const std::string& path, const Image& values) {
  auto plugin = detail::image_plugin();
  if (!plugin) return Status::error(path + ": " + plugin.message());
  return (*plugin)->write_image_raw8(path, values);
}

}  // namespace machtex
