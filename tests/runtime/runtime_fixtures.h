#pragma once
// Tiny procedural assets for the runtime tests: a square plane proxy (x, z in [-1, 1], y = 0,
// facing -y, world +z up as in the façade scene) with a W x H texel grid on it, and capture
// cameras on an arc in front of it. Who sees which texel and every sample's (t_n, t_m, border
// weight) come from callbacks, so each test states exactly the property it needs.

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/camera.h"
#include "runtime/sample_codec.h"
#include "runtime/voxel_index.h"

namespace machtex::test {

// Cameras on an arc of radius `radius` around the plane's centre, at height 0.3, looking at the
// centre, spread over [-spread, spread] degrees.
inline std::vector<Camera> arc_cameras(int count, double radius = 4.0, double spread = 40.0,
                                       int width = 64, int height = 48) {
  std::vector<Camera> cameras;
  for (int i = 0; i < count; ++i) {
    const double a = count == 1 ? 0.0 : (-spread + 2.0 * spread * i / (count - 1)) * M_PI / 180.0;
    const glm::dvec3 eye(radius * std::sin(a), -radius * std::cos(a), 0.3);
    cameras.push_back(look_at_camera("cam_" + std::to_string(i), width, height, 60.0, eye,
                                     glm::dvec3(0.0), glm::dvec3(0, 0, 1)));
  }
  return cameras;
}

// World position of texel (i, j)'s centre on the plane (uv (0, 0) is the corner x = -1, z = +1).
inline glm::vec3 plane_point(int i, int j, int width, int height) {
  return {-1.f + 2.f * (i + 0.5f) / float(width), 0.f, 1.f - 2.f * (j + 0.5f) / float(height)};
}

struct SampleValue {
  glm::vec3 t_n{0.5f};
  glm::vec3 t_m{0.f};
  float border = 1.f;
};

struct PlaneAssetSpec {
  int width = 8;
  int height = 8;
  SampleEncoding encoding = SampleEncoding::srgb8;
  std::vector<Camera> cameras = arc_cameras(4);
  std::function<bool(int i, int j)> on_proxy;                // default: every texel
  std::function<bool(int i, int j, int camera)> sees;        // default: every camera
  std::function<SampleValue(int i, int j, int camera)> sample;  // default: grey, no t_m
};

inline void append_plane_mesh(AssetData* d) {
  d->positions = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};
  d->uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  d->indices = {0, 1, 2, 0, 2, 3};
}

// The square [-1, 1]^2 of append_plane_mesh at height y with each edge cut into `cuts`: (cuts + 1)^2
// vertices, row j at z = 1 - 2j / cuts, and 2 cuts^2 triangles wound as append_plane_mesh's.
inline void cut_plane_mesh(int cuts, float y, std::vector<glm::vec3>* positions, std::vector<uint32_t>* indices) {
  positions->clear();
  indices->clear();
  for (int j = 0; j <= cuts; ++j)
    for (int i = 0; i <= cuts; ++i)
      positions->push_back({-1.f + 2.f * float(i) / float(cuts), y, 1.f - 2.f * float(j) / float(cuts)});
  for (int j = 0; j < cuts; ++j)
    for (int i = 0; i < cuts; ++i) {
      const uint32_t a = uint32_t(j * (cuts + 1) + i), b = a + 1, c = a + uint32_t(cuts) + 1, d = c + 1;
      indices->insert(indices->end(), {a, b, d, a, d, c});
    }
}

