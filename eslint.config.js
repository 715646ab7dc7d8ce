// ESLint over the project's JavaScript: the browser player and the three.js plugin
// (runtime/web/, browser ES modules), its tests and benchmark (*.mjs, Node), the three.js
// example (examples/three/) and the GLB loader's fuzz harness (tests/fuzz/js/). CTest runs it as
// web_lint (label web), which fails on any finding:
//   runtime/web/tests/node_modules/.bin/eslint --max-warnings 0 runtime/web examples/three tests/fuzz/js eslint.config.js
// ESLint and its two packages are pinned in runtime/web/tests/package-lock.json (the published
// package, runtime/web/package.json, has no dependencies) and found where lib.mjs finds the other
// test packages: $MACHTEX_WEB_NODE (the build tree's `npm ci`), else runtime/web/tests.
// The inline scripts of the HTML pages are not linted (that needs a plugin).

import {packages} from './runtime/web/tests/lib.mjs';

const {require} = packages();
const js = require('@eslint/js');
const globals = require('globals');

export default [
  {ignores: ['build*/', 'demo-out*/', 'out*/', 'python/build/', '**/node_modules/']},
  js.configs.recommended,
  {
    languageOptions: {ecmaVersion: 2024, sourceType: 'module'},
    linterOptions: {reportUnusedDisableDirectives: 'error'},
    rules: {
      // Beyond the recommended set, the rules that catch bugs rather than style:
      // a coercing comparison (`x == null`, for null or undefined, is allowed), '${x}' in a plain
      // string, x === x, a loop whose condition nothing in it changes, a loop that can only run
      // once, a map() callback that forgets to return,
      // a const or class used before its declaration (the temporal dead zone), the same module
      // imported twice, and unused variables (except the siblings of a ...rest that leaves keys out).
      'eqeqeq': ['error', 'always', {null: 'ignore'}],
      'no-template-curly-in-string': 'error',
      'no-self-compare': 'error',
      'no-unmodified-loop-condition': 'error',
      'no-unreachable-loop': 'error',
      'array-callback-return': 'error',
      'no-use-before-define': ['error', {functions: false, classes: false, variables: false}],
      'no-duplicate-imports': 'error',
      'no-unused-vars': ['error', {args: 'after-used', caughtErrors: 'all', ignoreRestSiblings: true}],
    },
  },
  // The player, its modules and the plugin run in the browser.
  {files: ['runtime/web/**/*.js', 'examples/three/**/*.js'], languageOptions: {globals: globals.browser}},
  // Tests, the benchmark, the harness and this file run in Node.
  {files: ['**/*.mjs', 'eslint.config.js'], languageOptions: {globals: globals.node}},
  // The browser tests and the benchmark also hand functions to puppeteer (page.evaluate,
  // waitForFunction, evaluateOnNewDocument) that run in Chromium: these are the page's names
  // they use. Listed one by one, so that any other browser name in Node code is still an error.
  {
    files: ['runtime/web/tests/*.mjs', 'runtime/web/bench.mjs'],
    languageOptions: {
      globals: Object.fromEntries(['window', 'document', 'getComputedStyle', 'ImageData', 'WebGL2RenderingContext', 'MutationObserver']
        .map((name) => [name, 'readonly'])),
    },
  },
];
