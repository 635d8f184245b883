#!/usr/bin/env node
// Build the web page's generated assets into www/gen/ (gitignored): the wasm package (pkg/),
// the JS façade (js/), and the two npm dependencies the page draws with (three.js, uPlot).
// Nothing is fetched at run time from anywhere but the page's own origin.
//
//   node scripts/build-www.mjs        (after scripts/build.sh has built pkg/)
//
// Bare module specifiers (`from 'three'`) are rewritten to relative paths here, so that the
// page needs no import map (an inline script the Content-Security-Policy would have to hash).
// It also writes gen/manifest.json: every file of the page with a content hash, which the
// service worker caches for offline use.

import { mkdirSync, rmSync, readFileSync, writeFileSync, existsSync, readdirSync, statSync } from 'node:fs';
import { createHash } from 'node:crypto';
import { dirname, join, relative } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('..', import.meta.url));
const www = join(root, 'www');
const gen = join(www, 'gen');

function need(p) {
  if (!existsSync(p)) {
    console.error(`build-www: ${relative(root, p)} is missing (run scripts/build.sh and npm ci first)`);
    process.exit(1);
  }
  return p;
}

function copy(from, to, transform) {
  const src = need(join(root, from));
  const dst = join(gen, to);
  mkdirSync(dirname(dst), { recursive: true });
  let data = readFileSync(src);
  if (transform) data = Buffer.from(transform(data.toString('utf8')), 'utf8');
  writeFileSync(dst, data);
}

rmSync(gen, { recursive: true, force: true });

// The package, laid out as in the repository (js/index.js imports ../pkg/imu_selfcal.js and the
// worker loads ./worker.js beside it).
for (const f of ['imu_selfcal.js', 'imu_selfcal_bg.wasm']) copy(`pkg/${f}`, `pkg/${f}`);
for (const f of ['index.js', 'errors.js', 'worker.js', 'worker-client.js', 'sensors.js']) copy(`js/${f}`, `js/${f}`);

// three.js (core + OrbitControls); OrbitControls imports the bare 'three'.
copy('node_modules/three/build/three.module.js', 'vendor/three/three.module.js');
copy('node_modules/three/build/three.core.js', 'vendor/three/three.core.js');
copy('node_modules/three/examples/jsm/controls/OrbitControls.js', 'vendor/three/OrbitControls.js', (s) => {
  const out = s.replace(/from\s+(['"])three\1/g, "from './three.module.js'");
  if (/from\s+['"]three['"]/.test(out) || out === s) {
    console.error('build-www: could not rewrite the three import of OrbitControls.js');
    process.exit(1);
  }
  return out;
});
copy('node_modules/three/LICENSE', 'vendor/three/LICENSE');

// uPlot (ES module + stylesheet).
copy('node_modules/uplot/dist/uPlot.esm.js', 'vendor/uplot/uPlot.esm.js');
copy('node_modules/uplot/dist/uPlot.min.css', 'vendor/uplot/uPlot.min.css');
copy('node_modules/uplot/LICENSE', 'vendor/uplot/LICENSE');

// The manifest: every file the page may load (sources and generated), with a hash that changes
// whenever any of them does (the service worker's cache name).
function walk(dir) {
  const out = [];
  for (const n of readdirSync(dir).sort()) {
    if (n.startsWith('.')) continue;
    const p = join(dir, n);
    if (statSync(p).isDirectory()) out.push(...walk(p));
    else out.push(p);
  }
  return out;
}
const files = walk(www).filter((p) => !p.endsWith('manifest.json') && !p.endsWith('LICENSE') && !p.endsWith('.md'));
const h = createHash('sha256');
for (const p of files) {
  h.update(relative(www, p));
  h.update(readFileSync(p));
}
const manifest = { version: h.digest('hex').slice(0, 16), files: ['./', ...files.map((p) => relative(www, p).split('\\').join('/'))] };
writeFileSync(join(gen, 'manifest.json'), JSON.stringify(manifest, null, 1) + '\n');
console.error(`build-www: www/gen/ ready (${files.length} files, version ${manifest.version})`);
