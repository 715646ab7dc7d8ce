// A PNG decoder for data images (EXTENSION.md "Data images"): exact samples, no colour
// management. Chunks are checked (signature, CRC-32, IHDR), IDAT is inflated with the
// browser's DecompressionStream('deflate') (PNG's zlib stream), the five row filters are undone,
// and 8-bit samples come back as a Uint8Array, 16-bit ones (big-endian in the file) as a
// Uint16Array of the numbers they mean. Grey, grey+alpha, RGB and RGBA at 8 or 16 bits, not
// interlaced: what `machtex export` writes; anything else is refused with a message.

const kSignature = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
const kChannels = {0: 1, 2: 3, 4: 2, 6: 4};  // colour type -> samples per pixel

let crcTable = null;
function crc32(bytes, start, end) {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; ++n) {
      let c = n;
      for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (let i = start; i < end; ++i) c = crcTable[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// The zlib stream's `expected` bytes. The output grows with what the stream yields (doubling,
// from 1 MiB), so that a small file whose IHDR claims a huge image costs no huge allocation.
async function inflate(parts, expected) {
  if (typeof DecompressionStream === 'undefined')
    throw new Error('this browser has no DecompressionStream (needed to decode PNG)');
  const stream = new Blob(parts).stream().pipeThrough(new DecompressionStream('deflate'));
  const reader = stream.getReader();
  let out = new Uint8Array(Math.min(expected, 1 << 20));
  let size = 0;
  for (;;) {
    const {done, value} = await reader.read();
    if (done) break;
    if (size + value.length > expected) throw new Error('image data longer than its size says');
    if (size + value.length > out.length) {
      const grown = new Uint8Array(Math.min(expected, Math.max(2 * out.length, size + value.length)));
      grown.set(out.subarray(0, size));
      out = grown;
    }
    out.set(value, size);
    size += value.length;
  }
  if (size !== expected) throw new Error(`image data is ${size} bytes, its size says ${expected}`);
  return out;
}

function paeth(a, b, c) {
  const p = a + b - c;
  const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

// Undoes the per-row filters in place; returns the unfiltered bytes without the filter bytes.
function unfilter(raw, height, stride, bpp) {
  const out = new Uint8Array(height * stride);
  let prev = new Uint8Array(stride);  // row -1 is zero
  for (let y = 0; y < height; ++y) {
    const src = y * (stride + 1);
    const filter = raw[src];
    const line = raw.subarray(src + 1, src + 1 + stride);
    const cur = out.subarray(y * stride, (y + 1) * stride);
    switch (filter) {
      case 0: cur.set(line); break;
      case 1:
        for (let i = 0; i < stride; ++i) cur[i] = line[i] + (i >= bpp ? cur[i - bpp] : 0);
        break;
      case 2:
        for (let i = 0; i < stride; ++i) cur[i] = line[i] + prev[i];
        break;
      case 3:
        for (let i = 0; i < stride; ++i) cur[i] = line[i] + (((i >= bpp ? cur[i - bpp] : 0) + prev[i]) >> 1);
        break;
      case 4:
        for (let i = 0; i < stride; ++i)
          cur[i] = line[i] + paeth(i >= bpp ? cur[i - bpp] : 0, prev[i], i >= bpp ? prev[i - bpp] : 0);
        break;
      default: throw new Error(`row ${y} has an unknown filter type ${filter}`);
    }
    prev = cur;
  }
  return out;
}

// Decodes a PNG held in `bytes` (a Uint8Array). Returns {width, height, channels, bitDepth,
// data}: data is Uint8Array (8-bit) or Uint16Array (16-bit), width * height * channels samples,
// row by row. `name` prefixes error messages.
export async function decodePng(bytes, name = 'PNG') {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  if (bytes.length < 8 || kSignature.some((b, i) => bytes[i] !== b)) fail('not a PNG (bad signature)');
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let pos = 8, header = null, ended = false;
  const idat = [];
  while (pos < bytes.length && !ended) {
    if (pos + 12 > bytes.length) fail('truncated chunk');
    const length = view.getUint32(pos);
    const code = String.fromCharCode(bytes[pos + 4], bytes[pos + 5], bytes[pos + 6], bytes[pos + 7]);
    const type = /^[A-Za-z]{4}$/.test(code) ? code : JSON.stringify(code);  // as messages show it: one line
    const data = pos + 8, end = data + length;
    if (length > 0x7fffffff || end + 4 > bytes.length) fail(`chunk ${type} runs past the end of the file`);
    if (crc32(bytes, pos + 4, end) !== view.getUint32(end)) fail(`chunk ${type} fails its CRC`);
    if (code === 'IHDR') {
      if (length !== 13) fail('IHDR has the wrong size');
      header = {
        width: view.getUint32(data), height: view.getUint32(data + 4), bitDepth: bytes[data + 8],
        colourType: bytes[data + 9], compression: bytes[data + 10], filter: bytes[data + 11],
        interlace: bytes[data + 12],
      };
    } else if (code === 'IDAT') {
      idat.push(bytes.subarray(data, end));
    } else if (code === 'IEND') {
      ended = true;
    } else if (!header) {
      fail(`chunk ${type} before IHDR`);
    }
    pos = end + 4;
  }
  if (!header) fail('no IHDR');
  if (!ended) fail('truncated (no IEND)');
  if (idat.length === 0) fail('no image data');
  const {width, height, bitDepth, colourType} = header;
  const channels = kChannels[colourType];
  if (!channels) fail(`colour type ${colourType} is not supported (grey, grey+alpha, RGB, RGBA only)`);
  if (bitDepth !== 8 && bitDepth !== 16) fail(`bit depth ${bitDepth} is not supported (8 or 16 only)`);
  if (header.compression !== 0 || header.filter !== 0) fail('unknown compression or filter method');
  if (header.interlace !== 0) fail('interlaced PNGs are not supported');
  if (width === 0 || height === 0) fail('empty image');
  const bpp = channels * (bitDepth / 8);
  const stride = width * bpp;
  if (height * (stride + 1) > 0x7fffffff) fail('image too large');
  let raw;
  try {
    raw = await inflate(idat, height * (stride + 1));
  } catch (e) {
    fail(`corrupt image data (${e.message})`);
  }
  let pixels;
  try {
    pixels = unfilter(raw, height, stride, bpp);
  } catch (e) {
    fail(e.message);
  }
  if (bitDepth === 8) return {width, height, channels, bitDepth, data: pixels};
  const data = new Uint16Array(width * height * channels);
  for (let i = 0, j = 0; i < data.length; ++i, j += 2) data[i] = (pixels[j] << 8) | pixels[j + 1];
  return {width, height, channels, bitDepth, data};
}
