// Drawing a volume asset (EXTENSION.md "Drawing a volume asset"): its blended view holds one
// texel per voxel of a sparse grid (record r at texel (r mod 2048, r / 2048)), and a drawn
// surface reads it through the grid, not through uvs. This module puts the grid's index on the
// GPU and gives the lookup in GLSL (kVolumeSampling), the rule of runtime/rasterizer.cpp's
// VolumeSampler::sample_grid: trilinear over the 8 voxels around the point that the grid holds,
// the nearest of them classifying the pixel, and off the band of voxels the nearest one within
// `reach` that shows a colour. The player's display (display.js) and the three.js plugin's
// material both draw with it.
//
// The index, from the brick table (mtex_gltf.js readVolume):
//   brick map  an R32I 3D texture over the bricks' bounding box: per brick, its slot (its index in
//              the table), -1 where the grid has no brick;
//   records    an R32I 3D texture of 8 x 8 x 8 texels per slot, the slots laid out in a 3D grid of
//              bricks (slotsX per row, slotsY rows per layer): per voxel its record, -1 where the
//              brick holds none.

// The most cells the brick map may have: a dense map of a sparse grid, 4 bytes a cell (256 MiB).
export const kMaxBrickMapCells = 2 ** 26;
// The most bricks the record texture may hold: 512 cells (2 KiB) each, 256 MiB.
export const kMaxRecordBricks = 2 ** 17;

// The index as plain arrays, for `max3d` (the GPU's MAX_3D_TEXTURE_SIZE): {brickMin, brickDims,
// map (Int32Array, x fastest), slots: [slotsX, slotsY, slotsZ], recordSize: [w, h, d],
// records (Int32Array, x fastest)}. Throws an Error saying why where the GPU cannot hold it.
export function volumeLayout(volume, max3d) {
  const {brickCount: n, coords, first, occupancy} = volume;
  if (n > kMaxRecordBricks)
    throw new Error(`The volume has ${n} bricks, more than the ${kMaxRecordBricks} this player's record texture holds (2 KiB each): it cannot show it.`);
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; ++i)
    for (let c = 0; c < 3; ++c) {
      lo[c] = Math.min(lo[c], coords[3 * i + c]);
      hi[c] = Math.max(hi[c], coords[3 * i + c]);
    }
  const dims = [0, 1, 2].map((c) => hi[c] - lo[c] + 1);
  if (dims.some((d) => d > max3d))
    throw new Error(`The volume's bricks span ${dims.join('×')} bricks, more than this GPU's maximum 3D texture size (${max3d}) on a side: this player cannot show it.`);
  if (dims[0] * dims[1] * dims[2] > kMaxBrickMapCells)
    throw new Error(`The volume's bricks span ${dims.join('×')} bricks, more than the ${kMaxBrickMapCells} cells this player's brick map holds: it cannot show it.`);
  const map = new Int32Array(dims[0] * dims[1] * dims[2]).fill(-1);
  for (let i = 0; i < n; ++i)
    map[(coords[3 * i] - lo[0]) + dims[0] * ((coords[3 * i + 1] - lo[1]) + dims[1] * (coords[3 * i + 2] - lo[2]))] = i;
  const side = Math.floor(max3d / 8);
  const slotsX = Math.min(n, side), slotsY = Math.min(Math.ceil(n / slotsX), side), slotsZ = Math.ceil(n / (slotsX * slotsY));
  if (slotsZ > side)
    throw new Error(`The volume has ${n} bricks, more than this GPU's 3D textures hold (${side ** 3} bricks of 8×8×8): this player cannot show it.`);
  const size = [8 * slotsX, 8 * slotsY, 8 * slotsZ], records = new Int32Array(size[0] * size[1] * size[2]).fill(-1);
  for (let i = 0; i < n; ++i) {
    const sx = 8 * (i % slotsX), sy = 8 * (Math.floor(i / slotsX) % slotsY), sz = 8 * Math.floor(i / (slotsX * slotsY));
    // The brick's voxels are its records in the order of their set bits: word c, then bit a + 8b.
    let record = first[i];
    for (let c = 0; c < 8; ++c)
      for (let bit = 0; bit < 64; ++bit) {
        if (!((occupancy[16 * i + 2 * c + (bit >> 5)] >>> (bit & 31)) & 1)) continue;
        records[(sx + (bit & 7)) + size[0] * ((sy + (bit >> 3)) + size[1] * (sz + c))] = record++;
      }
  }
  return {brickMin: lo, brickDims: dims, map, slots: [slotsX, slotsY, slotsZ], recordSize: size, records};
}

// The record of voxel v ([i, j, k]) in a volumeLayout, or -1: what the GLSL's
// machtexVolumeRecord reads (for tests and CPU lookups).
export function layoutRecord(layout, v) {
  const {brickMin, brickDims: d, map, slots, recordSize: size, records} = layout;
  const b = [0, 1, 2].map((c) => Math.floor(v[c] / 8) - brickMin[c]);
  if (b.some((x, c) => x < 0 || x >= d[c])) return -1;
  const slot = map[b[0] + d[0] * (b[1] + d[1] * b[2])];
  if (slot < 0) return -1;
  const s = [slot % slots[0], Math.floor(slot / slots[0]) % slots[1], Math.floor(slot / (slots[0] * slots[1]))];
  const t = [0, 1, 2].map((c) => 8 * s[c] + (v[c] - 8 * Math.floor(v[c] / 8)));
  return records[t[0] + size[0] * (t[1] + size[1] * t[2])];
}

