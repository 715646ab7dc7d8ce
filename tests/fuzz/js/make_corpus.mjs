// Writes the seeds of the GLB loader's fuzz harness (glb_fuzz.mjs) into a folder: small GLBs with
// the extension MACHTEX_view_dependent (runtime/web/EXTENSION.md) that runtime/web/mtex_gltf.js
// loads, each a few KB, built here from the format's description so that every part of the
// loader has a seed that reaches it:
//   srgb8.glb     an 8x6 atlas with empty, seen, hole and gutter texels, 3 cameras, srgb8 samples
//   half.glb      the same in the half encoding
//   pages.glb     16 cameras over a 16x12 atlas, 2 sample pages of one row each (rowsPerPage 1)
//   holes.glb     no samples: every texel a hole, one empty sample page (as `machtex export` writes it)
//   relief.glb    an 8x8 atlas of 2 pages with a relief field
//   crossings.glb the same in two charts with seam crossings (crossesSeams)
// With --machtex BIN it also writes export_srgb8.glb and export_half.glb, `machtex export` of a
// tiny bake (the built-in flat scene, 3 photos of 64x48, 1 m texels: a 12x8 atlas), and
// export_volume.glb, the same scene baked as a volume asset (117 voxels in 4 bricks), so that the
// corpus holds the real writer's output too. The files are the same byte for byte on every run.
//
//   node tests/fuzz/js/make_corpus.mjs tests/fuzz/corpus/glb [--machtex build/bake/machtex]

import {execFileSync} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {encodePng, writeGlb} from './glb_io.mjs';

const kSamplesPerRow = 2048;

// float32 -> the bits of the nearest binary16 (no NaN needed here).
function halfBits(v) {
  const f = new Float32Array([v]), u = new Uint32Array(f.buffer)[0];
  const sign = (u >>> 16) & 0x8000, exp = ((u >>> 23) & 0xff) - 127 + 15, mant = u & 0x7fffff;
  if (exp <= 0) return sign;
  if (exp >= 31) return sign | 0x7c00;
  return sign | (exp << 10) | Math.round(mant / 8192);
}

// Float32 planes as the bytes of an RGBA 8-bit image `width` wide (EXTENSION.md "positions").
function floatPlanes(width, rows, values) {
  const bytes = new Uint8Array(values.buffer.slice(values.byteOffset, values.byteOffset + values.byteLength));
  return {width, height: rows, channels: 4, bitDepth: 8, data: bytes};
}

// A camera at `center` looking along +z (R = identity rotated about y by `yaw` radians).
function camera(name, center, yaw) {
  const round = (v) => Math.round(v * 1e6) / 1e6 + 0;  // short numbers in the JSON (+ 0: no -0)
  const c = round(Math.cos(yaw)), s = round(Math.sin(yaw));
  const R = [c, 0, -s, 0, 1, 0, s, 0, c];
  const t = [0, 1, 2].map((i) => round(-(R[3 * i] * center[0] + R[3 * i + 1] * center[1] + R[3 * i + 2] * center[2])));
  return {name, width: 64, height: 48, K: [50, 50, 32, 24, 0], R, t, center, distortion: [0, 0, 0, 0, 0, 0, 0, 0]};
}

