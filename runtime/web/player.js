// The machtex browser player, a thin page over the blend modules: loads scene.glb (a `machtex
// export`), blends every view in texture space on the GPU (blend.js, the blend path the three.js
// plugin shares) and draws it with the pinhole camera (display.js, camera.js, player_view.js);
// player_controls.js has the panel and the gestures.
//
// URL parameters (docs/browser.md "Play in a browser"):
//   src=URL          the GLB (default scene.glb beside the page)
//   camera=NAME      render exactly this camera (a capture camera, or one of `cameras`)
//   cameras=URL      an extra camera file in the project's JSON (docs/cameras.md "Camera file (JSON)")
//   mode=fdi         nearest | linear | fdi | fdi-paper      weights=ulr | angular
//   k=2              cameras blended per texel, 1..8          width=0.3   fdi's transition width W
//   relief=on        on | off: march the asset's heights (EXTENSION.md "Relief"); on by default,
//                    and a file without heights plays as the bare proxy either way
//   size=WxH         the frame's size in pixels (default: the camera's, or the window)
//   ui=off           no overlay at all: the frame alone
// Loading order: as soon as the GLB's JSON, its proxy mesh and its fallback texture have arrived
// (the first bytes of the file's binary chunk), the proxy is drawn with the fallback texture
// (decoded by the browser) and document.documentElement.dataset.frame is `fallback`; the rest of
// the file arrives, its data images are decoded and checked, and when the first view-dependent
// frame is drawn, dataset.frame is `ready` (or, at any stage, `error: MESSAGE`, the message also
// on the page). window.machtexPlayer is a small hook for tests and benchmarks (info, readBlend,
// readFrame, benchmark); its times are milliseconds since navigation (performance.now()).

import {loadMachtexGlb, parseCameraJson, proxyByteEnd, readGlbHead, readMachtexProxy} from './mtex_gltf.js';
import {Blender, blendOptionError, checkLimits, defaultBlendOptions} from './blend.js';
import {clipMatrix, vec3} from './camera.js';
import {ProxyDisplay} from './display.js';
import {setUpGestures, setUpPanel} from './player_controls.js';
import {PlayerView} from './player_view.js';

const params = new URLSearchParams(location.search);
const showUi = params.get('ui') !== 'off';
const $ = (id) => document.getElementById(id);

function setFrame(state) {
  document.documentElement.dataset.frame = state;
}

// Set once the page shows an error: a fallback frame still on its way is not drawn over it.
let failed = false;

function showError(message) {
  failed = true;
  const box = $('message');
  box.textContent = message;
  box.hidden = false;
  $('progress').hidden = true;
  setFrame(`error: ${message}`);
  console.error(message);
}

// The loading bar; over the frame's bottom edge once the fallback frame is drawn ('fallback':
// the text then says that the frame shows the fallback texture).
let progressNote = '', progressShown = [0, ''];
function setProgress(fraction, text) {
  if (!showUi) return;
  progressShown = [fraction, text];
  $('progress').hidden = false;
  $('progress-bar').style.width = `${(100 * Math.max(0, Math.min(1, fraction))).toFixed(1)}%`;
  $('progress-text').textContent = `${progressNote}${text}`;
}

