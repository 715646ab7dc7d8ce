// Reads a GLB written by `machtex export`: the glTF container, the proxy mesh (mesh 0), the
// fallback texture and the vendor extension MACHTEX_view_dependent (runtime/web/EXTENSION.md),
// with its data images decoded exactly (png.js) and checked against each other; and, from the
// first bytes of a file still arriving, what the player draws before that (readGlbHead,
// proxyByteEnd, readMachtexProxy: the proxy and the fallback image). Every failure is an Error
// whose message, one line, names the file and what is wrong with it; no other error escapes on
// any input (tests/fuzz/js/glb_fuzz.mjs feeds it broken files to hold it to that).

import {decodePng} from './png.js';

export const kExtension = 'MACHTEX_view_dependent';
export const kVersion = 1;
export const kSamplesPerRow = 2048;
export const kMaxRowsPerPage = 4096;

// Texel table kinds (EXTENSION.md "Texel table entry").
export const kKindEmpty = 0, kKindSeen = 1, kKindHole = 2, kKindGutter = 3;

const kGlbMagic = 0x46546c67, kChunkJson = 0x4e4f534a, kChunkBin = 0x004e4942;

// A value of the file's JSON as messages show it: as JSON (a string in quotes), on one line, at
// most 60 characters.
const clip = (t) => (t.length > 60 ? `${t.slice(0, 57)}...` : t);
const show = (v) => clip(String(JSON.stringify(v)));
// The same for a value that should be a string: as it is where it has no control characters.
const showString = (v) => (typeof v === 'string' && !/\p{Cc}/u.test(v) ? clip(v) : show(v));

// A message of someone else's (JSON.parse's) on one line.
const oneLine = (m) => String(m).replace(/\s+/g, ' ').slice(0, 200);

// list[index] where list is an array and index one of its indices, else undefined: an index from
// the file never reaches Array.prototype ('length', 'constructor') or a hole.
const isIndex = (list, index) => Array.isArray(list) && Number.isInteger(index) && index >= 0 && index < list.length;
const element = (list, index) => (isIndex(list, index) ? list[index] : undefined);

function parseGlb(buffer, name) {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  if (buffer.byteLength < 20) fail('too short to be a GLB file');
  const view = new DataView(buffer);
  if (view.getUint32(0, true) !== kGlbMagic) fail('not a GLB file (bad magic)');
  if (view.getUint32(4, true) !== 2) fail(`GLB version ${view.getUint32(4, true)}, expected 2`);
  const length = view.getUint32(8, true);
  if (length !== buffer.byteLength) fail(`truncated or padded: the header says ${length} bytes, the file has ${buffer.byteLength}`);
  let pos = 12, json = null, bin = null;
  while (pos + 8 <= length) {
    const chunkLength = view.getUint32(pos, true), type = view.getUint32(pos + 4, true);
    if (pos + 8 + chunkLength > length) fail('a chunk runs past the end of the file');
    const data = new Uint8Array(buffer, pos + 8, chunkLength);
    if (type === kChunkJson && json === null) {
      try {
        json = JSON.parse(new TextDecoder().decode(data));
      } catch (e) {
        fail(`its JSON chunk does not parse (${oneLine(e.message)})`);
      }
    } else if (type === kChunkBin && bin === null) {
      bin = data;
    }
    pos += 8 + ((chunkLength + 3) & ~3);
  }
  if (json === null) fail('no JSON chunk');
  return {json, bin: bin || new Uint8Array(0)};
}

function bufferViewBytes(gltf, bin, index, what, fail) {
  const bv = element(gltf.bufferViews, index);
  if (!bv || typeof bv !== 'object') fail(`${what}: bufferView ${show(index)} does not exist`);
  if (bv.buffer !== 0) fail(`${what}: bufferView ${index} is not in the GLB's binary chunk`);
  const offset = bv.byteOffset ?? 0;
  if (!(isInt(offset) && offset >= 0 && isInt(bv.byteLength) && bv.byteLength >= 0 && offset + bv.byteLength <= bin.length))
    fail(`${what}: bufferView ${index} lies outside the binary chunk`);
  // glTF 2.0 (3.6.2.4): a stride is a multiple of 4 from 4 to 252.
  const stride = bv.byteStride ?? 0;
  if (!(stride === 0 || (isInt(stride) && stride >= 4 && stride <= 252 && stride % 4 === 0)))
    fail(`${what}: bufferView ${index} has byteStride ${show(bv.byteStride)}, not a multiple of 4 from 4 to 252`);
  return {bytes: bin.subarray(offset, offset + bv.byteLength), stride};
}

const kComponents = new Map([['SCALAR', 1], ['VEC2', 2], ['VEC3', 3], ['VEC4', 4]]);
const kComponentTypes = new Map([[5121, Uint8Array], [5123, Uint16Array], [5125, Uint32Array], [5126, Float32Array]]);

