// The blend path of machtex in the browser, on WebGL2 (EXTENSION.md "Playing it"): the asset's data
// as textures, and two passes per view into a view target (an atlas-sized RGBA32F texture):
//   blend   one fragment per atlas texel: the texel's cameras ranked by penalty, the k best
//           weighted, t_n and t_m combined by the mode; the rules of runtime/blend.h and
//           blend.cpp, written out again (the k = 2 arithmetic is shade_pair's, the others
//           rank_weights + best_two's). With relief (an asset with heights, relief on) each
//           fragment first marches the height field in texture space as runtime/relief.cpp's
//           march_relief does (reliefCode: along the viewer's ray turned toward the cameras by a
//           per-tile aim, computed per view on the CPU, and across chart borders through the seam
//           crossings; EXTENSION.md "Relief"), then blends the camera list of the texel the march
//           found, weighted at that texel's displaced point (blend_view with a ReliefRemap);
//   gutter  a copy into the view target, every gutter texel taking its source's colour
//           (blend.cpp fill_gutter).
// The view target's alpha holds the texel's state: 0 = not on the proxy, 1 = seen, 2 = a hole (it
// shows the fallback texture's colour). Drawing the proxy with it is display.js's (the player)
// or three/MachtexViewDependent.js's (three.js); both sample it with display.js's kViewSampling.
// This is the one blend path in JS: the player and the three.js plugin both call Blender.blend.

export const kModes = ['nearest', 'linear', 'fdi', 'fdi-paper'];
export const kWeightings = ['ulr', 'angular'];
export const kMaxK = 8;
const kUniformCameras = 256;  // more cameras than this: centres from a texture
export const kNearPlane = 0.01;  // metres, runtime/rasterizer.h RenderOptions::near_plane

// The blend options of a view, {mode, weights, k, fdiWidth, relief}: the message for a bad value
// of one, or null. `label` names it for the reader (a URL parameter, a property), `text` is the
// value as the reader gave it.
export function blendOptionError(key, value, label = key, text = value) {
  switch (key) {
    case 'mode': return kModes.includes(value) ? null : `${label} must be one of ${kModes.join(', ')}, not '${text}'`;
    case 'weights': return kWeightings.includes(value) ? null : `${label} must be ulr or angular, not '${text}'`;
    case 'k': return Number.isInteger(value) && value >= 1 && value <= kMaxK ? null : `${label} must be an integer from 1 to ${kMaxK}, not '${text}'`;
    case 'fdiWidth': return Number.isFinite(value) && value >= 0 ? null : `${label} must be a number ≥ 0, not '${text}'`;
    case 'relief': return typeof value === 'boolean' ? null : `${label} must be true or false, not '${text}'`;
    default: return `'${key}' is not a blend option (mode, weights, k, fdiWidth, relief)`;
  }
}

// The options a view starts with: the export's defaults (the extension's `blend`), each replaced
// by the player's own (fdi, ulr, k = 2, W = 0.3) where it is missing or bad; relief on.
export function defaultBlendOptions(defaults = {}) {
  const pick = (key, fallback) => (blendOptionError(key, defaults[key]) === null ? defaults[key] : fallback);
  return {mode: pick('mode', 'fdi'), weights: pick('weights', 'ulr'), k: pick('k', 2), fdiWidth: pick('fdiWidth', 0.3), relief: true};
}

// The exact sRGB decoding of the 256 code values (IEC 61966-2-1), rounded to float32 as the
// C++ table is (runtime/image.cpp srgb8_to_linear_table).
export function srgb8ToLinearTable() {
  const t = new Float32Array(256);
  for (let i = 0; i < 256; ++i) {
    const e = Math.fround(i / 255);
    t[i] = e <= 0.04045 ? Math.fround(e / 12.92) : Math.fround(Math.pow((e + 0.055) / 1.055, 2.4));
  }
  return t;
}

export const kHeader = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp usampler2D;
precision highp usampler2DArray;
precision highp isampler2DArray;
precision highp isampler2D;
`;

const kFullScreenVertex = `${kHeader}
void main() {
  // One triangle covering the viewport.
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}`;

// GLSL of the ranking loop with `cap` slots (k0, c0) ... in registers: a stable insertion of
// each camera's key, nested ifs as in blend.cpp's Ranking (the k = 2 kernel is this for cap 3).
function rankingCode(cap) {
  const insert = (j) => {  // the new key beats slot j: shift slot j down, then decide about j - 1
    const shift = j + 1 < cap ? `k${j + 1} = k${j}; c${j + 1} = c${j}; ` : '';
    if (j === 0) return `${shift}k0 = key; c0 = c;`;
    return `${shift}if (key > k${j - 1}) { ${insert(j - 1)} } else { k${j} = key; c${j} = c; }`;
  };
  const slots = Array.from({length: cap}, (_, j) => j);
  return `float ${slots.map((j) => `k${j} = -1e30`).join(', ')};
  uint ${slots.map((j) => `c${j} = 0u`).join(', ')};
  for (uint s = 0u; s < n; ++s) {
    uint cam = texelFetch(u_sampleCameras, sampleAt(first + s), 0).r;
    vec4 ev = fromViewer(cam);
    float ae = dot(a, ev.xyz);
    float dd = ae + len;
    float key = dd * abs(dd) / max(twoLen * ae + (ev.w + aa), 1e-30);
    uint c = s | (cam << 16u);
    if (key > k${cap - 1}) { ${insert(cap - 1)} }
  }`;
}

// `relief`: null, or the march's parameters (reliefCode) for an asset with heights, relief on.
function blendFragment({k, mode, ulr, half, uniformCameras, cameraCount, rowsPerPage, relief}) {
  const modeIndex = kModes.indexOf(mode);
  return `${kHeader}
#define RELIEF ${relief ? 1 : 0}
#define K ${k}
#define CAP ${k + 1}
#define MODE ${modeIndex}
#define ULR ${ulr ? 1 : 0}
#define HALF ${half ? 1 : 0}
#define UNIFORM_CAMERAS ${uniformCameras ? 1 : 0}
#define ROWS_SHIFT ${Number.isInteger(Math.log2(rowsPerPage)) ? Math.log2(rowsPerPage) : -1}
#define NEAREST 0
#define LINEAR 1
#define FDI 2
#define FDI_PAPER 3
uniform usampler2D u_texels;      // kind, first sample lo/hi, count
uniform sampler2D u_positions;    // xyz of the texel's surface point
uniform sampler2D u_fallback;     // linear rgb of the fallback texture (holes)
uniform usampler2DArray u_sampleCameras;
// t_n, the border weight and t_m of a sample in one texel (packed at upload, one fetch):
// srgb8 RG32UI: r = t_n r | g << 8 | b << 16 | weight << 24, g = t_m bytes r | g << 8 | b << 16;
// half RGBA32UI: r = t_n r | g << 16, g = t_n b | weight << 16, b = t_m r | g << 16, a = t_m b.
uniform usampler2DArray u_samples;
#if UNIFORM_CAMERAS
uniform vec4 u_centres[${Math.max(cameraCount, 1)}];
uniform vec4 u_fromViewer[${Math.max(cameraCount, 1)}];
#else
uniform sampler2D u_centreTexture;  // 256 cameras per row: the centres, then (C - V, |C - V|^2)
uniform int u_centreRows;
#endif
uniform vec4 u_lut[64];           // sRGB code -> linear
uniform vec3 u_viewer;
uniform float u_eps;
uniform float u_width;
uniform float u_invTwoWidth;
uniform int u_rowsPerPage;
out vec4 o_colour;
${relief ? reliefCode(relief) : ''}
float lin(uint code) { return u_lut[code >> 2u][code & 3u]; }

// Per camera: its centre C, and (C - V, |C - V|^2) for the viewer V of this view.
vec3 centre(uint camera) {
#if UNIFORM_CAMERAS
  return u_centres[camera].xyz;
#else
  return texelFetch(u_centreTexture, ivec2(camera & 255u, camera >> 8u), 0).xyz;
#endif
}
vec4 fromViewer(uint camera) {
#if UNIFORM_CAMERAS
  return u_fromViewer[camera];
#else
  return texelFetch(u_centreTexture, ivec2(camera & 255u, (camera >> 8u) + uint(u_centreRows)), 0);
#endif
}

