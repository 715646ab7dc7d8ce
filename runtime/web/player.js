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
// When the first frame is drawn, document.documentElement.dataset.frame is `ready` (or
// `error: MESSAGE`, the message also on the page). window.machtexPlayer is a small hook for
// tests and benchmarks (readBlend, readFrame, benchmark).

import {loadMachtexGlb, parseCameraJson} from './mtex_gltf.js';
import {Blender, blendOptionError, checkLimits, defaultBlendOptions} from './blend.js';
import {clipMatrix, vec3} from './camera.js';
import {ProxyDisplay} from './display.js';
import {setUpGestures, setUpPanel} from './player_controls.js';
import {PlayerView} from './player_view.js';

const params = new URLSearchParams(location.search);
const showUi = params.get('ui') !== 'off';
const $ = (id) => document.getElementById(id);
const t0 = performance.now();

function setFrame(state) {
  document.documentElement.dataset.frame = state;
}

function showError(message) {
  const box = $('message');
  box.textContent = message;
  box.hidden = false;
  $('progress').hidden = true;
  setFrame(`error: ${message}`);
  console.error(message);
}

function setProgress(fraction, text) {
  if (!showUi) return;
  $('progress').hidden = false;
  $('progress-bar').style.width = `${(100 * Math.max(0, Math.min(1, fraction))).toFixed(1)}%`;
  $('progress-text').textContent = text;
}

