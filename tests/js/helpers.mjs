// Shared helpers of the JS tests.
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { join, sep } from 'node:path';
import * as lib from '../../js/index.js';

export const ROOT = fileURLToPath(new URL('../../', import.meta.url));
export const CLI = fileURLToPath(new URL('../../bin/imu-selfcal.mjs', import.meta.url));
/** The BROAD recordings' directory (with a trailing separator): `$IMU_SELFCAL_BROAD_DIR`, else
 * `../shared/data/broad/` next to the repository, as for the Rust tests. */
export const BROAD = process.env.IMU_SELFCAL_BROAD_DIR
  ? join(process.env.IMU_SELFCAL_BROAD_DIR, sep)
  : fileURLToPath(new URL('../../../shared/data/broad/', import.meta.url));

await lib.init();
export { lib };

let cached = null;
/** A short simulated walk (cached: several tests use it). */
export function shortSim() {
  if (!cached) cached = lib.simulate('torso_walk', { seed: 7, duration: 10 });
  return cached;
}

/** Expect fn() to throw an Error with this code; returns the error. */
export function expectCode(assert, fn, code) {
  let err = null;
  try {
    fn();
  } catch (e) {
    err = e;
  }
  assert.ok(err, `expected an error with code ${code}, nothing was thrown`);
  assert.ok(err instanceof Error, 'an Error instance');
  assert.equal(err.code, code, `code of: ${err.message}`);
  assert.ok(err.message.length > 10, 'a message that says something');
  return err;
}

const EPOCH_NS = 1700000000123000000n;
/** Sensor Logger CSV (`time,seconds_elapsed,z,y,x`) of every `step`-th sample, shifted by `off` s. */
export function sensorLoggerCsv(t, v, step, off, scale = 1) {
  const lines = ['time,seconds_elapsed,z,y,x'];
  for (let k = 0; k < t.length; k += step) {
    const s = t[k] + off;
    const ns = EPOCH_NS + BigInt(Math.round(s * 1e9));
    lines.push(`${ns},${s.toFixed(9)},${v[3 * k + 2] * scale},${v[3 * k + 1] * scale},${v[3 * k] * scale}`);
  }
  return lines.join('\n') + '\n';
}

export function sensorLoggerMetadata(platform) {
  return (
    'version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,device id,sensors,sampleRateMs\n' +
    `3,Test Phone,1700000000123,2023-11-14_22-13-20,Europe/Berlin,${platform},1.31.2,abc123,"Accelerometer|Gyroscope|Magnetometer",10\n`
  );
}

/** The files of a Sensor Logger (Android) export of a recording. */
export function sensorLoggerFiles(rec) {
  return [
    { name: 'TotalAcceleration.csv', bytes: sensorLoggerCsv(rec.t, rec.acc, 1, 0.002) },
    { name: 'GyroscopeUncalibrated.csv', bytes: sensorLoggerCsv(rec.t, rec.gyr, 1, 0.004) },
    { name: 'MagnetometerUncalibrated.csv', bytes: sensorLoggerCsv(rec.t, rec.mag, 2, 0) },
    { name: 'Metadata.csv', bytes: sensorLoggerMetadata('android') },
  ];
}

export function phyphoxCsv(t, v, names, step) {
  const lines = [`"Time (s)","${names[0]}","${names[1]}","${names[2]}"`];
  for (let k = 0; k < t.length; k += step) {
    lines.push([t[k], v[3 * k], v[3 * k + 1], v[3 * k + 2]].map((x) => x.toExponential(9)).join(','));
  }
  return lines.join('\n') + '\n';
}

/** The files of a phyphox CSV export (one file per sensor) of a recording. */
export function phyphoxFiles(rec) {
  return [
    { name: 'Accelerometer.csv', bytes: phyphoxCsv(rec.t, rec.acc, ['Acceleration x (m/s^2)', 'Acceleration y (m/s^2)', 'Acceleration z (m/s^2)'], 1) },
    { name: 'Gyroscope.csv', bytes: phyphoxCsv(rec.t, rec.gyr, ['Gyroscope x (rad/s)', 'Gyroscope y (rad/s)', 'Gyroscope z (rad/s)'], 1) },
    { name: 'Magnetometer.csv', bytes: phyphoxCsv(rec.t, rec.mag, ['Magnetic field x (µT)', 'Magnetic field y (µT)', 'Magnetic field z (µT)'], 2) },
  ];
}

/** Run the CLI; returns {status, stdout, stderr}. */
export function cli(args, opts = {}) {
  const r = spawnSync(process.execPath, [CLI, ...args], { encoding: 'utf8', timeout: 240000, ...opts });
  return { status: r.status, stdout: r.stdout, stderr: r.stderr };
}

/** Max |a - b| over two arrays. */
export function maxDiff(a, b) {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}