// The asset: W x H atlas (`pages` pages), the texel kinds of kind(x, y), the cameras texel (x, y)
// has samples of, and the options of the variant.
function build({W, H, pages = 1, cameraCount, kind, seenBy, encoding = 'srgb8', rowsPerPage = 4096,
                relief = null, charts = null}) {
  const texelTotal = W * H, table = new Uint16Array(4 * texelTotal);
  const cameras = Array.from({length: cameraCount}, (_, c) => camera(`photo_${String(c).padStart(2, '0')}`,
    [Math.round(-2000 + 4000 * c / Math.max(1, cameraCount - 1)) / 1000, 0.5, -6], 0.1 * (c - cameraCount / 2)));
  const samples = [];
  let texelCount = 0;
  for (let y = 0; y < H; ++y)
    for (let x = 0; x < W; ++x) {
      const i = y * W + x, k = kind(x, y);
      table[4 * i] = k;
      if (k === 1) {
        const list = seenBy(x, y);
        table[4 * i + 1] = samples.length & 0xffff;
        table[4 * i + 2] = samples.length >>> 16;
        table[4 * i + 3] = list.length;
        for (const c of list) samples.push({c, x, y});
      }
      if (k === 3) {  // a gutter texel repeats its neighbour inside the chart
        const source = y * W + (x === 0 ? 1 : W - 2);
        table[4 * i + 1] = source & 0xffff;
        table[4 * i + 2] = source >>> 16;
      }
      if (k === 1 || k === 2) ++texelCount;
    }
  // Positions on the plane z = 0, x from -2 to 2, y from -1.5 to 1.5 (per texel centre).
  const pos = new Float32Array(3 * texelTotal);
  for (let i = 0; i < texelTotal; ++i) {
    const k = table[4 * i];
    if (k !== 1 && k !== 2) continue;
    pos[i] = -2 + 4 * ((i % W) + 0.5) / W;
    pos[texelTotal + i] = -1.5 + 3 * (Math.floor(i / W) + 0.5) / H;
  }
  const fallback = {width: W, height: H, channels: 3, bitDepth: 8, data: new Uint8Array(3 * texelTotal).map((_, j) => (j * 37) & 0xff)};
  // Sample pages: camera index, t_n (and border weight), t_m with t_n + t_m in 0..255.
  const half = encoding === 'half', perPage = kSamplesPerRow * rowsPerPage;
  const pageCount = Math.max(1, Math.ceil(samples.length / perPage));
  const sampleImages = {sampleCameras: [], sampleTn: [], sampleTm: []};
  for (let p = 0; p < pageCount; ++p) {
    const first = p * perPage, n = samples.length === 0 ? 0 : Math.min(perPage, samples.length - first);
    const rows = Math.max(1, Math.ceil(n / kSamplesPerRow)), size = kSamplesPerRow * rows;
    const cams = new Uint16Array(size), tn = half ? new Uint16Array(4 * size) : new Uint8Array(4 * size);
    const tm = half ? new Uint16Array(3 * size) : new Uint8Array(3 * size);
    for (let j = 0; j < n; ++j) {
      const {c, x, y} = samples[first + j];
      cams[j] = c;
      for (let ch = 0; ch < 3; ++ch) {
        const code = (40 + 20 * c + 8 * ((x + y) % 3) + 30 * ch) % 200 + 20, delta = ((x + c + ch) % 3) - 1;
        tn[4 * j + ch] = half ? halfBits(code / 255) : code;
        tm[3 * j + ch] = half ? halfBits(delta / 255) : delta & 0xff;
      }
      tn[4 * j + 3] = half ? 65535 - 900 * c : 255 - 15 * c;
    }
    sampleImages.sampleCameras.push({width: kSamplesPerRow, height: rows, channels: 1, bitDepth: 16, data: cams});
    sampleImages.sampleTn.push({width: kSamplesPerRow, height: rows, channels: 4, bitDepth: half ? 16 : 8, data: tn});
    sampleImages.sampleTm.push({width: kSamplesPerRow, height: rows, channels: 3, bitDepth: half ? 16 : 8, data: tm});
  }
  const images = [['fallback', fallback], ['texels', {width: W, height: H, channels: 4, bitDepth: 16, data: table}],
                  ['positions', floatPlanes(W, 3 * H, pos)]];
  const ext = {version: 1, mesh: 0, node: 0, atlas: {width: W, height: H, pages, texelSize: 0.5}, encoding,
               texelCount, sampleCount: samples.length, cameras, samplesPerRow: kSamplesPerRow, rowsPerPage,
               images: {texels: 1, positions: 2, sampleCameras: [], sampleTn: [], sampleTm: []},
               fallback: {material: 0, viewer: [0, 0.5, -6]}, blend: {mode: 'fdi', weights: 'ulr', k: 2, fdiWidth: 0.3}};
  for (let p = 0; p < pageCount; ++p)
    for (const key of ['sampleCameras', 'sampleTn', 'sampleTm']) {
      ext.images[key].push(images.length);
      images.push([`${key}_${p}`, sampleImages[key][p]]);
    }
  if (relief) {
    // 11 planes: h, n, grad_x, grad_y, chart (EXTENSION.md "Relief").
    const field = new Float32Array(11 * texelTotal), chart = new Uint32Array(field.buffer, 40 * texelTotal, texelTotal);
    const bounds = Array.from({length: pages}, () => [0, 0]);
    for (let i = 0; i < texelTotal; ++i) {
      const k = table[4 * i], x = i % W, y = Math.floor(i / W);
      if (k !== 1 && k !== 2) continue;
      const h = Math.fround(0.05 * ((x * 3 + y * 5) % 7) - 0.1), page = Math.floor(y / (H / pages));
      field[i] = h;
      field[3 * texelTotal + i] = -1;  // n = (0, 0, -1): towards the cameras
      field[4 * texelTotal + i] = W / 4;  // grad_x . dp: texels per metre along x
      field[8 * texelTotal + i] = H / 3;
      chart[i] = charts ? charts(x, y) : 0;
      bounds[page] = [Math.min(bounds[page][0], h), Math.max(bounds[page][1], h)];
    }
    ext.relief = {field: images.length, range: 0.25, pages: bounds, crossesSeams: !!charts,
                  march: {maxSteps: 8, refineSteps: 4, minCos: 0.2, tileSizes: [8], fadeStart: 10, fadeEnd: 25}};
    images.push(['relief', floatPlanes(W, 11 * H, field)]);
    if (relief.crossings) {
      const rows = new Int32Array(relief.crossings.flat());
      ext.relief.crossings = {image: images.length, count: relief.crossings.length};
      images.push(['crossings', floatPlanes(4, relief.crossings.length, rows)]);
    }
  }
  const views = [
    new Uint8Array(new Float32Array([-2, -1.5, 0, 2, -1.5, 0, 2, 1.5, 0, -2, 1.5, 0]).buffer),
    new Uint8Array(new Float32Array([1 / W, 1 / H, 1 - 1 / W, 1 / H, 1 - 1 / W, 1 - 1 / H, 1 / W, 1 - 1 / H]).buffer),
    new Uint8Array(new Uint32Array([0, 1, 2, 0, 2, 3]).buffer),
    ...images.map(([, image], i) => encodePng(image, i % 2 ? -1 : 0)),
  ];
  const json = {
    asset: {version: '2.0', generator: 'tests/fuzz/js/make_corpus.mjs'},
    extensionsUsed: ['KHR_materials_unlit', 'MACHTEX_view_dependent'],
    scene: 0, scenes: [{nodes: [0]}],
    nodes: [{name: 'proxy', mesh: 0, matrix: [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1]}],
    meshes: [{name: 'proxy', primitives: [{attributes: {POSITION: 0, TEXCOORD_0: 1}, indices: 2, material: 0}]}],
    materials: [{name: 'fallback', pbrMetallicRoughness: {baseColorTexture: {index: 0}, metallicFactor: 0, roughnessFactor: 1},
                 extensions: {KHR_materials_unlit: {}}}],
    textures: [{sampler: 0, source: 0}],
    samplers: [{magFilter: 9729, minFilter: 9729, wrapS: 33071, wrapT: 33071}],
    accessors: [{bufferView: 0, componentType: 5126, count: 4, type: 'VEC3', min: [-2, -1.5, 0], max: [2, 1.5, 0]},
                {bufferView: 1, componentType: 5126, count: 4, type: 'VEC2'},
                {bufferView: 2, componentType: 5125, count: 6, type: 'SCALAR'}],
    images: images.map(([name], i) => ({name, mimeType: 'image/png', bufferView: 3 + i})),
    bufferViews: views.map((_, i) => (i === 0 || i === 1 ? {target: 34962} : i === 2 ? {target: 34963} : {})),
    extensions: {MACHTEX_view_dependent: ext},
  };
  return writeGlb(json, views);
}

