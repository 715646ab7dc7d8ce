// Texture-space parallax over the baked height field (runtime/relief.h). The march is parallax
// occlusion mapping (Tatarchuk 2006; Policarpo, Oliveira and Comba 2005 for the bisection) run
// once per texel record in texture space instead of once per pixel, with the proxy's own
// texel-space frame per record instead of a tangent frame per vertex.

#include "runtime/relief.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/parallel.h"
#include "runtime/seam_filter.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MACHTEX_RELIEF_AVX512 1
#include <immintrin.h>
#else
#define MACHTEX_RELIEF_AVX512 0
#endif

#include "runtime/detail/relief_kernel.h"

namespace machtex {

namespace detail {
namespace {
ReliefKernel g_relief_kernel = ReliefKernel::best;

bool cpu_has_avx512() {
#if MACHTEX_RELIEF_AVX512
  static const bool has = __builtin_cpu_supports("avx512f");
  return has;
#else
  return false;
#endif
}
}  // namespace

// The AVX-512 kernel runs the next march.
static bool avx512_kernel() { return g_relief_kernel == ReliefKernel::best && cpu_has_avx512(); }

void set_relief_kernel(ReliefKernel kernel) { g_relief_kernel = kernel; }
const char* relief_kernel_name() { return avx512_kernel() ? "avx512" : "scalar"; }
}  // namespace detail

bool parse_relief_switch(const std::string& text, bool* out) {
  if (text == "on") *out = true;
  else if (text == "off") *out = false;
  else return false;
  return true;
}

ReliefField::ReliefField(const AssetView& asset) : asset_(&asset) {
  if (!asset.has_relief() || asset.relief_pages.size != asset.pages) return;
  has_relief_ = true;
  width_ = int(asset.atlas_width);
  height_ = int(asset.atlas_height);
  page_height_ = height_ / int(std::max<uint32_t>(asset.pages, 1));
  const size_t records = asset.texels.size;
  record_at_.assign(size_t(width_) * height_, -1);
  chart_.assign(records, 0);
  normal_.resize(records);
  displaced_.resize(records);
  grad_x_.assign(records, glm::vec3(0));
  grad_y_.assign(records, glm::vec3(0));
  cells_.assign(size_t(width_) * height_, Cell{std::numeric_limits<float>::quiet_NaN(), -1});
  centre_.resize(records);
  page_.resize(records);
  const uint32_t page_texels = uint32_t(width_) * uint32_t(std::max(page_height_, 1));
  for (size_t r = 0; r < records; ++r) {
    const TexelRecord& t = asset.texels[r];
    record_at_[t.texel] = int32_t(r);
    centre_[r] = glm::vec2(float(t.texel % uint32_t(width_)) + 0.5f, float(t.texel / uint32_t(width_)) + 0.5f);
    page_[r] = uint32_t(std::min<size_t>(t.texel / page_texels, asset.relief_pages.size - 1));
    cells_[t.texel] = Cell{asset.heights[r], (t.flags & kTexelUnseen) ? -1 : int32_t(r)};
    if (!asset.texel_charts.empty()) chart_[r] = asset.texel_charts[r];
    normal_[r] = decode_normal_oct(t.normal);
    displaced_[r] = glm::vec3(t.position[0], t.position[1], t.position[2]) + asset.heights[r] * normal_[r];
  }
  // The texel-space frame of each record: dp/dx and dp/dy by differences with its chart
  // neighbours (central where both exist), then the pseudo-inverse that maps a tangential world
  // offset to a texel offset. A record with no neighbour along an axis has no frame: it never marches.
  auto pos = [&](size_t r) {
    const TexelRecord& t = asset.texels[r];
    return glm::vec3(t.position[0], t.position[1], t.position[2]);
  };
  auto neighbour = [&](size_t r, int dx, int dy) -> int32_t {
    const uint32_t texel = asset.texels[r].texel;
    const int x = int(texel % uint32_t(width_)) + dx, y = int(texel / uint32_t(width_)) + dy;
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
    const int32_t q = record_at_[size_t(y) * width_ + x];
    return q >= 0 && chart_[size_t(q)] == chart_[r] ? q : -1;
  };
  parallel_for(records, 16384, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      glm::vec3 d[2];
      bool ok = true;
      for (int axis = 0; axis < 2 && ok; ++axis) {
        const int32_t a = neighbour(r, axis == 0 ? 1 : 0, axis == 1 ? 1 : 0);
        const int32_t b = neighbour(r, axis == 0 ? -1 : 0, axis == 1 ? -1 : 0);
        if (a >= 0 && b >= 0) d[axis] = 0.5f * (pos(size_t(a)) - pos(size_t(b)));
        else if (a >= 0) d[axis] = pos(size_t(a)) - pos(r);
        else if (b >= 0) d[axis] = pos(r) - pos(size_t(b));
        else ok = false;
      }
      if (!ok) continue;
      const float xx = glm::dot(d[0], d[0]), xy = glm::dot(d[0], d[1]), yy = glm::dot(d[1], d[1]);
      const float det = xx * yy - xy * xy;
      if (!(det > 1e-12f * xx * yy) || !std::isfinite(det)) continue;
      const float inv = 1.f / det;
      grad_x_[r] = (yy * inv) * d[0] - (xy * inv) * d[1];
      grad_y_[r] = (xx * inv) * d[1] - (xy * inv) * d[0];
    }
  });
  if (!asset.texel_charts.empty()) seams_ = std::make_unique<SeamNeighbourhood>(asset);
  build_tiles();
}