// Sample i -> (column, row, page) of the sample images (EXTENSION.md "Data images"); with a
// power-of-two rowsPerPage (the export's 4096) by shifts, no integer division per fetch.
ivec3 sampleAt(uint i) {
  uint row = i >> 11u;
#if ROWS_SHIFT >= 0
  return ivec3(i & 2047u, row & ((1u << ROWS_SHIFT) - 1u), row >> ROWS_SHIFT);
#else
  uint page = row / uint(u_rowsPerPage);
  return ivec3(i & 2047u, row - page * uint(u_rowsPerPage), page);
#endif
}

// The exact penalty p = 1 - cos = |a^ - c^|^2 / 2 of a camera for the texel at x (a
// the unit direction to the viewer): blend.cpp's pass 2, no cancellation at small angles.
float penalty(uint camera, vec3 x, vec3 a) {
  vec3 c = centre(camera) - x;
  float cc = dot(c, c);
  vec3 d = a - c * (cc > 0.0 ? 1.0 / sqrt(cc) : 0.0);
  return 0.5 * dot(d, d);
}

// A sample's border weight, its linear t_n and its full t = t_n + t_m (sample_codec.h), from
// its packed texel.
uvec4 fetchSample(uint i) { return texelFetch(u_samples, sampleAt(i), 0); }
#if HALF
float border(uvec4 v) { return float(v.g >> 16u) * (1.0 / 65535.0); }
vec3 tN(uvec4 v) { return vec3(unpackHalf2x16(v.r), unpackHalf2x16(v.g).x); }
vec3 full(uvec4 v) { return tN(v) + vec3(unpackHalf2x16(v.b), unpackHalf2x16(v.a).x); }
#else
float border(uvec4 v) { return float(v.r >> 24u) * (1.0 / 255.0); }
uvec3 codeN(uvec4 v) { return uvec3(v.r, v.r >> 8u, v.r >> 16u) & 255u; }
vec3 tN(uvec4 v) {
  uvec3 c = codeN(v);
  return vec3(lin(c.r), lin(c.g), lin(c.b));
}
vec3 full(uvec4 v) {
  ivec3 m = ((ivec3(uvec3(v.g, v.g >> 8u, v.g >> 16u) & 255u) ^ 128) - 128);  // signed bytes
  uvec3 c = uvec3(ivec3(codeN(v)) + m);
  return vec3(lin(c.r), lin(c.g), lin(c.b));
}
#endif

// fdi_share at W = 0 (blend.h): the step function.
float stepShare(float w_best, float w_second) {
  return w_best > w_second ? 1.0 : (w_best == w_second ? 0.5 : 0.0);
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
#if RELIEF
  // The camera list of the texel the march found, weighted at its displaced point (blend.cpp
  // rank_block with a ReliefRemap). A texel that moved nowhere still has its weights at its own
  // displaced point (its proxy point where it cannot march: its height is 0 there), as
  // march_relief's position[r] says. Texels that cannot march (holes among them) are their own
  // source, and the march never ends on a hole: the kind below is p's own.
  int src = reliefSource(p);
  ivec2 q = ivec2(src & 65535, src >> 16);
  uvec4 e = texelFetch(u_texels, q, 0);
#else
  uvec4 e = texelFetch(u_texels, p, 0);
#endif
  if (e.r == 2u) {  // a hole: the fallback texture's colour
    o_colour = vec4(texelFetch(u_fallback, p, 0).rgb, 2.0);
    return;
  }
  if (e.r != 1u) {  // not on the proxy, or a gutter texel (the gutter pass fills it)
    o_colour = vec4(0.0);
    return;
  }
#if RELIEF
  vec3 x = texelFetch(u_displaced, q, 0).xyz;
#else
  vec3 x = texelFetch(u_positions, p, 0).xyz;
#endif
  uint first = e.g | (e.b << 16u), n = e.a;
  vec3 a = u_viewer - x;
  float aa = dot(a, a);
  float len = sqrt(aa);
  a *= aa > 0.0 ? 1.0 / len : 0.0;
  float twoLen = 2.0 * len;

  // Rank the texel's cameras as blend.cpp's pass 1 does, without a square root per camera:
  // with e = C - V, a.c = a.e + L and |c|^2 = |e|^2 + 2 L a.e + L^2, and the key
  // cos |cos| = (a.c)|a.c| / |c|^2 is monotone in cos. (blend.cpp compares the keys as ratios
  // without dividing; one division here keeps a single float per slot, which SwiftShader runs
  // faster. The two orders can differ only between cameras whose cosines agree to rounding.)
  // A stable insertion keeping the CAP best: ties go to the earlier sample, the lower camera
  // index. A slot holds the key and (sample offset in the texel | camera << 16).
#if K == 2
  // Three slots in registers (no arrays: SwiftShader indexes those through memory); empty
  // slots hold a key every camera beats.
  float k0 = -1e30, k1 = -1e30, k2 = -1e30;
  uint c0 = 0u, c1 = 0u, c2 = 0u;
  for (uint s = 0u; s < n; ++s) {
    uint cam = texelFetch(u_sampleCameras, sampleAt(first + s), 0).r;
    vec4 ev = fromViewer(cam);
    float ae = dot(a, ev.xyz);
    float dd = ae + len;
    float key = dd * abs(dd) / max(twoLen * ae + (ev.w + aa), 1e-30);
    uint c = s | (cam << 16u);
    if (key > k2) {
      if (key > k1) {
        k2 = k1; c2 = c1;
        if (key > k0) {
          k1 = k0; c1 = c0;
          k0 = key; c0 = c;
        } else {
          k1 = key; c1 = c;
        }
      } else {
        k2 = key; c2 = c;
      }
    }
  }
  int ranked = int(min(n, 3u));
  // Exact penalties of the ranked cameras (blend.cpp's pass 2).
  float pen0 = penalty(c0 >> 16u, x, a);
  float pen1 = ranked > 1 ? penalty(c1 >> 16u, x, a) : 0.0;
  float pen2 = ranked > 2 ? penalty(c2 >> 16u, x, a) : 0.0;
  uint i0 = first + (c0 & 65535u), i1 = first + (c1 & 65535u);
#else
  // CAP slots in registers, the insertion written out (rankingCode below).
  ${rankingCode(k + 1)}
  int ranked = int(min(n, uint(CAP)));
  float pen[CAP];
  uint slot[CAP];
  ${Array.from({length: k + 1}, (_, j) => `slot[${j}] = c${j};\n  pen[${j}] = ${j} < ranked ? penalty(c${j} >> 16u, x, a) : 0.0;`).join('\n  ')}
#endif

  vec3 colour;
#if K == 2
  // shade_pair (blend.cpp): the same arithmetic, in the same order; each mode decodes only
  // what it uses.
  uvec4 s0 = fetchSample(i0);
  uvec4 s1 = ranked >= 2 ? fetchSample(i1) : s0;
  float p0 = pen0, p1 = ranked >= 2 ? pen1 : pen0;
  bool hasPt = ranked == 3;
  float pt = hasPt ? pen2 : pen0;
  float f0 = hasPt ? max(pt - p0, 0.0) : 1.0;
  float f1 = ranked < 2 ? 0.0 : (hasPt ? max(pt - p1, 0.0) : 1.0);
  f0 *= border(s0);
  f1 *= border(s1);
#if ULR
  float m0 = max(p0, u_eps), m1 = max(p1, u_eps);
  f0 *= m1;
  f1 *= m0;
#endif
  float sum = f0 + f1;
  bool ok = sum > 0.0 && !isinf(sum);
  float inv = 1.0 / (ok ? sum : 1.0);
  float w0 = ok ? f0 * inv : 1.0, w1 = ok ? f1 * inv : 0.0;
  bool swapped = w1 > w0;  // ties: the better-ranked
#if MODE == NEAREST
  colour = full(swapped ? s1 : s0);
#elif MODE == LINEAR
  colour = w0 * full(s0) + w1 * full(s1);
#else
  float w_best = swapped ? w1 : w0, w_other = swapped ? w0 : w1;
#if MODE == FDI_PAPER
  float share = 1.0;
#else
  float share = !(w_other > 0.0) ? 1.0
      : (u_width > 0.0 ? clamp(0.5 + (w_best - w_other) * u_invTwoWidth, 0.0, 1.0) : stepShare(w_best, w_other));
#endif
  float sigma0 = swapped ? 1.0 - share : share, sigma1 = 1.0 - sigma0;
  colour = (w0 - sigma0) * tN(s0) + sigma0 * full(s0) + (w1 - sigma1) * tN(s1) + sigma1 * full(s1);
#endif
#else
  // rank_weights + best_two (blend.cpp), in loops of constant bound K (unrolled by the
  // compiler, so the arrays are indexed statically).
  int m = min(K, ranked);
  bool hasPt = ranked > K;
  float pt = hasPt ? pen[K] : 0.0;
  uvec4 smp[K];
  float w[K];
  float sum = 0.0;
  for (int j = 0; j < K; ++j) {
    smp[j] = j < m ? fetchSample(first + (slot[j] & 65535u)) : uvec4(0u);
    float f = hasPt ? max(pt - pen[j], 0.0) : 1.0;
#if ULR
    f /= max(pen[j], u_eps);
#endif
    f *= border(smp[j]);
    w[j] = j < m ? f : 0.0;
    sum += w[j];
  }
  bool ok = sum > 0.0 && !isinf(sum);
  float inv = 1.0 / (ok ? sum : 1.0);
  for (int j = 0; j < K; ++j) w[j] = ok ? w[j] * inv : (j == 0 ? 1.0 : 0.0);
  // Largest final weight (ties: better rank), then the second largest non-zero one.
  int best = 0;
  float wBest = w[0];
  uvec4 sb = smp[0];
  for (int j = 1; j < K; ++j)
    if (j < m && w[j] > wBest) {
      best = j;
      wBest = w[j];
      sb = smp[j];
    }
  int second = -1;
  float wSecond = 0.0;
  uvec4 ss = sb;
  for (int j = 0; j < K; ++j)
    if (j < m && j != best && w[j] > 0.0 && (second < 0 || w[j] > wSecond)) {
      second = j;
      wSecond = w[j];
      ss = smp[j];
    }
#if MODE == NEAREST
  colour = full(sb);
#elif MODE == LINEAR
  colour = vec3(0.0);
  for (int j = 0; j < K; ++j)
    if (j < m && w[j] > 0.0) colour += w[j] * full(smp[j]);
#elif MODE == FDI_PAPER
  if (second < 0) {
    colour = full(sb);
  } else {
    float pair = 1.0 / (wBest + wSecond);
    vec3 tnb = tN(sb);
    colour = (wBest * pair) * tnb + (wSecond * pair) * tN(ss) + (full(sb) - tnb);
  }
#else
  colour = vec3(0.0);
  for (int j = 0; j < K; ++j)
    if (j < m && w[j] > 0.0) colour += w[j] * tN(smp[j]);
  vec3 tmb = full(sb) - tN(sb);
  if (second < 0) {
    colour += tmb;
  } else {
    float share = u_width > 0.0 ? clamp(0.5 + (wBest - wSecond) / (2.0 * u_width), 0.0, 1.0) : stepShare(wBest, wSecond);
    colour += share * tmb + (1.0 - share) * (full(ss) - tN(ss));
  }
#endif
#endif
  o_colour = vec4(colour, 1.0);
}`;
}

// The relief march, part of the blend pass: march_relief (runtime/relief.cpp) for one texel, in
// the same order of operations (EXTENSION.md "Marching it"): the march's direction turned toward
// the cameras by the per-tile aim (bilinear between tile centres), one level of 8-texel tile
// bounds, probes that continue across chart borders through the seam crossings as
// SeamNeighbourhood::locate does. reliefSource(p) gives the texel shown, x | y << 16 (an atlas is
// at most 8192 texels wide: no integer division, which SwiftShader does lane by lane). In the
// blend pass rather than a pass of its own (no remap target written and read back). SwiftShader
// runs both sides of every branch with the lanes masked (only loops end early), so the code is
// kept short rather than full of early exits; what does not apply to an asset or a view (the
// aim, the crossings, the chart) is compiled out.
function reliefCode({maxSteps, refineSteps, fade, crossingSteps, pages, oneChart}) {
  return `
