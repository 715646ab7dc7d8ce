// The three.js plugin (runtime/web/three/MachtexViewDependent.js) in headless Chromium on
// SwiftShader, in scenes of three_plugin.html.
//
//   node three_plugin.mjs --dump --cases CASE,... --exports ASSET=DIR,...
//     CASE = NAME|ASSET|DATA|CAMERAS|CAMERA|DUMP (tests/CMakeLists.txt): the export of ASSET (DIR of
//     --exports) rendered through the plugin from camera CAMERA of DATA/CAMERAS; writes
//     DUMP/blend_three.f32 (the view texture, float32 RGBA, alpha = texel state), DUMP/frame_three.rgba
//     (the frame, sRGB RGBA8, alpha 255 where the proxy is drawn, 0 elsewhere), DUMP/three.json
//     and DUMP/frame_three.png. test_web compares them with blend_view and `machtex render`.
//     A volume asset's case is the same (its view texture holds one texel per voxel record).
//   node three_plugin.mjs --checks --facade-export DIR --plane-export DIR [--volume-export DIR] --out DIR
//     the plugin in an app: two assets in one scene, a second camera in a second viewport, view
//     caching, resizing, lights and tone mapping, dispose() counted on the context, a lost and
//     restored context, {progressive: true} (the fallback texture first), bad files; with
//     --volume-export (write_web_asset --volume's export), a volume asset's
//     vertex colours first, then its view; each check prints ok or FAIL, and any FAIL fails the test.

import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {parseCameraJson} from '../mtex_gltf.js';
import {launchBrowser, openPlayer, packages, parseArgs, run, serve} from './lib.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));

async function openPage(browser, server) {
  const {page, frame, logs} = await openPlayer(browser, `${server.url}/test/three_plugin.html`);
  if (frame !== 'ready') throw new Error(`three_plugin.html says ${frame}\n${logs.join('\n')}`);
  return {page, logs};
}

async function dump(browser, args) {
  const exports = new Map(args.exports.split(',').map((e) => e.split('=')));
  const mounts = {'/node_modules/': path.join(packages().dir, 'node_modules'), '/web/': path.join(here, '..'), '/test/': here};
  const cases = args.cases.split(',').map((item) => {
    const [name, asset, data, cameras, camera, out] = item.split('|');
    if (!exports.has(asset)) throw new Error(`${name}: no --exports entry for ${asset}`);
    mounts[`/${name}/`] = exports.get(asset);
    return {name, data, cameras, camera, out};
  });
  const server = await serve(mounts);
  try {
    for (const c of cases) {
      const file = path.join(c.data, c.cameras);
      const camera = parseCameraJson(fs.readFileSync(file, 'utf8'), file).find((d) => d.name === c.camera);
      if (!camera) throw new Error(`${file} has no camera ${c.camera}`);
      const {page, logs} = await openPage(browser, server);
      const r = await page.evaluate((url, cam) => window.machtexThree.capture(url, cam, {mode: 'fdi', weights: 'ulr', k: 2, fdiWidth: 0.3, relief: true}),
                                    `/${c.name}/scene.glb`, camera);
      fs.mkdirSync(c.out, {recursive: true});
      fs.writeFileSync(path.join(c.out, 'blend_three.f32'), Buffer.from(r.blend, 'base64'));
      fs.writeFileSync(path.join(c.out, 'frame_three.rgba'), Buffer.from(r.frame, 'base64'));
      await page.screenshot({path: path.join(c.out, 'frame_three.png')});
      const {blend, frame, ...report} = r;
      fs.writeFileSync(path.join(c.out, 'three.json'), JSON.stringify({...report, logs}, null, 2));
      console.log(`${c.name}: ${c.camera}, ${r.volume ? 'volume, ' : ''}view ${r.atlas.join('x')}, frame ${r.frameSize.join('x')}, ${r.views} blend(s), ` +
                  `options ${JSON.stringify(r.options)}; wrote ${c.out}`);
      const errors = await page.evaluate(() => window.machtexThree.errors());
      if (errors.length) throw new Error(`${c.name}: console errors: ${errors.join('; ')}`);
      await page.close();
    }
  } finally {
    await server.close();
  }
}

