// A three.js GLTFLoader plugin for the glTF extension MACHTEX_view_dependent (EXTENSION.md): every
// mesh that carries it gets a material whose map is the view's blended atlas, re-blended on the GPU
// whenever a camera that renders it has moved, with the blend path of the machtex player
// (../blend.js) and its sampling rule (../display.js kViewSampling; a volume asset's, whose view
// holds one texel per voxel, through the grid: ../volume.js kVolumeSampling). Usage:
//
//   const loader = new GLTFLoader();
//   loader.register((parser) => new MachtexViewDependentPlugin(parser, {renderer}));
//   const gltf = await loader.loadAsync('scene.glb');
//   scene.add(gltf.scene);
//   const machtex = gltf.parser.plugins.MACHTEX_view_dependent;  // mode, weights, k, fdiWidth, relief
//
// Like three.js's own plugins it needs no other dependency, and a file it cannot play keeps the
// glTF's own material (the export's fallback texture; a volume asset's, its vertex colours) with
// one console error naming the file.
// While it reads the extension's data (decodes its data images, uploads them), loadAsync waits;
// with {progressive: true} it does not: the meshes show the glTF's own material until the
// view-dependent one replaces it, and `loaded` resolves then (true, or false where it cannot play).

import {Data3DTexture, ExternalTexture, IntType, Matrix4, MeshBasicMaterial, NearestFilter, RedIntegerFormat, Vector3} from 'three';
import {Blender, blendOptionError, checkLimits, defaultBlendOptions} from '../blend.js';
import {intrinsicsFor} from '../camera.js';
import {kViewSampling} from '../display.js';
import {kExtension, readMachtexGltf} from '../mtex_gltf.js';
import {kVolumeSampling, volumeLayout, volumeUniformValues} from '../volume.js';

const kProgramKey = 'machtex-view-dependent-1', kVolumeProgramKey = 'machtex-view-dependent-volume-1';
const _position = new Vector3(), _inverse = new Matrix4();

// The file a parser reads, for messages. three.js's GLTFLoader tells a plugin the file's folder
// only; the browser's resource timing knows the URL of the GLB fetched there (the one of the
// GLB's length), so that names it where it can.
function fileLabel(parser) {
  const folder = parser.options.path || '';
  const glb = parser.extensions && parser.extensions.KHR_binary_glTF;
  const length = glb && glb.header ? glb.header.length : 0;
  if (length > 0 && typeof performance !== 'undefined' && performance.getEntriesByType && typeof document !== 'undefined') {
    const base = new URL(folder || '.', document.baseURI).href;
    const fetched = performance.getEntriesByType('resource').filter((e) => e.decodedBodySize === length && e.name.startsWith(base));
    if (fetched.length > 0) {
      const url = new URL(fetched[fetched.length - 1].name);
      return url.origin === location.origin ? url.pathname : url.href;
    }
  }
  return folder ? `the glTF file in ${folder}` : 'the glTF file';
}

// An R32I 3D texture of `values` (Int32Array, x fastest) that three.js uploads (and uploads again
// after a restored context), read with texelFetch.
function intTexture3d(values, [width, height, depth]) {
  const t = new Data3DTexture(values, width, height, depth);
  t.format = RedIntegerFormat;
  t.type = IntType;
  t.internalFormat = 'R32I';
  t.minFilter = t.magFilter = NearestFilter;
  t.generateMipmaps = false;
  t.unpackAlignment = 4;
  t.needsUpdate = true;
  return t;
}

// A volume asset's grid as three.js uniforms: kVolumeSampling's (volume.js volumeUniformValues),
// with the index (volumeLayout: the brick map and the records) in three.js textures, as three.js
// binds no 3D texture it did not make. Throws where the GPU cannot hold the index.
function volumeUniforms(gl, volume) {
  const layout = volumeLayout(volume, gl.getParameter(gl.MAX_3D_TEXTURE_SIZE));
  const uniforms = {
    u_volumeBricks: {value: intTexture3d(layout.map, layout.brickDims)},
    u_volumeRecords: {value: intTexture3d(layout.records, layout.recordSize)},
  };
  for (const [name, value] of Object.entries(volumeUniformValues(volume, layout))) uniforms[name] = {value};
  return uniforms;
}