void ReliefField::build_tiles() {
  const AssetView& asset = *asset_;
  const size_t records = asset.texels.size;
  const int size = 1 << kTileShift;
  tiles_x_ = (width_ + size - 1) / size;
  tiles_y_ = (height_ + size - 1) / size;
  const size_t tiles = size_t(tiles_x_) * tiles_y_;
  auto tile_of = [&](uint32_t texel) {
    return size_t(texel / uint32_t(width_) >> kTileShift) * tiles_x_ + ((texel % uint32_t(width_)) >> kTileShift);
  };
  // Bounds: each tile's own, then dilated over its 3 x 3 neighbourhood (empty tiles count as the
  // proxy, h = 0).
  std::vector<glm::vec2> own(tiles, glm::vec2(0.f));
  std::vector<uint8_t> any(tiles, 0);
  for (size_t r = 0; r < records; ++r) {
    const size_t t = tile_of(asset.texels[r].texel);
    const float h = asset.heights[r];
    own[t] = any[t] ? glm::vec2(std::min(own[t].x, h), std::max(own[t].y, h)) : glm::vec2(h, h);
    any[t] = 1;
  }
  bounds_.assign(tiles, glm::vec2(0.f));
  for (int ty = 0; ty < tiles_y_; ++ty)
    for (int tx = 0; tx < tiles_x_; ++tx) {
      glm::vec2 b(0.f);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = tx + dx, y = ty + dy;
          if (x < 0 || y < 0 || x >= tiles_x_ || y >= tiles_y_) continue;
          const glm::vec2 o = own[size_t(y) * tiles_x_ + x];
          b = glm::vec2(std::min(b.x, o.x), std::max(b.y, o.y));
        }
      bounds_[size_t(ty) * tiles_x_ + tx] = b;
    }
  active_.clear();
  for (size_t r = 0; r < records; ++r) {
    const glm::vec2 b = bounds_[tile_of(asset.texels[r].texel)];
    if (b.x != 0.f || b.y != 0.f) active_.push_back(uint32_t(r));
  }
  // The fade's tiles: the record nearest each tile's centre, the cameras seeing any of its records.
  camera_centres_.clear();
  for (const Camera& c : asset.cameras) camera_centres_.push_back(glm::vec3(c.center()));
  const size_t words = (asset.cameras.size() + 63) / 64;
  std::vector<uint64_t> seen(tiles * words, 0);
  std::vector<float> nearest(tiles, std::numeric_limits<float>::infinity());
  fade_point_.assign(tiles, glm::vec3(0.f));
  fade_has_point_.assign(tiles, 0);
  const bool srgb8 = asset.encoding == SampleEncoding::srgb8;
  for (size_t r = 0; r < records; ++r) {
    const TexelRecord& rec = asset.texels[r];
    const size_t t = tile_of(rec.texel);
    const int x = int(rec.texel % uint32_t(width_)), y = int(rec.texel / uint32_t(width_));
    const float cx = float(x & (size - 1)) - 0.5f * float(size - 1), cy = float(y & (size - 1)) - 0.5f * float(size - 1);
    const float d = cx * cx + cy * cy;
    if (d < nearest[t]) {
      nearest[t] = d;
      fade_point_[t] = glm::vec3(rec.position[0], rec.position[1], rec.position[2]);
      fade_has_point_[t] = 1;
    }
    for (uint64_t i = asset.sample_offsets[r]; i < asset.sample_offsets[r + 1]; ++i) {
      const uint16_t c = srgb8 ? asset.samples8[i].camera : asset.samples_half[i].camera;
      seen[t * words + c / 64] |= uint64_t(1) << (c % 64);
    }
  }
  fade_offsets_.assign(tiles + 1, 0);
  fade_cameras_.clear();
  for (size_t t = 0; t < tiles; ++t) {
    for (size_t c = 0; c < asset.cameras.size(); ++c)
      if ((seen[t * words + c / 64] >> (c % 64)) & 1u) fade_cameras_.push_back(uint16_t(c));
    fade_offsets_[t + 1] = uint32_t(fade_cameras_.size());
  }
}

ReliefField::~ReliefField() = default;
ReliefField::ReliefField(ReliefField&&) noexcept = default;
ReliefField& ReliefField::operator=(ReliefField&&) noexcept = default;

size_t ReliefField::bytes() const {
  return record_at_.size() * sizeof(int32_t) + cells_.size() * sizeof(Cell) + chart_.size() * sizeof(uint32_t) +
         centre_.size() * sizeof(glm::vec2) + page_.size() * sizeof(uint32_t) +
         bounds_.size() * sizeof(glm::vec2) + active_.size() * sizeof(uint32_t) +
         (normal_.size() + displaced_.size() + grad_x_.size() + grad_y_.size()) * sizeof(glm::vec3) +
         fade_point_.size() * (sizeof(glm::vec3) + 1) + fade_offsets_.size() * sizeof(uint32_t) +
         fade_cameras_.size() * sizeof(uint16_t);
}

namespace {

// floor() for texel coordinates, inline (std::floor is a library call without SSE4.1).
inline int floor_int(float v) {
  const int i = int(v);
  return i - (v < float(i));
}


}  // namespace

// One view's march over a field (the steps of march_relief).
class ReliefMarcher {
 public:
  // How a record is marched for this viewer: the share alpha of the viewer's own direction in the
  // march's direction, and the checked direction it turns to (unit, from the surface toward the
  // cameras).
  struct Aim {
    float alpha = 1.f;
    glm::vec3 checked{0.f};
  };

  ReliefMarcher(const ReliefField& f, const glm::vec3& viewer, const ReliefOptions& o)
      : f_(f), asset_(*f.asset_), viewer_(viewer), max_steps_(std::clamp(o.max_steps, 1, 1024)),
        refine_(std::clamp(o.refine_steps, 0, 16)), min_cos_(std::clamp(o.min_cos, 1e-3f, 1.f)) {
    aim_tiles(o);
    // The kernel indexes records (3 r), texels and tiles (2 t) in 32-bit lanes.
    const uint64_t texels = uint64_t(f.width_) * uint64_t(f.height_);
    avx512_ = detail::avx512_kernel() && 3 * uint64_t(asset_.texels.size) < (1ull << 31) && texels < (1ull << 31);
  }

  // Record r's aim: the tiles' aims, bilinear between tile centres.
  Aim aim_at(size_t r) const {
    if (tile_aim_.empty()) return Aim{};
    const uint32_t texel = asset_.texels[r].texel;
    {
      const int tx = std::min(int(texel % uint32_t(f_.width_)) >> ReliefField::kTileShift, f_.tiles_x_ - 1);
      const int ty = std::min(int(texel / uint32_t(f_.width_)) >> ReliefField::kTileShift, f_.tiles_y_ - 1);
      if (all_viewer_[size_t(ty) * f_.tiles_x_ + tx]) return Aim{};  // every tile around: alpha 1
    }
    const int size = 1 << ReliefField::kTileShift;
    const float fx = (float(texel % uint32_t(f_.width_)) + 0.5f) / float(size) - 0.5f;
    const float fy = (float(texel / uint32_t(f_.width_)) + 0.5f) / float(size) - 0.5f;
    const int x0 = floor_int(fx), y0 = floor_int(fy);
    const float ax = fx - float(x0), ay = fy - float(y0);
    const int own_x = std::clamp(int(texel % uint32_t(f_.width_)) >> ReliefField::kTileShift, 0, f_.tiles_x_ - 1);
    const int own_y = std::clamp(int(texel / uint32_t(f_.width_)) >> ReliefField::kTileShift, 0, f_.tiles_y_ - 1);
    const Aim& own = tile_aim_[size_t(own_y) * f_.tiles_x_ + own_x];
    auto at = [&](int x, int y) -> const Aim& {  // a tile without a point (off the proxy) takes the record's own
      if (x < 0 || y < 0 || x >= f_.tiles_x_ || y >= f_.tiles_y_) return own;
      const size_t t = size_t(y) * f_.tiles_x_ + x;
      return f_.fade_has_point_[t] ? tile_aim_[t] : own;
    };
    const float w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
    const Aim* q[4] = {&at(x0, y0), &at(x0 + 1, y0), &at(x0, y0 + 1), &at(x0 + 1, y0 + 1)};
    if (q[0]->alpha >= 1.f && q[1]->alpha >= 1.f && q[2]->alpha >= 1.f && q[3]->alpha >= 1.f) return Aim{};
    Aim out{0.f, glm::vec3(0.f)};
    for (int i = 0; i < 4; ++i) {
      out.alpha += w[i] * q[i]->alpha;
      out.checked += w[i] * q[i]->checked;
    }
    const float len = glm::length(out.checked);
    if (len > 0.f) out.checked /= len;
    else out.alpha = 1.f;  // no camera anywhere near: the viewer's own direction
    return out;
  }

