// The export passes the Khronos glTF-Validator (npm gltf-validator, pinned) with zero errors;
// its warnings and infos are printed (and written to OUT/report.json).
//
//   node gltf_validator.mjs --export DIR [--out DIR]

import fs from 'node:fs';
import path from 'node:path';
import {packages, parseArgs, run} from './lib.mjs';

run(async () => {
  const args = parseArgs();
  const file = path.join(args.export, 'scene.glb');
  const validator = packages().require('gltf-validator');
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: 'scene.glb', maxIssues: 1000, format: 'glb',
    externalResourceFunction: (uri) => Promise.reject(new Error(`${uri}: the GLB should need no external resource`)),
  });
  if (typeof args.out === 'string') {
    fs.mkdirSync(args.out, {recursive: true});
    fs.writeFileSync(path.join(args.out, 'report.json'), JSON.stringify(report, null, 2));
  }
  const {numErrors, numWarnings, numInfos, numHints, messages} = report.issues;
  const severity = ['error', 'warning', 'info', 'hint'];
  const counts = new Map();
  for (const m of messages) {
    const key = `${severity[m.severity]} ${m.code}: ${m.message}`;
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  for (const [key, n] of counts) console.log(`  ${key}${n > 1 ? ` (${n} times)` : ''}`);
  console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints ` +
              `(glTF-Validator ${report.validatorVersion}); extensions used: ${(report.info && report.info.extensionsUsed || []).join(', ')}`);
  if (numErrors !== 0) throw new Error(`${numErrors} glTF-Validator error(s)`);
  console.log('1 passed, 0 failed');
});