// The objects of glTF mesh `meshIndex` in the loaded scenes.
function proxyMeshes(result, parser, meshIndex) {
  const found = new Set();
  for (const scene of result.scenes || [result.scene])
    scene.traverse((object) => {
      const a = parser.associations.get(object);
      if (object.isMesh && a && a.meshes === meshIndex) found.add(object);
    });
  return [...found];
}

export class MachtexViewDependentPlugin {
  // `renderer`: the app's THREE.WebGLRenderer (WebGL2), whose context blends the views. `name`:
  // the file's name in messages (default: found as fileLabel says). `maxViews`: view textures
  // kept, one per (camera, mesh) that renders the asset, least recently used reused beyond that
  // (each is an atlas-sized RGBA32F texture). `toneMapped`: whether the renderer's tone mapping
  // applies to the asset (default false: it shows its photographs' colours). `progressive`: whether
  // loadAsync resolves before the data is read, with the glTF's own material (the fallback
  // texture) on the meshes until `loaded` resolves (default false: loadAsync waits for it).
  constructor(parser, {renderer = null, name = null, maxViews = 4, toneMapped = false, progressive = false} = {}) {
    this.name = kExtension;
    this.parser = parser;
    this.renderer = renderer;
    this.fileName = name;
    this.maxViews = Math.max(1, maxViews | 0);
    this.toneMapped = toneMapped;
    this.progressive = progressive;
    this.loaded = Promise.resolve(false);  // resolves with `ready` once the data is read (afterRoot)
    this.disposed = false;
    this.data = null;
    this.blender = null;
    this.error = null;  // the message when the file cannot be played
    this.meshes = [];
    this.originals = new Map();  // mesh -> the glTF's own material (the fallback texture)
    this.options = defaultBlendOptions();
    this.views = new Map();  // `${camera.id}/${mesh.id}` -> Blender view target, least recently used first
    this.stats = {views: 0, lastMs: 0, totalMs: 0, restores: 0};
    this.waitForGpu = false;  // time each blend with the GPU's work (benchmarks); else nothing stalls
    this.lost = false;
    this.map = new ExternalTexture(null);
    this.map.flipY = false;
    this.map.generateMipmaps = false;
    this.unseen = {value: new Vector3(1, 0, 1)};  // linear rgb where no texel is coloured
    this.material = null;
    this.volume = null;  // a volume asset's kVolumeSampling uniforms (volumeUniforms), from start()
    this.onLost = () => this.contextLost();
    this.onRestored = () => this.contextRestored();
  }

  get mode() { return this.options.mode; }
  set mode(value) { this.setOption('mode', value); }
  get weights() { return this.options.weights; }
  set weights(value) { this.setOption('weights', value); }
  get k() { return this.options.k; }
  set k(value) { this.setOption('k', value); }
  get fdiWidth() { return this.options.fdiWidth; }  // fdi's transition width W
  set fdiWidth(value) { this.setOption('fdiWidth', value); }
  get relief() { return this.blender ? this.blender.reliefOn(this.options) : false; }
  set relief(value) { this.setOption('relief', value); }
  get ready() { return this.blender !== null; }
  get hasRelief() { return Boolean(this.data && this.data.relief); }
  get isVolume() { return Boolean(this.data && this.data.volume); }
  get cameras() { return this.data ? this.data.cameras.map((c) => c.name) : []; }

  // Every view re-blends with the new value when it is next rendered.
  setOption(key, value) {
    const error = blendOptionError(key, value);
    if (error) throw new Error(`${kExtension}: ${error}`);
    this.options[key] = value;
  }

  async afterRoot(result) {
    const json = this.parser.json;
    const declared = (json.extensionsUsed || []).includes(kExtension);
    if (!declared && !(json.extensions && json.extensions[kExtension])) return;  // a plain glTF
    this.loaded = this.load(result, this.fileName || fileLabel(this.parser));
    if (!this.progressive) await this.loaded;
  }

