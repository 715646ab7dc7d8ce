// The fuzz harness of the browser player's GLB loader (runtime/web/mtex_gltf.js loadMachtexGlb:
// the GLB container, the glTF JSON, the extension MACHTEX_view_dependent, every data image
// decoded by png.js and checked against the others; tests/fuzz/README.md). All of it runs in
// Node: the loader needs WebGL only for the GPU's limits, which it asks of a callback before it
// decodes anything; here that is the player's own checkLimits (blend.js) on a GPU of 8192-texel
// textures (SwiftShader's) and 2048 array layers. What the player does after loading (textures,
// shaders) is not reached.
//
// Each input must load, and then keep what the loader promises (checkLoaded below), or be refused
// with one Error (the class itself, not a TypeError or RangeError from deep inside) whose message
// is one line naming the file, or the limits callback's message; the player's early read of it
// (checkEarly) likewise. Anything else is a finding: an error of another kind, a broken promise,
// an unhandled rejection (counted against the input running), an input that takes longer than the
// timeout (each runs in a worker thread, terminated then), one that runs the worker out of memory
// or makes the loader allocate more than 256 MB of ArrayBuffers.
//
//   node tests/fuzz/js/glb_fuzz.mjs [--seconds S] [--runs N] [--seed N] [--timeout S] [--artifacts DIR]
//        [--report FILE] [--keep-going] CORPUS_DIR_OR_FILE...
//   node tests/fuzz/js/glb_fuzz.mjs INPUT...          one verdict per input, nothing mutated
//
// First every corpus file is run as it is (a file named crash-*, timeout-* or oom-* is a past
// finding and may be refused; any other is a seed and must load). Then, until --seconds
// (FUZZ_SECONDS, default 30) have passed or --runs inputs have run, inputs mutated from the seeds
// (glb_mutate.mjs) with a PRNG seeded by --seed (FUZZ_SEED, default 1: the same inputs in the same
// order on every run; 0 = a random seed, printed). Some inputs that load, and the first that each
// of the loader's checks refuses, are mutated further. --timeout is FUZZ_TIMEOUT (default 10 s).
// A finding's input is written to --artifacts (default $FUZZ_BUILD_DIR/fuzz/artifacts/glb,
// FUZZ_BUILD_DIR = build-fuzz) as <kind>-<sha1>, and the run ends, exiting 1 (with --keep-going
// it goes on, keeping the first input of each kind of finding). The last line is the summary:
// inputs, their rate, and how many of the loader's checks refused at least one; --report writes
// the checks reached and not reached, and the forms of message, as JSON.

import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {Worker, isMainThread, parentPort} from 'node:worker_threads';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const kName = 'fuzz.glb';  // the URL the loader is given: every message of its own starts with it
const kReproducer = /^(crash|timeout|oom)-/;

// ---- the worker: loads one input at a time and judges the outcome ----

