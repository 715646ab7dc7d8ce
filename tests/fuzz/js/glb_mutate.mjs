// The GLB loader's mutator (glb_fuzz.mjs): from a seed GLB and a seeded PRNG, one input made by
// 1 to 4 mutations at the format's levels, so that inputs get past the outer checks to the ones
// behind them (as the C++ asset target recomputes checksums):
// - a data image's samples or size (decoded, edited, encoded again as a valid PNG), or its PNG
//   chunks (IHDR fields, IDAT streams, chunk order; CRCs recomputed, or not);
// - a member of the glTF JSON: deleted, of another type, negative, huge, fractional, off by one,
//   another member's value, an array shortened or lengthened; a member the loader reads added;
//   or the JSON's text (numbers JSON.stringify cannot write, such as 1e400, duplicate keys,
//   truncation);
// - the proxy's vertex and index data (NaN, infinity, large indices);
// - the GLB's bytes: the header, the chunks' lengths and types, bit flips, truncation.
// The binary chunk is laid out again after the image edits (glb_io.mjs layout()), then the JSON
// edits run, so that the offsets and lengths they break stay broken.

import {decodePng} from '../../../runtime/web/png.js';
import {encodePng, glbBytes, ihdr, joinPng, layout, pngChunks, readGlb} from './glb_io.mjs';
import zlib from 'node:zlib';

// mulberry32: a small, fast PRNG whose whole state is one 32-bit number.
export function makeRng(seed) {
  let a = seed >>> 0;
  const next = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const rng = {
    next,
    below: (n) => Math.floor(next() * n),
    pick: (list) => list[Math.floor(next() * list.length)],
    chance: (p) => next() < p,
    // An index by weight: weights[i] / sum.
    weighted: (weights) => {
      let r = next() * weights.reduce((a, b) => a + b, 0);
      for (let i = 0; i < weights.length; ++i) if ((r -= weights[i]) < 0) return i;
      return weights.length - 1;
    },
  };
  return rng;
}

// A 32-bit hash of (seed, input index): input i of a run depends on them alone.
export function inputSeed(seed, index) {
  let h = Math.imul(seed ^ 0x9e3779b9, 0x85ebca6b) ^ Math.imul(index + 1, 0xc2b2ae35);
  h = Math.imul(h ^ (h >>> 16), 0x7feb352d);
  h = Math.imul(h ^ (h >>> 15), 0x846ca68b);
  return (h ^ (h >>> 16)) >>> 0;
}

// A seed GLB ready for mutation: its JSON, its bufferViews' bytes and its PNG images decoded.
export async function prepareSeed(name, bytes) {
  const {json, views} = readGlb(bytes);
  const images = new Map();  // bufferView index -> decoded image
  for (const image of json.images || []) {
    if (image.bufferView === undefined || images.has(image.bufferView)) continue;
    images.set(image.bufferView, await decodePng(views[image.bufferView], `${name}: image`));
  }
  return {name, bytes, json, views, images};
}

const kNumbers = [0, 1, -1, 2, 3, 4, 7, 8, 12, 16, 255, 256, 2047, 2048, 2049, 4096, 4097, 65535, 65536,
                  2 ** 31 - 1, 2 ** 31, 2 ** 32 - 1, 2 ** 32, 2 ** 53, -(2 ** 31), 1e308, -1e308, 0.5, -0.5, 1e-7,
                  5120, 5121, 5122, 5123, 5125, 5126, 34962, 34963];
const kStrings = ['', 'x', '0', '1', 'a\nb', 'srgb8', 'half', 'image/png', 'image/jpeg', 'SCALAR', 'VEC2', 'VEC3',
                  'VEC4', 'MAT4', 'fdi', 'photo_00', '__proto__', 'toString'];