run(async () => {
  const args = parseArgs();
  const browser = await launchBrowser({width: 1280, height: 800});
  try {
    if (args.dump) await dump(browser, args);
    else if (args.checks) await checks(browser, args);
    else throw new Error('--dump or --checks');
  } finally {
    await browser.close();
  }
});

// Broken copies of the façade's export, written into DIR: the extension renamed away but still
// listed in extensionsUsed, a flipped byte inside the texel table's PNG, another version, and a
// plain glTF that neither lists nor carries the extension.
function badFiles(glbFile, dir) {
  const glb = fs.readFileSync(glbFile);
  const jsonLength = glb.readUInt32LE(12), bin = glb.subarray(20 + jsonLength);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  // A copy whose JSON chunk is `edit(json)`'s, padded with spaces as GLB wants, the BIN chunk as it was.
  const withJson = (edit) => {
    const gltf = structuredClone(json);
    edit(gltf);
    let text = JSON.stringify(gltf);
    while (Buffer.byteLength(text) % 4) text += ' ';
    const head = Buffer.alloc(20);
    head.writeUInt32LE(0x46546c67, 0);
    head.writeUInt32LE(2, 4);
    head.writeUInt32LE(20 + Buffer.byteLength(text) + bin.length, 8);
    head.writeUInt32LE(Buffer.byteLength(text), 12);
    head.writeUInt32LE(0x4e4f534a, 16);
    return Buffer.concat([head, Buffer.from(text, 'utf8'), bin]);
  };
  const kExt = 'MACHTEX_view_dependent';
  fs.mkdirSync(dir, {recursive: true});
  fs.writeFileSync(path.join(dir, 'plain.glb'), withJson((g) => {
    g.extensions.MACHTEX_VIEW_DEPENDENT = g.extensions[kExt];
    delete g.extensions[kExt];
  }));
  const view = json.bufferViews[json.images[json.extensions[kExt].images.texels].bufferView];
  const flipped = Buffer.from(glb);
  flipped[20 + jsonLength + 8 + (view.byteOffset || 0) + Math.floor(view.byteLength / 2)] ^= 0x5a;
  fs.writeFileSync(path.join(dir, 'corrupt.glb'), flipped);
  fs.writeFileSync(path.join(dir, 'version9.glb'), withJson((g) => { g.extensions[kExt].version = 9; }));
  fs.writeFileSync(path.join(dir, 'unlisted.glb'), withJson((g) => {
    delete g.extensions[kExt];
    g.extensionsUsed = g.extensionsUsed.filter((e) => e !== kExt);
    if (g.extensionsUsed.length === 0) delete g.extensionsUsed;
    if (g.extensionsRequired) g.extensionsRequired = g.extensionsRequired.filter((e) => e !== kExt);
  }));
}