  // Reads the extension's data and gives the proxy meshes the view-dependent material; true if the
  // asset plays (else the glTF's own material stays, and one message says why).
  async load(result, label) {
    try {
      const gl = this.context(label);
      const json = this.parser.json;
      const buffer = json.buffers && json.buffers.length ? await this.parser.getDependency('buffer', 0) : new ArrayBuffer(0);
      this.data = await readMachtexGltf(json, new Uint8Array(buffer), label, () => {}, (sizes) => checkLimits(gl, sizes));
      this.options = {...defaultBlendOptions(this.data.defaults), relief: this.options.relief};
      this.meshes = proxyMeshes(result, this.parser, this.data.meshIndex);
      if (this.meshes.length === 0) throw new Error(`${label}: mesh ${this.data.meshIndex} (the proxy) is in no scene of the file`);
      if (this.disposed) return false;  // disposed while the data was read (progressive)
      this.start();
      return true;
    } catch (e) {
      this.fail(e, label);
      return false;
    }
  }

  // The renderer's WebGL2 context, with float render targets.
  context(label) {
    const r = this.renderer;
    if (!r || !r.isWebGLRenderer) throw new Error(`${label}: MachtexViewDependentPlugin needs {renderer: a THREE.WebGLRenderer}`);
    const gl = r.getContext();
    if (typeof WebGL2RenderingContext === 'undefined' || !(gl instanceof WebGL2RenderingContext))
      throw new Error(`${label}: the renderer's context is not WebGL2`);
    if (!gl.getExtension('EXT_color_buffer_float'))
      throw new Error(`${label}: this browser's WebGL2 cannot render to float textures (EXT_color_buffer_float is missing)`);
    return gl;
  }

  // The glTF's own material stays (the fallback texture, or a volume asset's vertex colours); one
  // message.
  fail(e, label) {
    const text = e && e.message ? e.message : String(e);
    this.error = text.startsWith(label) ? text : `${label}: ${text}`;
    if (this.blender) this.blender.dispose();
    this.blender = null;
    this.disposeVolume();
    console.error(`${kExtension}: ${this.error}; showing the fallback ${this.isVolume ? 'vertex colours' : 'texture'}`);
  }

  // Frees a volume asset's index textures (three.js deletes them from the context).
  disposeVolume() {
    if (this.volume) for (const key of ['u_volumeBricks', 'u_volumeRecords']) this.volume[key].value.dispose();
    this.volume = null;
  }

  start() {
    const gl = this.renderer.getContext();
    if (this.data.volume) this.volume = volumeUniforms(gl, this.data.volume);
    this.blender = new Blender(gl, this.data);
    this.blender.blendProgram(this.options);  // the first view's program, compiled at load
    this.renderer.resetState();
    this.material = this.createMaterial(this.meshes[0].material);
    for (const mesh of this.meshes) {
      this.originals.set(mesh, mesh.material);
      mesh.material = this.material;
    }
    const canvas = this.renderer.domElement;
    canvas.addEventListener('webglcontextlost', this.onLost);
    canvas.addEventListener('webglcontextrestored', this.onRestored);
  }

  // Unlit, as the export's own material (KHR_materials_unlit): the view's colour is linear light,
  // sampled as the player does (sampleAtlas, sampleVolume), and the renderer encodes it for its
  // output.
  createMaterial(original) {
    const volume = this.volume !== null;
    const material = new MeshBasicMaterial({map: volume ? null : this.map, side: original.side,
                                            name: `${original.name || 'proxy'} (machtex view)`});
    material.toneMapped = this.toneMapped;
    material.onBeforeCompile = (shader) => (volume ? this.sampleVolume(shader) : this.sampleAtlas(shader));
    material.customProgramCacheKey = () => (volume ? kVolumeProgramKey : kProgramKey);
    material.onBeforeRender = (renderer, scene, camera, geometry, object) => this.beforeRender(renderer, camera, object);
    return material;
  }