// Numbers only the JSON's text can hold: replaced into it after JSON.stringify.
const kRawNumbers = ['1e400', '-1e400', '-0', '1e-400', '123456789012345678901234567890', '4294967296.5'];
const rawMark = (text) => `\u0001RAW:${text}\u0001`;
// Members the loader reads (or must ignore), added where they are absent.
const kKeys = ['byteStride', 'byteOffset', 'byteLength', 'buffer', 'sparse', 'mode', 'indices', 'count', 'bufferView',
               'componentType', 'type', 'mimeType', 'uri', 'relief', 'crossings', 'crossesSeams', 'pages', 'rowsPerPage',
               'samplesPerRow', 'node', 'mesh', 'material', 'matrix', 'version', 'atlas', 'images', 'fallback', 'blend',
               'encoding', 'texelCount', 'sampleCount', 'cameras', 'K', 'R', 't', 'center', 'width', 'height', 'name',
               'field', 'range', 'march', 'image', 'source', 'index', 'baseColorTexture', 'primitives', 'attributes',
               'POSITION', 'TEXCOORD_0', 'extensions', 'MACHTEX_view_dependent', 'normalized', 'min', 'max'];

// Members that objects of a kind (by their path) may have and often do not.
const kKeysAt = [[/^bufferViews\.\d+$/, ['byteStride', 'byteOffset', 'buffer']],
                 [/^accessors\.\d+$/, ['sparse', 'byteOffset', 'normalized']],
                 [/primitives\.\d+$/, ['mode', 'indices']],
                 [/MACHTEX_view_dependent\.relief$/, ['crossings', 'crossesSeams']],
                 [/MACHTEX_view_dependent$/, ['relief', 'node', 'mesh', 'fallback']]];

// A value to put where `old` was.
function interesting(rng, old, sites) {
  switch (rng.below(typeof old === 'number' ? 7 : 5)) {
    case 0: return rng.pick(kNumbers);
    case 1: return rng.pick([null, true, false, [], {}, [0], [old], {toString: 1, valueOf: 1}, 'x'.repeat(3000)]);
    case 2: return rng.pick(kStrings);
    case 3: return rawMark(rng.pick(kRawNumbers));
    case 4: return sites.length ? structuredClone(rng.pick(sites).value) : null;  // another member's value
    case 5: return rng.pick([old + 1, old - 1, old * 2, -old, old + 0.5, old * 1024, Math.floor(old / 2), old + 2 ** 32]);
    default: return rng.pick([old + 1, old - 1, 0, -1]);
  }
}

// Every member of the JSON as {parent, key, value, weight}: the parts the loader reads weigh more.
function collectSites(json) {
  const sites = [];
  const walk = (node, at, weight) => {
    if (node === null || typeof node !== 'object') return;
    for (const key of Object.keys(node)) {
      const path = at ? `${at}.${key}` : key;
      let w = weight;
      if (/^(extensions|accessors|bufferViews|images|meshes|materials|textures|nodes)/.test(path)) w = 4;
      if (/bakeOptions|distortion|\.source\.|asset|samplers|scenes/.test(path)) w = 0.2;
      sites.push({parent: node, key, value: node[key], weight: w, path});
      walk(node[key], path, w);
    }
  };
  walk(json, '', 1);
  return sites;
}