async function checks(browser, args) {
  const out = args.out;
  fs.mkdirSync(out, {recursive: true});
  badFiles(path.join(args['facade-export'], 'scene.glb'), path.join(out, 'bad'));
  const mounts = {'/node_modules/': path.join(packages().dir, 'node_modules'), '/web/': path.join(here, '..'), '/test/': here,
                  '/facade/': args['facade-export'], '/plane/': args['plane-export'], '/bad/': path.join(out, 'bad')};
  if (args['volume-export']) mounts['/volume/'] = args['volume-export'];
  const server = await serve(mounts);
  const results = [];
  const check = (what, ok, detail) => {
    results.push(ok);
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail === undefined ? '' : `: ${typeof detail === 'string' ? detail : JSON.stringify(detail)}`}`);
  };
  const png = async (page, name, r) => {
    // The frame as the page drew it, through a canvas, for a person to look at.
    const data = await page.evaluate(({frame, size}) => {
      const c = document.createElement('canvas');
      [c.width, c.height] = size;
      const bytes = Uint8ClampedArray.from(atob(frame), (ch) => ch.charCodeAt(0));
      c.getContext('2d').putImageData(new ImageData(bytes, size[0], size[1]), 0, 0);
      return c.toDataURL('image/png').split(',')[1];
    }, r);
    fs.writeFileSync(path.join(out, name), Buffer.from(data, 'base64'));
  };
  const step = async (name, body) => {
    const {page, logs} = await openPage(browser, server);
    try {
      await body(page);
    } catch (e) {
      check(`${name} ran`, false, `${e.message}\n${logs.join('\n')}`);
    } finally {
      await page.close();
    }
  };
  try {
    await step('two assets', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.twoAssets('/facade/scene.glb', '/plane/scene.glb'));
      await png(page, 'two_assets.png', r);
      check('two assets in one scene: both play and blend', r.ready.every(Boolean) && r.blends.every((n) => n === 1), r.blends);
      check('two assets: each view texture is the one it has alone in a scene', r.sameViewA && r.sameViewB);
      check('two assets: the frame shows both, each as alone', r.union >= 0.999 && r.drawn[1] > 0.02 && r.drawn[2] > 0.02,
            {union: r.union, pixels: r.unionPixels, drawn: r.drawn});
    });
    await step('second camera', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.secondCamera('/facade/scene.glb', 'photo_03', 'photo_06'));
      await png(page, 'second_camera.png', r);
      check('a second camera in a second viewport: one blend each, none when nothing moved',
            r.blends[1] - r.blends[0] === 2 && r.blends[2] === r.blends[1] && r.stillFrameSame, r.blends);
      check('a second camera: each view texture is that camera\'s alone, and they differ', r.sameAsAlone.every(Boolean) && r.viewsDiffer);
      check('a second camera: each viewport shows the frame of its camera alone', r.viewportAgreement.every((a) => a >= 0.999) &&
            r.drawn.every((d) => d > 0.2), {agreement: r.viewportAgreement, drawn: r.drawn});
      check('an ArrayCamera: one blend per sub-camera, the same views and frame', r.arrayBlends === 2 && r.arraySame.every(Boolean) &&
            r.arrayFrameAgreement >= 0.999, {blends: r.arrayBlends, frame: r.arrayFrameAgreement});
      check('a camera moved: one blend', r.movedBlends === 1, r.movedBlends);
    });
    await step('resize', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.resize('/facade/scene.glb', 'photo_03'));
      check('resizing: the frame drawn at each size, no re-blend', r.drawn.every((d) => d > 0.2) && r.blends[0] === r.blends[1] &&
            r.sizes[1][0] === 320 && r.sizes[2][0] === 800, r);
    });
    await step('lights', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.lights('/facade/scene.glb', 'photo_03'));
      await png(page, 'lights.png', r);
      check('lights and other objects leave the asset\'s pixels alone', r.litSame >= 0.995, r.litSame);
      check('tone mapping (ACES) is off for the asset by default and on for the others', r.tonedSame >= 0.995 && r.others > 0.01 &&
            r.othersToned > 0.5, {asset: r.tonedSame, others: r.others, othersChanged: r.othersToned});
      check('the output is linear light the renderer encodes (linear output: the sRGB pixels decoded)', r.linearClose >= 0.99, r.linearClose);
    });
    await step('dispose', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.dispose('/facade/scene.glb', 'photo_03', 'photo_06'));
      const made = Object.values(r.made).reduce((a, b) => a + b, 0), left = Object.values(r.after.live).reduce((a, b) => a + b, 0);
      check('dispose() frees every texture, buffer, framebuffer, program, shader and vertex array the plugin made',
            made > 0 && left === 0 && r.before.threePrograms > 0 && r.after.threePrograms === 0,
            {made: r.made, liveBefore: r.before.live, liveAfter: r.after.live, threePrograms: [r.before.threePrograms, r.after.threePrograms]});
      check('after dispose() the mesh shows its own material (the fallback texture)', r.materialBack && r.fallback.drawn > 0.2 && r.fallback.lumaStd > 0.03, r.fallback);
    });
    await step('context loss', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.contextLoss('/facade/scene.glb', 'photo_03'));
      check('a lost and restored context draws the same frame again', r.wasLost && r.restores === 1 && r.ready && r.same && r.drawn > 0.2, r);
    });
    await step('progressive', async (page) => {
      const r = await page.evaluate(() => window.machtexThree.progressive('/facade/scene.glb', 'photo_03'));
      check('progressive: loadAsync resolves with the glTF\'s own material (the fallback texture) drawn, not ready yet',
            !r.early.ready && r.early.ownMaterial && r.fallback.drawn > 0.2 && r.fallback.lumaStd > 0.03, {early: r.early, fallback: r.fallback});
      check('progressive: once `loaded` resolves, the view-dependent material and the frame a plain load draws',
            r.playing === true && r.ready && r.viewMaterial && r.drawn > 0.2 && r.sameAsPlain && r.errors.length === 0,
            {playing: r.playing, ready: r.ready, viewMaterial: r.viewMaterial, drawn: r.drawn, sameAsPlain: r.sameAsPlain, errors: r.errors});
      console.log(`     from loadAsync: the fallback frame after ${r.ms.fallback} ms, the view-dependent frame after ${r.ms.view} ms ` +
                  `(a plain load's first frame after ${r.ms.plain} ms)`);
    });
    if (args['volume-export']) await step('volume', async (page) => volumeChecks(page, check, (name, r) => png(page, name, r)));
    await step('bad files', async (page) => {
      const cases = [['/bad/plain.glb', 'has no MACHTEX_view_dependent extension'], ['/bad/corrupt.glb', 'images.texels'],
                     ['/bad/version9.glb', 'version 9']];
      for (const [url, expected] of cases) {
        const r = await page.evaluate((u) => window.machtexThree.badFile(u), url);
        await png(page, `bad_${path.basename(url, '.glb')}.png`, r);
        check(`${url}: the fallback texture and one console error naming the file`,
              r.errors.length === 1 && r.errors[0].includes(url) && r.errors[0].includes(expected) && !r.ready && r.drawn > 0.2 && r.lumaStd > 0.03,
              {errors: r.errors, drawn: r.drawn, lumaStd: r.lumaStd});
      }
      const plain = await page.evaluate(() => window.machtexThree.badFile('/bad/unlisted.glb'));
      check('a plain glTF without the extension: its own material, no message', plain.errors.length === 0 && plain.drawn > 0.2, plain.errors);
      const noRenderer = await page.evaluate(() => window.machtexThree.badFile('/facade/scene.glb', {renderer: null}));
      check('no renderer given: the fallback texture and one message saying so', noRenderer.errors.length === 1 &&
            noRenderer.errors[0].includes('needs {renderer') && noRenderer.drawn > 0.2, noRenderer.errors);
    });
  } finally {
    await server.close();
  }
  const failed = results.filter((ok) => !ok).length;
  console.log(`${results.length - failed} passed, ${failed} failed; frames in ${out}`);
  if (failed) process.exit(1);
}

