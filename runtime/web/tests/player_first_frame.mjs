// The standalone player's loading order (docs/browser.md "Play in a browser"): the proxy drawn
// with the GLB's fallback texture as soon as the file's first bytes are in (data-frame
// `fallback`), then the view-dependent frame (`ready`). A recorder installed before the page
// loads keeps every change of data-frame, in order, with the canvas's pixels at that moment
// (WebGL's drawing buffer, preserved). Checked: the export puts the proxy and the fallback image
// before the data images (EXTENSION.md "Fallback texture"; a volume asset's fallback blend, its
// `fallback.image`, likewise); at a capture camera without the UI:
//   - the states: loading, fallback, ready, nothing else, and the hook's two times in that order;
//   - the fallback frame against the fallback texture on the mesh: the GLB's fallback PNG (png.js)
//     drawn here on the proxy through the camera (perspective-correct uv, bilinear in linear
//     light, clamped to the edges: the glTF's sampler), PSNR >= 40 dB over the pixels the
//     proxy covers away from its silhouette, and the background where it does not (a volume
//     asset's mesh: its COLOR_0, perspective-correct in linear light);
//   - the ready frame on the canvas is, byte for byte over the proxy, the frame readFrame() returns
//     (the one dump.mjs hands test_web, which compares it with `machtex render`), and not the
//     fallback frame;
// with the UI: the page says it is loading while the fallback frame shows, and not once the
// view-dependent frame does; and a GLB whose data image is corrupt (its fallback intact): the
// fallback frame, then the error as one line on the page. Times are printed, never asserted.
//
//   node player_first_frame.mjs --export DIR --data DIR --cameras REL --camera NAME --out DIR

import fs from 'node:fs';
import path from 'node:path';
import {intrinsicsFor} from '../camera.js';
import {parseCameraJson, proxyByteEnd, readGlbHead, readMachtexProxy} from '../mtex_gltf.js';
import {decodePng} from '../png.js';
import {launchBrowser, parseArgs, run, serve} from './lib.mjs';

// Runs in the page before its scripts: every data-frame state in order, with the time since
// navigation, the canvas's pixels (RGBA8, bottom row first) for `fallback` and `ready`, and the
// loading bar's text where it shows.
function recordFrames() {
  window.machtexFrames = [];
  new MutationObserver((records) => {
    const now = document.documentElement.dataset.frame;
    // States set within one task reach one callback: all but the last through oldValue.
    const states = [...records.slice(1).map((r) => r.oldValue), now];
    for (const state of states.slice(0, -1)) window.machtexFrames.push({state, ms: performance.now()});
    const entry = {state: now, ms: performance.now()};
    const canvas = document.getElementById('view');
    if (now === 'fallback' || now === 'ready') {
      const gl = canvas.getContext('webgl2'), bound = gl.getParameter(gl.READ_FRAMEBUFFER_BINDING);
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
      entry.width = canvas.width;
      entry.height = canvas.height;
      entry.pixels = new Uint8Array(4 * canvas.width * canvas.height);
      gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, entry.pixels);
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, bound);
    }
    const progress = document.getElementById('progress');
    entry.progress = progress && !progress.hidden ? progress.textContent : null;
    window.machtexFrames.push(entry);
  }).observe(document, {attributes: true, subtree: true, attributeFilter: ['data-frame'], attributeOldValue: true});
}

// The recorded states, the pixels as base64 of top-row-first RGBA8.
async function recorded(page) {
  return page.evaluate(() => window.machtexFrames.map((e) => {
    if (!e.pixels) return e;
    const row = 4 * e.width, flipped = new Uint8Array(e.pixels.length);
    for (let y = 0; y < e.height; ++y) flipped.set(e.pixels.subarray((e.height - 1 - y) * row, (e.height - y) * row), y * row);
    let s = '';
    for (let i = 0; i < flipped.length; i += 0x8000) s += String.fromCharCode.apply(null, flipped.subarray(i, i + 0x8000));
    return {...e, pixels: btoa(s)};
  }));
}

const srgbToLinear = (c) => (c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4);
const linearToSrgb = (l) => (l <= 0.0031308 ? 12.92 * l : 1.055 * l ** (1 / 2.4) - 0.055);

