// Shared by the browser tests and the benchmark: the npm packages (installed into the build tree
// by the CTest fixture web_npm_ci, found through MACHTEX_WEB_NODE), a loopback HTTP server the
// caller starts and stops, and headless Chromium from Debian on SwiftShader.

import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import {createRequire} from 'node:module';
import {fileURLToPath} from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

// require() for the pinned packages (runtime/web/tests/package.json): from $MACHTEX_WEB_NODE (the
// folder `npm ci` ran in), else from runtime/web/tests itself.
export function packages() {
  const dir = path.resolve(process.env.MACHTEX_WEB_NODE || here);
  if (!fs.existsSync(path.join(dir, 'node_modules')))
    throw new Error(`${dir}/node_modules does not exist: run the CTest fixture web_npm_ci (or npm ci there) first`);
  return {dir, require: createRequire(path.join(dir, 'package.json'))};
}

// Command-line flags --name value (or --name alone = true).
export function parseArgs(argv = process.argv.slice(2)) {
  const out = {};
  for (let i = 0; i < argv.length; ++i) {
    if (!argv[i].startsWith('--')) throw new Error(`unexpected argument '${argv[i]}'`);
    const key = argv[i].slice(2);
    out[key] = i + 1 < argv.length && !argv[i + 1].startsWith('--') ? argv[++i] : true;
  }
  return out;
}

const kTypes = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.json': 'application/json', '.glb': 'model/gltf-binary', '.png': 'image/png',
  '.bin': 'application/octet-stream',
};

// Serves `mounts` ({'/prefix/': '/a/folder', '/': '/another'}; the longest prefix wins) on
// 127.0.0.1 at a free port. Returns {url, close(), requests}. GET and HEAD only; nothing
// outside a mount's folder.
export async function serve(mounts) {
  const entries = Object.entries(mounts).sort((a, b) => b[0].length - a[0].length);
  const requests = [];
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://localhost');
    const pathname = decodeURIComponent(url.pathname);
    requests.push(pathname);
    const mount = entries.find(([prefix]) => pathname.startsWith(prefix));
    const fail = (code, text) => {
      res.writeHead(code, {'Content-Type': 'text/plain'});
      res.end(text);
    };
    if (!mount) return fail(404, 'not found');
    const root = path.resolve(mount[1]);
    let file = path.resolve(root, '.' + pathname.slice(mount[0].length - 1));
    if (file !== root && !file.startsWith(root + path.sep)) return fail(403, 'forbidden');
    if (fs.existsSync(file) && fs.statSync(file).isDirectory()) file = path.join(file, 'index.html');
    fs.stat(file, (err, st) => {
      if (err || !st.isFile()) return fail(404, 'not found');
      res.writeHead(200, {'Content-Type': kTypes[path.extname(file)] || 'application/octet-stream',
                          'Content-Length': st.size, 'Cache-Control': 'no-store'});
      if (req.method === 'HEAD') return res.end();
      fs.createReadStream(file).pipe(res);
    });
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  const {port} = server.address();
  return {
    url: `http://127.0.0.1:${port}`,
    requests,
    close: () => new Promise((resolve) => {
      server.closeAllConnections?.();
      server.close(resolve);
    }),
  };
}

// Headless Chromium (Debian's, $CHROMIUM or /usr/bin/chromium; never downloaded) with WebGL2 on
// SwiftShader, no network of its own, a fresh profile removed on close.
export async function launchBrowser({width = 1280, height = 800} = {}) {
  const {require} = packages();
  const puppeteer = require('puppeteer-core');
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(executablePath)) throw new Error(`${executablePath} does not exist: install Debian's chromium (scripts/install-deps.sh)`);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'machtex-chromium-'));
  const browser = await puppeteer.launch({
    executablePath,
    headless: true,
    userDataDir: profile,
    defaultViewport: {width, height, deviceScaleFactor: 1},
    args: [
      '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
      '--disable-default-apps', '--disable-extensions', '--mute-audio', '--no-default-browser-check',
      '--disable-dev-shm-usage', `--window-size=${width},${height}`,
    ],
    protocolTimeout: 600000,
  });
  const close = browser.close.bind(browser);
  browser.close = async () => {
    try {
      await close();
    } finally {
      fs.rmSync(profile, {recursive: true, force: true});
    }
  };
  return browser;
}

// Opens `url` in a new page and waits until the player has set data-frame to `ready` or
// `error: ...`; returns {page, frame, logs}. `page`: a page made beforehand (to patch it before
// it loads), else a new one.
export async function openPlayer(browser, url, {timeout = 300000, viewport, page: given} = {}) {
  const page = given || await browser.newPage();
  if (viewport) await page.setViewport({deviceScaleFactor: 1, ...viewport});
  const logs = [];
  page.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));
  await page.goto(url, {waitUntil: 'domcontentloaded'});
  try {
    await page.waitForFunction(() => {
      const f = document.documentElement.dataset.frame;
      return f === 'ready' || (f && f.startsWith('error'));
    }, {timeout, polling: 100});
  } catch (e) {
    throw new Error(`${url}: no frame after ${timeout / 1000} s (${e.message})\n${logs.join('\n')}`);
  }
  const frame = await page.evaluate(() => document.documentElement.dataset.frame);
  return {page, frame, logs};
}

// Runs `body` and exits with its status: 0, or 1 with the error on stderr.
export async function run(body) {
  try {
    await body();
  } catch (e) {
    console.error(`FAIL: ${e && e.stack ? e.stack : e}`);
    process.exit(1);
  }
}