// A volume asset (write_web_asset --volume's), progressive: the glTF's own material
// (GLTFLoader's vertex colours, linear light) first, then the view through the grid from its first
// capture camera, as a plain load draws it; dispose() gives the vertex colours back and frees the
// grid's textures.
async function volumeChecks(page, check, png) {
  const r = await page.evaluate(() => window.machtexThree.volume('/volume/scene.glb'));
  await png('volume_fallback.png', r);
  check('a volume asset, progressive: first its vertex colours (the glTF\'s own material, no uvs), in linear light',
        !r.early.ready && r.early.vertexColours && r.early.noUvs && r.early.drawn > 0.1 && r.early.inRange === 1, r.early);
  check('a volume asset: once `loaded` resolves, the view through the grid, the frame a plain load draws',
        r.playing === true && r.isVolume && r.viewMaterial && r.drawn > 0.1 && r.lumaStd > 0.03 && r.sameAsPlain && r.errors.length === 0,
        {playing: r.playing, isVolume: r.isVolume, viewMaterial: r.viewMaterial, drawn: r.drawn, lumaStd: r.lumaStd,
         sameAsPlain: r.sameAsPlain, errors: r.errors});
  check('a volume asset: dispose() gives the vertex colours back and frees the grid\'s two textures',
        r.materialBack && r.fallbackDrawn > 0.1 && r.fallbackInRange === 1 && r.textures[1] === r.textures[0] + 2 && r.textures[2] === r.textures[0],
        {fallbackDrawn: r.fallbackDrawn, inRange: r.fallbackInRange, textures: r.textures});
}