#define PAGES ${pages}
#define ONE_CHART ${oneChart ? 1 : 0}
#define MAX_STEPS ${maxSteps}
#define REFINE_STEPS ${refineSteps}
#define FADE ${fade ? 1 : 0}
#define CROSSING_STEPS ${crossingSteps}
uniform usampler2D u_probe;        // what a probe reads, one fetch: (h bits, chart + 1 | 2^31 for a hole;
                                   // 0 off the proxy)
uniform sampler2D u_frame0;        // per texel: (proxy point p, n.x)
uniform sampler2D u_frame1;        // (grad_x, n.y): texel-space frame, dx = grad_x . dp; grad_x and
uniform sampler2D u_frame2;        // (grad_y, n.z)   grad_y 0 where the texel cannot march
uniform sampler2D u_tiles;         // per 8-texel tile: (min, max) height over its 3 x 3 tiles and 0
#if PAGES == 1
uniform vec2 u_page;               // (h_min, h_max) of the atlas's one page
#else
uniform sampler2D u_pages;         // (h_min, h_max) per atlas page
uniform float u_pageHeight;
#endif
#if FADE
uniform sampler2D u_aim;           // per tile, this view: (checked direction, alpha); alpha -1: no point,
                                   // 2: alpha 1 here and in the 3 x 3 tiles around (the texels' alpha is 1)
#endif
#if CROSSING_STEPS > 0
uniform isampler2D u_crossings;    // (x, y, chart, texel x | y << 16), ascending by (chart, y, x), 2048 per row
uniform int u_crossingCount;
#endif
uniform float u_minCos;
uniform sampler2D u_displaced;     // per texel, its displaced point p + h n (where weights are computed)

ivec2 g_size;
uint g_chart;
bool g_unseen;  // the texel of the last probe that found one is a hole

#if CROSSING_STEPS > 0
ivec4 crossingAt(int i) { return texelFetch(u_crossings, ivec2(i & 2047, i >> 11), 0); }
// The texel the seam map continues chart g_chart's (x, y) into (a binary search of the crossings,
// SeamNeighbourhood::find_crossing), -1 where there is none.
int crossing(int x, int y) {
  int chart = int(g_chart), lo = 0, n = u_crossingCount;
  for (int i = 0; i < CROSSING_STEPS && n > 0; ++i) {
    int part = n >> 1, m = lo + part;
    ivec4 e = crossingAt(m);
    if (e.z < chart || (e.z == chart && (e.y < y || (e.y == y && e.x < x)))) {
      lo = m + 1;
      n -= part + 1;
    } else {
      n = part;
    }
  }
  if (lo >= u_crossingCount) return -1;
  ivec4 e = crossingAt(lo);
  return e.z == chart && e.y == y && e.x == x ? e.w : -1;
}
#endif

#if FADE
// Tile t's aim (alpha -1 off the atlas or without a point).
vec4 aimAt(ivec2 t, ivec2 tiles) {
  vec4 v = texelFetch(u_aim, clamp(t, ivec2(0), tiles - 1), 0);
  return t == clamp(t, ivec2(0), tiles - 1) ? v : vec4(0.0, 0.0, 0.0, -1.0);
}
#endif

// The texel showing the height field at texel coordinates c, seen from the marching texel's
// chart (SeamNeighbourhood::locate): the texel itself when it is the chart's, else the one the
// seam map continues it into, else -1; its height in h.
int probe(vec2 c, out float h) {
  h = 0.0;
  int x = int(floor(c.x)), y = int(floor(c.y));
  if (x >= 0 && y >= 0 && x < g_size.x && y < g_size.y) {
    uvec2 v = texelFetch(u_probe, ivec2(x, y), 0).xy;
    if ((v.y & 0x7fffffffu) == g_chart + 1u) {
      h = uintBitsToFloat(v.x);
      g_unseen = v.y >= 0x80000000u;
      return x | (y << 16);
    }
  }
#if CROSSING_STEPS > 0
  int t = crossing(x, y);
  if (t >= 0) {
    uvec2 v = texelFetch(u_probe, ivec2(t & 65535, t >> 16), 0).xy;
    h = uintBitsToFloat(v.x);
    g_unseen = v.y >= 0x80000000u;
  }
  return t;
#else
  return -1;
#endif
}

