// mtex_gltf.js against broken GLBs: minimal versions of what the loader's fuzz harness found
// (tests/fuzz/README.md, "The browser player's GLB loader"), each refused with one Error of the
// loader's own whose message, one line, names the file and what is wrong. The GLBs are the
// harness's seeds (tests/fuzz/corpus/glb) with one edit.
// Runs in Node: node --test gltf_test.mjs

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import test from 'node:test';
import {fileURLToPath} from 'node:url';
import {loadMachtexGlb, readGlbHead} from '../mtex_gltf.js';
import {decodePng} from '../png.js';
import {kMaxRecordBricks, layoutRecord, volumeLayout} from '../volume.js';
import {volumeGlb} from './volume_glb.mjs';
import {encodePng, glbBytes, readGlb, writeGlb} from '../../../tests/fuzz/js/glb_io.mjs';

const corpus = path.join(path.dirname(fileURLToPath(import.meta.url)), '../../../tests/fuzz/corpus/glb');

// The seed `name` with `edit(json, views)` applied, as an ArrayBuffer.
function edited(name, edit) {
  const {json, views} = readGlb(fs.readFileSync(path.join(corpus, name)));
  edit(json, views);
  const b = writeGlb(json, views);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}
const ext = (json) => json.extensions.MACHTEX_view_dependent;

// The loader refuses `buffer` with one Error (the class itself) of one line matching `expected`.
async function refused(buffer, expected) {
  await assert.rejects(loadMachtexGlb(buffer, 't.glb'), (e) => {
    assert.equal(e.constructor, Error, `${e.constructor.name}: ${e.message}`);
    assert.ok(!/[\r\n]/.test(e.message), `more than one line: ${JSON.stringify(e.message)}`);
    assert.match(e.message, expected);
    return true;
  });
}

test('every seed loads', async () => {
  for (const name of fs.readdirSync(corpus).filter((f) => f.endsWith('.glb'))) {
    const b = fs.readFileSync(path.join(corpus, name));
    await loadMachtexGlb(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), name);
  }
});

test('an accessor count that is negative or not an integer is an error, not a RangeError', async () => {
  for (const [count, shown] of [[-3, '-3'], [2.5, '2.5'], ['4', '"4"']])
    await refused(edited('srgb8.glb', (json) => { json.accessors[0].count = count; }),
                  new RegExp(`^t.glb: POSITION: accessor 0 has count ${shown}, not a non-negative integer$`));
  await refused(edited('srgb8.glb', (json) => { json.accessors[2].byteOffset = -4; }),
                /^t.glb: indices: accessor 2 has byteOffset -4, not a non-negative integer$/);
});

test('a byteStride that is negative or shorter than an element is an error', async () => {
  await refused(edited('srgb8.glb', (json) => { json.bufferViews[0].byteStride = -12; }),
                /^t.glb: POSITION: bufferView 0 has byteStride -12, not a multiple of 4 from 4 to 252$/);
  await refused(edited('srgb8.glb', (json) => { json.bufferViews[0].byteStride = 4; }),
                /^t.glb: POSITION: accessor 0's bufferView has byteStride 4, less than its elements' 12 bytes$/);
});

test('names of Object.prototype are no accessor types and no indices', async () => {
  await refused(edited('srgb8.glb', (json) => { json.accessors[0].componentType = 'toString'; }),
                /^t.glb: POSITION: unsupported accessor type VEC3\/"toString"$/);
  await refused(edited('srgb8.glb', (json) => { json.accessors[1].type = 'constructor'; }),
                /^t.glb: TEXCOORD_0: unsupported accessor type constructor\/5126$/);
  await refused(edited('srgb8.glb', (json) => { json.meshes[0].primitives[0].attributes.POSITION = 'length'; }),
                /^t.glb: POSITION: accessor "length" does not exist$/);
});

test('a JSON value with its own toString, or with a line break, is shown as JSON', async () => {
  await refused(edited('srgb8.glb', (json) => { json.accessors[0].bufferView = {toString: 1, valueOf: 1}; }),
                /^t.glb: POSITION: bufferView \{"toString":1,"valueOf":1\} does not exist$/);
  await refused(edited('srgb8.glb', (json) => { ext(json).encoding = 'srgb8\nhalf'; }),
                /^t.glb: unknown sample encoding '"srgb8\\nhalf"'$/);
  await refused(edited('srgb8.glb', (json) => { ext(json).cameras[1].name = ext(json).cameras[0].name = 'a\nb'.repeat(40); }),
                /^t.glb: two cameras are named '"a\\nba\\nb.*\.\.\.'$/);
});

