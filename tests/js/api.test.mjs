// Every entry point of the JS API, on real data paths (simulation → calibration → exports).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { lib, shortSim, maxDiff, expectCode } from './helpers.mjs';

test('init is idempotent, info functions answer', async () => {
  await lib.init();
  await lib.init();
  assert.ok(lib.isInitialised());
  assert.match(lib.version(), /^\d+\.\d+\.\d+/);
  // the Rust library's 15 codes, then the JS layer's own (R5: NO_SENSORS was thrown but not listed)
  assert.equal(lib.errorCodes().length, 18);
  for (const c of ['NON_FINITE', 'NOT_INITIALIZED', 'NO_SENSORS', 'PERMISSION_DENIED']) assert.ok(lib.errorCodes().includes(c), c);
  assert.equal(new Set(lib.errorCodes()).size, 18);
  const info = lib.parameterInfo();
  assert.equal(info.length, 42);
  assert.equal(info[0].name, 'b_a.x');
  assert.deepEqual(lib.scenarios(), ['torso_walk', 'phone_check', 'wrist_walk']);
  const d = lib.defaultOptions();
  assert.equal(d.gravity, 9.80665);
  assert.equal(lib.validateOptions({ gravity: 9.81 }).gravity, 9.81);
  assert.equal(lib.validateOptions({ rest: { window_s: 0.5 } }).rest.min_duration_s, d.rest.min_duration_s);
});

test('Recording.fromArrays: interleaved, per axis, Float32Array, units', () => {
  const n = 300;
  const t = Float64Array.from({ length: n }, (_, i) => i * 10); // ms
  const z = new Float32Array(n).fill(1); // g
  const zero = new Float32Array(n);
  const gz = new Float64Array(n).fill(180 / Math.PI); // deg/s = 1 rad/s
  const r = lib.Recording.fromArrays({ t, acc: { x: zero, y: zero, z }, gyr: [zero, zero, gz] }, { time: 'ms', acc: 'g', gyr: 'deg/s' });
  assert.ok(r instanceof lib.Recording);
  assert.equal(r.length, n);
  assert.ok(Math.abs(r.duration - 2.99) < 1e-9);
  assert.ok(Math.abs(r.rateHz - 100) < 1e-6);
  assert.equal(r.hasMag, false);
  assert.ok(Math.abs(r.acc[2] - 9.80665) < 1e-6);
  assert.ok(Math.abs(r.gyr[2] - 1) < 1e-9);
  const inter = lib.Recording.fromArrays({ t: Array.from(r.t), acc: Array.from(r.acc), gyr: r.gyr, mag: new Float64Array(3 * n).fill(30) });
  assert.equal(inter.hasMag, true);
  assert.equal(maxDiff(inter.acc, r.acc), 0);
  const csv = inter.toCsv().split('\n');
  assert.equal(csv[0], 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps,mag_x_uT,mag_y_uT,mag_z_uT');
  const again = lib.Recording.fromData(inter.toData());
  assert.equal(again.length, n);
  // every magnetometer unit the importers read is a unit here too (R5: mT was refused)
  for (const [unit, f] of [['mT', 1e3], ['nT', 1e-3], ['T', 1e6], ['G', 100], ['mG', 0.1], ['uT', 1]]) {
    const m = lib.Recording.fromArrays({ t: Array.from(r.t), acc: Array.from(r.acc), gyr: r.gyr, mag: new Float64Array(3 * n).fill(30 / f) }, { mag: unit });
    assert.ok(Math.abs(m.mag[0] - 30) < 1e-9, `${unit}: ${m.mag[0]}`);
  }
});

test('Recording.fromStreams: Generic Sensor style streams with their own ms timestamps', () => {
  const mk = (n, dt, off, f) => {
    const t = Float64Array.from({ length: n }, (_, i) => (off + i * dt) * 1000);
    const values = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) values.set(f(off + i * dt), 3 * i);
    return { t, values };
  };
  const r = lib.Recording.fromStreams({
    acc: mk(600, 1 / 60, 0.0, (s) => [Math.sin(s), 0, 9.81]),
    gyr: mk(1000, 0.01, 0.003, (s) => [0, 0.1 * s, 0]),
    mag: { ...mk(200, 0.05, 0, () => [20, 0, -40]) },
    timeUnit: 'ms',
  });
  assert.ok(Math.abs(r.rateHz - 100) < 1e-6, `resampled at the gyro rate, got ${r.rateHz}`);
  assert.equal(r.warnings[0].code, 'RESAMPLED');
  // Linear interpolation of the accelerometer stream at the new times.
  const k = 200;
  const s = r.t[k];
  assert.ok(Math.abs(r.acc[3 * k] - Math.sin(s)) < 2e-4);
  assert.ok(Math.abs(r.gyr[3 * k + 1] - 0.1 * s) < 1e-9);
});

test('Recording.fromDeviceMotion: deg/s, alpha=z beta=x gamma=y, ms timestamps, null members', () => {
  const events = Array.from({ length: 300 }, (_, i) => ({
    timeStamp: 5000 + i * 16.667,
    interval: 16.667,
    accelerationIncludingGravity: { x: 0.1, y: 0.2, z: 9.8 },
    rotationRate: { alpha: 30, beta: 10, gamma: -20 },
  }));
  const r = lib.Recording.fromDeviceMotion(events);
  const d = Math.PI / 180;
  assert.ok(Math.abs(r.gyr[0] - 10 * d) < 1e-12 && Math.abs(r.gyr[1] + 20 * d) < 1e-12 && Math.abs(r.gyr[2] - 30 * d) < 1e-12);
  assert.equal(r.t[0], 0);
  assert.ok(Math.abs(r.t[1] - 0.016667) < 1e-9);
  assert.equal(r.acc[2], 9.8);
  const flipped = lib.Recording.fromDeviceMotion(events, { accelerationSign: -1 });
  assert.equal(flipped.acc[2], -9.8);
  const resampled = lib.Recording.fromDeviceMotion(events, { rateHz: 50 });
  assert.ok(Math.abs(resampled.rateHz - 50) < 1e-6);
  // An event with a null member is dropped and counted (it was NON_FINITE "gyr.x is NaN").
  events[17].rotationRate = { alpha: null, beta: 1, gamma: 1 };
  const dropped = lib.Recording.fromDeviceMotion(events);
  assert.equal(dropped.length, 299);
  assert.equal(dropped.warnings[0].code, 'EVENTS_DROPPED');
  assert.match(dropped.warnings[0].message, /^1 of 300 DeviceMotion events were dropped .*1 without a rotation rate.*the first at event 17/);
  // A value that is there but not finite is still an error, numbered as given.
  events[40].accelerationIncludingGravity = { x: 0, y: Infinity, z: 9.8 };
  const e = expectCode(assert, () => lib.Recording.fromDeviceMotion(events), 'NON_FINITE');
  assert.equal(e.sample, 40);
  assert.match(e.message, /event 40: accelerationIncludingGravity\.y is Infinity/);
});