  // Record r's crossing, marched along direction `d` (unit, from the viewer's side into the
  // surface): its source record.
  uint32_t march(size_t r, const glm::vec3& d) const;

  // The sources of n records (their march directions as march_direction gives them), and each
  // one's alpha: the kernel chosen by detail::set_relief_kernel, the same bits either way.
  void march_batch(const uint32_t* records, size_t n, uint32_t* sources, float* alphas) const;

  const glm::vec3& viewer() const { return viewer_; }

 private:
  // Per tile, for this viewer: theta, the angle between the direction to the viewer and the
  // nearest direction to a camera that sees the tile; alpha = 1 within fade_start, 0 beyond
  // fade_end; the checked direction, the mean of the directions to the cameras within fade_start
  // of the nearest, weighted down linearly to 0 at fade_start beyond it (so that it turns
  // smoothly as the nearest camera changes). Empty: no fade.
  void aim_tiles(const ReliefOptions& o) {
    if (!(o.fade_end > 0.f)) return;
    const float start = std::clamp(o.fade_start, 0.f, 180.f), end = std::max(std::clamp(o.fade_end, 0.f, 180.f), start + 1e-3f);
    const float width = std::max(start, 1.f) * (3.14159265f / 180.f);
    tile_aim_.assign(f_.fade_point_.size(), Aim{});
    parallel_for(tile_aim_.size(), 256, [&](size_t begin, size_t stop) {
      std::vector<std::pair<float, glm::vec3>> cams;
      for (size_t t = begin; t < stop; ++t) {
        if (!f_.fade_has_point_[t]) continue;
        const glm::vec3 p = f_.fade_point_[t];
        const glm::vec3 to_viewer = glm::normalize(viewer_ - p);
        cams.clear();
        float nearest = 1e9f;
        for (uint32_t i = f_.fade_offsets_[t]; i < f_.fade_offsets_[t + 1]; ++i) {
          const glm::vec3 u = glm::normalize(f_.camera_centres_[f_.fade_cameras_[i]] - p);
          const float theta = std::acos(std::clamp(glm::dot(to_viewer, u), -1.f, 1.f));
          cams.push_back({theta, u});
          nearest = std::min(nearest, theta);
        }
        Aim& a = tile_aim_[t];
        if (cams.empty()) continue;  // alpha 1: nothing to turn to
        glm::vec3 sum(0.f);
        for (const auto& [theta, u] : cams) sum += std::max(0.f, 1.f - (theta - nearest) / width) * u;
        a.checked = glm::normalize(sum);
        a.alpha = std::clamp((end - nearest * (180.f / 3.14159265f)) / (end - start), 0.f, 1.f);
      }
    });
    // Tiles whose 3 x 3 tiles all march along the viewer's direction (the bilinear aim of any of
    // their records is alpha 1 then, whatever the weights).
    all_viewer_.assign(tile_aim_.size(), 0);
    for (int ty = 0; ty < f_.tiles_y_; ++ty)
      for (int tx = 0; tx < f_.tiles_x_; ++tx) {
        bool all = true;
        for (int dy = -1; dy <= 1 && all; ++dy)
          for (int dx = -1; dx <= 1 && all; ++dx) {
            const int x = tx + dx, y = ty + dy;
            if (x < 0 || y < 0 || x >= f_.tiles_x_ || y >= f_.tiles_y_) continue;
            const size_t t = size_t(y) * f_.tiles_x_ + x;
            all = !f_.fade_has_point_[t] || tile_aim_[t].alpha >= 1.f;
          }
        all_viewer_[size_t(ty) * f_.tiles_x_ + tx] = all;
      }
  }

#if MACHTEX_RELIEF_AVX512
  // Up to 16 records at once (n <= 16), lane for lane the scalar march_direction and march; the
  // bits of the lanes it leaves to them (returned): a record whose aim turns, a probe beyond the
  // ray's chart (where the seam map decides).
  uint32_t march16(const uint32_t* records, int n, uint32_t* sources, float* alphas) const;
#endif

  const ReliefField& f_;
  const AssetView& asset_;
  glm::vec3 viewer_;
  int max_steps_, refine_;
  float min_cos_;
  bool avx512_ = false;  // march16 runs the batches
  std::vector<Aim> tile_aim_;
  std::vector<int32_t> all_viewer_;  // per tile: its 3 x 3 tiles all have alpha 1 (or no point);
                                     // 32-bit for the kernel's gathers
};

