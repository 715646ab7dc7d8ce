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

namespace machtex {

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
  height_at_.assign(size_t(width_) * height_, std::numeric_limits<float>::quiet_NaN());
  for (size_t r = 0; r < records; ++r) {
    const TexelRecord& t = asset.texels[r];
    record_at_[t.texel] = int32_t(r);
    height_at_[t.texel] = asset.heights[r];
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
  return record_at_.size() * sizeof(int32_t) + height_at_.size() * sizeof(float) + chart_.size() * sizeof(uint32_t) +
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
        refine_(std::clamp(o.refine_steps, 0, 16)), min_cos_(std::clamp(o.min_cos, 1e-3f, 1.f)),
        page_texels_(uint32_t(f.width_) * uint32_t(std::max(f.page_height_, 1))) {
    aim_tiles(o);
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

  const ReliefField& f_;
  const AssetView& asset_;
  glm::vec3 viewer_;
  int max_steps_, refine_;
  float min_cos_;
  uint32_t page_texels_;
  std::vector<Aim> tile_aim_;
  std::vector<uint8_t> all_viewer_;  // per tile: its 3 x 3 tiles all have alpha 1 (or no point)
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
  const ReliefPage& page = asset_.relief_pages[std::min<size_t>(rec.texel / page_texels_, asset_.relief_pages.size - 1)];
  float z_top = page.h_max, z_bottom = page.h_min;
  const int width = f_.width_, height = f_.height_;
  const glm::vec2 c0(float(rec.texel % uint32_t(width)) + 0.5f, float(rec.texel / uint32_t(width)) + 0.5f);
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
      const float h = f_.height_at_[t];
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

void march_records(const ReliefField& f, const glm::vec3& viewer, const ReliefOptions& options,
                   const std::vector<uint32_t>& records, std::vector<uint32_t>* sources) {
  sources->resize(records.size());
  if (!f.has_relief_ || !options.enabled) {
    std::copy(records.begin(), records.end(), sources->begin());
    return;
  }
  const ReliefMarcher marcher(f, viewer, options);
  const AssetView& asset = *f.asset_;
  parallel_for(records.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const size_t r = records[i];
      const TexelRecord& t = asset.texels[r];
      float alpha;
      const glm::vec3 d = march_direction(f, marcher, r, glm::vec3(t.position[0], t.position[1], t.position[2]), &alpha);
      (*sources)[i] = marcher.march(r, d);
    }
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
  const size_t active = f.active_.size(), chunk = 4096;
  std::vector<size_t> moved((active + chunk - 1) / chunk, 0);
  std::vector<double> fade(moved.size(), 0.0);
  parallel_for(active, chunk, [&](size_t begin, size_t end) {
    size_t m = 0;
    double sum = 0;
    for (size_t i = begin; i < end; ++i) {
      const size_t r = f.active_[i];
      float alpha;
      const glm::vec3 d = march_direction(f, marcher, r, proxy_point(r), &alpha);
      const uint32_t source = marcher.march(r, d);
      out->source[r] = source;
      out->position[r] = f.displaced_[source];
      m += source != r;
      sum += alpha;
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
