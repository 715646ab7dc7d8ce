// Fuzz target: the subdivision cage reader (geometry/subdiv.h, read_cage), on the text of a
// whole OBJ file with OpenSubdiv's shape tags. A cage it accepts must be well formed (every
// index in range), and small ones are refined one level, as `--proxy cage.obj` would: refine_cage
// promises an error for any cage OpenSubdiv rejects.

#include <cstdint>
#include <string>
#include <string_view>

#include "geometry/subdiv.h"
#include "runtime/check.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

// Small enough that one level of refinement costs well under a millisecond.
constexpr size_t kMaxRefinedCorners = 256;

void check_cage(const machtex::SubdivCage& cage) {
  const size_t nv = cage.positions.size();
  size_t corners = 0;
  for (int n : cage.face_sizes) {
    MACHTEX_CHECK_GE(n, 3);
    corners += size_t(n);
  }
  MACHTEX_CHECK_EQ(corners, cage.face_vertices.size());
  for (int v : cage.face_vertices) MACHTEX_CHECK(v >= 0 && size_t(v) < nv);
  MACHTEX_CHECK(cage.face_uvs.empty() || cage.face_uvs.size() == corners);
  for (int t : cage.face_uvs) MACHTEX_CHECK(t >= 0 && size_t(t) < cage.uvs.size());
  for (const auto& c : cage.creases) MACHTEX_CHECK(c.a >= 0 && size_t(c.a) < nv && c.b >= 0 && size_t(c.b) < nv);
  for (const auto& c : cage.corners) MACHTEX_CHECK(c.vertex >= 0 && size_t(c.vertex) < nv);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace machtex;
  const std::string path =
      fuzz::ScratchFolder::write("cage.obj", std::string_view(reinterpret_cast<const char*>(data), size));
  auto cage = read_cage(path);
  fuzz::report(cage.is_ok() ? "read " + std::to_string(cage->face_sizes.size()) + " faces" : cage.message());
  if (!cage.is_ok()) {
    MACHTEX_CHECK(!cage.message().empty());
    return 0;
  }
  check_cage(*cage);
  if (cage->face_vertices.size() > kMaxRefinedCorners) return 0;
  SubdivOptions options;
  options.level = 1;
  options.memory_limit_mb = 64;
  auto mesh = refine_cage(*cage, options);
  fuzz::report(mesh.is_ok() ? "refined to " + std::to_string(mesh->triangle_count()) + " triangles" : mesh.message());
  if (!mesh.is_ok()) {
    MACHTEX_CHECK(!mesh.message().empty());
    return 0;
  }
  MACHTEX_CHECK(validate(*mesh, path).is_ok());
  return 0;
}
