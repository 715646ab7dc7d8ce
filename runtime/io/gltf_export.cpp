#include "runtime/io/gltf_export.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>

#include "runtime/hole_fill.h"
#include "runtime/image.h"
#include "runtime/io/png_data.h"
#include "runtime/parallel.h"
#include "runtime/relief.h"
#include "runtime/seam_filter.h"
#include "runtime/timing.h"
#include "runtime/voxel_index.h"

namespace machtex {

namespace {

using nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kGlbVersion = 2;
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
// glTF enums.
constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kLinear = 9729, kClampToEdge = 33071;
// The fallback's holes that no fill reaches (nothing seen connects to them) are drawn in this
// mid grey (linear 0.2, sRGB code 124) rather than the runtime's magenta, which would stand out in
// a viewer that is not there to inspect holes.
constexpr float kFallbackUnfilled = 0.2f;
// Texel table kinds (EXTENSION.md).
constexpr uint16_t kKindSeen = 1, kKindHole = 2, kKindGutter = 3;

// The binary chunk being assembled: bufferViews appended 4-byte aligned.
struct Bin {
  std::vector<uint8_t> bytes;
  json views = json::array();
  int add(const void* data, size_t n, int target = 0) {
    while (bytes.size() % 4) bytes.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", n}};
    if (target) v["target"] = target;
    const uint8_t* p = static_cast<const uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + n);
    views.push_back(v);
    return int(views.size()) - 1;
  }
};

// The capture cameras' mean up vector snaps to a world axis when it is within this angle of one:
// photos are rarely held exactly level, and worlds are usually z-up or y-up.
constexpr double kSnapUpDegrees = 15.0;

// Column-major 4x4 rotation taking `up` to +Y (glTF's up); identity for a degenerate up.
std::vector<double> up_to_y(glm::dvec3 up) {
  std::vector<double> m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const double len = glm::length(up);
  if (!(len > 1e-9)) return m;
  up /= len;
  const double snap = std::cos(kSnapUpDegrees * 3.14159265358979323846 / 180.0);
  for (int axis = 0; axis < 3; ++axis)
    if (std::abs(up[axis]) >= snap) {
      const double sign = up[axis] > 0 ? 1.0 : -1.0;
      up = glm::dvec3(0.0);
      up[axis] = sign;
    }
  const glm::dvec3 y(0, 1, 0);
  const glm::dvec3 axis = glm::cross(up, y);
  const double s = glm::length(axis), c = glm::dot(up, y);
  glm::dmat3 r(1.0);
  if (s < 1e-12) {
    if (c < 0) r = glm::dmat3(1, 0, 0, 0, -1, 0, 0, 0, -1);  // half turn about x
  } else {
    const glm::dvec3 k = axis / s;
    const glm::dmat3 kx(0, k.z, -k.y, -k.z, 0, k.x, k.y, -k.x, 0);  // columns of [k]x
    r = glm::dmat3(1.0) + s * kx + (1 - c) * (kx * kx);             // Rodrigues
  }
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[size_t(col) * 4 + size_t(row)] = r[col][row];
  return m;
}

json camera_json(const Camera& c) {
  const glm::dvec3 centre = c.center();
  json R = json::array(), t = json::array(), d = json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.push_back(c.R[j][i]);  // glm is column-major: R[col][row]
  for (int i = 0; i < 3; ++i) t.push_back(c.t[i]);
  const Distortion& k = c.distortion;
  for (double v : {k.k1, k.k2, k.p1, k.p2, k.k3, k.k4, k.k5, k.k6}) d.push_back(v);
  return json{{"name", c.name},
              {"width", c.width},
              {"height", c.height},
              {"K", {c.fx, c.fy, c.cx, c.cy, c.skew}},
              {"R", R},
              {"t", t},
              {"center", {centre.x, centre.y, centre.z}},
              {"distortion", d}};
}

// The view-independent fallback texture (linear RGB, atlas size).
ViewTexture fallback_texture(const AssetView& asset, const BlendOptions& blend, glm::vec3* viewer, size_t* filled) {
  glm::dvec3 mean(0.0);
  for (const Camera& c : asset.cameras) mean += c.center();
  if (!asset.cameras.empty()) mean /= double(asset.cameras.size());
  *viewer = glm::vec3(mean);
  ViewTexture tex;
  blend_view(asset, *viewer, blend, &tex, glm::vec3(kFallbackUnfilled));
  const HoleFill holes(asset);
  holes.apply(&tex);
  *filled = holes.fillable_count();
  return tex;
}

PngData fallback_png(const ViewTexture& tex) {
  PngData img{tex.width, tex.height, 3, 8, {}};
  img.bytes.resize(size_t(tex.width) * tex.height * 3);
  for (size_t i = 0; i < size_t(tex.width) * tex.height; ++i)
    for (int c = 0; c < 3; ++c)
      img.bytes[3 * i + c] = tex.state[i] == ViewTexture::kEmpty ? 0 : linear_to_srgb8(tex.rgb[3 * i + c]);
  return img;
}

// The texel table (RGBA16) and the positions (float32 bytes, three planes) of the atlas.
void texel_images(const AssetView& asset, PngData* table, PngData* positions) {
  const size_t w = asset.atlas_width, h = asset.atlas_height;
  *table = PngData{int(w), int(h), 4, 16, std::vector<uint8_t>(w * h * 8, 0)};
  *positions = PngData{int(w), int(3 * h), 4, 8, std::vector<uint8_t>(w * h * 12, 0)};
  uint16_t* t = reinterpret_cast<uint16_t*>(table->bytes.data());
  float* p = reinterpret_cast<float*>(positions->bytes.data());
  const size_t plane = w * h;
  for (size_t r = 0; r < asset.texels.size; ++r) {
    const TexelRecord& rec = asset.texels[r];
    const size_t i = rec.texel;
    const uint64_t first = asset.sample_offsets[r], count = asset.sample_offsets[r + 1] - first;
    uint16_t* e = t + 4 * i;
    e[0] = count ? kKindSeen : kKindHole;
    if (count) {
      e[1] = uint16_t(first & 0xffff);
      e[2] = uint16_t(first >> 16);
      e[3] = uint16_t(count);
    }
    for (int c = 0; c < 3; ++c) p[size_t(c) * plane + i] = rec.position[c];
  }
  for (size_t g = 0; g < asset.gutter.size; ++g) {
    const GutterRecord& rec = asset.gutter[g];
    const uint32_t source = asset.texels[rec.source].texel;
    uint16_t* e = t + 4 * size_t(rec.texel);
    e[0] = kKindGutter;
    e[1] = uint16_t(source & 0xffff);
    e[2] = uint16_t(source >> 16);
  }
}

// The relief field (EXTENSION.md "Relief"): what march_relief reads per record, as float32 bytes
// in 11 planes of the atlas's size: the height, the unit normal, the texel-space frame grad_x and
// grad_y (the ReliefField's, so that the player marches the C++ runtime's numbers), the chart.
constexpr int kReliefPlanes = 11;
PngData relief_image(const AssetView& asset, const ReliefField& field) {
  const size_t w = asset.atlas_width, h = asset.atlas_height, plane = w * h;
  PngData img{int(w), int(kReliefPlanes * h), 4, 8, std::vector<uint8_t>(plane * kReliefPlanes * 4, 0)};
  float* f = reinterpret_cast<float*>(img.bytes.data());
  uint32_t* u = reinterpret_cast<uint32_t*>(img.bytes.data());
  for (size_t r = 0; r < asset.texels.size; ++r) {
    const size_t i = asset.texels[r].texel;
    const glm::vec3 n = field.normal(r), gx = field.grad_x(r), gy = field.grad_y(r);
    f[i] = asset.heights[r];
    for (int c = 0; c < 3; ++c) {
      f[size_t(1 + c) * plane + i] = n[c];
      f[size_t(4 + c) * plane + i] = gx[c];
      f[size_t(7 + c) * plane + i] = gy[c];
    }
    u[10 * plane + i] = field.chart(r);
  }
  return img;
}

// The seam crossings the relief march probes through (EXTENSION.md "Relief"): per crossing of the
// seam map where SeamNeighbourhood::locate finds a texel, in the asset's order (chart, y, x), one
// row of four little-endian 32-bit values: x, y (signed), the chart, and that texel (y * width + x).
PngData relief_crossings_image(const AssetView& asset, const SeamNeighbourhood& seams) {
  std::vector<uint32_t> rows;
  for (const SeamCrossing& g : asset.seam_crossings) {
    uint32_t texel;
    if (!seams.locate(g.chart, g.x, g.y, &texel)) continue;
    rows.insert(rows.end(), {uint32_t(g.x), uint32_t(g.y), g.chart, texel});
  }
  PngData img{4, int(rows.size() / 4), 4, 8, std::vector<uint8_t>(rows.size() * 4)};
  std::memcpy(img.bytes.data(), rows.data(), img.bytes.size());
  return img;
}

// Page `page` of the three sample images.
void sample_images(const AssetView& asset, size_t first, size_t count, int per_row, PngData* cameras, PngData* tn,
                   PngData* tm) {
  const size_t rows = (count + size_t(per_row) - 1) / size_t(per_row), n = rows * size_t(per_row);
  const bool half = asset.encoding == SampleEncoding::half;
  const int depth = half ? 16 : 8, sb = depth / 8;
  *cameras = PngData{per_row, int(rows), 1, 16, std::vector<uint8_t>(n * 2, 0)};
  *tn = PngData{per_row, int(rows), 4, depth, std::vector<uint8_t>(n * 4 * size_t(sb), 0)};
  *tm = PngData{per_row, int(rows), 3, depth, std::vector<uint8_t>(n * 3 * size_t(sb), 0)};
  uint16_t* cam = reinterpret_cast<uint16_t*>(cameras->bytes.data());
  if (!half) {
    for (size_t i = 0; i < count; ++i) {
      const Sample8& s = asset.samples8[first + i];
      cam[i] = s.camera;
      uint8_t* a = &tn->bytes[4 * i];
      a[0] = s.t_n[0];
      a[1] = s.t_n[1];
      a[2] = s.t_n[2];
      a[3] = s.weight;
      uint8_t* b = &tm->bytes[3 * i];
      std::memcpy(b, s.t_m, 3);
    }
  } else {
    uint16_t* a = reinterpret_cast<uint16_t*>(tn->bytes.data());
    uint16_t* b = reinterpret_cast<uint16_t*>(tm->bytes.data());
    for (size_t i = 0; i < count; ++i) {
      const SampleHalf& s = asset.samples_half[first + i];
      cam[i] = s.camera;
      a[4 * i] = s.t_n[0];
      a[4 * i + 1] = s.t_n[1];
      a[4 * i + 2] = s.t_n[2];
      a[4 * i + 3] = s.weight;
      b[3 * i] = s.t_m[0];
      b[3 * i + 1] = s.t_m[1];
      b[3 * i + 2] = s.t_m[2];
    }
  }
}

std::vector<uint8_t> glb(const json& gltf, std::vector<uint8_t> bin) {
  std::string text = gltf.dump();
  while (text.size() % 4) text.push_back(' ');
  while (bin.size() % 4) bin.push_back(0);
  const uint32_t total = uint32_t(12 + 8 + text.size() + 8 + bin.size());
  std::vector<uint8_t> out;
  out.reserve(total);
  auto put = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
  };
  put(kGlbMagic);
  put(kGlbVersion);
  put(total);
  put(uint32_t(text.size()));
  put(kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  put(uint32_t(bin.size()));
  put(kChunkBin);
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

// The mesh the file is drawn with: a volume asset's own or the options' (GltfExportOptions::mesh).
MeshView drawn_mesh(const AssetView& asset, const GltfExportOptions& o) {
  return o.mesh.indices.size > 0 ? o.mesh : mesh_view(asset);
}

// The brick table as a data image (EXTENSION.md "Volume assets"): row b the 80 bytes of brick b.
PngData bricks_image(const AssetView& asset) {
  const size_t n = asset.voxel_bricks.size;
  PngData img{int(sizeof(VoxelBrick) / 4), int(n), 4, 8, std::vector<uint8_t>(n * sizeof(VoxelBrick))};
  std::memcpy(img.bytes.data(), asset.voxel_bricks.data, img.bytes.size());
  return img;
}

// A volume asset's fallback at each vertex of `mesh`: the volume lookup of the fallback blend
// (its holes filled), mid grey where it finds nothing.
std::vector<glm::vec3> fallback_colours(const AssetView& asset, const ViewTexture& fallback, const MeshView& mesh,
                                        float reach) {
  RenderOptions ro;
  ro.unseen_colour = glm::vec3(kFallbackUnfilled);
  ro.volume_reach = reach;
  return sample_volume(fallback, VoxelIndex(asset.voxel_bricks), asset.voxel_grid, mesh.positions, ro);
}

// What the extension cannot hold, or options it does not take: an error, or ok.
Status check_exportable(const AssetView& asset, const GltfExportOptions& o) {
  const size_t samples = asset.sample_count();
  if (samples >= (uint64_t(1) << 32))
    return Status::error("export: " + std::to_string(samples) + " samples; the glTF extension holds at most 2^32");
  if (uint64_t(asset.atlas_width) * asset.atlas_height >= (uint64_t(1) << 32))
    return Status::error("export: an atlas of more than 2^32 texels");
  for (size_t r = 0; r < asset.texels.size; ++r)
    if (asset.sample_offsets[r + 1] - asset.sample_offsets[r] > 0xffff)
      return Status::error("export: texel " + std::to_string(asset.texels[r].texel) + " has more than 65535 samples");
  if (o.samples_per_row != 2048) return Status::error("export: samples_per_row must be 2048 (EXTENSION.md)");
  if (o.rows_per_page < 1 || o.rows_per_page > 4096) return Status::error("export: rows_per_page must be 1..4096");
  if (!asset.is_volume() && o.mesh.indices.size > 0)
    return Status::error("export: --mesh plays volume assets only; an atlas asset's texels are its own mesh's uvs");
  const MeshView mesh = drawn_mesh(asset, o);
  if (mesh.positions.size == 0 || mesh.indices.size == 0)
    return Status::error(asset.is_volume() ? "export: the volume asset has no mesh to draw; give one (--mesh)"
                                           : "export: the asset has no mesh");
  if (mesh.indices.size % 3 != 0)
    return Status::error("export: the mesh has " + std::to_string(mesh.indices.size) + " indices, not triangles");
  for (uint32_t i : mesh.indices)
    if (i >= mesh.positions.size)
      return Status::error("export: the mesh names vertex " + std::to_string(i) + " of " +
                           std::to_string(mesh.positions.size));
  if (!(o.volume_reach >= 0.f) || !std::isfinite(o.volume_reach))
    return Status::error("export: the volume reach must be a finite number of voxel sizes >= 0");
  if (asset.has_relief() && asset.relief_pages.size != asset.pages)
    return Status::error("export: the asset's relief pages do not match its atlas pages");
  return Status::ok();
}

// The GLB's images, in order: fallback, texels, positions, then per page cameras, tn, tm; then
// the relief field and its seam crossings when the asset has heights, or a volume asset's brick
// table (last, so that an atlas asset without heights exports as before). Each maker builds one image's raw data. The fallback comes
// right after the mesh's arrays in the binary chunk, so that the browser player draws it from the
// file's first bytes (EXTENSION.md "Fallback texture").
struct ImagePlan {
  ViewTexture fallback;
  PngData table, positions;
  std::unique_ptr<ReliefField> relief;
  std::vector<std::function<PngData()>> makers;
  size_t pages = 1;
  int relief_field = -1, relief_crossings = -1;
  size_t relief_crossing_count = 0;
  int bricks = -1;  // a volume asset's brick table
};

// The sample pages' makers (empty images when the asset has no samples).
void plan_sample_images(const AssetView& asset, const GltfExportOptions& o, ImagePlan* plan) {
  const size_t samples = asset.sample_count();
  const size_t per_page = size_t(o.samples_per_row) * size_t(o.rows_per_page);
  plan->pages = std::max<size_t>(1, (samples + per_page - 1) / per_page);
  for (size_t p = 0; p < plan->pages; ++p) {
    const size_t first = p * per_page, count = samples == 0 ? 1 : std::min(per_page, samples - first);
    for (int which = 0; which < 3; ++which)
      plan->makers.push_back([&asset, first, count, which, &o, samples] {
        PngData cam, tn, tm;
        if (samples == 0) {
          cam = PngData{o.samples_per_row, 1, 1, 16, std::vector<uint8_t>(size_t(o.samples_per_row) * 2, 0)};
          const int depth = asset.encoding == SampleEncoding::half ? 16 : 8;
          tn = PngData{o.samples_per_row, 1, 4, depth, std::vector<uint8_t>(size_t(o.samples_per_row) * 4 * (depth / 8), 0)};
          tm = PngData{o.samples_per_row, 1, 3, depth, std::vector<uint8_t>(size_t(o.samples_per_row) * 3 * (depth / 8), 0)};
        } else {
          sample_images(asset, first, count, o.samples_per_row, &cam, &tn, &tm);
        }
        return which == 0 ? std::move(cam) : which == 1 ? std::move(tn) : std::move(tm);
      });
  }
}

// The relief field's maker and, where the march crosses seams and there are any, the crossings'.
void plan_relief_images(const AssetView& asset, ImagePlan* plan) {
  if (!asset.has_relief()) return;
  plan->relief = std::make_unique<ReliefField>(asset);
  plan->relief_field = int(plan->makers.size());
  const ReliefField* relief = plan->relief.get();
  plan->makers.push_back([&asset, relief] { return relief_image(asset, *relief); });
  if (const SeamNeighbourhood* seams = relief->seam_neighbourhood()) {
    PngData crossings = relief_crossings_image(asset, *seams);
    plan->relief_crossing_count = size_t(crossings.height);
    if (plan->relief_crossing_count > 0) {
      plan->relief_crossings = int(plan->makers.size());
      plan->makers.push_back([c = std::move(crossings)]() mutable { return std::move(c); });
    }
  }
}

// Every image made and encoded, one per task (the images are independent and each deflate is
// single-threaded); `raw_bytes` gets each image's raw size.
Result<std::vector<std::vector<uint8_t>>> encode_images(const ImagePlan& plan, int png_level,
                                                        std::vector<size_t>* raw_bytes) {
  std::vector<Result<std::vector<uint8_t>>> encoded(plan.makers.size(), Status::error("not encoded"));
  raw_bytes->assign(plan.makers.size(), 0);
  parallel_for(plan.makers.size(), 1, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      const PngData img = plan.makers[i]();
      (*raw_bytes)[i] = img.bytes.size();
      encoded[i] = encode_png(img, png_level);
    }
  });
  std::vector<std::vector<uint8_t>> out;
  for (auto& r : encoded) {
    if (!r) return Status::error("export: " + r.message());
    out.push_back(std::move(*r));
  }
  return out;
}

