// three.js's GLTFLoader (npm three, pinned) loads scene.glb in a page with no machtex code and
// shows the fallback texture: a screenshot (OUT/three_fallback.png) with a fair fraction of
// non-background pixels that vary like a texture.
//
//   node three_loader.mjs --export DIR --out DIR

import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {launchBrowser, openPlayer, packages, parseArgs, run, serve} from './lib.mjs';

run(async () => {
  const args = parseArgs();
  const here = path.dirname(fileURLToPath(import.meta.url));
  fs.mkdirSync(args.out, {recursive: true});
  const server = await serve({'/': args.export, '/node_modules/': path.join(packages().dir, 'node_modules'), '/test/': here});
  const browser = await launchBrowser({width: 800, height: 600});
  try {
    const {page, frame, logs} = await openPlayer(browser, `${server.url}/test/three_page.html`, {viewport: {width: 800, height: 600}});
    if (frame !== 'ready') throw new Error(`the three.js page says ${frame}\n${logs.join('\n')}`);
    const shot = path.join(args.out, 'three_fallback.png');
    await page.screenshot({path: shot});
    const result = await page.evaluate(() => window.result);
    console.log(`GLTFLoader: ${(100 * result.coloured).toFixed(1)}% of the frame shows the proxy, luma std ${result.lumaStd.toFixed(3)}; ` +
                `extensions ${result.unlit.join(', ')}; ${result.renderer}; screenshot ${shot}`);
    if (result.coloured < 0.2) throw new Error(`only ${(100 * result.coloured).toFixed(1)}% of the frame is not background`);
    if (result.lumaStd < 0.03) throw new Error(`the proxy looks flat (luma std ${result.lumaStd.toFixed(4)}): no texture?`);
    if (server.requests.some((r) => r.includes('/runtime/') || r.endsWith('player.js'))) throw new Error('the page loaded player code');
    console.log('1 passed, 0 failed');
  } finally {
    await browser.close();
    await server.close();
  }
});