// GLSL ES 3.00: the uniforms VolumeLookup.bind() sets, and machtexSampleVolume(view, p, unseen):
// the view texture (a Blender view target, one texel per record, alpha = state: 0 none, 1 seen,
// 2 a hole showing the fallback blend) at world point p (the asset's frame), linear rgb; alpha 1
// where the voxel that classifies p is seen, 0.5 elsewhere (the player's coverage), as
// machtexSampleView's. Needs display.js's kViewSampling before it (machtexTexelValue).
export const kVolumeSampling = `
uniform highp isampler3D u_volumeBricks;   // brick -> slot over the bounding box, -1 none
uniform highp isampler3D u_volumeRecords;  // 8 x 8 x 8 records per slot, -1 none
uniform vec3 u_volumeOrigin;     // world position of voxel (0, 0, 0)'s corner
uniform float u_volumeVoxelSize; // metres
uniform float u_volumeReach;     // voxel sizes
uniform ivec3 u_volumeVoxelMin;  // the bounding box's first voxel (8 x its first brick)
uniform ivec3 u_volumeVoxelDims; // its size in voxels (8 x bricks)
uniform ivec2 u_volumeSlots;     // slots per row, rows per layer of u_volumeRecords

// The record of voxel v, -1 where the grid has none (VoxelIndex::find).
int machtexVolumeRecord(ivec3 v) {
  ivec3 l = v - u_volumeVoxelMin;
  if (any(lessThan(l, ivec3(0))) || any(greaterThanEqual(l, u_volumeVoxelDims))) return -1;
  int slot = texelFetch(u_volumeBricks, l >> 3, 0).r;
  if (slot < 0) return -1;
  ivec3 s = ivec3(slot % u_volumeSlots.x, (slot / u_volumeSlots.x) % u_volumeSlots.y, slot / (u_volumeSlots.x * u_volumeSlots.y));
  return texelFetch(u_volumeRecords, 8 * s + (l & 7), 0).r;
}

vec4 machtexVolumeTexel(sampler2D view, int record) {
  int w = textureSize(view, 0).x;
  return texelFetch(view, ivec2(record % w, record / w), 0);
}

// Grid point g (voxel units) clamped to a box around the grid's that keeps every voxel the lookup
// can reach inside it (and ints in range): outside that box nothing is found either way.
vec3 machtexVolumeGrid(vec3 p) {
  vec3 g = (p - u_volumeOrigin) / u_volumeVoxelSize;
  float margin = ceil(u_volumeReach) + 4.0;
  return clamp(g, vec3(u_volumeVoxelMin) - margin, vec3(u_volumeVoxelMin + u_volumeVoxelDims) + margin);
}

// Off the band: the nearest voxel within reach of g that shows a colour, the lower record on a tie
// (VolumeSampler::nearest_shown); its texel, or alpha -1 where none.
vec4 machtexVolumeNearestShown(sampler2D view, vec3 g) {
  int span = int(ceil(u_volumeReach));
  vec3 holderF = floor(g), f = g - holderF;
  ivec3 holder = ivec3(holderF);
  float bestD2 = u_volumeReach * u_volumeReach;
  int best = -1;
  vec4 bestTexel = vec4(0.0, 0.0, 0.0, -1.0);
  for (int dz = -span; dz <= span; ++dz)
    for (int dy = -span; dy <= span; ++dy)
      for (int dx = -span; dx <= span; ++dx) {
        vec3 d = vec3(dx, dy, dz) + 0.5 - f;  // the voxel's centre (i + 0.5) - g
        float d2 = dot(d, d);
        if (d2 > bestD2) continue;
        int r = machtexVolumeRecord(holder + ivec3(dx, dy, dz));
        if (r < 0) continue;
        vec4 t = machtexVolumeTexel(view, r);
        if (t.a == 0.0) continue;
        if (d2 < bestD2 || best < 0 || r < best) {
          best = r;
          bestD2 = d2;
          bestTexel = t;
        }
      }
  return bestTexel;
}

vec4 machtexSampleVolume(sampler2D view, vec3 p, vec3 unseen) {
  vec3 g = machtexVolumeGrid(p);
  vec3 c = g - 0.5;  // trilinear between voxel centres
  vec3 f0 = floor(c), a = c - f0;
  ivec3 i0 = ivec3(f0);
  // The holder (the voxel whose centre is nearest: floor(g)) classifies when the grid has it,
  // else the nearest of the 8 that it has, the first in the order dx + 2dy + 4dz on ties.
  int holder = int(a.x >= 0.5) + 2 * int(a.y >= 0.5) + 4 * int(a.z >= 0.5);
  vec4 holderTexel = vec4(0.0, 0.0, 0.0, -1.0), nearTexel = holderTexel;
  float nearD2 = 0.0;
  vec3 sum = vec3(0.0);
  float weight = 0.0;
  for (int k = 0; k < 8; ++k) {
    ivec3 d = ivec3(k & 1, (k >> 1) & 1, k >> 2);
    int r = machtexVolumeRecord(i0 + d);
    if (r < 0) continue;
    vec4 t = machtexVolumeTexel(view, r);
    vec3 e = vec3(d) - a;  // the voxel's centre (i0 + d + 0.5) - g
    float d2 = dot(e, e);
    if (k == holder) holderTexel = t;
    if (nearTexel.a < 0.0 || d2 < nearD2) {
      nearTexel = t;
      nearD2 = d2;
    }
    if (t.a == 0.0) continue;
    float w = (d.x == 1 ? a.x : 1.0 - a.x) * (d.y == 1 ? a.y : 1.0 - a.y) * (d.z == 1 ? a.z : 1.0 - a.z);
    sum += w * t.rgb;
    weight += w;
  }
  vec4 nearest = holderTexel.a >= 0.0 ? holderTexel : nearTexel;
  if (nearest.a >= 0.0) {
    vec3 colour = weight > 0.0 ? sum * (1.0 / weight) : machtexTexelValue(nearest, unseen);
    return vec4(colour, nearest.a == 1.0 ? 1.0 : 0.5);
  }
  vec4 shown = u_volumeReach > 0.0 ? machtexVolumeNearestShown(view, g) : vec4(0.0, 0.0, 0.0, -1.0);
  if (shown.a >= 0.0) return vec4(machtexTexelValue(shown, unseen), shown.a == 1.0 ? 1.0 : 0.5);
  return vec4(unseen, 0.5);
}
`;