  // An atlas asset: the map (the view) at the mesh's uv with kViewSampling.
  sampleAtlas(shader) {
    shader.uniforms.machtexUnseen = this.unseen;
    shader.fragmentShader = shader.fragmentShader
      .replace('#include <map_pars_fragment>', `#include <map_pars_fragment>\nuniform vec3 machtexUnseen;\n${kViewSampling}`)
      .replace('#include <map_fragment>', 'diffuseColor.rgb *= machtexSampleView(map, vMapUv, machtexUnseen).rgb;');
    if (!shader.fragmentShader.includes('machtexSampleView(map'))
      console.error(`${kExtension}: this three.js's MeshBasicMaterial has no map_fragment chunk to replace: the view is not sampled as the player does`);
  }

  // A volume asset (EXTENSION.md "Drawing a volume asset"): the view at the fragment's point in the
  // asset's world frame through the grid (kVolumeSampling). That frame is the mesh's own: node 0's
  // matrix, which maps it to glTF's, is the object's matrix in three.js, so the point is the vertex
  // position before the model matrix (as viewerOf takes the viewer into the same frame). The mesh
  // has no uvs: the view is a uniform of its own, not the map.
  sampleVolume(shader) {
    Object.assign(shader.uniforms, this.volume, {machtexUnseen: this.unseen, machtexView: {value: this.map}});
    const point = '#include <common>\nvarying vec3 vMachtexPoint;  // the asset\'s world frame';
    shader.vertexShader = shader.vertexShader.replace('#include <common>', point)
      .replace('#include <skinning_vertex>', '#include <skinning_vertex>\nvMachtexPoint = transformed;');
    shader.fragmentShader = shader.fragmentShader.replace('#include <common>', point)
      .replace('#include <map_pars_fragment>',
               `#include <map_pars_fragment>\nuniform sampler2D machtexView;\nuniform vec3 machtexUnseen;\n${kViewSampling}\n${kVolumeSampling}`)
      .replace('#include <map_fragment>', 'diffuseColor.rgb *= machtexSampleVolume(machtexView, vMachtexPoint, machtexUnseen).rgb;');
    if (!shader.vertexShader.includes('vMachtexPoint = transformed') || !shader.fragmentShader.includes('machtexSampleVolume(machtexView'))
      console.error(`${kExtension}: this three.js's MeshBasicMaterial lacks the chunks the volume lookup replaces: the view is not sampled as the player does`);
  }

  // The viewer, `camera`'s position in the asset's world frame (the mesh's own frame: its node's
  // matrix maps that frame to the scene's).
  viewerOf(camera, object) {
    _position.setFromMatrixPosition(camera.matrixWorld).applyMatrix4(_inverse.copy(object.matrixWorld).invert());
    return [_position.x, _position.y, _position.z];
  }

  // The view target of (camera, object), most recently used last.
  viewFor(camera, object) {
    const key = `${camera.id}/${object.id}`;
    let view = this.views.get(key);
    if (view) {
      this.views.delete(key);
    } else if (this.views.size >= this.maxViews) {
      const [oldest] = this.views.keys();
      view = this.views.get(oldest);
      this.views.delete(oldest);
      view.viewer = null;
    } else {
      view = this.blender.createView();
    }
    this.views.set(key, view);
    return view;
  }

  // Before the asset is drawn for `camera`: its view re-blended if the viewer or the options
  // changed, and the map pointed at it. GL state is what three.js cached again afterwards.
  beforeRender(renderer, camera, object) {
    if (!this.blender && this.restorePending) this.rebuild();
    if (!this.blender) return;
    const viewer = this.viewerOf(camera, object);
    const view = this.viewFor(camera, object);
    const blend = !this.blender.holds(view, viewer, this.options);
    if (!blend && this.map.sourceTexture === view.texture) return;
    const target = renderer.getRenderTarget(), face = renderer.getActiveCubeFace(), level = renderer.getActiveMipmapLevel();
    if (blend) {
      const ms = this.blender.blend(viewer, this.options, view, {wait: this.waitForGpu});
      this.stats.views += 1;
      this.stats.lastMs = ms;
      this.stats.totalMs += ms;
    }
    this.map.sourceTexture = view.texture;
    // three.js binds the map again only for state it believes changed: reset its cache.
    renderer.resetState();
    renderer.setRenderTarget(target, face, level);
    if (camera.viewport) renderer.state.viewport(camera.viewport);  // an ArrayCamera's sub-view
  }