function readAccessor(gltf, bin, index, what, fail) {
  const acc = element(gltf.accessors, index);
  if (!acc || typeof acc !== 'object') fail(`${what}: accessor ${show(index)} does not exist`);
  const Type = kComponentTypes.get(acc.componentType);
  const n = kComponents.get(acc.type);
  if (!Type || !n) fail(`${what}: unsupported accessor type ${showString(acc.type)}/${show(acc.componentType)}`);
  if (acc.sparse) fail(`${what}: sparse accessors are not supported`);
  if (!(isInt(acc.count) && acc.count >= 0)) fail(`${what}: accessor ${index} has count ${show(acc.count)}, not a non-negative integer`);
  const start = acc.byteOffset ?? 0;
  if (!(isInt(start) && start >= 0)) fail(`${what}: accessor ${index} has byteOffset ${show(acc.byteOffset)}, not a non-negative integer`);
  const {bytes, stride} = bufferViewBytes(gltf, bin, acc.bufferView, what, fail);
  const size = Type.BYTES_PER_ELEMENT * n;
  const step = stride || size;
  if (step < size) fail(`${what}: accessor ${index}'s bufferView has byteStride ${step}, less than its elements' ${size} bytes`);
  if (acc.count > 0 && start + (acc.count - 1) * step + size > bytes.length) fail(`${what}: accessor ${index} runs past its bufferView`);
  const out = new Type(acc.count * n);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const get = {1: 'getUint8', 2: 'getUint16', 4: Type === Float32Array ? 'getFloat32' : 'getUint32'}[Type.BYTES_PER_ELEMENT];
  for (let i = 0; i < acc.count; ++i)
    for (let c = 0; c < n; ++c) out[i * n + c] = view[get](start + i * step + c * Type.BYTES_PER_ELEMENT, true);
  return out;
}

function imageBytes(gltf, bin, index, what, fail) {
  const image = element(gltf.images, index);
  if (!image || typeof image !== 'object') fail(`${what}: image ${show(index)} does not exist`);
  if (image.bufferView === undefined) fail(`${what}: image ${index} is not stored in the GLB (no bufferView)`);
  if (image.mimeType !== 'image/png') fail(`${what}: image ${index} is ${showString(image.mimeType)}, expected image/png`);
  return bufferViewBytes(gltf, bin, image.bufferView, what, fail).bytes;
}

const isInt = (v) => Number.isInteger(v);
const isNumArray = (v, n) => Array.isArray(v) && v.length === n && v.every((x) => typeof x === 'number' && Number.isFinite(x));

function checkCamera(c, i, fail) {
  const at = `camera ${i}${c && typeof c.name === 'string' ? ` ('${showString(c.name)}')` : ''}`;
  if (!c || typeof c.name !== 'string' || c.name === '') fail(`${at}: no name`);
  if (!(isInt(c.width) && c.width > 0 && isInt(c.height) && c.height > 0)) fail(`${at}: width and height must be positive integers`);
  if (!isNumArray(c.K, 5) || !(c.K[0] > 0 && c.K[1] > 0)) fail(`${at}: K must be 5 finite numbers with positive focal lengths`);
  if (!isNumArray(c.R, 9)) fail(`${at}: R must be 9 finite numbers`);
  if (!isNumArray(c.t, 3)) fail(`${at}: t must be 3 finite numbers`);
  if (!isNumArray(c.center, 3)) fail(`${at}: center must be 3 finite numbers`);
  return {name: c.name, width: c.width, height: c.height, K: c.K.slice(), R: c.R.slice(), t: c.t.slice(), center: c.center.slice()};
}

// Loads everything the player needs from a GLB held in `buffer` (an ArrayBuffer). `name`
// (the URL) prefixes every error message. `progress(fraction)` is called while decoding;
// `limits({atlas, samplePages})`, called before decoding, returns a message that refuses the
// file (a GPU limit) or null.
export async function loadMachtexGlb(buffer, name = 'scene.glb', progress = () => {}, limits = () => null) {
  const {json, bin} = parseGlb(buffer, name);
  return readMachtexGltf(json, bin, name, progress, limits);
}

// The start of a GLB that is still arriving, `prefix` (a Uint8Array of its first bytes): null
// until its JSON chunk and the binary chunk's header are in, then {json, binStart, binLength}:
// the parsed JSON, the file offset of the binary chunk's first byte and the length it declares
// (0 without a binary chunk). Throws on bytes that are no GLB; the whole file's parse
// (loadMachtexGlb) is the one that says what is wrong with a file.
export function readGlbHead(prefix, name = 'scene.glb') {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  if (prefix.length < 20) return null;
  const view = new DataView(prefix.buffer, prefix.byteOffset, prefix.byteLength);
  if (view.getUint32(0, true) !== kGlbMagic) fail('not a GLB file (bad magic)');
  if (view.getUint32(4, true) !== 2) fail(`GLB version ${view.getUint32(4, true)}, expected 2`);
  const length = view.getUint32(8, true), jsonLength = view.getUint32(12, true);
  if (view.getUint32(16, true) !== kChunkJson) fail('its first chunk is not JSON');
  // Chunk lengths are uint32: padded in plain arithmetic (& would wrap them to int32).
  if (20 + jsonLength > length) fail('a chunk runs past the end of the file');
  const jsonEnd = 20 + Math.ceil(jsonLength / 4) * 4;
  if (prefix.length < Math.min(jsonEnd + 8, length)) return null;
  let json;
  try {
    json = JSON.parse(new TextDecoder().decode(prefix.subarray(20, 20 + jsonLength)));
  } catch (e) {
    fail(`its JSON chunk does not parse (${oneLine(e.message)})`);
  }
  const hasBin = jsonEnd + 8 <= Math.min(length, prefix.length) && view.getUint32(jsonEnd + 4, true) === kChunkBin;
  return {json, binStart: jsonEnd + 8, binLength: hasBin ? view.getUint32(jsonEnd, true) : 0};
}

