// GLB and PNG writing and reading for the GLB loader's fuzz harness and its seeds (README.md
// beside the C++ targets, "The browser player's GLB loader"): a GLB is {json, views}, the glTF
// JSON and one Uint8Array per bufferView, laid out again into one binary chunk when written; a
// data image is {width, height, channels, bitDepth, data} as png.js decodes it.

import zlib from 'node:zlib';

export const kGlbMagic = 0x46546c67, kChunkJson = 0x4e4f534a, kChunkBin = 0x004e4942;
const kColourType = {1: 0, 2: 4, 3: 2, 4: 6};  // channels -> PNG colour type
const kSignature = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

const crcTable = Array.from({length: 256}, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
export function crc32(bytes) {
  let c = 0xffffffff;
  for (const b of bytes) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// One PNG chunk: length, type, data, CRC over type and data.
export function pngChunk(type, data) {
  const out = Buffer.alloc(12 + data.length);
  out.writeUInt32BE(data.length, 0);
  out.write(type, 4, 'latin1');
  Buffer.from(data.buffer, data.byteOffset, data.byteLength).copy(out, 8);
  out.writeUInt32BE(crc32(out.subarray(4, 8 + data.length)), 8 + data.length);
  return out;
}

// The PNG's chunks as [{type, data}], without checking their CRCs.
export function pngChunks(bytes) {
  const b = Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength), out = [];
  for (let pos = 8; pos + 12 <= b.length;) {
    const length = b.readUInt32BE(pos);
    if (pos + 12 + length > b.length) break;
    out.push({type: b.toString('latin1', pos + 4, pos + 8), data: b.subarray(pos + 8, pos + 8 + length)});
    pos += 12 + length;
  }
  return out;
}

export const joinPng = (chunks) => Buffer.concat([kSignature, ...chunks.map((c) => pngChunk(c.type, c.data))]);

// The IHDR of an image: width, height, bit depth, colour type (from channels), then 0, 0, 0.
export function ihdr({width, height, channels, bitDepth}) {
  const h = Buffer.alloc(13);
  h.writeUInt32BE(width, 0);
  h.writeUInt32BE(height, 4);
  h[8] = bitDepth;
  h[9] = kColourType[channels] ?? 0;
  return h;
}

// The image's rows, each after its filter byte: `filter` 0..4 for every row, or -1 for row y's
// filter = y % 5 (every filter the decoder undoes). 16-bit samples are written big-endian.
export function filteredRows({width, height, channels, bitDepth, data}, filter = -1) {
  const bpp = channels * bitDepth / 8, stride = width * bpp;
  const bytes = Buffer.alloc(height * stride);
  if (bitDepth === 16) for (let i = 0; i < data.length; ++i) bytes.writeUInt16BE(data[i] & 0xffff, 2 * i);
  else for (let i = 0; i < data.length; ++i) bytes[i] = data[i];
  const paeth = (a, b, c) => {
    const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
  };
  const raw = Buffer.alloc(height * (stride + 1));
  for (let y = 0; y < height; ++y) {
    const f = filter >= 0 ? filter : y % 5;
    raw[y * (stride + 1)] = f;
    for (let i = 0; i < stride; ++i) {
      const at = y * stride + i, a = i >= bpp ? bytes[at - bpp] : 0, b = y > 0 ? bytes[at - stride] : 0;
      const c = y > 0 && i >= bpp ? bytes[at - stride - bpp] : 0;
      raw[y * (stride + 1) + 1 + i] = (bytes[at] - [0, a, b, (a + b) >> 1, paeth(a, b, c)][f]) & 0xff;
    }
  }
  return raw;
}

// A PNG of the image: IHDR, one IDAT (zlib level 9), IEND.
export function encodePng(image, filter = -1) {
  const z = zlib.deflateSync(filteredRows(image, filter), {level: 9});
  return joinPng([{type: 'IHDR', data: ihdr(image)}, {type: 'IDAT', data: z}, {type: 'IEND', data: Buffer.alloc(0)}]);
}

// `views` (one Uint8Array per bufferView, in order) laid out in one binary chunk, 4-byte aligned:
// returns {json, bin}, a copy of `json` whose bufferViews[i] has the byteOffset and byteLength of
// views[i] (its other members kept) and whose buffers[0] has the chunk's length.
export function layout(json, views) {
  const out = structuredClone(json);
  let size = 0;
  out.bufferViews = views.map((v, i) => {
    const bv = {...(json.bufferViews && json.bufferViews[i]), buffer: 0, byteOffset: size, byteLength: v.length};
    size += (v.length + 3) & ~3;
    return bv;
  });
  out.buffers = [{byteLength: size}];
  const bin = Buffer.alloc(size);
  views.forEach((v, i) => bin.set(v, out.bufferViews[i].byteOffset));
  return {json: out, bin};
}

// A GLB of `json` and `views`, laid out as layout() does.
export function writeGlb(json, views) {
  const {json: laid, bin} = layout(json, views);
  return glbBytes(Buffer.from(JSON.stringify(laid), 'utf8'), bin);
}

// A GLB of a JSON chunk and a binary chunk as they are (padded to 4 bytes: JSON with spaces).
export function glbBytes(jsonBytes, bin) {
  const jsonPadded = Buffer.concat([jsonBytes, Buffer.alloc((4 - (jsonBytes.length % 4)) % 4, 0x20)]);
  const binPadded = Buffer.concat([bin, Buffer.alloc((4 - (bin.length % 4)) % 4)]);
  const head = Buffer.alloc(20);
  head.writeUInt32LE(kGlbMagic, 0);
  head.writeUInt32LE(2, 4);
  head.writeUInt32LE(20 + jsonPadded.length + 8 + binPadded.length, 8);
  head.writeUInt32LE(jsonPadded.length, 12);
  head.writeUInt32LE(kChunkJson, 16);
  const binHead = Buffer.alloc(8);
  binHead.writeUInt32LE(binPadded.length, 0);
  binHead.writeUInt32LE(kChunkBin, 4);
  return Buffer.concat([head, jsonPadded, binHead, binPadded]);
}

// A well-formed GLB (a seed) as {json, views}: throws on anything else.
export function readGlb(bytes) {
  const b = Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (b.length < 28 || b.readUInt32LE(0) !== kGlbMagic || b.readUInt32LE(16) !== kChunkJson) throw new Error('not a GLB');
  const jsonLength = b.readUInt32LE(12);
  const json = JSON.parse(b.toString('utf8', 20, 20 + jsonLength));
  const binAt = 20 + jsonLength;
  const bin = binAt + 8 <= b.length && b.readUInt32LE(binAt + 4) === kChunkBin
    ? b.subarray(binAt + 8, binAt + 8 + b.readUInt32LE(binAt)) : Buffer.alloc(0);
  const views = (json.bufferViews || []).map((bv) => Buffer.from(bin.subarray(bv.byteOffset || 0, (bv.byteOffset || 0) + bv.byteLength)));
  return {json, views};
}