// Interior texels seen, one hole, gutters at the left and right border, the corners empty.
const framed = (W, H, hole) => (x, y) => {
  if (y === 0 || y === H - 1) return 0;
  if (x === 0 || x === W - 1) return y % 2 ? 3 : 0;
  return hole(x, y) ? 2 : 1;
};
const subset = (cameraCount) => (x, y) => Array.from({length: cameraCount}, (_, c) => c).filter((c) => (x * 7 + y * 3 + c) % 4 !== 0);

export function syntheticSeeds() {
  const crossings = [[4, 2, 0, 2 * 8 + 4], [5, 3, 0, 3 * 8 + 5], [3, 1, 1, 8 + 3]];  // (x, y, chart, texel), by (chart, y, x)
  return {
    'srgb8.glb': build({W: 8, H: 6, cameraCount: 3, kind: framed(8, 6, (x, y) => x === 3 && y === 2), seenBy: subset(3)}),
    'half.glb': build({W: 8, H: 6, cameraCount: 3, kind: framed(8, 6, (x, y) => x === 3 && y === 2), seenBy: subset(3),
                       encoding: 'half'}),
    'pages.glb': build({W: 16, H: 12, cameraCount: 16, kind: framed(16, 12, () => false),
                        seenBy: () => Array.from({length: 16}, (_, c) => c), rowsPerPage: 1}),
    'holes.glb': build({W: 6, H: 4, cameraCount: 2, kind: framed(6, 4, () => true), seenBy: () => []}),
    'relief.glb': build({W: 8, H: 8, pages: 2, cameraCount: 3, kind: framed(8, 8, (x, y) => x === 5 && y === 5),
                         seenBy: subset(3), relief: {}}),
    'crossings.glb': build({W: 8, H: 8, pages: 2, cameraCount: 3, kind: framed(8, 8, (x, y) => x === 5 && y === 5),
                            seenBy: subset(3), relief: {crossings}, charts: (x) => (x < 4 ? 0 : 1)}),
  };
}

