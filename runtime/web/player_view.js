// The player's camera: an orbit around the proxy, or a camera snapped to exactly (a capture
// camera, or one of a camera file) until the user moves; the frame's size; the far plane.

import {Orbit, cameraCenter, intrinsicsFor, meanUp, vec3} from './camera.js';

export class PlayerView {
  // `data`: the loaded asset; `size`: [w, h] from the URL or null; `bare`: no UI (the frame is
  // the camera's size); `start`: the camera to snap to first, or null; `canvas`: the page's.
  constructor(data, {size, bare, start, canvas}) {
    this.data = data;
    this.size = size;
    this.bare = bare;
    this.start = start;
    this.canvas = canvas;
    // Scene bounds: the far plane, the frusta's size, the orbit's first target.
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const P = data.mesh.positions;
    for (let i = 0; i < P.length; i += 3)
      for (let c = 0; c < 3; ++c) {
        lo[c] = Math.min(lo[c], P[i + c]);
        hi[c] = Math.max(hi[c], P[i + c]);
      }
    this.lo = lo;
    this.hi = hi;
    this.centre = vec3.scale(vec3.add(lo, hi), 0.5);
    this.diagonal = Math.max(vec3.norm(vec3.sub(hi, lo)), 1e-3);
    this.orbit = new Orbit(meanUp(data.cameras));
    this.fovY = 2 * Math.atan(data.cameras[0].height / (2 * data.cameras[0].K[1]));
    this.snapped = null;  // a camera whose exact pose and intrinsics are shown until the user moves
    if (start) {
      this.snap(start);
    } else {
      // In front of the surface, like the fallback texture: the mean capture camera, backed off.
      const mean = vec3.scale(data.cameras.reduce((s, c) => vec3.add(s, c.center), [0, 0, 0]), 1 / data.cameras.length);
      this.orbit.target = this.centre;
      this.orbit.setEye(vec3.add(this.centre, vec3.scale(vec3.sub(mean, this.centre), 1.2)));
    }
  }

  // The frame's size in pixels when it is fixed (the URL's, or the camera's without UI), else null.
  fixedSize() {
    return this.size || (this.start && this.bare ? [this.start.width, this.start.height] : null);
  }

  frameSize() {
    const fixed = this.fixedSize();
    if (fixed) return fixed;
    const dpr = window.devicePixelRatio || 1;
    return [Math.max(1, Math.round(this.canvas.clientWidth * dpr)), Math.max(1, Math.round(this.canvas.clientHeight * dpr))];
  }

  // A far plane beyond the proxy and the capture cameras, seen from `eye`.
  farFrom(eye) {
    const {lo, hi} = this;
    let far = 0;
    for (let i = 0; i < 8; ++i) far = Math.max(far, vec3.norm(vec3.sub([i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]], eye)));
    for (const c of this.data.cameras) far = Math.max(far, vec3.norm(vec3.sub(c.center, eye)));
    return 1.5 * far + 1;
  }

  snap(camera) {
    this.snapped = camera;
    const forward = [camera.R[6], camera.R[7], camera.R[8]];
    const depth = Math.max(vec3.dot(vec3.sub(this.centre, camera.center), forward), 0.05 * this.diagonal);
    this.orbit.target = vec3.add(camera.center, vec3.scale(forward, depth));
    this.orbit.setEye(camera.center);
    this.fovY = 2 * Math.atan(camera.height / (2 * camera.K[1]));
  }

  unsnap() {
    this.snapped = null;
  }

  // The view for a width × height frame: pose, intrinsics and viewer position.
  current(width, height) {
    const s = this.snapped;
    if (s) return {K: intrinsicsFor(s, width, height), R: s.R, t: s.t, center: s.center};
    const {R, t} = this.orbit.pose();
    const fy = height / (2 * Math.tan(this.fovY / 2));
    return {K: [fy, fy, width / 2, height / 2, 0], R, t, center: cameraCenter(R, t)};
  }

  // Pixels of the frame per unit of tangent (pans move the target by pixels / focal).
  focal() {
    return this.frameSize()[1] / (2 * Math.tan(this.fovY / 2));
  }
}
