// Bad input to the player: every failure gives one clear line on the page (the #message box)
// and data-frame = "error: MESSAGE", never a blank page or a hang. Missing, truncated and
// corrupt files, an unknown camera, a bad camera file, bad URL parameters, a browser without
// WebGL2 or without float render targets, and an atlas larger than the GPU's maximum texture
// size (the last three simulated by patching the page's WebGL before it loads).
// With --relief-export DIR (an export of an asset with heights) also a corrupt relief field and
// missing or wrong march parameters; with --seams-export DIR (one with heights and a seam map) a
// corrupt seam crossings image, a crossing count that disagrees with it, and well-formed images
// whose crossings are out of order or lead off the proxy.
//
//   node player_errors.mjs --export DIR --data DIR --out DIR [--relief-export DIR] [--seams-export DIR]

import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import {decodePng} from '../png.js';
import {launchBrowser, parseArgs, run, serve} from './lib.mjs';

// An RGBA 8-bit PNG of `bytes` (row by row, no filter).
function rgbaPng(width, height, bytes) {
  const table = Array.from({length: 256}, (_, n) => {
    let c = n;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    return c >>> 0;
  });
  const chunk = (type, data) => {
    const out = Buffer.alloc(12 + data.length);
    out.writeUInt32BE(data.length, 0);
    out.write(type, 4, 'latin1');
    data.copy(out, 8);
    let c = 0xffffffff;
    for (const b of out.subarray(4, 8 + data.length)) c = table[(c ^ b) & 0xff] ^ (c >>> 8);
    out.writeUInt32BE((c ^ 0xffffffff) >>> 0, 8 + data.length);
    return out;
  };
  const raw = Buffer.alloc(height * (4 * width + 1));
  for (let y = 0; y < height; ++y) Buffer.from(bytes.subarray(4 * width * y, 4 * width * (y + 1))).copy(raw, y * (4 * width + 1) + 1);
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8;
  ihdr[9] = 6;
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
                        chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

// A copy of the GLB `glb` (its JSON `json`) whose image `index` is `png`, appended to the binary
// chunk in a bufferView of its own.
function withImage(glb, json, index, png) {
  const jsonLength = glb.readUInt32LE(12), bin = glb.subarray(20 + jsonLength + 8);
  const gltf = structuredClone(json);
  const offset = (bin.length + 3) & ~3;
  gltf.bufferViews.push({buffer: 0, byteOffset: offset, byteLength: png.length});
  gltf.images[index].bufferView = gltf.bufferViews.length - 1;
  const newBin = Buffer.alloc((offset + png.length + 3) & ~3);
  bin.copy(newBin);
  png.copy(newBin, offset);
  gltf.buffers[0].byteLength = newBin.length;
  let text = JSON.stringify(gltf);
  while (text.length % 4) text += ' ';
  const head = Buffer.alloc(20);
  head.writeUInt32LE(0x46546c67, 0);
  head.writeUInt32LE(2, 4);
  head.writeUInt32LE(20 + text.length + 8 + newBin.length, 8);
  head.writeUInt32LE(text.length, 12);
  head.writeUInt32LE(0x4e4f534a, 16);
  const binHead = Buffer.alloc(8);
  binHead.writeUInt32LE(newBin.length, 0);
  binHead.writeUInt32LE(0x004e4942, 4);
  return Buffer.concat([head, Buffer.from(text, 'utf8'), binHead, newBin]);
}

run(async () => {
  const args = parseArgs();
  fs.mkdirSync(args.out, {recursive: true});
  // Broken copies of the export.
  const glb = fs.readFileSync(path.join(args.export, 'scene.glb'));
  fs.writeFileSync(path.join(args.out, 'truncated.glb'), glb.subarray(0, glb.length >> 1));
  const json = JSON.parse(glb.subarray(20, 20 + glb.readUInt32LE(12)).toString('utf8'));
  const ext = json.extensions.MACHTEX_view_dependent;
  const view = json.bufferViews[json.images[ext.images.texels].bufferView];
  const binStart = 20 + glb.readUInt32LE(12) + 8;
  const flipped = Buffer.from(glb);
  flipped[binStart + (view.byteOffset || 0) + Math.floor(view.byteLength / 2)] ^= 0x5a;  // inside the texel table's PNG
  fs.writeFileSync(path.join(args.out, 'corrupt.glb'), flipped);
  fs.writeFileSync(path.join(args.out, 'not-a-glb.glb'), '<!doctype html><p>This is a web page, not a GLB file.</p>\n'.repeat(4));
  fs.writeFileSync(path.join(args.out, 'bad-cameras.json'), '{"cameras": [{"name": "x"}]}');
  const plain = Buffer.from(glb);  // the extension renamed away: a plain glTF
  const at = plain.indexOf('"MACHTEX_view_dependent":{');
  if (at > 0) plain.write('"MACHTEX_VIEW_DEPENDENT', at, 'utf8');  // same length: the JSON stays valid
  fs.writeFileSync(path.join(args.out, 'plain.glb'), plain);
  // Broken relief (--relief-export: an export of an asset with heights): a corrupt field image,
  // a march parameter renamed away.
  const reliefCases = [];
  if (typeof args['relief-export'] === 'string') {
    const rglb = fs.readFileSync(path.join(args['relief-export'], 'scene.glb'));
    const rjson = JSON.parse(rglb.subarray(20, 20 + rglb.readUInt32LE(12)).toString('utf8'));
    const field = rjson.bufferViews[rjson.images[rjson.extensions.MACHTEX_view_dependent.relief.field].bufferView];
    const rflipped = Buffer.from(rglb);
    rflipped[20 + rglb.readUInt32LE(12) + 8 + (field.byteOffset || 0) + Math.floor(field.byteLength / 2)] ^= 0x5a;
    fs.writeFileSync(path.join(args.out, 'corrupt-relief.glb'), rflipped);
    const renamed = Buffer.from(rglb);
    const where = renamed.indexOf('"maxSteps":');
    if (where > 0) renamed.write('"maxStepz":', where, 'utf8');
    fs.writeFileSync(path.join(args.out, 'bad-march.glb'), renamed);
    reliefCases.push(['corrupt relief field', '?src=bad/corrupt-relief.glb', 'relief.field'],
                     ['relief march parameter missing', '?src=bad/bad-march.glb', 'relief.march.maxSteps must be']);
    // Same-length edits of the JSON: the old two tile levels, the fade's end renamed away.
    const edits = [['bad-tiles.glb', '"tileSizes":[8]', '"tileSizes":[6]', 'relief.march.tileSizes must be [8]'],
                   ['bad-fade.glb', '"fadeEnd":', '"fadeEnX":', 'relief.march.fadeEnd must be a number']];
    for (const [file, from, to, expected] of edits) {
      const edited = Buffer.from(rglb);
      const where = edited.indexOf(from);
      if (where < 0) throw new Error(`the relief export has no ${from}`);
      edited.write(to, where, 'utf8');
      fs.writeFileSync(path.join(args.out, file), edited);
      reliefCases.push([`relief ${file.slice(4, -4)}`, `?src=bad/${file}`, expected]);
    }
  }
  if (typeof args['seams-export'] === 'string') {
    const sglb = fs.readFileSync(path.join(args['seams-export'], 'scene.glb'));
    const jsonLength = sglb.readUInt32LE(12);
    const sjson = JSON.parse(sglb.subarray(20, 20 + jsonLength).toString('utf8'));
    const crossings = sjson.extensions.MACHTEX_view_dependent.relief.crossings;
    if (!crossings) throw new Error('the seams export has no relief.crossings');
    const image = sjson.bufferViews[sjson.images[crossings.image].bufferView];
    const sflipped = Buffer.from(sglb);
    sflipped[20 + jsonLength + 8 + (image.byteOffset || 0) + Math.floor(image.byteLength / 2)] ^= 0x5a;
    fs.writeFileSync(path.join(args.out, 'corrupt-crossings.glb'), sflipped);
    // One crossing fewer than the image holds, written with the same number of digits.
    const from = `"count":${crossings.count}`, to = `"count":${String(crossings.count - 1).padStart(String(crossings.count).length, '0')}`;
    const recounted = Buffer.from(sglb);
    const where = recounted.indexOf(from, recounted.indexOf('"crossings":'));
    if (where < 0 || crossings.count < 10) throw new Error(`the seams export has no ${from} to change`);
    recounted.write(to.replace(/:0+(?=\d)/, (m) => `:${' '.repeat(m.length - 1)}`), where, 'utf8');
    fs.writeFileSync(path.join(args.out, 'bad-crossing-count.glb'), recounted);
    // Well-formed crossings images with bad rows: two rows swapped (out of (chart, y, x) order),
    // and a crossing that leads to texel 0, off the proxy.
    const rows = new Uint32Array((await decodePng(sglb.subarray(20 + jsonLength + 8 + (image.byteOffset || 0),
                                                                20 + jsonLength + 8 + (image.byteOffset || 0) + image.byteLength))).data.slice().buffer);
    const swapped = rows.slice();
    swapped.set(rows.subarray(4, 8), 0);
    swapped.set(rows.subarray(0, 4), 4);
    const nowhere = rows.slice();
    nowhere[3] = 0;
    for (const [file, values] of [['unsorted-crossings.glb', swapped], ['crossing-off-proxy.glb', nowhere]])
      fs.writeFileSync(path.join(args.out, file), withImage(sglb, sjson, crossings.image, rgbaPng(4, crossings.count, new Uint8Array(values.buffer))));
    reliefCases.push(['seam crossings out of order', '?src=bad/unsorted-crossings.glb', 'relief.crossings: crossing 1 (chart'],
                     ['seam crossing off the proxy', '?src=bad/crossing-off-proxy.glb', 'leads to texel 0, which is not on the proxy']);
    reliefCases.push(['corrupt seam crossings', '?src=bad/corrupt-crossings.glb', 'relief.crossings'],
                     ['seam crossing count', '?src=bad/bad-crossing-count.glb', `relief.crossings is 4x${crossings.count}, expected 4x${crossings.count - 1}`]);
  }
  // The page without its modules (a half-copied folder).
  fs.mkdirSync(path.join(args.out, 'broken'), {recursive: true});
  fs.copyFileSync(path.join(args.export, 'index.html'), path.join(args.out, 'broken', 'index.html'));

  const server = await serve({'/': args.export, '/bad/': args.out, '/data/': args.data});
  const browser = await launchBrowser();
  const noWebgl2 = `{const g = HTMLCanvasElement.prototype.getContext;
    HTMLCanvasElement.prototype.getContext = function (t, o) { return t === 'webgl2' ? null : g.call(this, t, o); };}`;
  const noFloat = `{const e = WebGL2RenderingContext.prototype.getExtension;
    WebGL2RenderingContext.prototype.getExtension = function (n) { return n === 'EXT_color_buffer_float' ? null : e.call(this, n); };}`;
  const smallGpu = `{const p = WebGL2RenderingContext.prototype.getParameter;
    WebGL2RenderingContext.prototype.getParameter = function (n) { return n === this.MAX_TEXTURE_SIZE ? 512 : p.call(this, n); };}`;
  const cases = [
    ['unknown camera', '?camera=no_such_camera&ui=off', "unknown camera 'no_such_camera'"],
    ['missing file', '?src=missing.glb', 'missing.glb: HTTP 404'],
    ['truncated file', '?src=bad/truncated.glb', 'truncated'],
    ['corrupt data image', '?src=bad/corrupt.glb', 'images.texels'],
    ['not a GLB', '?src=bad/not-a-glb.glb', 'not a GLB'],
    ['plain glTF without the extension', '?src=bad/plain.glb', 'has no MACHTEX_view_dependent extension'],
    ['missing camera file', '?camera=path_024&cameras=/data/none.json', '/data/none.json: HTTP 404'],
    ['bad camera file', '?camera=x&cameras=/bad/bad-cameras.json', "camera 0 ('x'): K must be"],
    ['bad mode', '?mode=fancy', "mode must be one of nearest, linear, fdi, fdi-paper, not 'fancy'"],
    ['bad k', '?k=12', 'k must be an integer from 1 to 8'],
    ['bad size', '?size=big', 'size must be WxH'],
    ['bad relief switch', '?relief=maybe', "relief must be on or off, not 'maybe'"],
    ...reliefCases,
    ['the player\'s code missing', '', 'The machtex player failed to start', null, '/bad/broken/index.html'],
    ['no WebGL2', '', 'it has no WebGL2', noWebgl2],
    ['no float render targets', '', 'EXT_color_buffer_float is missing', noFloat],
    ['atlas over the maximum texture size', '', "larger than this GPU's maximum texture size (512)", smallGpu],
  ];
  let passed = 0, failed = 0;
  try {
    for (const [what, query, expected, patch, pagePath = '/index.html'] of cases) {
      const page = await browser.newPage();
      if (patch) await page.evaluateOnNewDocument(patch);
      await page.goto(`${server.url}${pagePath}${query}`, {waitUntil: 'domcontentloaded'});
      let frame, shown, hidden;
      try {
        await page.waitForFunction(() => (document.documentElement.dataset.frame || '').startsWith('error') ||
                                         document.documentElement.dataset.frame === 'ready', {timeout: 120000, polling: 100});
        [frame, shown, hidden] = await page.evaluate(() => {
          const m = document.getElementById('message');
          return [document.documentElement.dataset.frame, m.textContent, m.hidden || getComputedStyle(m).display === 'none'];
        });
      } catch (e) {
        frame = `(no frame state: ${e.message})`;
      }
      const ok = frame === `error: ${shown}` && !hidden && shown.includes(expected) && !shown.includes('\n');
      console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}: ${frame}`);
      if (ok) ++passed;
      else {
        ++failed;
        console.log(`     expected an error containing "${expected}" shown on the page`);
      }
      await page.close();
    }
  } finally {
    await browser.close();
    await server.close();
  }
  console.log(`${passed} passed, ${failed} failed`);
  if (failed) process.exit(1);
});