// The scene, the proxy mesh (its arrays into `bin`) and the fallback material: the fallback
// texture over the atlas uvs, or for a volume asset (`colours` not empty) its vertex colours.
void mesh_json(const AssetView& asset, const MeshView& mesh, const std::vector<glm::vec3>& colours, Bin* bin,
               json* gltf, GltfExportReport* rep) {
  json& g = *gltf;
  g["scene"] = 0;
  g["scenes"] = {{{"nodes", {0}}}};
  glm::dvec3 up(0.0);
  for (const Camera& c : asset.cameras) up -= glm::dvec3(c.R[0][1], c.R[1][1], c.R[2][1]);  // -(row 1 of R)
  g["nodes"] = {{{"name", "proxy"}, {"mesh", 0}, {"matrix", up_to_y(up)}}};
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const bool volume = !colours.empty();
  const int v_pos = bin->add(mesh.positions.data, mesh.positions.size * sizeof(glm::vec3), kArrayBuffer);
  const int v_attr = volume ? bin->add(colours.data(), colours.size() * sizeof(glm::vec3), kArrayBuffer)
                            : bin->add(mesh.uvs.data, mesh.uvs.size * sizeof(glm::vec2), kArrayBuffer);
  const int v_idx = bin->add(mesh.indices.data, mesh.indices.size * sizeof(uint32_t), kElementArrayBuffer);
  rep->mesh_bytes = bin->bytes.size();
  uint32_t max_index = 0;
  for (uint32_t i : mesh.indices) max_index = std::max(max_index, i);
  json attr = {{"bufferView", v_attr}, {"componentType", kFloat}, {"count", mesh.positions.size},
               {"type", volume ? "VEC3" : "VEC2"}};
  g["accessors"] = {
      {{"bufferView", v_pos}, {"componentType", kFloat}, {"count", mesh.positions.size}, {"type", "VEC3"},
       {"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}},
      attr,
      {{"bufferView", v_idx}, {"componentType", kUnsignedInt}, {"count", mesh.indices.size}, {"type", "SCALAR"},
       {"min", {0}}, {"max", {max_index}}}};
  g["meshes"] = {{{"name", "proxy"},
                  {"primitives", {{{"attributes", {{"POSITION", 0}, {volume ? "COLOR_0" : "TEXCOORD_0", 1}}},
                                   {"indices", 2}, {"material", 0}}}}}};
  json pbr = {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}};
  if (!volume) pbr["baseColorTexture"] = {{"index", 0}};
  g["materials"] = {{{"name", "fallback"},
                     {"pbrMetallicRoughness", pbr},
                     {"doubleSided", true},
                     {"extensions", {{"KHR_materials_unlit", json::object()}}}}};
  if (volume) return;
  g["samplers"] = {{{"magFilter", kLinear}, {"minFilter", kLinear}, {"wrapS", kClampToEdge}, {"wrapT", kClampToEdge}}};
  g["textures"] = {{{"sampler", 0}, {"source", 0}}};
}

// The encoded images into `bin`, named, with their sizes counted in the report.
json images_json(const std::vector<std::vector<uint8_t>>& encoded, const std::vector<size_t>& raw_bytes,
                 const ImagePlan& plan, Bin* bin, GltfExportReport* rep) {
  const char* const names[3] = {"fallback", "texels", "positions"};
  json images = json::array();
  for (size_t i = 0; i < encoded.size(); ++i) {
    const std::vector<uint8_t>& png = encoded[i];
    const int view = bin->add(png.data(), png.size());
    std::string name = i < 3 ? names[i] : "";
    if (int(i) == plan.relief_field || int(i) == plan.relief_crossings) {
      name = int(i) == plan.relief_field ? "reliefField" : "reliefCrossings";
      rep->relief_png_bytes += png.size();
    } else if (int(i) == plan.bricks) {
      name = "voxelBricks";
      rep->texel_png_bytes += png.size();
    } else if (i >= 3) {
      const size_t page = (i - 3) / 3;
      name = std::string((i - 3) % 3 == 0 ? "sampleCameras" : (i - 3) % 3 == 1 ? "sampleTn" : "sampleTm") + "_" +
             std::to_string(page);
      rep->sample_png_bytes += png.size();
      rep->sample_raw_bytes += raw_bytes[i];
    } else if (i > 0) {
      rep->texel_png_bytes += png.size();
    } else {
      rep->fallback_png_bytes = png.size();
    }
    images.push_back({{"name", name}, {"bufferView", view}, {"mimeType", "image/png"}});
  }
  return images;
}

// The extension's relief entry: the field, its bounds per page and the march's parameters.
json relief_json(const AssetView& asset, const ImagePlan& plan) {
  json bounds = json::array();
  for (const ReliefPage& p : asset.relief_pages) bounds.push_back({p.h_min, p.h_max});
  const ReliefOptions march;
  json relief = {{"field", plan.relief_field},
                 {"range", asset.relief_pages[0].range},
                 {"pages", bounds},
                 {"crossesSeams", plan.relief->crosses_seams()},
                 {"march", {{"maxSteps", march.max_steps}, {"refineSteps", march.refine_steps},
                            {"minCos", march.min_cos}, {"tileSizes", {8}},
                            {"fadeStart", march.fade_start}, {"fadeEnd", march.fade_end}}}};
  if (plan.relief_crossings >= 0)
    relief["crossings"] = {{"image", plan.relief_crossings}, {"count", plan.relief_crossing_count}};
  return relief;
}

// The MACHTEX_view_dependent extension (EXTENSION.md).
json extension_json(const AssetView& asset, const GltfExportOptions& o, const ImagePlan& plan,
                    const GltfExportReport& rep) {
  json ext;
  ext["version"] = kGltfExtensionVersion;
  ext["mesh"] = 0;
  ext["node"] = 0;
  ext["atlas"] = {{"width", asset.atlas_width}, {"height", asset.atlas_height}, {"pages", asset.pages},
                  {"texelSize", asset.texel_size}};
  ext["encoding"] = to_string(asset.encoding);
  ext["texelCount"] = asset.texels.size;
  ext["sampleCount"] = asset.sample_count();
  json cams = json::array();
  for (const Camera& c : asset.cameras) cams.push_back(camera_json(c));
  ext["cameras"] = cams;
  ext["samplesPerRow"] = o.samples_per_row;
  ext["rowsPerPage"] = o.rows_per_page;
  json page_cams = json::array(), page_tn = json::array(), page_tm = json::array();
  for (size_t p = 0; p < plan.pages; ++p) {
    page_cams.push_back(3 + 3 * p);
    page_tn.push_back(4 + 3 * p);
    page_tm.push_back(5 + 3 * p);
  }
  ext["images"] = {{"texels", 1}, {"positions", 2}, {"sampleCameras", page_cams}, {"sampleTn", page_tn}, {"sampleTm", page_tm}};
  ext["fallback"] = {{"material", 0}, {"viewer", {rep.fallback_viewer.x, rep.fallback_viewer.y, rep.fallback_viewer.z}}};
  const BlendOptions& b = o.fallback_blend;
  ext["blend"] = {{"mode", to_string(b.mode)}, {"weights", to_string(b.weighting)}, {"k", b.k}, {"fdiWidth", b.fdi_width}};
  if (plan.relief) ext["relief"] = relief_json(asset, plan);
  if (asset.is_volume()) {
    const VoxelGrid& grid = asset.voxel_grid;
    ext["fallback"]["image"] = 0;
    ext["volume"] = {{"origin", {grid.origin[0], grid.origin[1], grid.origin[2]}},
                     {"voxelSize", grid.voxel_size},
                     {"bricks", plan.bricks},
                     {"brickCount", asset.voxel_bricks.size},
                     {"reach", o.volume_reach}};
  }
  json bake_options = json::object();
  for (const auto& kv : asset.bake_options) bake_options[kv.first] = kv.second;
  ext["source"] = {{"bytes", o.source_bytes}, {"formatVersion", kAssetFormatVersion}, {"bakeOptions", bake_options}};
  return ext;
}

}  // namespace