function texture3d(gl, w, h, d, values) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_3D, t);
  for (const key of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_3D, key, gl.NEAREST);
  for (const key of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R]) gl.texParameteri(gl.TEXTURE_3D, key, gl.CLAMP_TO_EDGE);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
  gl.texImage3D(gl.TEXTURE_3D, 0, gl.R32I, w, h, d, 0, gl.RED_INTEGER, gl.INT, values);
  gl.bindTexture(gl.TEXTURE_3D, null);
  return t;
}

// kVolumeSampling's uniforms but its two textures, as plain values (numbers and arrays) for
// `volume` (readMachtexGltf's) and its volumeLayout: what VolumeLookup.bind sets, and what the
// three.js plugin hands three.js.
export function volumeUniformValues(volume, layout) {
  return {
    u_volumeOrigin: volume.origin,
    u_volumeVoxelSize: volume.voxelSize,
    u_volumeReach: volume.reach,
    u_volumeVoxelMin: layout.brickMin.map((b) => 8 * b),
    u_volumeVoxelDims: layout.brickDims.map((d) => 8 * d),
    u_volumeSlots: layout.slots.slice(0, 2),
  };
}

// The grid's index on the GPU (the brick map and the records, volumeLayout), for any program
// that includes kVolumeSampling. `volume`: readMachtexGltf's `volume`. Throws an Error whose
// message says why where the GPU cannot hold it. dispose() frees its textures.
export class VolumeLookup {
  constructor(gl, volume) {
    this.gl = gl;
    const layout = volumeLayout(volume, gl.getParameter(gl.MAX_3D_TEXTURE_SIZE));
    this.values = volumeUniformValues(volume, layout);
    this.bricks = texture3d(gl, ...layout.brickDims, layout.map);
    this.records = texture3d(gl, ...layout.recordSize, layout.records);
  }

  // Sets kVolumeSampling's uniforms of `program` ({uniforms}: blend.js createProgram's, or a
  // map of WebGLUniformLocation by name) and binds the two textures to units `unit` and unit + 1.
  // The program must be in use.
  bind(uniforms, unit) {
    const gl = this.gl, v = this.values;
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_3D, this.bricks);
    gl.uniform1i(uniforms.u_volumeBricks, unit);
    gl.activeTexture(gl.TEXTURE0 + unit + 1);
    gl.bindTexture(gl.TEXTURE_3D, this.records);
    gl.uniform1i(uniforms.u_volumeRecords, unit + 1);
    gl.uniform3fv(uniforms.u_volumeOrigin, v.u_volumeOrigin);
    gl.uniform1f(uniforms.u_volumeVoxelSize, v.u_volumeVoxelSize);
    gl.uniform1f(uniforms.u_volumeReach, v.u_volumeReach);
    gl.uniform3iv(uniforms.u_volumeVoxelMin, v.u_volumeVoxelMin);
    gl.uniform3iv(uniforms.u_volumeVoxelDims, v.u_volumeVoxelDims);
    gl.uniform2iv(uniforms.u_volumeSlots, v.u_volumeSlots);
  }

  dispose() {
    this.gl.deleteTexture(this.bricks);
    this.gl.deleteTexture(this.records);
    this.bricks = this.records = null;
  }
}