  contextLost() {
    this.lost = true;
    this.blender = null;  // its objects went with the context
    this.views.clear();
    this.map.sourceTexture = null;
  }

  contextRestored() {
    this.lost = false;
    this.restorePending = true;
  }

  // After a restored context: the data uploaded again from what was decoded at load.
  rebuild() {
    this.restorePending = false;
    try {
      this.blender = new Blender(this.renderer.getContext(), this.data);
      this.stats.restores += 1;
    } catch (e) {
      this.fail(e, this.data.name);
      for (const [mesh, original] of this.originals) mesh.material = original;
    }
  }

  // The view texture `camera` last drew `object` with: {width, height, pixels: RGBA float32,
  // atlas row 0 first, alpha = texel state}, or null before it has.
  readView(camera, object = this.meshes[0]) {
    const view = this.views.get(`${camera.id}/${object.id}`);
    if (!this.blender || !view || view.viewer === null) return null;
    const target = this.renderer.getRenderTarget();
    const pixels = this.blender.readBlend(view);
    this.renderer.resetState();
    this.renderer.setRenderTarget(target);
    return {width: this.data.atlas.width, height: this.data.atlas.height, pixels};
  }

  // Sets a THREE.PerspectiveCamera (without a parent) to capture camera `name` of the asset (or to
  // `name` itself, a camera of the project's JSON as mtex_gltf.js parseCameraJson returns it) where
  // `object` is in the scene: its pose, and a projection from its intrinsics for a width × height
  // frame (its own size by default; else its vertical field of view, centred, as the player does).
  // The projection matrix is set directly: do not call updateProjectionMatrix() afterwards.
  placeCamera(camera, name, {width, height, object = this.meshes[0], near = camera.near, far = camera.far} = {}) {
    const c = typeof name === 'string' ? this.data && this.data.cameras.find((d) => d.name === name) : name;
    if (!c) throw new Error(`${kExtension}: no capture camera '${name}' (the asset has ${this.cameras.join(', ')})`);
    const w = width || c.width, h = height || c.height;
    const [fx, fy, cx, cy, skew] = intrinsicsFor(c, w, h);
    const R = c.R;
    // Camera -> asset world: [R^T | centre], three's camera axes (y up, looking along -z) flipped
    // to the project's (+y down, +z forward).
    const toWorld = new Matrix4().set(R[0], -R[3], -R[6], c.center[0], R[1], -R[4], -R[7], c.center[1],
                                      R[2], -R[5], -R[8], c.center[2], 0, 0, 0, 1);
    object.updateWorldMatrix(true, false);
    camera.matrix.multiplyMatrices(object.matrixWorld, toWorld);
    camera.matrix.decompose(camera.position, camera.quaternion, camera.scale);
    camera.updateMatrixWorld(true);
    camera.near = near;
    camera.far = far;
    const a = -(far + near) / (far - near), b = -2 * far * near / (far - near);
    camera.projectionMatrix.set(2 * fx / w, -2 * skew / w, 1 - 2 * cx / w, 0,
                                0, 2 * fy / h, 2 * cy / h - 1, 0,
                                0, 0, a, b,
                                0, 0, -1, 0);
    camera.projectionMatrixInverse.copy(camera.projectionMatrix).invert();
  }

  // Frees every GL object the plugin made (textures, framebuffers, programs) and gives the meshes
  // their own material (the fallback texture) back.
  dispose() {
    this.disposed = true;
    const canvas = this.renderer && this.renderer.domElement;
    if (canvas) {
      canvas.removeEventListener('webglcontextlost', this.onLost);
      canvas.removeEventListener('webglcontextrestored', this.onRestored);
    }
    if (this.blender) this.blender.dispose();
    this.blender = null;
    this.views.clear();
    for (const [mesh, original] of this.originals) mesh.material = original;
    this.originals.clear();
    if (this.material) this.material.dispose();
    this.disposeVolume();
    this.map.dispose();
    this.map.sourceTexture = null;
    if (this.renderer) this.renderer.resetState();
  }
}