// The texel whose samples the view shows at texel p, x | y << 16: p itself where p cannot march
// (off the proxy, a gutter or a hole: no frame), and where the march ends on a hole.
int reliefSource(ivec2 p) {
  g_size = textureSize(u_texels, 0);
  int self = p.x | (p.y << 16);
  ivec2 tiles = textureSize(u_tiles, 0), tile = p >> 3;
  vec4 f0 = texelFetch(u_frame0, p, 0), f1 = texelFetch(u_frame1, p, 0), f2 = texelFetch(u_frame2, p, 0);
  vec3 pos = f0.xyz, n = vec3(f0.w, f1.w, f2.w), gx = f1.xyz, gy = f2.xyz;
  // No frame, or its own tile's bound is (0, 0) (only ReliefField's active records march).
  if (gx == vec3(0.0) && gy == vec3(0.0)) return self;
  vec3 toViewer = u_viewer - pos;
  float len = length(toViewer);
  toViewer = len > 0.0 ? toViewer / len : n;
  vec3 w = toViewer;
#if FADE
  // The aim (ReliefMarcher::aim_at): the tiles' (alpha, checked) bilinear between tile centres; a
  // tile off the atlas or without a point takes this texel's own tile's.
  vec2 fxy = (vec2(p) + 0.5) / 8.0 - 0.5;
  ivec2 t0 = ivec2(floor(fxy));
  vec2 a = fxy - vec2(t0);
  vec4 q0 = aimAt(t0, tiles), q1 = aimAt(t0 + ivec2(1, 0), tiles);
  vec4 q2 = aimAt(t0 + ivec2(0, 1), tiles), q3 = aimAt(t0 + ivec2(1, 1), tiles);
  // The texel's own tile is one of the four; a tile off the atlas or without a point takes its.
  ivec2 mi = tile - t0;
  vec4 mine = mi.y == 0 ? (mi.x == 0 ? q0 : q1) : (mi.x == 0 ? q2 : q3);
  if (mine.w < 1.5) {  // else every tile this texel reads has alpha 1: so has the texel
    if (q0.w < 0.0) q0 = mine;
    if (q1.w < 0.0) q1 = mine;
    if (q2.w < 0.0) q2 = mine;
    if (q3.w < 0.0) q3 = mine;
    q0.w = min(q0.w, 1.0);
    q1.w = min(q1.w, 1.0);
    q2.w = min(q2.w, 1.0);
    q3.w = min(q3.w, 1.0);
    float w0 = (1.0 - a.x) * (1.0 - a.y), w1 = a.x * (1.0 - a.y), w2 = (1.0 - a.x) * a.y, w3 = a.x * a.y;
    float alpha = w0 * q0.w + w1 * q1.w + w2 * q2.w + w3 * q3.w;
    vec3 checked = w0 * q0.xyz + w1 * q1.xyz + w2 * q2.xyz + w3 * q3.xyz;
    float cl = length(checked);
    if (cl > 0.0) checked /= cl;
    else alpha = 1.0;  // no camera anywhere near: the viewer's own direction
    if (!(alpha >= 1.0)) w = alpha * toViewer + (1.0 - alpha) * checked;
  }
#endif
  float wl = length(w);
  w = wl > 0.0 ? w / wl : toViewer;
  vec3 d = -w;
  float dn = dot(d, n);
  if (!(dn < 0.0)) return self;
  // Along the ray at height z above the proxy the texel coordinates move by z * step.
  float dnc = -max(-dn, u_minCos);
  vec3 dt = d - dn * n;
  vec2 stepv = vec2(dot(gx, dt) / dnc, dot(gy, dt) / dnc);
  float stepLen = length(stepv);
#if PAGES == 1
  vec2 page = u_page;
#else
  vec2 page = texelFetch(u_pages, ivec2(min(int((float(p.y) + 0.5) / u_pageHeight), PAGES - 1), 0), 0).xy;
#endif
  float zTop = page.y, zBottom = page.x;
  vec2 c0 = vec2(p) + 0.5;
  // The bounds narrowed to the tiles the footprint crosses.
  if (zTop > zBottom) {
    int count = int(ceil((zTop - zBottom) * stepLen / 8.0)) + 1;
    vec2 b = vec2(uintBitsToFloat(0x7f800000u), -uintBitsToFloat(0x7f800000u));
    for (int i = 0; i <= count; ++i) {
      vec2 c = c0 + (zTop + (zBottom - zTop) * float(i) / float(count)) * stepv;
      ivec2 t = clamp(ivec2(int(floor(c.x)) >> 3, int(floor(c.y)) >> 3), ivec2(0), tiles - 1);
      vec2 tb = texelFetch(u_tiles, t, 0).xy;
      b = vec2(min(b.x, tb.x), max(b.y, tb.y));
    }
    zTop = min(zTop, b.y);
    zBottom = max(zBottom, b.x);
  }
  zBottom = min(zBottom, zTop);
  float footprint = (zTop - zBottom) * stepLen;
  float reach = max(abs(zTop), abs(zBottom)) * stepLen;
  if (!(reach >= 0.5)) return self;
#if ONE_CHART
  g_chart = 0u;
#else
  g_chart = (texelFetch(u_probe, p, 0).y & 0x7fffffffu) - 1u;
#endif
  int steps = clamp(int(ceil(0.5 * footprint)), 1, MAX_STEPS);
  int last = self, hit = -1;
  bool lastUnseen = false, hitUnseen = false;
  float zAbove = zTop, zHit = zBottom;
  for (int i = 0; i <= steps; ++i) {
    float z = zTop - (zTop - zBottom) * float(i) / float(steps);
    float h;
    int q = probe(c0 + z * stepv, h);
    if (q < 0) break;  // left the chart where no crossing continues it
    if (z <= h) {
      hit = q;
      hitUnseen = g_unseen;
      zHit = z;
      break;
    }
    last = q;
    lastUnseen = g_unseen;
    zAbove = z;
  }
  int source = last;
  bool unseen = lastUnseen;
  if (hit >= 0) {
    // Bisection between the last height above the field and the first below it.
    float lo = zHit, hi = zAbove;
    for (int i = 0; i < REFINE_STEPS && hi - lo > 0.0; ++i) {
      float mid = 0.5 * (lo + hi);
      float h;
      int q = probe(c0 + mid * stepv, h);
      if (q < 0 || mid <= h) {
        if (q >= 0) {
          hit = q;
          hitUnseen = g_unseen;
        }
        lo = mid;
      } else {
        hi = mid;
      }
    }
    source = hit;
    unseen = hitUnseen;
  }
  // A crossing on a texel no camera sees keeps the texel's own samples.
  return unseen ? self : source;
}`;
}

const kGutterFragment = `${kHeader}
uniform usampler2D u_texels;
uniform sampler2D u_blend;
uniform int u_atlasWidth;
out vec4 o_colour;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  uvec4 e = texelFetch(u_texels, p, 0);
  if (e.r == 3u) {
    int source = int(e.g | (e.b << 16u));
    o_colour = texelFetch(u_blend, ivec2(source % u_atlasWidth, source / u_atlasWidth), 0);
  } else {
    o_colour = texelFetch(u_blend, p, 0);
  }
}`;

function compile(gl, type, source, what) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
    const log = gl.getShaderInfoLog(shader);
    gl.deleteShader(shader);
    throw new Error(`${what}: shader does not compile: ${log}`);
  }
  return shader;
}

// A linked program and its uniforms' locations by name ({program, uniforms}); its shaders are
// deleted once it is linked (the program keeps what it needs), so deleting the program frees all.
export function createProgram(gl, vertex, fragment, what) {
  const shaders = [];
  const p = gl.createProgram();
  try {
    shaders.push(compile(gl, gl.VERTEX_SHADER, vertex, what));
    shaders.push(compile(gl, gl.FRAGMENT_SHADER, fragment, what));
    for (const s of shaders) gl.attachShader(p, s);
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`${what}: program does not link: ${gl.getProgramInfoLog(p)}`);
  } catch (e) {
    gl.deleteProgram(p);
    throw e;
  } finally {
    for (const s of shaders) {
      gl.detachShader(p, s);
      gl.deleteShader(s);
    }
  }
  const uniforms = {};
  const count = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < count; ++i) {
    const info = gl.getActiveUniform(p, i);
    const name = info.name.replace(/\[0\]$/, '');
    uniforms[name] = gl.getUniformLocation(p, info.name);
  }
  return {program: p, uniforms};
}

// The state the passes rely on, whatever the host (a three.js app, the player) left set: no
// blending, depth, stencil, scissor, culling or discard, every colour channel written, and
// uploads and read-backs of tightly packed rows from client memory.
export function neutralState(gl) {
  for (const cap of [gl.BLEND, gl.CULL_FACE, gl.DEPTH_TEST, gl.STENCIL_TEST, gl.SCISSOR_TEST, gl.POLYGON_OFFSET_FILL,
                     gl.SAMPLE_ALPHA_TO_COVERAGE, gl.SAMPLE_COVERAGE, gl.RASTERIZER_DISCARD]) gl.disable(cap);
  gl.colorMask(true, true, true, true);
  gl.bindBuffer(gl.PIXEL_UNPACK_BUFFER, null);
  gl.bindBuffer(gl.PIXEL_PACK_BUFFER, null);
  for (const [key, value] of [[gl.UNPACK_ALIGNMENT, 1], [gl.UNPACK_FLIP_Y_WEBGL, false], [gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false],
                              [gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE], [gl.UNPACK_ROW_LENGTH, 0], [gl.UNPACK_IMAGE_HEIGHT, 0],
                              [gl.UNPACK_SKIP_PIXELS, 0], [gl.UNPACK_SKIP_ROWS, 0], [gl.UNPACK_SKIP_IMAGES, 0],
                              [gl.PACK_ALIGNMENT, 4], [gl.PACK_ROW_LENGTH, 0], [gl.PACK_SKIP_PIXELS, 0], [gl.PACK_SKIP_ROWS, 0]])
    gl.pixelStorei(key, value);
}

// What a context must offer for an asset of these sizes ({atlas: {width, height}, samplePages},
// from the extension), checked before anything is decoded: a message for the page, or null.
export function checkLimits(gl, data) {
  const max = gl.getParameter(gl.MAX_TEXTURE_SIZE);
  const {width, height} = data.atlas;
  if (width > max || height > max)
    return `The atlas is ${width}×${height} texels, larger than this GPU's maximum texture size (${max}): this player cannot show it.`;
  if (data.samplePages > gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS))
    return `The asset has ${data.samplePages} sample pages, more than this GPU's ${gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS)} texture array layers.`;
  return null;
}

