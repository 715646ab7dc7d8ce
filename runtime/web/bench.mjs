// The player's speed, measured next to the C++ runtime's in the same run (docs/browser.md "Play in a
// browser"): blend time per view in headless Chromium (WebGL2 on SwiftShader: the CPU), the
// times from navigation to the fallback frame and to the first view-dependent frame from a
// loopback server (the median of --loads fresh pages), `machtex-play`'s blend time on the same asset and
// path, and an estimate (not a measurement) of a real GPU's blend time from the fetches and
// bytes per texel. On an asset with heights (an export of `machtex bake --relief auto`), the
// blend with the relief march against the blend without it, in the same run: in rows one after
// the other, and interleaved in blocks of views (the ratio to quote on a shared machine). The
// three.js plugin's blend against the player's, fdi k = 2, interleaved the same way in the same
// browser (tests/three_plugin.html's benchmark: the asset alone in a three.js scene at the same
// camera, moved as the player's viewer is).
//
//   node runtime/web/bench.mjs --export DIR --asset ASSET.mtex --data DEMO_DIR
//       [--cameras capture/path/cameras.json] [--camera path_024] [--play build/runtime/machtex-play | none]
//       [--views 20] [--loads 5] [--network MS,MBITS] [--json FILE]
// --network: the first frames' loads over an emulated link of that latency and bandwidth (Chromium's
// network emulation) rather than the bare loopback.
// Needs the npm packages (MACHTEX_WEB_NODE=build/web-node after `ctest -R web_npm_ci`).

import {execFileSync} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {parseCameraJson} from './mtex_gltf.js';
import {launchBrowser, openPlayer, packages, parseArgs, run, serve} from './tests/lib.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));

// CPU seconds (user + system) of a process tree: the browser and its children (the GPU process,
// where SwiftShader runs, and the renderers). Load-independent, unlike wall time on a shared
// machine.
function treeCpuSeconds(root) {
  const tick = 100;  // USER_HZ: clock ticks per second on Linux
  const procs = new Map();
  for (const name of fs.readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    try {
      const stat = fs.readFileSync(`/proc/${name}/stat`, 'utf8');
      const f = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
      procs.set(Number(name), {ppid: Number(f[1]), cpu: (Number(f[11]) + Number(f[12])) / tick});
    } catch {
      // the process ended meanwhile
    }
  }
  let total = 0;
  const walk = (pid) => {
    const p = procs.get(pid);
    if (!p) return;
    total += p.cpu;
    for (const [child, c] of procs) if (c.ppid === pid) walk(child);
  };
  walk(root);
  return total;
}

// The player's blend rows on `page`, `views` views each, with the CPU the browser spent per view.
// With heights, every row marches them (relief on, the default), and fdi k = 2 is also measured
// with relief off: the relief march's cost, in the same run.
async function blendRows(browser, page, views, hasRelief) {
  const web = {};
  const rows = [['fdi k=2', {mode: 'fdi', k: 2}], ['nearest k=2', {mode: 'nearest', k: 2}],
                ['linear k=2', {mode: 'linear', k: 2}], ['fdi k=4', {mode: 'fdi', k: 4}]];
  if (hasRelief) rows.splice(1, 0, ['fdi k=2 relief off', {mode: 'fdi', k: 2, relief: false}]);
  for (const [name, o] of rows) {
    const options = {relief: true, ...o};
    await page.evaluate((o) => window.machtexPlayer.setOptions(o), options);
    const cpu0 = treeCpuSeconds(browser.process().pid);
    web[name] = await page.evaluate((n) => window.machtexPlayer.benchmark(n), views);
    // Per view: the CPU the browser spent (SwiftShader's threads, mostly), the extra
    // redraw at the end of benchmark() included.
    web[name].cpuMsPerView = 1e3 * (treeCpuSeconds(browser.process().pid) - cpu0) / views;
  }
  return web;
}

