// The CLI, spawned as a user would run it.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, writeFileSync, existsSync, mkdirSync, statSync, copyFileSync, linkSync, readdirSync, rmSync, symlinkSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { lib, cli, BROAD, sensorLoggerFiles, phyphoxFiles } from './helpers.mjs';

const CAL_HEADER = 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps,mag_x_uT,mag_y_uT,mag_z_uT';
const TRAJ_HEADER = 't_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,vel_x_mps,vel_y_mps,vel_z_mps,rest,mag_weight';
const dir = mkdtempSync(join(tmpdir(), 'imu-selfcal-cli-'));
const lines = (f) => readFileSync(f, 'utf8').trim().split('\n');

test('simulate writes the recording, <stem>.ref.csv and <stem>.truth.json', () => {
  const out = join(dir, 'walk.imu.csv');
  const r = cli(['simulate', 'torso_walk', '--seed', '4', '--duration', '10', '--rate', '100', '--out', out]);
  assert.equal(r.status, 0, r.stderr);
  const rec = lines(out);
  assert.equal(rec[0], CAL_HEADER);
  assert.equal(rec.length - 1, 2001, '(5 + 10 + 5) s at 100 Hz + 1');
  const ref = lines(join(dir, 'walk.ref.csv'));
  assert.equal(ref[0], 't_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement');
  assert.equal(ref.length, rec.length);
  const truth = JSON.parse(readFileSync(join(dir, 'walk.truth.json'), 'utf8'));
  assert.equal(truth.parameters.length, 42);
  assert.equal(truth.parameters[0].name, 'b_a.x');
  assert.ok(truth.parameters.some((p) => p.value !== 0));
});

test('calibrate writes the four files with exact headers, one row per input sample; --json; evaluate', () => {
  const src = join(dir, 'walk.imu.csv');
  const out = join(dir, 'walk-out');
  const r = cli(['calibrate', src, '--out', out, '--json']);
  assert.equal(r.status, 0, r.stderr);
  const j = JSON.parse(r.stdout);
  assert.equal(j.format, 'generic_csv');
  assert.equal(j.parameters.length, 42);
  assert.equal(r.stderr, '', 'no progress bar when stderr is not a TTY');
  const cal = lines(join(out, 'calibrated.csv'));
  assert.equal(cal[0], CAL_HEADER);
  assert.equal(cal.length, 2002);
  const traj = lines(join(out, 'trajectory.csv'));
  assert.equal(traj[0], TRAJ_HEADER);
  assert.equal(traj.length, 2002);
  assert.equal(JSON.parse(readFileSync(join(out, 'trajectory.geojson'), 'utf8')).type, 'FeatureCollection');
  const calJson = readFileSync(join(out, 'calibration.json'), 'utf8');
  assert.equal(lib.parseCalibration(calJson).parameters.length, 42);

  const ev = cli(['evaluate', join(out, 'calibrated.csv'), join(dir, 'walk.ref.csv')]);
  assert.equal(ev.status, 0, ev.stderr);
  assert.match(ev.stdout, /orientation RMSE/);
  assert.match(ev.stdout, /position error after 10 s/);
  const evj = cli(['evaluate', join(out, 'calibrated.csv'), join(dir, 'walk.ref.csv'), '--json']);
  const raw = cli(['evaluate', src, join(dir, 'walk.ref.csv'), '--json']);
  const mc = JSON.parse(evj.stdout).metrics;
  const mr = JSON.parse(raw.stdout).metrics;
  assert.ok(mc.orientation_rmse_deg < mr.orientation_rmse_deg, `calibrated ${mc.orientation_rmse_deg} vs raw ${mr.orientation_rmse_deg}`);
  // The navigation's orientation, from the trajectory.csv beside calibrated.csv: the same
  // figures as the library gives for the calibration's own trajectory (to print precision).
  assert.match(ev.stdout, /navigation orientation RMSE, total/);
  assert.match(ev.stdout, /navigation orientation from .*trajectory\.csv/);
  const res = lib.calibrate(lib.importFiles([{ name: 'walk.imu.csv', bytes: readFileSync(src) }]).recording, {});
  const direct = lib.evaluate(res.corrected, readFileSync(join(dir, 'walk.ref.csv'), 'utf8'), { trajectory: res.trajectory });
  assert.ok(Math.abs(mc.fused_total_deg - direct.fused_total_deg) < 1e-4, `${mc.fused_total_deg} vs ${direct.fused_total_deg}`);
  for (const k of ['fused_heading_deg', 'fused_inclination_deg']) assert.ok(mc[k] >= 0 && mc[k] <= mc.fused_total_deg + 1e-9, k);
  assert.equal(mr.fused_total_deg, undefined, 'no trajectory beside the raw file: no navigation figure');
  // A trajectory file that is not one: its line and column.
  const badTraj = join(dir, 'bad-trajectory.csv');
  writeFileSync(badTraj, readFileSync(join(out, 'trajectory.csv'), 'utf8').replace(/\n([^,\n]*),([^,\n]*),/, '\n$1,oops,'));
  const bt = cli(['evaluate', join(out, 'calibrated.csv'), join(dir, 'walk.ref.csv'), '--trajectory', badTraj]);
  assert.equal(bt.status, 1);
  assert.match(bt.stderr, /PARSE: .*bad-trajectory\.csv, line 2, column 2 \('qw'\): not a number: 'oops'/);
  // signals of another length beside that trajectory.csv: it is not theirs, and not used (the
  // evaluation failed on it)
  const shortSig = join(out, 'short.csv');
  writeFileSync(shortSig, cal.slice(0, 1501).join('\n') + '\n');
  const sh = cli(['evaluate', shortSig, join(dir, 'walk.ref.csv')]);
  assert.equal(sh.status, 0, sh.stderr);
  assert.match(sh.stdout, /note: .*trajectory\.csv has 2001 rows, the signals 1500: not theirs, not used/);

  // apply the calibration to the same file: equals calibrated.csv up to print precision.
  const applied = join(dir, 'applied.csv');
  const ap = cli(['apply', join(out, 'calibration.json'), src, '--out', applied]);
  assert.equal(ap.status, 0, ap.stderr);
  const a = lines(applied);
  assert.equal(a.length, cal.length);
  const x = a[1000].split(',').map(Number);
  const y = cal[1000].split(',').map(Number);
  for (let i = 0; i < x.length; i++) assert.ok(Math.abs(x[i] - y[i]) < 1e-9);
});

test('calibrate a Sensor Logger folder and a phyphox file set, evaluate both against the truth', () => {
  const sim = lib.simulate('phone_check', { seed: 5, duration: 8 });
  const ref = join(dir, 'phone.ref.csv');
  writeFileSync(ref, sim.refCsv);
  const sl = join(dir, 'sensorlogger');
  mkdirSync(sl, { recursive: true });
  for (const f of sensorLoggerFiles(sim.recording)) writeFileSync(join(sl, f.name), f.bytes);
  const r = cli(['calibrate', sl, '--out', join(dir, 'sl-out'), '--json']);
  assert.equal(r.status, 0, r.stderr);
  assert.equal(JSON.parse(r.stdout).format, 'sensor_logger');
  assert.equal(lines(join(dir, 'sl-out', 'calibrated.csv'))[0], CAL_HEADER);
  const evs = cli(['evaluate', join(dir, 'sl-out', 'calibrated.csv'), ref, '--json']);
  assert.equal(evs.status, 0, evs.stderr);
  const ms = JSON.parse(evs.stdout).metrics;
  assert.ok(ms.orientation_rmse_deg < 10 && ms.windows > 0, evs.stdout);

  const ph = join(dir, 'phyphox');
  mkdirSync(ph, { recursive: true });
  for (const f of phyphoxFiles(sim.recording)) writeFileSync(join(ph, f.name), f.bytes);
  const p = cli(['calibrate', ph, '--out', join(dir, 'ph-out'), '--format', 'phyphox']);
  assert.equal(p.status, 0, p.stderr);
  assert.match(p.stdout, /phyphox/);
  assert.match(p.stdout, /b_g\.x/);
  const evp = cli(['evaluate', join(dir, 'ph-out', 'calibrated.csv'), ref]);
  assert.equal(evp.status, 0, evp.stderr);
  assert.match(evp.stdout, /orientation RMSE/);
});

