// A synthetic volume asset's GLB (EXTENSION.md "Volume assets") made from an atlas asset's GLB,
// for the loader's and the volume lookup's tests: every valid texel goes into the voxel its
// position falls in (the grid's origin half a voxel before the texels' lowest position, so that
// on a plane of voxelSize = texelSize the texel centres are voxel centres), one record per voxel
// (the texel of the lowest index wins), in the record order of runtime/voxel_index.h, with its
// samples, position and fallback colour; the mesh gets COLOR_0 (the fallback at each vertex's
// nearest texel, linear) instead of TEXCOORD_0, and the brick table is the last image.
//
//   volumeGlb(atlasGlbBytes, {voxelSize}) -> Buffer (a GLB)

import {loadMachtexGlb} from '../mtex_gltf.js';
import {srgb8ToLinearTable} from '../blend.js';
import {encodePng, readGlb, writeGlb} from '../../../tests/fuzz/js/glb_io.mjs';

// voxel_record_less: by brick (z, y, x), then within the brick by z, y, x.
function recordLess(a, b) {
  for (const c of [2, 1, 0]) if ((a[c] >> 3) !== (b[c] >> 3)) return (a[c] >> 3) - (b[c] >> 3);
  for (const c of [2, 1, 0]) if ((a[c] & 7) !== (b[c] & 7)) return (a[c] & 7) - (b[c] & 7);
  return 0;
}

// The 80-byte rows of build_voxel_bricks for voxels in record order.
export function brickTable(voxels) {
  const rows = [];
  voxels.forEach((v, r) => {
    const b = v.map((x) => x >> 3), last = rows[rows.length - 1];
    if (!last || last.b.some((x, c) => x !== b[c])) rows.push({b, first: r, words: new Uint32Array(16)});
    const row = rows[rows.length - 1], bit = (v[0] & 7) + 8 * (v[1] & 7);
    row.words[2 * (v[2] & 7) + (bit >> 5)] |= 1 << (bit & 31);
  });
  const bytes = Buffer.alloc(80 * rows.length);
  rows.forEach((row, i) => {
    row.b.forEach((x, c) => bytes.writeInt32LE(x, 80 * i + 4 * c));
    bytes.writeUInt32LE(row.first, 80 * i + 12);
    row.words.forEach((w, k) => bytes.writeUInt32LE(w >>> 0, 80 * i + 16 + 4 * k));
  });
  return {bytes, count: rows.length};
}

// The records: [{voxel, texel}] in record order, one per voxel.
function records(data, origin, voxelSize) {
  const byVoxel = new Map();
  const {width: W, height: H} = data.atlas;
  for (let i = 0; i < W * H; ++i) {
    const kind = data.texels[4 * i];
    if (kind !== 1 && kind !== 2) continue;
    const v = [0, 1, 2].map((c) => Math.floor((data.positions[4 * i + c] - origin[c]) / voxelSize));
    const key = v.join(',');
    if (!byVoxel.has(key)) byVoxel.set(key, {voxel: v, texel: i});
  }
  return [...byVoxel.values()].sort((a, b) => recordLess(a.voxel, b.voxel));
}

// The per-record images: texel table, positions (voxel centres), samples in the new CSR order,
// the fallback blend (sRGB RGBA8).
function recordImages(data, recs, origin, voxelSize) {
  const n = recs.length, rows = Math.max(1, Math.ceil(n / 2048)), total = 2048 * rows;
  const texels = new Uint16Array(4 * total), positions = Buffer.alloc(4 * 3 * total), fallback = new Uint8Array(4 * total);
  const cams = [], tn = [], tm = [];
  const fb = data.fallback;
  recs.forEach(({voxel, texel}, r) => {
    const kind = data.texels[4 * texel], first = data.texels[4 * texel + 1] + 65536 * data.texels[4 * texel + 2];
    const count = kind === 1 ? data.texels[4 * texel + 3] : 0;
    texels.set([kind, cams.length & 0xffff, cams.length >>> 16, count], 4 * r);
    for (let s = first; s < first + count; ++s) {
      const page = Math.floor(s / (2048 * data.rowsPerPage)), j = s % (2048 * data.rowsPerPage);
      cams.push(data.sampleCameras[page][j]);
      tn.push(...data.sampleTn[page].subarray(4 * j, 4 * j + 4));
      tm.push(...data.sampleTm[page].subarray(3 * j, 3 * j + 3));
    }
    for (let c = 0; c < 3; ++c) positions.writeFloatLE(origin[c] + (voxel[c] + 0.5) * voxelSize, 4 * (c * total + r));
    for (let c = 0; c < 3; ++c) fallback[4 * r + c] = fb.data[fb.channels * texel + c];
    fallback[4 * r + 3] = 255;
  });
  return {texels, positions, fallback, cams, tn, tm, rows, total};
}

