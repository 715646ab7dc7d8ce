// The standalone player's GL lifetime: a lost context (WEBGL_lose_context) is reported on the page
// (data-frame `lost`), and once restored the player draws the same frame again (the same bytes);
// dispose() (the page's pagehide, the test hook) frees every texture, buffer, framebuffer,
// renderbuffer, program, shader and vertex array the player made, counted by wrapping the
// context's create and delete calls before the page loads.
//
//   node player_context.mjs --export DIR --data DIR --cameras REL --camera NAME

import {launchBrowser, openPlayer, parseArgs, run, serve} from './lib.mjs';

// Runs in the page before its scripts: every create* and delete* of WebGL2 counted per kind.
function countGlObjects() {
  const kinds = ['Texture', 'Buffer', 'Framebuffer', 'Renderbuffer', 'Program', 'Shader', 'VertexArray'];
  const live = new Map(), made = {};
  const proto = WebGL2RenderingContext.prototype;
  for (const kind of kinds) {
    const create = proto[`create${kind}`], remove = proto[`delete${kind}`];
    proto[`create${kind}`] = function (...args) {
      const object = create.apply(this, args);
      if (object) {
        live.set(object, kind);
        made[kind] = (made[kind] || 0) + 1;
      }
      return object;
    };
    proto[`delete${kind}`] = function (object) {
      live.delete(object);
      return remove.call(this, object);
    };
  }
  // A lost context's objects are gone with it: forgotten, not counted as left behind.
  window.machtexGlForget = () => live.clear();
  window.machtexGlCount = () => {
    const out = {};
    for (const kind of live.values()) out[kind] = (out[kind] || 0) + 1;
    return {live: out, made: {...made}};
  };
}

run(async () => {
  const args = parseArgs();
  for (const key of ['export', 'data', 'cameras', 'camera'])
    if (typeof args[key] !== 'string') throw new Error(`--${key} is required`);
  const server = await serve({'/': args.export, '/data/': args.data});
  const browser = await launchBrowser();
  const results = [];
  const check = (what, ok, detail) => {
    results.push(ok);
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail === undefined ? '' : `: ${JSON.stringify(detail)}`}`);
  };
  try {
    const page = await browser.newPage();
    await page.evaluateOnNewDocument(countGlObjects);
    const url = `${server.url}/index.html?camera=${encodeURIComponent(args.camera)}&cameras=${encodeURIComponent(`/data/${args.cameras}`)}&ui=off`;
    const {frame, logs} = await openPlayer(browser, url, {page});
    if (frame !== 'ready') throw new Error(`the player says ${frame}\n${logs.join('\n')}`);
    const first = await page.evaluate(() => window.machtexPlayer.readFrame().base64);

    // Lost, then restored: the page says so in between, then draws the same frame.
    const lost = await page.evaluate(async () => {
      const canvas = document.getElementById('view');
      const gl = canvas.getContext('webgl2'), ext = gl.getExtension('WEBGL_lose_context');
      const event = (type) => new Promise((resolve) => canvas.addEventListener(type, resolve, {once: true}));
      const gone = event('webglcontextlost');
      ext.loseContext();
      await gone;
      // A restore is allowed once the lost event has reached every listener (the player's
      // prevents its default): a task later, not in this listener's microtask.
      await new Promise((resolve) => setTimeout(resolve, 0));
      window.machtexGlForget();
      const state = document.documentElement.dataset.frame;
      const back = event('webglcontextrestored');
      ext.restoreContext();
      await back;
      await new Promise((resolve) => setTimeout(resolve, 0));  // after the player's own listener
      return {state, lost: gl.isContextLost()};
    });
    const after = await page.evaluate(() => ({frame: document.documentElement.dataset.frame, info: window.machtexPlayer.info()}));
    const again = await page.evaluate(() => window.machtexPlayer.readFrame().base64);
    check('a lost context: data-frame says lost until it is restored', lost.state === 'lost', lost);
    check('restored: the page is ready again, the asset uploaded once more', after.frame === 'ready' && after.info.restores === 1,
          {frame: after.frame, restores: after.info.restores});
    check('restored: the same frame, byte for byte', again === first && first.length > 0);

    // dispose(): nothing the player made is left.
    const before = await page.evaluate(() => window.machtexGlCount());
    await page.evaluate(() => window.machtexPlayer.dispose());
    const left = await page.evaluate(() => window.machtexGlCount());
    const total = (counts) => Object.values(counts).reduce((a, b) => a + b, 0);
    check('dispose() frees every GL object the player made', total(before.live) > 0 && total(left.live) === 0,
          {liveBefore: before.live, liveAfter: left.live, madeInAll: left.made});
    const errors = logs.filter((l) => l.startsWith('error') || l.startsWith('pageerror'));
    check('no console error', errors.length === 0, errors);
    await page.close();
  } finally {
    await browser.close();
    await server.close();
  }
  const failed = results.filter((ok) => !ok).length;
  console.log(`${results.length - failed} passed, ${failed} failed`);
  if (failed) process.exit(1);
});
