// calibrateInWorker (a worker thread in Node: the same worker script as in browsers) and
// recordSensors against fake Generic Sensor / DeviceMotion environments.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { lib, shortSim, maxDiff } from './helpers.mjs';

test('calibrateInWorker: progress, same result as in the main thread', async () => {
  const sim = shortSim();
  const stages = [];
  const res = await lib.calibrateInWorker(sim.recording, { max_iterations: 10 }, { onProgress: (p) => stages.push(p.stage) });
  assert.ok(stages.includes('solve') && stages.at(-1) === 'done', stages.join(','));
  const local = lib.calibrate(sim.recording, { max_iterations: 10 });
  assert.equal(res.parameters.length, 42);
  assert.ok(res.corrected.gyr instanceof Float64Array);
  assert.ok(maxDiff(res.corrected.gyr, local.corrected.gyr) < 1e-12, 'deterministic');
  assert.equal(res.trajectory.q.length, local.trajectory.q.length);
  // The exporters take the worker's result (its `corrected` is plain data) as they take calibrate's.
  assert.equal(lib.toCalibratedCsv(res), lib.toCalibratedCsv(local));
  assert.equal(lib.toCalibratedCsv(res.corrected), lib.toCalibratedCsv(local));
  assert.equal(lib.toTrajectoryCsv(res), lib.toTrajectoryCsv(local));
  assert.equal(lib.toGeoJson(res), lib.toGeoJson(local));
  assert.equal(lib.toCalibrationJson(res), local.calibrationJson);
});

test('calibrateInWorker: cancel through an AbortSignal and through onProgress', async () => {
  const sim = shortSim();
  const ac = new AbortController();
  await assert.rejects(
    lib.calibrateInWorker(sim.recording, {}, { signal: ac.signal, onProgress: (p) => p.stage === 'solve' && ac.abort() }),
    (e) => e.code === 'CANCELLED',
  );
  await assert.rejects(lib.calibrateInWorker(sim.recording, {}, { onProgress: () => false }), (e) => e.code === 'CANCELLED');
  const pre = new AbortController();
  pre.abort();
  await assert.rejects(lib.calibrateInWorker(sim.recording, {}, { signal: pre.signal }), (e) => e.code === 'CANCELLED');
});

test('calibrateInWorker: an abort right after the call (before the worker has started) rejects with CANCELLED', async () => {
  const sim = shortSim();
  // Aborted synchronously after the call: the worker is still being spawned.
  const ac = new AbortController();
  const p = lib.calibrateInWorker(sim.recording, null, { signal: ac.signal });
  ac.abort();
  await assert.rejects(p, (e) => e.code === 'CANCELLED' && /cancelled/.test(e.message));
  // Aborted one macrotask later (the worker may be starting or have the message already).
  for (const later of [(f) => setImmediate(f), (f) => setTimeout(f, 2)]) {
    const ac2 = new AbortController();
    const p2 = lib.calibrateInWorker(sim.recording, null, { signal: ac2.signal });
    later(() => ac2.abort());
    await assert.rejects(p2, (e) => e.code === 'CANCELLED');
  }
  // An already-aborted signal rejects at once: before any macrotask (no worker is spawned).
  const pre = new AbortController();
  pre.abort();
  const first = await Promise.race([
    lib.calibrateInWorker(sim.recording, null, { signal: pre.signal }).then(() => 'resolved', (e) => e.code),
    new Promise((r) => setImmediate(() => r('still pending'))),
  ]);
  assert.equal(first, 'CANCELLED');
});

test('calibrateInWorker: errors keep their code', async () => {
  await assert.rejects(lib.calibrateInWorker(shortSim().recording, { gravity: 1 }), (e) => e.code === 'INVALID_OPTIONS' && /gravity/.test(e.message));
  // wrong arguments: said as calibrate() says them (they were a bare TypeError, or INTERNAL from the worker)
  const rec = shortSim().recording;
  await assert.rejects(lib.calibrateInWorker(null), (e) => e.code === 'INVALID_OPTIONS' && /expected a Recording/.test(e.message));
  await assert.rejects(lib.calibrateInWorker(rec, null, 'x'), (e) => e.code === 'INVALID_OPTIONS' && /third argument must be an object/.test(e.message));
  await assert.rejects(lib.calibrateInWorker(rec, null, { onProgress: 'x' }), (e) => e.code === 'INVALID_OPTIONS' && /onProgress must be a function/.test(e.message));
  // null for "no options" is fine
  const r = await lib.calibrateInWorker(rec, { max_iterations: 2 }, null);
  assert.equal(r.parameters.length, 42);
});

