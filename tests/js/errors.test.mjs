// Bad inputs: each must give an Error with the expected stable code and a message that
// names the problem (and the sample/line where there is one). Never a crash.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { lib, shortSim, expectCode } from './helpers.mjs';

function still(n = 200) {
  const t = Float64Array.from({ length: n }, (_, i) => i * 0.01);
  const acc = new Float64Array(3 * n);
  const gyr = new Float64Array(3 * n);
  const mag = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    acc[3 * i + 2] = 9.81 + 0.01 * Math.sin(i);
    gyr[3 * i] = 0.002 * Math.cos(i);
    mag.set([20 + Math.sin(i), 1, -40], 3 * i);
  }
  return { t, acc, gyr, mag };
}
const csv = (rows) => rows.join('\n') + '\n';
const HEAD = 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps';
const row = (t) => `${t},0,0,9.81,0.001,0,0`;

const cases = [
  ['NaN in the accelerometer', 'NON_FINITE', () => {
    const d = still();
    d.acc[3 * 57 + 2] = NaN;
    const e = lib.Recording.fromArrays(d);
  }, (e) => e.sample === 57 && /acc\.z/.test(e.message)],
  ['Infinity in the time base', 'NON_FINITE', () => {
    const d = still();
    d.t[5] = Infinity;
    lib.Recording.fromArrays(d);
  }, (e) => e.sample === 5],
  ['mismatched lengths', 'LENGTH_MISMATCH', () => {
    const d = still();
    d.gyr = d.gyr.subarray(0, 3 * 150);
    lib.Recording.fromArrays(d);
  }, (e) => /gyr/.test(e.message)],
  ['per-axis arrays of different lengths', 'LENGTH_MISMATCH', () => {
    const d = still();
    lib.Recording.fromArrays({ ...d, acc: { x: new Float64Array(200), y: new Float64Array(200), z: new Float64Array(199) } });
  }],
  ['empty arrays', 'TOO_FEW_SAMPLES', () => lib.Recording.fromArrays({ t: [], acc: [], gyr: [] })],
  ['one sample', 'TOO_FEW_SAMPLES', () => lib.Recording.fromArrays({ t: [0], acc: [0, 0, 9.81], gyr: [0, 0, 0] })],
  ['non-monotonic time', 'NON_MONOTONIC_TIME', () => {
    const d = still();
    d.t[100] = d.t[98];
    lib.Recording.fromArrays(d);
  }, (e) => e.sample === 100],
  ['timestamps in ms declared as s (0.01 Hz)', 'BAD_SAMPLING', () => {
    const d = still();
    lib.Recording.fromArrays({ ...d, t: d.t.map((x) => x * 1000) });
  }],
  ['deg/s passed as rad/s', 'IMPLAUSIBLE_UNITS', () => {
    const d = still();
    for (let i = 0; i < 200; i++) d.gyr[3 * i + 2] = 200 * Math.sin(i / 10); // deg/s numbers
    lib.Recording.fromArrays(d);
  }, (e) => /deg\/s/.test(e.message)],
  ['accelerometer in g passed as m/s^2', 'IMPLAUSIBLE_UNITS', () => {
    const d = still();
    lib.Recording.fromArrays({ ...d, acc: d.acc.map((x) => x / 9.81) });
  }, (e) => /in g/.test(e.message)],
  ['magnetometer in Gauss passed as µT', 'IMPLAUSIBLE_UNITS', () => {
    const d = still();
    lib.Recording.fromArrays({ ...d, mag: d.mag.map((x) => x / 100) });
  }, (e) => /Gauss/.test(e.message)],
  ['unknown format name', 'INVALID_OPTIONS', () => lib.importFiles([{ name: 'a.csv', bytes: csv([HEAD, row(0), row(0.01)]) }], { format: 'excel' })],
  ['garbage bytes', 'UNKNOWN_FORMAT', () => lib.importFiles([{ name: 'blob.bin', bytes: new Uint8Array([0, 255, 3, 7, 0, 0, 129, 4, 200, 17]) }])],
  ['missing gyroscope column', 'MISSING_COLUMN', () => lib.importFiles([{ name: 'nogyr.csv', bytes: csv(['t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2', '0,0,0,9.81', '0.01,0,0,9.81', '0.02,0,0,9.81']) }]), (e) => /gyr/i.test(e.message)],
  ['a text cell in a numeric column', 'PARSE', () => {
    const rows = [HEAD];
    for (let i = 0; i < 50; i++) rows.push(row(i * 0.01));
    rows[31] = '0.30,0,abc,9.81,0,0,0';
    lib.importFiles([{ name: 'bad.csv', bytes: csv(rows) }]);
  }, (e) => e.line === 32 && e.file === 'bad.csv'],
  ['empty file', 'UNKNOWN_FORMAT|TOO_FEW_SAMPLES|PARSE', () => lib.importFiles([{ name: 'empty.csv', bytes: '' }])],
  ['no files at all', 'TOO_FEW_SAMPLES|INVALID_OPTIONS|UNKNOWN_FORMAT|IO', () => lib.importFiles([])],
  ['bad options: gravity out of range', 'INVALID_OPTIONS', () => lib.calibrate(lib.Recording.fromArrays(still()), { gravity: 98.1 }), (e) => /gravity/.test(e.message)],
  ['bad options: wrong type', 'INVALID_OPTIONS', () => lib.validateOptions({ max_iterations: 'lots' }), (e) => /max_iterations|invalid type/.test(e.message)],
  ['bad options: loop closure backwards', 'INVALID_OPTIONS', () => lib.validateOptions({ loop_closures: [{ t_a: 5, t_b: 1 }] }), (e) => /loop_closures\[0\]/.test(e.message)],
  ['invalid calibration JSON', 'INVALID_CALIBRATION', () => lib.apply('{"version": 1, "model": ', shortSim().recording), (e) => e.line === 1],
  ['calibration JSON of another version', 'INVALID_CALIBRATION', () => {
    const res = JSON.parse(lib.calibrate(shortSim().recording, { max_iterations: 2 }).calibrationJson);
    res.version = 99;
    lib.apply(JSON.stringify(res), shortSim().recording);
  }, (e) => /version/.test(e.message)],
  ['unknown scenario', 'INVALID_OPTIONS', () => lib.simulate('moonwalk'), (e) => /torso_walk/.test(e.message)],
  ['negative duration', 'INVALID_OPTIONS', () => lib.simulate('torso_walk', { duration: -3 }), (e) => /duration/.test(e.message)],
  ['fractional seed', 'INVALID_OPTIONS', () => lib.simulate('torso_walk', { seed: 0.5 })],
  ['unknown time unit', 'INVALID_OPTIONS', () => lib.Recording.fromArrays(still(), { time: 'fortnights' })],
  ['not a number in a plain array', 'INVALID_OPTIONS', () => lib.Recording.fromArrays({ ...still(), t: [0, 0.01, 'x'] })],
  ['streams that do not overlap', 'BAD_SAMPLING', () =>
    lib.Recording.fromStreams({
      acc: { t: [0, 0.01, 0.02], values: [0, 0, 9.8, 0, 0, 9.8, 0, 0, 9.8] },
      gyr: { t: [5, 5.01, 5.02], values: new Float64Array(9) },
    })],
  // (one event without a rotation rate is dropped, with a warning: see api.test.mjs)
  ['DeviceMotion with an infinite rotation rate', 'NON_FINITE', () =>
    lib.Recording.fromDeviceMotion(Array.from({ length: 50 }, (_, i) => ({ timeStamp: i * 16, accelerationIncludingGravity: { x: 0, y: 0, z: 9.8 }, rotationRate: { alpha: 0, beta: i === 20 ? -Infinity : 0, gamma: 0 } }))),
    (e) => e.sample === 20 && /event 20: rotationRate\.beta is -Infinity/.test(e.message)],
  ['DeviceMotion without any rotation rate (no gyroscope)', 'NO_SENSORS', () =>
    lib.Recording.fromDeviceMotion(Array.from({ length: 50 }, (_, i) => ({ timeStamp: i * 16, accelerationIncludingGravity: { x: 0, y: 0, z: 9.8 }, rotationRate: null }))),
    (e) => /^no gyroscope/.test(e.message)],
  ['trajectory export with mismatched arrays', 'LENGTH_MISMATCH', () =>
    lib.toTrajectoryCsv({ t: [0, 1], q: [1, 0, 0, 0], p: [0, 0, 0, 0, 0, 0], v: [0, 0, 0, 0, 0, 0], rest: [0, 0], magWeight: [1, 1] })],
  ['calibrate a non-recording', 'INVALID_OPTIONS', () => lib.calibrate(42)],
];