// The relief march's cost as a ratio: fdi k = 2 with and without it, in blocks of 6 views taken
// alternately (as runtime_bench's BM_ReliefBlend interleaves), so that a change of load on a
// shared machine weighs on both sides alike; the first view of each block (after the switch) is
// left out of the figures.
async function reliefInterleaved(browser, page, views) {
  const sides = {on: {ms: [], cpu: 0}, off: {ms: [], cpu: 0}};
  for (let block = 0; block < Math.max(2, Math.round(views / 5)); ++block)
    for (const side of block % 2 ? ['off', 'on'] : ['on', 'off']) {
      await page.evaluate((o) => window.machtexPlayer.setOptions(o), {mode: 'fdi', k: 2, relief: side === 'on'});
      await page.evaluate(() => window.machtexPlayer.benchmark(1));
      const cpu0 = treeCpuSeconds(browser.process().pid);
      const r = await page.evaluate(() => window.machtexPlayer.benchmark(5));
      sides[side].cpu += treeCpuSeconds(browser.process().pid) - cpu0;
      sides[side].ms.push(...r.ms);
    }
  const per = ({ms, cpu}) => {
    const sorted = ms.slice().sort((a, b) => a - b);
    return {views: ms.length, meanMs: ms.reduce((a, b) => a + b, 0) / ms.length, medianMs: sorted[ms.length >> 1],
            minMs: sorted[0], cpuMsPerView: 1e3 * cpu / ms.length};
  };
  const on = per(sides.on), off = per(sides.off);
  return {on, off, ratio: on.meanMs / off.meanMs, medianRatio: on.medianMs / off.medianMs,
          minRatio: on.minMs / off.minMs, cpuRatio: on.cpuMsPerView / off.cpuMsPerView};
}

// The C++ runtime on the same asset and path (fdi, k = 2, 2 threads); null with --play none.
function cppBaseline(args, cameras) {
  const play = typeof args.play === 'string' ? args.play : 'build/runtime/machtex-play';
  if (play === 'none') return null;
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'machtex-bench-'));
  try {
    const text = execFileSync(play, [args.asset, '--cameras', path.join(args.data, cameras), '--mode', 'fdi', '--out', out], {encoding: 'utf8'});
    const m = /blend\s+([\d.]+) ms\/view/.exec(text);
    return {fdiBlendMs: m ? Number(m[1]) : null, output: text.trim()};
  } finally {
    fs.rmSync(out, {recursive: true, force: true});
  }
}

// Fetches and bytes per atlas texel of a k = 2 view (blend.js: the texel table, the position,
// each sample's camera, the two blended samples packed in 8 bytes each, the RGBA32F write; the
// gutter pass, where the atlas has gutter texels, adds two fetches and a write), and what real
// GPUs would take at assumed rates: an estimate, not a measurement.
function gpuEstimate(info) {
  const texels = info.atlas.width * info.atlas.height, perTexel = info.sampleCount / info.texelCount;
  const seen = info.texelCount / texels;
  const fetches = seen * (2 + perTexel + 2) + (1 - seen) * 1;
  const bytes = seen * (8 + 16 + 2 * perTexel + 2 * 8) + (1 - seen) * 8 + 16;
  const gpus = [['an integrated GPU', 20e9, 50e9], ['a desktop discrete GPU', 300e9, 400e9]];
  return {fetchesPerTexel: fetches, bytesPerTexel: bytes, estimates: gpus.map(([name, fetchRate, bandwidth]) => ({
    name, fetchRate, bandwidth, ms: 1e3 * Math.max(texels * fetches / fetchRate, texels * bytes / bandwidth)}))};
}