// How many bytes of the binary chunk readMachtexProxy reads (the proxy's accessors and the
// fallback image lie within them), or Infinity where the JSON does not say.
export function proxyByteEnd(gltf) {
  const ext = gltf && gltf.extensions && gltf.extensions[kExtension];
  if (!ext) return Infinity;
  const fail = () => { throw new Error('not readable early'); };
  let prim, image;
  try {
    prim = proxyPrimitive(gltf, ext, fail);
    image = element(gltf.images, fallbackImageIndex(gltf, ext, fail));
  } catch {
    return Infinity;
  }
  const attrs = prim.attributes || {};
  const accessors = [attrs.POSITION, attrs.TEXCOORD_0, attrs.COLOR_0, prim.indices].filter((a) => a !== undefined).map((a) => element(gltf.accessors, a));
  let end = 0;
  for (const index of [...accessors.map((acc) => acc && acc.bufferView), image && image.bufferView]) {
    const bv = element(gltf.bufferViews, index), offset = bv && (bv.byteOffset ?? 0);
    if (!bv || !isInt(offset) || !isInt(bv.byteLength)) return Infinity;
    end = Math.max(end, offset + bv.byteLength);
  }
  return end;
}

// What the player draws before the view-dependent data is decoded: the extension's header (the
// atlas and the cameras), the proxy mesh and the fallback texture's PNG bytes (`fallbackPng`,
// for the browser's own image decoder), from the JSON and the binary chunk's first
// proxyByteEnd(gltf) bytes or more (`bin`, a Uint8Array). Errors as readMachtexGltf's.
export function readMachtexProxy(gltf, bin, name = 'scene.glb') {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  const head = readHeader(gltf, fail);
  const mesh = readProxy(gltf, bin, head, fail);
  const fallbackPng = fallbackImage(gltf, bin, head.ext, fail);
  return {name, atlas: {width: head.W, height: head.H, pages: head.pages}, cameras: head.cameras, mesh, fallbackPng,
          isVolume: Boolean(head.volume)};
}