test('DeviceMotion events without a value: dropped, counted, numbered as given; no gyroscope is NO_SENSORS', () => {
  const n = 400;
  const ev = (i) => ({
    timeStamp: 1000 + 10 * i,
    interval: 10,
    accelerationIncludingGravity: { x: 0.1 * Math.sin(i / 30), y: 0.2, z: 9.8 },
    rotationRate: { alpha: 10 * Math.sin(i / 50), beta: 2, gamma: 3 },
  });
  const good = Array.from({ length: n }, (_, i) => ev(i));
  const ref = lib.Recording.fromDeviceMotion(good);
  // Chrome's first event: rotationRate null. The rest is the recording, time base unchanged.
  const chrome = [{ ...ev(-1), rotationRate: null }, ...good];
  const r = lib.Recording.fromDeviceMotion(chrome);
  assert.equal(r.length, n);
  assert.equal(maxDiff(r.gyr, ref.gyr), 0);
  assert.equal(maxDiff(r.acc, ref.acc), 0);
  assert.equal(maxDiff(r.t, ref.t), 0);
  assert.deepEqual(r.warnings.map((w) => w.code), ['EVENTS_DROPPED', ...ref.warnings.map((w) => w.code)]);
  assert.match(r.warnings[0].message, /^1 of 401 /);
  assert.equal(lib.calibrate(r, { max_iterations: 2 }).summary.warnings[0].code, 'EVENTS_DROPPED', 'the calibration reports it too');
  // Typed arrays (what a capture holds): NaN is a missing value; events 5 and 6 lack one.
  const acc = Float64Array.from(good.flatMap((e) => [e.accelerationIncludingGravity.x, e.accelerationIncludingGravity.y, e.accelerationIncludingGravity.z]));
  const rot = Float64Array.from(good.flatMap((e) => [e.rotationRate.alpha, e.rotationRate.beta, e.rotationRate.gamma]));
  const ts = Float64Array.from(good, (e) => e.timeStamp);
  acc[3 * 5 + 2] = NaN;
  rot[3 * 6] = NaN;
  const packed = lib.Recording.fromDeviceMotionArrays({ timeStamp: ts, interval: new Float64Array(n).fill(10), acc, rotationRate: rot });
  assert.equal(packed.length, n - 2);
  assert.match(packed.warnings.find((w) => w.code === 'EVENTS_DROPPED').message, /^2 of 400 .*1 without a rotation rate, 1 without an acceleration\), the first at event 5/);
  assert.ok(Math.abs(packed.t[5] - 0.07) < 1e-12, 'event 7 keeps its time stamp');
  // Timed by intervals (the stamps do not increase): a dropped event's interval carries over.
  const flat = new Float64Array(n).fill(5000);
  const byInterval = lib.Recording.fromDeviceMotionArrays({ timeStamp: flat, interval: new Float64Array(n).fill(10), acc, rotationRate: rot });
  assert.ok(Math.abs(byInterval.t[5] - 0.07) < 1e-12, `event 7 at 70 ms, got ${byInterval.t[5]}`);
  assert.ok(Math.abs(byInterval.duration - 3.99) < 1e-9);
  // An error of a later event keeps the input's numbering.
  const iv = new Float64Array(n).fill(10);
  iv[9] = -1;
  const late = expectCode(assert, () => lib.Recording.fromDeviceMotionArrays({ timeStamp: flat, interval: iv, acc, rotationRate: rot }), 'NON_MONOTONIC_TIME');
  assert.equal(late.sample, 9, late.message);
  assert.match(late.message, /event 9\b/);
  // A null where the time is needed is named null, not NaN.
  const noTime = good.map((e, i) => (i === 7 ? { ...e, timeStamp: null, interval: null } : e));
  const t7 = expectCode(assert, () => lib.Recording.fromDeviceMotion(noTime), 'NON_FINITE');
  assert.equal(t7.sample, 7);
  assert.match(t7.message, /event 7: interval is null.*event 7 has no timeStamp \(null\)/);
  assert.doesNotMatch(t7.message, /NaN/);
  const noTime2 = good.map((e, i) => ({ ...e, interval: undefined, timeStamp: i === 3 ? null : e.timeStamp }));
  assert.match(expectCode(assert, () => lib.Recording.fromDeviceMotion(noTime2), 'NON_FINITE').message, /^event 3: timeStamp is null, and no interval was given/);
  // Not a number at all: said so, with the event.
  const str = good.map((e, i) => (i === 11 ? { ...e, rotationRate: { alpha: '1', beta: 0, gamma: 0 } } : e));
  assert.equal(expectCode(assert, () => lib.Recording.fromDeviceMotion(str), 'INVALID_OPTIONS').sample, 11);
  // A device without a gyroscope: every rotationRate null.
  const noGyro = expectCode(assert, () => lib.Recording.fromDeviceMotion(good.map((e) => ({ ...e, rotationRate: null }))), 'NO_SENSORS');
  assert.match(noGyro.message, /no gyroscope: none of the 400 DeviceMotion events has a rotation rate/);
  const noAcc = expectCode(assert, () => lib.Recording.fromDeviceMotion(good.map((e) => ({ ...e, accelerationIncludingGravity: { x: null, y: null, z: null } }))), 'NO_SENSORS');
  assert.match(noAcc.message, /no accelerometer/);
});

test('a null in the arrays of fromArrays, fromStreams, fromData is named null with its sample (it was "NaN")', () => {
  const t = [0, 0.01, 0.02, 0.03];
  const acc = [0, 0, 9.8, 0, 0, 9.8, 0, 0, 9.8, 0, 0, 9.8];
  const gyr = new Array(12).fill(0);
  const cases = [
    [() => lib.Recording.fromArrays({ t, acc: acc.map((v, i) => (i === 7 ? null : v)), gyr }), 2, /^sample 2: acc\.y is null \(`acc\[7\]`\)/],
    [() => lib.Recording.fromArrays({ t: [0, null, 0.02, 0.03], acc, gyr }), 1, /^sample 1: t is null/],
    [() => lib.Recording.fromArrays({ t, acc, gyr: { x: [0, 0, 0, 0], y: [0, 0, null, 0], z: [0, 0, 0, 0] } }), 2, /^sample 2: gyr\.y is null \(`gyr\.y\[2\]`\)/],
    [() => lib.Recording.fromArrays({ t, acc, gyr: [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, null]] }), 3, /^sample 3: gyr\.z is null/],
    [() => lib.Recording.fromStreams({ acc: { t, values: acc.map((v, i) => (i === 3 ? null : v)) }, gyr: { t, values: gyr } }), 1, /^sample 1: acc\.values\.x is null/],
    [() => lib.Recording.fromStreams({ acc: { t, values: acc }, gyr: { t: [0, 0.01, null, 0.03], values: gyr } }), 2, /^sample 2: gyr\.t is null/],
    [() => lib.Recording.fromData({ t, acc, gyr: gyr.map((v, i) => (i === 4 ? null : v)), mag: null }), 1, /^sample 1: gyr\.y is null.*JSON writes NaN/],
  ];
  for (const [f, sample, re] of cases) {
    const e = expectCode(assert, f, 'NON_FINITE');
    assert.equal(e.sample, sample, e.message);
    assert.match(e.message, re);
    assert.doesNotMatch(e.message, /NaN is|is NaN/);
  }
});