run(async () => {
  const args = parseArgs();
  for (const key of ['export', 'asset', 'data'])
    if (typeof args[key] !== 'string') throw new Error(`--${key} is required`);
  const cameras = args.cameras || 'capture/path/cameras.json', camera = args.camera || 'path_024';
  const views = Number(args.views || 20), loads = Math.max(1, Number(args.loads || 5));
  const network = typeof args.network === 'string' ? args.network.split(',').map(Number) : null;
  if (network && !(network.length === 2 && network[0] >= 0 && network[1] > 0)) throw new Error('--network is MS,MBITS');
  const result = {cpuCount: os.cpus().length, cpu: os.cpus()[0]?.model, loadAverage: os.loadavg()};

  const server = await serve({'/': args.export, '/data/': args.data, '/node_modules/': path.join(packages().dir, 'node_modules'),
                              '/web/': here, '/test/': path.join(here, 'tests')});
  const browser = await launchBrowser();
  try {
    // The first frames: `loads` fresh pages (the first with the browser cold), each from
    // navigation to the fallback frame (data-frame = fallback) and to the first view-dependent
    // frame (ready), as the page's performance.now() has them; the blend rows on the last page.
    result.loads = [];
    for (let i = 0; i < loads; ++i) {
      const t0 = Date.now();
      const given = await browser.newPage();
      if (network) await given.emulateNetworkConditions({latency: network[0], download: network[1] * 125000, upload: network[1] * 125000});
      const {page, frame} = await openPlayer(browser, `${server.url}/index.html?camera=${camera}&cameras=/data/${cameras}&mode=fdi&ui=off`, {page: given});
      if (network) await page.emulateNetworkConditions(null);
      if (frame !== 'ready') throw new Error(`the player says ${frame}`);
      const hook = await page.evaluate(() => ({fallbackFrameMs: window.machtexPlayer.fallbackFrameMs,
                                               viewFrameMs: window.machtexPlayer.viewFrameMs, stages: window.machtexPlayer.info().stages}));
      result.loads.push({wallMs: Date.now() - t0, ...hook});
      if (i === loads - 1) {
        result.info = await page.evaluate(() => window.machtexPlayer.info());
        result.web = await blendRows(browser, page, views, result.info.hasRelief);
        // The relief march's cost as a ratio: fdi k = 2 with and without it, in blocks of 6 views
        // taken alternately (as runtime_bench's BM_ReliefBlend interleaves), so that a change of
        // load on a shared machine weighs on both sides alike; the first view of each block (after
        // the switch) is left out of the figures.
        if (result.info.hasRelief) result.reliefInterleaved = await reliefInterleaved(browser, page, views);
        result.plugin = await pluginAgainstPlayer(browser, server, page, args, cameras, camera, views);
      }
      await page.close();
    }
  } finally {
    await browser.close();
    await server.close();
  }

  result.cpp = cppBaseline(args, cameras);

  const info = result.info;
  result.gpuEstimate = gpuEstimate(info);

  const fdi = result.web['fdi k=2'];
  console.log(`asset: ${info.atlas.width}x${info.atlas.height} atlas, ${info.texelCount} texels, ${info.sampleCount} samples (${(info.sampleCount / info.texelCount).toFixed(2)} per texel), ${info.cameras.length} cameras`);
  console.log(`browser: ${info.renderer}, ${result.cpuCount} cores (${result.cpu}), load average ${result.loadAverage.map((l) => l.toFixed(1)).join(' ')} at the start`);
  for (const [name, r] of Object.entries(result.web))
    console.log(`  web ${name.padEnd(12)} ${r.meanMs.toFixed(1)} ms/view mean, ${r.medianMs.toFixed(1)} median (${(1000 / r.meanMs).toFixed(1)} views/s) over ${r.views} views; ${r.cpuMsPerView.toFixed(0)} CPU ms/view`);
  if (info.hasRelief) {
    const off = result.web['fdi k=2 relief off'];
    const r = result.reliefInterleaved;
    console.log(`  relief: fdi k=2 with the relief march ${fdi.meanMs.toFixed(1)} ms/view against ${off.meanMs.toFixed(1)} without, ` +
                `${(fdi.meanMs / off.meanMs).toFixed(2)}x (mean; median ${(fdi.medianMs / off.medianMs).toFixed(2)}x); interleaved over ` +
                `${r.on.views} + ${r.off.views} views: ${r.on.meanMs.toFixed(1)} against ${r.off.meanMs.toFixed(1)} ms/view, ${r.ratio.toFixed(2)}x ` +
                `(median ${r.medianRatio.toFixed(2)}x, fastest views ${r.on.minMs.toFixed(1)} against ${r.off.minMs.toFixed(1)} ms, ${r.minRatio.toFixed(2)}x; CPU ${r.on.cpuMsPerView.toFixed(0)} against ${r.off.cpuMsPerView.toFixed(0)} ms/view, ${r.cpuRatio.toFixed(2)}x)`);
  }
  const pr = result.plugin;
  console.log(`  three.js plugin, fdi k=2, interleaved with the player over ${pr.plugin.views} + ${pr.player.views} views: ` +
              `${pr.plugin.meanMs.toFixed(1)} against ${pr.player.meanMs.toFixed(1)} ms/view, ${pr.ratio.toFixed(2)}x ` +
              `(median ${pr.medianRatio.toFixed(2)}x, fastest ${pr.plugin.minMs.toFixed(1)} against ${pr.player.minMs.toFixed(1)} ms; ` +
              `CPU ${pr.plugin.cpuMsPerView.toFixed(0)} against ${pr.player.cpuMsPerView.toFixed(0)} ms/view); the plugin's whole frame ` +
              `(blend + three.js's draw) ${pr.plugin.frameMeanMs.toFixed(1)} ms; target plugin <= player: ` +
              `${pr.medianRatio <= 1.05 ? 'met' : 'missed'} (median ratio, 5% for noise)`);
  if (result.cpp) console.log(`  C++ fdi k=2      ${result.cpp.fdiBlendMs} ms/view (machtex-play on the path's 48 views, blend_view on ${result.cpuCount} threads)`);
  console.log(`  target >= 5 views/s under SwiftShader: ${1000 / fdi.meanMs >= 5 ? 'met' : 'missed'} (${(1000 / fdi.meanMs).toFixed(1)} views/s)`);
  const median = (values) => {
    const sorted = values.filter((v) => typeof v === 'number').sort((a, b) => a - b);
    return sorted.length ? sorted[sorted.length >> 1] : null;
  };
  const sec = (ms) => (ms === null ? '(none)' : `${(ms / 1000).toFixed(2)} s`);
  const stageNames = [...new Set(result.loads.flatMap((l) => Object.keys(l.stages)))];
  result.firstFrames = {fallbackFrameMs: median(result.loads.map((l) => l.fallbackFrameMs)),
                        viewFrameMs: median(result.loads.map((l) => l.viewFrameMs)),
                        stages: Object.fromEntries(stageNames.map((k) => [k, median(result.loads.map((l) => l.stages[k]))]))};
  const ff = result.firstFrames;
  console.log(`first frames from navigation (loopback server${network ? `, emulated ${network[0]} ms / ${network[1]} Mbit/s` : ''}), median of ${loads} loads: the fallback texture ${sec(ff.fallbackFrameMs)} ` +
              `(${result.loads.map((l) => sec(l.fallbackFrameMs)).join(', ')}; target <= 0.5 s: ${ff.fallbackFrameMs !== null && ff.fallbackFrameMs <= 500 ? 'met' : 'missed'}), ` +
              `the view-dependent frame ${sec(ff.viewFrameMs)} (${result.loads.map((l) => sec(l.viewFrameMs)).join(', ')}); ` +
              `stages (medians): ${Object.entries(ff.stages).map(([k, v]) => `${k} ${sec(v)}`).join(', ')}`);
  const gpu = result.gpuEstimate;
  console.log(`real GPU, an estimate: ${gpu.fetchesPerTexel.toFixed(1)} fetches and ${gpu.bytesPerTexel.toFixed(0)} bytes per atlas texel, ` +
              gpu.estimates.map((e) => `~${e.ms.toFixed(2)} ms/view on ${e.name} (${e.fetchRate / 1e9} G fetches/s, ${e.bandwidth / 1e9} GB/s assumed)`).join('; '));
  if (typeof args.json === 'string') fs.writeFileSync(args.json, JSON.stringify(result, null, 2));
});