// What the loader promises of what it returns (runtime/web/mtex_gltf.js, EXTENSION.md): the
// reason the first promise is broken, or null.
function checkLoaded(d, progress) {
  const {width: W, height: H, pages} = d.atlas, texelTotal = W * H;
  const kSamplesPerRow = 2048;
  if (!(Number.isInteger(W) && W > 0 && Number.isInteger(H) && H > 0 && Number.isInteger(pages) && pages > 0 && H % pages === 0))
    return `atlas ${W}x${H} of ${pages} page(s)`;
  if (!(d.texels instanceof Uint16Array) || d.texels.length !== 4 * texelTotal) return 'texels is not 4 x 16 bits per texel';
  if (!(d.positions instanceof Float32Array) || d.positions.length !== 4 * texelTotal) return 'positions is not 4 floats per texel';
  const f = d.fallback;
  if (f.width !== W || f.height !== H || f.bitDepth !== 8 || f.channels < 3 || f.data.length !== texelTotal * f.channels)
    return 'the fallback texture is not 8-bit RGB(A) of the atlas size';
  const {positions, uvs, indices} = d.mesh, vertexCount = positions.length / 3;
  if (!(positions instanceof Float32Array) || !Number.isInteger(vertexCount) || !positions.every(Number.isFinite))
    return 'the proxy positions are not finite float triples';
  if (d.volume) {
    const c = d.mesh.colours;
    if (!(c instanceof Float32Array) || c.length !== 3 * vertexCount || !c.every(Number.isFinite)) return 'the volume colours do not match its positions';
  } else if (!(uvs instanceof Float32Array) || uvs.length !== 2 * vertexCount) return 'the proxy uvs do not match its positions';
  if (!(indices instanceof Uint32Array) || indices.length % 3 !== 0 || !indices.every((i) => i < vertexCount))
    return 'the proxy indices are not triangles of its vertices';
  if (!Array.isArray(d.cameras) || d.cameras.length === 0 || new Set(d.cameras.map((c) => c.name)).size !== d.cameras.length)
    return 'the cameras are not a non-empty list of unique names';
  const finite = (a, n) => Array.isArray(a) && a.length === n && a.every(Number.isFinite);
  if (!d.cameras.every((c) => finite(c.K, 5) && finite(c.R, 9) && finite(c.t, 3) && finite(c.center, 3) && c.K[0] > 0 && c.K[1] > 0))
    return 'a camera is not finite';
  const {sampleCount, rowsPerPage, samplePages} = d, perPage = kSamplesPerRow * rowsPerPage;
  if (!(Number.isInteger(sampleCount) && sampleCount >= 0 && samplePages === Math.ceil(sampleCount / perPage)))
    return `${samplePages} sample pages for ${sampleCount} samples`;
  const pageCount = d.sampleCameras.length;
  if (d.sampleTn.length !== pageCount || d.sampleTm.length !== pageCount || d.sampleRows.length !== pageCount ||
      pageCount < samplePages || pageCount > Math.max(1, samplePages))
    return 'the sample images do not have one page each';
  const half = d.encoding === 'half';
  for (let p = 0; p < pageCount; ++p) {
    const rows = d.sampleRows[p], n = kSamplesPerRow * rows;
    if (!(rows >= 1 && rows <= rowsPerPage && (p + 1 >= samplePages || rows === rowsPerPage))) return `sample page ${p} has ${rows} rows`;
    if (d.sampleCameras[p].length !== n || d.sampleTn[p].length !== 4 * n || d.sampleTm[p].length !== 3 * n)
      return `sample page ${p}'s images are not ${rows} rows of samples`;
    if (half !== (d.sampleTn[p] instanceof Uint16Array)) return `sample page ${p} is not in the encoding ${d.encoding}`;
  }
  const sample = (i) => [Math.floor(i / perPage), i % perPage];
  let valid = 0, named = 0, maxCount = 0;
  for (let i = 0; i < texelTotal; ++i) {
    const kind = d.texels[4 * i], a = d.texels[4 * i + 1] + 65536 * d.texels[4 * i + 2], count = d.texels[4 * i + 3];
    if (kind > 3) return `texel ${i} has kind ${kind}`;
    if (kind === 1 || kind === 2) ++valid;
    if (kind === 3 && !(a < texelTotal && (d.texels[4 * a] === 1 || d.texels[4 * a] === 2))) return `gutter texel ${i} repeats texel ${a}`;
    if (kind !== 1) continue;
    if (count === 0 || a + count > sampleCount) return `texel ${i} names samples ${a}..${a + count}`;
    named += count;
    maxCount = Math.max(maxCount, count);
    for (let s = a; s < a + count; ++s) {
      const [p, j] = sample(s);
      if (d.sampleCameras[p][j] >= d.cameras.length) return `sample ${s} names camera ${d.sampleCameras[p][j]}`;
      if (!half)
        for (let c = 0; c < 3; ++c) {
          const code = d.sampleTn[p][4 * j + c] + ((d.sampleTm[p][3 * j + c] << 24) >> 24);
          if (code < 0 || code > 255) return `sample ${s}: t_n + t_m = ${code}`;
        }
    }
  }
  if (valid !== d.texelCount || named !== sampleCount || maxCount !== d.maxSamplesPerTexel)
    return `the texel table's counts (${valid} texels, ${named} samples, at most ${maxCount}) differ from the returned ones`;
  const r = d.relief;
  if (r) {
    const arrays = [r.heightNormal, r.gradX, r.gradY];
    if (!arrays.every((a) => a instanceof Float32Array && a.length === 4 * texelTotal) ||
        !(r.chart instanceof Uint32Array) || r.chart.length !== texelTotal)
      return 'the relief field is not of the atlas size';
    if (!(r.range > 0 && Number.isFinite(r.range))) return `relief range ${r.range}`;
    if (!Array.isArray(r.pages) || r.pages.length !== pages || !r.pages.every(([lo, hi]) => lo <= hi))
      return 'relief pages are not one [min, max] per atlas page';
    for (let i = 0; i < texelTotal; ++i) {
      const kind = d.texels[4 * i];
      if (kind !== 1 && kind !== 2) continue;
      for (const a of arrays) for (let c = 0; c < 4; ++c) if (!Number.isFinite(a[4 * i + c])) return `relief texel ${i} is not finite`;
      if (Math.abs(r.heightNormal[4 * i]) > r.range || r.chart[i] >= 0x7fffffff) return `relief texel ${i} is out of range`;
    }
    const x = r.crossings;
    if (!(x instanceof Int32Array) || x.length % 4 !== 0 || (x.length > 0 && !r.crossesSeams)) return 'relief crossings are malformed';
    for (let i = 0; i < x.length / 4; ++i) {
      const texel = x[4 * i + 3] >>> 0;
      if (!(texel < texelTotal && (d.texels[4 * texel] === 1 || d.texels[4 * texel] === 2))) return `crossing ${i} leads off the proxy`;
      if (i > 0) {
        const key = (k) => [x[4 * k + 2] >>> 0, x[4 * k + 1], x[4 * k]];
        const [pc, py, px] = key(i - 1), [c, y, xx] = key(i);
        if (!(pc < c || (pc === c && (py < y || (py === y && px < xx))))) return `crossing ${i} is out of (chart, y, x) order`;
      }
    }
  }
  if (progress.some((v, i) => !(v >= 0 && v <= 1) || (i > 0 && v < progress[i - 1])) || progress[progress.length - 1] !== 1)
    return `progress went ${progress.join(', ')}`;
  return null;
}