// fetch with progress; errors name the URL.
async function fetchBytes(url, onProgress) {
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
  const parts = [];
  let received = 0;
  for (;;) {
    const {done, value} = await reader.read();
    if (done) break;
    parts.push(value);
    received += value.length;
    onProgress(received, total);
  }
  const out = new Uint8Array(received);
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out.buffer;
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

// The page's state once the asset is loaded: the blender (blend.js) and the drawer (display.js)
// over one context, the camera (player_view.js) and the blend options.
class Player {
  constructor({gl, canvas, data, options, view}) {
    Object.assign(this, {gl, canvas, data, options, view});
    this.showUi = showUi;
    this.showFrusta = false;
    this.lines = null;  // the frusta's segments, kept to upload again after a lost context
    this.stats = {views: 0, totalMs: 0, lastMs: 0, restores: 0};
    this.pending = false;
    this.lost = false;
    this.createGlObjects();
  }

  // Everything the player keeps on the GPU, from the decoded asset: made at load and again after
  // a lost context is restored.
  createGlObjects() {
    this.blender = new Blender(this.gl, this.data);
    this.display = new ProxyDisplay(this.gl, this.data.mesh);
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
  drawFrame(width, height, {coverageAlpha = false, clear = [0.12, 0.12, 0.13, 1], target = null} = {}) {
    const gl = this.gl;
    const view = this.view.current(width, height);
    this.blendIfNeeded(view.center);
    gl.bindFramebuffer(gl.FRAMEBUFFER, target);
    const clip = clipMatrix(view.K, view.R, view.t, width, height, this.view.farFrom(view.center));
    gl.viewport(0, 0, width, height);
    gl.clearColor(...clear);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    this.display.draw(this.blender.defaultView.texture, clip, {coverageAlpha});
    if (this.showFrusta) this.display.drawLines(clip, [1.0, 0.75, 0.2, 1]);
  }

  render() {
    this.pending = false;
    if (!this.blender) return;  // a lost context, or disposed
    const [w, h] = this.view.frameSize();
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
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
    $('stats').textContent = `blend${relief} ${stats.lastMs.toFixed(1)} ms/view (mean ${(stats.totalMs / Math.max(stats.views, 1)).toFixed(1)} over ${stats.views}) · ` +
        `${data.atlas.width}×${data.atlas.height} atlas, ${data.sampleCount.toLocaleString('en')} samples, ${data.cameras.length} cameras`;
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

// window.machtexPlayer: a small hook for tests and benchmarks.
function testHooks(player, {extra, stages, firstFrameMs}) {
  const {gl, data} = player;
  return {
    firstFrameMs,
    info: () => ({
      atlas: data.atlas, encoding: data.encoding, sampleCount: data.sampleCount, texelCount: data.texelCount,
      cameras: data.cameras.map((c) => c.name), extraCameras: extra.map((c) => c.name), options: {...player.options},
      frame: player.view.frameSize(), blendMs: player.stats.lastMs, views: player.stats.views, firstFrameMs, stages,
      renderer: rendererName(gl), hasRelief: Boolean(data.relief), relief: player.blender ? player.blender.reliefOn(player.options) : null,
      restores: player.stats.restores,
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

// Fetches and decodes the GLB (and the extra camera file), URL errors first.
async function load(gl, stages) {
  const mark = (name) => { stages[name] = performance.now() - t0; };
  parseOptions({});  // URL errors first, before the download
  const src = params.get('src') || 'scene.glb';
  const camerasUrl = params.get('cameras');
  setProgress(0, `loading ${src}`);
  const extraPromise = camerasUrl ? fetchBytes(camerasUrl, () => {}).then((b) => parseCameraJson(new TextDecoder().decode(b), camerasUrl)) : Promise.resolve([]);
  extraPromise.catch(() => {});  // reported where it is awaited, after the GLB's own errors
  const buffer = await fetchBytes(src, (got, total) =>
    setProgress(total ? 0.7 * got / total : 0.35, `loading ${src}: ${(got / 1048576).toFixed(1)}${total ? ` of ${(total / 1048576).toFixed(1)}` : ''} MB`));
  mark('fetched');
  // The GPU's limits are checked on the extension's sizes, before anything is decoded.
  const data = await loadMachtexGlb(buffer, src, (f) => setProgress(0.7 + 0.25 * f, 'decoding the data images'),
                                    (sizes) => checkLimits(gl, sizes));
  mark('decoded');
  const extra = await extraPromise;
  const cameras = [...data.cameras, ...extra.filter((c) => !data.cameras.some((d) => d.name === c.name))];
  const wanted = params.get('camera');
  let start = null;
  if (wanted !== null) {
    start = cameras.find((c) => c.name === wanted);
    if (!start) throw new Error(`unknown camera '${wanted}': ${src} has ${data.cameras.map((c) => c.name).join(', ')}${camerasUrl ? `; ${camerasUrl} has ${extra.length} more` : ''}`);
  }
  return {src, data, extra, cameras, start};
}

async function main() {
  setFrame('loading');
  if (!showUi) document.body.classList.add('bare');
  const canvas = $('view');
  const gl = openContext(canvas);
  const size = parseSize();
  const stages = {};  // ms since the page's script started, per loading stage
  const {src, data, extra, cameras, start} = await load(gl, stages);
  const options = parseOptions(data.defaults);
  setProgress(0.97, 'uploading to the GPU');
  const view = new PlayerView(data, {size, bare: !showUi, start, canvas});
  const player = new Player({gl, canvas, data, options, view});
  stages.uploaded = performance.now() - t0;
  const fixed = view.fixedSize();
  if (fixed) {
    canvas.classList.add('fixed');
    canvas.style.width = `${fixed[0] / (window.devicePixelRatio || 1)}px`;
    canvas.style.height = `${fixed[1] / (window.devicePixelRatio || 1)}px`;
  }
  if (showUi) setUpPanel(player, cameras);
  setUpGestures(player, canvas);
  watchContext(player, canvas);

  // The first frame, synchronously, then the page is ready.
  player.render();
  gl.finish();
  $('progress').hidden = true;
  stages.firstFrame = performance.now() - t0;
  const firstFrameMs = performance.now() - t0;
  if (showUi) $('status').textContent = `${src}: first frame after ${(firstFrameMs / 1000).toFixed(2)} s`;
  window.machtexPlayer = testHooks(player, {extra, stages, firstFrameMs});
  setFrame('ready');
}

main().catch((e) => showError(e && e.message ? e.message : String(e)));
