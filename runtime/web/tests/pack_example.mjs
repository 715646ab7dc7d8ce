// The npm package as a user gets it: `npm pack` of runtime/web, the example app (examples/three)
// copied into a folder of its own with the tarball as its machtex-web dependency, `npm install`
// there (three.js pinned by the example's lockfile, from the npm cache the fixture web_npm_ci
// filled), the package's exports resolved by Node, then the app served by a plain static server
// and run in headless Chromium: the façade blended through the plugin, again when OrbitControls
// turns the camera, no console error. Screenshots in OUT/.
//
//   node pack_example.mjs --example examples/three --export DIR --out DIR
// (DIR of --export: a `machtex export` of the façade; $MACHTEX_NPM: npm)

import {execFileSync} from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {launchBrowser, openPlayer, parseArgs, run, serve} from './lib.mjs';

const packageDir = path.join(path.dirname(fileURLToPath(import.meta.url)), '..');
const npm = process.env.MACHTEX_NPM || 'npm';

function npmRun(args, cwd) {
  return execFileSync(npm, args, {cwd, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe']});
}

run(async () => {
  const args = parseArgs();
  for (const key of ['example', 'export', 'out'])
    if (typeof args[key] !== 'string') throw new Error(`--${key} is required`);
  const out = path.resolve(args.out);
  fs.rmSync(out, {recursive: true, force: true});
  fs.mkdirSync(out, {recursive: true});

  // npm pack: the tarball and what it holds.
  const [packed] = JSON.parse(npmRun(['pack', packageDir, '--pack-destination', out, '--json', '--loglevel=error'], out));
  const tarball = path.join(out, packed.filename);
  const files = packed.files.map((f) => f.path).sort();
  console.log(`npm pack: ${packed.filename}, ${files.length} files, ${(packed.size / 1024).toFixed(0)} kB: ${files.join(' ')}`);
  const pkg = JSON.parse(fs.readFileSync(path.join(packageDir, 'package.json'), 'utf8'));
  for (const f of pkg.files) if (!files.includes(f)) throw new Error(`the tarball lacks ${f}`);
  for (const f of files) if (f.startsWith('tests/') || f.endsWith('.mjs') || f === 'package-lock.json') throw new Error(`the tarball holds ${f}`);

  // The example app in a folder of its own, installed from the tarball.
  const app = path.join(out, 'app');
  fs.mkdirSync(app);
  for (const f of ['index.html', 'main.js', 'package.json', 'package-lock.json']) fs.copyFileSync(path.join(args.example, f), path.join(app, f));
  const manifest = JSON.parse(fs.readFileSync(path.join(app, 'package.json'), 'utf8'));
  manifest.dependencies['machtex-web'] = `file:${path.relative(app, tarball)}`;
  fs.writeFileSync(path.join(app, 'package.json'), JSON.stringify(manifest, null, 2));
  npmRun(['install', '--no-audit', '--no-fund', '--prefer-offline', '--loglevel=error'], app);
  const installed = JSON.parse(fs.readFileSync(path.join(app, 'node_modules/machtex-web/package.json'), 'utf8'));
  if (fs.lstatSync(path.join(app, 'node_modules/machtex-web')).isSymbolicLink()) throw new Error('machtex-web is a link, not the tarball installed');
  console.log(`npm install: machtex-web ${installed.version}, three ${JSON.parse(fs.readFileSync(path.join(app, 'node_modules/three/package.json'))).version}`);
  // The exports resolve (Node's resolver, as a bundler's would): the plugin and its three.js.
  const resolved = execFileSync(process.execPath, ['--input-type=module', '-e',
    "const m = await import('machtex-web/three'); const b = await import('machtex-web/blend'); " +
    "console.log(typeof m.MachtexViewDependentPlugin, typeof b.Blender, (await import('machtex-web/package.json', {with: {type: 'json'}})).default.version)"],
  {cwd: app, encoding: 'utf8'}).trim();
  console.log(`node import('machtex-web/three'), ('machtex-web/blend'): ${resolved}`);
  if (resolved !== `function function ${pkg.version}`) throw new Error(`the package's exports do not resolve: ${resolved}`);
  fs.copyFileSync(path.join(args.export, 'scene.glb'), path.join(app, 'scene.glb'));

  // Served as it is, by a static server; run headless.
  const server = await serve({'/': app});
  const browser = await launchBrowser({width: 960, height: 640});
  try {
    const {page, frame, logs} = await openPlayer(browser, `${server.url}/index.html`, {viewport: {width: 960, height: 640}});
    if (frame !== 'ready') throw new Error(`the example says ${frame}\n${logs.join('\n')}`);
    const before = await page.evaluate(() => ({ready: window.example.machtex.ready, views: window.example.machtex.stats.views,
                                                error: window.example.machtex.error}));
    if (!before.ready || before.views < 1) throw new Error(`the plugin did not blend: ${JSON.stringify(before)}`);
    await page.screenshot({path: path.join(out, 'example.png')});
    // Turn the camera with the mouse: OrbitControls moves it, the plugin blends the new view.
    await page.mouse.move(480, 320);
    await page.mouse.down();
    await page.mouse.move(380, 300, {steps: 5});
    await page.mouse.up();
    await page.waitForFunction((n) => window.example.machtex.stats.views > n, {timeout: 120000}, before.views);
    await new Promise((r) => setTimeout(r, 1000));
    await page.screenshot({path: path.join(out, 'example_orbit.png')});
    const after = await page.evaluate(() => window.example.machtex.stats.views);
    const errors = logs.filter((l) => l.startsWith('error') || l.startsWith('pageerror'));
    if (errors.length) throw new Error(`console errors: ${errors.join('; ')}`);
    const requests = server.requests.filter((r) => r.endsWith('.js'));
    if (!requests.includes('/node_modules/machtex-web/three/MachtexViewDependent.js') || !requests.includes('/node_modules/machtex-web/blend.js'))
      throw new Error(`the page did not load the plugin from the installed package: ${requests.join(' ')}`);
    console.log(`example: ${before.views} view(s) blended at the first frame, ${after} after orbiting; screenshots ${out}/example.png, example_orbit.png`);
    console.log('1 passed, 0 failed');
  } finally {
    await browser.close();
    await server.close();
  }
});
