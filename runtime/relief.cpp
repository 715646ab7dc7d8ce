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
  // The tile bounds, then each dilated over its 3 x 3 neighbourhood.
  const int shifts[2] = {6, 3};  // tiles of 64 and 8 texels
  for (int l = 0; l < 2; ++l) {
    TileLevel& L = levels_[l];
    L.shift = shifts[l];
    L.size = 1 << L.shift;
    L.tiles_x = (width_ + L.size - 1) / L.size;
    L.tiles_y = (height_ + L.size - 1) / L.size;
    std::vector<glm::vec2> own(size_t(L.tiles_x) * L.tiles_y, glm::vec2(0.f, 0.f));
    std::vector<uint8_t> any(own.size(), 0);
    for (size_t r = 0; r < records; ++r) {
      const uint32_t t = asset.texels[r].texel;
      const size_t tile = size_t(t / uint32_t(width_) / uint32_t(L.size)) * L.tiles_x + (t % uint32_t(width_)) / uint32_t(L.size);
      const float h = asset.heights[r];
      own[tile] = any[tile] ? glm::vec2(std::min(own[tile].x, h), std::max(own[tile].y, h)) : glm::vec2(h, h);
      any[tile] = 1;
    }
    L.bounds.assign(own.size(), glm::vec2(0.f));
    for (int ty = 0; ty < L.tiles_y; ++ty)
      for (int tx = 0; tx < L.tiles_x; ++tx) {
        glm::vec2 bnd(0.f);  // empty tiles count as the proxy (h = 0)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = tx + dx, y = ty + dy;
            if (x < 0 || y < 0 || x >= L.tiles_x || y >= L.tiles_y) continue;
            const glm::vec2 o = own[size_t(y) * L.tiles_x + x];
            bnd = glm::vec2(std::min(bnd.x, o.x), std::max(bnd.y, o.y));
          }
        L.bounds[size_t(ty) * L.tiles_x + tx] = bnd;
      }
  }
}

ReliefField::~ReliefField() = default;
ReliefField::ReliefField(ReliefField&&) noexcept = default;
ReliefField& ReliefField::operator=(ReliefField&&) noexcept = default;

size_t ReliefField::bytes() const {
  return record_at_.size() * sizeof(int32_t) + height_at_.size() * sizeof(float) + chart_.size() * sizeof(uint32_t) +
         (levels_[0].bounds.size() + levels_[1].bounds.size()) * sizeof(glm::vec2) +
         (normal_.size() + displaced_.size() + grad_x_.size() + grad_y_.size()) * sizeof(glm::vec3);
}

namespace {

// floor() for texel coordinates, inline (std::floor is a library call without SSE4.1).
inline int floor_int(float v) {
  const int i = int(v);
  return i - (v < float(i));
}


}  // namespace