// `machtex export` of a tiny bake of the built-in flat scene, srgb8 and half, and as a volume asset.
function exportSeeds(machtex) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'machtex-glb-corpus-'));
  const run = (...args) => execFileSync(machtex, ['--threads', '1', ...args], {cwd: dir, stdio: ['ignore', 'ignore', 'inherit']});
  try {
    run('capture', '--scene', 'flat', '--out', 'capture', '--photos', '3', '--frames', '1', '--orbit', '0',
        '--photo-size', '64x48', '--frame-size', '32x18', '--spp', '1');
    const out = {};
    for (const encoding of ['srgb8', 'half']) {
      run('bake', '--proxy', 'capture/proxy.obj', '--cameras', 'capture/cameras.json', '--out', `${encoding}.mtex`,
          '--texel-size', '1', '--exposure', 'off', '--encoding', encoding);
      run('export', `${encoding}.mtex`, '--out', `export_${encoding}`, '--png-level', '9');
      out[`export_${encoding}.glb`] = fs.readFileSync(path.join(dir, `export_${encoding}`, 'scene.glb'));
    }
    run('bake', '--proxy', 'capture/proxy.obj', '--cameras', 'capture/cameras.json', '--out', 'volume.mtex',
        '--texel-size', '1', '--exposure', 'off', '--texture-space', 'volume');
    run('export', 'volume.mtex', '--out', 'export_volume', '--png-level', '9');
    out['export_volume.glb'] = fs.readFileSync(path.join(dir, 'export_volume', 'scene.glb'));
    return out;
  } finally {
    fs.rmSync(dir, {recursive: true, force: true});
  }
}

if (import.meta.url === `file://${process.argv[1]}`) {
  const [outDir, flag, machtex] = process.argv.slice(2);
  if (!outDir || (flag !== undefined && (flag !== '--machtex' || !machtex))) {
    console.error('usage: node make_corpus.mjs OUT_DIR [--machtex MACHTEX_BINARY]');
    process.exit(2);
  }
  fs.mkdirSync(outDir, {recursive: true});
  const seeds = {...syntheticSeeds(), ...(machtex ? exportSeeds(path.resolve(machtex)) : {})};
  for (const [name, bytes] of Object.entries(seeds)) {
    fs.writeFileSync(path.join(outDir, name), bytes);
    console.log(`${path.join(outDir, name)}: ${bytes.length} bytes`);
  }
}