// ---- fake sensor environments

// `nullGyro`: the gyroscope's first readings without a value (x, y, z null).
function fakeGenericSensors({ withMag = true, failGyro = false, nullGyro = 0 } = {}) {
  const active = [];
  class FakeSensor {
    constructor(opts) {
      this.frequency = opts.frequency;
      this.listeners = {};
      this.x = this.y = this.z = 0;
      this.timestamp = 0;
    }
    addEventListener(type, f) {
      (this.listeners[type] ||= []).push(f);
    }
    start() {
      if (this.fail) {
        queueMicrotask(() => (this.listeners.error || []).forEach((f) => f({ error: { name: 'NotReadableError', message: 'broken' } })));
        return;
      }
      active.push(this);
    }
    stop() {
      active.splice(active.indexOf(this), 1);
    }
    emit(ts) {
      this.timestamp = ts;
      [this.x, this.y, this.z] = this.sample(ts);
      (this.listeners.reading || []).forEach((f) => f());
    }
  }
  class Accelerometer extends FakeSensor {
    sample(ts) {
      return [0.1 * Math.sin(ts / 300), 0, 9.81];
    }
  }
  let nulls = nullGyro;
  class Gyroscope extends FakeSensor {
    constructor(o) {
      super(o);
      this.fail = failGyro;
    }
    sample(ts) {
      if (nulls > 0) {
        nulls--;
        return [null, null, null];
      }
      return [0, 0, 0.2 * Math.sin(ts / 500)];
    }
  }
  class Magnetometer extends FakeSensor {
    sample() {
      return [20, 1, -40];
    }
  }
  const env = { Accelerometer, Gyroscope, performance: { now: () => 0 } };
  if (withMag) env.Magnetometer = Magnetometer;
  let t = 1000;
  const pump = (n) => {
    for (let i = 0; i < n; i++, t += 10) for (const s of [...active]) s.emit(t + (s instanceof Gyroscope ? 3 : 0));
  };
  // Deliver a first reading soon after each start so that recordSensors can proceed.
  const timer = setInterval(() => pump(1), 1);
  return { env, pump, done: () => clearInterval(timer) };
}

test('recordSensors: Generic Sensor API with magnetometer → Recording.fromCapture', async () => {
  const fake = fakeGenericSensors();
  const counts = [];
  const rec = await lib.recordSensors({ env: fake.env, frequency: 100, onUpdate: (c) => counts.push(c) });
  fake.pump(400);
  fake.done();
  assert.equal(rec.source, 'generic-sensor');
  assert.ok(rec.counts.acc >= 400 && rec.counts.mag >= 400);
  const cap = rec.stop();
  assert.equal(cap.source, 'generic-sensor');
  assert.equal(cap.streams.timeUnit, 'ms');
  const r = lib.Recording.fromCapture(cap);
  assert.ok(r.hasMag);
  assert.ok(Math.abs(r.rateHz - 100) < 1, `${r.rateHz}`);
  assert.ok(r.length > 350);
  assert.ok(counts.length > 0);
});

test('recordSensors: falls back to DeviceMotion, asks iOS permission, converts deg/s', async () => {
  let asked = 0;
  const listeners = new Set();
  const env = {
    DeviceMotionEvent: { requestPermission: async () => (asked++, 'granted') },
    addEventListener: (type, f) => type === 'devicemotion' && listeners.add(f),
    removeEventListener: (type, f) => listeners.delete(f),
    performance: { now: () => 0 },
  };
  let ts = 0;
  const fire = (n) => {
    for (let i = 0; i < n; i++) {
      ts += 16;
      for (const f of listeners) f({ timeStamp: ts, interval: 16, accelerationIncludingGravity: { x: 0, y: 0, z: 9.8 }, rotationRate: { alpha: 57.29577951308232, beta: 0, gamma: 0 } });
    }
  };
  const timer = setInterval(() => fire(1), 1);
  const rec = await lib.recordSensors({ env });
  clearInterval(timer);
  fire(300);
  assert.equal(asked, 1);
  assert.equal(rec.source, 'devicemotion');
  const cap = rec.stop();
  assert.equal(listeners.size, 0, 'listener removed');
  const r = lib.Recording.fromCapture(cap);
  assert.ok(Math.abs(r.gyr[2] - 1) < 1e-9, 'alpha (deg/s) → z (rad/s)');
  assert.equal(r.hasMag, false);
});