uint32_t ReliefMarcher::march(size_t r, const glm::vec3& d) const {
  const TexelRecord& rec = asset_.texels[r];
  if (rec.flags & kTexelUnseen) return uint32_t(r);
  if (f_.grad_x_[r] == glm::vec3(0) && f_.grad_y_[r] == glm::vec3(0)) return uint32_t(r);
  const glm::vec3 n = f_.normal_[r];
  const float dn = glm::dot(d, n);
  if (!(dn < 0.f)) return uint32_t(r);
  // Along the ray x(z) = p + (z / dn) d, at height z above the proxy; its tangential part moves the
  // texel coordinates by z * step, step = (grad . d_t) / dn.
  const float dn_c = -std::max(-dn, min_cos_);
  const glm::vec3 d_t = d - dn * n;
  const glm::vec2 step(glm::dot(f_.grad_x_[r], d_t) / dn_c, glm::dot(f_.grad_y_[r], d_t) / dn_c);
  const float step_len = glm::length(step);
  const ReliefPage& page = asset_.relief_pages[f_.page_[r]];
  float z_top = page.h_max, z_bottom = page.h_min;
  const int width = f_.width_, height = f_.height_;
  const glm::vec2 c0 = f_.centre_[r];
  // Narrow the bounds to the tiles the footprint crosses (samples a tile apart, each tile's bound
  // covering a tile around it).
  if (z_top > z_bottom) {
    const int size = 1 << ReliefField::kTileShift;
    const float span = (z_top - z_bottom) * step_len;
    const int samples = int(std::ceil(span / float(size))) + 1;
    glm::vec2 b(std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity());
    for (int i = 0; i <= samples; ++i) {
      const glm::vec2 c = c0 + (z_top + (z_bottom - z_top) * float(i) / float(samples)) * step;
      const int tx = std::clamp(floor_int(c.x) >> ReliefField::kTileShift, 0, f_.tiles_x_ - 1);
      const int ty = std::clamp(floor_int(c.y) >> ReliefField::kTileShift, 0, f_.tiles_y_ - 1);
      const glm::vec2 t = f_.bounds_[size_t(ty) * f_.tiles_x_ + tx];
      b = glm::vec2(std::min(b.x, t.x), std::max(b.y, t.y));
    }
    z_top = std::min(z_top, b.y);
    z_bottom = std::max(z_bottom, b.x);
  }
  z_bottom = std::min(z_bottom, z_top);
  const float footprint = (z_top - z_bottom) * step_len;                            // texels marched
  const float reach = std::max(std::abs(z_top), std::abs(z_bottom)) * step_len;  // farthest offset
  if (reach < 0.5f) return uint32_t(r);
  const uint32_t chart = f_.chart_[r];
  const int steps = std::clamp(int(std::ceil(0.5f * footprint)), 1, max_steps_);
  // The height field at height z along the ray: the record there and its height (q < 0:
  // nothing there, the march stops at the chart's border). One chart and no seam map (a
  // single-chart atlas): a step reads the height image alone, and the record is looked up once,
  // where the march ends.
  const bool one_chart = !f_.seams_;
  auto probe = [&](float z, int32_t* q) {
    const glm::vec2 c = c0 + z * step;
    if (one_chart) {
      const int x = floor_int(c.x), y = floor_int(c.y);
      if (x < 0 || y < 0 || x >= width || y >= height) return *q = -1, 0.f;
      const size_t t = size_t(y) * width + x;
      const float h = f_.cells_[t].h;
      *q = h == h ? int32_t(t) : -1;  // a texel index here, turned into a record below
      return h == h ? h : 0.f;
    }
    // The record showing the surface there as seen from the ray's chart (SeamNeighbourhood::locate).
    uint32_t texel;
    *q = f_.seams_->locate(chart, floor_int(c.x), floor_int(c.y), &texel) ? f_.record_at_[texel] : -1;
    return *q >= 0 ? asset_.heights[size_t(*q)] : 0.f;
  };
  auto record_of = [&](int32_t q) { return one_chart ? f_.record_at_[size_t(q)] : q; };
  int32_t last = one_chart ? int32_t(rec.texel) : int32_t(r);
  float z_above = z_top;
  int32_t hit = -1;
  float z_hit = z_bottom;
  for (int i = 0; i <= steps; ++i) {
    const float z = z_top - (z_top - z_bottom) * float(i) / float(steps);
    int32_t q;
    const float h = probe(z, &q);
    if (q < 0) break;  // left the chart where no crossing continues it
    if (z <= h) {
      hit = q;
      z_hit = z;
      break;
    }
    last = q;
    z_above = z;
  }
  uint32_t source;
  if (hit >= 0) {
    // Bisection between the last height above the field and the first below it.
    float lo = z_hit, hi = z_above;
    for (int i = 0; i < refine_ && hi - lo > 0.f; ++i) {
      const float mid = 0.5f * (lo + hi);
      int32_t q;
      const float h = probe(mid, &q);
      if (q < 0 || mid <= h) {
        if (q >= 0) hit = q;
        lo = mid;
      } else {
        hi = mid;
      }
    }
    source = uint32_t(record_of(hit));
  } else {
    source = uint32_t(record_of(last));
  }
  // A crossing on a record no camera sees keeps the record's own samples (relief.h).
  return (asset_.texels[source].flags & kTexelUnseen) ? uint32_t(r) : source;
}

// The march's direction at record r: the viewer's, turned toward the checked direction as alpha
// falls (relief.h).
static glm::vec3 march_direction(const ReliefField& f, const ReliefMarcher& marcher, size_t r, const glm::vec3& p,
                          float* alpha) {
  const ReliefMarcher::Aim aim = marcher.aim_at(r);
  *alpha = aim.alpha;
  glm::vec3 to_viewer = marcher.viewer() - p;
  const float len = glm::length(to_viewer);
  to_viewer = len > 0.f ? to_viewer / len : f.normal(r);
  if (aim.alpha >= 1.f) return -to_viewer;
  const glm::vec3 w = aim.alpha * to_viewer + (1.f - aim.alpha) * aim.checked;
  const float wl = glm::length(w);
  return -(wl > 0.f ? w / wl : to_viewer);
}

void ReliefMarcher::march_batch(const uint32_t* records, size_t n, uint32_t* sources, float* alphas) const {
  auto scalar = [&](size_t i) {
    const size_t r = records[i];
    const TexelRecord& t = asset_.texels[r];
    const glm::vec3 d = march_direction(f_, *this, r, glm::vec3(t.position[0], t.position[1], t.position[2]), &alphas[i]);
    sources[i] = march(r, d);
  };
#if MACHTEX_RELIEF_AVX512
  if (avx512_) {
    for (size_t i = 0; i < n; i += 16) {
      // The per-record tables two batches ahead (gathers do not set off the hardware's prefetch).
      for (size_t j = i + 32; j < std::min(n, i + 48); j += 2) {
        const size_t q = records[j];
        __builtin_prefetch(&asset_.texels[q]);
        __builtin_prefetch(&f_.normal_[q]);
        __builtin_prefetch(&f_.grad_x_[q]);
        __builtin_prefetch(&f_.grad_y_[q]);
        __builtin_prefetch(&f_.centre_[q]);
      }
      uint32_t rest = march16(records + i, int(std::min<size_t>(16, n - i)), sources + i, alphas + i);
      for (; rest; rest &= rest - 1) scalar(i + size_t(__builtin_ctz(rest)));
    }
    return;
  }
#endif
  for (size_t i = 0; i < n; ++i) scalar(i);
}