function texture2d(gl, internal, w, h, format, type, pixels) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.texImage2D(gl.TEXTURE_2D, 0, internal, w, h, 0, format, type, pixels);
  return t;
}

function textureArray(gl, internal, rows, pages, format, type, data) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
  gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, internal, 2048, rows, Math.max(pages, 1));
  for (let p = 0; p < data.length; ++p) {
    const pageRows = data[p].length / (2048 * ({[gl.RED_INTEGER]: 1, [gl.RG_INTEGER]: 2, [gl.RGB_INTEGER]: 3, [gl.RGBA_INTEGER]: 4}[format]));
    gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, p, 2048, pageRows, 1, format, type, data[p]);
  }
  return t;
}

export class Blender {
  // `gl`: a WebGL2 context with EXT_color_buffer_float enabled; `data`: loadMachtexGlb's (or
  // readMachtexGltf's) result, kept for the life of the blender. Every GL object it makes is
  // freed by dispose(). It leaves the context's state changed: a host that caches GL state (three.js)
  // resets its cache after each call (WebGLRenderer.resetState()).
  constructor(gl, data) {
    this.gl = gl;
    this.data = data;
    this.programs = new Map();
    this.owned = [];  // [kind, object]: every GL object made, for dispose()
    const {width: W, height: H} = data.atlas;
    this.hasGutter = false;  // gutter texels (kind 3) to fill after each blend
    for (let i = 0; i < data.texels.length && !this.hasGutter; i += 4) this.hasGutter = data.texels[i] === 3;
    neutralState(gl);
    this.texels = this.texture2d(gl.RGBA16UI, W, H, gl.RGBA_INTEGER, gl.UNSIGNED_SHORT, data.texels);
    this.positions = this.texture2d(gl.RGBA32F, W, H, gl.RGBA, gl.FLOAT, data.positions);
    const lut = srgb8ToLinearTable();
    this.lut = lut;
    const fb = data.fallback, fallback = new Float32Array(4 * W * H);
    for (let i = 0; i < W * H; ++i)
      for (let c = 0; c < 3; ++c) fallback[4 * i + c] = lut[fb.data[fb.channels * i + c]];
    this.fallback = this.texture2d(gl.RGBA32F, W, H, gl.RGBA, gl.FLOAT, fallback);
    this.uploadSamples();
    this.uploadCameras();
    // The blend pass's target where the atlas has gutters (the gutter pass copies it into the view).
    this.scratch = this.hasGutter ? this.createView() : null;
    this.defaultView = this.createView();
    this.warmUp = this.createView(1, 1);  // a program's first draw, outside any timing
    this.gutter = this.program(kFullScreenVertex, kGutterFragment, 'gutter pass');
    this.emptyVao = this.own('VertexArray', gl.createVertexArray());
    if (data.relief) this.setUpRelief(data.relief);
    if (this.hasGutter) this.gutterPass(this.defaultView);  // its first draw, where a driver may compile it, outside any timing
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  own(kind, object) {
    this.owned.push([kind, object]);
    return object;
  }

  texture2d(...args) {
    return this.own('Texture', texture2d(this.gl, ...args));
  }

  textureArray(...args) {
    return this.own('Texture', textureArray(this.gl, ...args));
  }

  program(vertex, fragment, what) {
    const p = createProgram(this.gl, vertex, fragment, what);
    this.own('Program', p.program);
    return p;
  }

  // The sample images as two texture arrays: the camera indices, and t_n, the border weight and
  // t_m packed into one texel per sample (one fetch in the blend pass).
  uploadSamples() {
    const gl = this.gl, data = this.data, half = data.encoding === 'half';
    const rows = data.samplePages > 1 ? data.rowsPerPage : Math.max(data.sampleRows[0] || 1, 1);
    const pages = data.samplePages;
    this.sampleCameras = this.textureArray(gl.R16UI, rows, pages, gl.RED_INTEGER, gl.UNSIGNED_SHORT, data.sampleCameras);
    const packed = data.sampleTn.map((tn, p) => {
      const tm = data.sampleTm[p], count = tn.length / 4;
      if (half) {
        const out = new Uint32Array(4 * count);
        for (let i = 0; i < count; ++i) {
          out[4 * i] = tn[4 * i] | (tn[4 * i + 1] << 16);
          out[4 * i + 1] = tn[4 * i + 2] | (tn[4 * i + 3] << 16);
          out[4 * i + 2] = tm[3 * i] | (tm[3 * i + 1] << 16);
          out[4 * i + 3] = tm[3 * i + 2];
        }
        return out;
      }
      const out = new Uint32Array(2 * count);
      for (let i = 0; i < count; ++i) {
        out[2 * i] = (tn[4 * i] | (tn[4 * i + 1] << 8) | (tn[4 * i + 2] << 16) | (tn[4 * i + 3] << 24)) >>> 0;
        out[2 * i + 1] = tm[3 * i] | (tm[3 * i + 1] << 8) | (tm[3 * i + 2] << 16);
      }
      return out;
    });
    this.samples = half ? this.textureArray(gl.RGBA32UI, rows, pages, gl.RGBA_INTEGER, gl.UNSIGNED_INT, packed)
                        : this.textureArray(gl.RG32UI, rows, pages, gl.RG_INTEGER, gl.UNSIGNED_INT, packed);
  }

  // Camera centres in float (as blend.cpp has them), with room for (C - V, |C - V|^2): uniforms,
  // or a texture beyond kUniformCameras cameras.
  uploadCameras() {
    const gl = this.gl, data = this.data;
    const n = data.cameras.length;
    this.uniformCameras = n <= kUniformCameras;
    this.centreRows = Math.ceil(n / 256);
    const slots = this.uniformCameras ? n : 256 * this.centreRows;
    this.centres = new Float32Array(4 * slots);
    this.fromViewer = new Float32Array(4 * slots);
    data.cameras.forEach((c, i) => this.centres.set(c.center, 4 * i));
    if (!this.uniformCameras) {
      const both = new Float32Array(8 * slots);
      both.set(this.centres);
      this.centreTexture = this.texture2d(gl.RGBA32F, 256, 2 * this.centreRows, gl.RGBA, gl.FLOAT, both);
    }
  }

  // A view target: an atlas-sized (or W × H) RGBA32F texture (nearest filtering; display.js
  // samples it by hand) and its framebuffer; `viewer` and `key` say what it holds (null: nothing).
  createView(W = this.data.atlas.width, H = this.data.atlas.height) {
    const gl = this.gl;
    const texture = this.texture2d(gl.RGBA32F, W, H, gl.RGBA, gl.FLOAT, null);
    const fbo = this.own('Framebuffer', gl.createFramebuffer());
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
    const status = gl.checkFramebufferStatus(gl.FRAMEBUFFER);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    if (status !== gl.FRAMEBUFFER_COMPLETE) throw new Error(`this GPU cannot render to a ${W}×${H} float texture (status ${status})`);
    return {texture, fbo, viewer: null, key: null};
  }

  // Frees a view target made by createView().
  deleteView(view) {
    const gl = this.gl;
    gl.deleteFramebuffer(view.fbo);
    gl.deleteTexture(view.texture);
    this.owned = this.owned.filter(([, object]) => object !== view.fbo && object !== view.texture);
    view.fbo = view.texture = null;
  }

  // Frees every GL object the blender made (its view targets among them). After a lost context
  // there is nothing to free, and the calls do nothing.
  dispose() {
    const gl = this.gl;
    for (const [kind, object] of this.owned.reverse()) gl[`delete${kind}`](object);
    this.owned = [];
    this.programs.clear();
  }

  // The relief march's textures (EXTENSION.md "Relief"): per texel the proxy point, normal and
  // texel-space frame packed in three RGBA32F textures, what a probe reads (height bits, chart + 1)
  // and the displaced points p + h n (float32 arithmetic, as ReliefField computes them); what
  // ReliefField::build_tiles builds from the field, per 8-texel tile: the height bound (over its
  // 3 x 3 tile neighbourhood, empty tiles and the proxy counting as h = 0) and the aim's reference
  // point and cameras; the seam crossings.
  setUpRelief(relief) {
    const gl = this.gl;
    const data = this.data;
    const {width: W, height: H, pages} = data.atlas;
    const f = Math.fround, kinds = data.texels, P = data.positions, HN = relief.heightNormal;
    const onProxy = (i) => kinds[4 * i] === 1 || kinds[4 * i] === 2;
    const displaced = new Float32Array(4 * W * H);
    const frames = [0, 1, 2].map(() => new Float32Array(4 * W * H));
    const probe = new Uint32Array(2 * W * H), probeHeights = new Float32Array(probe.buffer);
    for (let i = 0; i < W * H; ++i) {
      if (!onProxy(i)) continue;
      const seen = kinds[4 * i] === 1;  // holes never march (no frame), and mark their probe
      for (let c = 0; c < 3; ++c) {
        displaced[4 * i + c] = f(P[4 * i + c] + f(HN[4 * i] * HN[4 * i + 1 + c]));
        frames[0][4 * i + c] = P[4 * i + c];
        frames[1][4 * i + c] = seen ? relief.gradX[4 * i + c] : 0;
        frames[2][4 * i + c] = seen ? relief.gradY[4 * i + c] : 0;
        frames[c][4 * i + 3] = HN[4 * i + 1 + c];
      }
      probeHeights[2 * i] = HN[4 * i];
      probe[2 * i + 1] = ((relief.chart[i] + 1) | (seen ? 0 : 0x80000000)) >>> 0;
    }
    // Per tile: its own (min, max) height and the reference point of the aim (the texel nearest
    // the tile's centre, the first in texel order on ties), then the bound over 3 x 3 tiles.
    const tx = Math.ceil(W / 8), ty = Math.ceil(H / 8), tiles = tx * ty;
    const own = new Float32Array(2 * tiles), any = new Uint8Array(tiles);
    const point = new Float32Array(3 * tiles), nearest = new Float32Array(tiles).fill(Infinity);
    for (let y = 0; y < H; ++y)
      for (let x = 0; x < W; ++x) {
        const i = y * W + x;
        if (!onProxy(i)) continue;
        const t = (y >> 3) * tx + (x >> 3), h = HN[4 * i];
        own[2 * t] = any[t] ? Math.min(own[2 * t], h) : h;
        own[2 * t + 1] = any[t] ? Math.max(own[2 * t + 1], h) : h;
        any[t] = 1;
        const cx = (x & 7) - 3.5, cy = (y & 7) - 3.5, d = cx * cx + cy * cy;
        if (d < nearest[t]) {
          nearest[t] = d;
          point.set(P.subarray(4 * i, 4 * i + 3), 3 * t);
        }
      }
    const bounds = new Float32Array(2 * tiles);
    for (let y = 0; y < ty; ++y)
      for (let x = 0; x < tx; ++x) {
        let lo = 0, hi = 0;
        for (let dy = -1; dy <= 1; ++dy)
          for (let dx = -1; dx <= 1; ++dx) {
            const u = x + dx, v = y + dy;
            if (u < 0 || v < 0 || u >= tx || v >= ty) continue;
            lo = Math.min(lo, own[2 * (v * tx + u)]);
            hi = Math.max(hi, own[2 * (v * tx + u) + 1]);
          }
        bounds[2 * (y * tx + x)] = lo;
        bounds[2 * (y * tx + x) + 1] = hi;
      }
    // Only the texels whose own tile's bound is not (0, 0) march: the others get no frame, which
    // the march reads as "keeps its own samples" (one fetch fewer per texel).
    for (let i = 0; i < W * H; ++i) {
      const t = (Math.floor(i / W) >> 3) * tx + ((i % W) >> 3);
      if (bounds[2 * t] === 0 && bounds[2 * t + 1] === 0)
        for (let c = 0; c < 3; ++c) frames[1][4 * i + c] = frames[2][4 * i + c] = 0;
    }
    // The cameras that have a sample in a texel of each tile, ascending (CSR over the tiles).
    const perPage = data.samplesPerRow * data.rowsPerPage, stamp = new Int32Array(data.cameras.length).fill(-1);
    const offsets = new Uint32Array(tiles + 1), list = [];
    for (let t = 0; t < tiles; ++t) {
      const start = list.length, x0 = (t % tx) * 8, y0 = Math.floor(t / tx) * 8;
      for (let y = y0; y < Math.min(y0 + 8, H); ++y)
        for (let x = x0; x < Math.min(x0 + 8, W); ++x) {
          const i = y * W + x;
          if (kinds[4 * i] !== 1) continue;
          const first = kinds[4 * i + 1] + kinds[4 * i + 2] * 65536, count = kinds[4 * i + 3];
          for (let s = first; s < first + count; ++s) {
            const c = data.sampleCameras[Math.floor(s / perPage)][s % perPage];
            if (stamp[c] !== t) {
              stamp[c] = t;
              list.push(c);
            }
          }
        }
      const mine = list.slice(start).sort((a, b) => a - b);
      for (let k = 0; k < mine.length; ++k) list[start + k] = mine[k];
      offsets[t + 1] = list.length;
    }
    // Per (tile, camera): u = glm::normalize(C - p), the direction from the tile's point to the camera.
    const dirs = new Float32Array(3 * list.length), centres = data.cameras.map((c) => c.center.map(f));
    for (let t = 0; t < tiles; ++t)
      for (let k = offsets[t]; k < offsets[t + 1]; ++k) {
        const C = centres[list[k]];
        const x = f(C[0] - point[3 * t]), y = f(C[1] - point[3 * t + 1]), z = f(C[2] - point[3 * t + 2]);
        const inv = f(1 / f(Math.sqrt(f(f(f(x * x) + f(y * y)) + f(z * z)))));
        dirs.set([f(x * inv), f(y * inv), f(z * inv)], 3 * k);
      }
    this.aimTiles = {tx, ty, hasPoint: any, point, offsets, dirs, dots: new Float32Array(list.length),
                     nearest: new Float32Array(tiles), out: new Float32Array(4 * tiles), calm: new Uint8Array(tiles)};
    // The seam crossings, 2048 per row (RGBA32I: x, y, chart, texel x | y << 16).
    const crossingCount = relief.crossings.length / 4;
    let crossings = null;
    if (crossingCount > 0) {
      const rows = Math.ceil(crossingCount / 2048), padded = new Int32Array(4 * 2048 * rows);
      padded.set(relief.crossings);
      for (let i = 0; i < crossingCount; ++i) padded[4 * i + 3] = (padded[4 * i + 3] % W) | (Math.floor(padded[4 * i + 3] / W) << 16);
      crossings = this.texture2d(gl.RGBA32I, 2048, rows, gl.RGBA_INTEGER, gl.INT, padded);
    }
    this.reliefTextures = {
      frames: frames.map((values) => this.texture2d(gl.RGBA32F, W, H, gl.RGBA, gl.FLOAT, values)),
      probe: this.texture2d(gl.RG32UI, W, H, gl.RG_INTEGER, gl.UNSIGNED_INT, probe),
      displaced: this.texture2d(gl.RGBA32F, W, H, gl.RGBA, gl.FLOAT, displaced),
      pages: this.texture2d(gl.RG32F, pages, 1, gl.RG, gl.FLOAT, Float32Array.from(relief.pages.flat())),
      tiles: this.texture2d(gl.RG32F, tx, ty, gl.RG, gl.FLOAT, bounds),
      aim: this.texture2d(gl.RGBA32F, tx, ty, gl.RGBA, gl.FLOAT, null),
      crossings, crossingCount,
    };
    const m = relief.march;
    // Lower-bound steps for the crossings (a binary search over n needs floor(log2 n) + 1).
    this.reliefMarch = {...m, fade: m.fadeEnd > 0, crossingSteps: crossingCount > 0 ? Math.floor(Math.log2(crossingCount)) + 1 : 0,
                        pages, oneChart: crossingCount === 0 && relief.chart.every((c, i) => c === 0 || !onProxy(i))};
  }

  // The aim of every tile for a viewer at V (ReliefMarcher::aim_tiles, in float32 as the C++
  // runtime computes it): from the tile's reference point p, theta_c is the angle between the
  // direction to V and the direction u_c to each camera c of the tile (precomputed: it does not
  // depend on V); alpha = 1 within fadeStart of the nearest, 0 beyond fadeEnd; the checked
  // direction is the sum of the u_c weighted by max(0, 1 - (theta_c - nearest) / max(fadeStart,
  // 1 degree)), normalised. RGBA: (checked, alpha); alpha -1 for a tile without a point, 2 for a
  // tile whose texels all have alpha 1. Returns whether some tile's alpha is below 1; where none
  // is, the checked directions are not computed (the march does not read them).
  aimPass(viewer) {
    const f = Math.fround, m = this.reliefMarch, a = this.aimTiles, out = a.out, dots = a.dots, dirs = a.dirs;
    const clamp = (v, lo, hi) => Math.min(Math.max(v, lo), hi);
    const start = clamp(m.fadeStart, 0, 180), end = Math.max(clamp(m.fadeEnd, 0, 180), f(start + f(1e-3)));
    const width = f(Math.max(start, 1) * f(f(3.14159265) / 180)), toDegrees = f(180 / f(3.14159265));
    const span = f(end - start);
    const V0 = f(viewer[0]), V1 = f(viewer[1]), V2 = f(viewer[2]);
    const tiles = a.hasPoint.length;
    let turns = false;
    for (let t = 0; t < tiles; ++t) {
      out[4 * t] = out[4 * t + 1] = out[4 * t + 2] = 0;
      if (!a.hasPoint[t]) {
        out[4 * t + 3] = -1;
        continue;
      }
      // to_viewer = glm::normalize(V - p) = v * (1 / sqrt(v . v)).
      const x = f(V0 - a.point[3 * t]), y = f(V1 - a.point[3 * t + 1]), z = f(V2 - a.point[3 * t + 2]);
      const inv = f(1 / f(Math.sqrt(f(f(f(x * x) + f(y * y)) + f(z * z)))));
      const vx = f(x * inv), vy = f(y * inv), vz = f(z * inv);
      // The nearest camera is the one of largest cosine (acos is monotone).
      let best = -Infinity;
      for (let k = a.offsets[t]; k < a.offsets[t + 1]; ++k) {
        dots[k] = f(f(f(vx * dirs[3 * k]) + f(vy * dirs[3 * k + 1])) + f(vz * dirs[3 * k + 2]));
        best = Math.max(best, dots[k]);
      }
      if (best === -Infinity) {
        out[4 * t + 3] = 1;  // nothing to turn to
        continue;
      }
      const nearest = f(Math.acos(clamp(best, -1, 1)));
      a.nearest[t] = nearest;
      out[4 * t + 3] = clamp(f(f(end - f(nearest * toDegrees)) / span), 0, 1);
      if (out[4 * t + 3] < 1) turns = true;
    }
    if (!turns) return false;
    for (let t = 0; t < tiles; ++t) {
      if (!a.hasPoint[t] || a.offsets[t] === a.offsets[t + 1]) continue;
      let sx = 0, sy = 0, sz = 0;
      for (let k = a.offsets[t]; k < a.offsets[t + 1]; ++k) {
        const theta = f(Math.acos(clamp(dots[k], -1, 1)));
        const w = Math.max(0, f(1 - f(f(theta - a.nearest[t]) / width)));
        sx = f(sx + f(w * dirs[3 * k]));
        sy = f(sy + f(w * dirs[3 * k + 1]));
        sz = f(sz + f(w * dirs[3 * k + 2]));
      }
      const inv = f(1 / f(Math.sqrt(f(f(f(sx * sx) + f(sy * sy)) + f(sz * sz)))));
      out[4 * t] = f(sx * inv);
      out[4 * t + 1] = f(sy * inv);
      out[4 * t + 2] = f(sz * inv);
    }
    // Alpha 2 marks a tile whose texels all have alpha 1 (every tile with a point in its 3 x 3
    // neighbourhood has alpha 1, and the bilinear weights, multiples of 1/256, sum to 1 exactly):
    // the march skips the aim there.
    const {tx, ty} = a, calm = a.calm;
    for (let y = 0; y < ty; ++y)
      for (let x = 0; x < tx; ++x) {
        let all = out[4 * (y * tx + x) + 3] === 1;
        for (let dy = -1; dy <= 1 && all; ++dy)
          for (let dx = -1; dx <= 1 && all; ++dx) {
            const u = x + dx, v = y + dy;
            if (u >= 0 && v >= 0 && u < tx && v < ty) all = out[4 * (v * tx + u) + 3] === 1 || out[4 * (v * tx + u) + 3] === -1;
          }
        calm[y * tx + x] = all;
      }
    for (let t = 0; t < tx * ty; ++t) if (calm[t]) out[4 * t + 3] = 2;
    const gl = this.gl;
    gl.activeTexture(gl.TEXTURE12);  // the aim's unit in the blend pass
    gl.bindTexture(gl.TEXTURE_2D, this.reliefTextures.aim);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, a.tx, a.ty, gl.RGBA, gl.FLOAT, out);
    return true;
  }