// One edit of the JSON object.
function mutateJson(json, rng) {
  const sites = collectSites(json);
  if (sites.length === 0) return;
  const site = sites[rng.weighted(sites.map((s) => s.weight))];
  const {parent, key, value} = site;
  switch (rng.below(8)) {
    case 0:  // delete the member (an array element: splice it out)
      if (Array.isArray(parent)) parent.splice(Number(key), 1);
      else delete parent[key];
      break;
    case 1: {  // add a member the loader reads to this object (or the one holding it)
      const own = value !== null && typeof value === 'object' && !Array.isArray(value);
      const target = own ? value : parent, at = own ? site.path : site.path.replace(/\.[^.]*$/, '');
      const kind = kKeysAt.find(([re]) => re.test(at));
      if (!Array.isArray(target)) target[kind && rng.chance(0.6) ? rng.pick(kind[1]) : rng.pick(kKeys)] = interesting(rng, 0, sites);
      break;
    }
    case 2:  // arrays: shorten, lengthen, empty, reverse, repeat
      if (Array.isArray(value)) {
        const op = rng.below(5);
        if (op === 0 && value.length) value.pop();
        else if (op === 1) value.push(value.length ? structuredClone(rng.pick(value)) : interesting(rng, 0, sites));
        else if (op === 2) value.length = 0;
        else if (op === 3) value.reverse();
        else value.push(...structuredClone(value));
        break;
      }
      parent[key] = interesting(rng, value, sites);
      break;
    case 3: {  // swap with a sibling
      const keys = Object.keys(parent), other = rng.pick(keys);
      [parent[key], parent[other]] = [parent[other], parent[key]];
      break;
    }
    default:
      parent[key] = interesting(rng, value, sites);
  }
}

// One edit of the JSON's text.
function mutateJsonText(text, rng) {
  switch (rng.below(6)) {
    case 0: return text.slice(0, rng.below(text.length));  // truncated
    case 1: {  // a duplicate key: the last one wins in JSON.parse
      const keys = [...text.matchAll(/"(\w+)":/g)];
      if (!keys.length) return text;
      const m = rng.pick(keys);
      return `${text.slice(0, m.index)}"${m[1]}":${rng.pick(['null', '-1', '1e400', '"x"', '{}', '[]'])},${text.slice(m.index)}`;
    }
    case 2: return `\ufeff${text}`;  // a byte order mark
    case 3: return `${text}${rng.pick(['x', ',', '}', ' null', '\u0000'])}`;
    case 4: {  // one number of the text replaced
      const numbers = [...text.matchAll(/-?\d+(\.\d+)?(e[+-]?\d+)?/g)];
      if (!numbers.length) return text;
      const m = rng.pick(numbers);
      return `${text.slice(0, m.index)}${rng.pick([...kRawNumbers, '0', '-1', '65536', '4294967295', '2.5'])}${text.slice(m.index + m[0].length)}`;
    }
    default: {  // one character changed
      const at = rng.below(text.length);
      return `${text.slice(0, at)}${rng.pick(['"', '{', '[', ']', '}', ':', ',', '0', '\\', '\n'])}${text.slice(at + 1)}`;
    }
  }
}

const maxSample = (image) => (image.bitDepth === 16 ? 65535 : 255);

