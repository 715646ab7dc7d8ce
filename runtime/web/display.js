// Drawing the proxy with a blended view (EXTENSION.md "Playing it", step 4). kViewSampling is the
// rule, in GLSL, that every drawer of a view shares: the player's display pass below and the
// three.js plugin's material (three/MachtexViewDependent.js) both sample the view texture with it,
// as runtime/rasterizer.cpp's TextureSampler does (bilinear over the texels that carry a colour,
// renormalised), so that one frame matches `machtex render` whichever of them draws it.

import {createProgram, kHeader} from './blend.js';
import {VolumeLookup, kVolumeSampling} from './volume.js';

// GLSL ES 3.00. machtexSampleView(view, uv, unseen): the view texture (a Blender view target,
// alpha = texel state) at atlas uv (glTF's convention: (0, 0) the top-left corner), linear rgb;
// `unseen` where none of the four texels carries a colour and the nearest is off the proxy. Its
// alpha is 1 where the nearest texel shows a seen point, 0.5 elsewhere (the player's coverage).
export const kViewSampling = `
vec3 machtexTexelValue(vec4 t, vec3 unseen) { return t.a > 0.5 ? t.rgb : unseen; }

vec4 machtexSampleView(sampler2D view, vec2 uv, vec3 unseen) {
  ivec2 size = textureSize(view, 0);
  float w = float(size.x), h = float(size.y);
  float tx = uv.x * w - 0.5, ty = uv.y * h - 0.5;
  float fx0 = floor(tx), fy0 = floor(ty);
  float ax = tx - fx0, ay = ty - fy0;
  int ix = int(clamp(fx0, -2.0, w + 1.0)), iy = int(clamp(fy0, -2.0, h + 1.0));
  ivec2 nearest = ivec2(clamp(floor(uv.x * w), 0.0, w - 1.0), clamp(floor(uv.y * h), 0.0, h - 1.0));
  vec4 tnear = texelFetch(view, nearest, 0);
  // Bilinear over the texels that carry a chart's colour, renormalised (TextureSampler::sample).
  vec3 sum = vec3(0.0);
  float weight = 0.0;
  for (int dy = 0; dy < 2; ++dy) {
    int y = iy + dy;
    if (y < 0 || y >= size.y) continue;
    float wy = dy == 1 ? ay : 1.0 - ay;
    for (int dx = 0; dx < 2; ++dx) {
      int x = ix + dx;
      if (x < 0 || x >= size.x) continue;
      vec4 t = texelFetch(view, ivec2(x, y), 0);
      if (t.a == 0.0) continue;
      float wt = (dx == 1 ? ax : 1.0 - ax) * wy;
      sum += wt * machtexTexelValue(t, unseen);
      weight += wt;
    }
  }
  vec3 colour = weight > 0.0 ? sum * (1.0 / weight) : (tnear.a == 0.0 ? unseen : machtexTexelValue(tnear, unseen));
  return vec4(colour, tnear.a == 1.0 ? 1.0 : 0.5);
}
`;

// GLSL: encode(l), linear light -> the sRGB code value / 255 (IEC 61966-2-1), every drawer's output.
const kEncodeSrgb = `float encode(float l) {
  l = clamp(l, 0.0, 1.0);
  return l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1.0 / 2.4) - 0.055;
}`;

// A vertex shader that places the mesh's a_position through u_clip (world -> clip: the pinhole
// camera, intrinsics, [R|t], near plane) and hands one value on to the fragment: `inputs` declares
// the other attribute (fixed locations: every program draws the one mesh VAO), `output` the value,
// `assign` sets it.
function meshVertex(inputs, output, assign) {
  return `${kHeader}
uniform mat4 u_clip;
layout(location = 0) in vec3 a_position;
${inputs}
${output}
void main() {
  ${assign}
  gl_Position = u_clip * vec4(a_position, 1.0);
}`;
}

const kDisplayVertex = meshVertex('layout(location = 1) in vec2 a_uv;', 'out vec2 v_uv;', 'v_uv = a_uv;');

// A fragment shader that draws the view texture u_view, sRGB-encoded: `input` declares what the
// vertex shader passes, `lookup` (GLSL, with `functions` before it) is the vec4(rgb, coverage) of
// the fragment: an atlas asset's uv lookup (kViewSampling) or a volume asset's grid lookup.
function viewFragment(input, functions, lookup) {
  return `${kHeader}
uniform sampler2D u_view;     // the view's texture (atlas texels or voxel records), alpha = state
uniform vec3 u_unseen;        // linear rgb where no texel is coloured (rasterizer.h unseen_colour)
uniform bool u_coverageAlpha; // alpha = 1 where the nearest texel shows a seen point, 0.5 elsewhere
${input}
out vec4 o_colour;
${kViewSampling}
${functions}
${kEncodeSrgb}

void main() {
  vec4 s = ${lookup};
  o_colour = vec4(encode(s.r), encode(s.g), encode(s.b), u_coverageAlpha ? s.a : 1.0);
}`;
}

