// The machtex browser player: loads scene.glb (a `machtex export`), blends every view in
// texture space on the GPU (blend.js) and draws it with the pinhole camera (camera.js).
//
// URL parameters (README "Play in a browser"):
//   src=URL          the GLB (default scene.glb beside the page)
//   camera=NAME      render exactly this camera (a capture camera, or one of `cameras`)
//   cameras=URL      an extra camera file in the project's JSON (README "Camera file (JSON)")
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
import {Blender, checkLimits, kModes, kWeightings, kMaxK} from './blend.js';
import {Orbit, cameraCenter, clipMatrix, frustumLines, intrinsicsFor, lookAt, meanUp, vec3} from './camera.js';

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

function parseOptions(defaults) {
  const mode = params.get('mode') ?? (kModes.includes(defaults.mode) ? defaults.mode : 'fdi');
  if (!kModes.includes(mode)) throw new Error(`mode must be one of ${kModes.join(', ')}, not '${mode}'`);
  const weights = params.get('weights') ?? (kWeightings.includes(defaults.weights) ? defaults.weights : 'ulr');
  if (!kWeightings.includes(weights)) throw new Error(`weights must be ulr or angular, not '${weights}'`);
  const kText = params.get('k');
  const k = kText === null ? Math.min(Math.max(defaults.k | 0 || 2, 1), kMaxK) : Number(kText);
  if (!(Number.isInteger(k) && k >= 1 && k <= kMaxK)) throw new Error(`k must be an integer from 1 to ${kMaxK}, not '${kText}'`);
  const wText = params.get('width');
  const fdiWidth = wText === null ? (Number.isFinite(defaults.fdiWidth) ? defaults.fdiWidth : 0.3) : Number(wText);
  if (!(Number.isFinite(fdiWidth) && fdiWidth >= 0)) throw new Error(`width must be a number ≥ 0, not '${wText}'`);
  const rText = params.get('relief');
  if (rText !== null && rText !== 'on' && rText !== 'off') throw new Error(`relief must be on or off, not '${rText}'`);
  return {mode, weights, k, fdiWidth, relief: rText !== 'off'};
}

function parseSize() {
  const text = params.get('size');
  if (text === null) return null;
  const m = /^(\d+)x(\d+)$/.exec(text);
  if (!m || +m[1] < 1 || +m[2] < 1 || +m[1] > 8192 || +m[2] > 8192) throw new Error(`size must be WxH in pixels (1..8192), not '${text}'`);
  return [+m[1], +m[2]];
}

function renderer(gl) {
  const debug = gl.getExtension('WEBGL_debug_renderer_info');
  return debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
}

function toBase64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