// The proxy's vertex attribute `values` (`n` per vertex) at every pixel centre of a width × height
// frame through camera (K, R, t): the nearest triangle's, perspective-correct. Returns
// {values (Float64Array, n per pixel), covered (Uint8Array, 1 where the proxy is)}.
function rasterise(mesh, values, n, K, R, t, width, height) {
  const [fx, fy, cx, cy, skew] = K;
  const {positions: P, indices} = mesh;
  const project = (i) => {
    const X = [P[3 * i], P[3 * i + 1], P[3 * i + 2]];
    const c = [0, 1, 2].map((r) => R[3 * r] * X[0] + R[3 * r + 1] * X[1] + R[3 * r + 2] * X[2] + t[r]);
    if (!(c[2] > 0.01)) throw new Error(`vertex ${i} is not in front of the camera: this check draws whole triangles only`);
    return {u: (fx * c[0] + skew * c[1]) / c[2] + cx, v: fy * c[1] / c[2] + cy, z: c[2], a: values.subarray(n * i, n * i + n)};
  };
  const depth = new Float64Array(width * height).fill(Infinity);
  const out = new Float64Array(n * width * height), covered = new Uint8Array(width * height);
  for (let f = 0; f < indices.length; f += 3) {
    const [a, b, c] = [indices[f], indices[f + 1], indices[f + 2]].map(project);
    const area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
    if (area === 0) continue;
    const x0 = Math.max(0, Math.floor(Math.min(a.u, b.u, c.u))), x1 = Math.min(width - 1, Math.ceil(Math.max(a.u, b.u, c.u)));
    const y0 = Math.max(0, Math.floor(Math.min(a.v, b.v, c.v))), y1 = Math.min(height - 1, Math.ceil(Math.max(a.v, b.v, c.v)));
    for (let y = y0; y <= y1; ++y)
      for (let x = x0; x <= x1; ++x) {
        const px = x + 0.5, py = y + 0.5;
        const wa = ((b.u - px) * (c.v - py) - (b.v - py) * (c.u - px)) / area;
        const wb = ((c.u - px) * (a.v - py) - (c.v - py) * (a.u - px)) / area;
        const wc = 1 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const inv = wa / a.z + wb / b.z + wc / c.z, z = 1 / inv, p = y * width + x;
        if (z >= depth[p]) continue;
        depth[p] = z;
        covered[p] = 1;
        for (let k = 0; k < n; ++k) out[n * p + k] = (wa * a.a[k] / a.z + wb * b.a[k] / b.z + wc * c.a[k] / c.z) * z;
      }
  }
  return {values: out, covered};
}

// The proxy drawn as a glTF viewer shows it, through camera (K, R, t) into width × height pixels:
// with `texture` (png.js's decoded fallback) at the perspective-correct uv, bilinear in linear
// light with its edges clamped; or, for a volume asset's mesh (mesh.colours), its COLOR_0
// interpolated in linear light; encoded to sRGB. Returns {rgb (Uint8Array, 3 per pixel), covered}.
function drawFallbackHere(mesh, texture, K, R, t, width, height) {
  const volume = Boolean(mesh.colours);
  const {values, covered} = rasterise(mesh, volume ? mesh.colours : mesh.uvs, volume ? 3 : 2, K, R, t, width, height);
  const {width: W, height: H, channels, data} = texture;
  const lin = Float64Array.from({length: 256}, (_, i) => srgbToLinear(i / 255));
  const rgb = new Uint8Array(3 * width * height);
  const clampX = (i) => Math.min(W - 1, Math.max(0, i)), clampY = (i) => Math.min(H - 1, Math.max(0, i));
  const encode = (l) => Math.round(255 * linearToSrgb(Math.min(1, Math.max(0, l))));
  for (let p = 0; p < width * height; ++p) {
    if (!covered[p]) continue;
    if (volume) {
      for (let ch = 0; ch < 3; ++ch) rgb[3 * p + ch] = encode(values[3 * p + ch]);
      continue;
    }
    const tx = values[2 * p] * W - 0.5, ty = values[2 * p + 1] * H - 0.5;
    const ix = Math.floor(tx), iy = Math.floor(ty), ax = tx - ix, ay = ty - iy;
    for (let ch = 0; ch < 3; ++ch) {
      const at = (x, y) => lin[data[channels * (clampY(y) * W + clampX(x)) + ch]];
      rgb[3 * p + ch] = encode((1 - ay) * ((1 - ax) * at(ix, iy) + ax * at(ix + 1, iy)) + ay * ((1 - ax) * at(ix, iy + 1) + ax * at(ix + 1, iy + 1)));
    }
  }
  return {rgb, covered};
}

// A pixel whose 3 × 3 neighbourhood is all covered or all uncovered (not on the silhouette).
function awayFromEdge(covered, width, height, p) {
  const x = p % width, y = (p - x) / width;
  for (let dy = -1; dy <= 1; ++dy)
    for (let dx = -1; dx <= 1; ++dx) {
      const qx = x + dx, qy = y + dy;
      if (qx < 0 || qy < 0 || qx >= width || qy >= height || covered[qy * width + qx] !== covered[p]) return false;
    }
  return true;
}