test('a JSON chunk that does not parse is reported on one line', async () => {
  const {json, views} = readGlb(fs.readFileSync(path.join(corpus, 'srgb8.glb')));
  const text = JSON.stringify(json, null, 1).replace('"mesh": 0', '"mesh": ,');  // a line break near the error
  const bin = Buffer.concat(views.map((v) => Buffer.concat([v, Buffer.alloc((4 - (v.length % 4)) % 4)])));
  const b = glbBytes(Buffer.from(text), bin);
  await refused(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), /^t.glb: its JSON chunk does not parse \(.*\)$/);
});

// glb/crash-7bc87fd9…: a JSON chunk length of 2^31 - 2 wrapped to a negative offset in the early
// read's padding ((n + 3) & ~3 is int32), which then read before the buffer (a RangeError).
test('the early read refuses a JSON chunk longer than the file, with no RangeError', () => {
  const bytes = new Uint8Array(fs.readFileSync(path.join(corpus, 'srgb8.glb')));
  new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength).setUint32(12, 0x7ffffffe, true);
  assert.throws(() => readGlbHead(bytes, 't.glb'), (e) => {
    assert.equal(e.constructor, Error, `${e.constructor.name}: ${e.message}`);
    assert.equal(e.message, 't.glb: a chunk runs past the end of the file');
    return true;
  });
});

test('the sample images of an asset without samples come one page each, of one row', async () => {
  await refused(edited('holes.glb', (json) => { ext(json).images.sampleTn = []; }),
                /^t.glb: images.sampleCameras, sampleTn and sampleTm have 1, 0, 1 pages, not one each$/);
  await refused(edited('holes.glb', (json, views) => {
    views[json.images[ext(json).images.sampleCameras[0]].bufferView] =
      encodePng({width: 4, height: 1, channels: 1, bitDepth: 16, data: new Uint16Array(4)});
  }), /^t.glb: images.sampleCameras\[0\] is 4x1, expected 2048x1$/);
});

// Volume assets (EXTENSION.md "Volume assets"): a volume made from a seed (volume_glb.mjs) loads
// with its grid, and the loader refuses what validate_voxel_bricks refuses, naming the brick.
const volumeOf = (name) => volumeGlb(fs.readFileSync(path.join(corpus, name)));
async function editedVolume(name, edit) {
  const {json, views} = readGlb(await volumeOf(name));
  await edit(json, views);
  const b = writeGlb(json, views);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}
// The brick table of a volume GLB's views, its bytes edited by `edit(DataView)` and written back.
async function editBricks(json, views, edit) {
  const view = json.images[ext(json).volume.bricks].bufferView;
  const image = await decodePng(views[view], 'bricks');
  edit(new DataView(image.data.buffer, image.data.byteOffset, image.data.byteLength));
  views[view] = encodePng(image);
}