// A fake DeviceMotion device; `fire(rotationRate)` sends one event (10 ms apart).
function fakeDeviceMotion() {
  const listeners = {};
  const env = { DeviceMotionEvent: function () {}, addEventListener: (t, f) => (listeners[t] = f), removeEventListener: (t) => delete listeners[t], performance: { now: () => 0 } };
  let t = 1000;
  const fire = (rotationRate) =>
    listeners.devicemotion?.({ timeStamp: (t += 10), interval: 10, accelerationIncludingGravity: { x: 0.1, y: 0.2, z: 9.8 }, rotationRate });
  return { env, fire };
}

test('recordSensors: a first DeviceMotion event with rotationRate null (Chrome) is dropped, not fatal', async () => {
  // The review's case: one null event, then 2000 good ones; fromCapture threw NON_FINITE "gyr.x is NaN".
  const { env, fire } = fakeDeviceMotion();
  const p = lib.recordSensors({ env, preferDeviceMotion: true, useMagnetometer: false });
  await new Promise((r) => setTimeout(r, 5));
  fire(null);
  const rec = await p;
  for (let i = 0; i < 2000; i++) fire({ alpha: 20 * Math.sin(i / 30), beta: 0.2, gamma: 0.3 });
  assert.deepEqual(rec.counts, { acc: 2001, gyr: 2000, mag: 0 }, 'counts: events with each value');
  const cap = rec.stop();
  assert.equal(cap.deviceMotion.timeStamp.length, 2001, 'the capture keeps every event');
  assert.ok(cap.warnings.some((w) => /^1 of 2001 devicemotion events had no value .*1 without a rotation rate.*fromCapture drops them/.test(w)), cap.warnings.join('\n'));
  const r = lib.Recording.fromCapture(cap);
  assert.equal(r.length, 2000);
  assert.equal(r.warnings[0].code, 'EVENTS_DROPPED');
  assert.match(r.warnings[0].message, /^1 of 2001 DeviceMotion events were dropped/);
  assert.ok(Math.abs(r.gyr[3 * 1 + 2] - ((20 * Math.PI) / 180) * Math.sin(1 / 30)) < 1e-12, 'the second good event is sample 1');
  assert.equal(r.t[0], 0);
  assert.equal(lib.Recording.fromDeviceMotionArrays(cap.deviceMotion).length, 2000);
});

test('recordSensors: a device without a gyroscope (every rotationRate null) is NO_SENSORS at fromCapture, its capture kept', async () => {
  const { env, fire } = fakeDeviceMotion();
  const p = lib.recordSensors({ env, preferDeviceMotion: true, useMagnetometer: false });
  await new Promise((r) => setTimeout(r, 5));
  fire(null);
  const rec = await p;
  for (let i = 0; i < 300; i++) fire(i % 2 ? null : { alpha: null, beta: null, gamma: null });
  assert.deepEqual(rec.counts, { acc: 301, gyr: 0, mag: 0 });
  const cap = rec.stop();
  assert.equal(cap.deviceMotion.acc.length, 3 * 301, 'the accelerometer data are still there');
  assert.ok(cap.warnings.some((w) => /none of the 301 devicemotion events had a rotation rate: this device has no gyroscope/.test(w)), cap.warnings.join('\n'));
  assert.throws(() => lib.Recording.fromCapture(cap), (e) => e.code === 'NO_SENSORS' && /^no gyroscope: none of the 301 DeviceMotion events has a rotation rate/.test(e.message) && !/NaN/.test(e.message));
});

test('recordSensors: Generic Sensor readings without a value are not recorded, and counted', async () => {
  const fake = fakeGenericSensors({ nullGyro: 3, withMag: false });
  const rec = await lib.recordSensors({ env: fake.env, frequency: 100 });
  fake.pump(300);
  fake.done();
  const cap = rec.stop();
  assert.ok(cap.warnings.includes('3 gyr reading(s) without a value (null) were not recorded'), cap.warnings.join('\n'));
  assert.ok(Array.from(cap.streams.gyr.values).every(Number.isFinite));
  assert.ok(lib.Recording.fromCapture(cap).length > 250);
});

