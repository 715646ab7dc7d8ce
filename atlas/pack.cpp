// Chart packing. The algorithm is described once, in atlas/charts.h (Packing).
//
// Speed: a chart bitmap is kept as runs of texels per row, a page as bit rows with the longest
// free run per row. A candidate row is rejected when one of the rows it would cover has too short
// a free run; along a row the search jumps past the whole occupied run that blocks one of the
// chart's runs instead of stepping one texel. With a resolution, the texel size is found by
// packing into a page of that width and unbounded height and rescaling by the height used
// (texel area scales with the square of the scale), so a few passes suffice.

#include "atlas/charts.h"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <numeric>
#include <sstream>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "atlas/detail/conservative_raster.h"
#include "runtime/check.h"

namespace machtex {

namespace {

using glm::dvec2;

// Rasters are grown by this many texels, so that float rounding of the final uvs (about 1e-3
// texel on a 16k-texel grid) never moves a triangle out of the texels the packer reserved.
constexpr double kMargin = 1.0 / 64;
// More pages than this is an error (each page's bitmap is max_size^2 bits while packing).
constexpr int kMaxPages = 64;

// ---------------------------------------------------------------------------------------------
// Minimum-area rectangle

double cross(const dvec2& o, const dvec2& a, const dvec2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Andrew's monotone chain; counter-clockwise, no repeated or collinear points.
std::vector<dvec2> convex_hull(std::vector<dvec2> pts) {
  std::sort(pts.begin(), pts.end(), [](const dvec2& a, const dvec2& b) {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<dvec2> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// Direction (unit) of the edge that the minimum-area enclosing rectangle of the convex polygon
// `hull` (counter-clockwise) lies along: one of its sides is collinear with a hull edge
// (Freeman & Shapira), and rotating calipers visit every edge with its three extreme points in
// linear time (the extreme points only advance as the edge direction turns).
dvec2 min_area_rect_direction(const std::vector<dvec2>& hull) {
  const size_t n = hull.size();
  if (n < 3) {
    if (n == 2 && hull[1] != hull[0]) return glm::normalize(hull[1] - hull[0]);
    return {1, 0};
  }
  auto edge_dir = [&](size_t i) { return glm::normalize(hull[(i + 1) % n] - hull[i]); };
  auto at = [&](size_t k, const dvec2& d) { return glm::dot(hull[k % n], d); };
  const dvec2 u0 = edge_dir(0), v0(-u0.y, u0.x);
  size_t right = 0, top = 0, left = 0;  // extreme along u, along v (inward normal), along -u
  for (size_t k = 1; k < n; ++k) {
    if (at(k, u0) > at(right, u0)) right = k;
    if (at(k, v0) > at(top, v0)) top = k;
    if (at(k, u0) < at(left, u0)) left = k;
  }
  double best_area = 1e300;
  dvec2 best_dir = u0;
  for (size_t i = 0; i < n; ++i) {
    const dvec2 u = edge_dir(i), v(-u.y, u.x);
    for (size_t s = 0; s < n && at(right + 1, u) >= at(right, u); ++s) right = (right + 1) % n;
    for (size_t s = 0; s < n && at(top + 1, v) >= at(top, v); ++s) top = (top + 1) % n;
    for (size_t s = 0; s < n && at(left + 1, u) <= at(left, u); ++s) left = (left + 1) % n;
    const double area = (at(right, u) - at(left, u)) * (at(top, v) - at(i, v));
    if (area < best_area) {
      best_area = area;
      best_dir = u;
    }
  }
  return best_dir;
}

// ---------------------------------------------------------------------------------------------
// Chart bitmaps

// A chart in its rectangle frame: frame = F * R (R aligns the minimum-area rectangle with the
// axes, F flips t because atlas rows grow downward), metres.
struct ChartShape {
  glm::dmat2 frame{1.0};
  std::vector<dvec2> points;  // 3 per triangle
};

struct Run {
  int32_t lo, hi;  // texels [lo, hi)
};

// One orientation of a chart at one texel size: local texel = Q * frame_point / texel_size +
// shift, Q the quarter turn `turn` times; row y of the bitmap is runs[row_begin[y] ..
// row_begin[y + 1]) (sorted, disjoint, not touching).
struct Raster {
  int turn = 0;
  int w = 0, h = 0;
  dvec2 shift{0};
  std::vector<uint32_t> row_begin;
  std::vector<Run> runs;
  std::vector<int32_t> row_longest;  // per row: its longest run (0 for an empty row)
  size_t texels = 0;
  int widest_row = 0;                // the row with the longest run
  int narrowest = 0;                 // the shortest row_longest among non-empty rows
  // Rows 0 .. h-1 coarse to fine (0, h/2, h/4, 3h/4, h/8, ...), the order they are tested in:
  // what blocks a position is usually another chart many rows tall, which a few spread-out rows
  // find where a top-down test would pass every row above it first. Which row finds a block
  // does not change the result, only how soon.
  std::vector<int32_t> probe_order;
};

dvec2 quarter_turn(const dvec2& p, int turn) { return turn ? dvec2(-p.y, p.x) : p; }

void build_raster(const ChartShape& shape, int turn, double inv_texel, Raster* r,
                  std::vector<std::pair<int32_t, Run>>* scratch) {
  dvec2 lo(1e300), hi(-1e300);
  for (const dvec2& p : shape.points) {
    const dvec2 q = quarter_turn(p * inv_texel, turn);
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  if (shape.points.empty()) lo = hi = dvec2(0);
  r->turn = turn;
  r->shift = dvec2(kMargin) - lo;
  r->w = std::max(1, int(std::ceil(hi.x - lo.x + 2 * kMargin)));
  r->h = std::max(1, int(std::ceil(hi.y - lo.y + 2 * kMargin)));
  std::vector<std::pair<int32_t, Run>>& spans = *scratch;
  spans.clear();
  for (size_t i = 0; i + 2 < shape.points.size(); i += 3) {
    dvec2 c[3];
    for (int k = 0; k < 3; ++k) c[k] = quarter_turn(shape.points[i + k] * inv_texel, turn) + r->shift;
    detail::conservative_rows(c[0], c[1], c[2], kMargin, [&](int y, int x0, int x1) {
      if (y < 0 || y >= r->h) return;
      spans.push_back({y, {std::max(0, x0), std::min(r->w, x1)}});
    });
  }
  std::sort(spans.begin(), spans.end(), [](const std::pair<int32_t, Run>& a, const std::pair<int32_t, Run>& b) {
    return a.first < b.first || (a.first == b.first && a.second.lo < b.second.lo);
  });
  r->row_begin.assign(size_t(r->h) + 1, 0);
  r->runs.clear();
  r->row_longest.assign(size_t(r->h), 0);
  size_t i = 0;
  for (int y = 0; y < r->h; ++y) {
    r->row_begin[size_t(y)] = uint32_t(r->runs.size());
    for (; i < spans.size() && spans[i].first == y; ++i) {
      const Run& s = spans[i].second;
      if (s.lo >= s.hi) continue;
      if (r->runs.size() > r->row_begin[size_t(y)] && s.lo <= r->runs.back().hi)
        r->runs.back().hi = std::max(r->runs.back().hi, s.hi);
      else
        r->runs.push_back(s);
    }
  }
  r->row_begin[size_t(r->h)] = uint32_t(r->runs.size());
  r->texels = 0;
  r->widest_row = 0;
  r->narrowest = INT32_MAX;
  for (int y = 0; y < r->h; ++y) {
    int32_t longest = 0;
    for (uint32_t k = r->row_begin[size_t(y)]; k < r->row_begin[size_t(y) + 1]; ++k) {
      longest = std::max(longest, r->runs[k].hi - r->runs[k].lo);
      r->texels += size_t(r->runs[k].hi - r->runs[k].lo);
    }
    r->row_longest[size_t(y)] = longest;
    if (longest > r->row_longest[size_t(r->widest_row)]) r->widest_row = y;
    if (longest > 0) r->narrowest = std::min(r->narrowest, longest);
  }
  if (r->narrowest == INT32_MAX) r->narrowest = 0;
  r->probe_order.clear();
  int top = 1;
  while (top <= r->h / 2) top *= 2;
  for (int step = top; step >= 1; step /= 2)
    for (int k = step == top ? 0 : step; k < r->h; k += step == top ? step : 2 * step) r->probe_order.push_back(k);
}

// ---------------------------------------------------------------------------------------------
// Pages

inline int ctz64(uint64_t v) { return __builtin_ctzll(v); }
inline int clz64(uint64_t v) { return __builtin_clzll(v); }

struct Page {
  int width = 0, height = 0;  // capacity in texels
  int words = 0;              // 64-bit words per row
  std::vector<uint64_t> bits;      // 1 = occupied (placed charts dilated by the padding)
  std::vector<int32_t> longest;    // per row: the longest run of free texels
  int first_open_row = 0;          // rows above are full
  int used_w = 0, used_h = 0;      // extent of the placed charts (undilated)

  Page(int w, int h) : width(w), height(h), words((w + 63) / 64) {
    bits.assign(size_t(words) * size_t(h), 0);
    // Bits past the width count as occupied, so runs never extend beyond the page.
    if (w % 64)
      for (int y = 0; y < h; ++y) bits[size_t(y) * words + size_t(words - 1)] = ~0ull << (w % 64);
    longest.assign(size_t(h), w);
  }
  const uint64_t* row(int y) const { return bits.data() + size_t(y) * size_t(words); }
  uint64_t* row(int y) { return bits.data() + size_t(y) * size_t(words); }

  // Highest occupied texel in [a, b) of row y, or -1.
  int last_occupied(int y, int a, int b) const {
    const uint64_t* r = row(y);
    const int wb = (b - 1) >> 6, wa = a >> 6;
    for (int w = wb; w >= wa; --w) {
      uint64_t m = r[w];
      if (w == wb && (b & 63) != 0) m &= (1ull << (b & 63)) - 1;
      if (w == wa) m &= ~0ull << (a & 63);
      if (m) return w * 64 + 63 - clz64(m);
    }
    return -1;
  }

  // First free texel at or after x in row y, or `width` when there is none.
  int first_free(int y, int x) const {
    if (x >= width) return width;
    const uint64_t* r = row(y);
    int w = x >> 6;
    uint64_t m = ~r[w] & (~0ull << (x & 63));
    while (!m) {
      if (++w >= words) return width;
      m = ~r[w];
    }
    return std::min(width, w * 64 + ctz64(m));
  }

  // First occupied texel at or after x in row y (the bits past the width count as occupied).
  int first_occupied(int y, int x) const {
    if (x >= width) return width;
    const uint64_t* r = row(y);
    int w = x >> 6;
    uint64_t m = r[w] & (~0ull << (x & 63));
    while (!m) {
      if (++w >= words) return width;
      m = r[w];
    }
    return std::min(width, w * 64 + ctz64(m));
  }

  // Smallest x' >= x with [x', x' + length) free in row y, or `width` when there is none.
  int next_free_run(int y, int x, int length) const {
    while (x < width) {
      const int a = first_free(y, x);
      if (a >= width) return width;
      const int b = first_occupied(y, a);
      if (b - a >= length) return a;
      x = b;
    }
    return width;
  }

  void fill(int y, int a, int b) {
    uint64_t* r = row(y);
    for (int x = a; x < b;) {
      const int w = x >> 6, bit = x & 63;
      const int n = std::min(64 - bit, b - x);
      r[w] |= (n == 64 ? ~0ull : ((1ull << n) - 1)) << bit;
      x += n;
    }
  }

  void update_longest(int y) { longest[size_t(y)] = longest_free(row(y)); }

  int longest_free(const uint64_t* r) const {
    int best = 0, run = 0;
    for (int w = 0; w < words; ++w) {
      uint64_t v = r[w];
      if (v == 0) {
        run += 64;
        continue;
      }
      int consumed = 0;  // bits of this word accounted for
      while (consumed < 64) {
        if (v == 0) {
          run += 64 - consumed;
          break;
        }
        const int free_bits = ctz64(v);
        best = std::max(best, run + free_bits);
        run = 0;
        v >>= free_bits;
        consumed += free_bits;
        const int ones = ~v == 0 ? 64 - consumed : ctz64(~v);
        consumed += ones;
        v = consumed >= 64 ? 0 : v >> ones;
      }
    }
    return std::min(std::max(best, run), width);
  }
};

// First position (top-most row, then left-most column) where raster r fits on the page with
// y + h <= y_end; false when there is none. `window` is scratch.
bool find_position(const Page& page, const Raster& r, int y_end, int* out_x, int* out_y, std::vector<int>* window) {
  const int last_y = std::min(y_end, page.height) - r.h;
  if (r.w > page.width) return false;
  const int widest = r.widest_row;
  const int32_t widest_run = r.row_longest[size_t(widest)];
  int hint = widest;  // the row that blocked last: checked first
  // The shortest of the page rows' longest free runs over rows [y, y + h), kept as y grows
  // (a monotonic queue of row indices, each row entering once): when even it holds the chart's
  // longest row, every row does, and the row-by-row test is skipped. That is the usual case for
  // tall, narrow charts, whose rows all find a gap that wide.
  std::vector<int>& queue = *window;
  queue.resize(size_t(std::max(0, last_y + r.h - page.first_open_row)));
  size_t head = 0, tail = 0;
  int entered = page.first_open_row;  // rows below this have entered the queue
  for (int y = page.first_open_row; y <= last_y; ++y) {
    if (page.longest[size_t(y + widest)] < widest_run) continue;
    for (; entered < y + r.h; ++entered) {
      while (tail > head && page.longest[size_t(queue[tail - 1])] >= page.longest[size_t(entered)]) --tail;
      queue[tail++] = entered;
    }
    while (queue[head] < y) ++head;
    bool rows_ok = true;
    if (page.longest[size_t(queue[head])] < widest_run)
      for (const int32_t k : r.probe_order) {
        const int32_t free_run = page.longest[size_t(y + k)];
        if (free_run < r.row_longest[size_t(k)]) {
          rows_ok = false;
          // A page row shorter than every chart row blocks every y that would cover it.
          if (free_run < r.narrowest) y += k;
          break;
        }
      }
    if (!rows_ok) continue;
    // Start where the widest row's longest run first finds room.
    int x = 0;
    for (uint32_t i = r.row_begin[size_t(widest)]; i < r.row_begin[size_t(widest) + 1]; ++i)
      if (r.runs[i].hi - r.runs[i].lo == widest_run) {
        x = page.next_free_run(y + widest, r.runs[i].lo, widest_run) - r.runs[i].lo;
        break;
      }
    while (x + r.w <= page.width) {
      bool blocked = false;
      for (int n = -1; n < r.h && !blocked; ++n) {
        const int k = n < 0 ? hint : r.probe_order[size_t(n)];
        if (n >= 0 && k == hint) continue;
        for (uint32_t i = r.row_begin[size_t(k)]; i < r.row_begin[size_t(k) + 1]; ++i) {
          const Run& run = r.runs[i];
          const int c = page.last_occupied(y + k, x + run.lo, x + run.hi);
          if (c < 0) continue;
          // Every x that puts this run over the occupied run through c collides, and so does
          // every x that puts it over a free gap shorter than the run: jump past them.
          x = page.next_free_run(y + k, c + 1, run.hi - run.lo) - run.lo;
          hint = k;
          blocked = true;
          break;
        }
      }
      if (!blocked) {
        *out_x = x;
        *out_y = y;
        return true;
      }
    }
  }
  return false;
}

// Marks raster r at (x, y), dilated by `padding` texels (a square neighbourhood: Chebyshev
// distance), on the page.
void place(Page* page, const Raster& r, int x, int y, int padding, std::vector<Run>* scratch) {
  std::vector<Run>& row = *scratch;
  for (int k = -padding; k < r.h + padding; ++k) {
    const int py = y + k;
    if (py < 0 || py >= page->height) continue;
    row.clear();
    for (int j = std::max(0, k - padding); j <= std::min(r.h - 1, k + padding); ++j)
      for (uint32_t i = r.row_begin[size_t(j)]; i < r.row_begin[size_t(j) + 1]; ++i)
        row.push_back({x + r.runs[i].lo - padding, x + r.runs[i].hi + padding});
    if (row.empty()) continue;
    std::sort(row.begin(), row.end(), [](const Run& a, const Run& b) { return a.lo < b.lo; });
    int lo = row[0].lo, hi = row[0].hi;
    auto flush = [&] {
      const int a = std::max(0, lo), b = std::min(page->width, hi);
      if (a < b) page->fill(py, a, b);
    };
    for (size_t i = 1; i < row.size(); ++i) {
      if (row[i].lo <= hi) {
        hi = std::max(hi, row[i].hi);
      } else {
        flush();
        lo = row[i].lo;
        hi = row[i].hi;
      }
    }
    flush();
    page->update_longest(py);
  }
  while (page->first_open_row < page->height && page->longest[size_t(page->first_open_row)] == 0)
    ++page->first_open_row;
  page->used_w = std::max(page->used_w, x + r.w);
  page->used_h = std::max(page->used_h, y + r.h);
}

// ---------------------------------------------------------------------------------------------
// Passes

struct Placed {
  uint32_t page = 0;
  int x = 0, y = 0;
  int orientation = 0;  // index into the chart's rasters
};

struct PassResult {
  bool complete = false;
  bool cancelled = false;
  size_t placed = 0;           // charts placed before the first that did not fit
  size_t placed_texels = 0;    // their bitmap texels
  int width = 0, height = 0;   // the extent used (every page)
  int pages = 0;
  int last_page_rows = 0;      // rows the last page uses
  std::vector<Placed> placements;
};

// One packing pass. Pages are page_w x page_h; with `multi_page`, charts that fit on no open page
// start a new one and every page keeps `padding` free rows at its bottom (pages are stacked
// vertically, so that is the gutter between them); otherwise the pass stops at the first chart
// that does not fit. Each chart takes the orientation whose first-fit position reaches least far
// down (then the higher, then the more left one).
PassResult pack_pass(const std::vector<std::vector<Raster>>& rasters, const std::vector<uint32_t>& order,
                     int page_w, int page_h, int padding, bool multi_page, const ProgressFn& progress) {
  PassResult res;
  res.placements.resize(rasters.size());
  std::vector<Page> pages;
  pages.emplace_back(page_w, page_h);
  const int y_end = multi_page ? page_h - padding : page_h;
  std::vector<Run> scratch;
  std::vector<int> window;
  size_t done = 0;
  for (uint32_t c : order) {
    if (progress && (done & 63) == 0 && !progress("packing", float(done) / float(order.size()))) {
      res.cancelled = true;
      return res;
    }
    ++done;
    bool found = false;
    for (size_t p = 0; p < pages.size() && !found; ++p) {
      int best_bottom = INT_MAX, best_x = 0, best_y = 0, best_o = -1;
      for (size_t o = 0; o < rasters[c].size(); ++o) {
        const Raster& r = rasters[c][o];
        int x, y;
        // A position reaching further down than the best so far cannot win.
        const int limit = best_o < 0 ? y_end : std::min(y_end, best_bottom);
        if (!find_position(pages[p], r, limit, &x, &y, &window)) continue;
        const int bottom = y + r.h;
        if (bottom < best_bottom || (bottom == best_bottom && (y < best_y || (y == best_y && x < best_x)))) {
          best_bottom = bottom;
          best_x = x;
          best_y = y;
          best_o = int(o);
        }
      }
      if (best_o >= 0) {
        place(&pages[p], rasters[c][size_t(best_o)], best_x, best_y, padding, &scratch);
        res.placements[c] = {uint32_t(p), best_x, best_y, best_o};
        res.placed_texels += rasters[c][size_t(best_o)].texels;
        found = true;
      } else if (p + 1 == pages.size() && multi_page && pages[p].used_h > 0) {
        pages.emplace_back(page_w, page_h);
      }
    }
    if (!found) return res;
    ++res.placed;
  }
  res.complete = true;
  res.pages = int(pages.size());
  res.last_page_rows = pages.back().used_h;
  for (const Page& p : pages) {
    res.width = std::max(res.width, p.used_w);
    res.height = std::max(res.height, p.used_h);
  }
  if (res.pages > 1) res.height += padding;
  return res;
}

std::string dims(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }
std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Packing at a texel size

// Before rasterising, a chart is an error when even its short side exceeds a page, or its long
// side exceeds this many page sides: its raster (a row table as long as the chart) would take
// memory out of proportion. The charts in between are rejected exactly, from their rasters.
constexpr double kMaxChartPageSides = 4096;
// The first page width tried is the side of a square that holds the dilated bitmaps at the share
// of its area that first-fit fills, about this.
constexpr double kFirstFitFill = 0.9;
// A pass over fewer bitmap texels and charts than these is cheap, so several page widths are
// tried, these factors of that side in turn, and the densest kept.
constexpr double kCheapPassTexels = 2e6;
constexpr size_t kCheapPassCharts = 1500;
constexpr double kWidthFactors[] = {1.0, 0.93, 1.07, 0.86, 1.14};
// Lowering several pages to the charts' even share of the rows: first-fit needs a little more
// than the exact share, so the first height tried is the share times kEvenShareSlack; a height
// that needs more pages is grown by kPageGrowth, at most kPageAttempts times.
constexpr double kEvenShareSlack = 1.02;
constexpr double kPageGrowth = 1.03;
constexpr int kPageAttempts = 8;

// ---------------------------------------------------------------------------------------------
// Packing into a resolution

// Passes of the texel-size search at most; it usually stops after a few (close enough, below).
constexpr int kResolutionPasses = 24;
// The first texel size assumes the charts cover this share of the R x R page.
constexpr double kInitialCoverage = 0.75;
// A pass may use up to this many times R rows, so that a texel size that is too small still
// measures how far it overshoots.
constexpr int kTallPage = 4;
// Close enough: a pass that fits and fills at least this share of the R rows, or a bracket
// (largest failing, smallest fitting texel size) narrower than this ratio: the utilisation it
// could still gain is below the noise of first-fit.
constexpr double kFilledRows = 0.985;
constexpr double kBracketRatio = 1.01;
// Each pass rescales the texel size towards this share of R rows, a little short of R so that
// the next pass fits.
constexpr double kTargetRows = 0.995;
// A rescaled size that leaves the bracket is replaced by the bracket's geometric mean, or with one
// end only, by a step of these ratios past it.
constexpr double kStepPastFailing = 1.05;
constexpr double kStepPastFitting = 1.02;
// After this many passes with none fitting, each pass doubles the largest texel size that
// failed: a last resort where the rescaling has not reached a fitting size.
constexpr int kDoubleAfterPasses = 16;
// The rows a pass "uses", in R, when some chart is wider than the page at that texel size: any
// value over 1 makes the size grow.
constexpr double kTooWideRows = 2.0;

double utilisation(const PassResult& r) {
  return double(r.placed_texels) / (double(r.width) * r.height * r.pages);
}

// The charts in their rectangle frames (the minimum-area rectangle's side along x, t flipped),
// with the extent of each in metres and their summed uv area.
struct ChartFrames {
  std::vector<ChartShape> shapes;
  std::vector<dvec2> extents;
  double uv_area = 0;
};

// An error names the first chart with a non-finite coordinate.
Result<ChartFrames> chart_frames(const std::vector<Chart>& charts, bool rotate) {
  const size_t n = charts.size();
  ChartFrames out;
  out.shapes.resize(n);
  std::vector<double> chart_area(n, 0.0);
  tbb::parallel_for(size_t(0), n, [&](size_t c) {
    const Chart& chart = charts[c];
    ChartShape& s = out.shapes[c];
    const size_t corners = std::min(chart.uv.size(), 3 * chart.triangles.size()) / 3 * 3;
    std::vector<dvec2> pts(chart.uv.begin(), chart.uv.begin() + ptrdiff_t(corners));
    double area = 0;
    for (size_t i = 0; i < corners; i += 3) area += 0.5 * std::abs(cross(pts[i], pts[i + 1], pts[i + 2]));
    chart_area[c] = area;
    dvec2 u(1, 0);
    if (rotate) u = min_area_rect_direction(convex_hull(pts));
    const glm::dmat2 rot(u.x, -u.y, u.y, u.x);  // columns R e_x, R e_y: R u = e_x
    const glm::dmat2 flip(1, 0, 0, -1);
    s.frame = flip * rot;
    s.points.resize(corners);
    for (size_t i = 0; i < corners; ++i) s.points[i] = s.frame * pts[i];
  });
  for (double a : chart_area) out.uv_area += a;
  out.extents.assign(n, dvec2(0));
  for (size_t c = 0; c < n; ++c) {
    dvec2 lo(1e300), hi(-1e300);
    for (const dvec2& p : out.shapes[c].points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        return Status::error("pack: chart " + std::to_string(c) + " has non-finite coordinates");
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    if (!out.shapes[c].points.empty()) out.extents[c] = hi - lo;
  }
  return out;
}

// Every chart's rasters, one per orientation, at one texel size (rebuilt only when it changes).
struct ChartRasters {
  const std::vector<ChartShape>& shapes;
  int turns;                               // orientations: 2 with rotation, else 1
  std::vector<std::vector<Raster>> of;     // [chart][orientation]
  double texel_size = 0;                   // what they are rasterised at; 0 = not yet

  ChartRasters(const std::vector<ChartShape>& s, int t)
      : shapes(s), turns(t), of(s.size(), std::vector<Raster>(size_t(t))) {}

  void rasterise(double ts) {
    if (ts == texel_size) return;
    texel_size = ts;
    const double inv = 1.0 / ts;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, of.size()), [&](const tbb::blocked_range<size_t>& range) {
      std::vector<std::pair<int32_t, Run>> scratch;
      for (size_t c = range.begin(); c < range.end(); ++c)
        for (int t = 0; t < turns; ++t) build_raster(shapes[c], t, inv, &of[c][size_t(t)], &scratch);
    });
  }

  // Largest bitmap first (xatlas sorts by size too), ties by index.
  std::vector<uint32_t> order() const {
    std::vector<uint32_t> order(of.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return of[a][0].texels > of[b][0].texels; });
    return order;
  }

  // The narrowest page width on which every chart fits in some orientation with at most
  // `max_h` rows (INT_MAX when some chart is taller than that in every orientation), and the
  // chart that needs it.
  int narrowest_width(int max_h, size_t* offender) const {
    int need = 1;
    for (size_t c = 0; c < of.size(); ++c) {
      int w = INT_MAX;
      for (const Raster& r : of[c])
        if (r.h <= max_h) w = std::min(w, r.w);
      if (w > need) {
        *offender = c;
        need = w;
      }
    }
    return need;
  }
};

// The guards of pack_at_texel_size before it rasterises: a chart larger than a page, or so many
// texels that the pages would not fit in memory, is an error that names the texel size.
Status check_page_budget(const ChartFrames& frames, double ts, const PackOptions& options) {
  const double page_side = double(options.max_size);
  for (size_t c = 0; c < frames.extents.size(); ++c) {
    const dvec2 e = frames.extents[c] / ts;
    if (std::min(e.x, e.y) > page_side || std::max(e.x, e.y) > page_side * kMaxChartPageSides)
      return Status::error("pack: chart " + std::to_string(c) + " needs about " +
                           dims(int(std::min(e.x, 1e9)), int(std::min(e.y, 1e9))) + " texels at texel size " +
                           metres(ts) + " m, over the maximum page size " + std::to_string(options.max_size) +
                           "; use a larger texel size or maximum page size");
  }
  const double estimated_pages = frames.uv_area / (ts * ts) / (page_side * page_side);
  if (estimated_pages > kMaxPages)
    return Status::error("pack: the charts need about " + std::to_string(int64_t(estimated_pages)) +
                         " pages of " + dims(options.max_size, options.max_size) + " texels at texel size " +
                         metres(ts) + " m (at most " + std::to_string(kMaxPages) +
                         "); use a larger texel size or maximum page size");
  return Status::ok();
}

// The densest of the passes over a few page widths around a square for the area the dilated
// bitmaps need (just one width when a pass is not cheap), pages max_size tall.
Result<PassResult> densest_width(const ChartRasters& rasters, const std::vector<uint32_t>& order, int narrowest,
                                 const PackOptions& options, const ProgressFn& progress) {
  const int pad = options.padding;
  double padded = 0, texels = 0;
  for (const std::vector<Raster>& chart : rasters.of) {
    const Raster& r = chart[0];
    padded += double(r.texels) + 0.5 * pad * (2.0 * (r.w + r.h)) + double(pad * pad);
    texels += double(r.texels);
  }
  const double side = std::sqrt(padded / kFirstFitFill);
  const bool cheap = texels < kCheapPassTexels && rasters.of.size() < kCheapPassCharts;
  const size_t widths = cheap ? std::size(kWidthFactors) : 1;
  PassResult best;
  double best_util = -1;
  for (size_t i = 0; i < widths; ++i) {
    const int w = std::min(options.max_size, std::max(int(std::ceil(side * kWidthFactors[i])), narrowest));
    PassResult r = pack_pass(rasters.of, order, w, options.max_size, pad, true, progress);
    if (r.cancelled) return Status::error("pack: cancelled");
    MACHTEX_CHECK(r.complete);
    const double util = utilisation(r);
    if (util > best_util) {
      best_util = util;
      best = std::move(r);
    }
    if (w == options.max_size) break;  // wider pages are not allowed
  }
  return best;
}

// Several pages: the last one is only partly used, and every page has the same size, so the
// pages are lowered until the charts fill all of them about evenly (no more pages than `best`
// has); `best` is replaced when a lower pass is denser.
Status lower_pages(const ChartRasters& rasters, const std::vector<uint32_t>& order, const PackOptions& options,
                   const ProgressFn& progress, PassResult* best) {
  const int pad = options.padding, page_h = options.max_size;
  const int pages = best->pages;
  const int w = best->width;
  const double best_util = utilisation(*best);
  const double rows = double(pages - 1) * (page_h - pad) + best->last_page_rows;
  int h = int(std::ceil(rows / pages * kEvenShareSlack)) + pad;
  for (const std::vector<Raster>& chart : rasters.of) {  // every chart must still fit a page in some orientation
    int need = INT_MAX;
    for (const Raster& r : chart)
      if (r.w <= w) need = std::min(need, r.h + pad);
    h = std::max(h, need);
  }
  for (int attempt = 0; attempt < kPageAttempts && h < page_h; ++attempt) {
    PassResult r = pack_pass(rasters.of, order, w, h, pad, true, progress);
    if (r.cancelled) return Status::error("pack: cancelled");
    MACHTEX_CHECK(r.complete);
    if (r.pages <= pages) {
      if (utilisation(r) > best_util) *best = std::move(r);
      break;
    }
    h = std::min(page_h, int(std::ceil(h * kPageGrowth)));
  }
  return Status::ok();
}

// Packs at the texel size options.texel_size onto pages of at most max_size square.
Result<PassResult> pack_at_texel_size(const ChartFrames& frames, ChartRasters* rasters, const PackOptions& options,
                                      const ProgressFn& progress) {
  const double ts = options.texel_size;
  MACHTEX_RETURN_IF_ERROR(check_page_budget(frames, ts, options));
  rasters->rasterise(ts);
  size_t offender = 0;
  const int narrowest = rasters->narrowest_width(options.max_size - options.padding, &offender);
  if (narrowest > options.max_size) {
    const Raster& r = rasters->of[offender][0];
    return Status::error("pack: chart " + std::to_string(offender) + " needs " +
                         dims(std::min(r.w, r.h), std::max(r.w, r.h)) + " texels at texel size " + metres(ts) +
                         " m, over the maximum page size " + std::to_string(options.max_size) +
                         "; use a larger texel size or maximum page size");
  }
  const std::vector<uint32_t> order = rasters->order();
  Result<PassResult> best = densest_width(*rasters, order, narrowest, options, progress);
  if (!best) return best;
  if (best->pages > 1) MACHTEX_RETURN_IF_ERROR(lower_pages(*rasters, order, options, progress, &*best));
  return best;
}

// One R x R page (R = options.resolution) at the smallest texel size that fits: pack into a page
// R wide and up to kTallPage * R tall, rescale by the height used (texel area goes with
// 1/texel_size^2), repeat; keep the smallest texel size whose pass used at most R rows. The
// rasters are left at that size, which `texel_size` receives.
Result<PassResult> pack_into_resolution(const ChartFrames& frames, ChartRasters* rasters, const PackOptions& options,
                                        const ProgressFn& progress, double* texel_size) {
  const size_t n = frames.shapes.size();
  const int R = options.resolution, pad = options.padding;
  const int tall = int(std::min<int64_t>(int64_t(R) * kTallPage, int64_t(options.max_size) * kTallPage));
  double ts = std::sqrt(frames.uv_area / (double(R) * R * kInitialCoverage));
  if (!(ts > 0)) {
    double extent = 0;
    for (const dvec2& e : frames.extents) extent = std::max({extent, e.x, e.y});
    ts = extent > 0 ? extent / R : 1.0;
  }
  double fits = 0, fails = 0;  // smallest texel size that fitted, largest that did not
  PassResult fitting;
  for (int iteration = 0; iteration < kResolutionPasses; ++iteration) {
    if (progress && !progress("packing", float(iteration) / float(kResolutionPasses)))
      return Status::error("pack: cancelled");
    rasters->rasterise(ts);
    size_t offender = 0;
    double used = 0;  // rows the pass needs, estimated when it ran out of rows
    if (rasters->narrowest_width(R, &offender) <= R) {
      PassResult r = pack_pass(rasters->of, rasters->order(), R, tall, pad, false, ProgressFn());
      if (r.complete) {
        used = r.height;
        if (r.height <= R && (fits == 0 || ts < fits)) {
          fits = ts;
          fitting = std::move(r);
        }
      } else {
        // Out of rows: extrapolate from the share of bitmap texels placed.
        size_t all = 0;
        for (size_t c = 0; c < n; ++c) all += rasters->of[c][0].texels;
        used = double(tall) * double(all) / std::max<double>(1.0, double(r.placed_texels));
      }
    } else {
      used = kTooWideRows * R;
    }
    if (used > R) fails = std::max(fails, ts);
    if (fits == ts && used >= kFilledRows * R) break;
    if (fits > 0 && fails > 0 && fits / fails < kBracketRatio) break;
    double next = ts * std::sqrt(used / (kTargetRows * R));
    if (fails > 0 && next <= fails) next = fits > 0 ? std::sqrt(fails * fits) : fails * kStepPastFailing;
    if (fits > 0 && next >= fits) next = fails > 0 ? std::sqrt(fails * fits) : fits / kStepPastFitting;
    if (fits == 0 && fails > 0 && iteration > kDoubleAfterPasses) next = fails * 2;
    ts = next;
  }
  if (fits == 0)
    return Status::error("pack: " + std::to_string(n) + " charts with " + std::to_string(pad) +
                         " texels of padding do not fit a " + dims(R, R) + " atlas");
  fitting.width = fitting.height = R;
  fitting.pages = 1;
  rasters->rasterise(fits);  // the placements refer to the rasters at `fits`
  *texel_size = fits;
  return fitting;
}

Status check_pack_options(const PackOptions& options) {
  if (!(options.texel_size >= 0) || !std::isfinite(options.texel_size))
    return Status::error("pack: the texel size must be a positive number of metres");
  if (options.resolution < 0) return Status::error("pack: the resolution must be positive");
  if (options.texel_size == 0 && options.resolution == 0)
    return Status::error("pack: give a texel size or a resolution");
  if (options.padding < 0) return Status::error("pack: the padding must not be negative");
  if (options.max_size <= 0) return Status::error("pack: the maximum page size must be positive");
  if (options.texel_size == 0 && options.resolution > options.max_size)
    return Status::error("pack: the resolution " + std::to_string(options.resolution) +
                         " exceeds the maximum page size " + std::to_string(options.max_size));
  return Status::ok();
}

}  // namespace

Result<PackedAtlas> pack_charts(const std::vector<Chart>& charts, const PackOptions& options,
                                const ProgressFn& progress) {
  MACHTEX_RETURN_IF_ERROR(check_pack_options(options));
  const size_t n = charts.size();
  if (n == 0) return Status::error("pack: no charts");
  Result<ChartFrames> frames = chart_frames(charts, options.rotate);
  if (!frames) return frames.status();
  ChartRasters rasters(frames->shapes, options.rotate ? 2 : 1);
  double texel_size = options.texel_size;
  const Result<PassResult> best = options.texel_size > 0
                                      ? pack_at_texel_size(*frames, &rasters, options, progress)
                                      : pack_into_resolution(*frames, &rasters, options, progress, &texel_size);
  if (!best) return best.status();
  if (progress && !progress("packing", 1.f)) return Status::error("pack: cancelled");

  PackedAtlas out;
  out.texel_size = float(texel_size);
  out.width = best->width;
  out.height = best->height;
  out.pages = best->pages;
  out.placements.resize(n);
  for (size_t c = 0; c < n; ++c) {
    const Placed& p = best->placements[c];
    const Raster& r = rasters.of[c][size_t(p.orientation)];
    const glm::dmat2 q = r.turn ? glm::dmat2(0, 1, -1, 0) : glm::dmat2(1.0);  // (x, y) -> (-y, x)
    ChartPlacement& cp = out.placements[c];
    cp.page = p.page;
    cp.transform = glm::mat2(q * frames->shapes[c].frame);
    cp.offset = glm::vec2(dvec2(p.x, p.y) + r.shift);
  }
  return out;
}

}  // namespace machtex