test(`at least 15 distinct bad inputs (${cases.length})`, () => {
  assert.ok(cases.length >= 15);
  assert.equal(new Set(cases.map((c) => c[0])).size, cases.length);
});

const seen = new Set();
for (const [what, codes, fn, check] of cases) {
  test(`bad input: ${what} -> ${codes}`, () => {
    let err = null;
    try {
      fn();
    } catch (e) {
      err = e;
    }
    assert.ok(err, `${what}: no error`);
    assert.ok(err instanceof Error, `${what}: an Error`);
    assert.ok(codes.split('|').includes(err.code), `${what}: expected ${codes}, got ${err.code}: ${err.message}`);
    assert.ok(typeof err.message === 'string' && err.message.length > 10, `${what}: a message`);
    if (check) assert.ok(check(err), `${what}: message/location: ${err.message} (sample ${err.sample}, line ${err.line})`);
    seen.add(err.code);
  });
}

test('the bad inputs exercise at least 10 different codes', () => {
  assert.ok(seen.size >= 10, `got ${[...seen].join(', ')}`);
});

test('calling before init gives NOT_INITIALIZED (fresh module instance)', async () => {
  const fresh = await import(new URL('../../js/index.js?fresh=' + Date.now(), import.meta.url).href).catch(() => null);
  // A query string gives a new instance of index.js, but it shares the wasm glue, which is
  // already initialised: then the façade still reports itself uninitialised until init().
  if (fresh) {
    expectCode(assert, () => fresh.version(), 'NOT_INITIALIZED');
    await fresh.init();
    assert.match(fresh.version(), /\d/);
  }
});