test('calibrate with --options; bad options file fails with a one-line reason', () => {
  const src = join(dir, 'walk.imu.csv');
  const opt = join(dir, 'opts.json');
  writeFileSync(opt, JSON.stringify({ max_iterations: 3, use_magnetometer: false }));
  const r = cli(['calibrate', src, '--out', join(dir, 'opt-out'), '--options', opt, '--json']);
  assert.equal(r.status, 0, r.stderr);
  assert.ok(JSON.parse(r.stdout).summary.iterations <= 3 * 4, 'max_iterations is per GLRT round');
  writeFileSync(opt, JSON.stringify({ gravity: 98 }));
  const bad = cli(['calibrate', src, '--out', join(dir, 'opt-out2'), '--options', opt]);
  assert.equal(bad.status, 1);
  assert.match(bad.stderr, /^imu-selfcal: INVALID_OPTIONS: .*gravity/);
  assert.equal(bad.stderr.trim().split('\n').length, 1);
  // A misspelt field is not dropped (the run would silently use the default): it is named,
  // with the file, its path and the nearest valid name, and nothing is written.
  // (in a file written over several lines: its line and column, as for a syntax error)
  writeFileSync(opt, JSON.stringify({ gravity: 9.81, rest: { min_duration: 1 } }, null, 2));
  const typo = cli(['calibrate', src, '--out', join(dir, 'opt-out3'), '--options', opt]);
  assert.equal(typo.status, 1);
  assert.ok(
    typo.stderr.startsWith(`imu-selfcal: INVALID_OPTIONS: options file ${opt}, line 4, column 18: options.rest.min_duration: unknown field \`min_duration\` — did you mean \`min_duration_s\`?`),
    typo.stderr,
  );
  assert.equal(typo.stderr.trim().split('\n').length, 1);
  assert.ok(!existsSync(join(dir, 'opt-out3')), 'no output for a refused options file');
  // A syntax error: its line and column (V8 gives a character offset)
  writeFileSync(opt, '{\n  "gravity": 9.81,\n  oops\n}\n');
  const syn = cli(['calibrate', src, '--out', join(dir, 'opt-out4'), '--options', opt]);
  assert.equal(syn.status, 1);
  assert.match(syn.stderr, new RegExp(`^imu-selfcal: INVALID_OPTIONS: options file ${opt.replace(/[.\\]/g, '\\$&')}, line 3, column 3: `), syn.stderr);
  assert.doesNotMatch(syn.stderr, /position/);
  // V8 gives no position for an unexpected character, only the text around it: found here
  writeFileSync(opt, '{\n  "gravity": 9.81,\n  "rest": {"min_duration_s": tru}\n}\n');
  const tru = cli(['calibrate', src, '--out', join(dir, 'opt-out5'), '--options', opt]);
  assert.equal(tru.status, 1);
  assert.ok(tru.stderr.startsWith(`imu-selfcal: INVALID_OPTIONS: options file ${opt}, line 3, column 33: unexpected "}", not valid JSON`), tru.stderr);
  // a byte-order mark (Notepad's) is not an error
  writeFileSync(opt, '\uFEFF{"gravity": 9.81}\n');
  const bom = cli(['calibrate', src, '--out', join(dir, 'opt-out6'), '--options', opt]);
  assert.equal(bom.status, 0, bom.stderr);
});

test('--help prints the usage, and after a command that command\'s own help; both exit 0', () => {
  const r = cli(['--help']);
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /^usage:\n {2}imu-selfcal calibrate/);
  assert.equal(r.stderr, '');
  for (const [cmd, says] of [['calibrate', /default: <stem>\.selfcal beside the input; files of an earlier run\nthere are replaced/], ['apply', /CALIBRATION_WARNINGS/], ['simulate', /Scenarios: torso_walk, phone_check,\nwrist_walk/], ['evaluate', /Writes nothing/], ['columns', /mapping\ntemplate/], ['demo', /bundled sample/]]) {
    for (const flag of ['--help', '-h']) {
      const c = cli([cmd, flag]);
      assert.equal(c.status, 0, `${cmd} ${flag}: ${c.stderr}`);
      assert.ok(c.stdout.startsWith(`usage: imu-selfcal ${cmd}`), c.stdout);
      assert.match(c.stdout, says);
    }
  }
  // an unknown scenario is bad usage, like an unknown command
  const u = cli(['simulate', 'nosuch', '--out', join(dir, 'nosuch.csv')]);
  assert.equal(u.status, 2, u.stderr);
  assert.match(u.stderr, /^imu-selfcal: unknown scenario 'nosuch' \(one of torso_walk, phone_check, wrist_walk\)/);
});