async function main() {
  setFrame('loading');
  if (!showUi) document.body.classList.add('bare');
  const canvas = $('view');
  const gl = canvas.getContext('webgl2', {antialias: false, alpha: false, premultipliedAlpha: false, preserveDrawingBuffer: true});
  if (!gl) throw new Error('This browser cannot run the machtex player: it has no WebGL2 (enable hardware acceleration, or use a current Chrome, Firefox or Safari).');
  if (!gl.getExtension('EXT_color_buffer_float'))
    throw new Error('This browser cannot run the machtex player: its WebGL2 cannot render to float textures (EXT_color_buffer_float is missing).');

  const options = parseOptions({});  // URL errors first, before the download
  const size = parseSize();
  const src = params.get('src') || 'scene.glb';
  const camerasUrl = params.get('cameras');
  const wanted = params.get('camera');

  const stages = {};  // ms since the page's script started, per loading stage
  const mark = (name) => { stages[name] = performance.now() - t0; };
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
  Object.assign(options, parseOptions(data.defaults));
  setProgress(0.97, 'uploading to the GPU');
  const blender = new Blender(gl, data);
  mark('uploaded');
  const cameras = [...data.cameras, ...extra.filter((c) => !data.cameras.some((d) => d.name === c.name))];
  let start = null;
  if (wanted !== null) {
    start = cameras.find((c) => c.name === wanted);
    if (!start) throw new Error(`unknown camera '${wanted}': ${src} has ${data.cameras.map((c) => c.name).join(', ')}${camerasUrl ? `; ${camerasUrl} has ${extra.length} more` : ''}`);
  }

  // Scene bounds: the far plane, the frusta's size, the orbit's first target.
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const P = data.mesh.positions;
  for (let i = 0; i < P.length; i += 3)
    for (let c = 0; c < 3; ++c) {
      lo[c] = Math.min(lo[c], P[i + c]);
      hi[c] = Math.max(hi[c], P[i + c]);
    }
  const centre = vec3.scale(vec3.add(lo, hi), 0.5);
  const diagonal = Math.max(vec3.norm(vec3.sub(hi, lo)), 1e-3);
  const farFrom = (eye) => {
    let far = 0;
    for (let i = 0; i < 8; ++i) far = Math.max(far, vec3.norm(vec3.sub([i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]], eye)));
    for (const c of data.cameras) far = Math.max(far, vec3.norm(vec3.sub(c.center, eye)));
    return 1.5 * far + 1;
  };

  const orbit = new Orbit(meanUp(data.cameras));
  let fovY = 2 * Math.atan(data.cameras[0].height / (2 * data.cameras[0].K[1]));
  let snapped = null;  // a camera whose exact pose and intrinsics are shown until the user moves
  let showFrusta = false;

  const frameSize = () => {
    if (size) return size;
    if (!showUi && start) return [start.width, start.height];
    const dpr = window.devicePixelRatio || 1;
    return [Math.max(1, Math.round(canvas.clientWidth * dpr)), Math.max(1, Math.round(canvas.clientHeight * dpr))];
  };
  const fixedSize = size || (start && !showUi ? [start.width, start.height] : null);
  if (fixedSize) {
    canvas.classList.add('fixed');
    canvas.style.width = `${fixedSize[0] / (window.devicePixelRatio || 1)}px`;
    canvas.style.height = `${fixedSize[1] / (window.devicePixelRatio || 1)}px`;
  }

  const snap = (camera) => {
    snapped = camera;
    const forward = [camera.R[6], camera.R[7], camera.R[8]];
    const depth = Math.max(vec3.dot(vec3.sub(centre, camera.center), forward), 0.05 * diagonal);
    orbit.target = vec3.add(camera.center, vec3.scale(forward, depth));
    orbit.setEye(camera.center);
    fovY = 2 * Math.atan(camera.height / (2 * camera.K[1]));
  };
  const unsnap = () => {
    snapped = null;
    if (showUi) $('camera').value = '';
  };
  if (start) {
    snap(start);
  } else {
    // In front of the surface, like the fallback texture: the mean capture camera, backed off.
    const mean = vec3.scale(data.cameras.reduce((s, c) => vec3.add(s, c.center), [0, 0, 0]), 1 / data.cameras.length);
    orbit.target = centre;
    orbit.setEye(vec3.add(centre, vec3.scale(vec3.sub(mean, centre), 1.2)));
  }

  // The current view: pose, intrinsics and viewer position.
  const currentView = (width, height) => {
    if (snapped) {
      return {K: intrinsicsFor(snapped, width, height), R: snapped.R, t: snapped.t, center: snapped.center};
    }
    const {R, t} = orbit.pose();
    const fy = height / (2 * Math.tan(fovY / 2));
    return {K: [fy, fy, width / 2, height / 2, 0], R, t, center: cameraCenter(R, t)};
  };

  const stats = {views: 0, totalMs: 0, lastMs: 0};
  let blended = null;  // {viewer, key}: what the view texture holds
  const blendIfNeeded = (viewer) => {
    const key = `${options.mode}/${options.weights}/${options.k}/${options.fdiWidth}/${blender.reliefOn(options)}`;
    if (blended && blended.key === key && blended.viewer.every((v, i) => v === viewer[i])) return false;
    const ms = blender.blend(viewer, options);
    blended = {viewer: viewer.slice(), key};
    stats.views += 1;
    stats.totalMs += ms;
    stats.lastMs = ms;
    return true;
  };

  const updateStats = () => {
    if (!showUi) return;
    const relief = data.relief ? (blender.reliefOn(options) ? ', relief on' : ', relief off') : '';
    $('stats').textContent = `blend${relief} ${stats.lastMs.toFixed(1)} ms/view (mean ${(stats.totalMs / Math.max(stats.views, 1)).toFixed(1)} over ${stats.views}) · ` +
        `${data.atlas.width}×${data.atlas.height} atlas, ${data.sampleCount.toLocaleString('en')} samples, ${data.cameras.length} cameras`;
  };

  const drawFrame = (width, height, {coverageAlpha = false, clear = [0.12, 0.12, 0.13, 1]} = {}) => {
    const view = currentView(width, height);
    blendIfNeeded(view.center);
    const clip = clipMatrix(view.K, view.R, view.t, width, height, farFrom(view.center));
    gl.viewport(0, 0, width, height);
    gl.clearColor(...clear);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    blender.draw(clip, {coverageAlpha});
    if (showFrusta) blender.drawLines(clip, [1.0, 0.75, 0.2, 1]);
  };

  let pending = false;
  const render = () => {
    pending = false;
    const [w, h] = frameSize();
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    drawFrame(w, h);
    updateStats();
  };
  const requestRender = () => {
    if (!pending) {
      pending = true;
      requestAnimationFrame(render);
    }
  };

  // The UI: a mode switch, weights, k and W, the camera list, frusta.
  if (showUi) {
    $('panel').hidden = false;
    const modeSelect = $('mode'), weightSelect = $('weights'), kInput = $('k'), wInput = $('width'), wValue = $('width-value');
    for (const m of kModes) modeSelect.add(new Option(m, m));
    for (const w of kWeightings) weightSelect.add(new Option(w, w));
    modeSelect.value = options.mode;
    weightSelect.value = options.weights;
    kInput.value = options.k;
    wInput.value = options.fdiWidth;
    wValue.textContent = options.fdiWidth.toFixed(2);
    const onChange = () => {
      options.mode = modeSelect.value;
      options.weights = weightSelect.value;
      options.k = Math.min(kMaxK, Math.max(1, parseInt(kInput.value, 10) || 1));
      options.fdiWidth = Math.max(0, parseFloat(wInput.value) || 0);
      wValue.textContent = options.fdiWidth.toFixed(2);
      wInput.disabled = !(options.mode === 'fdi');
      requestRender();
    };
    for (const el of [modeSelect, weightSelect, kInput, wInput]) el.addEventListener('input', onChange);
    const reliefBox = $('relief');
    reliefBox.checked = blender.reliefOn(options);
    reliefBox.disabled = !data.relief;
    $('relief-note').textContent = data.relief ? 'march the heights' : 'the file has no heights';
    reliefBox.addEventListener('input', () => {
      options.relief = reliefBox.checked;
      requestRender();
    });
    wInput.disabled = options.mode !== 'fdi';
    const cameraSelect = $('camera');
    cameraSelect.add(new Option('free view', ''));
    cameras.forEach((c, i) => cameraSelect.add(new Option(c.name, String(i))));
    if (start) cameraSelect.value = String(cameras.indexOf(start));
    cameraSelect.addEventListener('input', () => {
      if (cameraSelect.value === '') unsnap();
      else snap(cameras[+cameraSelect.value]);
      requestRender();
    });
    blender.setLines(frustumLines(data.cameras, 0.08 * diagonal));  // the capture cameras
    $('frusta').addEventListener('input', (e) => {
      showFrusta = e.target.checked;
      requestRender();
    });
    window.addEventListener('resize', requestRender);
  }

  // Orbit (left drag, one finger), pan (right or shift drag, two fingers), zoom (wheel, pinch).
  const pixelsToRadians = 0.006;
  const pointers = new Map();
  let gesture = null;
  const focal = () => frameSize()[1] / (2 * Math.tan(fovY / 2));
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, {x: e.clientX, y: e.clientY, button: e.button, shift: e.shiftKey});
    gesture = null;
  });
  const release = (e) => {
    pointers.delete(e.pointerId);
    gesture = null;
  };
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const dpr = window.devicePixelRatio || 1;
    const dx = (e.clientX - p.x) * dpr, dy = (e.clientY - p.y) * dpr;
    if (snapped) unsnap();
    if (pointers.size === 1) {
      if (p.button === 2 || p.shift) orbit.pan(dx / focal(), dy / focal());
      else orbit.rotate(-dx * pixelsToRadians, dy * pixelsToRadians);
    } else if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const before = {mid: [(a.x + b.x) / 2, (a.y + b.y) / 2], span: Math.hypot(a.x - b.x, a.y - b.y)};
      p.x = e.clientX;
      p.y = e.clientY;
      const after = {mid: [(a.x + b.x) / 2, (a.y + b.y) / 2], span: Math.hypot(a.x - b.x, a.y - b.y)};
      if (before.span > 0 && after.span > 0) orbit.zoom(before.span / after.span);
      orbit.pan((after.mid[0] - before.mid[0]) * dpr / focal(), (after.mid[1] - before.mid[1]) * dpr / focal());
      requestRender();
      return;
    }
    p.x = e.clientX;
    p.y = e.clientY;
    requestRender();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (snapped) unsnap();
    orbit.zoom(Math.exp(0.0015 * e.deltaY));
    requestRender();
  }, {passive: false});

  // The first frame, synchronously, then the page is ready.
  render();
  gl.finish();
  $('progress').hidden = true;
  mark('firstFrame');
  const firstFrameMs = performance.now() - t0;
  if (showUi) $('status').textContent = `${src}: first frame after ${(firstFrameMs / 1000).toFixed(2)} s`;

  window.machtexPlayer = {
    firstFrameMs,
    info: () => ({
      atlas: data.atlas, encoding: data.encoding, sampleCount: data.sampleCount, texelCount: data.texelCount,
      cameras: data.cameras.map((c) => c.name), extraCameras: extra.map((c) => c.name), options: {...options}, frame: frameSize(),
      blendMs: stats.lastMs, views: stats.views, firstFrameMs, stages, renderer: renderer(gl),
      hasRelief: Boolean(data.relief), relief: blender.reliefOn(options),
      maxTextureSize: gl.getParameter(gl.MAX_TEXTURE_SIZE),
    }),
    // The blended view texture after the gutter pass, float32 RGBA (alpha = state), row 0 first.
    readBlend: () => ({width: data.atlas.width, height: data.atlas.height, blendMs: stats.lastMs,
                       base64: toBase64(new Uint8Array(blender.readBlend().buffer))}),
    // The frame, sRGB RGBA8, top row first; alpha 255 where the pixel shows a seen texel, 128
    // where the proxy is drawn otherwise, 0 on the background.
    readFrame: () => {
      const [w, h] = frameSize();
      const fbo = gl.createFramebuffer(), colour = gl.createRenderbuffer(), depth = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, colour);
      gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, w, h);
      gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
      gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
      gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, colour);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
      drawFrame(w, h, {coverageAlpha: true, clear: [0, 0, 0, 0]});
      const pixels = new Uint8Array(4 * w * h), flipped = new Uint8Array(4 * w * h);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
      for (let y = 0; y < h; ++y) flipped.set(pixels.subarray((h - 1 - y) * 4 * w, (h - y) * 4 * w), y * 4 * w);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.deleteFramebuffer(fbo);
      gl.deleteRenderbuffer(colour);
      gl.deleteRenderbuffer(depth);
      return {width: w, height: h, base64: toBase64(flipped)};
    },
    // Blends `views` views with the viewer moved a little each time (every one a real re-blend)
    // and returns the mean milliseconds per view, the GPU work included.
    benchmark: (views = 20) => {
      const base = currentView(...frameSize()).center;
      const times = [];
      for (let i = 0; i < views; ++i) {
        const viewer = vec3.add(base, [0.01 * diagonal * Math.sin(i), 0.01 * diagonal * Math.cos(i), 0]);
        times.push(blender.blend(viewer, options));
      }
      blended = null;
      render();
      const each = times.slice();
      times.sort((a, b) => a - b);
      return {views, meanMs: times.reduce((s, t) => s + t, 0) / views, medianMs: times[views >> 1], minMs: times[0], ms: each};
    },
    // Changes the blend options ({mode, weights, k, fdiWidth, relief}) and draws the frame again.
    setOptions: (changes) => {
      Object.assign(options, changes);
      render();
      gl.finish();
      return stats.lastMs;
    },
  };
  setFrame('ready');
}

main().catch((e) => showError(e && e.message ? e.message : String(e)));