// The player's early read of the same input (readGlbHead, proxyByteEnd, readMachtexProxy: what it
// draws while the rest arrives), on the file's first bytes as the player calls it: it refuses as
// the loader does (judgeError), and where the whole file loaded (`data`) it reads the same proxy
// and fallback image from no more than the bytes proxyByteEnd names. The reason it does not, or null.
async function checkEarly(early, decodePng, buffer, data) {
  const bytes = new Uint8Array(buffer);
  try {
    const head = early.readGlbHead(bytes, kName);
    if (!head) return data ? 'it loaded, but readGlbHead found no JSON chunk in the whole file' : null;
    const end = head.binStart + early.proxyByteEnd(head.json);
    if (!Number.isFinite(end)) return data ? 'it loaded, but proxyByteEnd does not say where the proxy ends' : null;
    if (end > bytes.length) return data ? `it loaded, but proxyByteEnd names ${end} bytes of a file of ${bytes.length}` : null;
    const prefix = bytes.slice(0, end);
    if (!early.readGlbHead(prefix, kName)) return `readGlbHead finds the JSON chunk in the whole file but not in its first ${end} bytes`;
    const proxy = early.readMachtexProxy(head.json, prefix.subarray(head.binStart, Math.min(end, head.binStart + head.binLength)), kName);
    if (!data) return null;
    const same = (a, b) => a.length === b.length && a.every((v, i) => Object.is(v, b[i]));
    const {positions, indices} = data.mesh, second = data.volume ? 'colours' : 'uvs';
    if (!same(proxy.mesh.positions, positions) || !same(proxy.mesh[second], data.mesh[second]) || !same(proxy.mesh.indices, indices))
      return 'readMachtexProxy read another proxy mesh than the loader';
    if (proxy.atlas.width !== data.atlas.width || proxy.atlas.height !== data.atlas.height ||
        JSON.stringify(proxy.cameras) !== JSON.stringify(data.cameras))
      return 'readMachtexProxy read another atlas or other cameras than the loader';
    if (!same((await decodePng(proxy.fallbackPng, kName)).data, data.fallback.data)) return 'readMachtexProxy read another fallback image';
    return null;
  } catch (e) {
    const reason = judgeError(e, null);
    return reason ? `the early read: ${reason}` : null;
  }
}

