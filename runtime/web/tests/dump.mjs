// Renders one camera in the player and dumps what the C++ comparison needs
// (tests/web/web_test.cpp): per mode, the blended atlas (float32 RGBA, alpha = texel state) and
// the frame (sRGB RGBA8, alpha = coverage), plus a screenshot of the player in fdi mode.
//
//   node dump.mjs --export DIR --data DIR --cameras REL --camera NAME --variants V,V,... --out DIR
//
// DIR of --export is `machtex export`'s output (served at /), --data a folder served at /data/
// (the camera file --cameras is relative to it). A variant is NAME:MODE:WEIGHTS:K:WIDTH[:RELIEF]
// (default nearest, linear and fdi with ulr weights, k = 2, W = 0.3; RELIEF on or off, default on:
// the player's relief switch, which matters for files with heights only). Writes OUT/blend_NAME.f32, OUT/frame_NAME.rgba,
// OUT/dump.json (sizes, blend times, times to the fallback and the first view-dependent frame, the
// renderer) and OUT/player_fdi.png (the page with its controls), OUT/player_fdi_orbit.png (after orbiting
// out with the mouse) and OUT/frame_fdi.png (ui=off, the frame).

import fs from 'node:fs';
import path from 'node:path';
import {launchBrowser, openPlayer, parseArgs, run, serve} from './lib.mjs';

run(async () => {
  const args = parseArgs();
  for (const key of ['export', 'data', 'cameras', 'camera', 'out'])
    if (typeof args[key] !== 'string') throw new Error(`--${key} is required`);
  const variants = (args.variants || 'nearest:nearest:ulr:2:0.3,linear:linear:ulr:2:0.3,fdi:fdi:ulr:2:0.3').split(',').map((v) => {
    const [name, mode, weights, k, width, relief = 'on'] = v.split(':');
    if (!name || !mode || !weights || !(+k >= 1) || !(+width >= 0) || (relief !== 'on' && relief !== 'off'))
      throw new Error(`bad variant '${v}' (NAME:MODE:WEIGHTS:K:WIDTH[:on|off])`);
    return {name, options: {mode, weights, k: +k, fdiWidth: +width, relief: relief === 'on'}};
  });
  fs.mkdirSync(args.out, {recursive: true});
  const server = await serve({'/': args.export, '/data/': args.data});
  const browser = await launchBrowser();
  try {
    const camerasUrl = `/data/${args.cameras}`;
    const query = (extra) => `${server.url}/index.html?camera=${encodeURIComponent(args.camera)}&cameras=${encodeURIComponent(camerasUrl)}&${extra}`;
    const report = {camera: args.camera, variants: {}};
    const first = variants[0].options;
    const {page, frame, logs} = await openPlayer(browser, query(`mode=${first.mode}&weights=${first.weights}&k=${first.k}&width=${first.fdiWidth}&ui=off`));
    if (frame !== 'ready') throw new Error(`the player says ${frame}\n${logs.join('\n')}`);
    report.info = await page.evaluate(() => window.machtexPlayer.info());
    report.fallbackFrameMs = report.info.fallbackFrameMs;
    report.viewFrameMs = report.info.viewFrameMs;
    for (const {name, options} of variants) {
      const blendMs = await page.evaluate((o) => window.machtexPlayer.setOptions(o), options);
      const blend = await page.evaluate(() => window.machtexPlayer.readBlend());
      fs.writeFileSync(path.join(args.out, `blend_${name}.f32`), Buffer.from(blend.base64, 'base64'));
      const image = await page.evaluate(() => window.machtexPlayer.readFrame());
      fs.writeFileSync(path.join(args.out, `frame_${name}.rgba`), Buffer.from(image.base64, 'base64'));
      report.variants[name] = {options, atlas: [blend.width, blend.height], frame: [image.width, image.height], blendMs};
      console.log(`${name}: atlas ${blend.width}x${blend.height}, frame ${image.width}x${image.height}, blend ${blendMs.toFixed(1)} ms`);
    }
    await page.evaluate(() => window.machtexPlayer.setOptions({mode: 'fdi', weights: 'ulr', k: 2, fdiWidth: 0.3, relief: true}));
    await page.screenshot({path: path.join(args.out, 'frame_fdi.png')});
    await page.close();
    // The player as a person sees it: fdi, its controls, the capture cameras' frusta.
    const shown = await openPlayer(browser, query('mode=fdi'), {viewport: {width: 1280, height: 800}});
    if (shown.frame !== 'ready') throw new Error(`the player (ui on) says ${shown.frame}`);
    await shown.page.evaluate(() => {
      const box = document.getElementById('frusta');
      box.checked = true;
      box.dispatchEvent(new Event('input'));
    });
    await new Promise((r) => setTimeout(r, 500));
    await shown.page.screenshot({path: path.join(args.out, 'player_fdi.png')});
    // Orbit out with the mouse (a wheel to zoom out, a drag to turn): the view re-blends and the
    // frusta come into sight.
    const views = await shown.page.evaluate(() => window.machtexPlayer.info().views);
    await shown.page.mouse.move(700, 400);
    await shown.page.mouse.wheel({deltaY: 600});
    await shown.page.mouse.down();
    await shown.page.mouse.move(560, 330, {steps: 4});
    await shown.page.mouse.up();
    await shown.page.waitForFunction((n) => window.machtexPlayer.info().views > n, {timeout: 120000}, views);
    await new Promise((r) => setTimeout(r, 1500));
    await shown.page.screenshot({path: path.join(args.out, 'player_fdi_orbit.png')});
    report.orbitViews = (await shown.page.evaluate(() => window.machtexPlayer.info().views)) - views;
    fs.writeFileSync(path.join(args.out, 'dump.json'), JSON.stringify(report, null, 2));
    console.log(`fallback frame after ${report.fallbackFrameMs === null ? '(none)' : `${report.fallbackFrameMs.toFixed(0)} ms`}, ` +
                `view-dependent frame after ${report.viewFrameMs.toFixed(0)} ms (from navigation) on ${report.info.renderer}; wrote ${args.out}`);
  } finally {
    await browser.close();
    await server.close();
  }
});