Result<std::vector<uint8_t>> export_gltf(const AssetView& asset, const GltfExportOptions& o, GltfExportReport* report,
                                         const ProgressFn& progress) {
  const auto t0 = Clock::now();
  GltfExportReport rep;
  MACHTEX_RETURN_IF_ERROR(check_exportable(asset, o));

  ImagePlan plan;
  if (progress && !progress("fallback", 0.f)) return Status::error("export: cancelled");
  plan.fallback = fallback_texture(asset, o.fallback_blend, &rep.fallback_viewer, &rep.fallback_holes_filled);
  if (progress && !progress("fallback", 1.f)) return Status::error("export: cancelled");
  texel_images(asset, &plan.table, &plan.positions);
  plan.makers.push_back([&plan] { return fallback_png(plan.fallback); });
  plan.makers.push_back([&plan] { return std::move(plan.table); });
  plan.makers.push_back([&plan] { return std::move(plan.positions); });
  plan_sample_images(asset, o, &plan);
  plan_relief_images(asset, &plan);
  if (asset.is_volume()) {
    plan.bricks = int(plan.makers.size());
    plan.makers.push_back([&asset] { return bricks_image(asset); });
  }
  rep.sample_pages = int(plan.pages);
  std::vector<size_t> raw_bytes;
  auto encoded = encode_images(plan, o.png_level, &raw_bytes);
  if (!encoded) return encoded.status();
  if (progress && !progress("images", 1.f)) return Status::error("export: cancelled");

  // The glTF JSON and the binary chunk.
  Bin bin;
  json gltf;
  gltf["asset"] = {{"version", "2.0"}, {"generator", o.generator}};
  gltf["extensionsUsed"] = {"KHR_materials_unlit", kGltfExtensionName};
  const MeshView mesh = drawn_mesh(asset, o);
  const std::vector<glm::vec3> colours =
      asset.is_volume() ? fallback_colours(asset, plan.fallback, mesh, o.volume_reach) : std::vector<glm::vec3>{};
  mesh_json(asset, mesh, colours, &bin, &gltf, &rep);
  gltf["images"] = images_json(*encoded, raw_bytes, plan, &bin, &rep);
  gltf["extensions"] = {{kGltfExtensionName, extension_json(asset, o, plan, rep)}};
  gltf["bufferViews"] = bin.views;
  while (bin.bytes.size() % 4) bin.bytes.push_back(0);
  gltf["buffers"] = {{{"byteLength", bin.bytes.size()}}};
  if (bin.bytes.size() + (size_t(64) << 20) >= (uint64_t(1) << 32))
    return Status::error("export: the GLB would exceed 4 GB, glTF's limit for one binary file");
  std::vector<uint8_t> out = glb(gltf, std::move(bin.bytes));
  rep.glb_bytes = out.size();
  rep.seconds = seconds_since(t0);
  if (report) *report = rep;
  return out;
}

}  // namespace machtex
