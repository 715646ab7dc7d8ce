#pragma once
// The proxy options shared by every command that takes a proxy (`bake`, `atlas`):
// --subdiv/--level/--crease-angle for cages, --grid/--iso/--adaptivity for volumes,
// --remesh/--remesh-close/--remesh-smooth for the level-set repair.

#include <CLI/CLI.hpp>

#include <string>

#include "geometry/proxy_io.h"

namespace machtex::cli {

struct ProxyArgs {
  std::string subdiv;  // "", "catmull-clark" or "loop"
  int level = 2;
  float crease_angle = 0.f;
  std::string grid;
  float iso = 0.f;
  bool iso_given = false;
  float adaptivity = 0.f;
  float remesh = 0.f;
  float remesh_close = 0.f;
  int remesh_smooth = 0;
};

void add_proxy_options(CLI::App* cmd, ProxyArgs* args);

// The options, or an error message naming the flag.
Result<ProxyOptions> to_proxy_options(const ProxyArgs& args);

}  // namespace machtex::cli