// The same from a glTF already parsed: its JSON and its binary buffer 0 (a Uint8Array), as a
// glTF loader holds them (three.js's GLTFParser: parser.json and the 'buffer' 0 dependency).
export async function readMachtexGltf(gltf, bin, name = 'scene.glb', progress = () => {}, limits = () => null) {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  const head = readHeader(gltf, fail);
  const {ext, W, H, pages, rowsPerPage} = head;
  const mesh = readProxy(gltf, bin, head, fail);
  const samplePages = ext.sampleCount === 0 ? 0 : Math.ceil(ext.sampleCount / (kSamplesPerRow * rowsPerPage));
  const sources = dataImageSources(gltf, bin, ext, samplePages, limits, fail);
  if (head.volume) sources.bricks = imageBytes(gltf, bin, head.volume.image, 'volume.bricks', fail);
  const fallbackBytes = fallbackImage(gltf, bin, ext, fail);
  const relief = ext.relief === undefined ? null : readReliefHeader(gltf, bin, ext.relief, pages, fail);
  const images = await decodeImages(sources, fallbackBytes, relief, name, progress);
  checkImageSizes(images, head, samplePages, fail);
  const table = images.texels.data;
  const maxCount = checkTexelTable(table, W, H, ext, fail, Boolean(head.volume));
  checkSamples(images, head, samplePages, fail);
  const volume = head.volume ? readVolume(images.bricks, head.volume, ext.texelCount, fail) : null;

  // Positions: three planes of float32 bytes (little-endian) -> xyz per texel.
  const texelTotal = W * H, pos = new Float32Array(4 * texelTotal);
  const bytes = images.positions.data, dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  for (let c = 0; c < 3; ++c)
    for (let i = 0; i < texelTotal; ++i) pos[4 * i + c] = dv.getFloat32(4 * (c * texelTotal + i), true);
  const reliefData = relief ? readReliefField(images, relief, table, W, H, fail) : null;

  const node = element(gltf.nodes, ext.node ?? 0);
  const matrix = node && isNumArray(node.matrix, 16) ? node.matrix.slice() : [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  const blend = ext.blend || {};
  return {
    name, atlas: {width: W, height: H, pages}, encoding: ext.encoding, texelCount: ext.texelCount,
    sampleCount: ext.sampleCount, samplesPerRow: kSamplesPerRow, rowsPerPage, samplePages, maxSamplesPerTexel: maxCount,
    cameras: head.cameras, mesh, matrix, meshIndex: ext.mesh ?? 0, nodeIndex: ext.node ?? 0,
    texels: table, positions: pos, fallback: images.fallback, relief: reliefData, volume,
    sampleCameras: images.sampleCameras.map((i) => i.data), sampleTn: images.sampleTn.map((i) => i.data),
    sampleTm: images.sampleTm.map((i) => i.data), sampleRows: images.sampleCameras.map((i) => i.height),
    defaults: {mode: blend.mode, weights: blend.weights, k: blend.k, fdiWidth: blend.fdiWidth},
    fallbackViewer: ext.fallback && isNumArray(ext.fallback.viewer, 3) ? ext.fallback.viewer.slice() : null,
  };
}

// The extension object's header: version, atlas, encoding, counts, sample layout, cameras.
function readHeader(gltf, fail) {
  const ext = gltf.extensions && gltf.extensions[kExtension];
  if (!ext) fail(`has no ${kExtension} extension: it is a plain glTF file, not a machtex export`);
  if (ext.version !== kVersion) fail(`${kExtension} version ${show(ext.version)}, this player reads version ${kVersion}`);
  const atlas = ext.atlas || {};
  const W = atlas.width, H = atlas.height, pages = atlas.pages ?? 1;
  if (!(isInt(W) && W > 0 && isInt(H) && H > 0)) fail('atlas width and height must be positive integers');
  if (!(isInt(pages) && pages > 0 && H % pages === 0)) fail(`atlas pages ${show(pages)} do not divide its height ${H}`);
  if (ext.encoding !== 'srgb8' && ext.encoding !== 'half') fail(`unknown sample encoding '${showString(ext.encoding)}'`);
  if (!(isInt(ext.texelCount) && ext.texelCount >= 0)) fail('texelCount must be a non-negative integer');
  if (!(isInt(ext.sampleCount) && ext.sampleCount >= 0)) fail('sampleCount must be a non-negative integer');
  if (ext.samplesPerRow !== kSamplesPerRow) fail(`samplesPerRow is ${show(ext.samplesPerRow)}, expected ${kSamplesPerRow}`);
  const rowsPerPage = ext.rowsPerPage;
  if (!(isInt(rowsPerPage) && rowsPerPage > 0 && rowsPerPage <= kMaxRowsPerPage)) fail(`rowsPerPage ${show(rowsPerPage)} is not in 1..${kMaxRowsPerPage}`);
  if (!Array.isArray(ext.cameras) || ext.cameras.length === 0 || ext.cameras.length > 65535) fail('cameras must be a list of 1..65535 cameras');
  const cameras = ext.cameras.map((c, i) => checkCamera(c, i, fail));
  const names = new Set();
  for (const c of cameras) {
    if (names.has(c.name)) fail(`two cameras are named '${showString(c.name)}'`);
    names.add(c.name);
  }
  const volume = ext.volume === undefined ? null : readVolumeHeader(ext, W, pages, fail);
  return {ext, W, H, pages, half: ext.encoding === 'half', rowsPerPage, cameras, volume};
}

// The largest `volume.reach` this player takes: its lookup visits (2 ceil(reach) + 1)^3 voxels
// per pixel off the band of voxels.
export const kMaxVolumeReach = 8;

// A volume asset's `volume` object (EXTENSION.md "Volume assets") and what it rules out: relief,
// any records layout but 2048 wide in one page. The grid's numbers are float32, as VOXG's.
function readVolumeHeader(ext, W, pages, fail) {
  const v = ext.volume;
  if (!v || typeof v !== 'object' || Array.isArray(v)) fail('volume must be an object');
  if (ext.relief !== undefined) fail('a volume asset has no relief, and this one has both volume and relief');
  if (W !== kSamplesPerRow || pages !== 1)
    fail(`a volume asset's atlas is its records, ${kSamplesPerRow} wide in 1 page: this one is ${W} wide in ${pages} page(s)`);
  if (!isNumArray(v.origin, 3)) fail('volume.origin must be 3 finite numbers');
  if (!(typeof v.voxelSize === 'number' && v.voxelSize > 0 && Number.isFinite(v.voxelSize) && Math.fround(v.voxelSize) > 0))
    fail('volume.voxelSize must be a positive number');
  if (!isInt(v.bricks)) fail('volume.bricks (the brick table image) is missing');
  if (!(isInt(v.brickCount) && v.brickCount >= 1)) fail(`volume.brickCount ${show(v.brickCount)} is not a positive integer`);
  const reach = v.reach ?? 2;
  if (!(typeof reach === 'number' && reach >= 0 && reach <= kMaxVolumeReach))
    fail(`volume.reach ${show(v.reach)} is not a number of voxel sizes from 0 to ${kMaxVolumeReach}`);
  return {origin: v.origin.map(Math.fround), voxelSize: Math.fround(v.voxelSize), image: v.bricks, brickCount: v.brickCount,
          reach: Math.fround(reach)};
}

// The proxy: mesh `ext.mesh` (0), one triangle primitive with POSITION and TEXCOORD_0.
function proxyPrimitive(gltf, ext, fail) {
  const meshIndex = ext.mesh ?? 0;
  const mesh = element(gltf.meshes, meshIndex);
  const prim = mesh && element(mesh.primitives, 0);
  if (!prim || typeof prim !== 'object') fail(`mesh ${show(meshIndex)} (the proxy) has no primitive`);
  return prim;
}

// For an atlas asset: POSITION and TEXCOORD_0 (`uvs`); for a volume asset (`head.volume`):
// POSITION and COLOR_0 (`colours`, float32 linear rgb: the fallback at each vertex), no uvs.
function readProxy(gltf, bin, head, fail) {
  const prim = proxyPrimitive(gltf, head.ext, fail);
  if (prim.mode !== undefined && prim.mode !== 4) fail('the proxy primitive is not a triangle list');
  const attrs = prim.attributes || {};
  const second = head.volume ? 'COLOR_0' : 'TEXCOORD_0', size = head.volume ? 3 : 2;
  if (attrs.POSITION === undefined || attrs[second] === undefined) fail(`the proxy has no POSITION or ${second}`);
  const positions = readAccessor(gltf, bin, attrs.POSITION, 'POSITION', fail);
  const values = readAccessor(gltf, bin, attrs[second], second, fail);
  if (!(positions instanceof Float32Array) || !(values instanceof Float32Array)) fail(`POSITION and ${second} must be float`);
  const vertexCount = positions.length / 3;
  if (!Number.isInteger(vertexCount)) fail('POSITION is not a list of 3-vectors');
  if (values.length !== size * vertexCount) fail(`POSITION and ${second} differ in count`);
  let indices;
  if (prim.indices !== undefined) indices = Uint32Array.from(readAccessor(gltf, bin, prim.indices, 'indices', fail));
  else indices = Uint32Array.from({length: vertexCount}, (_, i) => i);
  if (indices.length % 3 !== 0) fail('the proxy index count is not a multiple of 3');
  for (const i of indices) if (i >= vertexCount) fail(`proxy index ${i} is out of range (${vertexCount} vertices)`);
  for (const v of positions) if (!Number.isFinite(v)) fail('the proxy has a non-finite vertex');
  if (!head.volume) return {positions, uvs: values, indices};
  for (const v of values) if (!Number.isFinite(v)) fail('the proxy has a non-finite COLOR_0');
  return {positions, colours: values, indices};
}

// The data images' PNG bytes, after the GPU's limits are checked on the extension's sizes.
function dataImageSources(gltf, bin, ext, samplePages, limits, fail) {
  const images = ext.images || {};
  const one = (key) => {
    if (!isInt(images[key])) fail(`images.${key} is missing`);
    return imageBytes(gltf, bin, images[key], `images.${key}`, fail);
  };
  const perPage = (key) => {
    const list = Array.isArray(images[key]) ? images[key] : [images[key]];
    if (!list.every(isInt)) fail(`images.${key} is missing`);
    return list.map((index, page) => imageBytes(gltf, bin, index, `images.${key}[${page}]`, fail));
  };
  const refused = limits({atlas: {width: ext.atlas.width, height: ext.atlas.height, pages: ext.atlas.pages ?? 1}, samplePages});
  if (refused) throw new Error(refused);
  const sources = {texels: one('texels'), positions: one('positions'), sampleCameras: perPage('sampleCameras'),
                   sampleTn: perPage('sampleTn'), sampleTm: perPage('sampleTm')};
  for (const key of ['sampleCameras', 'sampleTn', 'sampleTm'])
    if (sources[key].length !== Math.max(samplePages, 1) && !(samplePages === 0 && sources[key].length === 0))
      fail(`images.${key} has ${sources[key].length} page(s), sampleCount ${ext.sampleCount} needs ${samplePages}`);
  const counts = ['sampleCameras', 'sampleTn', 'sampleTm'].map((key) => sources[key].length);
  if (counts[1] !== counts[0] || counts[2] !== counts[0])
    fail(`images.sampleCameras, sampleTn and sampleTm have ${counts.join(', ')} pages, not one each`);
  return sources;
}

// The fallback texture's PNG bytes: material `fallback.material` (0)'s baseColorTexture.
// A volume asset's is `fallback.image` instead, one texel per record (its material has no texture).
function fallbackImageIndex(gltf, ext, fail) {
  if (ext.volume !== undefined) {
    const image = ext.fallback && ext.fallback.image;
    if (!isInt(image)) fail('fallback.image (a volume asset\'s fallback blend) is missing');
    return image;
  }
  const materialIndex = (ext.fallback && ext.fallback.material) ?? 0;
  const material = element(gltf.materials, materialIndex);
  const texInfo = material && material.pbrMetallicRoughness && material.pbrMetallicRoughness.baseColorTexture;
  const texture = texInfo && element(gltf.textures, texInfo.index);
  if (!texture || !isInt(texture.source)) fail(`material ${show(materialIndex)} has no baseColorTexture (the fallback texture)`);
  return texture.source;
}

function fallbackImage(gltf, bin, ext, fail) {
  return imageBytes(gltf, bin, fallbackImageIndex(gltf, ext, fail), 'the fallback texture', fail);
}

// Relief (optional, EXTENSION.md "Relief"): the field image's bytes and the march's parameters.
function readReliefHeader(gltf, bin, r, pages, fail) {
  if (!r || typeof r !== 'object') fail('relief must be an object');
  if (!isInt(r.field)) fail('relief.field is missing');
  if (!Array.isArray(r.pages) || r.pages.length !== pages) fail(`relief.pages must list ${pages} [min, max] pair(s), one per atlas page`);
  r.pages.forEach((b, i) => {
    if (!isNumArray(b, 2) || !(b[0] <= b[1])) fail(`relief.pages[${i}] must be [min, max] with min <= max`);
  });
  if (!(typeof r.range === 'number' && r.range > 0 && Number.isFinite(r.range))) fail('relief.range must be a positive number');
  const m = r.march || {};
  if (!(isInt(m.maxSteps) && m.maxSteps >= 1 && m.maxSteps <= 1024)) fail('relief.march.maxSteps must be an integer from 1 to 1024');
  if (!(isInt(m.refineSteps) && m.refineSteps >= 0 && m.refineSteps <= 16)) fail('relief.march.refineSteps must be an integer from 0 to 16');
  if (!(typeof m.minCos === 'number' && m.minCos >= 1e-3 && m.minCos <= 1)) fail('relief.march.minCos must be a number in [0.001, 1]');
  if (!(Array.isArray(m.tileSizes) && m.tileSizes.length === 1 && m.tileSizes[0] === 8))
    fail('relief.march.tileSizes must be [8]');
  for (const key of ['fadeStart', 'fadeEnd'])
    if (!(typeof m[key] === 'number' && m[key] >= 0 && m[key] <= 180)) fail(`relief.march.${key} must be a number of degrees from 0 to 180`);
  if (r.crossesSeams !== undefined && typeof r.crossesSeams !== 'boolean') fail('relief.crossesSeams must be true or false');
  const c = r.crossings;
  if (c !== undefined) {
    if (r.crossesSeams !== true) fail('relief.crossings is present but relief.crossesSeams is not true');
    if (!c || typeof c !== 'object' || !isInt(c.image)) fail('relief.crossings.image is missing');
    if (!(isInt(c.count) && c.count > 0)) fail('relief.crossings.count must be a positive integer');
  }
  return {fieldBytes: imageBytes(gltf, bin, r.field, 'relief.field', fail), range: r.range,
          pages: r.pages.map((b) => [Math.fround(b[0]), Math.fround(b[1])]), crossesSeams: r.crossesSeams === true,
          crossingBytes: c ? imageBytes(gltf, bin, c.image, 'relief.crossings', fail) : null, crossingCount: c ? c.count : 0,
          march: {maxSteps: m.maxSteps, refineSteps: m.refineSteps, minCos: Math.fround(m.minCos),
                  fadeStart: Math.fround(m.fadeStart), fadeEnd: Math.fround(m.fadeEnd)}};
}

// Every PNG decoded (png.js), all at once; `progress(fraction)` after each.
async function decodeImages(sources, fallbackBytes, relief, name, progress) {
  let done = 0;
  const total = 3 + 3 * sources.sampleCameras.length + (relief ? 1 : 0) + (relief && relief.crossingBytes ? 1 : 0) +
      (sources.bricks ? 1 : 0);
  const decode = (bytes, what) => decodePng(bytes, `${name}: ${what}`).then((img) => {
    progress(++done / total);
    return img;
  });
  const jobs = {
    texels: decode(sources.texels, 'images.texels'),
    positions: decode(sources.positions, 'images.positions'),
    fallback: decode(fallbackBytes, 'the fallback texture'),
    sampleCameras: Promise.all(sources.sampleCameras.map((b, i) => decode(b, `images.sampleCameras[${i}]`))),
    sampleTn: Promise.all(sources.sampleTn.map((b, i) => decode(b, `images.sampleTn[${i}]`))),
    sampleTm: Promise.all(sources.sampleTm.map((b, i) => decode(b, `images.sampleTm[${i}]`))),
    field: relief ? decode(relief.fieldBytes, 'relief.field') : null,
    crossings: relief && relief.crossingBytes ? decode(relief.crossingBytes, 'relief.crossings') : null,
    bricks: sources.bricks ? decode(sources.bricks, 'volume.bricks') : null,
  };
  // Every decode settles before the first failure is reported (no decode is left running).
  const keys = Object.keys(jobs), settled = await Promise.allSettled(keys.map((k) => jobs[k]));
  const failed = settled.find((s) => s.status === 'rejected');
  if (failed) throw failed.reason;
  return Object.fromEntries(keys.map((k, i) => [k, settled[i].value]));
}

const expectImage = (fail) => (img, what, w, h, channels, bits) => {
  if (img.width !== w || img.height !== h) fail(`${what} is ${img.width}x${img.height}, expected ${w}x${h}`);
  if (img.channels !== channels || img.bitDepth !== bits)
    fail(`${what} has ${img.channels} channel(s) at ${img.bitDepth} bits, expected ${channels} at ${bits}`);
};

function checkImageSizes(images, {ext, W, H, half, rowsPerPage, volume}, samplePages, fail) {
  const expect = expectImage(fail);
  expect(images.texels, 'images.texels', W, H, 4, 16);
  if (volume) expect(images.bricks, 'volume.bricks', 20, volume.brickCount, 4, 8);
  expect(images.positions, 'images.positions', W, 3 * H, 4, 8);
  const fallback = images.fallback;
  if (fallback.width !== W || fallback.height !== H) fail(`the fallback texture is ${fallback.width}x${fallback.height}, the atlas ${W}x${H}`);
  if (fallback.bitDepth !== 8 || fallback.channels < 3) fail('the fallback texture must be 8-bit RGB or RGBA');
  // Every page given, also the one empty page of an asset without samples (one row, as the export writes it).
  for (let p = 0; p < images.sampleCameras.length; ++p) {
    const rows = samplePages === 0 ? 1 : p + 1 < samplePages ? rowsPerPage
      : Math.ceil((ext.sampleCount - p * kSamplesPerRow * rowsPerPage) / kSamplesPerRow);
    expect(images.sampleCameras[p], `images.sampleCameras[${p}]`, kSamplesPerRow, rows, 1, 16);
    expect(images.sampleTn[p], `images.sampleTn[${p}]`, kSamplesPerRow, rows, 4, half ? 16 : 8);
    expect(images.sampleTm[p], `images.sampleTm[${p}]`, kSamplesPerRow, rows, 3, half ? 16 : 8);
  }
}

// The texel table against the counts; returns the largest sample count of a texel. In a volume
// asset (`volume`) texel r is record r: the first texelCount texels are valid and no other, and
// none is a gutter.
function checkTexelTable(table, W, H, ext, fail, volume = false) {
  const texelTotal = W * H;
  let valid = 0, seenSamples = 0, maxCount = 0;
  for (let i = 0; i < texelTotal; ++i) {
    const kind = table[4 * i];
    if (volume && (kind === kKindGutter || (kind === kKindSeen || kind === kKindHole) !== i < ext.texelCount))
      fail(`texel ${i} of a volume asset has kind ${kind}: its first texelCount (${ext.texelCount}) texels are the records, seen or holes, and no other is valid`);
    if (kind === kKindSeen) {
      const first = table[4 * i + 1] + table[4 * i + 2] * 65536, count = table[4 * i + 3];
      if (count === 0 || first + count > ext.sampleCount) fail(`texel (${i % W}, ${Math.floor(i / W)}) names samples outside 0..sampleCount`);
      seenSamples += count;
      maxCount = Math.max(maxCount, count);
      ++valid;
    } else if (kind === kKindHole) {
      ++valid;
    } else if (kind === kKindGutter) {
      const source = table[4 * i + 1] + table[4 * i + 2] * 65536;
      const sk = source < texelTotal ? table[4 * source] : -1;
      if (sk !== kKindSeen && sk !== kKindHole) fail(`gutter texel (${i % W}, ${Math.floor(i / W)}) repeats texel ${source}, which is not on the proxy`);
    } else if (kind !== kKindEmpty) {
      fail(`texel (${i % W}, ${Math.floor(i / W)}) has an unknown kind ${kind}`);
    }
  }
  if (valid !== ext.texelCount) fail(`images.texels holds ${valid} valid texels, texelCount says ${ext.texelCount}`);
  if (seenSamples !== ext.sampleCount) fail(`images.texels names ${seenSamples} samples, sampleCount says ${ext.sampleCount}`);
  return maxCount;
}

// The samples' camera indices against the cameras, and srgb8's t_n + t_m against 0..255: what
// the GPU reads is then always in range.
function checkSamples(images, {ext, half, rowsPerPage, cameras}, samplePages, fail) {
  for (let p = 0; p < samplePages; ++p) {
    const cams = images.sampleCameras[p].data, base = p * kSamplesPerRow * rowsPerPage;
    const n = Math.min(cams.length, ext.sampleCount - base);
    for (let i = 0; i < n; ++i)
      if (cams[i] >= cameras.length) fail(`sample ${base + i} names camera ${cams[i]}, there are ${cameras.length}`);
    if (!half) {
      const tn = images.sampleTn[p].data, tm = images.sampleTm[p].data;
      for (let i = 0; i < n; ++i)
        for (let c = 0; c < 3; ++c) {
          const code = tn[4 * i + c] + ((tm[3 * i + c] << 24) >> 24);
          if (code < 0 || code > 255) fail(`sample ${base + i}: t_n + t_m is outside 0..255`);
        }
    }
  }
}

// A volume asset's brick table (EXTENSION.md "Volume assets"), 80 bytes a brick, checked as
// validate_voxel_bricks (runtime/voxel_index.cpp) checks it, its messages naming the brick:
// returns {origin, voxelSize, reach, brickCount, coords (x, y, z per brick), first (its first
// record), occupancy (16 words per brick: word c's low and high 32 bits, voxel (a, b, c) at bit
// a + 8b of the 64)}.
function readVolume(image, head, records, fail) {
  const n = head.brickCount, bytes = image.data, dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const coords = new Int32Array(3 * n), first = new Uint32Array(n), occupancy = new Uint32Array(16 * n);
  const limit = 2 ** 27;
  let voxels = 0;
  for (let i = 0; i < n; ++i) {
    for (let c = 0; c < 3; ++c) coords[3 * i + c] = dv.getInt32(80 * i + 4 * c, true);
    first[i] = dv.getUint32(80 * i + 12, true);
    let count = 0;
    for (let w = 0; w < 16; ++w) count += popcount32(occupancy[16 * i + w] = dv.getUint32(80 * i + 16 + 4 * w, true));
    const [x, y, z] = coords.subarray(3 * i, 3 * i + 3), at = `voxel brick ${i}`;
    if ([x, y, z].some((c) => c <= -limit || c >= limit)) fail(`${at} lies outside the grid's range (brick coordinates within +-2^27)`);
    if (i > 0 && !brickLess(coords, i - 1, i)) fail(`voxel bricks are not strictly ascending by (z, y, x) at ${i}`);
    if (count === 0) fail(`${at} holds no voxel`);
    if (first[i] !== voxels) fail(`${at} starts at record ${first[i]}, after ${voxels} voxels`);
    voxels += count;
    if (voxels > records) break;
  }
  if (voxels !== records) fail(`voxel bricks hold ${voxels > records ? 'more than ' : ''}${voxels} voxels for ${records} texel records`);
  return {origin: head.origin, voxelSize: head.voxelSize, reach: head.reach, brickCount: n, coords, first, occupancy};
}

function popcount32(v) {
  v -= (v >>> 1) & 0x55555555;
  v = (v & 0x33333333) + ((v >>> 2) & 0x33333333);
  return (Math.imul((v + (v >>> 4)) & 0x0f0f0f0f, 0x01010101) >>> 24);
}

// Brick a before brick b (indices into coords) in (z, y, x) order.
function brickLess(coords, a, b) {
  for (const c of [2, 1, 0]) if (coords[3 * a + c] !== coords[3 * b + c]) return coords[3 * a + c] < coords[3 * b + c];
  return false;
}

// The relief field: 11 planes of float32 bytes -> per texel (h, n) and (grad_x, grad_y), and the
// chart; the heights and normals checked finite on the proxy, the charts there; and the seam
// crossings.
function readReliefField(images, relief, table, W, H, fail) {
  const texelTotal = W * H;
  expectImage(fail)(images.field, 'relief.field', W, 11 * H, 4, 8);
  const rb = images.field.data, rv = new DataView(rb.buffer, rb.byteOffset, rb.byteLength);
  const plane = (k, i) => rv.getFloat32(4 * (k * texelTotal + i), true);
  const heightNormal = new Float32Array(4 * texelTotal), gradX = new Float32Array(4 * texelTotal);
  const gradY = new Float32Array(4 * texelTotal), chart = new Uint32Array(texelTotal);
  for (let i = 0; i < texelTotal; ++i) {
    for (let c = 0; c < 4; ++c) heightNormal[4 * i + c] = plane(c, i);
    for (let c = 0; c < 3; ++c) {
      gradX[4 * i + c] = plane(4 + c, i);
      gradY[4 * i + c] = plane(7 + c, i);
    }
    chart[i] = rv.getUint32(4 * (10 * texelTotal + i), true);
    const kind = table[4 * i];
    if (kind === kKindSeen || kind === kKindHole) {
      for (let c = 0; c < 4; ++c)
        if (!Number.isFinite(heightNormal[4 * i + c]) || !Number.isFinite(gradX[4 * i + c]) || !Number.isFinite(gradY[4 * i + c]))
          fail(`relief.field: texel (${i % W}, ${Math.floor(i / W)}) has a non-finite height, normal or gradient`);
      if (chart[i] >= 0x7fffffff) fail(`relief.field: texel (${i % W}, ${Math.floor(i / W)}) names chart ${chart[i]}, beyond 2^31 - 2`);
      if (Math.abs(heightNormal[4 * i]) > relief.range)
        fail(`relief.field: texel (${i % W}, ${Math.floor(i / W)}) has height ${heightNormal[4 * i]}, beyond relief.range ${relief.range}`);
    }
  }
  const crossings = images.crossings ? readCrossings(images.crossings, relief.crossingCount, table, texelTotal, fail) : new Int32Array(0);
  return {heightNormal, gradX, gradY, chart, pages: relief.pages, range: relief.range, crossesSeams: relief.crossesSeams,
          crossings, march: relief.march};
}

// The seam crossings: (x, y, chart, texel) per row, strictly ascending by (chart, y, x), each
// naming a texel on the proxy; the march's binary search and its probes rely on both.
function readCrossings(ci, count, table, texelTotal, fail) {
  expectImage(fail)(ci, 'relief.crossings', 4, count, 4, 8);
  const cb = ci.data;
  const crossings = new Int32Array(cb.buffer.slice(cb.byteOffset, cb.byteOffset + cb.byteLength));
  for (let i = 0; i < count; ++i) {
    const [x, y, ch, texel] = [crossings[4 * i], crossings[4 * i + 1], crossings[4 * i + 2] >>> 0, crossings[4 * i + 3] >>> 0];
    const at = `relief.crossings: crossing ${i} (chart ${ch}, x ${x}, y ${y})`;
    if (ch > 0x7fffffff) fail(`${at} names chart ${ch}, beyond 2^31 - 1`);
    if (!(texel < texelTotal && (table[4 * texel] === kKindSeen || table[4 * texel] === kKindHole)))
      fail(`${at} leads to texel ${texel}, which is not on the proxy`);
    if (i > 0) {
      const [px, py, pc] = [crossings[4 * i - 4], crossings[4 * i - 3], crossings[4 * i - 2]];
      if (!(pc < ch || (pc === ch && (py < y || (py === y && px < x))))) fail(`${at} is not after crossing ${i - 1} in (chart, y, x) order`);
    }
  }
  return crossings;
}

// A camera file in the project's JSON (docs/cameras.md "Camera file (JSON)"): {"cameras": [{name, width,
// height, K: 3x3, R: 3x3, t}]} -> the extension's camera form. Errors name the file, the camera
// and the key.
export function parseCameraJson(text, name) {
  const fail = (what) => { throw new Error(`${name}: ${what}`); };
  let json;
  try {
    json = JSON.parse(text);
  } catch (e) {
    fail(`not JSON (${oneLine(e.message)})`);
  }
  if (!json || !Array.isArray(json.cameras)) fail('no "cameras" list');
  return json.cameras.map((c, i) => {
    const at = `camera ${i}${c && typeof c.name === 'string' ? ` ('${showString(c.name)}')` : ''}`;
    const mat = (key) => {
      const m = c[key];
      if (!Array.isArray(m) || m.length !== 3 || !m.every((r) => isNumArray(r, 3))) fail(`${at}: ${key} must be 3 rows of 3 finite numbers`);
      return m;
    };
    if (!c || typeof c.name !== 'string') fail(`${at}: no name`);
    const K = mat('K'), R = mat('R');
    if (!isNumArray(c.t, 3)) fail(`${at}: t must be 3 finite numbers`);
    if (!(isInt(c.width) && c.width > 0 && isInt(c.height) && c.height > 0)) fail(`${at}: width and height must be positive integers`);
    if (!(K[0][0] > 0 && K[1][1] > 0)) fail(`${at}: K has a non-positive focal length`);
    const Rf = R.flat();
    const center = [0, 1, 2].map((j) => -(Rf[j] * c.t[0] + Rf[3 + j] * c.t[1] + Rf[6 + j] * c.t[2]));
    return {name: c.name, width: c.width, height: c.height, K: [K[0][0], K[1][1], K[0][2], K[1][2], K[0][1]], R: Rf, t: c.t.slice(), center};
  });
}