test('simulate → calibrate (progress) → exports → apply (waits on the solver)', () => {
  const sim = shortSim();
  assert.equal(sim.scenario, 'torso_walk');
  assert.ok(sim.recording instanceof lib.Recording);
  assert.equal(sim.truth.parameters.length, 42);
  assert.ok(sim.refCsv.startsWith('t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement\n'));
  const n = sim.recording.length;
  const progress = [];
  const res = lib.calibrate(sim.recording, {}, (p) => {
    progress.push(p);
  });
  assert.ok(progress.length >= 3);
  for (const p of progress) {
    assert.equal(typeof p.stage, 'string');
    assert.ok(p.fraction >= 0 && p.fraction <= 1);
  }
  assert.equal(progress.at(-1).stage, 'done');
  assert.equal(res.parameters.length, 42);
  for (const p of res.parameters) {
    assert.ok(Number.isFinite(p.value) && p.sigma > 0 && typeof p.unit === 'string' && typeof p.observable === 'boolean');
  }
  assert.ok(res.summary.iterations >= 1);
  assert.ok(res.summary.final_cost <= res.summary.initial_cost);
  assert.ok(res.corrected instanceof lib.Recording);
  assert.equal(res.corrected.length, n);
  assert.equal(res.trajectory.q.length, 4 * n);
  assert.equal(res.trajectory.p.length, 3 * n);
  assert.equal(res.trajectory.rest.length, n);
  assert.ok(res.trajectory.rest instanceof Uint8Array);
  assert.ok(res.restPeriods.length >= 2, 'the two 5-s rests of the scenario');
  // Unit quaternions.
  for (let k = 0; k < n; k += 97) {
    const q = res.trajectory.q.subarray(4 * k, 4 * k + 4);
    assert.ok(Math.abs(Math.hypot(...q) - 1) < 1e-6);
  }
  // Calibration must beat the raw gyro against the truth.
  const raw = lib.evaluate(sim.recording, sim.refCsv, { truth: sim.truth });
  const cal = lib.evaluate(res.corrected, sim.refCsv, { truth: sim.truth });
  assert.ok(cal.gyr_rmse_dps < raw.gyr_rmse_dps, `gyro RMSE ${cal.gyr_rmse_dps} vs raw ${raw.gyr_rmse_dps}`);
  assert.ok(cal.orientation_rmse_deg < raw.orientation_rmse_deg);
  const base = lib.trivialBaseline(sim.recording);
  assert.equal(base.length, n);

  // Exports.
  const ccsv = lib.exports.toCalibratedCsv(res).trim().split('\n');
  assert.equal(ccsv.length, n + 1);
  assert.equal(ccsv[0], 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps,mag_x_uT,mag_y_uT,mag_z_uT');
  const tcsv = lib.exports.toTrajectoryCsv(res).trim().split('\n');
  assert.equal(tcsv[0], 't_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,vel_x_mps,vel_y_mps,vel_z_mps,rest,mag_weight');
  assert.equal(tcsv.length, n + 1);
  const gj = JSON.parse(lib.exports.toGeoJson(res, { lat_deg: 52.5, lon_deg: 13.4, heading_deg: 0 }));
  assert.equal(gj.type, 'FeatureCollection');
  const line = gj.features.find((f) => f.geometry && f.geometry.type === 'LineString');
  assert.ok(line && Math.abs(line.geometry.coordinates[0][1] - 52.5) < 1e-3);
  const local = JSON.parse(lib.toGeoJson(res.trajectory));
  assert.equal(local.type, 'FeatureCollection');

  // apply(): the saved calibration reproduces the corrected signals.
  const json = lib.exports.toCalibrationJson(res);
  const parsed = lib.parseCalibration(json);
  assert.equal(parsed.parameters.length, 42);
  const applied = lib.apply(json, sim.recording);
  assert.ok(maxDiff(applied.gyr, res.corrected.gyr) < 1e-9);
  assert.ok(maxDiff(lib.apply(parsed, sim.recording).acc, res.corrected.acc) < 1e-9);
  // Out of sample: another seed of the same "sensor" is corrected too (different data).
  const other = lib.simulate('torso_walk', { seed: 8, duration: 10 });
  assert.equal(lib.apply(json, other.recording).length, other.recording.length);
  // As a prior.
  const again = lib.calibrate(sim.recording, { prior: parsed, max_iterations: 5 });
  assert.equal(again.parameters.length, 42);
  // …or as its JSON text, as calibrationJson holds it (documented so; it was refused with the
  // whole text repeated in the message): the same calibration.
  const fromText = lib.calibrate(sim.recording, { prior: res.calibrationJson, max_iterations: 5 });
  assert.deepEqual(fromText.parameters.map((p) => p.value), again.parameters.map((p) => p.value));
  assert.throws(() => lib.calibrate(sim.recording, { prior: '{"version": 1' }), (e) => e.code === 'INVALID_OPTIONS' && /prior.*not a usable calibration/.test(e.message) && e.message.length < 300);
});

test('calibrate: returning false cancels with CANCELLED; a throwing callback rethrows', () => {
  const sim = shortSim();
  assert.throws(() => lib.calibrate(sim.recording, {}, () => false), (e) => e.code === 'CANCELLED');
  let calls = 0;
  assert.throws(
    () =>
      lib.calibrate(sim.recording, {}, () => {
        if (++calls === 2) throw new RangeError('stop here');
      }),
    (e) => e instanceof RangeError && e.message === 'stop here',
  );
});

test('a Rust panic reaches JS as Error code INTERNAL and the library stays usable', () => {
  const orig = console.error;
  console.error = () => {}; // the panic hook logs the panic; keep the test output clean
  try {
    assert.throws(() => lib._debugPanic(), (e) => e.code === 'INTERNAL' && /index out of bounds/.test(e.message));
  } finally {
    console.error = orig;
  }
  assert.equal(lib.simulate('phone_check', { seed: 2, duration: 2 }).recording.hasMag, true);
});

test('simulate options: rate, withMag, errors/noise off', () => {
  const s = lib.simulate('wrist_walk', { seed: 1, duration: 2, rate: 50, withMag: false, errors: false, noise: false });
  assert.ok(Math.abs(s.recording.rateHz - 50) < 1e-6);
  assert.equal(s.recording.hasMag, false);
  assert.ok(s.truth.parameters.every((p) => p.value === 0));
  // A perfect sensor: the raw signals equal the truth.
  const m = lib.evaluate(s.recording, s.refCsv, { truth: s.truth });
  assert.ok(m.gyr_rmse_dps < 1e-6 && m.acc_rmse_mps2 < 1e-6, JSON.stringify(m));
});

test('earth_field: a phone resting beside a computer gets a local heading, a walk an absolute one', () => {
  const phone = lib.simulate('phone_check', { seed: 2 });
  const f = phone.truth.earthField;
  assert.ok(f.magnitude_ut > 40 && f.magnitude_ut < 60 && f.inclination_deg > 50 && f.inclination_deg < 70, JSON.stringify(f));
  assert.equal(f.inclination_tolerance_deg, 2);
  const unchecked = lib.calibrate(phone.recording, { gravity: 9.80665 });
  assert.equal(unchecked.trajectory.heading, 'absolute');
  assert.equal(unchecked.trajectory.headingReference.is_earth_field, null);
  const checked = lib.calibrate(phone.recording, { earth_field: { magnitude_ut: f.magnitude_ut, inclination_deg: f.inclination_deg } });
  const r = checked.trajectory.headingReference;
  assert.equal(checked.trajectory.heading, 'local');
  assert.equal(r.is_earth_field, false);
  assert.ok(r.t_end > r.t_start && Math.abs(r.inclination_deg - f.inclination_deg) > 2, JSON.stringify(r));
  const w = checked.summary.warnings.find((x) => x.code === 'FIELD_NOT_EARTH');
  assert.ok(w && /not magnetic north/.test(w.message), JSON.stringify(checked.summary.warnings));
  const walk = lib.simulate('torso_walk', { seed: 1 });
  const res = lib.calibrate(walk.recording, { earth_field: walk.truth.earthField });
  assert.equal(res.trajectory.heading, 'absolute');
  assert.equal(res.trajectory.headingReference.is_earth_field, true);
  // Without a magnetometer there is nothing to refer the heading to.
  const six = lib.calibrate(walk.recording, { use_magnetometer: false });
  assert.equal(six.trajectory.heading, 'relative');
  assert.equal(six.trajectory.headingReference, null);
  // The World Magnetic Model, computed here: TU Berlin (BROAD's lab) in mid-2021, where BROAD's
  // rest field (43.7 µT, 69.1°) is within the default tolerances (20 %, 2°) of it.
  const berlin = lib.earthFieldAt({ lat_deg: 52.512, lon_deg: 13.327, height_m: 50, date: '2021-06-01' });
  assert.ok(Math.abs(berlin.magnitude_ut - 49.84) < 0.05 && Math.abs(berlin.inclination_deg - 67.98) < 0.02 && Math.abs(berlin.declination_deg - 4.44) < 0.02, JSON.stringify(berlin));
  assert.ok(berlin.declination_sigma_deg > 0.1);
  assert.ok(Math.abs(berlin.normal_gravity_mps2 - 9.8128) < 1e-4, `normal gravity ${berlin.normal_gravity_mps2}`);
  assert.throws(() => lib.earthFieldAt({ lat_deg: 52.5, lon_deg: 13.3, date: '2031-01-01' }), (e) => e.code === 'INVALID_OPTIONS' && /place\.date.*2029-12-31/.test(e.message));
  assert.throws(() => lib.earthFieldAt({ lat_deg: 95, lon_deg: 13.3, date: '2026-01-01' }), (e) => e.code === 'INVALID_OPTIONS' && /place\.lat_deg/.test(e.message));
  assert.throws(() => lib.earthFieldAt({ lat_deg: 52.5, lon_deg: 13.3 }), (e) => e.code === 'INVALID_OPTIONS' && /date/.test(e.message));
  assert.throws(() => lib.earthFieldAt('Berlin'), (e) => e.code === 'INVALID_OPTIONS');
  // Both numbers are required; out-of-range ones are named.
  assert.throws(() => lib.validateOptions({ earth_field: { magnitude_ut: 48.5 } }), (e) => e.code === 'INVALID_OPTIONS' && /inclination_deg/.test(e.message));
  assert.throws(() => lib.validateOptions({ earth_field: { magnitude_ut: 48500, inclination_deg: 68 } }), (e) => e.code === 'INVALID_OPTIONS' && /earth_field\.magnitude_ut/.test(e.message));
});

test('inspectCsv: the columns of a CSV and what the detection found, for a mapping chosen by hand', () => {
  const text = 'clock|a1|a2|a3|gyr_x_dps|gyr_y_dps|gyr_z_dps\n0|0|0|1|0|0|0\n0.01|0|0|1|0|0|0\n0.02|0|0|1|0|0|0\n';
  const file = { name: 'pipes.csv', bytes: text };
  assert.throws(() => lib.importFiles([file]), (e) => e.code === 'MISSING_COLUMN' && /t, acc_x, acc_y, acc_z/.test(e.message));
  const l = lib.inspectCsv(file);
  assert.deepEqual([l.file, l.separator, l.decimal_comma, l.headerless, l.header_line], ['pipes.csv', '|', true, false, 1]);
  assert.deepEqual(l.columns, ['clock', 'a1', 'a2', 'a3', 'gyr_x_dps', 'gyr_y_dps', 'gyr_z_dps']);
  assert.deepEqual([l.detected.gyr_x, l.detected.gyr_z, l.detected.gyr_unit, l.detected.t, l.detected.acc_x], [4, 6, 'dps', null, null]);
  assert.deepEqual(l.preview, [['0', '0', '0', '1', '0', '0', '0'], ['0.01', '0', '0', '1', '0', '0', '0'], ['0.02', '0', '0', '1', '0', '0', '0']]);
  // detected as it is, plus the rest by hand
  const mapping = { ...l.detected, t: 'clock', acc_x: 1, acc_y: 2, acc_z: 3, acc_unit: 'g' };
  const rec = lib.importFiles([file], { format: 'generic_csv', mapping }).recording;
  assert.equal(rec.length, 3);
  assert.ok(Math.abs(rec.acc[2] - 9.80665) < 1e-9, `acc z ${rec.acc[2]} m/s² from 1 g`);
  assert.throws(() => lib.inspectCsv({ name: 'x.zip', bytes: new Uint8Array([0x50, 0x4b, 3, 4, 0, 0]) }), (e) => e.code === 'UNKNOWN_FORMAT' && /zip/.test(e.message));
  assert.throws(() => lib.inspectCsv({ name: 'e.csv', bytes: '' }), (e) => e.code === 'PARSE');
  assert.throws(() => lib.inspectCsv('pipes.csv'), (e) => e.code === 'INVALID_OPTIONS');
  // a calibration file (the page's "Parameters JSON") is not a recording, and has no columns
  const walk = lib.simulate('torso_walk', { seed: 1, duration: 5 });
  const json = lib.calibrate(walk.recording, {}).calibrationJson;
  assert.throws(() => lib.importFiles([{ name: 'walk.calibration.json', bytes: json }]), (e) => e.code === 'UNKNOWN_FORMAT' && /this is a calibration \(parameters JSON\), not a recording/.test(e.message));
  assert.throws(() => lib.inspectCsv({ name: 'walk.calibration.json', bytes: json }), (e) => e.code === 'UNKNOWN_FORMAT' && /JSON/.test(e.message));
});

test('simulate extraRestPoses: rests on other faces first, and no ONE_POSE advice then', () => {
  const plain = lib.simulate('phone_check', { seed: 3, duration: 4 });
  const posed = lib.simulate('phone_check', { seed: 3, duration: 4, extraRestPoses: 3 });
  assert.equal(plain.truth.scenarioStartS, 0);
  assert.equal(posed.truth.scenarioStartS, 28);
  assert.equal(posed.recording.length, plain.recording.length + 2800);
  const advice = (sim) => lib.calibrate(sim.recording, {}).summary.warnings.find((w) => w.code === 'ONE_POSE');
  assert.match(advice(plain)?.message ?? '', /all in one pose/);
  assert.equal(advice(posed), undefined);
  assert.throws(() => lib.simulate('phone_check', { extraRestPoses: 5 }), (e) => e.code === 'INVALID_OPTIONS' && /extraRestPoses/.test(e.message));
  assert.throws(() => lib.simulate('phone_check', { extraRestPoses: 1.5 }), (e) => e.code === 'INVALID_OPTIONS');
});

test('a misspelt or unknown field is an error naming it, everywhere a plain object is read', () => {
  // Ignored, `gravty` would leave standard gravity in use without a word.
  const walk = lib.simulate('torso_walk', { seed: 1, duration: 10 });
  const misspelt = [
    [() => lib.calibrate(walk.recording, { gravty: 9.81 }), /^options\.gravty: unknown field `gravty` — did you mean `gravity`\?/],
    [() => lib.validateOptions({ earth_field: { magnitude_ut: 49.8, inclination: 68 } }), /^options\.earth_field\.inclination: unknown field .*did you mean `inclination_deg`\?/],
    [() => lib.validateOptions({ loop_closures: [{ t_a: 1, t_b: 9, sigma: 0.1 }] }), /^options\.loop_closures\[0\]\.sigma: unknown field .*did you mean `sigma_m`\?/],
    [() => lib.earthFieldAt({ lat: 52.5, lon_deg: 13.3, date: '2026-01-01' }), /^place\.lat: unknown field/],
    [() => lib.importFiles([{ name: 'a.csv', bytes: 't,ax\n' }], { mapping: { acc_xx: 'ax' } }), /^import options\.mapping\.acc_xx: unknown field .*did you mean `acc_x`\?/],
  ];
  // objects read field by field: the same words
  const t = [0, 0.01, 0.02];
  const still = { t, acc: [0, 0, 9.81, 0, 0, 9.81, 0, 0, 9.81], gyr: new Float64Array(9) };
  misspelt.push(
    [() => lib.simulate('torso_walk', { seed: 1, duration_s: 10 }), /^simulate options\.duration_s: unknown field `duration_s` — did you mean `duration`\?/],
    [() => lib.Recording.fromArrays({ ...still, magnetometer: new Float64Array(9) }), /^input\.magnetometer: unknown field .*expected one of `t`, `acc`, `gyr`, `mag`/],
    [() => lib.Recording.fromArrays(still, { gyro: 'deg/s' }), /^units\.gyro: unknown field `gyro` — did you mean `gyr`\?/],
    [() => lib.Recording.fromStreams({ acc: { t, values: still.acc }, gyr: { t, values: still.gyr }, rate_hz: 100 }), /^input\.rate_hz: unknown field .*did you mean `rateHz`\?/],
    [() => lib.Recording.fromStreams({ acc: { t, values: still.acc, timeunit: 'ms' }, gyr: { t, values: still.gyr } }), /^input\.acc\.timeunit: unknown field .*did you mean `timeUnit`\?/],
    [() => lib.Recording.fromStreams({ acc: { t, values: still.acc }, gyr: { t, values: still.gyr }, units: { time: 'ms' } }), /^input\.units\.time: unknown field/],
    [() => lib.Recording.fromDeviceMotion([], { accelerationsign: -1 }), /^input\.accelerationsign: unknown field .*did you mean `accelerationSign`\?/],
    [() => lib.evaluate(walk.recording, walk.refCsv, { gravty: 9.81 }), /^evaluate options\.gravty: unknown field .*did you mean `gravity`\?/],
    [() => lib.trivialBaseline(walk.recording, { gravty: 9.81 }), /^trivialBaseline options\.gravty: unknown field/],
    // a gravity no calibration would accept (R5: evaluate scored with 12 m/s² without a word)
    [() => lib.evaluate(walk.recording, walk.refCsv, { gravity: 12 }), /^evaluate options: `gravity` must be the local gravity in m\/s\^2 \(9\.7–9\.9\), got 12$/],
    [() => lib.trivialBaseline(walk.recording, { gravity: 1 }), /^trivialBaseline options: `gravity` must be .*got 1$/],
  );
  for (const [f, re] of misspelt) {
    assert.throws(f, (e) => e.code === 'INVALID_OPTIONS' && re.test(e.message) && e.line === undefined, f.toString());
  }
  // what the defaults hold is accepted back as it is
  assert.deepEqual(lib.validateOptions(lib.defaultOptions()), lib.defaultOptions());
});

test('parseOptions: an options file\'s text, with the line and column of what is wrong', () => {
  assert.equal(lib.parseOptions('{"gravity": 9.81}').gravity, 9.81);
  assert.deepEqual(lib.parseOptions('{}'), lib.defaultOptions());
  assert.throws(
    () => lib.parseOptions('{\n  "gravity": 9.81,\n  "rest": {"min_duration": 1}\n}'),
    (e) => e.code === 'INVALID_OPTIONS' && e.line === 3 && e.column > 0 && /did you mean `min_duration_s`/.test(e.message),
  );
  assert.throws(() => lib.parseOptions('{"gravity": 98}'), (e) => e.code === 'INVALID_OPTIONS' && /gravity/.test(e.message));
  assert.throws(() => lib.parseOptions({ gravity: 9.81 }), (e) => e.code === 'INVALID_OPTIONS' && /JSON text/.test(e.message));
});

test('an argument of the wrong kind is an error saying so, not ignored or misread', () => {
  const walk = lib.simulate('torso_walk', { seed: 1, duration: 10 });
  const wrong = [
    // each was ignored (the defaults ran) or misread
    [() => lib.simulate('torso_walk', 5), /^simulate options must be an object \{seed, .*\}, got a number$/],
    [() => lib.trivialBaseline(walk.recording, 'g'), /^trivialBaseline options must be an object \{gravity\}, got a string$/],
    [() => lib.evaluate(walk.recording, walk.refCsv, [1]), /^evaluate options must be an object .*got an array$/],
    [() => lib.calibrate(walk.recording, null, 'progress'), /^calibrate: onProgress \(its third argument\) must be a function \(or omitted\), got a string \('progress'\)$/],
    // String(5) was read as a one-line CSV named reference.csv
    [() => lib.evaluate(walk.recording, 5), /^evaluate: referenceCsv \(its second argument\) must be the reference's CSV text \(a string\), got the number 5$/],
    // each names the function, the argument and what it was given
    [() => lib.calibrate(5), /^calibrate: its first argument: expected a Recording .*, got the number 5$/],
    [() => lib.calibrate(walk.recording, 'x'), /^calibrate: options \(its second argument\) must be an object \(or omitted\), got a string \('x'\)$/],
    // an array was read as options ("option `gravity` must be … got 1")
    [() => lib.calibrate(walk.recording, [1]), /^calibrate: options \(its second argument\) must be an object \(or omitted\), got an array of 1$/],
    [() => lib.apply('{}', null), /^apply: its second argument: expected a Recording .*, got null$/],
    [() => lib.importFiles('a.csv'), /^importFiles: its first argument must be an array of files \{name, bytes\}, got a string \('a\.csv'\)$/],
    [() => lib.importFiles([], 7), /^importFiles: options \(its second argument\) must be an object \(or omitted\), got the number 7$/],
    [() => lib.toCalibratedCsv(new Uint8Array(3)), /^toCalibratedCsv: its argument \(a result or a Recording\): expected a Recording .*, got a Uint8Array$/],
    [() => lib.toCalibrationJson({ a: 1 }), /^toCalibrationJson: its argument must be a calibration result \(from calibrate\), got an object \{a\}$/],
    [() => lib.toCalibratedCsvChunks(walk.recording, { rows: 0 }), /^toCalibratedCsvChunks: options\.rows must be a whole number of rows per piece, at least 1, got the number 0$/],
    [() => lib.toTrajectoryCsvChunks({}, { row: 5 }), /^toTrajectoryCsvChunks: unknown option 'row' \(expected unixTimeOriginS, rows\)$/],
    // JSON.stringify turns NaN into null
    [() => lib.calibrate(walk.recording, { gravity: NaN }), /^options\.gravity: invalid type: null, expected a number \(a NaN, an Infinity or undefined in JavaScript becomes null\)$/],
  ];
  for (const [f, re] of wrong) assert.throws(f, (e) => e.code === 'INVALID_OPTIONS' && re.test(e.message), f.toString());
  // a number reached the glue's string copy and trapped (INTERNAL, memory access out of bounds)
  assert.throws(() => lib.parseCalibration(5), (e) => e.code === 'INVALID_CALIBRATION' && /^parseCalibration: its argument must be a calibration's JSON text \(a string\), got the number 5$/.test(e.message));
  assert.equal(lib.version().length > 0, true); // the instance is still usable
  // a calibration object with a NaN: no line and column of a text the caller never wrote
  const res = lib.calibrate(walk.recording, { max_iterations: 3 });
  const cal = structuredClone(res.calibration);
  cal.model.x[0] = NaN;
  assert.throws(() => lib.apply(cal, walk.recording), (e) => e.code === 'INVALID_CALIBRATION' && e.line === undefined && /becomes null/.test(e.message) && !/line 1/.test(e.message));
  assert.throws(() => lib.apply(42, walk.recording), (e) => e.code === 'INVALID_CALIBRATION' && /its JSON text or its object/.test(e.message));
  // the object itself still applies, as its text does
  assert.deepEqual(lib.apply(res.calibration, walk.recording).acc, lib.apply(res.calibrationJson, walk.recording).acc);
});

// ---- the documented defaults of index.d.ts against the runtime (they had drifted: every
// prior sigma was documented 2–4× too large)

/** `{ InterfaceName: { field: { type, doc } } }` of every `export interface` in a .d.ts. */
function dtsInterfaces(text) {
  const out = {};
  for (const m of text.matchAll(/(?:\/\*\*((?:[^*]|\*(?!\/))*)\*\/\s*)?export interface (\w+)[^{]*\{([\s\S]*?)\n\}/g)) {
    const fields = {};
    for (const f of m[3].matchAll(/(?:\/\*\*((?:[^*]|\*(?!\/))*)\*\/\s*)?(\w+)(\??):\s*([^;]+);/g)) {
      fields[f[2]] = { optional: f[3] === '?', type: f[4].trim(), doc: (f[1] || '').replace(/\s*\n\s*\*\s?/g, ' ').trim() };
    }
    out[m[2]] = { doc: (m[1] || '').replace(/\s*\n\s*\*\s?/g, ' ').trim(), fields };
  }
  return out;
}

/** The value after `Default` in a doc comment (`Default 0.2.`, `Default [0.01, 0.1].`, `All default true`). */
function documentedDefault(doc) {
  const m = /\b[Dd]efault:?\s+(\[[^\]]*\]|true|false|null|-?\d[\d.]*(?:e[+-]?\d+)?)/.exec(doc);
  if (!m) return undefined;
  return JSON.parse(m[1].replace(/\.$/, '').replace(/^(-?)\./, '$10.'));
}

test('every default documented in index.d.ts is what defaultOptions() returns', async () => {
  const { readFileSync } = await import('node:fs');
  const dts = dtsInterfaces(readFileSync(new URL('../../js/index.d.ts', import.meta.url), 'utf8'));
  assert.ok(dts.CalibrationOptions && dts.PriorSigmas && dts.InstabilityOptions, 'the parser finds the option interfaces');
  const checked = [];
  const undocumented = [];
  // Walk the interfaces from CalibrationOptions, following fields typed by another interface.
  const walk = (iface, actual, path) => {
    const interfaceDefault = documentedDefault(dts[iface].doc);
    for (const [name, { optional, type, doc }] of Object.entries(dts[iface].fields)) {
      const p = path ? `${path}.${name}` : name;
      const sub = type.replace(/\s*\|\s*null$/, '');
      const value = actual[name];
      if (dts[sub] && sub !== 'Calibration') {
        if (value && typeof value === 'object') walk(sub, value, p);
        continue;
      }
      const documented = documentedDefault(doc) ?? interfaceDefault;
      if (documented === undefined) {
        // (a required field has no default)
        if (optional && value !== null && typeof value !== 'object') undocumented.push(`${p} = ${value}`);
        continue;
      }
      assert.deepEqual(value, documented, `index.d.ts documents ${p} default ${JSON.stringify(documented)}, defaultOptions() has ${JSON.stringify(value)}`);
      checked.push(p);
    }
  };
  walk('CalibrationOptions', lib.defaultOptions(), '');
  // earth_field is null by default; its tolerances' defaults show once it is given.
  walk('EarthField', lib.validateOptions({ earth_field: { magnitude_ut: 50, inclination_deg: 60 } }).earth_field, 'earth_field');
  assert.deepEqual(undocumented, [], 'every scalar option has its default documented');
  for (const p of ['gravity', 'prior_sigma.b_a', 'prior_sigma.o_m', 'prior_sigma.G_g', 'instability.gyr_bias', 'instability.acc_bias', 'rest.window_s', 'glrt.p_value', 'estimate.D_m', 'mag_spans_s', 'earth_field.inclination_tolerance_deg']) {
    assert.ok(checked.includes(p), `${p} was checked (${checked.length} checked)`);
  }
  assert.ok(checked.length >= 45, `${checked.length} documented defaults checked`);
});

/** The string literals of `export type Name = 'a' | 'b' …;` in index.d.ts. */
async function dtsUnion(name) {
  const { readFileSync } = await import('node:fs');
  const text = readFileSync(new URL('../../js/index.d.ts', import.meta.url), 'utf8');
  const m = new RegExp(`export type ${name} =([^;]+);`).exec(text);
  assert.ok(m, `index.d.ts declares type ${name}`);
  return [...m[1].matchAll(/'([^']+)'/g)].map((x) => x[1]);
}

test('the declared Stage, BlockName and SensorModel are what the library emits', async () => {
  const stages = await dtsUnion('Stage');
  const blocks = await dtsUnion('BlockName');
  // A strong dipole makes the GLRT run a round: every stage shows.
  const sim = lib.simulate('torso_walk', { seed: 2, duration: 20, strongDipole: true });
  const seen = [];
  const res = lib.calibrate(sim.recording, { max_iterations: 10 }, (p) => {
    if (!seen.includes(p.stage)) seen.push(p.stage);
  });
  assert.ok(res.summary.glrt_rounds >= 1, 'a GLRT round ran');
  assert.deepEqual([...seen].sort(), [...stages].sort(), `stages emitted ${seen} vs declared ${stages}`);
  assert.equal(seen.at(-1), 'done');
  const distinct = (xs) => [...new Set(xs)];
  assert.deepEqual(distinct(lib.parameterInfo().map((p) => p.block)), blocks, 'parameterInfo blocks, in order');
  assert.deepEqual(distinct(res.parameters.map((p) => p.block)), blocks);
  assert.deepEqual(distinct(sim.truth.parameters.map((p) => p.block)), blocks);
  // SensorModel is { x: number[] } and nothing else.
  for (const model of [res.calibration.model, sim.truth.model, lib.parseCalibration(res.calibrationJson).model]) {
    assert.deepEqual(Object.keys(model), ['x']);
    assert.ok(Array.isArray(model.x) && model.x.length === 42 && model.x.every(Number.isFinite));
  }
});

test('Recording.fromData: a JSON round trip, plain arrays, and the typed-array fast path', () => {
  const sim = shortSim();
  const rec = lib.Recording.fromStreams({
    acc: { t: sim.recording.t, values: sim.recording.acc },
    gyr: { t: sim.recording.t, values: sim.recording.gyr },
    mag: { t: sim.recording.t.filter((_, i) => i % 2 === 0), values: sim.recording.mag.filter((_, i) => i % 6 < 3) },
  });
  assert.ok(rec.warnings.length > 0, 'a warning to carry through');
  const data = rec.toData();
  const back = lib.Recording.fromData(JSON.parse(JSON.stringify(data)));
  assert.ok(back instanceof lib.Recording);
  for (const k of ['t', 'acc', 'gyr', 'mag']) {
    assert.ok(back[k] instanceof Float64Array, `${k} is a Float64Array`);
    assert.equal(back[k].length, data[k].length);
    assert.equal(maxDiff(back[k], data[k]), 0, `${k} exactly (JSON keeps doubles)`);
  }
  assert.deepEqual(back.warnings, rec.warnings);
  assert.equal(lib.calibrate(back, { max_iterations: 3 }).parameters.length, 42);
  // 6-DoF, from plain arrays.
  const six = lib.Recording.fromData({ t: Array.from(data.t), acc: Array.from(data.acc), gyr: Array.from(data.gyr), mag: null });
  assert.ok(six.t instanceof Float64Array && six.acc instanceof Float64Array && six.mag === null && !six.hasMag);
  assert.deepEqual(six.warnings, []);
  // Float64Arrays are kept, not copied.
  assert.equal(lib.Recording.fromData(data).t, data.t);
  // Still validated: a value lost in JSON (NaN → null) names its sample; a hole in the keys, the field.
  const bad = JSON.parse(JSON.stringify({ ...data, gyr: data.gyr.map((v, i) => (i === 31 ? NaN : v)) }));
  const e = expectCode(assert, () => lib.Recording.fromData(bad), 'NON_FINITE');
  assert.equal(e.sample, 10);
  const holed = JSON.parse(JSON.stringify(data));
  delete holed.acc['5'];
  assert.match(expectCode(assert, () => lib.Recording.fromData(holed), 'INVALID_OPTIONS').message, /`acc`/);
  expectCode(assert, () => lib.Recording.fromData(null), 'INVALID_OPTIONS');
});

// ---- the string-literal types of index.d.ts against the sources that emit them (they were
// plain `string`; a code added in Rust must be added to the declarations)

test('the declared WarningCode, Termination, Stage, FactorKind, ParameterName/Unit and Scenario are what the library emits', async () => {
  const { readFileSync, readdirSync } = await import('node:fs');
  const { join } = await import('node:path');
  const { ROOT } = await import('./helpers.mjs');
  const files = (dir, ext) =>
    readdirSync(join(ROOT, dir), { recursive: true })
      .filter((f) => f.endsWith(ext))
      .map((f) => readFileSync(join(ROOT, dir, f), 'utf8'));
  const rust = files('src', '.rs');
  const js = files('js', '.js');
  const found = (texts, re) => [...new Set(texts.flatMap((t) => [...t.matchAll(re)].map((m) => m[1])))].sort();
  // The strings of a Rust `string_enum!` (`Variant => "string",` lines inside `pub enum Name {`).
  const enumStrings = (name) => {
    const blocks = rust.flatMap((t) => [...t.matchAll(new RegExp(`pub enum ${name} \\{([\\s\\S]*?)\\n\\s*\\}`, 'g'))].map((m) => m[1]));
    assert.equal(blocks.length, 1, `one enum ${name} in src/`);
    return [...blocks[0].matchAll(/^\s*\w+ => "([^"]+)",$/gm)].map((m) => m[1]).sort();
  };
  // Rust's warnings have a `WarningCode`; the JS layer builds `{ code: '…', … }`.
  const codes = [...new Set([...enumStrings('WarningCode'), ...found(js, /\bcode: '([A-Z_]+)'/g)])].sort();
  assert.ok(codes.includes('ONE_POSE') && codes.includes('RESAMPLED') && codes.includes('EVENTS_DROPPED'), codes.join(' '));
  assert.deepEqual([...(await dtsUnion('WarningCode'))].sort(), codes, "WarningCode lists exactly Rust's WarningCode and the codes the JS layer builds");
  // The solver's `Termination`.
  const terms = enumStrings('Termination');
  assert.ok(terms.length >= 4, terms.join(' | '));
  assert.deepEqual([...(await dtsUnion('Termination'))].sort(), terms);
  const sim = lib.simulate('torso_walk', { seed: 4, duration: 8 });
  const res = lib.calibrate(sim.recording, { max_iterations: 4 });
  assert.ok(terms.includes(res.summary.termination), res.summary.termination);
  // Progress stages (`Stage`) and what a heading is referred to (`Heading`).
  assert.deepEqual([...(await dtsUnion('Stage'))].sort(), enumStrings('Stage'));
  assert.deepEqual([...(await dtsUnion('Heading'))].sort(), enumStrings('Heading'));
  assert.ok(enumStrings('Heading').includes(res.trajectory.heading), res.trajectory.heading);
  // FactorKind::name(): `FactorKind::Gravity => "gravity"`.
  const kinds = found(rust, /FactorKind::\w+ => "(\w+)"/g);
  assert.deepEqual([...(await dtsUnion('FactorKind'))].sort(), kinds);
  for (const k of Object.keys(res.summary.factor_counts)) assert.ok(kinds.includes(k), k);
  // Names and units of the 42 parameters, in order.
  const info = lib.parameterInfo();
  assert.deepEqual(await dtsUnion('ParameterName'), info.map((p) => p.name));
  assert.deepEqual([...(await dtsUnion('ParameterUnit'))].sort(), [...new Set(info.map((p) => p.unit))].sort());
  assert.deepEqual(res.parameters.map((p) => p.name), info.map((p) => p.name));
  assert.deepEqual(await dtsUnion('Scenario'), lib.scenarios());
});

test('toTrajectoryCsv / toGeoJson keep an absolute time with options.unixTimeOriginS, and check the options', () => {
  const sim = lib.simulate('torso_walk', { seed: 2, duration: 10 });
  const res = lib.calibrate(sim.recording);
  const csv = lib.toTrajectoryCsv(res, { unixTimeOriginS: 1.7e9 }).trim().split('\n');
  assert.ok(csv[0].endsWith(',mag_weight,t_unix_s'), csv[0]);
  const row = csv[csv.length - 1].split(',');
  assert.ok(Math.abs(Number(row.at(-1)) - 1.7e9 - Number(row[0])) < 1e-3, csv.at(-1));
  assert.ok(lib.toTrajectoryCsv(res).split('\n')[0].endsWith(',mag_weight'), 'no column without it');
  assert.ok(lib.toTrajectoryCsv(res, { unixTimeOriginS: null }).split('\n')[0].endsWith(',mag_weight'));
  const geo = lib.toGeoJson(res, null, { unixTimeOriginS: 1.7e9 });
  assert.ok(geo.includes('"t_start_unix_s":1700000000'), geo.slice(0, 400));
  assert.throws(() => lib.toTrajectoryCsv(res, { unixTime: 1 }), (e) => e.code === 'INVALID_OPTIONS' && /unknown option 'unixTime'/.test(e.message));
  assert.throws(() => lib.toGeoJson(res, null, 5), (e) => e.code === 'INVALID_OPTIONS' && /must be an object/.test(e.message));
  // a trajectory's heading is one of the three the library writes
  const north = { ...res, trajectory: { ...res.trajectory, heading: 'north' } };
  for (const f of [() => lib.toGeoJson(north), () => lib.toTrajectoryCsv(north)]) {
    assert.throws(f, (e) => e.code === 'INVALID_OPTIONS' && /trajectory\.heading is `north`: it must be one of absolute, local, relative/.test(e.message));
  }
  assert.throws(() => lib.toTrajectoryCsv(res, { unixTimeOriginS: NaN }), (e) => e.code === 'INVALID_OPTIONS' && /timeOriginUnixS must be a finite number/.test(e.message));
});

test('the CSV exports in pieces join to the bytes of the whole-text exports', () => {
  const sim = lib.simulate('torso_walk', { seed: 2, duration: 12 });
  const r = lib.calibrate(sim.recording, {});
  const n = r.corrected.length;
  for (const rows of [undefined, 1, 7, n - 1, n, n + 5]) {
    const o = rows === undefined ? undefined : { rows };
    const cal = [...lib.toCalibratedCsvChunks(r, o)];
    assert.equal(cal.join(''), lib.toCalibratedCsv(r), `calibrated, rows ${rows}`);
    assert.equal(cal.length, rows === undefined ? Math.ceil(n / 4096) : Math.ceil(n / rows));
    // one header only, in the first piece
    assert.equal(cal.filter((p) => p.includes('t_s,')).length, 1);
    const unix = { unixTimeOriginS: 1.7e9 + 0.123, ...(o ?? {}) };
    assert.equal([...lib.toTrajectoryCsvChunks(r, unix)].join(''), lib.toTrajectoryCsv(r, { unixTimeOriginS: unix.unixTimeOriginS }), `trajectory, rows ${rows}`);
    assert.equal([...lib.toTrajectoryCsvChunks(r.trajectory, o)].join(''), lib.toTrajectoryCsv(r.trajectory));
  }
  // 6-DoF, a plain-data recording and a worker-shaped result (plain corrected data)
  const six = lib.simulate('torso_walk', { seed: 3, duration: 5, withMag: false }).recording;
  assert.equal([...lib.toCalibratedCsvChunks(six, { rows: 100 })].join(''), lib.toCalibratedCsv(six));
  assert.equal([...lib.toCalibratedCsvChunks({ corrected: r.corrected.toData() }, { rows: 333 })].join(''), lib.toCalibratedCsv(r));
  // the rows are checked: sensors shorter than the time base
  const d = r.corrected.toData();
  assert.throws(() => [...lib.toCalibratedCsvChunks({ ...d, gyr: d.gyr.subarray(0, 3 * (n - 2)) }, { rows: n })], (e) => e.code === 'LENGTH_MISMATCH' && /gyr/.test(e.message));
  // fewer than 2 samples: the whole-text exporter's error
  assert.throws(() => lib.toCalibratedCsvChunks({ t: [0], acc: [0, 0, 9.8], gyr: [0, 0, 0] }), (e) => e.code === 'TOO_FEW_SAMPLES');
});