// The three.js plugin's blend against the player's (`playerPage`, already at `camera`), fdi k = 2,
// in blocks of 5 views taken alternately (the first view of each block, after the switch, left
// out), the browser's CPU per view beside the wall time.
async function pluginAgainstPlayer(browser, server, playerPage, args, cameras, camera, views) {
  const file = path.join(args.data, cameras);
  const cam = parseCameraJson(fs.readFileSync(file, 'utf8'), file).find((c) => c.name === camera);
  if (!cam) throw new Error(`${file} has no camera ${camera}`);
  const {page, frame, logs} = await openPlayer(browser, `${server.url}/test/three_plugin.html`);
  if (frame !== 'ready') throw new Error(`three_plugin.html says ${frame}\n${logs.join('\n')}`);
  const options = {mode: 'fdi', weights: 'ulr', k: 2, fdiWidth: 0.3, relief: true};
  await playerPage.evaluate((o) => window.machtexPlayer.setOptions(o), options);
  const sides = {plugin: {ms: [], frameMs: [], cpu: 0}, player: {ms: [], cpu: 0}};
  const take = {
    plugin: async (n) => page.evaluate((c, n, o) => window.machtexThree.benchmark('/scene.glb', c, n, o), cam, n, options),
    player: async (n) => playerPage.evaluate((n) => window.machtexPlayer.benchmark(n), n),
  };
  for (let block = 0; block < Math.max(2, Math.round(views / 5)); ++block)
    for (const side of block % 2 ? ['player', 'plugin'] : ['plugin', 'player']) {
      await take[side](1);
      const cpu0 = treeCpuSeconds(browser.process().pid);
      const r = await take[side](5);
      sides[side].cpu += treeCpuSeconds(browser.process().pid) - cpu0;
      sides[side].ms.push(...r.ms);
      if (r.frameMs) sides[side].frameMs.push(...r.frameMs);
    }
  await page.close();
  const per = ({ms, frameMs, cpu}) => {
    const sorted = ms.slice().sort((a, b) => a - b);
    return {views: ms.length, meanMs: ms.reduce((a, b) => a + b, 0) / ms.length, medianMs: sorted[ms.length >> 1], minMs: sorted[0],
            cpuMsPerView: 1e3 * cpu / ms.length, ...(frameMs ? {frameMeanMs: frameMs.reduce((a, b) => a + b, 0) / frameMs.length} : {})};
  };
  const plugin = per(sides.plugin), player = per(sides.player);
  return {plugin, player, ratio: plugin.meanMs / player.meanMs, medianRatio: plugin.medianMs / player.medianMs,
          cpuRatio: plugin.cpuMsPerView / player.cpuMsPerView};
}