inline AssetData make_plane_asset(const PlaneAssetSpec& spec) {
  AssetData d;
  d.atlas_width = uint32_t(spec.width);
  d.atlas_height = uint32_t(spec.height);
  d.texel_size = 2.f / float(spec.width);
  d.encoding = spec.encoding;
  d.cameras = spec.cameras;
  d.bake_options = {{"fixture", "plane"}};
  append_plane_mesh(&d);
  d.sample_offsets.push_back(0);
  int16_t normal[2];
  encode_normal_oct(glm::vec3(0, -1, 0), normal);
  for (int j = 0; j < spec.height; ++j)
    for (int i = 0; i < spec.width; ++i) {
      if (spec.on_proxy && !spec.on_proxy(i, j)) continue;
      TexelRecord rec{};
      rec.texel = uint32_t(j * spec.width + i);
      const glm::vec3 p = plane_point(i, j, spec.width, spec.height);
      rec.position[0] = p.x;
      rec.position[1] = p.y;
      rec.position[2] = p.z;
      rec.normal[0] = normal[0];
      rec.normal[1] = normal[1];
      size_t seen = 0;
      for (int c = 0; c < int(spec.cameras.size()); ++c) {
        if (spec.sees && !spec.sees(i, j, c)) continue;
        const SampleValue v = spec.sample ? spec.sample(i, j, c) : SampleValue{};
        const float tn[3] = {v.t_n.x, v.t_n.y, v.t_n.z}, tm[3] = {v.t_m.x, v.t_m.y, v.t_m.z};
        if (spec.encoding == SampleEncoding::srgb8) {
          Sample8 s{};
          s.camera = uint16_t(c);
          encode_srgb8(tn, tm, s.t_n, s.t_m);
          s.weight = uint8_t(std::lround(glm::clamp(v.border, 0.f, 1.f) * 255.f));
          d.samples8.push_back(s);
        } else {
          SampleHalf s{};
          s.camera = uint16_t(c);
          encode_half(tn, tm, s.t_n, s.t_m);
          s.weight = uint16_t(std::lround(glm::clamp(v.border, 0.f, 1.f) * 65535.f));
          d.samples_half.push_back(s);
        }
        ++seen;
      }
      rec.flags = seen == 0 ? kTexelUnseen : 0;
      d.texels.push_back(rec);
      d.sample_offsets.push_back(d.sample_offsets.back() + seen);
    }
  return d;
}

// Random but reproducible sample values: t_n in [0.05, 0.6], t_m in [-0.05, 0.3] (t = t_n + t_m
// stays in [0, 1]), border weights in [0.3, 1].
inline std::function<SampleValue(int, int, int)> random_samples(uint32_t seed) {
  return [seed](int i, int j, int c) {
    std::mt19937 rng(seed * 7919u + uint32_t(i) * 104729u + uint32_t(j) * 1299709u + uint32_t(c) * 15485863u);
    std::uniform_real_distribution<float> tn(0.05f, 0.6f), tm(-0.05f, 0.3f), border(0.3f, 1.f);
    SampleValue v;
    v.t_n = {tn(rng), tn(rng), tn(rng)};
    v.t_m = {tm(rng), tm(rng), tm(rng)};
    v.border = border(rng);
    return v;
  };
}

// The samples of texel record k of an asset view, decoded to linear light.
struct DecodedSample {
  int camera;
  glm::vec3 t_n, t_m;
  float border;
};
inline std::vector<DecodedSample> decoded_samples(const AssetView& a, size_t record) {
  std::vector<DecodedSample> out;
  for (uint64_t s = a.sample_offsets[record]; s < a.sample_offsets[record + 1]; ++s) {
    DecodedSample d;
    if (a.encoding == SampleEncoding::srgb8) {
      decode_srgb8(a.samples8[s], &d.t_n, &d.t_m);
      d.camera = a.samples8[s].camera;
      d.border = a.samples8[s].weight / 255.f;
    } else {
      decode_half(a.samples_half[s], &d.t_n, &d.t_m);
      d.camera = a.samples_half[s].camera;
      d.border = a.samples_half[s].weight / 65535.f;
    }
    out.push_back(d);
  }
  return out;
}

// Cuts an 8 x 8 atlas into two charts, columns 0..3 and 4..7, whose surface continues from column
// 3 into column 7 and from column 4 into column 0 (a cylinder cut open twice): the seam map.
inline void cut_into_cylinder(AssetData* d) {
  d->texel_charts.resize(d->texels.size());
  for (size_t k = 0; k < d->texels.size(); ++k) d->texel_charts[k] = (d->texels[k].texel % 8) < 4 ? 0u : 1u;
  d->seam_crossings.clear();
  for (uint32_t chart = 0; chart < 2; ++chart)
    for (int y = 0; y < 8; ++y) {
      SeamCrossing g{};
      g.x = chart == 0 ? 4 : 3;
      g.y = y;
      g.chart = chart;
      g.target_chart = 1 - chart;
      g.target[0] = chart == 0 ? 7.5f : 0.5f;
      g.target[1] = float(y) + 0.5f;
      g.rotation[0] = 1.f;
      d->seam_crossings.push_back(g);
    }
  std::sort(d->seam_crossings.begin(), d->seam_crossings.end(), seam_crossing_less);
  d->seam_radius = 1.f;
}