const kDisplayFragment = viewFragment('in vec2 v_uv;', '', 'machtexSampleView(u_view, v_uv, u_unseen)');

// A volume asset's mesh (EXTENSION.md "Drawing a volume asset"): the fragment's world point reads
// the view through the grid (volume.js), sRGB-encoded as the display pass does.
const kVolumeVertex = meshVertex('', 'out vec3 v_world;', 'v_world = a_position;');

const kVolumeFragment = viewFragment('in vec3 v_world;', kVolumeSampling, 'machtexSampleVolume(u_view, v_world, u_unseen)');

// A volume asset's fallback, as glTF viewers show it: COLOR_0 (linear rgb, interpolated in linear
// light), unlit, sRGB-encoded.
const kColourVertex = meshVertex('layout(location = 1) in vec3 a_colour;', 'out vec3 v_colour;', 'v_colour = a_colour;');

const kColourFragment = `${kHeader}
in vec3 v_colour;
out vec4 o_colour;
${kEncodeSrgb}

void main() { o_colour = vec4(encode(v_colour.r), encode(v_colour.g), encode(v_colour.b), 1.0); }`;

// The glTF's own material, as any glTF viewer shows it before the view-dependent data is in: the
// fallback texture (SRGB8_ALPHA8, so that the bilinear filter works in linear light), clamped to
// its edges, unlit (KHR_materials_unlit), sRGB-encoded.
const kFallbackFragment = `${kHeader}
uniform sampler2D u_texture;
in vec2 v_uv;
out vec4 o_colour;
${kEncodeSrgb}

void main() {
  vec3 c = texture(u_texture, v_uv).rgb;
  o_colour = vec4(encode(c.r), encode(c.g), encode(c.b), 1.0);
}`;

const kLineVertex = `${kHeader}
uniform mat4 u_clip;
in vec3 a_position;
void main() { gl_Position = u_clip * vec4(a_position, 1.0); }`;

const kLineFragment = `${kHeader}
uniform vec4 u_colour;
out vec4 o_colour;
void main() { o_colour = u_colour; }`;

// The player's drawer: the proxy mesh ({positions, uvs, indices} in the asset's world frame; a
// volume asset's {positions, colours, indices}) drawn with a view texture through a world -> clip
// matrix, sRGB-encoded, or with the fallback (texture, or vertex colours) while the
// view-dependent data loads; and line segments (the capture cameras' frusta) over it. A volume
// asset's mesh draws views once setVolume() has its grid. dispose() frees what it made.
export class ProxyDisplay {
  constructor(gl, mesh) {
    this.gl = gl;
    this.isVolume = Boolean(mesh.colours);
    this.display = this.isVolume ? null : createProgram(gl, kDisplayVertex, kDisplayFragment, 'display pass');
    this.lines = createProgram(gl, kLineVertex, kLineFragment, 'camera frusta');
    this.volume = null;  // a VolumeLookup, from setVolume()
    this.buffers = [];
    this.meshVao = gl.createVertexArray();
    gl.bindVertexArray(this.meshVao);
    // Fixed locations (the shaders' layout qualifiers): 0 the position, 1 the uv or the colour.
    const attribute = (loc, values, size) => {
      this.buffer(gl.ARRAY_BUFFER, values);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
    };
    attribute(0, mesh.positions, 3);
    if (this.isVolume) attribute(1, mesh.colours, 3);
    else attribute(1, mesh.uvs, 2);
    this.buffer(gl.ELEMENT_ARRAY_BUFFER, mesh.indices);
    this.indexCount = mesh.indices.length;
    gl.bindVertexArray(null);
    this.lineVao = gl.createVertexArray();
    this.lineBuffer = this.buffer(gl.ARRAY_BUFFER, new Float32Array(0));
    this.lineCount = 0;
    this.fallback = null;  // {program, texture} from setFallback() until dropFallback()
  }

  // A volume asset's grid (readMachtexGltf's `volume`): its index uploaded (volume.js) and the
  // program that draws views through it. Throws where the GPU cannot hold the index.
  setVolume(volume) {
    const gl = this.gl;
    // The new index and program first: where they throw, the drawer keeps what it had.
    const lookup = new VolumeLookup(gl, volume);
    let display;
    try {
      display = createProgram(gl, kVolumeVertex, kVolumeFragment, 'volume display pass');
    } catch (e) {
      lookup.dispose();
      throw e;
    }
    if (this.volume) this.volume.dispose();
    if (this.display) gl.deleteProgram(this.display.program);
    this.volume = lookup;
    this.display = display;
  }