// Whether `e`, thrown by the loader, is a refusal of its own: the reason it is not, or null.
function judgeError(e, limitsMessage) {
  if (!(e instanceof Error)) return `it threw a non-Error (${typeof e}: ${String(e).slice(0, 200)})`;
  if (e.constructor !== Error) return `it threw a ${e.constructor.name} (${e.message}), not an Error of its own`;
  if (typeof e.message !== 'string' || e.message === '') return 'it threw an Error without a message';
  if (/[\r\n]/.test(e.message)) return `its message has more than one line: ${JSON.stringify(e.message.slice(0, 300))}`;
  if (!e.message.startsWith(`${kName}: `) && e.message !== limitsMessage) return `its message does not name the file: ${e.message}`;
  return null;
}

// The loader's check that refused an input: file:line of the call of its fail() (or of the
// refusal the limits callback asked for), from the error's stack.
function failSite(e) {
  const frames = String(e.stack).split('\n').slice(1);
  const i = frames.findIndex((f) => /^\s*at fail \(/.test(f));
  const m = (frames[i + 1] || frames[0] || '').match(/(\w+\.js):(\d+):\d+/);
  return m ? `${m[1]}:${m[2]}` : '?';
}

// Every check of the loader: the lines that call fail() in png.js and in mtex_gltf.js up to
// parseCameraJson (which a GLB never reaches), and the refusal of the limits callback.
function allSites() {
  const sites = new Map();
  for (const file of ['mtex_gltf.js', 'png.js']) {
    const lines = fs.readFileSync(path.join(root, 'runtime/web', file), 'utf8').split('\n');
    const end = lines.findIndex((l) => l.startsWith('export function parseCameraJson'));
    lines.slice(0, end < 0 ? lines.length : end).forEach((line, i) => {
      if ((/\bfail\(/.test(line) && !/const fail = /.test(line)) || /throw new Error\(refused\)/.test(line))
        sites.set(`${file}:${i + 1}`, line.trim());
    });
  }
  return sites;
}

const kMaxArrayBufferBytes = 256 * 2 ** 20;

// A GPU of SwiftShader's sizes for the player's limits check.
const kGl = {MAX_TEXTURE_SIZE: 0x0d33, MAX_ARRAY_TEXTURE_LAYERS: 0x88ff,
             getParameter(p) { return p === this.MAX_TEXTURE_SIZE ? 8192 : 2048; }};

async function workerMain() {
  const early = await import('../../../runtime/web/mtex_gltf.js');
  const {loadMachtexGlb} = early;
  const {decodePng} = await import('../../../runtime/web/png.js');
  const {checkLimits} = await import('../../../runtime/web/blend.js');
  let current = -1;
  const report = (reply) => parentPort.postMessage({id: current, ...reply});
  process.on('unhandledRejection', (reason) => report({verdict: 'crash', late: true,
    reason: `an unhandled rejection: ${reason && reason.stack ? reason.stack.split('\n').slice(0, 3).join(' | ') : String(reason)}`}));
  parentPort.on('message', async ({id, buffer}) => {
    current = id;
    const inputBytes = buffer.byteLength, before = process.memoryUsage().arrayBuffers;
    const progress = [];
    let limitsMessage = null;
    const limits = (sizes) => (limitsMessage = checkLimits(kGl, sizes));
    let reply;
    try {
      const data = await loadMachtexGlb(buffer, kName, (fraction) => progress.push(fraction), limits);
      const broken = checkLoaded(data, progress);
      const earlyBroken = broken ? null : await checkEarly(early, decodePng, buffer, data);
      reply = broken ? {verdict: 'crash', reason: `it loaded, but ${broken}`}
        : earlyBroken ? {verdict: 'crash', reason: earlyBroken} : {verdict: 'loaded'};
    } catch (e) {
      const reason = judgeError(e, limitsMessage);
      reply = reason ? {verdict: 'crash', reason, stack: e && e.stack ? String(e.stack).split('\n').slice(0, 6).join('\n') : ''}
                     : {verdict: 'rejected', message: e.message, site: failSite(e)};
      const earlyBroken = reason ? null : await checkEarly(early, decodePng, buffer, null);
      if (earlyBroken) reply = {verdict: 'crash', reason: earlyBroken};
    }
    // A rejection left unhandled by the loader surfaces before the next macrotask.
    await new Promise((resolve) => { setImmediate(resolve); });
    // ArrayBuffers the input made the loader allocate (those not collected yet): far more than a
    // file of a few KB can fill is an input that asks for memory it does not hold.
    const grown = process.memoryUsage().arrayBuffers - before;
    if (grown > kMaxArrayBufferBytes && reply.verdict !== 'crash')
      reply = {verdict: 'oom', reason: `it made the loader allocate ${Math.round(grown / 2 ** 20)} MB of ArrayBuffers ` +
                                      `(an input of ${inputBytes} bytes; ${reply.verdict}${reply.message ? `: ${reply.message}` : ''})`};
    report(reply);
  });
  parentPort.postMessage({ready: true});
}

// ---- the main thread: inputs, the worker's lifetime and time limit, findings, the summary ----

// Runs inputs in a worker, one at a time, each within `timeoutMs`.
class Runner {
  constructor(timeoutMs) {
    this.timeoutMs = timeoutMs;
    this.next = 0;
  }
  async start() {
    this.worker = new Worker(fileURLToPath(import.meta.url), {resourceLimits: {maxOldGenerationSizeMb: 1024}, stdout: false});
    await new Promise((resolve, reject) => {
      this.worker.once('message', resolve);
      this.worker.once('error', reject);
    });
  }
  async run(bytes) {
    const id = this.next++, buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    const worker = this.worker;
    const outcome = await new Promise((resolve) => {
      const done = (value) => {
        clearTimeout(timer);
        worker.off('message', onMessage);
        worker.off('error', onError);
        worker.off('exit', onExit);
        resolve(value);
      };
      const onMessage = (m) => { if (m.id === id || m.late) done(m); };
      const onError = (e) => done({verdict: e.code === 'ERR_WORKER_OUT_OF_MEMORY' ? 'oom' : 'crash', dead: true,
                                   reason: `the worker died: ${e.code || ''} ${e.message}`});
      const onExit = (code) => done({verdict: 'crash', dead: true, reason: `the worker exited with code ${code}`});
      const timer = setTimeout(() => done({verdict: 'timeout', dead: true,
                                           reason: `it took more than ${this.timeoutMs / 1000} s`}), this.timeoutMs);
      worker.on('message', onMessage);
      worker.on('error', onError);
      worker.on('exit', onExit);
      worker.postMessage({id, buffer}, [buffer]);
    });
    if (outcome.dead) {
      await worker.terminate();
      await this.start();
    }
    return outcome;
  }
  stop() { return this.worker.terminate(); }
}

// A message's form: numbers and quoted values replaced, so that one check counts once.
const messageForm = (m) => m.replace(/^fuzz\.glb: /, '').replace(/'[^']*'/g, "'…'").replace(/-?\d+(\.\d+)?(e[+-]?\d+)?/g, '#');

function parseCommandLine(argv) {
  const env = process.env, opts = {inputs: [], seconds: null, runs: null, report: null, keepGoing: false};
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i], value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--seconds') opts.seconds = Number(value());
    else if (a === '--runs') opts.runs = Number(value());
    else if (a === '--seed') opts.seed = Number(value());
    else if (a === '--timeout') opts.timeout = Number(value());
    else if (a === '--artifacts') opts.artifacts = value();
    else if (a === '--report') opts.report = value();
    else if (a === '--keep-going') opts.keepGoing = true;
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else opts.inputs.push(a);
  }
  if (!opts.inputs.length) throw new Error('no corpus folder or input given');
  opts.replayOnly = opts.seconds === null && opts.runs === null && opts.inputs.every((p) => !fs.statSync(p).isDirectory());
  if (opts.seconds === null) opts.seconds = opts.runs === null ? Number(env.FUZZ_SECONDS || 30) : Infinity;
  if (opts.runs === null) opts.runs = Infinity;
  opts.seed = opts.seed ?? Number(env.FUZZ_SEED || 1);
  opts.randomSeed = opts.seed === 0;
  if (opts.randomSeed) opts.seed = crypto.randomInt(1, 2 ** 31);
  opts.timeout = opts.timeout ?? Number(env.FUZZ_TIMEOUT || 10);
  opts.artifacts = opts.artifacts ?? path.resolve(root, env.FUZZ_BUILD_DIR || 'build-fuzz', 'fuzz/artifacts/glb');
  for (const [k, v] of Object.entries({seconds: opts.seconds, runs: opts.runs, seed: opts.seed, timeout: opts.timeout}))
    if (!(v >= 0)) throw new Error(`--${k} must be a non-negative number`);
  return opts;
}