#if MACHTEX_RELIEF_AVX512
// The kernel's vector arithmetic: each helper is the scalar march's operation lane by lane.
#define MACHTEX_AVX512 __attribute__((target("avx512f"), always_inline)) inline
// GCC 12's AVX-512 intrinsics start several conversions from _mm512_undefined_*(), which its
// uninitialised-use analysis reports once they are inlined: a known false positive (GCC bug 105593).
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
namespace {
MACHTEX_AVX512 __m512i floor_int16(__m512 v) {  // floor_int per lane: int(v) - (v < float(int(v)))
  const __m512i i = _mm512_cvttps_epi32(v);
  const __mmask16 below = _mm512_cmp_ps_mask(v, _mm512_cvtepi32_ps(i), _CMP_LT_OQ);
  return _mm512_mask_sub_epi32(i, below, i, _mm512_set1_epi32(1));
}
MACHTEX_AVX512 __m512 neg16(__m512 v) {  // -v (AVX-512F has no float xor)
  return _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(v), _mm512_set1_epi32(int32_t(0x80000000u))));
}
MACHTEX_AVX512 __m512 abs16(__m512 v) {
  return _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(v), _mm512_set1_epi32(0x7fffffff)));
}
// 16 consecutive vec3 (48 floats) into their x, y and z lanes.
MACHTEX_AVX512 void load_vec3x16(const float* p, __m512* x, __m512* y, __m512* z) {
  const __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), c = _mm512_loadu_ps(p + 32);
  const __m512i x1 = _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0);
  const __m512i x2 = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29);
  const __m512i y1 = _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0);
  const __m512i y2 = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30);
  const __m512i z1 = _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0);
  const __m512i z2 = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31);
  *x = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, x1, b), x2, c);
  *y = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, y1, b), y2, c);
  *z = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, z1, b), z2, c);
}
// 16 consecutive vec2 (32 floats) into their x and y lanes.
MACHTEX_AVX512 void load_vec2x16(const float* p, __m512* x, __m512* y) {
  const __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16);
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  *x = _mm512_permutex2var_ps(a, even, b);
  *y = _mm512_permutex2var_ps(a, _mm512_add_epi32(even, _mm512_set1_epi32(1)), b);
}
MACHTEX_AVX512 __m512 dot3(__m512 ax, __m512 ay, __m512 az, __m512 bx, __m512 by, __m512 bz) {  // glm::dot
  return _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(ax, bx), _mm512_mul_ps(ay, by)), _mm512_mul_ps(az, bz));
}
MACHTEX_AVX512 __m512 gather_f(__mmask16 m, __m512i index, const float* base) {
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), m, index, base, 4);
}
MACHTEX_AVX512 __m512i gather_i(__mmask16 m, __m512i index, const void* base) {
  return _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, index, base, 4);
}
// A TexelRecord field (bytes `offset` into the record) of the records index3 / 3 (24-byte records, so
// index3 = 3 r with scale 8).
MACHTEX_AVX512 __m512 gather_record_f(__mmask16 m, __m512i index3, const TexelRecord* texels, size_t offset) {
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), m, index3, reinterpret_cast<const char*>(texels) + offset, 8);
}
MACHTEX_AVX512 __m512i gather_record_i(__mmask16 m, __m512i index3, const TexelRecord* texels, size_t offset) {
  return _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, index3, reinterpret_cast<const char*>(texels) + offset, 8);
}
// One probe of 16 rays at heights z (march's probe): the texel there and its height; `valid` the
// lanes with a texel of the ray's own chart (one chart: any proxy texel) and `beyond` the lanes a
// multi-chart march must hand to the seam map (the scalar march).
struct Probe16 {
  __m512i texel;
  __m512 h;
  __mmask16 valid, beyond;
};

// The rays of a batch: texel = c0 + z step; the atlas; a multi-chart field's chart map and each
// ray's chart (chart_map null: one chart).
struct Probe16Rays {
  __m512 c0x, c0y, sx, sy;
  __m512i width, height, chart;
  const float* height_at;  // the cells' heights, 8 bytes apart
  const uint32_t* chart_map;
};

// One probe of the lanes of m at heights z (march()'s probe).
MACHTEX_AVX512 Probe16 probe16(const Probe16Rays& a, __m512 z, __mmask16 m) {
  Probe16 p;
  const __m512i x = floor_int16(_mm512_add_ps(a.c0x, _mm512_mul_ps(z, a.sx)));
  const __m512i y = floor_int16(_mm512_add_ps(a.c0y, _mm512_mul_ps(z, a.sy)));
  const __mmask16 in = _mm512_mask_cmpge_epi32_mask(m, x, _mm512_setzero_si512()) &
                       _mm512_mask_cmpge_epi32_mask(m, y, _mm512_setzero_si512()) &
                       _mm512_mask_cmplt_epi32_mask(m, x, a.width) & _mm512_mask_cmplt_epi32_mask(m, y, a.height);
  p.texel = _mm512_add_epi32(_mm512_mullo_epi32(y, a.width), x);
  if (!a.chart_map) {
    p.h = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), in, p.texel, a.height_at, 8);
    p.valid = _mm512_mask_cmp_ps_mask(in, p.h, p.h, _CMP_EQ_OQ);
    p.h = _mm512_maskz_mov_ps(p.valid, p.h);
    p.beyond = 0;
  } else {
    p.valid = _mm512_mask_cmpeq_epi32_mask(in, gather_i(in, p.texel, a.chart_map), a.chart);
    p.h = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), p.valid, p.texel, a.height_at, 8);
    p.beyond = m & ~p.valid;
  }
  return p;
}

// ReliefField::kTileShift, for the kernel's free functions (checked in march16).
constexpr int kTileShift16 = 3;

// What a batch reads of the field, as flat arrays (the kernel's steps are free functions).
struct Tables16 {
  const TexelRecord* texels;
  const float *normal, *grad_x, *grad_y, *centre;  // vec3, vec3, vec3, vec2 per record
  const uint32_t *page, *chart;                   // per record
  const float* pages;                             // ReliefPage: (h_min, h_max, range, 0) per page
  const float* bounds;                            // (min, max) per tile
  int tiles_x, tiles_y;
};

// A batch's lanes between the steps (march()'s locals, 16 records at a time). Lanes leave `act`
// where march() returns the record itself.
struct Lanes16 {
  __mmask16 live, act;
  bool run16;  // 16 consecutive records: their tables are loaded, not gathered
  size_t r0;
  __m512i r, r3;
  __m512 c0x, c0y, nx, ny, nz, dx, dy, dz;  // texel centre, normal, march direction
  __m512 sx, sy, step_len, z_top, z_bottom;  // texel offset per unit height, the heights marched
};