// fetch with progress; errors name the URL. `onPrefix(bytes)`, after each piece that arrives,
// sees the file's first bytes so far (a Uint8Array whose contents never change afterwards).
async function fetchBytes(url, onProgress, onPrefix = () => {}) {
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    throw new Error(`${url}: cannot be fetched (${e.message})`);
  }
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status} ${response.statusText}`.trim());
  const total = Number(response.headers.get('Content-Length')) || 0;
  if (!response.body) return new Uint8Array(await response.arrayBuffer()).buffer;
  const reader = response.body.getReader();
  let out = new Uint8Array(total || 1 << 20), received = 0;
  for (;;) {
    const {done, value} = await reader.read();
    if (done) break;
    if (received + value.length > out.length) {
      const grown = new Uint8Array(Math.max(2 * out.length, received + value.length));
      grown.set(out.subarray(0, received));
      out = grown;
    }
    out.set(value, received);
    received += value.length;
    onProgress(received, total);
    onPrefix(out.subarray(0, received));
  }
  return received === out.length ? out.buffer : out.buffer.slice(0, received);
}

// A watcher of the GLB's first bytes (fetchBytes' onPrefix) that calls `ready(proxy)` once,
// when the JSON, the proxy mesh and the fallback image are in (mtex_gltf.js readMachtexProxy).
// A file it cannot read that far is left to the whole file's load, which says what is wrong.
function proxyWatcher(name, ready) {
  let head = null, end = Infinity, done = false;
  return (prefix) => {
    if (done) return;
    try {
      if (!head) {
        head = readGlbHead(prefix, name);
        if (!head) return;
        end = head.binStart + proxyByteEnd(head.json);
      }
      if (prefix.length < end) return;
      done = true;
      const bin = prefix.subarray(head.binStart, Math.min(prefix.length, head.binStart + head.binLength));
      ready(readMachtexProxy(head.json, bin, name));
    } catch {
      done = true;
    }
  };
}

// The blend options: the export's defaults, then the URL's (docs/browser.md "Play in a browser").
function parseOptions(defaults) {
  const options = defaultBlendOptions(defaults);
  const take = (param, key, parse) => {
    const text = params.get(param);
    if (text === null) return;
    const value = parse(text);
    const error = blendOptionError(key, value, param, text);
    if (error) throw new Error(error);
    options[key] = value;
  };
  take('mode', 'mode', (t) => t);
  take('weights', 'weights', (t) => t);
  take('k', 'k', Number);
  take('width', 'fdiWidth', Number);
  const rText = params.get('relief');
  if (rText !== null && rText !== 'on' && rText !== 'off') throw new Error(`relief must be on or off, not '${rText}'`);
  options.relief = rText !== 'off';
  return options;
}

function parseSize() {
  const text = params.get('size');
  if (text === null) return null;
  const m = /^(\d+)x(\d+)$/.exec(text);
  if (!m || +m[1] < 1 || +m[2] < 1 || +m[1] > 8192 || +m[2] > 8192) throw new Error(`size must be WxH in pixels (1..8192), not '${text}'`);
  return [+m[1], +m[2]];
}

function rendererName(gl) {
  const debug = gl.getExtension('WEBGL_debug_renderer_info');
  return debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
}

function toBase64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function openContext(canvas) {
  const gl = canvas.getContext('webgl2', {antialias: false, alpha: false, premultipliedAlpha: false, preserveDrawingBuffer: true});
  if (!gl) throw new Error('This browser cannot run the machtex player: it has no WebGL2 (enable hardware acceleration, or use a current Chrome, Firefox or Safari).');
  if (!gl.getExtension('EXT_color_buffer_float'))
    throw new Error('This browser cannot run the machtex player: its WebGL2 cannot render to float textures (EXT_color_buffer_float is missing).');
  return gl;
}

const kBackground = [0.12, 0.12, 0.13, 1];

// Binds `target` (a framebuffer; null: the canvas), sets the viewport and clears it; returns the
// world -> clip matrix of `view` (player_view.js) for a width × height frame.
function beginFrame(gl, view, width, height, clear, target) {
  const v = view.current(width, height);
  gl.bindFramebuffer(gl.FRAMEBUFFER, target);
  gl.viewport(0, 0, width, height);
  gl.clearColor(...clear);
  gl.clearDepth(1);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  return clipMatrix(v.K, v.R, v.t, width, height, view.farFrom(v.center));
}

// The canvas at the frame's size (a fixed size shown at that many CSS pixels), before a draw.
function fitCanvas(canvas, view) {
  const fixed = view.fixedSize();
  if (fixed && !canvas.classList.contains('fixed')) {
    canvas.classList.add('fixed');
    canvas.style.width = `${fixed[0] / (window.devicePixelRatio || 1)}px`;
    canvas.style.height = `${fixed[1] / (window.devicePixelRatio || 1)}px`;
  }
  const [w, h] = view.frameSize();
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  return [w, h];
}

// The page's state once the asset is loaded: the blender (blend.js) and the drawer (display.js)
// over one context, the camera (player_view.js) and the blend options.
class Player {
  // `display`: the ProxyDisplay that drew the fallback frame, if one did (else one is made).
  constructor({gl, canvas, data, options, view, display = null}) {
    Object.assign(this, {gl, canvas, data, options, view});
    this.showUi = showUi;
    this.showFrusta = false;
    this.lines = null;  // the frusta's segments, kept to upload again after a lost context
    this.stats = {views: 0, totalMs: 0, lastMs: 0, restores: 0};
    this.pending = false;
    this.lost = false;
    this.createGlObjects(display);
  }

  // Everything the player keeps on the GPU, from the decoded asset: made at load and again after
  // a lost context is restored.
  createGlObjects(display = null) {
    this.blender = new Blender(this.gl, this.data);
    this.display = display || new ProxyDisplay(this.gl, this.data.mesh);
    try {
      if (this.data.volume) this.display.setVolume(this.data.volume);  // the grid's index (volume.js)
    } catch (e) {
      this.dispose();  // the blender and the drawer made above
      throw e;
    }
    if (this.lines) this.display.setLines(this.lines);
  }

  setLines(points) {
    this.lines = points;
    this.display.setLines(points);
  }

  // The browser took the context away (a GPU reset, too many contexts): its objects are gone with
  // it, and nothing is drawn until it is restored.
  contextLost() {
    this.lost = true;
    this.blender = null;
    this.display = null;
  }

  // A restored context is a new one: its extensions enabled and the asset uploaded again from
  // what was decoded at load; the frame drawn as before.
  contextRestored() {
    if (!this.gl.getExtension('EXT_color_buffer_float'))
      throw new Error('the restored WebGL2 context cannot render to float textures (EXT_color_buffer_float is missing)');
    this.createGlObjects();
    this.lost = false;
    this.stats.restores += 1;
    this.render();
  }

  // Frees every GL object the player made (the blender's and the drawer's).
  dispose() {
    if (this.blender) this.blender.dispose();
    if (this.display) this.display.dispose();
    this.blender = null;
    this.display = null;
  }

  // Re-blends when the viewer or the options changed since the last blend; true if it did.
  blendIfNeeded(viewer) {
    if (this.blender.holds(this.blender.defaultView, viewer, this.options)) return false;
    const ms = this.blender.blend(viewer, this.options);
    this.stats.views += 1;
    this.stats.totalMs += ms;
    this.stats.lastMs = ms;
    return true;
  }

  // Draws the frame into `target` (a framebuffer; null: the canvas), blending first if needed.
  drawFrame(width, height, {coverageAlpha = false, clear = kBackground, target = null} = {}) {
    this.blendIfNeeded(this.view.current(width, height).center);
    const clip = beginFrame(this.gl, this.view, width, height, clear, target);
    this.display.draw(this.blender.defaultView.texture, clip, {coverageAlpha});
    if (this.showFrusta) this.display.drawLines(clip, [1.0, 0.75, 0.2, 1]);
  }

  render() {
    this.pending = false;
    if (!this.blender) return;  // a lost context, or disposed
    const [w, h] = fitCanvas(this.canvas, this.view);
    this.drawFrame(w, h);
    this.updateStats();
  }

  requestRender() {
    if (!this.pending) {
      this.pending = true;
      requestAnimationFrame(() => this.render());
    }
  }

  updateStats() {
    if (!showUi) return;
    const {data, stats} = this;
    const relief = data.relief ? (this.blender.reliefOn(this.options) ? ', relief on' : ', relief off') : '';
    const layout = data.volume ? `${data.texelCount.toLocaleString('en')} voxels` : `${data.atlas.width}×${data.atlas.height} atlas`;
    $('stats').textContent = `blend${relief} ${stats.lastMs.toFixed(1)} ms/view (mean ${(stats.totalMs / Math.max(stats.views, 1)).toFixed(1)} over ${stats.views}) · ` +
        `${layout}, ${data.sampleCount.toLocaleString('en')} samples, ${data.cameras.length} cameras`;
  }

  // The frame, sRGB RGBA8, top row first; alpha 255 where the pixel shows a seen texel, 128
  // where the proxy is drawn otherwise, 0 on the background.
  readFrame() {
    const gl = this.gl;
    const [w, h] = this.view.frameSize();
    const fbo = gl.createFramebuffer(), colour = gl.createRenderbuffer(), depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, colour);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, w, h);
    gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, colour);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
    this.drawFrame(w, h, {coverageAlpha: true, clear: [0, 0, 0, 0], target: fbo});
    const pixels = new Uint8Array(4 * w * h), flipped = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    for (let y = 0; y < h; ++y) flipped.set(pixels.subarray((h - 1 - y) * 4 * w, (h - y) * 4 * w), y * 4 * w);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fbo);
    gl.deleteRenderbuffer(colour);
    gl.deleteRenderbuffer(depth);
    return {width: w, height: h, base64: toBase64(flipped)};
  }

  // Blends `views` views with the viewer moved a little each time (every one a real re-blend)
  // and returns the mean milliseconds per view, the GPU work included.
  benchmark(views = 20) {
    const base = this.view.current(...this.view.frameSize()).center, d = this.view.diagonal;
    const times = [];
    for (let i = 0; i < views; ++i) {
      const viewer = vec3.add(base, [0.01 * d * Math.sin(i), 0.01 * d * Math.cos(i), 0]);
      times.push(this.blender.blend(viewer, this.options));
    }
    this.blender.defaultView.viewer = null;
    this.render();
    const each = times.slice();
    times.sort((a, b) => a - b);
    return {views, meanMs: times.reduce((s, t) => s + t, 0) / views, medianMs: times[views >> 1], minMs: times[0], ms: each};
  }
}

// window.machtexPlayer: a small hook for tests and benchmarks. `stages`: ms since navigation
// (performance.now()) at each loading stage: script (player.js starts), fallbackFrame (drawn;
// absent where the file could not be read early), fetched, decoded, uploaded, viewFrame (the first
// view-dependent frame drawn).
function testHooks(player, {extra, stages}) {
  const {gl, data} = player;
  const fallbackFrameMs = stages.fallbackFrame ?? null, viewFrameMs = stages.viewFrame;
  return {
    fallbackFrameMs,
    viewFrameMs,
    info: () => ({
      atlas: data.atlas, encoding: data.encoding, sampleCount: data.sampleCount, texelCount: data.texelCount,
      cameras: data.cameras.map((c) => c.name), extraCameras: extra.map((c) => c.name), options: {...player.options},
      frame: player.view.frameSize(), blendMs: player.stats.lastMs, views: player.stats.views, fallbackFrameMs, viewFrameMs, stages,
      renderer: rendererName(gl), hasRelief: Boolean(data.relief), relief: player.blender ? player.blender.reliefOn(player.options) : null,
      restores: player.stats.restores,
      volume: data.volume ? {origin: data.volume.origin, voxelSize: data.volume.voxelSize, reach: data.volume.reach,
                             brickCount: data.volume.brickCount} : null,
      maxTextureSize: gl.getParameter(gl.MAX_TEXTURE_SIZE),
    }),
    // The blended view texture after the gutter pass, float32 RGBA (alpha = state), row 0 first.
    readBlend: () => ({width: data.atlas.width, height: data.atlas.height, blendMs: player.stats.lastMs,
                       base64: toBase64(new Uint8Array(player.blender.readBlend().buffer))}),
    readFrame: () => player.readFrame(),
    dispose: () => player.dispose(),
    benchmark: (views) => player.benchmark(views),
    // Changes the blend options ({mode, weights, k, fdiWidth, relief}) and draws the frame again.
    setOptions: (changes) => {
      Object.assign(player.options, changes);
      player.render();
      gl.finish();
      return player.stats.lastMs;
    },
  };
}

// A lost context (the default prevented, so that the browser may restore it) says so on the page
// (data-frame `lost`) until it is restored; then the frame is drawn again and the page is `ready`.
// The GL objects are freed when the page goes away for good.
function watchContext(player, canvas) {
  canvas.addEventListener('webglcontextlost', (e) => {
    e.preventDefault();
    player.contextLost();
    setFrame('lost');
    if (showUi) $('status').textContent = 'the WebGL context was lost: waiting for the browser to restore it';
  });
  canvas.addEventListener('webglcontextrestored', () => {
    try {
      player.contextRestored();
      player.gl.finish();
      if (showUi) $('status').textContent = 'the WebGL context was restored';
      setFrame('ready');
    } catch (e) {
      showError(e && e.message ? e.message : String(e));
    }
  });
  window.addEventListener('pagehide', (e) => {
    if (!e.persisted) player.dispose();
  });
}

// The capture cameras, then those of the extra camera file that do not share a name with one.
const allCameras = (own, extra) => [...own, ...extra.filter((c) => !own.some((d) => d.name === c.name))];

// The fallback texture of an atlas asset, decoded by the browser off the main thread; null where
// it is not the atlas's size. A volume asset's fallback is its mesh's vertex colours: no image.
async function fallbackBitmap(proxy) {
  if (proxy.isVolume) return {close: () => {}};
  const image = await createImageBitmap(new Blob([proxy.fallbackPng], {type: 'image/png'}),
                                        {colorSpaceConversion: 'none', premultiplyAlpha: 'none'});
  if (image.width === proxy.atlas.width && image.height === proxy.atlas.height) return image;
  image.close();
  return null;
}

// The fallback frame: the proxy drawn with the glTF's own material (EXTENSION.md "Fallback
// texture"; a volume asset's vertex colours), while the rest of the file arrives and
// its data images are decoded. Returns {view, display} for the player to go on with, or null
// where nothing was drawn (a camera or size it cannot show yet, an image the browser does not
// decode): the whole file's load then says what is wrong, if anything.
async function drawFallback(gl, canvas, proxy, {size, extraPromise, stages}) {
  if (typeof createImageBitmap !== 'function' || checkLimits(gl, {atlas: proxy.atlas, samplePages: 0})) return null;
  let display = null;
  try {
    const image = await fallbackBitmap(proxy);
    const wanted = params.get('camera');
    const start = wanted === null ? null : allCameras(proxy.cameras, await extraPromise).find((c) => c.name === wanted);
    if (failed || start === undefined || !image) {
      if (image) image.close();
      return null;
    }
    const view = new PlayerView(proxy, {size, bare: !showUi, start, canvas});
    display = new ProxyDisplay(gl, proxy.mesh);
    display.setFallback(image);
    image.close();
    const [w, h] = fitCanvas(canvas, view);
    display.drawFallback(beginFrame(gl, view, w, h, kBackground, null));
    gl.finish();
    stages.fallbackFrame = performance.now();
    if (showUi) {
      progressNote = 'the fallback texture (not view-dependent) · ';
      $('progress').classList.add('below');
      setProgress(...progressShown);
    }
    setFrame('fallback');
    return {view, display};
  } catch {
    if (display) display.dispose();
    return null;
  }
}

// Fetches and decodes the GLB (and the extra camera file), URL errors first; the fallback frame
// as soon as the file's first bytes allow (drawFallback). `fallback.promise` is that frame's.
async function load(gl, canvas, size, stages, fallback) {
  const mark = (name) => { stages[name] = performance.now(); };
  parseOptions({});  // URL errors first, before the download
  const src = params.get('src') || 'scene.glb';
  const camerasUrl = params.get('cameras');
  setProgress(0, `loading ${src}`);
  const extraPromise = camerasUrl ? fetchBytes(camerasUrl, () => {}).then((b) => parseCameraJson(new TextDecoder().decode(b), camerasUrl)) : Promise.resolve([]);
  extraPromise.catch(() => {});  // reported where it is awaited, after the GLB's own errors
  const watch = proxyWatcher(src, (proxy) => {
    fallback.promise = drawFallback(gl, canvas, proxy, {size, extraPromise: extraPromise.catch(() => []), stages});
  });
  const buffer = await fetchBytes(src, (got, total) =>
    setProgress(total ? 0.7 * got / total : 0.35, `loading ${src}: ${(got / 1048576).toFixed(1)}${total ? ` of ${(total / 1048576).toFixed(1)}` : ''} MB`), watch);
  mark('fetched');
  // The GPU's limits are checked on the extension's sizes, before anything is decoded.
  const data = await loadMachtexGlb(buffer, src, (f) => setProgress(0.7 + 0.25 * f, 'decoding the data images'),
                                    (sizes) => checkLimits(gl, sizes));
  mark('decoded');
  const extra = await extraPromise;
  const cameras = allCameras(data.cameras, extra);
  const wanted = params.get('camera');
  let start = null;
  if (wanted !== null) {
    start = cameras.find((c) => c.name === wanted);
    if (!start) throw new Error(`unknown camera '${wanted}': ${src} has ${data.cameras.map((c) => c.name).join(', ')}${camerasUrl ? `; ${camerasUrl} has ${extra.length} more` : ''}`);
  }
  return {src, data, extra, cameras, start, early: await fallback.promise};
}

async function main(fallback) {
  const stages = {script: performance.now()};
  setFrame('loading');
  if (!showUi) document.body.classList.add('bare');
  const canvas = $('view');
  const gl = openContext(canvas);
  const size = parseSize();
  const {src, data, extra, cameras, start, early} = await load(gl, canvas, size, stages, fallback);
  const options = parseOptions(data.defaults);
  setProgress(0.97, 'uploading to the GPU');
  let view;
  if (early) {
    view = early.view;
    view.data = data;
  } else {
    view = new PlayerView(data, {size, bare: !showUi, start, canvas});
  }
  const player = new Player({gl, canvas, data, options, view, display: early && early.display});
  stages.uploaded = performance.now();
  if (showUi) setUpPanel(player, cameras);
  setUpGestures(player, canvas);
  watchContext(player, canvas);

  // The first view-dependent frame, synchronously, then the page is ready.
  player.render();
  gl.finish();
  player.display.dropFallback();
  $('progress').hidden = true;
  stages.viewFrame = performance.now();
  if (showUi) {
    const at = (ms) => `${(ms / 1000).toFixed(2)} s`;
    $('status').textContent = `${src}: ${early ? `the fallback texture after ${at(stages.fallbackFrame)}, ` : ''}the view-dependent frame after ${at(stages.viewFrame)}`;
  }
  window.machtexPlayer = testHooks(player, {extra, stages});
  setFrame('ready');
}

// An error at any stage is one line on the page, over the fallback frame if it was drawn (whose
// GL objects are then freed).
const fallback = {promise: Promise.resolve(null)};
main(fallback).catch((e) => {
  showError(e && e.message ? e.message : String(e));
  fallback.promise.then((early) => early && early.display.dispose());
});