  // With relief, two programs: the march with the aim, and without it for views where every
  // tile's alpha is 1 (the aim changes nothing there; under SwiftShader, which runs every branch
  // of a shader, code that a branch would skip still costs).
  blendProgram(options, aim = true) {
    const relief = this.reliefOn(options);
    const base = `${options.k}/${options.mode}/${options.weights}${relief ? '/relief' : ''}`;
    for (const withAim of relief && this.reliefMarch.fade ? [true, false] : [false]) {
      const key = `${base}${withAim ? '/aim' : ''}`;
      if (this.programs.has(key)) continue;
      const p = this.program(kFullScreenVertex, blendFragment({
        k: options.k, mode: options.mode, ulr: options.weights === 'ulr', half: this.data.encoding === 'half',
        uniformCameras: this.uniformCameras, cameraCount: this.data.cameras.length, rowsPerPage: this.data.rowsPerPage,
        relief: relief ? {...this.reliefMarch, fade: withAim} : null,
      }), `blend pass (${key})`);
      this.programs.set(key, p);
      this.blendPass(p, this.data.cameras[0].center, options, 1, 1, this.warmUp);  // a driver may compile it here
    }
    return this.programs.get(`${base}${relief && this.reliefMarch.fade && aim ? '/aim' : ''}`);
  }