// Splits a plane asset `width` texels wide into two charts at column `split` (chart 0 left of it),
// with a seam map that continues each chart into the other for `radius` texels over rows
// y0..y1-1: an identity map, the plane being continuous across the split.
inline void split_into_two_charts(AssetData* d, int width, int split, int radius, int y0, int y1) {
  for (const TexelRecord& t : d->texels) d->texel_charts.push_back(int(t.texel % uint32_t(width)) < split ? 0 : 1);
  for (uint32_t chart = 0; chart < 2; ++chart)
    for (int y = y0; y < y1; ++y)
      for (int g = 0; g < radius; ++g) {
        SeamCrossing c{};
        c.x = chart == 0 ? split + g : split - radius + g;
        c.y = y;
        c.chart = chart;
        c.target_chart = 1 - chart;
        c.target[0] = float(c.x) + 0.5f;
        c.target[1] = float(y) + 0.5f;
        c.rotation[0] = 1.f;
        d->seam_crossings.push_back(c);
      }
  std::sort(d->seam_crossings.begin(), d->seam_crossings.end(), seam_crossing_less);
  d->seam_radius = float(radius);
}

// Rewrites chunk `tag`'s bytes through `edit` and fixes its checksum, the table's and the header's,
// so that only the validation of the chunk's contents can object.
inline std::vector<uint8_t> edit_chunk(std::vector<uint8_t> bytes, const char* tag,
                                const std::function<void(uint8_t* data, size_t bytes, uint64_t* count)>& edit) {
  uint32_t chunk_count;
  std::memcpy(&chunk_count, bytes.data() + 32, 4);
  for (uint32_t i = 0; i < chunk_count; ++i) {
    uint8_t* e = bytes.data() + 64 + 32 * i;
    if (std::memcmp(e, tag, 4) != 0) continue;
    uint64_t offset, size, count;
    std::memcpy(&offset, e + 8, 8);
    std::memcpy(&size, e + 16, 8);
    std::memcpy(&count, e + 24, 8);
    edit(bytes.data() + offset, size_t(size), &count);
    std::memcpy(e + 24, &count, 8);
    const uint32_t crc = crc32(bytes.data() + offset, size_t(size));
    std::memcpy(e + 4, &crc, 4);
  }
  const uint32_t table_crc = crc32(bytes.data() + 64, size_t(chunk_count) * 32);
  std::memcpy(bytes.data() + 36, &table_crc, 4);
  const uint32_t header_crc = crc32(bytes.data(), 60);
  std::memcpy(bytes.data() + 60, &header_crc, 4);
  return bytes;
}

// The voxels a sphere of `radius` voxels about `centre` passes through (their centres within
// half a voxel diagonal of it), possibly at negative coordinates.
inline std::vector<glm::ivec3> sphere_shell(float radius, glm::vec3 centre) {
  std::vector<glm::ivec3> out;
  const int lo = int(std::floor(centre.x - radius)) - 2, hi = int(std::ceil(centre.x + radius)) + 2;
  for (int z = lo; z <= hi; ++z)
    for (int y = lo; y <= hi; ++y)
      for (int x = lo; x <= hi; ++x) {
        const float d = glm::length(glm::vec3(x, y, z) + 0.5f - centre);
        if (std::abs(d - radius) < 0.866f) out.push_back({x, y, z});
      }
  return out;
}

// The brick table of a voxel set, records in the index's order (runtime/voxel_index.h);
// `order` gets the voxels in record order.
inline std::vector<VoxelBrick> bricks_of(std::vector<glm::ivec3> voxels, std::vector<glm::ivec3>* order) {
  std::sort(voxels.begin(), voxels.end(), voxel_record_less);
  *order = voxels;
  return build_voxel_bricks(voxels);
}