// The records, their texel centres and normals, and march_direction where the aim is the
// viewer's own direction: d = -(viewer - p) / |viewer - p| (the normal at the viewer's point).
MACHTEX_AVX512 void load_lanes16(const Tables16& t, const uint32_t* records, int n, const glm::vec3& viewer, Lanes16* l) {
  l->live = n >= 16 ? __mmask16(0xffff) : __mmask16((1u << n) - 1);
  l->r = _mm512_maskz_loadu_epi32(l->live, records);
  const __m512i r2 = _mm512_add_epi32(l->r, l->r), one = _mm512_set1_epi32(1);
  l->r3 = _mm512_add_epi32(r2, l->r);
  l->run16 = n == 16 && records[15] - records[0] == 15;
  l->r0 = records[0];
  if (l->run16) {
    load_vec2x16(t.centre + 2 * l->r0, &l->c0x, &l->c0y);
    load_vec3x16(t.normal + 3 * l->r0, &l->nx, &l->ny, &l->nz);
  } else {
    l->c0x = gather_f(l->live, r2, t.centre);
    l->c0y = gather_f(l->live, _mm512_add_epi32(r2, one), t.centre);
    l->nx = gather_f(l->live, l->r3, t.normal);
    l->ny = gather_f(l->live, _mm512_add_epi32(l->r3, one), t.normal);
    l->nz = gather_f(l->live, _mm512_add_epi32(l->r3, _mm512_set1_epi32(2)), t.normal);
  }
  const __m512 px = gather_record_f(l->live, l->r3, t.texels, 4), py = gather_record_f(l->live, l->r3, t.texels, 8),
               pz = gather_record_f(l->live, l->r3, t.texels, 12);
  __m512 tx = _mm512_sub_ps(_mm512_set1_ps(viewer.x), px), ty = _mm512_sub_ps(_mm512_set1_ps(viewer.y), py),
         tz = _mm512_sub_ps(_mm512_set1_ps(viewer.z), pz);
  const __m512 len = _mm512_sqrt_ps(dot3(tx, ty, tz, tx, ty, tz));
  const __mmask16 far = _mm512_cmp_ps_mask(len, _mm512_setzero_ps(), _CMP_GT_OQ);
  l->dx = neg16(_mm512_mask_div_ps(l->nx, far, tx, len));
  l->dy = neg16(_mm512_mask_div_ps(l->ny, far, ty, len));
  l->dz = neg16(_mm512_mask_div_ps(l->nz, far, tz, len));
  l->act = l->live & ~_mm512_test_epi32_mask(gather_record_i(l->live, l->r3, t.texels, 20), _mm512_set1_epi32(kTexelUnseen));
}

// march()'s frame: no march without a frame or facing away; the texel offset per unit height
// along the ray, step = (grad . d_t) / dn_c with dn_c = -max(-dn, min_cos), d_t = d - dn n; the
// page's heights.
MACHTEX_AVX512 void frame16(const Tables16& t, float min_cos_clamp, Lanes16* l) {
  __m512 gxx, gxy, gxz, gyx, gyy, gyz;  // (lanes outside act are not read)
  if (l->run16) {
    load_vec3x16(t.grad_x + 3 * l->r0, &gxx, &gxy, &gxz);
    load_vec3x16(t.grad_y + 3 * l->r0, &gyx, &gyy, &gyz);
  } else {
    const __m512i r3y = _mm512_add_epi32(l->r3, _mm512_set1_epi32(1)), r3z = _mm512_add_epi32(l->r3, _mm512_set1_epi32(2));
    gxx = gather_f(l->act, l->r3, t.grad_x), gxy = gather_f(l->act, r3y, t.grad_x), gxz = gather_f(l->act, r3z, t.grad_x);
    gyx = gather_f(l->act, l->r3, t.grad_y), gyy = gather_f(l->act, r3y, t.grad_y), gyz = gather_f(l->act, r3z, t.grad_y);
  }
  const __m512 zero = _mm512_setzero_ps();
  const __mmask16 gx0 = _mm512_cmp_ps_mask(gxx, zero, _CMP_EQ_OQ) & _mm512_cmp_ps_mask(gxy, zero, _CMP_EQ_OQ) &
                        _mm512_cmp_ps_mask(gxz, zero, _CMP_EQ_OQ);
  const __mmask16 gy0 = _mm512_cmp_ps_mask(gyx, zero, _CMP_EQ_OQ) & _mm512_cmp_ps_mask(gyy, zero, _CMP_EQ_OQ) &
                        _mm512_cmp_ps_mask(gyz, zero, _CMP_EQ_OQ);
  l->act &= ~(gx0 & gy0);
  const __m512 dn = dot3(l->dx, l->dy, l->dz, l->nx, l->ny, l->nz);
  l->act &= _mm512_cmp_ps_mask(dn, zero, _CMP_LT_OQ);
  const __m512 neg_dn = neg16(dn), min_cos = _mm512_set1_ps(min_cos_clamp);
  const __m512 dn_c = neg16(_mm512_mask_blend_ps(_mm512_cmp_ps_mask(neg_dn, min_cos, _CMP_LT_OQ), neg_dn, min_cos));
  const __m512 dtx = _mm512_sub_ps(l->dx, _mm512_mul_ps(dn, l->nx)), dty = _mm512_sub_ps(l->dy, _mm512_mul_ps(dn, l->ny)),
               dtz = _mm512_sub_ps(l->dz, _mm512_mul_ps(dn, l->nz));
  l->sx = _mm512_div_ps(dot3(gxx, gxy, gxz, dtx, dty, dtz), dn_c);
  l->sy = _mm512_div_ps(dot3(gyx, gyy, gyz, dtx, dty, dtz), dn_c);
  l->step_len = _mm512_sqrt_ps(_mm512_add_ps(_mm512_mul_ps(l->sx, l->sx), _mm512_mul_ps(l->sy, l->sy)));
  const __m512i page4 =
      _mm512_slli_epi32(l->run16 ? _mm512_loadu_si512(t.page + l->r0) : gather_i(l->act, l->r, t.page), 2);
  l->z_top = gather_f(l->act, _mm512_add_epi32(page4, _mm512_set1_epi32(1)), t.pages);
  l->z_bottom = gather_f(l->act, page4, t.pages);
}

