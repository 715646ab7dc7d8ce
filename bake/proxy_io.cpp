#include "bake/proxy_io.h"

#include <algorithm>
#include <filesystem>

#include "geometry/obj_io.h"
#include "runtime/log.h"

namespace machtex {

Result<Mesh> load_proxy(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::error(path + ": no such file");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".obj") return Status::error(path + ": unknown mesh format '" + ext + "' (supported: .obj)");
  ObjReadReport rep;
  auto mesh = read_obj(path, &rep);
  if (!mesh) return mesh.status();
  if (rep.degenerate_faces)
    log_warning(path + ": skipped " + std::to_string(rep.degenerate_faces) + " faces with fewer than 3 vertices");
  if (mesh->triangle_count() == 0) return Status::error(path + ": the mesh has no faces");
  size_t with_area = 0;
  for (size_t t = 0; t < mesh->triangle_count(); ++t) with_area += mesh->area(t) > 0;
  if (with_area == 0) return Status::error(path + ": every face has zero area");
  return mesh;
}

}  // namespace machtex