test('a calibration flagged PRIOR_CONFLICT keeps the flag in calibration.json; apply repeats it; --strict exits 1 after writing', () => {
  const sim = lib.simulate('wrist_walk', { seed: 2, duration: 20 });
  const good = join(dir, 'wrist.imu.csv');
  writeFileSync(good, sim.recording.toCsv());
  // the gyro's x and y columns swapped: data that do not fit the model
  const rows = sim.recording.toCsv().trim().split('\n').map((l) => l.split(','));
  const swapped = rows.map((c) => [c[0], c[1], c[2], c[3], c[5], c[4], ...c.slice(6)].join(',')).join('\n') + '\n';
  const bad = join(dir, 'wrist-swapped.imu.csv');
  writeFileSync(bad, swapped.replace(/^[^\n]*/, rows[0].join(',')));
  const out = join(dir, 'wrist-swapped-out');
  const plain = cli(['calibrate', bad, '--out', out]);
  assert.equal(plain.status, 0, plain.stderr);
  assert.match(plain.stdout, /warning PRIOR_CONFLICT: the data do not fit the sensor model/);
  const saved = JSON.parse(readFileSync(join(out, 'calibration.json'), 'utf8'));
  assert.ok(saved.warnings.some((w) => w.code === 'PRIOR_CONFLICT'), JSON.stringify(saved.warnings));
  assert.equal(saved.source.samples, rows.length - 1);
  const strict = cli(['calibrate', bad, '--out', out, '--strict']);
  assert.equal(strict.status, 1, strict.stderr);
  assert.match(strict.stderr, /--strict: the calibration is flagged PRIOR_CONFLICT .*the files were written/);
  assert.ok(existsSync(join(out, 'trajectory.geojson')));
  const ap = cli(['apply', join(out, 'calibration.json'), good, '--out', join(dir, 'wrist-applied.csv')]);
  assert.equal(ap.status, 0, ap.stderr);
  assert.match(ap.stderr, /warning: CALIBRATION_WARNINGS: the calibration applied was made with \d+ warning\(s\), .*PRIOR_CONFLICT \(the data do not fit/);
  // (the file of the run before: replaced only with --force)
  const aps = cli(['apply', join(out, 'calibration.json'), good, '--out', join(dir, 'wrist-applied.csv'), '--strict', '--force']);
  assert.equal(aps.status, 1, aps.stderr);
  assert.ok(existsSync(join(dir, 'wrist-applied.csv')));
  // the same recording with its axes right: no flag, --strict passes
  const ok = cli(['calibrate', good, '--out', join(dir, 'wrist-out'), '--strict']);
  assert.equal(ok.status, 0, ok.stderr);
});

test('calibrate --earth-field: the heading line says what the heading is referred to', () => {
  const src = join(dir, 'desk.csv');
  const sim = cli(['simulate', 'phone_check', '--seed', '2', '--out', src]);
  assert.equal(sim.status, 0, sim.stderr);
  const f = JSON.parse(readFileSync(join(dir, 'desk.truth.json'), 'utf8')).earth_field;
  assert.ok(f && f.magnitude_ut > 0, 'the truth file gives the simulated earth field');
  const r = cli(['calibrate', src, '--out', join(dir, 'desk-out'), '--earth-field', `${f.magnitude_ut},${f.inclination_deg}`]);
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /heading local \(field at t = [\d.]+–[\d.]+ s: [\d.]+ µT, inclination [\d.]+°; not the earth's field\)/);
  assert.match(r.stdout, /warning FIELD_NOT_EARTH: /);
  const gj = JSON.parse(readFileSync(join(dir, 'desk-out', 'trajectory.geojson'), 'utf8'));
  assert.equal(gj.features[0].properties.heading, 'local');
  assert.equal(gj.features[0].properties.heading_reference.is_earth_field, false);
  const js = cli(['calibrate', src, '--out', join(dir, 'desk-out5'), '--earth-field', `${f.magnitude_ut},${f.inclination_deg}`, '--json']);
  const out = JSON.parse(js.stdout);
  assert.equal(out.heading, 'local');
  assert.ok(out.heading_reference.inclination_deg > 0, js.stdout);
  const unchecked = cli(['calibrate', src, '--out', join(dir, 'desk-out2')]);
  assert.match(unchecked.stdout, /heading absolute \(.*not checked: pass --earth-field\)/);
  for (const v of ['49.6', '49.6,', 'north,68']) {
    const bad = cli(['calibrate', src, '--out', join(dir, 'desk-out3'), '--earth-field', v]);
    assert.equal(bad.status, 2, `${v}: ${bad.stderr}`);
    assert.match(bad.stderr, /--earth-field needs INTENSITY_uT,INCLINATION_deg/);
  }
  // --place: the World Magnetic Model's field there (Sydney: the field points up, so the desk's
  // downward field is not it) and the GeoJSON placed there, not turned (the heading is local)
  const syd = cli(['calibrate', src, '--out', join(dir, 'desk-out6'), '--place', '-33.87,151.21,2026-01-01']);
  assert.equal(syd.status, 0, syd.stderr);
  assert.match(syd.stdout, /place -33\.87, 151\.21 on 2026-01-01: World Magnetic Model field [\d.]+ µT, inclination -6\d\.\d\d°/);
  assert.match(syd.stdout, /heading local/);
  // … and the normal gravity there (9.7964 m/s² at 33.87° S) is the one the calibration used
  assert.match(syd.stdout, /normal gravity 9\.796\d m\/s² \(used\)/);
  assert.ok(Math.abs(JSON.parse(readFileSync(join(dir, 'desk-out6', 'calibration.json'), 'utf8')).gravity - 9.7964) < 1e-4);
  const sydGeo = JSON.parse(readFileSync(join(dir, 'desk-out6', 'trajectory.geojson'), 'utf8')).features[0];
  assert.deepEqual(sydGeo.properties.origin, { lat_deg: -33.87, lon_deg: 151.21, heading_deg: 0 });
  assert.deepEqual(sydGeo.geometry.coordinates[0].slice(0, 2), [151.21, -33.87]);
  for (const v of ['-33.87', 'x,151', '1,2,3,4']) {
    const bad = cli(['calibrate', src, '--out', join(dir, 'desk-out7'), '--place', v]);
    assert.equal(bad.status, 2, `${v}: ${bad.stderr}`);
    assert.match(bad.stderr, /--place needs LAT,LON/);
  }
  const late = cli(['calibrate', src, '--out', join(dir, 'desk-out8'), '--place', '52.5,13.3,2035-01-01']);
  assert.equal(late.status, 1);
  assert.match(late.stderr, /^imu-selfcal: INVALID_OPTIONS: place\.date/);
  const range = cli(['calibrate', src, '--out', join(dir, 'desk-out4'), '--earth-field', '48500,68']);
  assert.equal(range.status, 1);
  assert.match(range.stderr, /^imu-selfcal: INVALID_OPTIONS: .*earth_field\.magnitude_ut/);
});

test('columns + --import-options: a CSV whose names say nothing is imported with a mapping chosen by hand', () => {
  // A German spreadsheet export: semicolons, decimal commas, accelerometer in g, gyro in deg/s.
  const sim = lib.simulate('torso_walk', { seed: 3, duration: 10 });
  const r = sim.recording;
  const rows = ['Zeit (s);Beschl. X (g);Beschl. Y (g);Beschl. Z (g);Drehrate X (deg/s);Drehrate Y (deg/s);Drehrate Z (deg/s)'];
  const f = (v) => v.toFixed(6).replace('.', ',');
  for (let k = 0; k < r.length; k++) {
    const a = [0, 1, 2].map((i) => f(r.acc[3 * k + i] / 9.80665));
    const g = [0, 1, 2].map((i) => f((r.gyr[3 * k + i] * 180) / Math.PI));
    rows.push([f(r.t[k]), ...a, ...g].join(';'));
  }
  const src = join(dir, 'messung.csv');
  writeFileSync(src, rows.join('\n') + '\n');
  const plain = cli(['calibrate', src, '--out', join(dir, 'messung-out')]);
  assert.equal(plain.status, 1);
  assert.match(plain.stderr, /^imu-selfcal: MISSING_COLUMN: .*missing column\(s\) t, acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z .*`imu-selfcal columns .*messung\.csv` lists the columns/);
  assert.equal(plain.stderr.trim().split('\n').length, 1);

  const tpl = join(dir, 'messung.map.json');
  const cols = cli(['columns', src, '--out', tpl]);
  assert.equal(cols.status, 0, cols.stderr);
  assert.match(cols.stdout, /separator ';', decimal comma, header on line 1/);
  assert.match(cols.stdout, /\n {4}4 {2}Drehrate X \(deg\/s\) +—\n/);
  assert.match(cols.stdout, /not recognised: t, acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z/);
  const template = JSON.parse(readFileSync(tpl, 'utf8'));
  assert.equal(template.format, 'generic_csv');
  assert.equal(template.mapping.t, null);
  // fill in the template as a user would (the units are read from the names)
  Object.assign(template.mapping, { t: 0, acc_x: 1, acc_y: 2, acc_z: 3, gyr_x: 4, gyr_y: 5, gyr_z: 6 });
  writeFileSync(tpl, JSON.stringify(template));
  const ok = cli(['calibrate', src, '--import-options', tpl, '--out', join(dir, 'messung-out'), '--json']);
  assert.equal(ok.status, 0, ok.stderr);
  const out = JSON.parse(ok.stdout);
  assert.equal(out.samples, r.length);
  assert.ok(out.import_report.some((l) => l.includes("acc_x=Beschl. X (g)")), out.import_report.join("\n"));
  // the same samples as the simulation's, to the 6 decimals written
  const back = lib.importFiles([{ name: 'messung.csv', bytes: readFileSync(src) }], template).recording;
  let worst = 0;
  for (let i = 0; i < r.acc.length; i++) worst = Math.max(worst, Math.abs(back.acc[i] - r.acc[i]) / 9.80665, Math.abs(back.gyr[i] - r.gyr[i]) * (180 / Math.PI));
  assert.ok(worst < 1e-6, `worst difference ${worst}`);

  // a misspelt mapping field names the file and the field
  writeFileSync(tpl, JSON.stringify({ mapping: { ...template.mapping, acc_xx: 1 } }));
  const bad = cli(['calibrate', src, '--import-options', tpl, '--out', join(dir, 'messung-out2')]);
  assert.equal(bad.status, 1);
  assert.ok(bad.stderr.startsWith(`imu-selfcal: INVALID_OPTIONS: import options file ${tpl}: import options.mapping.acc_xx: unknown field \`acc_xx\` — did you mean \`acc_x\`?`), bad.stderr);
  const json = cli(['columns', src, '--json']);
  assert.equal(json.status, 0, json.stderr);
  const l = JSON.parse(json.stdout).layout;
  assert.deepEqual([l.columns.length, l.separator, l.decimal_comma, l.preview.length], [7, ';', true, 5]);
  assert.equal(cli(['columns', join(dir, 'nope.csv')]).status, 1);
});

test('bad input: non-zero exit and one line on stderr', () => {
  const garbage = join(dir, 'garbage.bin');
  writeFileSync(garbage, Buffer.from([0, 1, 2, 250, 251, 0, 9]));
  for (const [args, code] of [
    [['calibrate', garbage], 'UNKNOWN_FORMAT'],
    [['calibrate', join(dir, 'does-not-exist.csv')], 'IO'],
    [['simulate', 'torso_walk', '--duration', '-1', '--out', join(dir, 'm.csv')], 'INVALID_OPTIONS'],
    [['apply', garbage, join(dir, 'walk.imu.csv'), '--out', join(dir, 'x.csv')], 'INVALID_CALIBRATION'],
  ]) {
    const r = cli(args);
    assert.equal(r.status, 1, `${args.join(' ')}: ${r.stderr}`);
    assert.ok(r.stderr.startsWith(`imu-selfcal: ${code}:`), `${args.join(' ')} -> ${r.stderr}`);
    assert.equal(r.stderr.trim().split('\n').length, 1, r.stderr);
  }
  const usage = cli(['frobnicate']);
  assert.equal(usage.status, 2);
  assert.match(usage.stderr, /unknown command/);
  assert.equal(cli(['simulate', 'torso_walk']).status, 2, '--out is required');
  // an unknown scenario is bad usage, the list of scenarios fixed like the commands
  const moon = cli(['simulate', 'moonwalk', '--out', join(dir, 'm.csv')]);
  assert.equal(moon.status, 2, moon.stderr);
  assert.match(moon.stderr, /^imu-selfcal: unknown scenario 'moonwalk'/);
  // a flag the command does not read is refused, not ignored
  const stray = cli(['simulate', 'torso_walk', '--out', join(dir, 'm.csv'), '--gravity', '9.81']);
  assert.equal(stray.status, 2);
  assert.match(stray.stderr, /^imu-selfcal: simulate does not take --gravity\n/);
  assert.ok(!existsSync(join(dir, 'm.csv')));
  assert.match(cli(['demo', '--seed', '3']).stderr, /demo does not take --seed/);
});

test('never overwrites the input file', () => {
  const src = join(dir, 'walk.imu.csv');
  const before = readFileSync(src, 'utf8');
  const cal = join(dir, 'walk-out', 'calibration.json');
  const r = cli(['apply', cal, src, '--out', src]);
  assert.equal(r.status, 1);
  assert.match(r.stderr, /refusing to overwrite/);
  // A folder whose file is named like an output.
  const d2 = join(dir, 'clash');
  mkdirSync(d2, { recursive: true });
  copyFileSync(src, join(d2, 'calibrated.csv'));
  const c = cli(['calibrate', join(d2, 'calibrated.csv'), '--out', d2]);
  assert.equal(c.status, 1);
  assert.match(c.stderr, /refusing to overwrite/);
  assert.equal(readFileSync(src, 'utf8'), before);
  assert.equal(readFileSync(join(d2, 'calibrated.csv'), 'utf8'), before);
});

test('demo prints the before/after table', () => {
  const r = cli(['demo', '--json']);
  assert.equal(r.status, 0, r.stderr);
  const j = JSON.parse(r.stdout);
  for (const k of ['raw', 'trivial', 'calibrated']) assert.ok(Number.isFinite(j.metrics[k].orientation_rmse_deg));
  assert.ok(j.metrics.calibrated.gyr_rmse_dps < j.metrics.raw.gyr_rmse_dps);
  const t = cli(['demo']);
  assert.equal(t.status, 0, t.stderr);
  assert.match(t.stdout, /raw +trivial +calibrated/);
});

for (const name of [
  '05_undisturbed_slow_rotation_with_breaks_B',
  '14_undisturbed_slow_translation_with_breaks_B',
  '31_disturbed_stationary_magnet_D',
]) test(`the CLI on BROAD ${name}`, { skip: !existsSync(BROAD) && 'no shared data', timeout: 300000 }, () => {
  const out = join(dir, name);
  const r = cli(['calibrate', join(BROAD, `${name}.imu.csv`), '--out', out, '--json']);
  assert.equal(r.status, 0, r.stderr);
  const n = lines(join(BROAD, `${name}.imu.csv`)).length;
  assert.equal(lines(join(out, 'calibrated.csv')).length, n);
  assert.equal(lines(join(out, 'trajectory.csv')).length, n);
  const ev = cli(['evaluate', join(out, 'calibrated.csv'), join(BROAD, `${name}.ref.csv`)]);
  assert.equal(ev.status, 0, ev.stderr);
  assert.match(ev.stdout, /10-s windows scored/);
  // Next to the magnet the field contradicts the inertial sensors: the adjustment says so, and
  // neither the gyro nor the magnetometer calibration is taken from it.
  const summary = JSON.parse(r.stdout).summary;
  const inconsistent = summary.warnings.some((w) => w.code === 'MAG_INCONSISTENT');
  const mag = JSON.parse(readFileSync(join(out, 'calibration.json'), 'utf8'))
    .parameters.filter((p) => p.block === 'D_m' || p.block === 'o_m');
  assert.equal(mag.length, 12);
  if (name.startsWith('31_')) {
    assert.ok(inconsistent, JSON.stringify(summary.warnings));
    assert.ok(mag.every((p) => !p.estimated && p.value === 0), JSON.stringify(mag));
  } else {
    assert.ok(!inconsistent, JSON.stringify(summary.warnings));
    assert.ok(mag.every((p) => p.estimated));
  }
});

// A small simulation and its calibration, for the tests below (made once, on first use).
let tinyCache = null;
function tiny() {
  if (tinyCache) return tinyCache;
  const d = join(dir, 'tiny');
  mkdirSync(d, { recursive: true });
  const src = join(d, 'tiny.csv');
  const s = cli(['simulate', 'phone_check', '--seed', '3', '--duration', '2', '--out', src]);
  assert.equal(s.status, 0, s.stderr);
  const out = join(d, 'tiny.selfcal');
  const c = cli(['calibrate', src, '--out', out]);
  assert.equal(c.status, 0, c.stderr);
  tinyCache = { d, src, ref: join(d, 'tiny.ref.csv'), out, cal: join(out, 'calibration.json'), calibrated: join(out, 'calibrated.csv') };
  return tinyCache;
}

test('calibrate and apply write beside the input by default, wherever they are run from', () => {
  const t = tiny();
  const elsewhere = join(t.d, 'cwd');
  mkdirSync(elsewhere, { recursive: true });
  const sub = join(t.d, 'beside');
  mkdirSync(sub, { recursive: true });
  const src = join(sub, 'rec.csv');
  writeFileSync(src, readFileSync(t.src));
  const c = cli(['calibrate', src], { cwd: elsewhere });
  assert.equal(c.status, 0, c.stderr);
  assert.ok(existsSync(join(sub, 'rec.selfcal', 'calibration.json')), c.stdout);
  const a = cli(['apply', join(sub, 'rec.selfcal', 'calibration.json'), src], { cwd: elsewhere });
  assert.equal(a.status, 0, a.stderr);
  assert.ok(existsSync(join(sub, 'rec.calibrated.csv')), a.stdout);
  assert.deepEqual(readdirSync(elsewhere), [], 'nothing in the working directory');
  // run again: its own default output is replaced (no --force needed), as calibrate's folder is
  const again = cli(['apply', join(sub, 'rec.selfcal', 'calibration.json'), src], { cwd: elsewhere });
  assert.equal(again.status, 0, again.stderr);
  // a file of that name that is not apply's output (another header) is not
  writeFileSync(join(sub, 'rec.calibrated.csv'), 'my notes\n');
  const mine = cli(['apply', join(sub, 'rec.selfcal', 'calibration.json'), src], { cwd: elsewhere });
  assert.equal(mine.status, 1, mine.stderr);
  assert.match(mine.stderr, /refusing to replace .*rec\.calibrated\.csv: it exists and may not be this command's output/);
  assert.equal(readFileSync(join(sub, 'rec.calibrated.csv'), 'utf8'), 'my notes\n');
});

test('calibrate --prior FILE: an earlier calibration as the prior (R5: a file name in options was a cryptic error)', () => {
  const t = tiny();
  const out = join(t.d, 'with-prior.selfcal');
  // a parameter the 2-s motion leaves at its prior (near 0 without one) is set to 0.1 in the prior
  const prior = JSON.parse(readFileSync(t.cal, 'utf8'));
  const i = prior.parameters.findIndex((p) => !p.observable && p.name.startsWith('b_a.'));
  assert.ok(i >= 0 && Math.abs(prior.model.x[i]) < 0.02, 'a 2-s phone_check leaves an accelerometer bias at its prior');
  prior.model.x[i] = 0.1;
  prior.parameters[i].value = 0.1;
  const priorFile = join(t.d, 'prior.json');
  writeFileSync(priorFile, JSON.stringify(prior));
  const r = cli(['calibrate', t.src, '--prior', priorFile, '--out', out, '--json']);
  assert.equal(r.status, 0, r.stderr);
  const after = JSON.parse(readFileSync(join(out, 'calibration.json'), 'utf8'));
  assert.ok(Math.abs(after.model.x[i] - 0.1) < 0.02, `${prior.parameters[i].name}: ${after.model.x[i]}, prior 0.1`);
  // the prior's own file is never the output (R7): calibrating into the folder it is in is refused
  const inPlace = cli(['calibrate', t.src, '--prior', join(out, 'calibration.json'), '--out', out]);
  assert.equal(inPlace.status, 1);
  assert.match(inPlace.stderr, /refusing to overwrite the input file .*with-prior\.selfcal[\\/]calibration\.json/);
  assert.equal(JSON.parse(readFileSync(join(out, 'calibration.json'), 'utf8')).model.x[i], after.model.x[i], 'the prior file is kept');
  // a missing file, a file that is not a calibration, and two priors
  const missing = cli(['calibrate', t.src, '--prior', join(t.d, 'nope.json'), '--out', out]);
  assert.equal(missing.status, 1);
  assert.match(missing.stderr, /IO: cannot read .*nope\.json/);
  const notCal = cli(['calibrate', t.src, '--prior', t.ref, '--out', out]);
  assert.equal(notCal.status, 1);
  assert.match(notCal.stderr, /calibration file .*tiny\.ref\.csv, line 1, column \d+: /);
  const both = join(t.d, 'prior-opts.json');
  writeFileSync(both, JSON.stringify({ prior: readFileSync(t.cal, 'utf8') }));
  const two = cli(['calibrate', t.src, '--prior', t.cal, '--options', both, '--out', out]);
  assert.equal(two.status, 2);
  assert.match(two.stderr, /both give a prior/);
  // the file name where the text belongs says what to do
  writeFileSync(both, JSON.stringify({ prior: t.cal }));
  const name = cli(['calibrate', t.src, '--options', both, '--out', out]);
  assert.equal(name.status, 1);
  assert.match(name.stderr, /a file name is not read here; .*--prior FILE/);
});

test('apply: an error in the calibration names the calibration file, its line and column', () => {
  const t = tiny();
  const bad = join(t.d, 'no-version.json');
  const cal = JSON.parse(readFileSync(t.cal, 'utf8'));
  delete cal.version;
  writeFileSync(bad, JSON.stringify(cal, null, 1));
  const r = cli(['apply', bad, t.src, '--out', join(t.d, 'nv.csv')]);
  assert.equal(r.status, 1);
  assert.match(r.stderr, new RegExp(`^imu-selfcal: INVALID_CALIBRATION: calibration file ${bad.replace(/[.\\]/g, '\\$&')}, line \\d+, column \\d+: calibration JSON: missing field .version.\\n$`), r.stderr);
  assert.ok(!existsSync(join(t.d, 'nv.csv')));
});

test('calibrate: an output folder that cannot be made is an IO error, before the solve, code once', () => {
  const t = tiny();
  const r = cli(['calibrate', t.src, '--out', '/dev/null/x']);
  assert.equal(r.status, 1);
  assert.equal(r.stderr, 'imu-selfcal: IO: cannot create the output folder /dev/null/x: not a directory\n');
  // a file where the folder should be
  const file = join(t.d, 'a-file');
  writeFileSync(file, 'x');
  const f = cli(['calibrate', t.src, '--out', join(file, 'sub'), '--json']);
  assert.equal(f.status, 1);
  assert.match(f.stderr, /^imu-selfcal: IO: cannot create the output folder .*a-file\/sub: not a directory\n$/);
  // an fs error elsewhere (apply's --out) has the code IO once, not ENOTDIR twice
  const a = cli(['apply', t.cal, t.src, '--out', '/dev/null/x.csv']);
  assert.equal(a.status, 1);
  assert.match(a.stderr, /^imu-selfcal: IO: cannot write \/dev\/null\/x\.csv: not a directory\n$/);
});

test('a malformed flag value or a stray argument is a usage error (exit 2) naming what was typed; a refused physical value exits 1', () => {
  const t = tiny();
  const o = join(t.d, 'usage-out');
  const sim = join(t.d, 'usage.csv');
  for (const [args, typed] of [
    [['calibrate', t.src, '--out', o, '--place', '91,0'], '91,0'],
    [['calibrate', t.src, '--out', o, '--place', '0,181'], '0,181'],
    [['calibrate', t.src, '--out', o, '--place', '52,13,garbage'], 'garbage'],
    [['calibrate', t.src, '--out', o, '--place', '52,13,2021-02-30'], '2021-02-30'],
    [['calibrate', t.src, '--out', o, '--format', 'nope'], 'nope'],
    [['simulate', 'phone_check', '--rate', 'abc', '--out', sim], 'abc'],
    [['simulate', 'phone_check', '--duration', '', '--out', sim], "''"],
    [['simulate', 'phone_check', '--seed', '1.5', '--out', sim], '1.5'],
    [['simulate', 'phone_check', '--poses', 'two', '--out', sim], 'two'],
    [['evaluate', t.calibrated, t.ref, '--gravity', 'abc'], 'abc'],
    [['demo', 'extra'], 'extra'],
  ]) {
    const r = cli(args);
    assert.equal(r.status, 2, `${args.join(' ')}: ${r.stderr}`);
    assert.ok(r.stderr.split('\n')[0].includes(typed), `${args.join(' ')}: ${r.stderr}`);
    assert.doesNotMatch(r.stderr, /NaN/);
    assert.match(r.stderr, /\nusage:\n/);
    assert.equal(r.stdout, '');
  }
  assert.ok(!existsSync(o) && !existsSync(sim), 'nothing written');
  // no arguments at all: the usage, on stderr
  const none = cli([]);
  assert.equal(none.status, 2);
  assert.equal(none.stdout, '');
  assert.match(none.stderr, /^usage:\n/);
  // well-formed values the library refuses (outside what is physically plausible): exit 1
  for (const args of [
    ['simulate', 'phone_check', '--rate', '0', '--out', sim],
    ['evaluate', t.calibrated, t.ref, '--gravity', '-1'],
  ]) {
    const r = cli(args);
    assert.equal(r.status, 1, `${args.join(' ')}: ${r.stderr}`);
    assert.match(r.stderr, /^imu-selfcal: INVALID_OPTIONS: /);
  }
  assert.match(cli(['--help']).stdout, /exit codes: 0 success, 1 bad input [^]*2 bad usage /);
});

test('--json: a failure prints one JSON document {error: {code, message, file, line, column}} on stdout', () => {
  const t = tiny();
  const rows = readFileSync(t.src, 'utf8').split('\n');
  const cells = rows[50].split(',');
  cells[1] = 'nan';
  rows[50] = cells.join(',');
  const nanFile = join(t.d, 'nanrow.csv');
  writeFileSync(nanFile, rows.join('\n'));
  const bad = join(t.d, 'no-version.json');
  const cal = JSON.parse(readFileSync(t.cal, 'utf8'));
  delete cal.version;
  writeFileSync(bad, JSON.stringify(cal, null, 1));
  for (const [args, status, want] of [
    [['calibrate', nanFile, '--out', join(t.d, 'nan-out'), '--json'], 1, { code: 'NON_FINITE', file: 'nanrow.csv', line: 51, column: 2 }],
    [['apply', bad, t.src, '--out', join(t.d, 'nv.csv'), '--json'], 1, { code: 'INVALID_CALIBRATION', file: bad }],
    [['calibrate', join(t.d, 'missing.csv'), '--json'], 1, { code: 'IO', file: join(t.d, 'missing.csv') }],
    [['evaluate', t.calibrated, t.ref, '--gravity', 'abc', '--json'], 2, { code: 'USAGE' }],
  ]) {
    const r = cli(args);
    assert.equal(r.status, status, `${args.join(' ')}: ${r.stderr}`);
    const j = JSON.parse(r.stdout);
    assert.deepEqual(Object.keys(j), ['error']);
    for (const [k, v] of Object.entries(want)) assert.equal(j.error[k], v, `${k} of ${r.stdout}`);
    // stderr keeps the one-line message, which is the JSON's message with its code
    assert.equal(r.stderr.split('\n')[0], `imu-selfcal: ${status === 1 ? `${j.error.code}: ` : ''}${j.error.message}`);
  }
  const c = JSON.parse(cli(['apply', bad, t.src, '--json']).stdout).error;
  assert.ok(Number.isInteger(c.line) && Number.isInteger(c.column) && c.message.startsWith(`calibration file ${bad}, line ${c.line}, column ${c.column}: `), JSON.stringify(c));
});

test('never overwrites the input through a hard link to it', () => {
  const t = tiny();
  const input = join(t.d, 'linked-input.csv');
  copyFileSync(t.src, input);
  const hard = join(t.d, 'hard.csv');
  linkSync(input, hard);
  const before = readFileSync(input, 'utf8');
  const r = cli(['apply', t.cal, input, '--out', hard]);
  assert.equal(r.status, 1, r.stderr);
  assert.match(r.stderr, /^imu-selfcal: IO: refusing to overwrite the input file .*linked-input\.csv \(--out .*hard\.csv is the same file\)\n$/);
  assert.equal(readFileSync(input, 'utf8'), before);
  // the calibration file, too
  const calLink = join(t.d, 'cal-link.json');
  linkSync(t.cal, calLink);
  const c = cli(['apply', t.cal, input, '--out', calLink]);
  assert.equal(c.status, 1, c.stderr);
  assert.match(c.stderr, /refusing to overwrite the input file .*calibration\.json/);
});

test('--version (and -v) prints the package version', () => {
  const { version } = JSON.parse(readFileSync(new URL('../../package.json', import.meta.url), 'utf8'));
  for (const flag of ['--version', '-v']) {
    const r = cli([flag]);
    assert.equal(r.status, 0, r.stderr);
    assert.equal(r.stdout, `imu-selfcal ${version}\n`);
  }
});

test('never replaces a file it did not write without --force, nor writes through a symbolic link', () => {
  const t = tiny();
  const d = join(t.d, 'mine');
  mkdirSync(d, { recursive: true });
  const keep = (f, text) => (writeFileSync(f, text), () => assert.equal(readFileSync(f, 'utf8'), text, `${f} was replaced`));
  // apply onto a reference (or any file of the user's)
  const ref = join(d, 'walk.ref.csv');
  const refKept = keep(ref, 't_s,qw,qx,qy,qz\n0,1,0,0,0\n');
  const a = cli(['apply', t.cal, t.src, '--out', ref]);
  assert.equal(a.status, 1, a.stderr);
  assert.match(a.stderr, /^imu-selfcal: IO: refusing to replace .*walk\.ref\.csv: it exists and may not be this command's output \(give --force to replace it, or another --out\)\n$/);
  refKept();
  // an --out that is a file, for calibrate's folder: refused before the solve, not after it
  const f = cli(['calibrate', t.src, '--out', ref]);
  assert.equal(f.status, 1, f.stderr);
  assert.match(f.stderr, /the output folder .*walk\.ref\.csv is a file, not a folder/);
  assert.doesNotMatch(f.stdout, /calibrated in/);
  refKept();
  // simulate does not write through a symbolic link either
  const simOut = join(d, 'sim.csv');
  symlinkSync(ref, simOut);
  const sl = cli(['simulate', 'phone_check', '--duration', '2', '--out', simOut]);
  assert.equal(sl.status, 1, sl.stderr);
  assert.match(sl.stderr, /refusing to overwrite .*sim\.csv: it is a symbolic link/);
  refKept();
  // columns onto an edited template
  const tpl = join(d, 'template.json');
  const tplKept = keep(tpl, '{"format": "generic_csv", "mapping": {"t": 0}}\n');
  const c = cli(['columns', t.src, '--out', tpl]);
  assert.equal(c.status, 1, c.stderr);
  tplKept();
  assert.equal(cli(['columns', t.src, '--out', tpl, '--force']).status, 0);
  // calibrate into a folder of the user's that holds a trajectory.csv (no earlier run there)
  const trajKept = keep(join(d, 'trajectory.csv'), 'my own notes\n');
  const k = cli(['calibrate', t.src, '--out', d]);
  assert.equal(k.status, 1, k.stderr);
  assert.match(k.stderr, /refusing to replace .*trajectory\.csv/);
  trajKept();
  assert.ok(!existsSync(join(d, 'calibration.json')), 'nothing written before the refusal');
  // a symbolic link is not written through (not even in an earlier run's folder)
  const run = join(t.d, 'run');
  assert.equal(cli(['calibrate', t.src, '--out', run]).status, 0);
  const other = join(t.d, 'precious.csv');
  const otherKept = keep(other, 'precious\n');
  rmSync(join(run, 'trajectory.csv'));
  symlinkSync(other, join(run, 'trajectory.csv'));
  const s2 = cli(['calibrate', t.src, '--out', run]);
  assert.equal(s2.status, 1, s2.stderr);
  assert.match(s2.stderr, /refusing to write through the symbolic link .*trajectory\.csv \(it would replace .*precious\.csv\)/);
  otherKept();
  // an earlier run's own files are replaced, as the help says
  rmSync(join(run, 'trajectory.csv'));
  assert.equal(cli(['calibrate', t.src, '--out', run]).status, 0);
  assert.match(readFileSync(join(run, 'trajectory.csv'), 'utf8'), /^t_s,qw,/);
});

test('simulate: --duration is the motion between two 5-s rests, said in the output; never overwrites a reference or truth file it did not write', () => {
  const t = tiny();
  const d = join(t.d, 'sim6');
  mkdirSync(d, { recursive: true });
  const out = join(d, 'a.imu.csv');
  const r = cli(['simulate', 'phone_check', '--duration', '3', '--rate', '50', '--out', out]);
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /^simulated phone_check: 651 samples, 13\.0 s \(a 5-s rest, 3\.0 s of motion \(--duration\), a 5-s rest\)\n/);
  const p = cli(['simulate', 'phone_check', '--duration', '3', '--poses', '1', '--out', out, '--json']);
  assert.equal(p.status, 0, p.stderr);
  const pj = JSON.parse(p.stdout);
  assert.equal(pj.motion_s, 3);
  assert.ok(pj.rest_poses_s > 5 && Math.abs(pj.duration_s - (pj.rest_poses_s + 13)) < 0.02, p.stdout);
  assert.match(cli(['--help']).stdout, /--duration S: .*S \+ 10 s/);
  // a previous simulate output is overwritten (run again, same --out)
  const again = cli(['simulate', 'phone_check', '--duration', '3', '--out', out]);
  assert.equal(again.status, 0, again.stderr);
  // a real recording's reference (same header, no truth file from simulate beside it) is not
  const real = join(d, '05_x.ref.csv');
  const refText = 't_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement\n0.000000,nan,nan,nan,nan,0.1,0.2,0.3,0.000000\n';
  writeFileSync(real, refText);
  const x = cli(['simulate', 'phone_check', '--duration', '3', '--out', join(d, '05_x.imu.csv')]);
  assert.equal(x.status, 1);
  assert.match(x.stderr, /^imu-selfcal: IO: refusing to overwrite .*05_x\.ref\.csv: .*not written by simulate/);
  assert.equal(readFileSync(real, 'utf8'), refText);
  assert.ok(!existsSync(join(d, '05_x.imu.csv')) && !existsSync(join(d, '05_x.truth.json')), 'nothing written');
  // nor another JSON file where the truth would go
  const other = join(d, 'b.truth.json');
  writeFileSync(other, '{"mine": 1}\n');
  const y = cli(['simulate', 'phone_check', '--duration', '3', '--out', join(d, 'b.csv')]);
  assert.equal(y.status, 1);
  assert.match(y.stderr, /refusing to overwrite .*b\.truth\.json/);
  assert.equal(readFileSync(other, 'utf8'), '{"mine": 1}\n');
  // nor the --out file itself (R5): a recording, or a file with simulate's header but no truth
  for (const [name, text] of [['mine.csv', 'hello world\n'], ['exported.csv', 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps\n0,0,0,9.8,0,0,0\n']]) {
    const f = join(d, name);
    writeFileSync(f, text);
    const z = cli(['simulate', 'phone_check', '--duration', '3', '--out', f]);
    assert.equal(z.status, 1, name);
    assert.match(z.stderr, new RegExp(`refusing to overwrite .*${name}: it exists and was not written by simulate`), z.stderr);
    assert.equal(readFileSync(f, 'utf8'), text, `${name} kept`);
    assert.ok(!existsSync(f.replace(/\.csv$/, '.ref.csv')), 'nothing written');
  }
});

test('evaluate: a simulation is scored against its true signals (--truth, or the truth.json beside the reference); without them the rows say why they are empty', () => {
  const t = tiny();
  // simulate's tiny.truth.json beside tiny.ref.csv is found (R5: the rows stayed empty)
  const r = cli(['evaluate', t.calibrated, t.ref, '--json']);
  assert.equal(r.status, 0, r.stderr);
  const j = JSON.parse(r.stdout);
  assert.equal(j.truth, join(t.d, 'tiny.truth.json'));
  assert.ok(j.metrics.acc_rmse_mps2 > 0 && j.metrics.gyr_rmse_dps > 0, r.stdout);
  // the same figures as the library's evaluate with the simulation's truth in memory
  const sim = lib.simulate('phone_check', { seed: 3, duration: 2 });
  const { recording } = lib.importFiles([{ name: 'calibrated.csv', bytes: readFileSync(t.calibrated) }]);
  const m = lib.evaluate(recording, sim.refCsv, { truth: sim.truth });
  assert.equal(j.metrics.acc_rmse_mps2, m.acc_rmse_mps2);
  assert.equal(j.metrics.gyr_rmse_dps, m.gyr_rmse_dps);
  const text = cli(['evaluate', t.calibrated, t.ref]);
  assert.match(text.stdout, /\n\(true signals from the simulation of .*tiny\.truth\.json\)/);
  // a reference without a truth beside it: the rows are empty and the note says how to fill them
  const lone = join(t.d, 'lone.csv');
  copyFileSync(t.ref, lone);
  const l = cli(['evaluate', t.calibrated, lone]);
  assert.equal(l.status, 0, l.stderr);
  assert.match(l.stdout, /\naccelerometer RMSE \(m\/s\^2\) +—\n/);
  assert.match(l.stdout, /\n\(accelerometer and gyroscope RMSE: —, they need the true signals, which only a simulation has: --truth <stem>\.truth\.json, the file simulate wrote, found beside <stem>\.ref\.csv\)\n/);
  // another simulation's truth, named: an error; the same beside the reference: a note, not used
  const other = join(t.d, 'other.csv');
  assert.equal(cli(['simulate', 'phone_check', '--seed', '3', '--duration', '3', '--out', other]).status, 0);
  const x = cli(['evaluate', t.calibrated, t.ref, '--truth', join(t.d, 'other.truth.json')]);
  assert.equal(x.status, 1);
  assert.match(x.stderr, /LENGTH_MISMATCH: .*other\.truth\.json: its simulation has \d+ samples, the signals \d+: not theirs/);
  const y = cli(['evaluate', t.calibrated, join(t.d, 'other.ref.csv')]);
  assert.match(y.stdout, /\nnote: [^\n]*other\.truth\.json: its simulation has \d+ samples, the signals \d+: not theirs; not used\n/);
  // a truth file of an older simulate (no config): named, an error that says what to do
  const old = JSON.parse(readFileSync(join(t.d, 'tiny.truth.json'), 'utf8'));
  delete old.config;
  writeFileSync(join(t.d, 'old.truth.json'), JSON.stringify(old));
  const o = cli(['evaluate', t.calibrated, t.ref, '--truth', join(t.d, 'old.truth.json')]);
  assert.equal(o.status, 1);
  assert.match(o.stderr, /old\.truth\.json: written by an older simulate, .*run simulate again/);
  // the demo has the truth: the rows are filled and the note is not printed
  const d = cli(['demo']);
  assert.equal(d.status, 0, d.stderr);
  assert.doesNotMatch(d.stdout, /need the true signals/);
  assert.doesNotMatch(d.stdout, /\naccelerometer RMSE \(m\/s\^2\) +—/);
});

test('demo: a legend, improvements to 1 decimal, which figures got worse, and the calibration warnings wrapped', () => {
  const j = JSON.parse(cli(['demo', '--json']).stdout);
  const r = cli(['demo']);
  assert.equal(r.status, 0, r.stderr);
  const out = r.stdout;
  assert.match(out, /\ntrivial = rest gyro mean removed, accelerometer scaled to g; improv\. % = calibrated vs raw/);
  // the improvement column: 1 decimal, the JSON's figures
  const row = out.split('\n').find((l) => l.startsWith('gyroscope RMSE (deg/s)'));
  assert.ok(row.endsWith(` ${j.metrics.improvement_pct.gyr_rmse_dps.toFixed(1)}`), row);
  const worse = Object.entries(j.metrics.improvement_pct).filter(([, v]) => Number.isFinite(v) && Number(v.toFixed(1)) < 0);
  if (worse.length) {
    const at = out.indexOf('\nWorse than raw after the calibration: ');
    assert.ok(at >= 0, out);
    // one wrapped sentence: its first line and the indented ones after it
    const sentence = out.slice(at + 1).split('\n').filter((l, i, a) => i === 0 || (l.startsWith('    ') && a.slice(1, i).every((x) => x.startsWith('    ')))).map((l) => l.trim()).join(' ');
    // each worse figure is named with its percentage
    for (const [, v] of worse) assert.ok(sentence.includes(`(${v.toFixed(1)} %)`), `${v}: ${sentence}`);
    assert.equal((sentence.match(/ %\)/g) || []).length, worse.length, sentence);
  } else assert.doesNotMatch(out, /Worse than raw/);
  assert.ok(j.summary.warnings.length > 0, 'the demo recording has one pose: ONE_POSE');
  for (const w of j.summary.warnings) {
    const at = out.indexOf(`warning ${w.code}: `);
    assert.ok(at >= 0, `${w.code} in ${out}`);
    // wrapped: the message's words are all there, across indented lines
    const block = out.slice(at).split('\n').filter((l, i, a) => i === 0 || (l.startsWith('    ') && a.slice(1, i).every((x) => x.startsWith('    ')))).join(' ');
    assert.ok(block.replace(/\s+/g, ' ').includes(w.message.replace(/\s+/g, ' ').slice(0, 200)), block);
  }
  for (const l of out.split('\n')) assert.ok(l.length <= 100, `line of ${l.length}: ${l}`);
});

test('apply says when the calibration did not estimate the magnetometer it passes through', () => {
  const six = lib.simulate('torso_walk', { seed: 2, duration: 10, withMag: false });
  const nine = lib.simulate('torso_walk', { seed: 2, duration: 10 });
  const sixCsv = join(dir, 'six.imu.csv');
  const nineCsv = join(dir, 'nine.imu.csv');
  writeFileSync(sixCsv, six.recording.toCsv());
  writeFileSync(nineCsv, nine.recording.toCsv());
  const cal = cli(['calibrate', sixCsv, '--out', join(dir, 'six-out')]);
  assert.equal(cal.status, 0, cal.stderr);
  const ap = cli(['apply', join(dir, 'six-out', 'calibration.json'), nineCsv, '--out', join(dir, 'nine-applied.csv'), '--json']);
  assert.equal(ap.status, 0, ap.stderr);
  assert.match(ap.stderr, /^imu-selfcal: warning: MAG_NOT_CALIBRATED: this calibration did not estimate the magnetometer/);
  // (and the walk's own ONE_POSE, which the calibration was saved with)
  assert.deepEqual(JSON.parse(ap.stdout).warnings.map((w) => w.code), ['MAG_NOT_CALIBRATED', 'CALIBRATION_WARNINGS']);
  assert.match(ap.stderr, /warning: CALIBRATION_WARNINGS: the calibration applied was made with \d warning\(s\), which hold for it wherever it is used: .*ONE_POSE \(the 2 rest period\(s\) are all in one pose .*…\)/);
});

test('calibrate: epoch time stamps keep their absolute time in trajectory.csv (t_unix_s) and the GeoJSON', () => {
  const sim = lib.simulate('torso_walk', { seed: 3, duration: 10 });
  const rows = sim.recording.toCsv().trim().split('\n');
  const t0 = 1700000000; // 2023-11-14T22:13:20Z, in ms as a phone logs it
  const text = ['timestamp_ms' + rows[0].slice(rows[0].indexOf(','))]
    .concat(rows.slice(1).map((l) => { const i = l.indexOf(','); return `${Math.round((t0 + Number(l.slice(0, i))) * 1000)}${l.slice(i)}`; }))
    .join('\n') + '\n';
  const src = join(dir, 'epoch.csv');
  writeFileSync(src, text);
  const out = join(dir, 'epoch-out');
  const r = cli(['calibrate', src, '--out', out]);
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /time: t = 0 s is 2023-11-14T22:13:20\.000Z \(Unix 1700000000\.000 s\); trajectory\.csv has t_unix_s/);
  const traj = lines(join(out, 'trajectory.csv'));
  assert.equal(traj[0], TRAJ_HEADER + ',t_unix_s');
  const last = traj[traj.length - 1].split(',');
  assert.ok(Math.abs(Number(last[last.length - 1]) - (t0 + Number(last[0]))) < 1e-3, traj[traj.length - 1]);
  const geo = JSON.parse(readFileSync(join(out, 'trajectory.geojson'), 'utf8'));
  assert.ok(JSON.stringify(geo).includes('"start_utc":"2023-11-14T22:13:20.000Z"'));
  const j = JSON.parse(cli(['calibrate', src, '--out', out, '--json']).stdout);
  assert.equal(j.unix_time_origin_s, t0);
  // relative time stamps: no such column
  const rel = join(dir, 'relative.csv');
  writeFileSync(rel, sim.recording.toCsv());
  const r2 = cli(['calibrate', rel, '--out', join(dir, 'relative-out')]);
  assert.equal(r2.status, 0, r2.stderr);
  assert.equal(lines(join(dir, 'relative-out', 'trajectory.csv'))[0], TRAJ_HEADER);
});

test('apply and evaluate say what the import did, as calibrate does (its report, in text and in --json), and the recording\'s own warnings (GAP)', () => {
  const t = tiny();
  const rows = readFileSync(t.src, 'utf8').trim().split('\n');
  // the recording in ms, g, deg/s and nT, with one row repeated exactly and its last line cut off
  const conv = [1000, ...Array(3).fill(1 / 9.80665), ...Array(3).fill(180 / Math.PI), ...Array(3).fill(1000)];
  const body = rows.slice(1).map((l) => l.split(',').map((x, i) => Number(x) * conv[i]).join(','));
  const units = join(t.d, 'units.csv');
  const cut = body[body.length - 1].split(',').slice(0, 5).join(',');
  writeFileSync(units, ['t_ms,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps,gyr_y_dps,gyr_z_dps,mag_x_nT,mag_y_nT,mag_z_nT', ...body.slice(0, 300), body[300], ...body.slice(300, -1), cut].join('\n'));
  const report = lib.importFiles([{ name: 'units.csv', bytes: readFileSync(units) }]).report;
  assert.ok(report.some((r) => /1 repeated row\(s\) .*dropped/.test(r)), report.join('\n'));
  assert.ok(report.some((r) => /the last line .* was dropped/.test(r)), report.join('\n'));
  assert.ok(report.some((r) => /t=t_ms, acc_x=acc_x_g, .*gyr_x=gyr_x_dps, .*mag_x=mag_x_nT/.test(r)), report.join('\n'));
  // calibrate's lines that say what the import did: apply and evaluate print the same ones
  const importLines = (out) => out.split('\n').filter((l) => l.startsWith('  import: ') || l.startsWith(`${units}: `));
  const c = cli(['calibrate', units, '--out', join(t.d, 'units.selfcal')]);
  assert.equal(c.status, 0, c.stderr);
  const said = importLines(c.stdout);
  assert.deepEqual(said.slice(1), report.map((r) => `  import: ${r}`));
  assert.match(said[0], /^.*units\.csv: generic_csv, \d+ samples, [\d.]+ s, with magnetometer$/);
  const a = cli(['apply', t.cal, units, '--out', join(t.d, 'units-applied.csv')]);
  assert.equal(a.status, 0, a.stderr);
  assert.deepEqual(importLines(a.stdout), said, a.stdout);
  assert.match(a.stdout, /\nwrote .*units-applied\.csv \(\d+ samples\)\n$/);
  const aj = cli(['apply', t.cal, units, '--out', join(t.d, 'units-applied.csv'), '--force', '--json']);
  assert.equal(aj.status, 0, aj.stderr);
  const j = JSON.parse(aj.stdout);
  assert.deepEqual(j.import_report, report);
  assert.equal(j.format, 'generic_csv');
  assert.equal(j.samples, body.length - 1, 'the repeated row and the cut line dropped');
  const e = cli(['evaluate', units, t.ref]);
  assert.equal(e.status, 0, e.stderr);
  assert.deepEqual(importLines(e.stdout), said, e.stdout);
  const ej = cli(['evaluate', units, t.ref, '--json']);
  assert.equal(ej.status, 0, ej.stderr);
  assert.deepEqual(JSON.parse(ej.stdout).import_report, report);

  // a gap in the time base: the recording's GAP warning, beside the calibration's own
  const gap = join(t.d, 'gap.csv');
  writeFileSync(gap, [rows[0], ...rows.slice(1, 400), ...rows.slice(500)].join('\n') + '\n');
  const g = cli(['apply', t.cal, gap, '--out', join(t.d, 'gap-applied.csv')]);
  assert.equal(g.status, 0, g.stderr);
  assert.match(g.stderr, /^imu-selfcal: warning: GAP: 1 gap\(s\) in the time base; the first is [\d.]+ s long after sample 398/m, g.stderr);
  assert.match(g.stderr, /^imu-selfcal: warning: CALIBRATION_WARNINGS: /m, g.stderr);
  assert.match(g.stdout, /\n {2}import: gap\.csv: the time stamps are uneven/);
  const gj = cli(['apply', t.cal, gap, '--out', join(t.d, 'gap-applied.csv'), '--force', '--json']);
  assert.equal(gj.status, 0, gj.stderr);
  assert.deepEqual(JSON.parse(gj.stdout).warnings.map((w) => w.code), ['GAP', 'CALIBRATION_WARNINGS']);
  const ge = cli(['evaluate', gap, t.ref, '--json']);
  assert.deepEqual(JSON.parse(ge.stdout).warnings.map((w) => w.code), ['GAP']);
  assert.match(ge.stderr, /^imu-selfcal: warning: GAP: /m, ge.stderr);
  assert.match(cli(['apply', '--help']).stdout, /GAP/);
});

test('an accelerometer of the opposite sign (iOS Core Motion): the field points up, and the heading line says what that may mean and how to negate it', () => {
  const src = join(dir, 'walk.imu.csv');
  const [head, ...rows] = lines(src);
  // acc columns 1–3 negated: -g up at rest, as Core Motion reports it
  const flipped = rows.map((r) => r.split(',').map((c, i) => (i >= 1 && i <= 3 ? String(-Number(c)) : c)).join(','));
  const f = join(dir, 'coremotion.csv');
  writeFileSync(f, [head, ...flipped].join('\n') + '\n');
  const r = cli(['calibrate', f, '--out', join(dir, 'cm-out')]);
  assert.equal(r.status, 0, r.stderr);
  const heading = r.stdout.split('\n').find((l) => l.startsWith('detected:'));
  assert.match(heading, /inclination -\d+\.\d°; not checked: pass --earth-field; a field pointing up is the southern hemisphere's, or that of an accelerometer of the opposite sign/, heading);
  const io = join(dir, 'negate.json');
  writeFileSync(io, '{"negate_acc": true}');
  const n = cli(['calibrate', f, '--out', join(dir, 'cm-out2'), '--import-options', io]);
  assert.equal(n.status, 0, n.stderr);
  assert.match(n.stdout, /import: The accelerometer was negated \(negate_acc\)\./);
  const h2 = n.stdout.split('\n').find((l) => l.startsWith('detected:'));
  assert.match(h2, /inclination \d+\.\d°; not checked: pass --earth-field\)$/, h2);
  // the calibration of the negated file is the original's
  const o = cli(['calibrate', src, '--out', join(dir, 'cm-out3')]);
  assert.equal(o.status, 0, o.stderr);
  const x = (d) => JSON.parse(readFileSync(join(dir, d, 'calibration.json'), 'utf8')).model.x;
  assert.ok(x('cm-out2').every((v, i) => Math.abs(v - x('cm-out3')[i]) < 1e-9));
});

test('columns on a file another reader takes as it is (a phyphox table with a time column per sensor) says so, and writes no one-time-column template', () => {
  const [, ...rows] = lines(join(dir, 'walk.imu.csv'));
  const head = ['Time (s)', 'Acceleration x (m/s^2)', 'Acceleration y (m/s^2)', 'Acceleration z (m/s^2)', 'Time (s)', 'Gyroscope x (rad/s)', 'Gyroscope y (rad/s)', 'Gyroscope z (rad/s)', 'Time (s)', 'Magnetic field x (µT)', 'Magnetic field y (µT)', 'Magnetic field z (µT)'];
  const body = rows.map((r) => {
    const c = r.split(',');
    return [c[0], c[1], c[2], c[3], c[0], c[4], c[5], c[6], c[0], c[7], c[8], c[9]].join(',');
  });
  const f = join(dir, 'Raw Data.csv');
  writeFileSync(f, [head.map((h) => `"${h}"`).join(','), ...body].join('\n') + '\n');
  const out = join(dir, 'raw-template.json');
  const r = cli(['columns', f, '--out', out]);
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /^.*Raw Data\.csv: phyphox, 2001 samples/);
  assert.match(r.stdout, /read as phyphox: no column mapping is needed; calibrate it as it is \(nothing written to /);
  assert.ok(!existsSync(out));
  const j = cli(['columns', f, '--json']);
  assert.equal(j.status, 0, j.stderr);
  const v = JSON.parse(j.stdout);
  assert.equal(v.format, 'phyphox');
  assert.equal(v.template, null);
});