export async function volumeGlb(atlasBytes, {voxelSize} = {}) {
  const buffer = atlasBytes.buffer.slice(atlasBytes.byteOffset, atlasBytes.byteOffset + atlasBytes.byteLength);
  const data = await loadMachtexGlb(buffer, 'atlas.glb');
  const {json, views} = readGlb(atlasBytes);
  const ext = json.extensions.MACHTEX_view_dependent;
  const size = Math.fround(voxelSize || ext.atlas.texelSize);
  const origin = [0, 1, 2].map((c) => {
    let lo = Infinity;
    for (let i = 0; i < data.texels.length / 4; ++i) if (data.texels[4 * i] === 1 || data.texels[4 * i] === 2) lo = Math.min(lo, data.positions[4 * i + c]);
    return Math.fround(lo - size / 2);
  });
  const recs = records(data, origin, size);
  const img = recordImages(data, recs, origin, size);
  const half = data.encoding === 'half', sampleRows = Math.max(1, Math.ceil(img.cams.length / 2048));
  const pad = (list, per, rowsTotal) => {
    const out = new (half && per !== 1 ? Uint16Array : per === 1 ? Uint16Array : Uint8Array)(per * 2048 * rowsTotal);
    out.set(list);
    return out;
  };
  const bricks = brickTable(recs.map((r) => r.voxel));
  // The mesh: COLOR_0 from the fallback at each vertex's nearest texel.
  const {positions: P, uvs} = data.mesh, W = data.atlas.width, H = data.atlas.height, lut = srgb8ToLinearTable();
  const colours = new Float32Array(P.length);
  for (let v = 0; v < P.length / 3; ++v) {
    const x = Math.min(W - 1, Math.floor(uvs[2 * v] * W)), y = Math.min(H - 1, Math.floor(uvs[2 * v + 1] * H));
    for (let c = 0; c < 3; ++c) colours[3 * v + c] = lut[data.fallback.data[data.fallback.channels * (y * W + x) + c]];
  }
  const prim = json.meshes[0].primitives[0];
  json.accessors[prim.attributes.TEXCOORD_0] = {bufferView: 1, componentType: 5126, count: P.length / 3, type: 'VEC3'};
  prim.attributes = {POSITION: prim.attributes.POSITION, COLOR_0: prim.attributes.TEXCOORD_0};
  views[1] = Buffer.from(colours.buffer);
  delete json.materials[0].pbrMetallicRoughness.baseColorTexture;
  json.images[0].name = 'fallback';
  const imageView = (i) => json.images[i].bufferView;
  views[imageView(0)] = encodePng({width: 2048, height: img.rows, channels: 4, bitDepth: 8, data: img.fallback});
  views[imageView(ext.images.texels)] = encodePng({width: 2048, height: img.rows, channels: 4, bitDepth: 16, data: img.texels});
  views[imageView(ext.images.positions)] = encodePng({width: 2048, height: 3 * img.rows, channels: 4, bitDepth: 8, data: img.positions});
  const [camIndex, tnIndex, tmIndex] = ['sampleCameras', 'sampleTn', 'sampleTm'].map((k) => [ext.images[k]].flat()[0]);
  views[imageView(camIndex)] = encodePng({width: 2048, height: sampleRows, channels: 1, bitDepth: 16, data: pad(img.cams, 1, sampleRows)});
  views[imageView(tnIndex)] = encodePng({width: 2048, height: sampleRows, channels: 4, bitDepth: half ? 16 : 8, data: pad(img.tn, 4, sampleRows)});
  views[imageView(tmIndex)] = encodePng({width: 2048, height: sampleRows, channels: 3, bitDepth: half ? 16 : 8, data: pad(img.tm, 3, sampleRows)});
  views.push(encodePng({width: 20, height: bricks.count, channels: 4, bitDepth: 8, data: bricks.bytes}));
  json.bufferViews.push({buffer: 0});
  json.images.push({name: 'bricks', mimeType: 'image/png', bufferView: views.length - 1});
  Object.assign(ext, {
    atlas: {width: 2048, height: img.rows, pages: 1, texelSize: size}, texelCount: recs.length, sampleCount: img.cams.length,
    images: {...ext.images, sampleCameras: [camIndex], sampleTn: [tnIndex], sampleTm: [tmIndex]},
    fallback: {...ext.fallback, image: 0},
    volume: {origin, voxelSize: size, bricks: json.images.length - 1, brickCount: bricks.count, reach: 2},
  });
  return writeGlb(json, views);
}