test('init() failures are coded errors that name the file or URL (in a fresh process)', async () => {
  const { spawnSync } = await import('node:child_process');
  const index = new URL('../../js/index.js', import.meta.url).href;
  const script = `
import * as S from ${JSON.stringify(index)};
const out = [];
const attempt = async (label, f) => {
  try { await f(); out.push({ label, ok: true }); }
  catch (e) { out.push({ label, is: S.isImuSelfcalError(e), name: e.name, code: e.code, file: e.file, message: e.message }); }
};
await attempt('bogus', () => S.init('bogus'));
await attempt('closed port', () => S.init(new URL('http://127.0.0.1:9/imu_selfcal_bg.wasm')));
await attempt('404', () => S.init(Promise.resolve(new Response('gone', { status: 404, statusText: 'Not Found' }))));
await attempt('html', () => S.init(new Response('<!doctype html>')));
await attempt('bad bytes', () => S.init(new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8])));
await attempt('other module', () => S.init(new Uint8Array([0, 0x61, 0x73, 0x6d, 1, 0, 0, 0])));
await attempt('number', () => S.init(42));
await attempt('initSync string', () => S.initSync('x'));
out.push({ label: 'still uninitialised', ok: S.isInitialised() === false });
await attempt('then the right file', () => S.init());
out.push({ label: 'works', ok: S.isInitialised() && /^\\d/.test(S.version()) });
console.log(JSON.stringify(out));
`;
  const run = spawnSync(process.execPath, ['--input-type=module', '-e', script], { encoding: 'utf8', timeout: 60000 });
  assert.equal(run.status, 0, run.stderr);
  const r = Object.fromEntries(JSON.parse(run.stdout).map((x) => [x.label, x]));
  for (const label of ['bogus', 'closed port', '404', 'html', 'bad bytes', 'other module', 'number', 'initSync string']) {
    assert.equal(r[label].is, true, `${label}: isImuSelfcalError (${r[label].name}: ${r[label].message})`);
    assert.equal(r[label].name, 'ImuSelfcalError');
    assert.match(r[label].message, /init|pkg\/imu_selfcal_bg\.wasm/, `${label}: says what to do`);
  }
  assert.equal(r.bogus.code, 'IO');
  assert.equal(r.bogus.file, 'bogus');
  assert.match(r.bogus.message, /bogus/);
  assert.equal(r['closed port'].code, 'IO');
  assert.match(r['closed port'].message, /http:\/\/127\.0\.0\.1:9\/imu_selfcal_bg\.wasm/);
  assert.equal(r['404'].code, 'IO');
  assert.match(r['404'].message, /HTTP 404/);
  assert.equal(r.html.code, 'UNKNOWN_FORMAT');
  assert.match(r.html.message, /not a WebAssembly module/);
  assert.equal(r['bad bytes'].code, 'UNKNOWN_FORMAT');
  assert.equal(r['other module'].code, 'UNKNOWN_FORMAT');
  assert.match(r['other module'].message, /not imu-selfcal's/);
  assert.equal(r.number.code, 'INVALID_OPTIONS');
  assert.equal(r['initSync string'].code, 'INVALID_OPTIONS');
  // A failed attempt (even another module that instantiates) leaves init() usable.
  assert.ok(r['still uninitialised'].ok);
  assert.ok(r['then the right file'].ok && r.works.ok, JSON.stringify(r['then the right file']));
});

// ---- the package bundled for Node. What esbuild makes of it is reproduced on a copy: a
// CommonJS bundle (--format=cjs) replaces `import.meta` by an empty object, an ESM bundle moves
// the code away from pkg/imu_selfcal_bg.wasm.

test('bundled for Node: a CommonJS bundle and an ESM bundle without the .wasm get coded errors saying what to do', async () => {
  const { mkdtempSync, mkdirSync, cpSync, readFileSync, writeFileSync, rmSync } = await import('node:fs');
  const { tmpdir } = await import('node:os');
  const { join } = await import('node:path');
  const { pathToFileURL } = await import('node:url');
  const { ROOT } = await import('./helpers.mjs');
  const copy = (transform) => {
    const dir = mkdtempSync(join(tmpdir(), 'imu-selfcal-bundle-'));
    mkdirSync(join(dir, 'pkg'));
    cpSync(join(ROOT, 'js'), join(dir, 'js'), { recursive: true });
    cpSync(join(ROOT, 'pkg', 'imu_selfcal.js'), join(dir, 'pkg', 'imu_selfcal.js')); // no .wasm
    writeFileSync(join(dir, 'package.json'), JSON.stringify({ type: 'module' }));
    for (const f of ['index.js', 'worker-client.js']) {
      const p = join(dir, 'js', f);
      writeFileSync(p, transform(readFileSync(p, 'utf8')));
    }
    return dir;
  };
  const wasm = readFileSync(join(ROOT, 'pkg', 'imu_selfcal_bg.wasm'));
  const sim = lib.simulate('phone_check', { seed: 2, duration: 3 });

  // esbuild --format=cjs: `var import_meta = {}; … new URL('../pkg/…', import_meta.url)`.
  const cjs = copy((src) => 'const import_meta = {};\n' + src.replaceAll('import.meta.url', 'import_meta.url'));
  const c = await import(pathToFileURL(join(cjs, 'js', 'index.js')).href);
  await assert.rejects(c.init(), (e) => {
    assert.equal(e.code, 'IO', `${e.code}: ${e.message}`); // was an uncoded ERR_INVALID_URL
    assert.match(e.message, /ES module \(ESM only\).*CommonJS bundle/);
    assert.match(e.message, /Bundle as ESM|give init\(\) the module: its bytes or path/);
    return true;
  });
  await c.init(wasm); // the bytes work there
  assert.equal(c.calibrate(sim.recording, { max_iterations: 2 }).parameters.length, 42);
  await assert.rejects(c.calibrateInWorker(sim.recording, { max_iterations: 2 }), (e) => {
    assert.equal(e.code, 'IO', `${e.code}: ${e.message}`);
    assert.match(e.message, /cannot locate its worker script.*CommonJS bundle.*call calibrate\(\) in this thread/);
    return true;
  });

  // An ESM bundle: import.meta.url is the bundle's, and no .wasm is beside it.
  const esm = copy((src) => src);
  const m = await import(pathToFileURL(join(esm, 'js', 'index.js')).href);
  const expected = pathToFileURL(join(esm, 'pkg', 'imu_selfcal_bg.wasm')).href;
  await assert.rejects(m.init(), (e) => {
    assert.equal(e.code, 'IO');
    assert.equal(e.file, expected);
    assert.ok(e.message.includes(expected), e.message);
    // It told the caller to "call init() without arguments": the call that had just failed.
    assert.doesNotMatch(e.message, /call init\(\) without arguments/);
    assert.match(e.message, /bundled or copied without its \.wasm.*give init\(\) its path or bytes/);
    return true;
  });
  // Given a path that is not there, the advice is the package's own file.
  await assert.rejects(m.init(join(esm, 'nope.wasm')), (e) => e.code === 'IO' && /call init\(\) without arguments to read the package's own file/.test(e.message));
  await m.init(join(ROOT, 'pkg', 'imu_selfcal_bg.wasm'));
  assert.equal(m.simulate('phone_check', { seed: 2, duration: 3 }).recording.length, sim.recording.length);
  rmSync(cjs, { recursive: true, force: true });
  rmSync(esm, { recursive: true, force: true });
});