// One edit of a decoded data image: samples, size, depth or channels, then encoded again.
function mutateImage(seed, views, rng) {
  const indices = [...seed.images.keys()];
  if (!indices.length) return;
  const at = rng.pick(indices), image = seed.images.get(at);
  let {width, height, channels, bitDepth} = image;
  let data = image.data.slice();
  switch (rng.below(8)) {
    case 7:  // RGBA 8-bit images of 32-bit words (positions, the relief field, crossings): one word set
      if (channels === 4 && bitDepth === 8 && data.length >= 4) {
        const words = new DataView(data.buffer, data.byteOffset, data.byteLength), at = 4 * rng.below(data.length >> 2);
        if (rng.chance(0.6)) words.setFloat32(at, rng.pick([NaN, Infinity, -Infinity, 1e30, -1e30, 0.3, -0.3, 2, 1e-40]), true);
        else words.setUint32(at, rng.pick([0x7fffffff, 0x80000000, 0xffffffff, 0, 1, width * height, rng.below(2 ** 32)]), true);
      }
      break;
    case 0: case 1: case 2: {  // a few samples set: small kinds and counts, the type's maximum, neighbours' values
      const count = 1 + rng.below(rng.chance(0.7) ? 3 : 40);
      for (let k = 0; k < count; ++k) {
        const i = rng.below(data.length);
        data[i] = rng.pick([0, 1, 2, 3, 4, 5, maxSample(image), maxSample(image) - 1, data[i] + 1, data[i] - 1,
                            data[rng.below(data.length)], rng.below(maxSample(image) + 1)]) & maxSample(image);
      }
      break;
    }
    case 3: {  // a row or column more or fewer
      const w = Math.max(1, width + rng.pick([-1, 1, 0])), h = Math.max(1, height + rng.pick([-1, 1, 0, height]));
      const out = new data.constructor(w * h * channels);
      for (let y = 0; y < Math.min(h, height); ++y)
        for (let x = 0; x < Math.min(w, width); ++x)
          for (let c = 0; c < channels; ++c) out[(y * w + x) * channels + c] = data[(y * width + x) * channels + c];
      [width, height, data] = [w, h, out];
      break;
    }
    case 6: {  // two rows swapped, or one repeated over the next
      const row = width * channels, a = rng.below(height), b = rng.below(height), copy = data.slice(a * row, (a + 1) * row);
      if (rng.chance(0.5)) data.copyWithin(a * row, b * row, (b + 1) * row);
      data.set(copy, (rng.chance(0.5) ? b : Math.min(height - 1, a + 1)) * row);
      break;
    }
    case 4: {  // 8 <-> 16 bits
      const to = bitDepth === 8 ? 16 : 8;
      data = to === 16 ? Uint16Array.from(data, (v) => v * 257) : Uint8Array.from(data, (v) => v >> 8);
      bitDepth = to;
      break;
    }
    default: {  // another number of channels
      const to = rng.pick([1, 2, 3, 4].filter((c) => c !== channels));
      const out = new data.constructor(width * height * to);
      for (let i = 0; i < width * height; ++i)
        for (let c = 0; c < to; ++c) out[i * to + c] = c < channels ? data[i * channels + c] : 0;
      [channels, data] = [to, out];
    }
  }
  views[at] = encodePng({width, height, channels, bitDepth, data}, rng.below(6) - 1);
}

// A zlib stream's bytes, or none where an earlier edit broke it.
function inflated(d) {
  try {
    return zlib.inflateSync(d);
  } catch {
    return Buffer.alloc(0);
  }
}