  // Whether `options` march the relief: the asset has heights and options.relief is not false.
  reliefOn(options) {
    return Boolean(this.reliefMarch) && options.relief !== false;
  }

  // What a view blended with `options` depends on besides the viewer.
  optionsKey(options) {
    return `${options.mode}/${options.weights}/${options.k}/${options.fdiWidth}/${options.eps ?? ''}/${this.reliefOn(options)}`;
  }

  // Whether `view` holds the blend for a viewer at `viewer` with `options` (the blend depends on
  // the viewer's position only: EXTENSION.md "Playing it").
  holds(view, viewer, options) {
    return view.viewer !== null && view.key === this.optionsKey(options) && view.viewer.every((v, i) => v === viewer[i]);
  }

  // Blends the view for a viewer at `viewer` ([x, y, z], the asset's world frame) with `options`
  // {mode, weights, k (1..8), fdiWidth, eps, relief (default true)} into `view` (a createView()
  // target; default: the blender's own). Returns the milliseconds it took; with `wait` (default)
  // the GPU work too (the relief march included): a one-texel read-back waits for it. Without
  // `wait` nothing stalls the pipeline, and the time is the CPU's alone.
  blend(viewer, options, view = this.defaultView, {wait = true} = {}) {
    const gl = this.gl;
    const {width: W, height: H} = this.data.atlas;
    neutralState(gl);
    this.blendProgram(options);  // compiled outside the timing
    const t0 = performance.now();
    const aim = this.reliefOn(options) && this.reliefMarch.fade && this.aimPass(viewer);
    const p = this.blendProgram(options, aim);
    if (this.hasGutter) {
      this.blendPass(p, viewer, options, W, H, this.scratch);
      this.gutterPass(view);
    } else {
      this.blendPass(p, viewer, options, W, H, view);  // nothing to copy
    }
    if (wait) {
      const one = new Float32Array(4);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.FLOAT, one);  // waits for the passes
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    view.viewer = viewer.slice();
    view.key = this.optionsKey(options);
    return performance.now() - t0;
  }