// march()'s narrowing to the bounds of the tiles the footprint crosses, samples a tile apart.
MACHTEX_AVX512 void narrow16(const Tables16& t, Lanes16* l) {
  const __m512 z_top = l->z_top, z_bottom = l->z_bottom;
  const __m512i one = _mm512_set1_epi32(1);
  const __mmask16 narrow = l->act & _mm512_cmp_ps_mask(z_top, z_bottom, _CMP_GT_OQ);
  if (!narrow) return;
  const __m512 span = _mm512_mul_ps(_mm512_sub_ps(z_top, z_bottom), l->step_len);
  const __m512i samples = _mm512_add_epi32(
      _mm512_cvttps_epi32(_mm512_roundscale_ps(_mm512_div_ps(span, _mm512_set1_ps(float(1 << kTileShift16))),
                                               _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)),
      one);
  const __m512 samples_f = _mm512_cvtepi32_ps(samples), down = _mm512_sub_ps(z_bottom, z_top);
  const __m512i max_tx = _mm512_set1_epi32(t.tiles_x - 1), max_ty = _mm512_set1_epi32(t.tiles_y - 1);
  const __m512i tiles_x = _mm512_set1_epi32(t.tiles_x), zero_i = _mm512_setzero_si512();
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_add_epi32(even, one);
  __m512 b_min = _mm512_set1_ps(std::numeric_limits<float>::infinity());
  __m512 b_max = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
  for (int i = 0;; ++i) {
    const __mmask16 m = _mm512_mask_cmple_epi32_mask(narrow, _mm512_set1_epi32(i), samples);
    if (!m) break;
    const __m512 zs = _mm512_add_ps(z_top, _mm512_div_ps(_mm512_mul_ps(down, _mm512_set1_ps(float(i))), samples_f));
    const __m512i x = floor_int16(_mm512_add_ps(l->c0x, _mm512_mul_ps(zs, l->sx)));
    const __m512i y = floor_int16(_mm512_add_ps(l->c0y, _mm512_mul_ps(zs, l->sy)));
    const __m512i bx = _mm512_min_epi32(_mm512_max_epi32(_mm512_srai_epi32(x, kTileShift16), zero_i), max_tx);
    const __m512i by = _mm512_min_epi32(_mm512_max_epi32(_mm512_srai_epi32(y, kTileShift16), zero_i), max_ty);
    // Each tile's (min, max) as one 8-byte element: two gathers of 8 pairs, split into mins and maxes.
    const __m512i tile = _mm512_add_epi32(_mm512_mullo_epi32(by, tiles_x), bx);
    const __m512 lo = _mm512_castsi512_ps(
        _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), __mmask8(m & 0xff), _mm512_castsi512_si256(tile), t.bounds, 8));
    const __m512 hi = _mm512_castsi512_ps(
        _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), __mmask8(m >> 8), _mm512_extracti64x4_epi64(tile, 1), t.bounds, 8));
    b_min = _mm512_mask_min_ps(b_min, m, _mm512_permutex2var_ps(lo, even, hi), b_min);
    b_max = _mm512_mask_max_ps(b_max, m, _mm512_permutex2var_ps(lo, odd, hi), b_max);
  }
  l->z_top = _mm512_mask_min_ps(z_top, narrow, b_max, z_top);
  l->z_bottom = _mm512_mask_max_ps(z_bottom, narrow, b_min, z_bottom);
}

// Where the linear steps and the bisection leave a batch: the texel of the crossing (hit_mask) or
// of the last step above the field, and the lanes that reached beyond their chart.
struct Crossing16 {
  __m512i hit, last;
  __mmask16 hit_mask = 0, beyond = 0;
};

// march()'s linear steps from z_top down, then the bisection between the last height above the
// field and the first below it.
MACHTEX_AVX512 Crossing16 cross16(const Probe16Rays& rays, const Lanes16& l, __mmask16 act, int max_steps, int refine,
                                  __m512i own_texel) {
  Crossing16 c;
  c.hit = _mm512_setzero_si512();
  c.last = own_texel;
  const __m512 height_span = _mm512_sub_ps(l.z_top, l.z_bottom);
  const __m512i steps = _mm512_min_epi32(
      _mm512_max_epi32(_mm512_cvttps_epi32(_mm512_roundscale_ps(_mm512_mul_ps(_mm512_set1_ps(0.5f), _mm512_mul_ps(height_span, l.step_len)),
                                                                _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)),
                       _mm512_set1_epi32(1)),
      _mm512_set1_epi32(max_steps));
  const __m512 steps_f = _mm512_cvtepi32_ps(steps);
  __m512 z_above = l.z_top, z_hit = l.z_bottom;
  // Each step probes every lane that has not run out of steps, whether or not it has already
  // crossed, so that its loads need not wait for the previous step's.
  __mmask16 run = act;
  for (int i = 0;; ++i) {
    const __mmask16 due = _mm512_mask_cmple_epi32_mask(act, _mm512_set1_epi32(i), steps);
    run &= due;
    if (!run) break;
    const __m512 z = _mm512_sub_ps(l.z_top, _mm512_div_ps(_mm512_mul_ps(height_span, _mm512_set1_ps(float(i))), steps_f));
    const Probe16 p = probe16(rays, z, due);
    c.beyond |= p.beyond & run;
    run &= p.valid;  // a lane that left the chart stops (hit stays none)
    const __mmask16 below = _mm512_mask_cmp_ps_mask(run, z, p.h, _CMP_LE_OQ);
    c.hit = _mm512_mask_mov_epi32(c.hit, below, p.texel);
    z_hit = _mm512_mask_mov_ps(z_hit, below, z);
    c.hit_mask |= below;
    run &= ~below;
    c.last = _mm512_mask_mov_epi32(c.last, run, p.texel);
    z_above = _mm512_mask_mov_ps(z_above, run, z);
  }
  __m512 lo = z_hit, hi = z_above;
  run = c.hit_mask & ~c.beyond;
  for (int i = 0; i < refine && run; ++i) {
    run = _mm512_mask_cmp_ps_mask(run, _mm512_sub_ps(hi, lo), _mm512_setzero_ps(), _CMP_GT_OQ);
    if (!run) break;
    const __m512 mid = _mm512_mul_ps(_mm512_set1_ps(0.5f), _mm512_add_ps(lo, hi));
    const Probe16 p = probe16(rays, mid, run);
    c.beyond |= p.beyond;
    run &= ~p.beyond;
    const __mmask16 take = run & (~p.valid | _mm512_mask_cmp_ps_mask(p.valid, mid, p.h, _CMP_LE_OQ));
    c.hit = _mm512_mask_mov_epi32(c.hit, take & p.valid, p.texel);
    lo = _mm512_mask_mov_ps(lo, take, mid);
    hi = _mm512_mask_mov_ps(hi, run & ~take, mid);
  }
  return c;
}

}  // namespace