void march_relief(const ReliefField& f, const glm::vec3& viewer, const ReliefOptions& options, ReliefRemap* out) {
  const AssetView& asset = *f.asset_;
  const size_t records = asset.texels.size;
  out->source.resize(records);
  out->position.resize(records);
  const bool march = f.has_relief_ && options.enabled;
  const int max_steps = std::clamp(options.max_steps, 1, 1024);
  const int refine = std::clamp(options.refine_steps, 0, 16);
  const float min_cos = std::clamp(options.min_cos, 1e-3f, 1.f);
  const int width = f.width_, height = f.height_;
  const uint32_t page_texels = uint32_t(width) * uint32_t(std::max(f.page_height_, 1));
  std::vector<size_t> moved_per_chunk((records + 8191) / 8192, 0);

  parallel_for(records, 8192, [&](size_t begin, size_t end) {
    size_t moved = 0;
    for (size_t r = begin; r < end; ++r) {
      const TexelRecord& rec = asset.texels[r];
      uint32_t source = uint32_t(r);
      if (march && !(rec.flags & kTexelUnseen)) {
        const glm::vec3 p(rec.position[0], rec.position[1], rec.position[2]);
        const glm::vec3 n = f.normal_[r];
        glm::vec3 d = p - viewer;
        const float len = glm::length(d);
        const float dn = len > 0.f ? glm::dot(d, n) / len : 0.f;
        const ReliefPage& page = asset.relief_pages[std::min<size_t>(rec.texel / page_texels, asset.relief_pages.size - 1)];
        if (dn < 0.f && (page.h_max != 0.f || page.h_min != 0.f) &&
            (f.grad_x_[r] != glm::vec3(0) || f.grad_y_[r] != glm::vec3(0))) {
          d /= len;
          // Along the ray x(z) = p + (z / dn) d, at height z above the proxy; its tangential part
          // moves the texel coordinates by z * step, step = (grad . d_t) / dn.
          const float dn_c = -std::max(-dn, min_cos);
          const glm::vec3 d_t = d - dn * n;
          const glm::vec2 step(glm::dot(f.grad_x_[r], d_t) / dn_c, glm::dot(f.grad_y_[r], d_t) / dn_c);
          const float step_len = glm::length(step);
          float z_top = page.h_max, z_bottom = page.h_min;
          const glm::vec2 c0(float(rec.texel % uint32_t(width)) + 0.5f, float(rec.texel / uint32_t(width)) + 0.5f);
          // Narrow the bounds to the tiles the footprint crosses (samples a tile apart, each
          // tile's bound covering a tile around it): coarse tiles first, then fine ones over the
          // footprint the coarse bounds leave.
          for (int l = 0; l < 2 && z_top > z_bottom; ++l) {
            const ReliefField::TileLevel& L = f.levels_[l];
            const float span = (z_top - z_bottom) * step_len;
            const int samples = int(std::ceil(span / float(L.size))) + 1;
            glm::vec2 b(std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity());
            for (int i = 0; i <= samples; ++i) {
              const glm::vec2 c = c0 + (z_top + (z_bottom - z_top) * float(i) / float(samples)) * step;
              const int tx = std::clamp(floor_int(c.x) >> L.shift, 0, L.tiles_x - 1);
              const int ty = std::clamp(floor_int(c.y) >> L.shift, 0, L.tiles_y - 1);
              const glm::vec2 t = L.bounds[size_t(ty) * L.tiles_x + tx];
              b = glm::vec2(std::min(b.x, t.x), std::max(b.y, t.y));
            }
            z_top = std::min(z_top, b.y);
            z_bottom = std::max(z_bottom, b.x);
          }
          z_bottom = std::min(z_bottom, z_top);
          const float footprint = (z_top - z_bottom) * step_len;  // texels marched
          const float reach = std::max(std::abs(z_top), std::abs(z_bottom)) * step_len;  // farthest offset
          if (reach >= 0.5f) {
            const uint32_t chart = f.chart_[r];
            const int steps = std::clamp(int(std::ceil(0.5f * footprint)), 1, max_steps);
            // The height field at height z along the ray: the record there and its height
            // (rec < 0: nothing there, the march stops at the chart's border).
            // One chart and no seam map (a single-chart atlas): a step reads the height image
            // alone, and the record is looked up once, where the march ends.
            const bool one_chart = !f.seams_;
            auto probe = [&](float z, int32_t* q) {
              const glm::vec2 c = c0 + z * step;
              if (one_chart) {
                const int x = floor_int(c.x), y = floor_int(c.y);
                if (x < 0 || y < 0 || x >= width || y >= height) return *q = -1, 0.f;
                const size_t t = size_t(y) * width + x;
                const float h = f.height_at_[t];
                *q = h == h ? int32_t(t) : -1;  // a texel index here, turned into a record below
                return h == h ? h : 0.f;
              }
              // The record showing the surface there as seen from the ray's chart (SeamNeighbourhood::locate).
              uint32_t texel;
              *q = f.seams_->locate(chart, floor_int(c.x), floor_int(c.y), &texel) ? f.record_at_[texel] : -1;
              return *q >= 0 ? asset.heights[size_t(*q)] : 0.f;
            };
            auto record_of = [&](int32_t q) { return one_chart ? f.record_at_[size_t(q)] : q; };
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
            if (hit >= 0) {
              // Bisection between the last height above the field and the first below it.
              float lo = z_hit, hi = z_above;
              for (int i = 0; i < refine && hi - lo > 0.f; ++i) {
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
            if (asset.texels[source].flags & kTexelUnseen) source = uint32_t(r);
          }
        }
      }
      out->source[r] = source;
      out->position[r] = f.has_relief_ ? f.displaced_[source]
                                       : glm::vec3(rec.position[0], rec.position[1], rec.position[2]);
      moved += source != r;
    }
    moved_per_chunk[begin / 8192] = moved;
  });
  out->moved = 0;
  for (size_t m : moved_per_chunk) out->moved += m;
}

}  // namespace machtex
