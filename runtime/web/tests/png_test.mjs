// png.js against PNGs made here with every filter type, colour type and bit depth the export
// uses, at odd sizes: the decoded samples equal the encoded ones exactly; and corrupt files
// (a bad CRC, truncation, a bad filter byte, a wrong signature) are refused with a message.
// Runs in Node (DecompressionStream is a global there too): node --test png_test.mjs

import assert from 'node:assert/strict';
import test from 'node:test';
import zlib from 'node:zlib';
import {decodePng} from '../png.js';

function crc32(buf) {
  let c = 0xffffffff;
  for (const b of buf) {
    c ^= b;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  }
  return (c ^ 0xffffffff) >>> 0;
}
function chunk(type, data) {
  const out = Buffer.alloc(12 + data.length);
  out.writeUInt32BE(data.length, 0);
  out.write(type, 4, 'latin1');
  data.copy(out, 8);
  out.writeUInt32BE(crc32(out.subarray(4, 8 + data.length)), 8 + data.length);
  return out;
}
const paeth = (a, b, c) => {
  const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
};
// Encodes `bytes` (big-endian samples, row by row) with filter (y % 5) on row y, or `filter`.
function encode(width, height, colourType, bitDepth, bytes, filter = -1) {
  const channels = {0: 1, 2: 3, 4: 2, 6: 4}[colourType], bpp = channels * bitDepth / 8, stride = width * bpp;
  const raw = Buffer.alloc(height * (stride + 1));
  for (let y = 0; y < height; ++y) {
    const f = filter >= 0 ? filter : y % 5;
    raw[y * (stride + 1)] = f;
    for (let i = 0; i < stride; ++i) {
      const x = bytes[y * stride + i], a = i >= bpp ? bytes[y * stride + i - bpp] : 0;
      const b = y > 0 ? bytes[(y - 1) * stride + i] : 0, c = y > 0 && i >= bpp ? bytes[(y - 1) * stride + i - bpp] : 0;
      const pred = [0, a, b, (a + b) >> 1, paeth(a, b, c)][f];
      raw[y * (stride + 1) + 1 + i] = (x - pred) & 0xff;
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = bitDepth;
  ihdr[9] = colourType;
  const z = zlib.deflateSync(raw);
  // Two IDAT chunks: the decoder must concatenate them.
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
                        chunk('IDAT', z.subarray(0, z.length >> 1)), chunk('IDAT', z.subarray(z.length >> 1)),
                        chunk('IEND', Buffer.alloc(0))]);
}
let seed = 12345;
const random = () => (seed = (seed * 1103515245 + 12345) >>> 0) >>> 24;

for (const [colourType, channels] of [[0, 1], [2, 3], [4, 2], [6, 4]])
  for (const bitDepth of [8, 16])
    test(`colour type ${colourType}, ${bitDepth} bit, every filter`, async () => {
      const width = 37, height = 11, n = width * height * channels * bitDepth / 8;
      // Smooth data with noise and extremes, so every filter's arithmetic wraps somewhere.
      const bytes = Buffer.from(Array.from({length: n}, (_, i) => (i % 7 === 0 ? 255 : i % 11 === 0 ? 0 : (i * 13 + random()) & 0xff)));
      const png = await decodePng(new Uint8Array(encode(width, height, colourType, bitDepth, bytes)));
      assert.equal(png.width, width);
      assert.equal(png.height, height);
      assert.equal(png.channels, channels);
      assert.equal(png.bitDepth, bitDepth);
      const expected = bitDepth === 8 ? Array.from(bytes) : Array.from({length: n / 2}, (_, i) => bytes[2 * i] * 256 + bytes[2 * i + 1]);
      assert.deepEqual(Array.from(png.data), expected);
    });

test('corrupt PNGs are refused with a message', async () => {
  const good = encode(5, 4, 6, 8, Buffer.alloc(80, 7), 0);
  const bad = (mutate) => {
    const b = Buffer.from(good);
    mutate(b);
    return new Uint8Array(b);
  };
  await assert.rejects(decodePng(bad((b) => { b[0] = 0; }), 'x.png'), /x.png: not a PNG/);
  await assert.rejects(decodePng(bad((b) => { b[40] ^= 1; }), 'x.png'), /fails its CRC/);
  await assert.rejects(decodePng(new Uint8Array(good.subarray(0, 40)), 'x.png'), /x.png: (truncated|chunk .* runs past)/);
  const filter9 = zlib.deflateSync(Buffer.from([9, 1, 2, 3, 4]));
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(1, 0);
  ihdr.writeUInt32BE(1, 4);
  ihdr[8] = 8;
  ihdr[9] = 6;
  const png = Buffer.concat([good.subarray(0, 8), chunk('IHDR', ihdr), chunk('IDAT', filter9), chunk('IEND', Buffer.alloc(0))]);
  await assert.rejects(decodePng(new Uint8Array(png), 'x.png'), /unknown filter type 9/);
  ihdr[8] = 4;
  const low = Buffer.concat([good.subarray(0, 8), chunk('IHDR', ihdr), chunk('IDAT', filter9), chunk('IEND', Buffer.alloc(0))]);
  await assert.rejects(decodePng(new Uint8Array(low), 'x.png'), /bit depth 4 is not supported/);
});

// Seen while writing the GLB loader's fuzz harness (tests/fuzz/README.md): a message must be one line, and
// a huge IHDR over a tiny file must cost nothing (it found the second).
test('a chunk type of control bytes is shown on one line', async () => {
  const good = encode(5, 4, 6, 8, Buffer.alloc(80, 7), 0);
  const png = Buffer.concat([good.subarray(0, 8), chunk('\nA\nB', Buffer.alloc(0)), good.subarray(8)]);
  await assert.rejects(decodePng(new Uint8Array(png), 'x.png'),
                       (e) => e.constructor === Error && e.message === 'x.png: chunk "\\nA\\nB" before IHDR');
});

test('a PNG whose IHDR claims 2 GB of pixels over a few bytes of data costs no 2 GB buffer', async () => {
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(65535, 0);
  ihdr.writeUInt32BE(32767, 4);  // grey 8-bit: 65536 x 32767 bytes with the filter bytes, just under 2^31
  ihdr[8] = 8;
  const png = Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
                             chunk('IDAT', zlib.deflateSync(Buffer.alloc(100))), chunk('IEND', Buffer.alloc(0))]);
  const before = process.memoryUsage().arrayBuffers;
  await assert.rejects(decodePng(new Uint8Array(png), 'x.png'), /x.png: corrupt image data \(image data is 100 bytes, its size says 2147418112\)/);
  // ArrayBuffers are counted from their allocation until they are collected, a 2 GB one too.
  assert.ok(process.memoryUsage().arrayBuffers - before < 64 * 2 ** 20, 'the decoder allocated the claimed size');
});