  // The fallback texture, `image` (an ImageBitmap of the glTF's baseColorTexture, decoded without
  // colour conversion), uploaded with the glTF's sampler (bilinear, clamp to edge). A volume
  // asset's mesh has none: its fallback is its vertex colours (`image` unused).
  setFallback(image) {
    const gl = this.gl;
    this.dropFallback();
    if (this.isVolume) {
      this.fallback = {program: createProgram(gl, kColourVertex, kColourFragment, 'fallback colours'), texture: null};
      return;
    }
    const program = createProgram(gl, kDisplayVertex, kFallbackFragment, 'fallback texture');
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    for (const [key, value] of [[gl.TEXTURE_MIN_FILTER, gl.LINEAR], [gl.TEXTURE_MAG_FILTER, gl.LINEAR],
                                [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]])
      gl.texParameteri(gl.TEXTURE_2D, key, value);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.SRGB8_ALPHA8, gl.RGBA, gl.UNSIGNED_BYTE, image);
    this.fallback = {program, texture};
  }

  // Draws the proxy with the fallback texture (setFallback), as draw() does with a view.
  drawFallback(clip) {
    const gl = this.gl, {program, texture} = this.fallback;
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.useProgram(program.program);
    gl.uniformMatrix4fv(program.uniforms.u_clip, false, clip);
    if (texture) {
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, texture);
      gl.uniform1i(program.uniforms.u_texture, 0);
    }
    gl.bindVertexArray(this.meshVao);
    gl.drawElements(gl.TRIANGLES, this.indexCount, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
  }

  // Frees the fallback texture and its program (once the view-dependent frame is drawn).
  dropFallback() {
    if (!this.fallback) return;
    if (this.fallback.texture) this.gl.deleteTexture(this.fallback.texture);
    this.gl.deleteProgram(this.fallback.program.program);
    this.fallback = null;
  }

  buffer(target, values) {
    const gl = this.gl, buffer = gl.createBuffer();
    gl.bindBuffer(target, buffer);
    gl.bufferData(target, values, gl.STATIC_DRAW);
    this.buffers.push(buffer);
    return buffer;
  }

  // Draws the proxy with `view` (a texture) into the bound framebuffer (viewport set by the
  // caller). `clip`: 16 floats, column-major, world -> clip.
  draw(view, clip, {coverageAlpha = false, unseen = [1, 0, 1]} = {}) {
    const gl = this.gl;
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.useProgram(this.display.program);
    gl.uniformMatrix4fv(this.display.uniforms.u_clip, false, clip);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, view);
    gl.uniform1i(this.display.uniforms.u_view, 0);
    gl.uniform3fv(this.display.uniforms.u_unseen, unseen);
    gl.uniform1i(this.display.uniforms.u_coverageAlpha, coverageAlpha ? 1 : 0);
    if (this.volume) this.volume.bind(this.display.uniforms, 1);
    gl.bindVertexArray(this.meshVao);
    gl.drawElements(gl.TRIANGLES, this.indexCount, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
  }

  // Line segments (pairs of world points, a flat Float32Array) drawn over the frame.
  setLines(points) {
    const gl = this.gl;
    gl.bindVertexArray(this.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.bufferData(gl.ARRAY_BUFFER, points, gl.STATIC_DRAW);
    const loc = gl.getAttribLocation(this.lines.program, 'a_position');
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    this.lineCount = points.length / 3;
  }

  drawLines(clip, colour) {
    if (!this.lineCount) return;
    const gl = this.gl;
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(this.lines.program);
    gl.uniformMatrix4fv(this.lines.uniforms.u_clip, false, clip);
    gl.uniform4fv(this.lines.uniforms.u_colour, colour);
    gl.bindVertexArray(this.lineVao);
    gl.drawArrays(gl.LINES, 0, this.lineCount);
    gl.bindVertexArray(null);
  }

  dispose() {
    const gl = this.gl;
    this.dropFallback();
    for (const b of this.buffers) gl.deleteBuffer(b);
    gl.deleteVertexArray(this.meshVao);
    gl.deleteVertexArray(this.lineVao);
    if (this.display) gl.deleteProgram(this.display.program);
    if (this.volume) this.volume.dispose();
    gl.deleteProgram(this.lines.program);
    this.buffers = [];
    this.display = this.volume = null;
  }
}