run(async () => {
  const args = parseArgs();
  for (const key of ['export', 'data', 'cameras', 'camera', 'out'])
    if (typeof args[key] !== 'string') throw new Error(`--${key} is required`);
  fs.mkdirSync(args.out, {recursive: true});
  const glb = fs.readFileSync(path.join(args.export, 'scene.glb'));
  const bytes = new Uint8Array(glb.buffer, glb.byteOffset, glb.byteLength);
  const head = readGlbHead(bytes, 'scene.glb');
  const proxy = readMachtexProxy(head.json, bytes.subarray(head.binStart, head.binStart + head.binLength), 'scene.glb');
  const texture = await decodePng(proxy.fallbackPng, 'the fallback texture');
  const camerasFile = path.join(args.data, args.cameras);
  const camera = [...proxy.cameras, ...parseCameraJson(fs.readFileSync(camerasFile, 'utf8'), camerasFile)].find((c) => c.name === args.camera);
  if (!camera) throw new Error(`no camera ${args.camera} in the GLB or ${camerasFile}`);
  const proxyEnd = proxyByteEnd(head.json);
  console.log(`scene.glb: ${glb.length} bytes; the fallback frame needs its first ${head.binStart + proxyEnd}`);
  // A corrupt texel table (the data image after the fallback), as player_errors.mjs makes it.
  const texels = head.json.bufferViews[head.json.images[head.json.extensions.MACHTEX_view_dependent.images.texels].bufferView];
  const corrupt = Buffer.from(glb);
  corrupt[head.binStart + (texels.byteOffset || 0) + Math.floor(texels.byteLength / 2)] ^= 0x5a;
  fs.writeFileSync(path.join(args.out, 'corrupt.glb'), corrupt);

  const server = await serve({'/': args.export, '/data/': args.data, '/bad/': args.out});
  const browser = await launchBrowser();
  const results = [];
  const check = (what, ok, detail) => {
    results.push(ok);
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail === undefined ? '' : `: ${JSON.stringify(detail)}`}`);
  };
  // The export's layout (EXTENSION.md "Fallback texture"): the proxy and the fallback image before
  // every data image in the binary chunk.
  const ext = head.json.extensions.MACHTEX_view_dependent;
  const fallbackIndex = ext.volume ? ext.fallback.image
    : head.json.textures[head.json.materials[0].pbrMetallicRoughness.baseColorTexture.index].source;
  const firstData = Math.min(...head.json.images.filter((_, i) => i !== fallbackIndex)
    .map((image) => head.json.bufferViews[image.bufferView].byteOffset || 0));
  check('the GLB has the proxy and the fallback image before every data image', proxyEnd <= firstData,
        {proxyEnd, firstDataImage: firstData, binary: head.binLength});
  // Opens the player with `query` and waits for `ready` or an error; the recorded states.
  const open = async (query) => {
    const page = await browser.newPage();
    const logs = [];
    page.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
    page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));
    await page.evaluateOnNewDocument(recordFrames);
    await page.goto(`${server.url}/index.html?${query}`, {waitUntil: 'domcontentloaded'});
    await page.waitForFunction(() => {
      const f = document.documentElement.dataset.frame;
      return f === 'ready' || (f && f.startsWith('error'));
    }, {timeout: 300000, polling: 100});
    return {page, logs, frames: await recorded(page)};
  };
  try {
    const cams = `cameras=${encodeURIComponent(`/data/${args.cameras}`)}`;
    const {page, logs, frames} = await open(`camera=${encodeURIComponent(args.camera)}&${cams}&ui=off`);
    const states = frames.map((f) => f.state);
    check('data-frame: loading, then fallback, then ready', states.join(',') === 'loading,fallback,ready', states);
    const hook = await page.evaluate(() => ({fallback: window.machtexPlayer.fallbackFrameMs, view: window.machtexPlayer.viewFrameMs,
                                             stages: window.machtexPlayer.info().stages}));
    check('the hook: the fallback frame before the view-dependent one', hook.fallback > 0 && hook.fallback < hook.view, hook);
    const ms = (v) => (typeof v === 'number' ? `${v.toFixed(0)} ms` : '(none)');
    console.log(`     times since navigation: the fallback frame ${ms(hook.fallback)}, the view-dependent frame ${ms(hook.view)}; ` +
                `stages ${Object.entries(hook.stages).map(([k, v]) => `${k} ${ms(v)}`).join(', ')}`);

    const fallback = frames.find((f) => f.state === 'fallback' && f.pixels);
    const ready = frames.find((f) => f.state === 'ready' && f.pixels);
    if (!fallback || !ready) throw new Error(`no pixels recorded at the fallback or the ready frame\n${logs.join('\n')}`);
    const {width, height} = fallback;
    const shown = Buffer.from(fallback.pixels, 'base64');
    fs.writeFileSync(path.join(args.out, 'fallback_frame.rgba'), shown);
    const K = intrinsicsFor(camera, width, height);
    const expected = drawFallbackHere(proxy.mesh, texture, K, camera.R, camera.t, width, height);
    const background = [31, 31, 33];  // player.js kBackground, sRGB bytes
    let inside = 0, sq = 0, outside = 0, notBackground = 0, near = 0;
    for (let p = 0; p < width * height; ++p) {
      if (!awayFromEdge(expected.covered, width, height, p)) continue;
      if (expected.covered[p]) {
        ++inside;
        for (let c = 0; c < 3; ++c) {
          const d = shown[4 * p + c] - expected.rgb[3 * p + c];
          sq += d * d;
          if (Math.abs(d) <= 2) ++near;
        }
      } else {
        ++outside;
        if (shown[4 * p] !== background[0] || shown[4 * p + 1] !== background[1] || shown[4 * p + 2] !== background[2]) ++notBackground;
      }
    }
    const psnr = 10 * Math.log10(255 * 255 / Math.max(sq / (3 * inside), 1e-12));
    check('the fallback frame covers a fair part of the frame', inside > 0.1 * width * height,
          {frame: [width, height], proxyPixels: inside});
    check('the fallback frame is the fallback texture on the mesh (PSNR >= 40 dB away from the silhouette)', psnr >= 40,
          {psnr: Number(psnr.toFixed(2)), within2: Number((near / (3 * inside)).toFixed(5))});
    check('the fallback frame shows the background off the proxy', notBackground === 0, {outside, notBackground});

    const frame = await page.evaluate(() => window.machtexPlayer.readFrame());
    const read = Buffer.from(frame.base64, 'base64'), onScreen = Buffer.from(ready.pixels, 'base64');
    let proxyPixels = 0, differ = 0, changed = 0;
    for (let p = 0; p < width * height; ++p) {
      if (read[4 * p + 3] === 0) continue;
      ++proxyPixels;
      let d = 0, f = 0;
      for (let c = 0; c < 3; ++c) {
        d = Math.max(d, Math.abs(read[4 * p + c] - onScreen[4 * p + c]));
        f = Math.max(f, Math.abs(onScreen[4 * p + c] - shown[4 * p + c]));
      }
      if (d > 0) ++differ;
      if (f > 2) ++changed;
    }
    check('the ready frame on the canvas is readFrame()\'s view-dependent frame', frame.width === width && frame.height === height &&
          proxyPixels > 0.1 * width * height && differ === 0, {proxyPixels, differ});
    check('the view-dependent frame replaced the fallback frame', changed > 0, {pixelsChangedBeyond2: changed});
    const errors = logs.filter((l) => l.startsWith('error') || l.startsWith('pageerror'));
    check('no console error', errors.length === 0, errors);
    await page.close();

    // With the UI: the loading bar says so over the fallback frame, and goes with the view.
    const ui = await open(`camera=${encodeURIComponent(args.camera)}&${cams}`);
    const uiFallback = ui.frames.find((f) => f.state === 'fallback'), uiReady = ui.frames.find((f) => f.state === 'ready');
    check('with the UI, the page says it is loading while the fallback frame shows',
          Boolean(uiFallback && uiFallback.progress && /fallback/.test(uiFallback.progress) && /loading|decoding/.test(uiFallback.progress)),
          uiFallback && uiFallback.progress);
    check('with the UI, no loading bar once the view-dependent frame shows', Boolean(uiReady) && uiReady.progress === null);
    await ui.page.close();

    // A corrupt data image: the fallback frame, then the error on one line.
    const bad = await open('src=bad/corrupt.glb');
    const message = await bad.page.evaluate(() => {
      const m = document.getElementById('message');
      return {text: m.textContent, hidden: m.hidden};
    });
    const badStates = bad.frames.map((f) => f.state);
    check('a corrupt data image: the fallback frame, then the error on one line',
          badStates.length === 3 && badStates[1] === 'fallback' && badStates[2] === `error: ${message.text}` && !message.hidden &&
          message.text.includes('images.texels') && !message.text.includes('\n'), badStates);
    await bad.page.close();
  } finally {
    await browser.close();
    await server.close();
  }
  const failed = results.filter((ok) => !ok).length;
  console.log(`${results.length - failed} passed, ${failed} failed`);
  if (failed) process.exit(1);
});
