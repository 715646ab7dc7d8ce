// The player's controls: the panel (camera, mode, weights, k, W, relief, frusta) and the pointer
// gestures (orbit: left drag or one finger; pan: right or shift drag, two fingers; zoom: wheel,
// pinch). `player` is player.js's Player: its options, view, display and requestRender().

import {kModes, kWeightings, kMaxK} from './blend.js';
import {frustumLines} from './camera.js';

const $ = (id) => document.getElementById(id);

// The panel; `cameras`: the capture cameras and those of an extra camera file.
export function setUpPanel(player, cameras) {
  const {options, view} = player;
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
    player.requestRender();
  };
  for (const el of [modeSelect, weightSelect, kInput, wInput]) el.addEventListener('input', onChange);
  const hasRelief = Boolean(player.data.relief);
  const reliefBox = $('relief');
  reliefBox.checked = player.blender.reliefOn(options);
  reliefBox.disabled = !hasRelief;
  $('relief-note').textContent = hasRelief ? 'march the heights' : 'the file has no heights';
  reliefBox.addEventListener('input', () => {
    options.relief = reliefBox.checked;
    player.requestRender();
  });
  wInput.disabled = options.mode !== 'fdi';
  const cameraSelect = $('camera');
  cameraSelect.add(new Option('free view', ''));
  cameras.forEach((c, i) => cameraSelect.add(new Option(c.name, String(i))));
  if (view.start) cameraSelect.value = String(cameras.indexOf(view.start));
  cameraSelect.addEventListener('input', () => {
    if (cameraSelect.value === '') view.unsnap();
    else view.snap(cameras[+cameraSelect.value]);
    player.requestRender();
  });
  player.setLines(frustumLines(player.data.cameras, 0.08 * view.diagonal));  // the capture cameras
  $('frusta').addEventListener('input', (e) => {
    player.showFrusta = e.target.checked;
    player.requestRender();
  });
  window.addEventListener('resize', () => player.requestRender());
}

// Leaves a snapped camera for the orbit (and says so in the panel).
function unsnap(player) {
  if (!player.view.snapped) return;
  player.view.unsnap();
  if (player.showUi) $('camera').value = '';
}

export function setUpGestures(player, canvas) {
  const {view} = player, orbit = view.orbit;
  const pixelsToRadians = 0.006;
  const pointers = new Map();
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, {x: e.clientX, y: e.clientY, button: e.button, shift: e.shiftKey});
  });
  const release = (e) => pointers.delete(e.pointerId);
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const dpr = window.devicePixelRatio || 1;
    const dx = (e.clientX - p.x) * dpr, dy = (e.clientY - p.y) * dpr;
    unsnap(player);
    if (pointers.size === 1) {
      if (p.button === 2 || p.shift) orbit.pan(dx / view.focal(), dy / view.focal());
      else orbit.rotate(-dx * pixelsToRadians, dy * pixelsToRadians);
    } else if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const before = {mid: [(a.x + b.x) / 2, (a.y + b.y) / 2], span: Math.hypot(a.x - b.x, a.y - b.y)};
      p.x = e.clientX;
      p.y = e.clientY;
      const after = {mid: [(a.x + b.x) / 2, (a.y + b.y) / 2], span: Math.hypot(a.x - b.x, a.y - b.y)};
      if (before.span > 0 && after.span > 0) orbit.zoom(before.span / after.span);
      orbit.pan((after.mid[0] - before.mid[0]) * dpr / view.focal(), (after.mid[1] - before.mid[1]) * dpr / view.focal());
      player.requestRender();
      return;
    }
    p.x = e.clientX;
    p.y = e.clientY;
    player.requestRender();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    unsnap(player);
    orbit.zoom(Math.exp(0.0015 * e.deltaY));
    player.requestRender();
  }, {passive: false});
}