  // The blend pass into `target` (a view target) over its first columns × rows texels.
  blendPass(p, viewer, options, columns, rows, target) {
    const gl = this.gl;
    gl.bindVertexArray(this.emptyVao);
    gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
    gl.viewport(0, 0, columns, rows);
    gl.useProgram(p.program);
    const set = (location, call) => {
      if (location) call(location);
    };
    const bind = (unit, target, texture, name) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(target, texture);
      if (p.uniforms[name]) gl.uniform1i(p.uniforms[name], unit);
    };
    bind(0, gl.TEXTURE_2D, this.texels, 'u_texels');
    bind(1, gl.TEXTURE_2D, this.positions, 'u_positions');
    bind(2, gl.TEXTURE_2D, this.fallback, 'u_fallback');
    bind(3, gl.TEXTURE_2D_ARRAY, this.sampleCameras, 'u_sampleCameras');
    bind(4, gl.TEXTURE_2D_ARRAY, this.samples, 'u_samples');
    if (this.reliefOn(options)) this.bindRelief(p, bind, set);
    const f = Math.fround, v = viewer.map(f);
    for (let i = 0; i < this.data.cameras.length; ++i) {
      const e = [0, 1, 2].map((c) => f(this.centres[4 * i + c] - v[c]));
      this.fromViewer.set([...e, f(f(f(e[0] * e[0]) + f(e[1] * e[1])) + f(e[2] * e[2]))], 4 * i);
    }
    if (this.uniformCameras) {
      set(p.uniforms.u_centres, (l) => gl.uniform4fv(l, this.centres));
      set(p.uniforms.u_fromViewer, (l) => gl.uniform4fv(l, this.fromViewer));
    } else {
      bind(6, gl.TEXTURE_2D, this.centreTexture, 'u_centreTexture');
      gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, this.centreRows, 256, this.centreRows, gl.RGBA, gl.FLOAT, this.fromViewer);
      set(p.uniforms.u_centreRows, (l) => gl.uniform1i(l, this.centreRows));
    }
    set(p.uniforms.u_lut, (l) => gl.uniform4fv(l, this.lut));
    gl.uniform3f(p.uniforms.u_viewer, v[0], v[1], v[2]);
    const eps = options.eps ?? 1e-4;
    set(p.uniforms.u_eps, (l) => gl.uniform1f(l, Math.max(eps, 1e-20)));
    const width = options.fdiWidth;
    set(p.uniforms.u_width, (l) => gl.uniform1f(l, width));
    set(p.uniforms.u_invTwoWidth, (l) => gl.uniform1f(l, width > 0 ? f(1 / f(2 * f(width))) : 0));
    set(p.uniforms.u_rowsPerPage, (l) => gl.uniform1i(l, this.data.rowsPerPage));
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
  }

  // The relief march's textures and uniforms for the blend pass `p`.
  bindRelief(p, bind, set) {
    const gl = this.gl, t = this.reliefTextures;
    bind(5, gl.TEXTURE_2D, t.probe, 'u_probe');
    t.frames.forEach((frame, i) => bind(7 + i, gl.TEXTURE_2D, frame, `u_frame${i}`));
    bind(10, gl.TEXTURE_2D, t.tiles, 'u_tiles');
    if (this.reliefMarch.pages > 1) bind(11, gl.TEXTURE_2D, t.pages, 'u_pages');
    else set(p.uniforms.u_page, (l) => gl.uniform2f(l, ...this.data.relief.pages[0]));
    bind(12, gl.TEXTURE_2D, t.aim, 'u_aim');
    if (t.crossings) {
      bind(13, gl.TEXTURE_2D, t.crossings, 'u_crossings');
      set(p.uniforms.u_crossingCount, (l) => gl.uniform1i(l, t.crossingCount));
    }
    bind(14, gl.TEXTURE_2D, t.displaced, 'u_displaced');
    set(p.uniforms.u_minCos, (l) => gl.uniform1f(l, this.reliefMarch.minCos));
    set(p.uniforms.u_pageHeight, (l) => gl.uniform1f(l, this.data.atlas.height / this.data.atlas.pages));
  }

  // The gutter pass: the scratch target -> `view`, gutter texels from their sources.
  gutterPass(view) {
    const gl = this.gl;
    const {width: W, height: H} = this.data.atlas;
    gl.bindVertexArray(this.emptyVao);
    gl.viewport(0, 0, W, H);
    gl.bindFramebuffer(gl.FRAMEBUFFER, view.fbo);
    gl.useProgram(this.gutter.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.texels);
    gl.uniform1i(this.gutter.uniforms.u_texels, 0);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.scratch.texture);
    gl.uniform1i(this.gutter.uniforms.u_blend, 1);
    gl.uniform1i(this.gutter.uniforms.u_atlasWidth, W);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
  }

  // A view's blended texture (after the gutter pass): RGBA float32, atlas row 0 first.
  readBlend(view = this.defaultView) {
    const gl = this.gl;
    const {width: W, height: H} = this.data.atlas;
    const out = new Float32Array(4 * W * H);
    neutralState(gl);
    gl.bindFramebuffer(gl.FRAMEBUFFER, view.fbo);
    gl.readPixels(0, 0, W, H, gl.RGBA, gl.FLOAT, out);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    return out;
  }
}
