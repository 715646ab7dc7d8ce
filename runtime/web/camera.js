// The pinhole camera model of the project (docs/method.md "Conventions"): x_c = R·X + t, +z forward,
// +x right, +y down, pixel = (fx·x/z + skew·y/z + cx, fy·y/z + cy) with the origin at the
// top-left corner of the top-left pixel (pixel centres at +0.5, as GL's are). A camera here is
// {name, width, height, K: [fx, fy, cx, cy, skew], R: 9 numbers row-major, t: 3, center: 3}.

import {kNearPlane} from './blend.js';

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const normalize = (a) => scale(a, 1 / (norm(a) || 1));
export const vec3 = {dot, sub, add, scale, cross, norm, normalize};

// The camera centre −Rᵀt.
export function cameraCenter(R, t) {
  return [0, 1, 2].map((j) => -(R[j] * t[0] + R[3 + j] * t[1] + R[6 + j] * t[2]));
}

// The camera's intrinsics for an image of width × height: unchanged at its own size; otherwise
// scaled by height / camera.height and centred horizontally, so the vertical field of view is kept.
export function intrinsicsFor(camera, width, height) {
  if (width === camera.width && height === camera.height) return camera.K.slice();
  const s = height / camera.height;
  const [fx, fy, cx, cy, skew] = camera.K;
  return [fx * s, fy * s, (cx - camera.width / 2) * s + width / 2, cy * s, skew * s];
}

// World -> clip for a pinhole camera drawn into width × height pixels, column-major (WebGL's
// uniformMatrix4fv order). clip.w = z; x_ndc = 2u/W − 1, y_ndc = 1 − 2v/H (image rows grow
// downward, GL's window rows upward), depth from the near plane (0.01 m) to `far`.
export function clipMatrix(K, R, t, width, height, far) {
  const [fx, fy, cx, cy, skew] = K;
  const n = kNearPlane, f = Math.max(far, 2 * n);
  // P maps camera space (x, y, z, 1) to clip.
  const P = [
    [2 * fx / width, 2 * skew / width, 2 * cx / width - 1, 0],
    [0, -2 * fy / height, 1 - 2 * cy / height, 0],
    [0, 0, (f + n) / (f - n), -2 * f * n / (f - n)],
    [0, 0, 1, 0],
  ];
  const E = [[R[0], R[1], R[2], t[0]], [R[3], R[4], R[5], t[1]], [R[6], R[7], R[8], t[2]], [0, 0, 0, 1]];
  const out = new Float32Array(16);
  for (let r = 0; r < 4; ++r)
    for (let c = 0; c < 4; ++c) {
      let s = 0;
      for (let k = 0; k < 4; ++k) s += P[r][k] * E[k][c];
      out[c * 4 + r] = s;
    }
  return out;
}

// R (row-major, world-to-camera) of a camera at `eye` looking at `target` with world `up`.
export function lookAt(eye, target, up) {
  const f = normalize(sub(target, eye));
  let r = cross(f, up);
  if (norm(r) < 1e-9) r = cross(f, Math.abs(f[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0]);
  r = normalize(r);
  const d = cross(f, r);
  const R = [...r, ...d, ...f];
  const t = scale([dot(r, eye), dot(d, eye), dot(f, eye)], -1);
  return {R, t};
}

// Line segments of each camera's frustum (apex to the four image corners at `depth` metres, and
// the rectangle), a flat array of world points in pairs.
export function frustumLines(cameras, depth) {
  const out = [];
  for (const c of cameras) {
    const [fx, fy, cx, cy, skew] = c.K;
    const corners = [[0, 0], [c.width, 0], [c.width, c.height], [0, c.height]].map(([u, v]) => {
      const y = (v - cy) / fy, x = (u - cx - skew * y) / fx;
      // X = Rᵀ(x_c − t) with x_c = depth · (x, y, 1)
      const xc = [x * depth - c.t[0], y * depth - c.t[1], depth - c.t[2]];
      return [0, 1, 2].map((j) => c.R[j] * xc[0] + c.R[3 + j] * xc[1] + c.R[6 + j] * xc[2]);
    });
    for (let i = 0; i < 4; ++i) out.push(...c.center, ...corners[i], ...corners[i], ...corners[(i + 1) % 4]);
  }
  return new Float32Array(out);
}

// The capture cameras' mean up vector (their −y axis), the world's "up" for orbiting.
export function meanUp(cameras) {
  let u = [0, 0, 0];
  for (const c of cameras) u = sub(u, [c.R[3], c.R[4], c.R[5]]);
  return norm(u) > 1e-9 ? normalize(u) : [0, 1, 0];
}

// Orbit, pan and zoom around a target point, with `up` kept up. State: target, distance, yaw and
// pitch (radians) of the eye around the target, vertical field of view. `fromCamera` takes a
// capture camera's pose (its exact R, t and K are used until the user moves: see player.js).
export class Orbit {
  constructor(up) {
    this.up = up;
    // An orthonormal basis (e0, e1) of the plane perpendicular to up: yaw is measured in it.
    const a = Math.abs(up[0]) < 0.9 ? [1, 0, 0] : [0, 0, 1];
    this.e0 = normalize(cross(up, a));
    this.e1 = cross(this.e0, up);
    this.target = [0, 0, 0];
    this.distance = 1;
    this.yaw = 0;
    this.pitch = 0;
  }
  eye() {
    const cp = Math.cos(this.pitch);
    const dir = add(add(scale(this.e0, cp * Math.cos(this.yaw)), scale(this.e1, cp * Math.sin(this.yaw))), scale(this.up, Math.sin(this.pitch)));
    return add(this.target, scale(dir, this.distance));
  }
  // Sets the eye (keeping the target).
  setEye(eye) {
    const d = sub(eye, this.target);
    this.distance = Math.max(norm(d), 1e-6);
    const u = dot(d, this.up) / this.distance;
    this.pitch = Math.asin(Math.max(-1, Math.min(1, u)));
    this.yaw = Math.atan2(dot(d, this.e1), dot(d, this.e0));
  }
  pose() {
    return lookAt(this.eye(), this.target, this.up);
  }
  rotate(dyaw, dpitch) {
    this.yaw += dyaw;
    this.pitch = Math.max(-1.55, Math.min(1.55, this.pitch + dpitch));
  }
  // Moves target and eye along the view's right and down axes by (dx, dy) × distance.
  pan(dx, dy) {
    const {R} = this.pose();
    const right = [R[0], R[1], R[2]], down = [R[3], R[4], R[5]];
    this.target = add(this.target, scale(add(scale(right, -dx), scale(down, -dy)), this.distance));
  }
  zoom(factor) {
    this.distance = Math.max(1e-3, this.distance * factor);
  }
}