// One edit of a PNG's chunks, its CRCs recomputed (except where the edit is the CRC).
function mutatePngChunks(seed, views, rng) {
  const indices = [...seed.images.keys()];
  if (!indices.length) return;
  const at = rng.pick(indices);
  const chunks = pngChunks(views[at]).map((c) => ({type: c.type, data: Buffer.from(c.data)}));
  const ihdrChunk = chunks.find((c) => c.type === 'IHDR'), idat = chunks.findIndex((c) => c.type === 'IDAT');
  switch (rng.below(11)) {
    case 9:  // an IHDR of another length
      if (ihdrChunk) ihdrChunk.data = rng.chance(0.5) ? ihdrChunk.data.subarray(0, rng.below(13)) : Buffer.concat([ihdrChunk.data, Buffer.alloc(1 + rng.below(4))]);
      break;
    case 10: {  // a row's filter byte (or any byte) of the inflated stream changed, deflated again
      if (idat < 0 || !ihdrChunk || ihdrChunk.data.length < 13) break;
      const raw = Buffer.from(inflated(chunks[idat].data));
      if (!raw.length) break;
      const d = ihdrChunk.data, bpp = Math.max(1, (({0: 1, 2: 3, 4: 2, 6: 4})[d[9]] || 1) * d[8] / 8);
      const stride = d.readUInt32BE(0) * bpp + 1, rows = Math.max(1, Math.floor(raw.length / stride));
      if (rng.chance(0.7)) raw[Math.min(raw.length - 1, stride * rng.below(rows))] = rng.pick([5, 6, 255, 128, rng.below(256)]);
      else raw[rng.below(raw.length)] = rng.below(256);
      chunks[idat].data = zlib.deflateSync(raw);
      break;
    }
    case 0: case 1: {  // an IHDR field
      if (!ihdrChunk || ihdrChunk.data.length < 13) break;
      const field = rng.below(7), d = ihdrChunk.data;
      if (field < 2) d.writeUInt32BE(rng.pick([0, 1, 2, 0x7fffffff, 0xffffffff, 65536, 8192, d.readUInt32BE(4 * field) + 1,
                                               Math.max(0, d.readUInt32BE(4 * field) - 1), d.readUInt32BE(4 * field) * 2]) >>> 0, 4 * field);
      else d[6 + field] = rng.pick(field === 2 ? [1, 2, 4, 8, 16, 3, 0] : field === 3 ? [0, 2, 3, 4, 6, 1, 7] : [0, 1, 255]);
      break;
    }
    case 2: {  // the zlib stream truncated, a byte of it changed, or replaced
      if (idat < 0) break;
      const d = chunks[idat].data;
      const op = rng.below(4);
      if (op === 0) chunks[idat].data = d.subarray(0, rng.below(d.length));
      else if (op === 1 && d.length) d[rng.below(d.length)] ^= 1 << rng.below(8);
      else if (op === 2) chunks[idat].data = zlib.deflateSync(inflated(d).subarray(0, rng.below(64)));
      else chunks[idat].data = zlib.deflateSync(Buffer.concat([inflated(d), Buffer.alloc(1 + rng.below(4096), rng.pick([0, 1, 5, 255]))]));
      break;
    }
    case 3:  // the IDAT split in two
      if (idat >= 0 && chunks[idat].data.length > 1) {
        const d = chunks[idat].data, cut = 1 + rng.below(d.length - 1);
        chunks.splice(idat, 1, {type: 'IDAT', data: d.subarray(0, cut)}, {type: 'IDAT', data: d.subarray(cut)});
      }
      break;
    case 4:  // a chunk removed or repeated
      if (chunks.length) {
        const i = rng.below(chunks.length);
        if (rng.chance(0.5)) chunks.splice(i, 1);
        else chunks.splice(i, 0, chunks[i]);
      }
      break;
    case 5:  // two chunks swapped
      if (chunks.length > 1) {
        const i = rng.below(chunks.length), j = rng.below(chunks.length);
        [chunks[i], chunks[j]] = [chunks[j], chunks[i]];
      }
      break;
    case 6:  // a chunk the decoder does not know, before or after IHDR
      chunks.splice(rng.below(chunks.length + 1), 0, {type: rng.pick(['tEXt', 'gAMA', 'abCD', 'PLTE', 'IDAT']),
                                                      data: Buffer.alloc(rng.below(16), 0x41)});
      break;
    case 7: {  // a broken CRC or a chunk length past the end: the raw bytes
      const bytes = Buffer.from(joinPng(chunks));
      const i = 8 + rng.below(Math.max(1, bytes.length - 8));
      if (rng.chance(0.5)) bytes[Math.min(bytes.length - 1, i)] ^= 0x10;
      else if (bytes.length >= 12) bytes.writeUInt32BE(rng.pick([0x7fffffff, 0xffffffff, 0x80000000, bytes.length]), 8);
      views[at] = bytes;
      return;
    }
    default:  // a valid PNG with the header of another image of the file
      if (ihdrChunk) ihdrChunk.data = ihdr(seed.images.get(rng.pick(indices)));
  }
  views[at] = joinPng(chunks);
}

// One edit of the bufferViews that hold no image (the proxy's positions, uvs and indices): a
// word set to NaN, infinity, the largest index or a count.
function mutateMeshData(seed, views, rng) {
  const indices = views.map((_, i) => i).filter((i) => !seed.images.has(i) && views[i].length >= 4);
  if (!indices.length) return;
  const at = rng.pick(indices), v = Buffer.from(views[at]);
  const n = 1 + rng.below(3);
  for (let k = 0; k < n; ++k)
    v.writeUInt32LE(rng.pick([0x7fc00000, 0x7f800000, 0xff800000, 0xffffffff, 4, 6, 0x80000000, rng.below(2 ** 32)]) >>> 0,
                    4 * rng.below(v.length >> 2));
  views[at] = v;
}