__attribute__((target("avx512f")))
uint32_t ReliefMarcher::march16(const uint32_t* records, int n, uint32_t* sources, float* alphas) const {
  static_assert(kTileShift16 == ReliefField::kTileShift, "the kernel's tiles are the field's");
  const Tables16 t{asset_.texels.data, &f_.normal_[0].x, &f_.grad_x_[0].x, &f_.grad_y_[0].x, &f_.centre_[0].x,
                   f_.page_.data(), f_.chart_.data(), reinterpret_cast<const float*>(asset_.relief_pages.data),
                   &f_.bounds_[0].x, f_.tiles_x_, f_.tiles_y_};
  Lanes16 l;
  load_lanes16(t, records, n, viewer_, &l);
  // The lanes whose aim can turn (a tile around them with alpha < 1) go to the scalar march.
  uint32_t rest = 0;
  if (!tile_aim_.empty()) {
    const __m512i tile_x = _mm512_min_epi32(_mm512_srai_epi32(_mm512_cvttps_epi32(l.c0x), ReliefField::kTileShift),
                                            _mm512_set1_epi32(f_.tiles_x_ - 1));
    const __m512i tile_y = _mm512_min_epi32(_mm512_srai_epi32(_mm512_cvttps_epi32(l.c0y), ReliefField::kTileShift),
                                            _mm512_set1_epi32(f_.tiles_y_ - 1));
    const __m512i tile = _mm512_add_epi32(_mm512_mullo_epi32(tile_y, _mm512_set1_epi32(f_.tiles_x_)), tile_x);
    rest = _mm512_mask_cmpeq_epi32_mask(l.live, gather_i(l.live, tile, all_viewer_.data()), _mm512_setzero_si512());
  }
  l.act &= ~__mmask16(rest);
  frame16(t, min_cos_, &l);
  narrow16(t, &l);
  l.z_bottom = _mm512_min_ps(l.z_top, l.z_bottom);
  const __m512 reach = _mm512_mul_ps(_mm512_max_ps(abs16(l.z_bottom), abs16(l.z_top)), l.step_len);
  __mmask16 act = l.act & ~_mm512_cmp_ps_mask(reach, _mm512_set1_ps(0.5f), _CMP_LT_OQ);
  Probe16Rays rays{l.c0x, l.c0y, l.sx, l.sy, _mm512_set1_epi32(f_.width_), _mm512_set1_epi32(f_.height_),
                   _mm512_setzero_si512(), &f_.cells_[0].h, nullptr};
  if (f_.seams_) {
    rays.chart_map = f_.seams_->chart_map();
    rays.chart = l.run16 ? _mm512_loadu_si512(t.chart + l.r0) : gather_i(act, l.r, t.chart);
  }
  const Crossing16 c = cross16(rays, l, act, max_steps_, refine_, gather_record_i(act, l.r3, t.texels, 0));
  // The source: the crossing's record, unless no camera sees it.
  act &= ~c.beyond;
  const __m512i source_texel = _mm512_mask_mov_epi32(c.last, c.hit_mask, c.hit);
  const __m512i source = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), act, source_texel, &f_.cells_[0].seen_record, 8);
  const __mmask16 seen = _mm512_mask_cmpge_epi32_mask(act, source, _mm512_setzero_si512());
  _mm512_mask_storeu_epi32(sources, l.live, _mm512_mask_mov_epi32(l.r, seen, source));
  _mm512_mask_storeu_ps(alphas, l.live, _mm512_set1_ps(1.f));
  return (rest | c.beyond) & l.live;
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#undef MACHTEX_AVX512
#endif

void march_records(const ReliefField& f, const glm::vec3& viewer, const ReliefOptions& options,
                   const std::vector<uint32_t>& records, std::vector<uint32_t>* sources) {
  sources->resize(records.size());
  if (!f.has_relief_ || !options.enabled) {
    std::copy(records.begin(), records.end(), sources->begin());
    return;
  }
  const ReliefMarcher marcher(f, viewer, options);
  parallel_for(records.size(), 4096, [&](size_t begin, size_t end) {
    float alphas[4096];
    marcher.march_batch(records.data() + begin, end - begin, sources->data() + begin, alphas);
  });
}

void march_relief(const ReliefField& f, const glm::vec3& viewer, const ReliefOptions& options, ReliefRemap* out) {
  const AssetView& asset = *f.asset_;
  const size_t records = asset.texels.size;
  const bool march = f.has_relief_ && options.enabled;
  auto proxy_point = [&](size_t r) {
    const TexelRecord& t = asset.texels[r];
    return glm::vec3(t.position[0], t.position[1], t.position[2]);
  };
  if (!march || out->identity_of != &f || out->source.size() != records) {
    // Every record its own source: at its displaced point with relief off (where its samples
    // were taken), at its proxy point for the records that cannot move (their heights are 0).
    out->source.resize(records);
    out->position.resize(records);
    parallel_for(records, 16384, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        out->source[r] = uint32_t(r);
        out->position[r] = f.has_relief_ ? f.displaced_[r] : proxy_point(r);
      }
    });
    out->identity_of = march ? &f : nullptr;
    out->moved = 0;
    out->mean_fade = march ? 1.f : 0.f;
    if (!march) return;
  }
  const ReliefMarcher marcher(f, viewer, options);
  const size_t active = f.active_.size();
  constexpr size_t chunk = 4096;
  std::vector<size_t> moved((active + chunk - 1) / chunk, 0);
  std::vector<double> fade(moved.size(), 0.0);
  parallel_for(active, chunk, [&](size_t begin, size_t end) {
    uint32_t sources[chunk];
    float alphas[chunk];
    marcher.march_batch(f.active_.data() + begin, end - begin, sources, alphas);
    size_t m = 0;
    double sum = 0;
    for (size_t i = begin; i < end; ++i) {
      const size_t r = f.active_[i];
      const uint32_t source = sources[i - begin];
      out->source[r] = source;
      out->position[r] = f.displaced_[source];
      m += source != r;
      sum += alphas[i - begin];
    }
    moved[begin / chunk] = m;
    fade[begin / chunk] = sum;
  });
  out->moved = 0;
  double sum = 0;
  for (size_t i = 0; i < moved.size(); ++i) out->moved += moved[i], sum += fade[i];
  out->mean_fade = active ? float(sum / double(active)) : 1.f;
}

}  // namespace machtex
