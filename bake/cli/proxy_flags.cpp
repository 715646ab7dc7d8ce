#include "bake/cli/proxy_flags.h"

#include <cmath>

namespace machtex::cli {

void add_proxy_options(CLI::App* cmd, ProxyArgs* args) {
  cmd->add_option("--subdiv", args->subdiv, "the proxy is a subdivision cage (.obj): catmull-clark | loop");
  cmd->add_option("--level", args->level, "subdivision levels")->capture_default_str();
  cmd->add_option("--crease-angle", args->crease_angle,
                  "degrees: cage edges sharper than this become creases (0 = the file's tags only)")
      ->capture_default_str();
  cmd->add_option("--grid", args->grid, "volume (.vdb): the grid to mesh (default: its level set)");
  cmd->add_option_function<float>(
      "--iso", [args](float v) { args->iso = v, args->iso_given = true; },
      "volume: iso value to mesh at (required for a fog grid; level sets default to 0)");
  cmd->add_option("--adaptivity", args->adaptivity, "volume meshing adaptivity, 0..1")->capture_default_str();
  cmd->add_option("--remesh", args->remesh,
                  "repair: replace the proxy by its watertight level-set remesh at this voxel size (metres)");
  cmd->add_option("--remesh-close", args->remesh_close,
                  "repair: morphological close radius (metres) that fills gaps and holes")->capture_default_str();
  cmd->add_option("--remesh-smooth", args->remesh_smooth, "repair: level-set smoothing passes")
      ->capture_default_str();
}

Result<ProxyOptions> to_proxy_options(const ProxyArgs& a) {
  ProxyOptions o;
  if (!a.subdiv.empty()) {
    SubdivScheme s;
    if (!parse_subdiv_scheme(a.subdiv, &s))
      return Status::error("--subdiv must be catmull-clark or loop, not '" + a.subdiv + "'");
    o.subdiv = s;
  }
  o.subdiv_level = a.level;
  if (!(a.crease_angle >= 0.f && a.crease_angle <= 180.f))
    return Status::error("--crease-angle must be between 0 and 180 degrees");
  o.crease_angle = a.crease_angle;
  o.volume.grid = a.grid;
  if (a.iso_given) {
    if (!std::isfinite(a.iso)) return Status::error("--iso must be a finite number");
    o.volume.iso = a.iso;
  }
  if (!(a.adaptivity >= 0.f && a.adaptivity <= 1.f)) return Status::error("--adaptivity must be between 0 and 1");
  o.volume.adaptivity = a.adaptivity;
  if (!(a.remesh >= 0.f) || !std::isfinite(a.remesh))
    return Status::error("--remesh must be a positive voxel size in metres");
  if (!(a.remesh_close >= 0.f) || !std::isfinite(a.remesh_close))
    return Status::error("--remesh-close must be a radius >= 0 in metres");
  if (a.remesh_smooth < 0) return Status::error("--remesh-smooth must not be negative");
  if ((a.remesh_close > 0 || a.remesh_smooth > 0) && a.remesh == 0)
    return Status::error("--remesh-close and --remesh-smooth need --remesh VOXEL_SIZE");
  o.remesh.voxel_size = a.remesh;
  o.remesh.close_radius = a.remesh_close;
  o.remesh.smooth_iterations = a.remesh_smooth;
  o.remesh.adaptivity = a.adaptivity;
  return o;
}

}  // namespace machtex::cli