// One edit of the GLB's bytes.
function mutateBytes(bytes, rng) {
  let b = Buffer.from(bytes);
  const fixLength = () => { if (b.length >= 12) b.writeUInt32LE(b.length, 8); };
  const jsonLength = b.length >= 20 ? b.readUInt32LE(12) : 0, binAt = 20 + jsonLength;
  switch (rng.below(8)) {
    case 0: {  // bits flipped
      const n = 1 + rng.below(8);
      for (let k = 0; k < n && b.length; ++k) b[rng.below(b.length)] ^= 1 << rng.below(8);
      break;
    }
    case 1:  // truncated (the header's length kept, or made to agree)
      b = b.subarray(0, rng.below(rng.chance(0.2) ? 32 : b.length + 1));
      if (rng.chance(0.5)) fixLength();
      break;
    case 2:  // the header: magic, version, length
      if (b.length < 12) break;
      if (rng.chance(0.3)) b.writeUInt32LE(rng.pick([1, 3, 0, 0xffffffff]), 4);
      else b.writeUInt32LE(rng.pick([0, 12, 20, b.length + 4, b.length - 4, 0xffffffff]) >>> 0, 8);
      break;
    case 3: case 4: {  // a chunk's length, the header's length made to agree or not
      const at = rng.chance(0.5) || binAt + 8 > b.length ? 12 : binAt;
      if (at + 4 > b.length) break;
      const old = b.readUInt32LE(at);
      b.writeUInt32LE(rng.pick([0, 1, old + 1, old - 1, old + 4, old - 4, old + 8, 0x7fffffff, 0xffffffff, b.length]) >>> 0, at);
      if (rng.chance(0.5)) fixLength();
      break;
    }
    case 5: {  // a chunk's type
      const at = rng.chance(0.5) || binAt + 8 > b.length ? 16 : binAt + 4;
      if (at + 4 <= b.length) b.writeUInt32LE(rng.pick([0x4e4f534a, 0x004e4942, 0, 0x41414141]), at);
      break;
    }
    case 6: {  // a chunk added at the end: empty, JSON, BIN or unknown
      const head = Buffer.alloc(8);
      const data = Buffer.alloc(4 * rng.below(3), 0x20);
      head.writeUInt32LE(data.length, 0);
      head.writeUInt32LE(rng.pick([0x4e4f534a, 0x004e4942, 0x12345678]), 4);
      b = Buffer.concat([b, head, data]);
      fixLength();
      break;
    }
    default:  // the binary chunk dropped
      if (binAt <= b.length) {
        b = b.subarray(0, binAt);
        fixLength();
      }
  }
  return b;
}

// An input made from `seed` (prepareSeed) with `rng`.
export function mutate(seed, rng) {
  const views = seed.views.slice();
  const count = 1 + rng.weighted([8, 4, 2, 1]);
  const plan = Array.from({length: count}, () => rng.weighted([30, 6, 22, 12, 14, 4]));  // json, text, image, png, bytes, mesh
  for (const step of plan) {
    if (step === 2) mutateImage(seed, views, rng);
    if (step === 3) mutatePngChunks(seed, views, rng);
    if (step === 5) mutateMeshData(seed, views, rng);
  }
  const laid = layout(seed.json, views);
  for (const step of plan) if (step === 0) mutateJson(laid.json, rng);
  let text = JSON.stringify(laid.json).replace(/"\\u0001RAW:([^"\\]*)\\u0001"/g, '$1');
  for (const step of plan) if (step === 1) text = mutateJsonText(text, rng);
  let bytes = glbBytes(Buffer.from(text, 'utf8'), laid.bin);
  for (const step of plan) if (step === 4) bytes = mutateBytes(bytes, rng);
  return bytes;
}