test('recordSensors: permission denied and no sensors are reported with codes', async () => {
  const denied = { DeviceMotionEvent: { requestPermission: async () => 'denied' }, addEventListener() {}, removeEventListener() {} };
  await assert.rejects(lib.recordSensors({ env: denied }), (e) => e.code === 'PERMISSION_DENIED');
  await assert.rejects(lib.recordSensors({ env: {} }), (e) => e.code === 'NO_SENSORS');
  const silent = { DeviceMotionEvent: function () {}, addEventListener() {}, removeEventListener() {} };
  await assert.rejects(lib.recordSensors({ env: silent, timeoutMs: 50 }), (e) => e.code === 'NO_SENSORS');
  // A broken Generic Sensor gyroscope falls back to DeviceMotion (here absent → NO_SENSORS).
  const fake = fakeGenericSensors({ failGyro: true });
  await assert.rejects(lib.recordSensors({ env: fake.env, timeoutMs: 100 }), (e) => e.code === 'NO_SENSORS');
  fake.done();
});

test('js/worker.js has no top-level await (Vite emits workers as classic iife scripts by default)', async () => {
  const { readFileSync } = await import('node:fs');
  const { createRequire } = await import('node:module');
  const ts = createRequire(import.meta.url)('typescript');
  const file = new URL('../../js/worker.js', import.meta.url);
  const src = ts.createSourceFile('worker.js', readFileSync(file, 'utf8'), ts.ScriptTarget.ES2022, true, ts.ScriptKind.JS);
  const found = [];
  const visit = (node) => {
    // An await inside a function belongs to that function, not to the module.
    if (ts.isFunctionLike(node)) return;
    if (ts.isAwaitExpression(node) || (ts.isForOfStatement(node) && node.awaitModifier)) {
      found.push(`line ${src.getLineAndCharacterOfPosition(node.getStart()).line + 1}: ${node.getText().slice(0, 60)}`);
    }
    ts.forEachChild(node, visit);
  };
  visit(src);
  assert.deepEqual(found, [], 'top-level await in js/worker.js');
});

test('calibrateInWorker: a worker that is not there is an IO error naming its URL; the worker reuses the compiled module', async () => {
  const { mkdtempSync, cpSync, rmSync, readFileSync, writeFileSync } = await import('node:fs');
  const { tmpdir } = await import('node:os');
  const { join } = await import('node:path');
  const { pathToFileURL } = await import('node:url');
  const { ROOT } = await import('./helpers.mjs');
  // A copy of the package as a careless bundle leaves it: no js/worker.js, no .wasm beside it.
  const dir = mkdtempSync(join(tmpdir(), 'imu-selfcal-noworker-'));
  cpSync(join(ROOT, 'js'), join(dir, 'js'), { recursive: true });
  cpSync(join(ROOT, 'pkg'), join(dir, 'pkg'), { recursive: true });
  // as in the package: its .js files are ES modules (Node 18 does not detect them by syntax)
  writeFileSync(join(dir, 'package.json'), JSON.stringify({ type: 'module' }));
  const wasm = readFileSync(join(dir, 'pkg', 'imu_selfcal_bg.wasm'));
  rmSync(join(dir, 'pkg', 'imu_selfcal_bg.wasm'));
  const copy = await import(pathToFileURL(join(dir, 'js', 'index.js')).href);
  await copy.init(wasm);
  const sim = shortSim();
  // With worker.js present, the worker instantiates the module compiled here: the missing
  // .wasm file is not needed.
  const res = await copy.calibrateInWorker(sim.recording, { max_iterations: 3 });
  assert.equal(res.parameters.length, 42);
  rmSync(join(dir, 'js', 'worker.js'));
  const workerUrl = pathToFileURL(join(dir, 'js', 'worker.js')).href;
  await assert.rejects(copy.calibrateInWorker(sim.recording, { max_iterations: 3 }), (e) => {
    assert.equal(e.code, 'IO', e.message);
    assert.equal(e.file, workerUrl);
    assert.ok(e.message.includes(workerUrl), e.message);
    assert.match(e.message, /failed to start/);
    assert.match(e.message, /bundler must emit imu-selfcal's js\/worker\.js/);
    return true;
  });
  rmSync(dir, { recursive: true, force: true });
});