// A volume asset of `voxels` (one camera; records unseen but for every 7th, which has a sample).
inline AssetData volume_asset(const std::vector<glm::ivec3>& voxels) {
  AssetData d;
  std::vector<glm::ivec3> order;
  d.voxel_bricks = bricks_of(voxels, &order);
  d.voxel_grid = VoxelGrid{{-1.f, -2.f, 0.5f}, 0.01f, {0, 0, 0, 0}};
  d.atlas_width = kVolumeRowTexels;
  d.atlas_height = uint32_t((order.size() + kVolumeRowTexels - 1) / kVolumeRowTexels);
  d.texel_size = d.voxel_grid.voxel_size;
  d.cameras = arc_cameras(1);
  d.sample_offsets.push_back(0);
  for (size_t r = 0; r < order.size(); ++r) {
    TexelRecord t{};
    t.texel = uint32_t(r);
    const glm::vec3 p = glm::vec3(d.voxel_grid.origin[0], d.voxel_grid.origin[1], d.voxel_grid.origin[2]) +
                        (glm::vec3(order[r]) + 0.5f) * d.voxel_grid.voxel_size;
    for (int c = 0; c < 3; ++c) t.position[c] = p[c];
    encode_normal_oct(glm::vec3(0, -1, 0), t.normal);
    if (r % 7 == 0) {
      Sample8 s{};
      s.camera = 0;
      s.t_n[0] = s.t_n[1] = s.t_n[2] = 100;
      s.weight = 255;
      d.samples8.push_back(s);
    } else {
      t.flags = kTexelUnseen;
    }
    d.texels.push_back(t);
    d.sample_offsets.push_back(d.samples8.size());
  }
  return d;
}

inline glm::vec3 texture_rgb(const ViewTexture& t, uint32_t texel) {
  return {t.rgb[3 * texel], t.rgb[3 * texel + 1], t.rgb[3 * texel + 2]};
}

// A plane asset (make_plane_asset, the runtime benchmark's: texel (i, j) at x = x0 + (i + 0.5) h,
// z = z1 - (j + 0.5) h, y = 0, with h its texel size) as a volume asset: texel (i, j) becomes
// voxel (i, 0, -j - 1), the voxel that holds its point, with the same records and samples (srgb8),
// in the volume's record order.
inline AssetData volume_of_plane(const AssetData& atlas) {
  const float h = atlas.texel_size;
  float x0 = 1e30f, z1 = -1e30f;
  for (const glm::vec3& p : atlas.positions) x0 = std::min(x0, p.x), z1 = std::max(z1, p.z);
  std::vector<glm::ivec3> voxels;
  for (const TexelRecord& t : atlas.texels)
    voxels.push_back({int(t.texel % atlas.atlas_width), 0, -int(t.texel / atlas.atlas_width) - 1});
  std::vector<size_t> order(voxels.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return voxel_record_less(voxels[a], voxels[b]); });
  AssetData v = atlas;
  v.voxel_grid = VoxelGrid{{x0, -0.5f * h, z1}, h, {0, 0, 0, 0}};
  v.atlas_width = kVolumeRowTexels;
  v.atlas_height = uint32_t((voxels.size() + kVolumeRowTexels - 1) / kVolumeRowTexels);
  v.texels.clear();
  v.samples8.clear();
  v.sample_offsets.assign(1, 0);
  std::vector<glm::ivec3> sorted;
  for (size_t r = 0; r < order.size(); ++r) {
    const size_t k = order[r];
    TexelRecord t = atlas.texels[k];
    t.texel = uint32_t(r);
    v.texels.push_back(t);
    for (uint64_t s = atlas.sample_offsets[k]; s < atlas.sample_offsets[k + 1]; ++s) v.samples8.push_back(atlas.samples8[s]);
    v.sample_offsets.push_back(v.samples8.size());
    sorted.push_back(voxels[k]);
  }
  v.voxel_bricks = build_voxel_bricks(sorted);
  v.uvs.assign(v.positions.size(), glm::vec2(0.f));
  return v;
}

}  // namespace machtex::test