async function main() {
  let opts;
  try {
    opts = parseCommandLine(process.argv.slice(2));
  } catch (e) {
    console.error(`glb_fuzz: ${e.message}\nusage: node glb_fuzz.mjs [--seconds S] [--runs N] [--seed N] [--timeout S] ` +
                  '[--artifacts DIR] [--report FILE] [--keep-going] CORPUS_DIR_OR_FILE...');
    process.exit(2);
  }
  const {makeRng, mutate, prepareSeed} = await import('./glb_mutate.mjs');
  const files = opts.inputs.flatMap((p) => (fs.statSync(p).isDirectory()
    ? fs.readdirSync(p).sort().map((f) => path.join(p, f)).filter((f) => fs.statSync(f).isFile()) : [p]));
  if (opts.randomSeed) console.log(`glb_fuzz: seed ${opts.seed} (random)`);
  const runner = new Runner(1000 * opts.timeout);
  await runner.start();
  const started = performance.now();
  const forms = new Map(), findings = new Map();  // message form -> count; finding's form -> where
  const checks = allSites(), reached = new Map();  // file:line -> count
  let loaded = 0, rejected = 0, inputs = 0, mutations = 0;

  const finish = async () => {
    await runner.stop();
    const seconds = (performance.now() - started) / 1000;
    if (opts.report)
      fs.writeFileSync(opts.report, JSON.stringify({inputs, mutations, loaded, rejected, seconds, seed: opts.seed,
        findings: Object.fromEntries(findings),
        checksReached: Object.fromEntries([...reached].sort((a, b) => b[1] - a[1]).map(([k, n]) => [k, {n, line: checks.get(k)}])),
        checksNotReached: Object.fromEntries([...checks].filter(([k]) => !reached.has(k))),
        forms: Object.fromEntries([...forms].sort((a, b) => b[1] - a[1]))}, null, 1));
    const known = [...reached.keys()].filter((k) => checks.has(k)).length;
    console.log(`glb_fuzz: ${inputs} inputs (${inputs - mutations} from the corpus, ${mutations} mutated, seed ${opts.seed}) ` +
      `in ${seconds.toFixed(1)} s (${Math.round(inputs / Math.max(seconds, 1e-3))}/s): ${loaded} loaded, ${rejected} refused ` +
      `by ${known} of the loader's ${checks.size} checks, ${findings.size ? `${findings.size} finding(s): ${[...findings.values()].join(' ')}` : 'nothing found'}`);
    process.exit(findings.size ? 1 : 0);
  };
  // A finding: the input written to the artifacts (a mutation; a corpus file is named as it is).
  // Without --keep-going the run ends at the first; with it, the first input of each form of reason is kept.
  const found = async (outcome, bytes, what) => {
    const form = messageForm(outcome.reason);
    if (!findings.has(form)) {
      let where = what;
      if (bytes) {
        fs.mkdirSync(opts.artifacts, {recursive: true});
        where = path.join(opts.artifacts, `${outcome.verdict === 'timeout' || outcome.verdict === 'oom' ? outcome.verdict : 'crash'}-` +
                                          crypto.createHash('sha1').update(bytes).digest('hex'));
        fs.writeFileSync(where, bytes);
      }
      findings.set(form, where);
      console.log(`glb_fuzz: FINDING in ${what}: ${outcome.reason}`);
      if (outcome.stack) console.log(outcome.stack);
      console.log(`glb_fuzz: the input${bytes ? ' (written to the artifacts)' : ''}: ${where}; ` +
                  `reproduce with: node ${path.relative(process.cwd(), fileURLToPath(import.meta.url))} ${where}`);
    }
    if (!opts.keepGoing) await finish();
  };
  // Counts a refusal; whether it is the first by its check.
  const countRefusal = ({message, site}) => {
    const form = messageForm(message), fresh = !reached.has(site);
    forms.set(form, (forms.get(form) || 0) + 1);
    reached.set(site, (reached.get(site) || 0) + 1);
    return fresh;
  };

  // The corpus as it is; the seeds that load (and that the mutator can read) are the first bases.
  const bases = [];
  for (const file of files) {
    const bytes = fs.readFileSync(file);
    const outcome = await runner.run(bytes);
    ++inputs;
    if (opts.replayOnly) console.log(`${file}: ${outcome.verdict}${outcome.message ? `: ${outcome.message}` : ''}${outcome.reason ? `: ${outcome.reason}` : ''}`);
    if (outcome.verdict === 'loaded') ++loaded;
    else if (outcome.verdict === 'rejected') ++rejected, countRefusal(outcome);
    else await found(outcome, null, file);
    if (kReproducer.test(path.basename(file)) || opts.replayOnly) continue;
    if (outcome.verdict === 'rejected') await found({reason: `a seed that does not load (${outcome.message})`}, null, file);
    if (outcome.verdict === 'loaded') bases.push(await prepareSeed(path.basename(file), bytes));
  }
  if (opts.replayOnly) await finish();
  if (!bases.length) {
    await found({reason: 'no seed in the corpus loads'}, null, opts.inputs.join(' '));
    await finish();
  }

  // Mutations until the time or the count is up.
  const rng = makeRng(opts.seed), kMaxBases = 256;
  while (mutations < opts.runs && (performance.now() - started) / 1000 < opts.seconds) {
    const base = bases[rng.below(bases.length)];
    let bytes;
    try {
      bytes = mutate(base, rng);
    } catch (e) {  // a bug of the harness, not of the loader
      console.error(`glb_fuzz: the mutator failed on mutation ${mutations + 1} of ${base.name} (seed ${opts.seed}): ${e.stack}`);
      await runner.stop();
      process.exit(2);
    }
    const outcome = await runner.run(bytes);
    ++inputs;
    ++mutations;
    let fresh = false;
    if (outcome.verdict === 'loaded') {
      ++loaded;
      fresh = rng.chance(0.05);
    } else if (outcome.verdict === 'rejected') {
      ++rejected;
      fresh = countRefusal(outcome);
    } else {
      await found(outcome, bytes, `a mutation of ${base.name}`);
    }
    // Some inputs that load, and the first refused by each check, are mutated further (if readable).
    if (fresh && bases.length < kMaxBases) {
      try {
        bases.push(await prepareSeed(`${base.name}+${mutations}`, bytes));
      } catch {
        // not a GLB the mutator can take apart
      }
    }
  }
  await finish();
}

if (isMainThread) await main();
else await workerMain();
