// Packaging: `npm pack`, install the tarball into a fresh empty project (offline: the package
// has no dependencies), use it from a plain Node ESM script, and type-check a TypeScript file
// with `tsc --strict` against the shipped declarations.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, writeFileSync, readdirSync, existsSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { ROOT, lib } from './helpers.mjs';

const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';
const tsc = join(ROOT, 'node_modules', 'typescript', 'bin', 'tsc');

test('npm pack → npm install into an empty project → ESM script and tsc --strict', { timeout: 240000 }, () => {
  const work = mkdtempSync(join(tmpdir(), 'imu-selfcal-pack-'));
  const packOut = execFileSync(npm, ['pack', '--json', '--pack-destination', work], { cwd: ROOT, encoding: 'utf8' });
  const info = JSON.parse(packOut)[0];
  const files = info.files.map((f) => f.path);
  for (const f of ['js/index.js', 'js/index.d.ts', 'js/wasm.d.ts', 'js/worker.js', 'js/sensors.js', 'bin/imu-selfcal.mjs', 'pkg/imu_selfcal.js', 'pkg/imu_selfcal_bg.wasm', 'package.json']) {
    assert.ok(files.includes(f), `${f} is in the tarball (${files.join(', ')})`);
  }
  // The documents the README links to, and the licence texts ("MIT OR Apache-2.0").
  for (const f of ['README.md', 'docs/DESIGN.md', 'src/import/README.md', 'LICENSE-MIT', 'LICENSE-APACHE']) {
    assert.ok(files.includes(f), `${f} is in the tarball (${files.join(', ')})`);
  }
  const readmeText = readFileSync(join(ROOT, 'README.md'), 'utf8');
  for (const [, link] of readmeText.matchAll(/\]\(((?!https?:|#)[^)#\s]+)[^)]*\)/g)) {
    assert.ok(files.includes(link), `the README links to ${link}, which the tarball must hold`);
  }
  assert.ok(!files.some((f) => (f.startsWith('src/') && !f.endsWith('.md')) || f.startsWith('tests/') || f.startsWith('target/')), 'no sources or tests shipped');
  assert.equal(JSON.parse(readFileSync(join(ROOT, 'package.json'), 'utf8')).license, 'MIT OR Apache-2.0');
  const mit = readFileSync(join(ROOT, 'LICENSE-MIT'), 'utf8');
  assert.match(mit, /^MIT License\n\nCopyright \(c\) 2026 the imu-selfcal authors\n/);
  assert.match(mit, /Permission is hereby granted, free of charge,[\s\S]*IN NO EVENT SHALL THE\nAUTHORS OR COPYRIGHT HOLDERS BE LIABLE/);
  const apache = readFileSync(join(ROOT, 'LICENSE-APACHE'), 'utf8');
  assert.match(apache, /^\s+Apache License\n\s+Version 2\.0, January 2004\n/);
  assert.match(apache, /9\. Accepting Warranty or Additional Liability\.[\s\S]*END OF TERMS AND CONDITIONS\s*$/);
  const tgz = readdirSync(work).find((f) => /^imu-selfcal-.*\.tgz$/.test(f));
  assert.ok(tgz);

  const app = join(work, 'app');
  execFileSync('mkdir', ['-p', app]);
  writeFileSync(join(app, 'package.json'), JSON.stringify({ name: 'app', version: '1.0.0', private: true, type: 'module' }));
  execFileSync(npm, ['install', '--offline', '--no-audit', '--no-fund', '--loglevel=error', join(work, tgz)], { cwd: app, encoding: 'utf8' });
  assert.ok(existsSync(join(app, 'node_modules', 'imu-selfcal', 'pkg', 'imu_selfcal_bg.wasm')));

  writeFileSync(
    join(app, 'main.mjs'),
    `import { init, simulate, calibrate, exports, Recording } from 'imu-selfcal';
await init();
const sim = simulate('phone_check', { seed: 3, duration: 4 });
const res = calibrate(sim.recording, { max_iterations: 8 });
const csv = exports.toCalibratedCsv(res);
console.log(JSON.stringify({ n: sim.recording.length, params: res.parameters.length, rows: csv.trim().split('\\n').length - 1, term: res.summary.termination, isRec: res.corrected instanceof Recording }));
`,
  );
  const run = spawnSync(process.execPath, ['main.mjs'], { cwd: app, encoding: 'utf8' });
  assert.equal(run.status, 0, run.stderr);
  const out = JSON.parse(run.stdout);
  assert.equal(out.params, 42);
  assert.equal(out.rows, out.n);
  assert.ok(out.isRec);

  // The README's Node example, as it is written there, on a CSV of a simulated recording.
  const readme = readFileSync(join(ROOT, 'README.md'), 'utf8');
  const section = readme.slice(readme.indexOf('## Using the package (npm)'));
  const snippet = /```js\n([\s\S]*?)```/.exec(section);
  assert.ok(snippet && snippet[1].includes("from 'imu-selfcal'"), 'the README has a Node example');
  writeFileSync(join(app, 'recording.csv'), lib.simulate('torso_walk', { seed: 5, duration: 12 }).recording.toCsv());
  writeFileSync(join(app, 'readme.mjs'), snippet[1]);
  const ex = spawnSync(process.execPath, ['readme.mjs'], { cwd: app, encoding: 'utf8', timeout: 120000 });
  assert.equal(ex.status, 0, `README example:\n${ex.stderr}`);
  assert.match(ex.stdout, /^converged|^max iterations/m, ex.stdout.slice(0, 300));
  assert.equal((ex.stdout.match(/^(b_a|s_a|n_a|b_g|s_g|n_g|G_g|r_g|D_m|o_m)\.\w+ -?\d.* ± \d/gm) || []).length, 42, 'one line per parameter');
  assert.match(ex.stdout, /^end position \[.*\] heading (absolute|local|relative)$/m);
  assert.match(ex.stdout, /^solve \d\.\d\d$/m, 'worker progress');
  assert.match(ex.stdout, /^worker: /m);

  // The installed bin works too.
  const bin = spawnSync(process.execPath, [join(app, 'node_modules', '.bin', 'imu-selfcal'), 'simulate', 'wrist_walk', '--duration', '2', '--out', join(app, 'w.csv')], { encoding: 'utf8' });
  assert.equal(bin.status, 0, bin.stderr);

  writeFileSync(
    join(app, 'main.ts'),
    `import {
  init, simulate, calibrate, apply, importFiles, evaluate, exports, Recording, isImuSelfcalError,
  calibrateInWorker, toCalibratedCsv, toTrajectoryCsv, toGeoJson, toCalibrationJson,
  type CalibrationOptions, type CalibrationResult, type Progress, type Metrics, type ParameterReport,
  type WorkerCalibrationResult, type Warning, type WarningCode, type ParameterName,
} from 'imu-selfcal';
import { recordSensors } from 'imu-selfcal/sensors';

await init();
const options: CalibrationOptions = { gravity: 9.81, rest: { min_duration_s: 0.5 }, prior_sigma: { G_g: 0.001 }, estimate: { D_m: false }, loop_closures: [{ t_a: 1, t_b: 3 }] };
const sim = simulate('torso_walk', { seed: 1, duration: 2, withMag: true });
const onProgress = (p: Progress): boolean => p.fraction <= 1;
const res: CalibrationResult = calibrate(sim.recording, options, onProgress);
const first: ParameterReport | undefined = res.parameters[0];
const sigma: number = first ? first.sigma : 0;
const q: Float64Array = res.trajectory.q;
const rest: Uint8Array = res.trajectory.rest;
const rec: Recording = apply(res.calibrationJson, Recording.fromArrays({ t: [0, 0.01], acc: [0, 0, 9.8, 0, 0, 9.8], gyr: { x: [0, 0], y: [0, 0], z: [0, 0] } }, { time: 's', gyr: 'rad/s' }));
const m: Metrics = evaluate(rec, sim.refCsv, { truth: sim.truth });
const o: number | null = m.orientation_rmse_deg;
const imported = importFiles([{ name: 'a.csv', bytes: new Uint8Array(0) }], { format: 'generic_csv', mapping: { t: 0, gyr_unit: 'dps' } });
const geo: string = exports.toGeoJson(res, { lat_deg: 1, lon_deg: 2, heading_deg: 0 });
try { Recording.fromDeviceMotion([{ timeStamp: 1, accelerationIncludingGravity: { x: 0, y: 0, z: 9.8 }, rotationRate: { alpha: 0, beta: 0, gamma: null } }]); }
catch (e) { if (isImuSelfcalError(e)) { const code: string = e.code; void code; } }
void recordSensors({ frequency: 60, preferDeviceMotion: true });
// The data's own types, not string / unknown: a stage, a block name, the model's parameters.
const stage: 'detect' | 'solve' | 'glrt' | 'navigate' | 'done' = ({} as Progress).stage;
const block: 'b_a' | 's_a' | 'n_a' | 'b_g' | 's_g' | 'n_g' | 'G_g' | 'r_g' | 'D_m' | 'o_m' = res.parameters[0]!.block;
const x0: number | undefined = res.calibration.model.x[0];
void [stage, block, x0];
void [sigma, q, rest, o, imported.format, geo];
// The worker's result (its corrected signals are plain data) goes to the exporters too.
const w: WorkerCalibrationResult = await calibrateInWorker(sim.recording, { max_iterations: 2 });
const exported: string[] = [toCalibratedCsv(w), toTrajectoryCsv(w), toGeoJson(w), toCalibrationJson(w), toCalibratedCsv(w.corrected), exports.toGeoJson(w)];
const m2: Metrics = evaluate(w.corrected, sim.refCsv, { trajectory: w.trajectory });
// Literal types: a warning code, a termination, a parameter name narrow as they should.
const codes: WarningCode[] = res.summary.warnings.map((x: Warning) => x.code);
if (res.summary.termination === 'converged (cost)' || res.summary.termination === 'max iterations') void codes;
const pname: ParameterName = res.parameters[0]!.name;
const unit: 'm/s^2' | '1' | 'rad' | 'rad/s' | 'rad/s per m/s^2' | 'uT' = res.parameters[0]!.unit;
const zupts: number | undefined = res.summary.factor_counts.zupt;
void [exported, m2, pname, unit, zupts];
`,
  );
  // imu-selfcal/wasm, the README's esbuild snippet, under both module resolutions.
  writeFileSync(
    join(app, 'wasm.ts'),
    `import wasmUrl from 'imu-selfcal/wasm';
import { init } from 'imu-selfcal';
const url: string = wasmUrl;
await init(url);
`,
  );
  // Every option field there is at runtime, typed by the declarations: the literal is what
  // defaultOptions() returns (plus an earth field and a loop closure, null/empty by default),
  // so a field the library has but index.d.ts lacks is an excess-property error (TS2353), and
  // one the declarations require but the library does not return is a TS2741.
  const every = { ...lib.defaultOptions(), earth_field: { magnitude_ut: 49.5, inclination_deg: 67, magnitude_tolerance: 0.2, inclination_tolerance_deg: 2 }, loop_closures: [{ t_a: 1, t_b: 3, sigma_m: 0.2 }] };
  assert.deepEqual(lib.validateOptions(every), every, 'the literal is a complete, valid options object');
  assert.ok('instability' in every && 'prior_sigma' in every);
  const literal = JSON.stringify(every, null, 2);
  writeFileSync(
    join(app, 'options.ts'),
    `import { defaultOptions, validateOptions, importFiles, inspectCsv, type CalibrationOptions, type FullCalibrationOptions, type InstabilityOptions } from 'imu-selfcal';
const every: CalibrationOptions = ${literal};
// the column chooser's flow as documented: the detected mapping (nulls for what was not found) is a mapping
const file = { name: 'x.csv', bytes: 'a;b\\n1;2\\n' };
const chosen = importFiles([file], { format: 'generic_csv', mapping: { ...inspectCsv(file).detected, acc_x: 1, mag_unit: 'mT' } });
void chosen;
const full: FullCalibrationOptions = ${literal};
const d: FullCalibrationOptions = defaultOptions();
const g: number = d.instability.gyr_bias + d.prior_sigma.o_m + validateOptions(every).instability.acc_bias;
const inst: InstabilityOptions = { gyr_bias: 1e-4 };
const partial: CalibrationOptions = { instability: inst, prior_sigma: { b_a: 0.1 }, prior: null, earth_field: null };
void [every, full, g, partial];
`,
  );
  // A deliberately wrong use must be rejected by the same declarations.
  writeFileSync(
    join(app, 'wrong.ts'),
    [
      `import { calibrate, simulate, type Warning } from 'imu-selfcal';`,
      `const s = simulate('torso_walk', { seed: 'one' });`,
      `calibrate(s.recording, { gravity: '9.8' });`,
      `calibrate(s.recording, { instability: { gyr_bias: 1e-4, drift: 1 } });`,
      `calibrate(s.recording, null, (p) => p.stage === 'solving');`,
      `const code: Warning['code'] = 'NOPE';`,
      `if (calibrate(s.recording).summary.termination === 'converged') void code;`,
      `const name: 'b_g.x' = calibrate(s.recording).parameters[0]!.name;`,
      `simulate('torso-walk');`,
      '',
    ].join('\n'),
  );
  // lib es2022 only: the declarations need neither DOM nor Node types.
  const base = ['--strict', '--noEmit', '--module', 'nodenext', '--moduleResolution', 'nodenext', '--target', 'es2022', '--lib', 'es2022', '--skipLibCheck', 'false'];
  const ok = spawnSync(process.execPath, [tsc, ...base, 'main.ts'], { cwd: app, encoding: 'utf8' });
  assert.equal(ok.status, 0, `tsc --strict main.ts:\n${ok.stdout}${ok.stderr}`);
  const opt = spawnSync(process.execPath, [tsc, ...base, '--exactOptionalPropertyTypes', 'options.ts'], { cwd: app, encoding: 'utf8' });
  assert.equal(opt.status, 0, `tsc --strict --exactOptionalPropertyTypes options.ts (every option field):\n${opt.stdout}${opt.stderr}`);
  const wasmNode = spawnSync(process.execPath, [tsc, ...base, 'wasm.ts'], { cwd: app, encoding: 'utf8' });
  assert.equal(wasmNode.status, 0, `tsc (nodenext) wasm.ts:\n${wasmNode.stdout}${wasmNode.stderr}`);
  const bundler = ['--strict', '--noEmit', '--module', 'esnext', '--moduleResolution', 'bundler', '--target', 'es2022', '--lib', 'es2022', '--skipLibCheck', 'false'];
  const wasmBundler = spawnSync(process.execPath, [tsc, ...bundler, 'wasm.ts', 'main.ts'], { cwd: app, encoding: 'utf8' });
  assert.equal(wasmBundler.status, 0, `tsc (moduleResolution bundler) wasm.ts main.ts:\n${wasmBundler.stdout}${wasmBundler.stderr}`);
  const bad = spawnSync(process.execPath, [tsc, ...base, 'wrong.ts'], { cwd: app, encoding: 'utf8' });
  assert.notEqual(bad.status, 0, 'tsc must reject wrong option types');
  assert.match(bad.stdout, /wrong\.ts\(2,\d+\): error TS2322/, 'seed must be a number');
  assert.match(bad.stdout, /wrong\.ts\(3,\d+\): error TS2322/, 'gravity must be a number');
  assert.match(bad.stdout, /wrong\.ts\(4,\d+\): error TS2353/, 'an unknown instability field is an excess property');
  assert.match(bad.stdout, /wrong\.ts\(5,\d+\): error TS2367/, 'a stage that does not exist cannot be compared with');
  assert.match(bad.stdout, /wrong\.ts\(6,\d+\): error TS2322/, 'a warning code that does not exist');
  assert.match(bad.stdout, /wrong\.ts\(7,\d+\): error TS2367/, 'a termination that does not exist cannot be compared with');
  assert.match(bad.stdout, /wrong\.ts\(8,\d+\): error TS2322/, 'a parameter name is one of the 42');
  assert.match(bad.stdout, /wrong\.ts\(9,\d+\): error TS2345/, 'a scenario that does not exist');
});