test('a volume asset loads with its grid, its vertex colours and no uvs', async () => {
  const b = await volumeOf('export_srgb8.glb');
  const d = await loadMachtexGlb(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), 'v.glb');
  assert.equal(d.atlas.width, 2048);
  assert.equal(d.volume.brickCount, 2);
  assert.equal(d.mesh.uvs, undefined);
  assert.equal(d.mesh.colours.length, d.mesh.positions.length);
  assert.equal(d.fallback.width, 2048);
  // Every record is found at its voxel through the GPU's layout, and nothing else is in the grid.
  const layout = volumeLayout(d.volume, 256), seen = new Set();
  for (let r = 0; r < d.texelCount; ++r) {
    const v = [0, 1, 2].map((c) => Math.floor((d.positions[4 * r + c] - d.volume.origin[c]) / d.volume.voxelSize));
    assert.equal(layoutRecord(layout, v), r);
    seen.add(v.join(','));
  }
  let found = 0;
  const [lo, dims] = [layout.brickMin.map((x) => 8 * x - 2), layout.brickDims.map((x) => 8 * x + 4)];
  for (let z = lo[2]; z < lo[2] + dims[2]; ++z)
    for (let y = lo[1]; y < lo[1] + dims[1]; ++y)
      for (let x = lo[0]; x < lo[0] + dims[0]; ++x) found += layoutRecord(layout, [x, y, z]) >= 0;
  assert.equal(found, seen.size);
  assert.throws(() => volumeLayout(d.volume, 1), /span 2×1×1 bricks, more than this GPU's maximum 3D texture size \(1\) on a side/);
  assert.throws(() => volumeLayout(d.volume, 8), /has 2 bricks, more than this GPU's 3D textures hold \(1 bricks of 8×8×8\)/);
  // More bricks than the record texture holds (2 KiB each): refused before any allocation.
  const n = kMaxRecordBricks + 1, many = {brickCount: n, coords: new Int32Array(3 * n), first: new Uint32Array(n),
                                           occupancy: new Uint32Array(16 * n)};
  for (let i = 0; i < n; ++i) many.coords[3 * i] = i % 512, many.coords[3 * i + 1] = Math.floor(i / 512);
  assert.throws(() => volumeLayout(many, 2048), /has 131073 bricks, more than the 131072 this player's record texture holds/);
});

test('a volume asset\'s brick table is checked as validate_voxel_bricks checks it', async () => {
  const cases = [
    [(dv) => dv.setInt32(80 + 8, 1 << 27, true), /^t.glb: voxel brick 1 lies outside the grid's range \(brick coordinates within \+-2\^27\)$/],
    [(dv) => dv.setInt32(80, dv.getInt32(0, true), true), /^t.glb: voxel bricks are not strictly ascending by \(z, y, x\) at 1$/],
    [(dv) => { for (let w = 0; w < 16; ++w) dv.setUint32(80 + 16 + 4 * w, 0, true); }, /^t.glb: voxel brick 1 holds no voxel$/],
    [(dv) => dv.setUint32(80 + 12, 3, true), /^t.glb: voxel brick 1 starts at record 3, after \d+ voxels$/],
    [(dv) => dv.setUint32(16 + 4 * 15, dv.getUint32(16 + 4 * 15, true) ^ 0x80000000, true), /^t.glb: voxel brick \d (starts at record \d+, after \d+ voxels|holds no voxel)$|^t.glb: voxel bricks hold (more than )?\d+ voxels for 96 texel records$/],
  ];
  for (const [edit, expected] of cases) await refused(await editedVolume('export_srgb8.glb', (json, views) => editBricks(json, views, edit)), expected);
  await refused(await editedVolume('export_srgb8.glb', (json) => { ext(json).volume.brickCount = 3; }),
                /^t.glb: volume.bricks is 20x2, expected 20x3$/);
});

test('a volume asset with relief, another layout, gutters or uvs is refused', async () => {
  await refused(await editedVolume('srgb8.glb', (json) => { ext(json).relief = {}; }), /^t.glb: a volume asset has no relief/);
  await refused(await editedVolume('srgb8.glb', (json) => { ext(json).atlas.pages = 2; ext(json).atlas.height = 2; }),
                /^t.glb: a volume asset's atlas is its records, 2048 wide in 1 page: this one is 2048 wide in 2 page\(s\)$/);
  await refused(await editedVolume('srgb8.glb', (json) => { ext(json).volume.voxelSize = 0; }), /^t.glb: volume.voxelSize must be a positive number$/);
  await refused(await editedVolume('srgb8.glb', (json) => { ext(json).volume.reach = 100; }), /^t.glb: volume.reach 100 is not a number of voxel sizes from 0 to 8$/);
  await refused(await editedVolume('srgb8.glb', (json) => {
    const prim = json.meshes[0].primitives[0];
    prim.attributes = {POSITION: prim.attributes.POSITION, TEXCOORD_0: prim.attributes.COLOR_0};
  }), /^t.glb: the proxy has no POSITION or COLOR_0$/);
  await refused(await editedVolume('srgb8.glb', (json, views) => {
    const view = json.images[ext(json).images.texels].bufferView;
    const texels = new Uint16Array(4 * 2048);
    texels.set([3, 0, 0, 0], 0);
    views[view] = encodePng({width: 2048, height: 1, channels: 4, bitDepth: 16, data: texels});
  }), /^t.glb: texel 0 of a volume asset has kind 3/);
});
