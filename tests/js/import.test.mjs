// Every importer format through the JS API: generic CSV (a BROAD file and a simulated one),
// Sensor Logger (separate files), phyphox (separate files), JSON; detection and forced formats.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, existsSync } from 'node:fs';
import { lib, shortSim, sensorLoggerFiles, phyphoxFiles, BROAD, expectCode } from './helpers.mjs';

test('generic CSV: a BROAD recording, detected from the content', { skip: !existsSync(BROAD) && 'no shared data' }, () => {
  const name = '14_undisturbed_slow_translation_with_breaks_B.imu.csv';
  const bytes = readFileSync(BROAD + name);
  const imp = lib.importFiles([{ name, bytes }]);
  assert.equal(imp.format, 'generic_csv');
  assert.ok(imp.recording.hasMag);
  assert.equal(imp.recording.length, bytes.toString().trim().split('\n').length - 1);
  assert.ok(Math.abs(imp.recording.rateHz - 285.714) < 0.1);
  assert.ok(imp.report.length > 0);
});

test('generic CSV round trip of a simulated recording, and ArrayBuffer / string bytes', () => {
  const sim = shortSim();
  const csv = sim.recording.toCsv();
  for (const bytes of [new TextEncoder().encode(csv), new TextEncoder().encode(csv).buffer, csv]) {
    const imp = lib.importFiles([{ name: 'walk.imu.csv', bytes }]);
    assert.equal(imp.format, 'generic_csv');
    assert.equal(imp.recording.length, sim.recording.length);
    for (let i = 0; i < 300; i += 7) assert.ok(Math.abs(imp.recording.gyr[i] - sim.recording.gyr[i]) < 1e-9);
  }
});

test('generic CSV with an explicit column/unit mapping', () => {
  const sim = shortSim();
  const r = sim.recording;
  const lines = ['time_ms;ax;ay;az;wx;wy;wz'];
  for (let k = 0; k < r.length; k++) {
    const a = r.acc.subarray(3 * k, 3 * k + 3);
    const w = r.gyr.subarray(3 * k, 3 * k + 3);
    lines.push([r.t[k] * 1000, a[0] / 9.80665, a[1] / 9.80665, a[2] / 9.80665, ...Array.from(w, (x) => (x * 180) / Math.PI)].join(';'));
  }
  const imp = lib.importFiles([{ name: 'custom.csv', bytes: lines.join('\n') }], {
    format: 'generic_csv',
    mapping: { t: 'time_ms', acc_x: 1, acc_y: 2, acc_z: 3, gyr_x: 'wx', gyr_y: 'wy', gyr_z: 'wz', time_unit: 'ms', acc_unit: 'g', gyr_unit: 'dps' },
  });
  assert.equal(imp.recording.hasMag, false);
  assert.ok(Math.abs(imp.recording.acc[2] - r.acc[2]) < 1e-9);
  assert.ok(Math.abs(imp.recording.gyr[5] - r.gyr[5]) < 1e-9);
});

test('Sensor Logger (Android, separate files): raw streams preferred, platform read', () => {
  const sim = shortSim();
  const files = sensorLoggerFiles(sim.recording);
  // Android's Accelerometer.csv has gravity removed: it must not be used.
  files.push({ name: 'Accelerometer.csv', bytes: 'time,seconds_elapsed,z,y,x\n1700000000123000000,0,0.01,0.02,0.03\n1700000000133000000,0.01,0.01,0.02,0.03\n' });
  const imp = lib.importFiles(files);
  assert.equal(imp.format, 'sensor_logger');
  assert.equal(imp.platform, 'android');
  assert.ok(imp.recording.hasMag);
  const g = Math.hypot(imp.recording.acc[0], imp.recording.acc[1], imp.recording.acc[2]);
  assert.ok(g > 9 && g < 10.6, `total acceleration used (|f| = ${g})`);
  assert.ok(imp.recording.length > 0.9 * sim.recording.length);
  const forced = lib.importFiles(sensorLoggerFiles(sim.recording), { format: 'sensor_logger' });
  assert.equal(forced.format, 'sensor_logger');
});

test('phyphox (separate files): detected, magnetometer at half rate resampled', () => {
  const sim = shortSim();
  const imp = lib.importFiles(phyphoxFiles(sim.recording));
  assert.equal(imp.format, 'phyphox');
  assert.ok(imp.recording.hasMag);
  const k = 500;
  // Same time base here (no offsets): values agree with the simulation.
  const j = Math.round((imp.recording.t[k] - sim.recording.t[0]) * 100);
  assert.ok(Math.abs(imp.recording.gyr[3 * k] - sim.recording.gyr[3 * j]) < 1e-3);
});

test('JSON form of the typed-array input ([x,y,z] triples and per-axis objects)', () => {
  const r = shortSim().recording;
  const tri = (v) => Array.from({ length: v.length / 3 }, (_, i) => [v[3 * i], v[3 * i + 1], v[3 * i + 2]]);
  const axes = (v) => ({ x: tri(v).map((a) => a[0]), y: tri(v).map((a) => a[1]), z: tri(v).map((a) => a[2]) });
  const imp = lib.importFiles([{ name: 'rec.json', bytes: JSON.stringify({ t: Array.from(r.t), acc: tri(r.acc), gyr: tri(r.gyr), mag: axes(r.mag) }) }]);
  assert.equal(imp.format, 'json');
  assert.equal(imp.recording.length, r.length);
  assert.ok(Math.abs(imp.recording.mag[4] - r.mag[4]) < 1e-9);
  // Flat interleaved arrays are not the JSON form: a PARSE error naming the sample.
  const e = expectCode(assert, () => lib.importFiles([{ name: 'flat.json', bytes: JSON.stringify({ t: Array.from(r.t), acc: Array.from(r.acc), gyr: Array.from(r.gyr) }) }]), 'PARSE');
  assert.equal(e.file, 'flat.json');
});

test('forcing the wrong format fails with a code, unknown format names are rejected', () => {
  const csv = shortSim().recording.toCsv();
  expectCode(assert, () => lib.importFiles([{ name: 'x.csv', bytes: csv }], { format: 'json' }), 'PARSE');
  const e = expectCode(assert, () => lib.importFiles([{ name: 'x.csv', bytes: csv }], { format: 'xlsx' }), 'INVALID_OPTIONS');
  assert.match(e.message, /sensor_logger/);
});
