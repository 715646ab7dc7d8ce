// The npm package (runtime/web/package.json) against what it promises: the project's version
// (CMakeLists.txt project(VERSION), passed as --version), every file the standalone player loads
// (runtime/web/FILES) and the three.js plugin in it and nothing of the tests, exports that lead
// to packaged files, three.js as its only (peer) dependency, imported by nothing but the plugin,
// no build step; and the test dependencies in a private manifest of their own with its lockfile.
//
//   node package_check.mjs --version X.Y.Z

import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {parseArgs, run} from './lib.mjs';

const root = path.join(path.dirname(fileURLToPath(import.meta.url)), '..');
const read = (file) => JSON.parse(fs.readFileSync(path.join(root, file), 'utf8'));

run(async () => {
  const args = parseArgs();
  const pkg = read('package.json'), tests = read('tests/package.json'), lock = read('tests/package-lock.json');
  const playerFiles = fs.readFileSync(path.join(root, 'FILES'), 'utf8').split('\n').map((l) => l.trim()).filter((l) => l && !l.startsWith('#'));
  const packed = new Set(pkg.files);
  // Bare module specifiers imported by a packaged file (relative ones are its own files).
  const bareImports = (file) => [...fs.readFileSync(path.join(root, file), 'utf8').matchAll(/^\s*import\s[^'"]*['"]([^'"]+)['"]/gm)]
    .map((m) => m[1]).filter((s) => !s.startsWith('./') && !s.startsWith('../'));
  const jsFiles = pkg.files.filter((f) => f.endsWith('.js'));
  const checks = [
    [`version ${pkg.version} is the project's ${args.version}`, pkg.version === args.version],
    ['named machtex-web, an ES module package, publishable (not private)', pkg.name === 'machtex-web' && pkg.type === 'module' && !pkg.private],
    ['no dependencies but three.js, a peer', !pkg.dependencies && !pkg.devDependencies && !pkg.optionalDependencies &&
      JSON.stringify(Object.keys(pkg.peerDependencies || {})) === '["three"]'],
    ['no build step (no scripts)', !pkg.scripts],
    ['every file it lists exists', pkg.files.every((f) => fs.existsSync(path.join(root, f)))],
    [`the standalone player's files (FILES: ${playerFiles.length}) are in it`, playerFiles.every((f) => packed.has(f))],
    ['the three.js plugin is in it, the tests and the benchmark are not',
      packed.has('three/MachtexViewDependent.js') && pkg.files.every((f) => !f.startsWith('tests') && !f.endsWith('.mjs'))],
    ['its exports lead to packaged files (the plugin, the player, the blend modules)',
      Object.values(pkg.exports).every((f) => f === './package.json' || packed.has(f.slice(2))) &&
      pkg.exports['./three'] === './three/MachtexViewDependent.js' && pkg.exports['./player'] === './player.js' &&
      pkg.exports['./blend'] === './blend.js'],
    ['three.js is imported by the plugin only, and nothing else is imported from outside the package',
      jsFiles.every((f) => bareImports(f).every((s) => s === 'three' && f.startsWith('three/')))],
    ['the test dependencies are a private manifest with its lockfile',
      tests.private === true && lock.name === tests.name && lock.lockfileVersion >= 2 &&
      JSON.stringify(lock.packages[''].devDependencies) === JSON.stringify(tests.devDependencies)],
  ];
  let failed = 0;
  for (const [what, ok] of checks) {
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
    if (!ok) ++failed;
  }
  console.log(`${checks.length - failed} passed, ${failed} failed`);
  if (failed) process.exit(1);
});
