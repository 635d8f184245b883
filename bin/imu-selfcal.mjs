#!/usr/bin/env node
// imu-selfcal command line: calibrate / apply / simulate / evaluate / demo.
// Everything runs locally. Exit codes, by one rule:
//   0  success;
//   2  bad usage, found by the CLI before any work: an unknown command or flag, a missing or
//      stray argument, or a flag value that is not of its flag's form (not a number, not an
//      integer, a latitude outside ±90° or a longitude outside ±180°, not a calendar date
//      YYYY-MM-DD, not a format name); the message quotes what was typed, then the usage;
//   1  bad input: a file that cannot be read or is not valid, or a well-formed value that the
//      library refuses for a physical or model reason (a duration ≤ 0, gravity 98 m/s², a field
//      of 48500 µT, a date outside the World Magnetic Model); one line on stderr with its code.

import { parseArgs } from 'node:util';
import * as fs from 'node:fs';
import * as path from 'node:path';
import * as lib from '../js/index.js';

const FORMATS = ['generic_csv', 'sensor_logger', 'phyphox', 'json'];

const USAGE = `usage:
  imu-selfcal calibrate <file|folder> [--out DIR] [--options FILE] [--prior FILE] [--earth-field F,I] [--place LAT,LON[,YYYY-MM-DD]]
                        [--format F] [--import-options FILE] [--strict] [--force] [--json]
  imu-selfcal apply <calibration.json> <file> [--out FILE] [--format F] [--import-options FILE] [--strict] [--force] [--json]
  imu-selfcal simulate <scenario> [--seed N] [--duration S] [--rate HZ] [--poses K] --out FILE [--json]
                       (also writes <stem>.ref.csv and <stem>.truth.json beside FILE)
  imu-selfcal evaluate <calibrated.csv> <reference.csv> [--trajectory FILE] [--truth FILE] [--gravity G] [--format F] [--import-options FILE] [--json]
  imu-selfcal columns <file.csv> [--out TEMPLATE.json] [--force] [--json]
  imu-selfcal demo [--json]
  imu-selfcal --version

formats: ${FORMATS.join(', ')} (default: detected from the content)
--options FILE: calibration options (JSON); --import-options FILE: {format, mapping, resample_hz, auto_fix,
drop_incomplete_rows, negate_acc}
(JSON; \`columns\` lists a CSV's columns and writes a mapping template for it)
--prior FILE: an earlier calibration.json of the same sensor as the prior of this calibration
--duration S: the motion between the scenario's two 5-s rests: the recording is S + 10 s long, and
7·(K + 1) s more with --poses K ≥ 1 (K ≤ 4 extra 5-s rests on other faces first); default: the scenario's
--trajectory FILE: the trajectory.csv that calibrate wrote; its orientation is scored as BROAD scores a
filter (default: the trajectory.csv beside <calibrated.csv>, when there is one)
--json: the result as one JSON document on stdout; a failure as {"error": {code, message, file?, line?,
column?, sample?}} (code USAGE for bad usage), the message on stderr as without --json
--strict: exit 1 (after writing every file) when the calibration is flagged PRIOR_CONFLICT, i.e. not
to be trusted; without it that is a warning only, and calibration.json keeps the flag either way
--force: replace an existing output file that this command did not write (without it that is refused:
an input, a reference or a file of yours is never replaced by accident); an input file never is
\`imu-selfcal <command> --help\`: what the command does and writes
exit codes: 0 success, 1 bad input (a file, or a value the library refuses as physically implausible),
2 bad usage (unknown command or flag, a missing or stray argument, a value not of its flag's form)`;

/** `imu-selfcal <command> --help`: the command's own usage, what it reads and what it writes. */
const COMMAND_HELP = {
  calibrate: `usage: imu-selfcal calibrate <file|folder> [--out DIR] [--options FILE] [--prior FILE] [--earth-field F,I]
                             [--place LAT,LON[,YYYY-MM-DD]] [--format F] [--import-options FILE] [--strict] [--force] [--json]

Calibrates the 42 parameters of the recording's sensors and reconstructs its trajectory, on this
machine. <file|folder>: a CSV or JSON recording, a Sensor Logger folder or zip, a phyphox export.
Writes four files into DIR (default: <stem>.selfcal beside the input; files of an earlier run
there are replaced, other files of these names only with --force, an input file never is):
  calibration.json    the parameters with 1-sigma, the noise levels, the warnings that qualify the
                      calibration (e.g. PRIOR_CONFLICT, ONE_POSE) and what it was made from; give it
                      to \`apply\`, or to a later calibration with --prior
  calibrated.csv      the corrected signals (t_s, acc m/s², gyr rad/s, mag µT)
  trajectory.csv      per sample: orientation quaternion, position (m) and velocity (m/s) in the
                      navigation frame (x east, y north, z up), rest flag, magnetic weight; and
                      t_unix_s when the input's time stamps were epoch times
  trajectory.geojson  the path (placed at --place when given)
--options FILE        calibration options (JSON; misspelt fields are named with line and column)
--prior FILE          an earlier calibration.json of this sensor as the prior (options "prior")
--earth-field F,I     the earth's field there: intensity µT, inclination deg (checks the heading)
--place LAT,LON[,D]   the same from the World Magnetic Model, plus normal gravity; places the GeoJSON
--strict              exit 1 (after writing) when the calibration is flagged PRIOR_CONFLICT
--force               replace files of these names in DIR that an earlier run did not write
--json                the summary as one JSON document on stdout`,
  apply: `usage: imu-selfcal apply <calibration.json> <file> [--out FILE] [--format F] [--import-options FILE] [--strict] [--force] [--json]

Corrects another recording of the same sensor with a saved calibration. Writes the corrected
signals to FILE (default: <stem>.calibrated.csv beside the input). Prints what the import did, as
calibrate does (format, samples, the import's report: columns and units, rows dropped,
resampling). The recording's own warnings (GAP, RESAMPLED, …), those the calibration was saved
with (CALIBRATION_WARNINGS) and what applying it finds (MAG_NOT_CALIBRATED) go to stderr, and
with --json into its warnings, the recording's first.
--strict              exit 1 (after writing) when the calibration was flagged PRIOR_CONFLICT
--force               replace FILE when it exists (without it that is refused: it may be yours;
                      the default FILE of an earlier apply is replaced)`,
  simulate: `usage: imu-selfcal simulate <scenario> [--seed N] [--duration S] [--rate HZ] [--poses K] --out FILE [--json]

Simulates a recording with known sensor errors (DESIGN §9). Scenarios: torso_walk, phone_check,
wrist_walk. Writes FILE (generic CSV), <stem>.ref.csv (its reference: orientation, position,
movement flag, for \`evaluate\`) and <stem>.truth.json (the true 42 parameters) beside it; a second
run with the same --out replaces them, but a file simulate did not write (--out included) is
never overwritten.
--duration S          the motion between the two 5-s rests (the recording is S + 10 s long)
--poses K             K ≤ 4 extra 5-s rests on other faces first (7·(K + 1) s more)`,
  evaluate: `usage: imu-selfcal evaluate <calibrated.csv> <reference.csv> [--trajectory FILE] [--truth FILE] [--gravity G] [--format F] [--import-options FILE] [--json]

Scores signals against a reference (DESIGN §8): orientation RMSE of gyro integration, velocity and
position after 10 s, and with a trajectory BROAD's fused-orientation RMSE. Writes nothing. Prints
what the import of <calibrated.csv> did, as calibrate does; its own warnings (GAP, …) go to stderr.
--trajectory FILE     the trajectory.csv that calibrate wrote (default: the one beside <calibrated.csv>)
--truth FILE          a simulation's <stem>.truth.json, for the accelerometer and gyroscope RMSE against
                      the true signals; every sample is then scored, as bench:accuracy scores a
                      simulation (default: the one simulate wrote beside <stem>.ref.csv)`,
  columns: `usage: imu-selfcal columns <file.csv> [--out TEMPLATE.json] [--force] [--json]

Lists a CSV's columns and what the header detection made of them; with --out, writes a mapping
template to edit and pass as --import-options (an existing TEMPLATE.json, perhaps edited, is
replaced only with --force). A file that another reader takes as it is (phyphox, Sensor Logger
streams, JSON) needs no mapping: it says so, and writes nothing.`,
  demo: `usage: imu-selfcal demo [--json]

Calibrates the bundled sample recording (a simulated walk) and prints the before/after table
against its known truth. Writes nothing.`,
};
const SCENARIOS = ['torso_walk', 'phone_check', 'wrist_walk'];

class UsageError extends Error {}

// --json anywhere on the command line: failures too are reported as JSON on stdout.
const JSON_MODE = process.argv.slice(2).includes('--json');

/** "ENOTDIR: not a directory, mkdir '/x'" → "not a directory" (Node's system errors). */
function systemReason(e) {
  return String(e.message).replace(/^E[A-Z]+: /, '').replace(/, [a-z]+ '.*'$/, '');
}

/** A Node fs error as the IO error it is: what could not be done to which path, and why. */
function ioError(what, e, file) {
  return Object.assign(new Error(`${what}: ${systemReason(e)}`), { code: 'IO', file });
}

/**
 * Make the output folder (and its parents) before any work whose result would go there;
 * returns the topmost folder it created (undefined when it existed), to remove on failure.
 */
function makeOutputFolder(dir) {
  let created;
  try {
    created = mkdirs(dir);
  } catch (e) {
    throw ioError(`cannot create the output folder ${dir}`, e, dir);
  }
  // (a file of that name is found here, before the solve, not when the first file is written)
  if (!fs.statSync(dir).isDirectory()) {
    throw Object.assign(new Error(`the output folder ${dir} is a file, not a folder: give another --out`), { code: 'IO', file: dir });
  }
  try {
    fs.accessSync(dir, fs.constants.W_OK);
  } catch (e) {
    throw ioError(`cannot write into the output folder ${dir}`, e, dir);
  }
  return created;
}

/**
 * `mkdir -p`, one level at a time: Node 20's `mkdirSync(…, {recursive: true})` loops for ever
 * where a parent cannot take folders (`--out /proc/x`). Returns the first folder created, as
 * the recursive form does (undefined when `dir` existed).
 */
function mkdirs(dir) {
  const missing = [];
  for (let d = path.resolve(dir); !fs.existsSync(d); d = path.dirname(d)) {
    missing.push(d);
    if (path.dirname(d) === d) break;
  }
  for (const d of missing.reverse()) fs.mkdirSync(d);
  return missing[0];
}

/** Remove the (empty) folders makeOutputFolder created, from `dir` up to `created`. */
function removeCreatedFolders(dir, created) {
  if (!created) return;
  const top = path.resolve(created);
  for (let d = path.resolve(dir); d.startsWith(top); d = path.dirname(d)) {
    try {
      fs.rmdirSync(d);
    } catch {
      return; // not empty: keep it and its parents
    }
    if (d === top) return;
  }
}

/** An input file's bytes; a failure is an IO error that says it was reading. */
function readInput(file) {
  try {
    return fs.readFileSync(file);
  } catch (e) {
    throw ioError(`cannot read ${file}`, e, file);
  }
}

function fail(e) {
  // Any other fs error (writing a file): the code IO once, not Node's code twice.
  if (e && e.syscall && typeof e.code === 'string' && /^E[A-Z]+$/.test(e.code)) {
    // (inputs are read through `readInput`, which says so: an `open` failing here is a write)
    const verb = { open: 'write', mkdir: 'create the folder', rmdir: 'remove', read: 'read', write: 'write', scandir: 'list the folder' }[e.syscall] || e.syscall;
    e = ioError(`cannot ${verb}${e.path ? ` ${e.path}` : ''}`, e, e.path);
  }
  const usage = e instanceof UsageError;
  const msg = String((e && e.message) || e).replace(/\s*\n\s*/g, ' ');
  // With --json a script reads stdout: one JSON document says what failed, and where.
  if (JSON_MODE) {
    const error = { code: usage ? 'USAGE' : (e && e.code) || 'INTERNAL', message: msg };
    for (const k of ['file', 'line', 'column', 'sample']) if (e && e[k] !== undefined && e[k] !== null) error[k] = e[k];
    process.stdout.write(JSON.stringify({ error }) + '\n');
  }
  if (usage) {
    process.stderr.write(`imu-selfcal: ${msg}\n${USAGE}\n`);
    process.exit(2);
  }
  const code = e && e.code ? `${e.code}: ` : '';
  process.stderr.write(`imu-selfcal: ${code}${msg}\n`);
  process.exit(1);
}

/**
 * Write `pieces` (strings, e.g. lib.toCalibratedCsvChunks) to `file` one after the other: a long
 * recording's CSV never exists as one string (60 min at 285 Hz: 106 MB, then a Buffer of it).
 * A failure part-way removes the part written (an earlier run's file is gone either way).
 */
function writePieces(file, pieces) {
  const fd = fs.openSync(file, 'w');
  try {
    for (const s of pieces) {
      const b = Buffer.from(s);
      for (let off = 0; off < b.length; ) off += fs.writeSync(fd, b, off, b.length - off);
    }
  } catch (e) {
    fs.closeSync(fd);
    try {
      fs.unlinkSync(file);
    } catch {
      // already gone
    }
    throw e;
  }
  fs.closeSync(fd);
}

function readInputs(p) {
  let st;
  try {
    st = fs.statSync(p);
  } catch {
    throw Object.assign(new Error(`no such file or folder: ${p}`), { code: 'IO', file: p });
  }
  if (st.isDirectory()) {
    // A folder (e.g. an unzipped Sensor Logger export): every regular file in it.
    const names = fs.readdirSync(p).filter((n) => !n.startsWith('.') && fs.statSync(path.join(p, n)).isFile()).sort();
    if (names.length === 0) throw Object.assign(new Error(`folder ${p} holds no file`), { code: 'IO', file: p });
    return names.map((n) => ({ name: n, bytes: readInput(path.join(p, n)), path: path.resolve(p, n) }));
  }
  return [{ name: path.basename(p), bytes: readInput(p), path: path.resolve(p) }];
}

function realish(p) {
  try {
    return fs.realpathSync(p);
  } catch {
    return path.resolve(p);
  }
}

/** Device and inode of an existing file (null when there is none). */
function fileId(p) {
  try {
    const st = fs.statSync(p);
    return `${st.dev}:${st.ino}`;
  } catch {
    return null;
  }
}

// Refuse to write over any input file: by its real path (symbolic links) and by device + inode
// (a hard link has its own path but is the same file).
function guardOutput(out, inputs) {
  const o = realish(out);
  const oid = fileId(out);
  for (const i of inputs) {
    if (realish(i.path) === o || (oid !== null && fileId(i.path) === oid)) {
      const how = path.resolve(out) === path.resolve(i.path) ? '' : ` (--out ${out} is the same file)`;
      throw Object.assign(new Error(`refusing to overwrite the input file ${i.path}${how}`), { code: 'IO', file: i.path });
    }
  }
}

/**
 * An existing file at `out` may be the user's: replacing it loses data (a reference, a
 * recording, a hand-edited template), so it is refused unless --force. A symbolic link is
 * refused too: writing would replace the file it points to. `ours`: the file is known to be an
 * earlier run's output (calibrate's folder with its calibration.json; apply's default
 * <stem>.calibrated.csv with the header it writes).
 */
function guardExisting(out, force, ours = false) {
  let st;
  try {
    st = fs.lstatSync(out);
  } catch {
    return; // (nothing there: written anew)
  }
  if (force) return;
  if (st.isSymbolicLink()) {
    throw Object.assign(new Error(`refusing to write through the symbolic link ${out} (it would replace ${fs.readlinkSync(out)}); give --force to do so, or another --out`), { code: 'IO', file: out });
  }
  if (ours) return;
  if (st.isDirectory()) throw Object.assign(new Error(`${out} is a folder, not a file`), { code: 'IO', file: out });
  throw Object.assign(new Error(`refusing to replace ${out}: it exists and may not be this command's output (give --force to replace it, or another --out)`), { code: 'IO', file: out });
}

/** The first line of a file ('' when it cannot be read). */
function firstLine(file) {
  try {
    const fd = fs.openSync(file, 'r');
    try {
      const buf = Buffer.alloc(4096);
      const n = fs.readSync(fd, buf, 0, buf.length, 0);
      return buf.subarray(0, n).toString('utf8').split(/\r?\n/, 1)[0];
    } finally {
      fs.closeSync(fd);
    }
  } catch {
    return '';
  }
}

/** Is `dir` the output folder of an earlier calibrate run (its calibration.json is one)? */
function isEarlierRun(dir) {
  try {
    lib.parseCalibration(fs.readFileSync(path.join(dir, 'calibration.json'), 'utf8'));
    return true;
  } catch {
    return false;
  }
}

function stemOf(p) {
  let b = path.basename(p);
  for (const ext of ['.zip', '.csv', '.json', '.txt']) if (b.toLowerCase().endsWith(ext)) b = b.slice(0, -ext.length);
  if (b.endsWith('.imu')) b = b.slice(0, -4);
  return b || 'recording';
}

// A progress bar on stderr, only when it is a terminal (and not with --json).
function progressBar(enabled) {
  if (!enabled || !process.stderr.isTTY) return { update() {}, done() {} };
  let last = 0;
  return {
    update(p) {
      const now = Date.now();
      if (now - last < 50 && p.stage !== 'done') return;
      last = now;
      const w = 30;
      const f = Math.max(0, Math.min(1, p.fraction || 0));
      const bar = '#'.repeat(Math.round(f * w)).padEnd(w, '.');
      const cost = Number.isFinite(p.cost) ? p.cost.toPrecision(6) : '-';
      process.stderr.write(`\r[${bar}] ${(f * 100).toFixed(0).padStart(3)}% ${p.stage.padEnd(8)} it ${String(p.iteration).padStart(3)} cost ${cost}   `);
    },
    done() {
      process.stderr.write('\r' + ' '.repeat(78) + '\r');
    },
  };
}

function loadOptions(file) {
  const options = loadJsonObject(file, 'options');
  if (!file) return options;
  // Checked here, on the file's own text, to name the file and the line and column: a misspelt
  // or unknown field is an error (with the nearest valid name), not a default silently used.
  try {
    lib.parseOptions(fs.readFileSync(file, 'utf8'));
  } catch (e) {
    // the library's message starts with its location ("line L, column C: "): said once, after the file
    const at = e.line ? `, line ${e.line}${e.column ? `, column ${e.column}` : ''}` : '';
    const msg = String(e.message).replace(/^line \d+(, column \d+)?: /, '');
    throw Object.assign(new Error(`options file ${file}${at}: ${msg}`), { code: e.code || 'INVALID_OPTIONS', file, line: e.line, column: e.column });
  }
  return options;
}

/** A flag's number (`integer`: a whole number); not one of that form is a usage error. */
function flagNumber(v, name, { integer = false } = {}) {
  if (v === undefined) return undefined;
  const x = Number(v);
  if (String(v).trim() === '' || !Number.isFinite(x) || (integer && !Number.isInteger(x))) {
    throw new UsageError(`--${name} needs ${integer ? 'a whole number' : 'a number'}, got '${v}'`);
  }
  return x;
}

/** `--earth-field F,I`: the earth's field intensity (µT) and inclination (deg) at the place. */
function parseEarthField(v) {
  const parts = String(v).split(',').map((x) => x.trim());
  const [f, i] = parts.map(Number);
  if (parts.length !== 2 || parts.some((x) => x === '') || !Number.isFinite(f) || !Number.isFinite(i)) {
    throw new UsageError(`--earth-field needs INTENSITY_uT,INCLINATION_deg (e.g. 49.6,68.2, from a geomagnetic model for the place), got '${v}'`);
  }
  return { magnitude_ut: f, inclination_deg: i };
}

/** `--place LAT,LON[,YYYY-MM-DD]` (date: today, UTC). */
function parsePlace(v) {
  const parts = String(v).split(',').map((x) => x.trim());
  const [lat, lon] = parts.slice(0, 2).map(Number);
  const date = parts[2];
  // A calendar date: 2021-02-30 would roll over to March in Date.
  const realDate = (d) => /^\d{4}-\d{2}-\d{2}$/.test(d) && new Date(`${d}T00:00:00Z`).toISOString().slice(0, 10) === d;
  if (
    parts.length < 2 ||
    parts.length > 3 ||
    parts.slice(0, 2).some((x) => x === '') ||
    !Number.isFinite(lat) ||
    !Number.isFinite(lon) ||
    Math.abs(lat) > 90 ||
    Math.abs(lon) > 180 ||
    (date !== undefined && !realDate(date))
  ) {
    throw new UsageError(`--place needs LAT,LON[,YYYY-MM-DD] in degrees (latitude −90…90, longitude −180…180; e.g. 52.512,13.327,2021-06-01), got '${v}'`);
  }
  return { lat_deg: lat, lon_deg: lon, date: parts[2] ?? new Date().toISOString().slice(0, 10) };
}

/** Said where the field's inclination is negative and not checked against the place's. */
const UPWARD_FIELD = 'a field pointing up is the southern hemisphere\'s, or that of an accelerometer of the opposite sign (iOS Core Motion\'s, −1 g up at rest), which mirrors the trajectory: import it with --import-options FILE holding {"negate_acc": true}';

/** What the heading is referred to, in a few words. */
function headingLine(tr) {
  const r = tr.headingReference;
  if (!r) return tr.heading;
  let check = r.is_earth_field === true ? 'matches the declared earth field' : r.is_earth_field === false ? 'not the earth\'s field' : 'not checked: pass --earth-field';
  if (r.is_earth_field !== true && r.inclination_deg < 0) check += `; ${UPWARD_FIELD}`;
  return `${tr.heading} (field at t = ${fmt(r.t_start, 1)}–${fmt(r.t_end, 1)} s: ${r.magnitude_ut.toFixed(1)} µT, inclination ${r.inclination_deg.toFixed(1)}°; ${check})`;
}

/**
 * The character offset of `text`'s first JSON syntax error (RFC 8259), -1 if there is none:
 * V8 gives no position for an unexpected character (`"rest": tru}`), only the text around it.
 */
function jsonSyntaxErrorAt(text) {
  let i = 0;
  const fail = () => {
    throw i;
  };
  const ws = () => {
    while (i < text.length && ' \t\n\r'.includes(text[i])) i++;
  };
  const expect = (c) => (text[i] === c ? i++ : fail());
  const string = () => {
    expect('"');
    while (text[i] !== '"') {
      if (i >= text.length || text.charCodeAt(i) < 0x20) fail();
      if (text[i++] === '\\') {
        if ('"\\/bfnrt'.includes(text[i]) && i < text.length) i++;
        else if (text[i] === 'u') {
          i++;
          for (let k = 0; k < 4; k++) /[0-9a-fA-F]/.test(text[i] ?? '') ? i++ : fail();
        } else fail();
      }
    }
    i++;
  };
  const digits = () => {
    if (!/[0-9]/.test(text[i] ?? '')) fail();
    while (/[0-9]/.test(text[i] ?? '')) i++;
  };
  const value = () => {
    ws();
    const c = text[i];
    if (c === '{' || c === '[') {
      const close = c === '{' ? '}' : ']';
      i++;
      ws();
      if (text[i] === close) return i++;
      for (;;) {
        if (c === '{') {
          ws();
          string();
          ws();
          expect(':');
        }
        value();
        ws();
        if (text[i] === ',') i++;
        else return expect(close);
      }
    }
    if (c === '"') return string();
    for (const word of ['true', 'false', 'null']) {
      if (c === word[0]) {
        for (const ch of word) expect(ch);
        return;
      }
    }
    if (c === '-') i++;
    if (text[i] === '0') i++;
    else digits();
    if (text[i] === '.') {
      i++;
      digits();
    }
    if (text[i] === 'e' || text[i] === 'E') {
      i++;
      if (text[i] === '+' || text[i] === '-') i++;
      digits();
    }
  };
  try {
    value();
    ws();
    if (i < text.length) fail();
    return -1;
  } catch (at) {
    // (nested beyond the stack, 10⁵ deep: no position, V8's message alone)
    if (at instanceof RangeError) return -1;
    if (typeof at !== 'number') throw at;
    return Math.min(at, text.length);
  }
}

/** A JSON file's object (`what` names it in errors); `{}` without a file. */
function loadJsonObject(file, what) {
  if (!file) return {};
  let text;
  try {
    text = fs.readFileSync(file, 'utf8');
  } catch {
    throw Object.assign(new Error(`cannot read ${what} file ${file}`), { code: 'IO', file });
  }
  // a byte-order mark (an editor's on Windows) is not part of the JSON
  if (text.startsWith('\uFEFF')) text = text.slice(1);
  let v;
  try {
    v = JSON.parse(text);
  } catch (e) {
    // V8 says "at position 28" (a character offset), or for an unexpected character only the
    // text around it: give the line and column instead
    const m = /at position (\d+)/.exec(e.message);
    const at = m ? Number(m[1]) : jsonSyntaxErrorAt(text);
    let where = '';
    let reason = e.message;
    let line;
    let column;
    if (at >= 0) {
      const before = text.slice(0, at);
      line = before.split('\n').length;
      column = at - before.lastIndexOf('\n');
      where = `, line ${line}, column ${column}`;
      reason = m
        ? e.message.replace(/ in JSON at position \d+( \(line \d+ column \d+\))?/, '')
        : at === text.length
          ? 'unexpected end of JSON input'
          : `unexpected ${'\r\n'.includes(text[at]) ? 'end of line' : JSON.stringify(text[at])}, not valid JSON`;
    }
    throw Object.assign(new Error(`${what} file ${file}${where}: ${reason}`), { code: 'INVALID_OPTIONS', file, line, column });
  }
  if (v === null || typeof v !== 'object' || Array.isArray(v)) {
    throw Object.assign(new Error(`${what} file ${file}: expected a JSON object`), { code: 'INVALID_OPTIONS', file });
  }
  return v;
}

/** Import `p` with `--format` and `--import-options` (format, column mapping, resampling). */
function importFrom(p, o) {
  const inputs = readInputs(p);
  const file = o['import-options'];
  const io = loadJsonObject(file, 'import options');
  if (o.format) io.format = o.format;
  try {
    const imp = lib.importFiles(inputs.map(({ name, bytes }) => ({ name, bytes })), Object.keys(io).length ? io : null);
    // The files' bytes are not needed any more (the recording is made): a 60-min CSV's 197 MB
    // stayed alive through the whole calibration. `inputs` keeps the paths, for guardOutput.
    for (const i of inputs) i.bytes = null;
    return { inputs, imp };
  } catch (e) {
    if (e.code === 'INVALID_OPTIONS' && file) {
      e.message = `import options file ${file}: ${e.message}`;
      e.file ??= file;
    }
    // Columns whose names say nothing: say how to choose them (not when the file has too few
    // columns to be a recording, or only gravity-free ones: no choice can help there).
    if (e.code === 'MISSING_COLUMN' && inputs.length === 1 && !/linear|needs at least seven/.test(e.message)) {
      e.message += `. Choose them by hand: \`imu-selfcal columns ${p}\` lists the columns and writes a template for --import-options`;
    }
    throw e;
  }
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined || (typeof v === 'number' && !Number.isFinite(v))) return '—';
  if (typeof v !== 'number') return String(v);
  return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(3) : v.toFixed(digits);
}

const METRIC_ROWS = [
  ['acc_rmse_mps2', 'accelerometer RMSE (m/s^2)'],
  ['gyr_rmse_dps', 'gyroscope RMSE (deg/s)'],
  ['orientation_rmse_deg', 'orientation RMSE, gyro strapdown (deg)'],
  ['velocity_10s_mps', 'velocity error after 10 s (m/s)'],
  ['position_10s_m', 'position error after 10 s (m)'],
  ['integrated_acc_10s_mps', 'integrated-acc velocity error 10 s (m/s)'],
  ['integrated_acc_position_10s_m', 'integrated-acc position error 10 s (m)'],
  ['integrated_acc_position_10s_best_bias_m', '  … with the best constant bias, oracle (m)'],
  ['windows', '10-s windows scored'],
  ['fused_total_deg', 'navigation orientation RMSE, total (deg)'],
  ['fused_heading_deg', '  … heading (deg)'],
  ['fused_inclination_deg', '  … inclination (deg)'],
];

function table(columns) {
  // columns: [{title, metrics, digits?}] (digits: decimals of that column; default 4)
  const w0 = Math.max(...METRIC_ROWS.map((r) => r[1].length));
  const ws = columns.map((c) => Math.max(14, c.title.length + 2));
  const head = 'metric'.padEnd(w0) + columns.map((c, i) => c.title.padStart(ws[i])).join('');
  const lines = [head, '-'.repeat(head.length)];
  for (const [k, label] of METRIC_ROWS) {
    lines.push(label.padEnd(w0) + columns.map((c, i) => fmt(c.metrics[k], k === 'windows' ? 0 : c.digits ?? 4).padStart(ws[i])).join(''));
  }
  return lines.join('\n');
}

/** Why the signal RMSE rows are empty, when they are (a reference has no true signals). */
function truthNote(metrics) {
  const absent = (k) => !Number.isFinite(metrics[k]);
  if (!absent('acc_rmse_mps2') && !absent('gyr_rmse_dps')) return '';
  return '\n(accelerometer and gyroscope RMSE: —, they need the true signals, which only a simulation has: --truth <stem>.truth.json, the file simulate wrote, found beside <stem>.ref.csv)';
}

/** `text` in lines of at most `width` characters (at spaces), the later ones indented. */
function wrap(text, width = 100, indent = '    ') {
  const lines = [];
  let line = '';
  for (const word of String(text).split(/\s+/)) {
    if (line && (line + ' ' + word).length > width) {
      lines.push(line);
      line = indent + word;
    } else line = line ? `${line} ${word}` : word;
  }
  if (line) lines.push(line);
  return lines.join('\n');
}

/** A metric's name for a sentence ("… heading" rows named with the row they belong to). */
function metricName(k) {
  const i = METRIC_ROWS.findIndex((r) => r[0] === k);
  const label = METRIC_ROWS[i][1];
  if (!label.startsWith('  … ')) return label.replace(/ \([^)]*\)$/, '');
  let parent = i - 1;
  while (parent > 0 && METRIC_ROWS[parent][1].startsWith('  … ')) parent--;
  return `${METRIC_ROWS[parent][1].replace(/ \([^)]*\)$/, '')}, ${label.slice(4).replace(/ \([^)]*\)$/, '')}`;
}

function improvement(before, after) {
  const out = {};
  for (const [k] of METRIC_ROWS) {
    const b = before[k];
    const a = after[k];
    out[k] = k !== 'windows' && Number.isFinite(b) && Number.isFinite(a) && b !== 0 ? ((b - a) / b) * 100 : null;
  }
  return out;
}

/**
 * What the import of `src` did, as calibrate, apply and evaluate say it (one wording for the
 * three): the format, the samples and duration, the importer's report (the columns and their
 * units, rows dropped — a cut-off last line, repeated rows —, resampling, what was fixed) and,
 * for epoch time stamps, what t = 0 s is. Taken when the recording is imported (calibrate lets
 * its arrays go before it prints). `lines(timeNote)`: the text lines (`timeNote` ends the time
 * line: where the absolute time is kept); `json`: the fields of a --json summary.
 */
function importSummary(src, imp) {
  const r = imp.recording;
  const unix = imp.timeOriginUnix ? imp.timeOriginS : null;
  const report = imp.report;
  const head = `${src}: ${imp.format}${imp.platform ? ` (${imp.platform})` : ''}, ${r.length} samples, ${fmt(r.duration, 1)} s${r.hasMag ? ', with magnetometer' : ', 6-DoF'}`;
  return {
    lines(timeNote = '') {
      const lines = [head, ...report.map((x) => `  import: ${x}`)];
      if (unix !== null) lines.push(`  time: t = 0 s is ${new Date(Math.round(unix * 1000)).toISOString()} (Unix ${unix.toFixed(3)} s)${timeNote}`);
      return lines;
    },
    json: { format: imp.format, platform: imp.platform, import_report: report, samples: r.length },
  };
}

/** A warning on stderr, as apply and evaluate give them (stdout may be --json). */
function warnStderr(w) {
  process.stderr.write(`imu-selfcal: warning: ${w.code}: ${w.message}\n`);
}

/**
 * --strict: exit 1, after every file is written, when the calibration is flagged
 * PRIOR_CONFLICT (made now, or saved so: CALIBRATION_WARNINGS names it).
 */
function strictCheck(o, warnings, what) {
  if (!o.strict) return;
  const flagged = warnings.some((w) => w.code === 'PRIOR_CONFLICT' || (w.code === 'CALIBRATION_WARNINGS' && w.message.includes('PRIOR_CONFLICT')));
  if (!flagged) return;
  process.stderr.write(`imu-selfcal: --strict: ${what} is flagged PRIOR_CONFLICT (the data do not fit the sensor model: not to be trusted); the files were written\n`);
  process.exitCode = 1;
}

async function cmdCalibrate(args, o) {
  if (args.length !== 1) throw new UsageError('calibrate needs exactly one <file|folder>');
  const src = args[0];
  const { inputs, imp } = importFrom(src, o);
  const told = importSummary(src, imp);
  const options = loadOptions(o.options);
  // --prior: an earlier calibration of this sensor as the prior (options {"prior": ...} takes its text)
  if (o.prior !== undefined) {
    if (options.prior !== undefined && options.prior !== null) throw new UsageError(`--prior ${o.prior} and the options file's "prior" both give a prior: keep one`);
    options.prior = readCalibrationFile(o.prior).json;
  }
  // --place: the earth's field there from the World Magnetic Model (computed here), for the
  // heading check (unless --earth-field gives it) and to put the GeoJSON on the map
  const place = o.place !== undefined ? parsePlace(o.place) : null;
  const model = place ? lib.earthFieldAt(place) : null;
  if (model && !options.earth_field) options.earth_field = { magnitude_ut: model.magnitude_ut, inclination_deg: model.inclination_deg };
  // and the local (normal) gravity, unless the options file sets it
  if (model && options.gravity === undefined) options.gravity = model.normal_gravity_mps2;
  if (o['earth-field'] !== undefined) options.earth_field = parseEarthField(o['earth-field']);
  // default beside the input, as the help says (it was the working directory)
  const outDir = o.out || path.join(path.dirname(src), `${stemOf(src)}.selfcal`);
  const files = ['calibration.json', 'calibrated.csv', 'trajectory.csv', 'trajectory.geojson'].map((f) => path.join(outDir, f));
  // the prior's file is an input too (R7: `--prior rec.selfcal/calibration.json` was replaced)
  const guarded = o.prior !== undefined ? [...inputs, { path: path.resolve(o.prior) }] : inputs;
  for (const f of files) guardOutput(f, guarded);
  // an earlier run's four files are replaced (the help says so); anyone else's are not
  const earlier = isEarlierRun(outDir);
  for (const f of files) guardExisting(f, o.force, earlier);
  // The folder is made (or found unusable) before the solve, which may take minutes.
  const created = makeOutputFolder(outDir);
  const bar = progressBar(!o.json);
  const t0 = Date.now();
  let result;
  try {
    result = lib.calibrate(imp.recording, options, (p) => bar.update(p));
  } catch (e) {
    removeCreatedFolders(outDir, created);
    throw e;
  } finally {
    bar.done();
  }
  const ms = Date.now() - t0;
  imp.recording = null; // (82 MB for 60 min at 285 Hz) the corrected signals are in `result`
  fs.writeFileSync(files[0], result.calibrationJson + '\n');
  writePieces(files[1], lib.toCalibratedCsvChunks(result));
  // epoch time stamps: the trajectory keeps its absolute time (t_unix_s), to line it up with GPS
  const unix = imp.timeOriginUnix ? { unixTimeOriginS: imp.timeOriginS } : undefined;
  writePieces(files[2], lib.toTrajectoryCsvChunks(result, unix));
  // At the place, the local frame's y axis is magnetic north when the heading is absolute
  // (GeoOrigin.heading_deg = −D); otherwise its direction is not known and is left at north.
  const origin = place ? { lat_deg: place.lat_deg, lon_deg: place.lon_deg, heading_deg: result.trajectory.heading === 'absolute' ? -model.declination_deg : 0 } : null;
  fs.writeFileSync(files[3], lib.toGeoJson(result, origin, unix));
  const s = result.summary;
  if (o.json) {
    process.stdout.write(
      JSON.stringify(
        {
          input: src,
          ...told.json,
          out: outDir,
          files,
          time_ms: ms,
          unix_time_origin_s: unix ? imp.timeOriginS : null,
          summary: s,
          parameters: result.parameters,
          rest_periods: result.restPeriods.length,
          disturbed_spans: result.disturbedSpans.length,
          heading: result.trajectory.heading,
          heading_reference: result.trajectory.headingReference,
          place: place ? { ...place, model_field: model } : null,
        },
        null,
        1,
      ) + '\n',
    );
    strictCheck(o, s.warnings || [], 'the calibration');
    return;
  }
  const lines = [];
  lines.push(...told.lines('; trajectory.csv has t_unix_s'));
  lines.push(`solver: ${s.termination} after ${s.iterations} iterations, cost ${fmt(s.initial_cost)} -> ${fmt(s.final_cost)}, ${ms} ms`);
  lines.push(`detected: ${result.restPeriods.length} rest periods, ${result.disturbedSpans.length} magnetically disturbed spans, heading ${headingLine(result.trajectory)}`);
  for (const w of s.warnings || []) lines.push(`  warning ${w.code}: ${w.message}`);
  if (model) {
    lines.push(`place ${place.lat_deg}, ${place.lon_deg} on ${place.date}: World Magnetic Model field ${model.magnitude_ut.toFixed(2)} µT, inclination ${model.inclination_deg.toFixed(2)}°, declination ${model.declination_deg.toFixed(2)}°, normal gravity ${model.normal_gravity_mps2.toFixed(4)} m/s²${result.calibration.gravity === model.normal_gravity_mps2 ? ' (used)' : ''}${result.trajectory.heading === 'absolute' ? ' (trajectory.geojson is turned to true north by it)' : ' (the heading is not magnetic north: trajectory.geojson is placed there but not turned)'}`);
  }
  lines.push('');
  lines.push(`${'parameter'.padEnd(10)} ${'value'.padStart(12)} ${'1-sigma'.padStart(11)}  unit             obs`);
  for (const p of result.parameters) {
    lines.push(`${p.name.padEnd(10)} ${fmt(p.value, 5).padStart(12)} ${fmt(p.sigma, 5).padStart(11)}  ${p.unit.padEnd(16)} ${p.observable ? 'yes' : p.estimated ? 'no' : 'fixed'}`);
  }
  lines.push('');
  lines.push(`wrote ${files.join(', ')}`);
  process.stdout.write(lines.join('\n') + '\n');
  strictCheck(o, s.warnings || [], 'the calibration');
}

/**
 * A calibration.json read and parsed on its own, so that its errors name the file (the
 * library's message says only "line L, column C: …") and none is mistaken for one of the
 * recording's. Returns its text and the parsed calibration.
 */
function readCalibrationFile(calFile) {
  let json;
  try {
    json = fs.readFileSync(calFile, 'utf8');
  } catch {
    throw Object.assign(new Error(`cannot read ${calFile}`), { code: 'IO', file: calFile });
  }
  try {
    return { json, calibration: lib.parseCalibration(json) };
  } catch (e) {
    const reason = String(e.message).replace(/^line \d+, column \d+: /, '');
    const where = e.line ? `, line ${e.line}${e.column ? `, column ${e.column}` : ''}` : '';
    throw Object.assign(new Error(`calibration file ${calFile}${where}: ${reason}`), { code: e.code || 'INVALID_CALIBRATION', file: calFile, line: e.line, column: e.column });
  }
}

async function cmdApply(args, o) {
  if (args.length !== 2) throw new UsageError('apply needs <calibration.json> <file>');
  const [calFile, src] = args;
  const { calibration } = readCalibrationFile(calFile);
  const { inputs, imp } = importFrom(src, o);
  const told = importSummary(src, imp);
  const out = o.out || path.join(path.dirname(src), `${stemOf(src)}.calibrated.csv`);
  guardOutput(out, [...inputs, { path: path.resolve(calFile) }]);
  const corrected = lib.apply(calibration, imp.recording);
  const chunks = lib.toCalibratedCsvChunks(corrected);
  const first = chunks.next();
  const header = first.done ? '' : first.value.split('\n', 1)[0];
  // apply's own default output, as it writes it (its header), is an earlier run's: replaced
  // without --force, as calibrate replaces its folder's files. An --out named by hand is not
  // assumed to be (a recording of the user's in this format has the same header).
  guardExisting(out, o.force, !o.out && header !== '' && firstLine(out) === header);
  writePieces(
    out,
    (function* () {
      if (!first.done) yield first.value;
      yield* chunks;
    })(),
  );
  // what the import did, as calibrate says it (the CSV written has relative t_s: the absolute
  // time is in the time line only)
  if (!o.json) process.stdout.write(told.lines().join('\n') + '\n');
  // the recording's own warnings (GAP, RESAMPLED, …: the corrected signals keep them), then
  // what applying the calibration found (MAG_NOT_CALIBRATED: made without a magnetometer;
  // CALIBRATION_WARNINGS: those it was saved with)
  const warnings = corrected.warnings ?? [];
  for (const w of warnings) warnStderr(w);
  if (o.json) process.stdout.write(JSON.stringify({ input: src, ...told.json, out, samples: corrected.length, warnings }) + '\n');
  else process.stdout.write(`wrote ${out} (${corrected.length} samples)\n`);
  strictCheck(o, warnings, `the calibration ${calFile}`);
}

async function cmdSimulate(args, o) {
  if (args.length !== 1) throw new UsageError('simulate needs exactly one <scenario>');
  if (!SCENARIOS.includes(args[0])) throw new UsageError(`unknown scenario '${args[0]}' (one of ${SCENARIOS.join(', ')})`);
  if (!o.out) throw new UsageError('simulate needs --out FILE');
  const seed = flagNumber(o.seed, 'seed', { integer: true });
  const opts = { seed, duration: flagNumber(o.duration, 'duration'), rate: flagNumber(o.rate, 'rate'), extraRestPoses: flagNumber(o.poses, 'poses', { integer: true }) };
  const out = o.out;
  const dir = path.dirname(out);
  const stem = stemOf(out);
  const ref = path.join(dir, `${stem}.ref.csv`);
  const truth = path.join(dir, `${stem}.truth.json`);
  if (realish(out) === realish(ref) || realish(out) === realish(truth)) {
    throw Object.assign(new Error(`--out ${out} would collide with its own reference/truth file`), { code: 'IO' });
  }
  guardSimulationFiles(out, ref, truth);
  // --poses K: K extra rest poses (other faces) before the scenario
  const sim = lib.simulate(args[0], opts);
  makeOutputFolder(dir);
  fs.writeFileSync(out, sim.recording.toCsv());
  fs.writeFileSync(ref, sim.refCsv);
  fs.writeFileSync(
    truth,
    // config: what evaluate needs to simulate the same recording again for its true signals
    JSON.stringify({ scenario: sim.scenario, seed: seed ?? 1, config: { duration: opts.duration ?? null, rate: opts.rate ?? null, poses: opts.extraRestPoses ?? 0 }, parameters: sim.truth.parameters, model: sim.truth.model, earth_field: sim.truth.earthField, scenario_start_s: sim.truth.scenarioStartS }, null, 1) + '\n',
  );
  // The scenario is a 5-s rest, the motion (--duration), a 5-s rest; --poses puts rests before it.
  const posesS = sim.truth.scenarioStartS || 0;
  const motionS = Math.round((sim.recording.duration - posesS - 10) * 1e6) / 1e6;
  const info = { scenario: sim.scenario, samples: sim.recording.length, duration_s: sim.recording.duration, rest_poses_s: posesS, motion_s: motionS, files: [out, ref, truth] };
  if (o.json) process.stdout.write(JSON.stringify(info) + '\n');
  else {
    const parts = `${posesS > 0 ? `${fmt(posesS, 1)} s of rest poses, ` : ''}a 5-s rest, ${fmt(motionS, 1)} s of motion (--duration${o.duration === undefined ? `, the scenario's default` : ''}), a 5-s rest`;
    process.stdout.write(`simulated ${sim.scenario}: ${info.samples} samples, ${fmt(info.duration_s, 1)} s (${parts})\nwrote ${info.files.join(', ')}\n`);
  }
}

const REF_HEADER = 't_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement';

/** A truth.json that simulate wrote (its keys), false for anything else. */
function isSimulateTruth(file) {
  try {
    const v = JSON.parse(fs.readFileSync(file, 'utf8'));
    return v !== null && typeof v === 'object' && typeof v.scenario === 'string' && 'seed' in v && Array.isArray(v.parameters) && 'scenario_start_s' in v;
  } catch {
    return false;
  }
}

/**
 * simulate writes <stem>.ref.csv and <stem>.truth.json beside --out: never over a file that is
 * not one of its earlier outputs. A real recording's reference (BROAD's) has the same header as
 * ours, so a reference counts as simulate's only with simulate's truth file beside it.
 */
function guardSimulationFiles(out, ref, truth) {
  const refuse = (f, why) => {
    throw Object.assign(new Error(`refusing to overwrite ${f}: ${why}; choose another --out`), { code: 'IO', file: f });
  };
  // never through a symbolic link: it would replace the file it points to
  for (const f of [out, ref, truth]) {
    let link = false;
    try {
      link = fs.lstatSync(f).isSymbolicLink();
    } catch {
      // (nothing there)
    }
    if (link) refuse(f, `it is a symbolic link (to ${fs.readlinkSync(f)})`);
  }
  const truthExists = fs.existsSync(truth);
  if (truthExists && !isSimulateTruth(truth)) refuse(truth, 'it was not written by simulate (not a truth file)');
  // --out itself too (R5: a recording named as --out was replaced): only an earlier simulate
  // output, i.e. our header with simulate's truth file beside it.
  if (fs.existsSync(out)) {
    let first = '';
    try {
      first = fs.readFileSync(out, 'utf8').slice(0, 200).split(/\r?\n/, 1)[0];
    } catch {
      refuse(out, 'it cannot be read');
    }
    if (!first.startsWith('t_s,acc_x_mps2,')) refuse(out, 'it exists and was not written by simulate (another header)');
    if (!truthExists) refuse(out, `it exists and was not written by simulate (no ${path.basename(truth)} from simulate beside it)`);
  }
  if (fs.existsSync(ref)) {
    let first = '';
    try {
      first = fs.readFileSync(ref, 'utf8').split(/\r?\n/, 1)[0].replace(/^\uFEFF/, '');
    } catch {
      refuse(ref, 'it cannot be read');
    }
    if (first !== REF_HEADER) refuse(ref, 'it was not written by simulate (another header)');
    if (!truthExists) refuse(ref, `it was not written by simulate (no ${path.basename(truth)} from simulate beside it): a real recording's reference?`);
  }
}

async function cmdEvaluate(args, o) {
  if (args.length !== 2) throw new UsageError('evaluate needs <calibrated.csv> <reference.csv>');
  const [sig, refFile] = args;
  const { imp } = importFrom(sig, o);
  const told = importSummary(sig, imp);
  let refText;
  try {
    refText = fs.readFileSync(refFile, 'utf8');
  } catch {
    throw Object.assign(new Error(`cannot read ${refFile}`), { code: 'IO', file: refFile });
  }
  const gravity = flagNumber(o.gravity, 'gravity');
  // The navigation's orientation: --trajectory, or calibrate's trajectory.csv beside the signals.
  // (the one beside the signals is used only when it has their rows: it may be another
  // recording's, and evaluating these signals must not fail for it)
  const beside = path.join(path.dirname(sig), 'trajectory.csv');
  let trajFile = o.trajectory ?? (fs.existsSync(beside) && fs.statSync(sig).isFile() ? beside : null);
  let trajectory = trajFile ? readTrajectory(trajFile) : undefined;
  let skippedTraj = null;
  if (trajectory && !o.trajectory && trajectory.q.length !== 4 * imp.recording.length) {
    skippedTraj = `${trajFile} has ${trajectory.q.length / 4} rows, the signals ${imp.recording.length}: not theirs, not used`;
    trajFile = null;
    trajectory = undefined;
  }
  // The true signals of a simulation: --truth, or simulate's <stem>.truth.json beside <stem>.ref.csv.
  const truthBeside = refFile.endsWith('.ref.csv') ? refFile.slice(0, -'.ref.csv'.length) + '.truth.json' : null;
  const truthFile = o.truth ?? (truthBeside && fs.existsSync(truthBeside) && isSimulateTruth(truthBeside) ? truthBeside : null);
  let truth;
  let skippedTruth = null;
  if (truthFile) {
    try {
      truth = simulationTruth(truthFile, imp.recording);
    } catch (e) {
      if (o.truth) throw e;
      skippedTruth = `${e.message}; not used`;
    }
  }
  const m = lib.evaluate(imp.recording, refText, { name: path.basename(refFile), gravity, trajectory, ...(truth ? { truth } : {}) });
  const truthUsed = truth ? truthFile : null;
  // what the import of the signals did, as calibrate says it; then their own warnings (GAP, …)
  // on stderr, as apply gives them
  if (!o.json) process.stdout.write(told.lines().join('\n') + '\n');
  const warnings = imp.recording.warnings ?? [];
  for (const w of warnings) warnStderr(w);
  if (o.json) process.stdout.write(JSON.stringify({ signals: sig, ...told.json, reference: refFile, trajectory: trajFile, truth: truthUsed, warnings, metrics: m }) + '\n');
  else {
    const from = (trajFile ? `\n(navigation orientation from ${trajFile})` : '') + (truthUsed ? `\n(true signals from the simulation of ${truthUsed})` : '') + (skippedTraj ? `\nnote: ${skippedTraj}` : '') + (skippedTruth ? `\nnote: ${skippedTruth}` : '') + (m.reference_note ? `\nnote: ${m.reference_note}` : '');
    process.stdout.write(`${sig} vs ${refFile}\n${table([{ title: path.basename(sig), metrics: m }])}${truthNote(m)}${from}\n`);
  }
}

/**
 * The truth of the simulation a truth.json describes, simulated again (the file holds the
 * parameters, not the signals), for `recording`: it must be the same scenario, seed and length,
 * and the simulator must still give the parameters the file holds.
 */
function simulationTruth(file, recording) {
  const fail = (why, code = 'INVALID_OPTIONS') => {
    throw Object.assign(new Error(`${file}: ${why}`), { code, file });
  };
  if (!fs.existsSync(file)) throw Object.assign(new Error(`cannot read ${file}`), { code: 'IO', file });
  if (!isSimulateTruth(file)) fail('not a truth file that simulate wrote');
  const v = JSON.parse(fs.readFileSync(file, 'utf8'));
  if (!v.config || typeof v.config !== 'object') fail('written by an older simulate, without the settings to simulate it again: run simulate again');
  const c = v.config;
  const sim = lib.simulate(v.scenario, { seed: v.seed, ...(c.duration != null ? { duration: c.duration } : {}), ...(c.rate != null ? { rate: c.rate } : {}), extraRestPoses: c.poses ?? 0 });
  const x = sim.truth.model?.x ?? [];
  const same = Array.isArray(v.model?.x) && v.model.x.length === x.length && v.model.x.every((a, i) => Math.abs(a - x[i]) <= 1e-12 * Math.max(1, Math.abs(a)));
  if (!same) fail(`this version's simulator gives ${v.scenario} seed ${v.seed} other parameters than the file holds: run simulate again`);
  const n = recording.length;
  if (sim.recording.length !== n) fail(`its simulation has ${sim.recording.length} samples, the signals ${n}: not theirs`, 'LENGTH_MISMATCH');
  const [t0, t1] = [sim.recording.t, recording.t];
  for (const k of [0, n >> 1, n - 1]) {
    if (Math.abs(t0[k] - t1[k]) > 1e-6) fail(`its simulation's sample ${k} is at ${t0[k]} s, the signals' at ${t1[k]} s: not theirs`, 'LENGTH_MISMATCH');
  }
  return sim.truth;
}

/** The orientation of a trajectory.csv that calibrate wrote: `{q}`, w, x, y, z per row. */
function readTrajectory(file) {
  let text;
  try {
    text = fs.readFileSync(file, 'utf8');
  } catch {
    throw Object.assign(new Error(`cannot read ${file}`), { code: 'IO', file });
  }
  const lines = text.split(/\r?\n/);
  const header = lines[0].split(',').map((h) => h.trim());
  const cols = ['qw', 'qx', 'qy', 'qz'].map((c) => header.indexOf(c));
  if (cols.some((c) => c < 0)) {
    throw Object.assign(new Error(`${file}, line 1: a trajectory needs the columns qw, qx, qy, qz (the trajectory.csv that calibrate writes); the header has ${header.slice(0, 12).join(', ')}`), { code: 'MISSING_COLUMN', file, line: 1 });
  }
  const q = [];
  for (let i = 1; i < lines.length; i++) {
    if (lines[i].trim() === '') continue;
    const cells = lines[i].split(',');
    for (const c of cols) {
      const v = Number(cells[c]);
      if (cells[c] === undefined || cells[c].trim() === '' || !Number.isFinite(v)) {
        throw Object.assign(new Error(`${file}, line ${i + 1}, column ${c + 1} ('${header[c]}'): not a number: '${cells[c] ?? ''}'`), { code: 'PARSE', file, line: i + 1, column: c + 1 });
      }
      q.push(v);
    }
  }
  return { q: Float64Array.from(q) };
}

// The bundled sample: a simulated recording with a known truth.
const DEMO = { scenario: 'torso_walk', seed: 1 };

async function cmdDemo(args, o) {
  if (args.length !== 0) throw new UsageError(`demo takes no argument, got '${args.join(' ')}'`);
  const names = lib.scenarios();
  const scenario = names.includes(DEMO.scenario) ? DEMO.scenario : names[0];
  const sim = lib.simulate(scenario, { seed: DEMO.seed });
  const bar = progressBar(!o.json);
  const t0 = Date.now();
  let result;
  try {
    result = lib.calibrate(sim.recording, {}, (p) => bar.update(p));
  } finally {
    bar.done();
  }
  const ms = Date.now() - t0;
  const ev = { name: `${scenario}.ref.csv`, truth: sim.truth };
  const raw = lib.evaluate(sim.recording, sim.refCsv, ev);
  const trivial = lib.evaluate(lib.trivialBaseline(sim.recording), sim.refCsv, ev);
  const cal = lib.evaluate(result.corrected, sim.refCsv, { ...ev, trajectory: result.trajectory });
  const imp = improvement(raw, cal);
  if (o.json) {
    process.stdout.write(JSON.stringify({ scenario, seed: DEMO.seed, samples: sim.recording.length, time_ms: ms, summary: result.summary, metrics: { raw, trivial, calibrated: cal, improvement_pct: imp } }, null, 1) + '\n');
    return;
  }
  process.stdout.write(
    `demo: simulated '${scenario}' (seed ${DEMO.seed}), ${sim.recording.length} samples, ${fmt(sim.recording.duration, 1)} s\n` +
      `calibrated in ${ms} ms: ${result.summary.termination}, ${result.summary.iterations} iterations, ${result.restPeriods.length} rest periods\n\n` +
      table([
        { title: 'raw', metrics: raw },
        { title: 'trivial', metrics: trivial },
        { title: 'calibrated', metrics: cal },
        { title: 'improv. %', metrics: imp, digits: 1 },
      ]) +
      '\n' +
      demoNotes(imp, result.summary.warnings || []),
  );
}

/** Under the demo's table: the legend, which figures got worse, the calibration's warnings. */
function demoNotes(imp, warnings) {
  const lines = ['', 'trivial = rest gyro mean removed, accelerometer scaled to g; improv. % = calibrated vs raw'];
  // worse as printed: a change that rounds to 0.0 % is not (the page's rule too)
  const worse = METRIC_ROWS.map(([k]) => k).filter((k) => Number.isFinite(imp[k]) && Number(imp[k].toFixed(1)) < 0);
  if (worse.length) {
    const list = worse.map((k) => `${metricName(k)} (${imp[k].toFixed(1)} %)`);
    const joined = list.length > 1 ? `${list.slice(0, -1).join(', ')} and ${list[list.length - 1]}` : list[0];
    lines.push(wrap(`Worse than raw after the calibration: ${joined}${warnings.length ? ' (see the warnings below)' : ''}.`));
  }
  for (const w of warnings) lines.push(wrap(`warning ${w.code}: ${w.message}`));
  return lines.join('\n') + '\n';
}

/** The columns of a CSV and what the header detection made of them; a template mapping. */
async function cmdColumns(args, o) {
  if (args.length !== 1) throw new UsageError('columns needs exactly one <file>');
  const inputs = readInputs(args[0]);
  if (inputs.length !== 1) {
    throw Object.assign(new Error(`${args[0]} is a folder of ${inputs.length} files: give one CSV file`), { code: 'INVALID_OPTIONS' });
  }
  // A file another reader takes as it is (a phyphox table with a time column per sensor, a
  // JSON recording) needs no mapping: said so, rather than a template of one time column for
  // every sensor (R21: orientation 127° off when used).
  let imported = null;
  try {
    imported = lib.importFiles([{ name: inputs[0].name, bytes: inputs[0].bytes }]);
  } catch {
    // a file columns is for: its layout below
  }
  if (imported && imported.format !== 'generic_csv') {
    const s = importSummary(args[0], imported);
    if (o.json) {
      process.stdout.write(JSON.stringify({ layout: null, template: null, out: null, ...s.json }) + '\n');
      return;
    }
    const lines = [...s.lines(), '', `read as ${imported.format}: no column mapping is needed; calibrate it as it is${o.out ? ` (nothing written to ${o.out})` : ''}`];
    process.stdout.write(lines.join('\n') + '\n');
    return;
  }
  const layout = lib.inspectCsv({ name: inputs[0].name, bytes: inputs[0].bytes });
  const template = { format: 'generic_csv', mapping: layout.detected };
  if (o.out) {
    guardOutput(o.out, inputs);
    guardExisting(o.out, o.force);
    fs.writeFileSync(o.out, JSON.stringify(template, null, 2) + '\n');
  }
  if (o.json) {
    process.stdout.write(JSON.stringify({ layout, template, out: o.out ?? null }) + '\n');
    return;
  }
  const d = layout.detected;
  const unitOf = (role) => d[{ t: 'time_unit', acc: 'acc_unit', gyr: 'gyr_unit', mag: 'mag_unit' }[role.split('_')[0]]];
  const roleOf = new Map();
  for (const role of ['t', 'acc_x', 'acc_y', 'acc_z', 'gyr_x', 'gyr_y', 'gyr_z', 'mag_x', 'mag_y', 'mag_z']) {
    if (typeof d[role] === 'number') roleOf.set(d[role], role);
  }
  const sep = layout.separator === '\t' ? 'tab' : `'${layout.separator}'`;
  const lines = [
    `${layout.file}: separator ${sep}${layout.decimal_comma ? ', decimal comma' : ''}, ${layout.headerless ? `no header (data from line ${layout.header_line})` : `header on line ${layout.header_line}`}`,
    '',
  ];
  const width = Math.min(32, Math.max(6, ...layout.columns.map((c) => c.length)));
  lines.push(`index  ${'column'.padEnd(width)}  recognised as`);
  layout.columns.forEach((c, i) => {
    const role = roleOf.get(i);
    const unit = role ? unitOf(role) : null;
    lines.push(`${String(i).padStart(5)}  ${c.padEnd(width)}  ${role ? `${role}${unit ? ` (${unit})` : ''}` : '—'}`);
  });
  lines.push('', 'first rows:');
  for (const r of layout.preview) lines.push(`  ${r.join(' | ')}`);
  const missing = ['t', 'acc_x', 'acc_y', 'acc_z', 'gyr_x', 'gyr_y', 'gyr_z'].filter((k) => d[k] === null);
  lines.push(
    '',
    missing.length
      ? `not recognised: ${missing.join(', ')}. Put their column index (or name) into the mapping, and the units (time_unit s|ms|us|ns, acc_unit mps2|g, gyr_unit radps|dps, mag_unit uT|mT|nT|T|G|mG; null = SI or read from the name), then pass it with --import-options:`
      : 'every required column is recognised; a mapping to change them, for --import-options:',
    JSON.stringify(template, null, 2),
  );
  if (o.out) lines.push(`wrote ${o.out}`);
  process.stdout.write(lines.join('\n') + '\n');
}

async function main() {
  const argv = process.argv.slice(2);
  if (argv.length === 0) {
    // not asked for: the usage is the error message
    process.stderr.write(USAGE + '\n');
    process.exit(2);
  }
  if (argv[0] === '--help' || argv[0] === '-h' || argv[0] === 'help') {
    process.stdout.write(USAGE + '\n');
    process.exit(0);
  }
  if (argv[0] === '--version' || argv[0] === '-v' || argv[0] === 'version') {
    const pkg = JSON.parse(fs.readFileSync(new URL('../package.json', import.meta.url), 'utf8'));
    process.stdout.write(`imu-selfcal ${pkg.version}\n`);
    process.exit(0);
  }
  const [cmd, ...raw] = argv;
  // `--duration -1` would be refused by parseArgs as ambiguous: join negative numbers so that
  // the value reaches the library, which names what is wrong with it.
  const rest = [];
  for (let i = 0; i < raw.length; i++) {
    if (/^--[a-z]+$/.test(raw[i]) && i + 1 < raw.length && /^-\d/.test(raw[i + 1])) {
      rest.push(`${raw[i]}=${raw[i + 1]}`);
      i++;
    } else rest.push(raw[i]);
  }
  let parsed;
  try {
    parsed = parseArgs({
      args: rest,
      allowPositionals: true,
      options: {
        out: { type: 'string', short: 'o' },
        options: { type: 'string' },
        'import-options': { type: 'string' },
        prior: { type: 'string' },
        truth: { type: 'string' },
        'earth-field': { type: 'string' },
        place: { type: 'string' },
        format: { type: 'string', short: 'f' },
        json: { type: 'boolean' },
        seed: { type: 'string' },
        duration: { type: 'string' },
        rate: { type: 'string' },
        poses: { type: 'string' },
        gravity: { type: 'string' },
        trajectory: { type: 'string' },
        strict: { type: 'boolean' },
        force: { type: 'boolean' },
        help: { type: 'boolean', short: 'h' },
      },
    });
  } catch (e) {
    throw new UsageError(e.message);
  }
  if (parsed.values.help) {
    process.stdout.write((COMMAND_HELP[cmd] ?? USAGE) + '\n');
    process.exit(0);
  }
  const commands = { calibrate: cmdCalibrate, apply: cmdApply, simulate: cmdSimulate, evaluate: cmdEvaluate, columns: cmdColumns, demo: cmdDemo };
  const f = commands[cmd];
  if (!f) throw new UsageError(`unknown command '${cmd}'`);
  // A flag the command does not read would be ignored without a word (`simulate --options`).
  const flags = {
    calibrate: ['out', 'options', 'prior', 'earth-field', 'place', 'format', 'import-options', 'strict', 'force', 'json'],
    apply: ['out', 'format', 'import-options', 'strict', 'force', 'json'],
    simulate: ['seed', 'duration', 'rate', 'poses', 'out', 'json'],
    evaluate: ['trajectory', 'truth', 'gravity', 'format', 'import-options', 'json'],
    columns: ['out', 'force', 'json'],
    demo: ['json'],
  }[cmd];
  const stray = Object.keys(parsed.values).filter((k) => !flags.includes(k));
  if (stray.length) throw new UsageError(`${cmd} does not take ${stray.map((k) => `--${k}`).join(', ')}`);
  if (parsed.values.format !== undefined && !FORMATS.includes(parsed.values.format)) {
    throw new UsageError(`--format needs one of ${FORMATS.join(', ')}, got '${parsed.values.format}'`);
  }
  await lib.init();
  await f(parsed.positionals, parsed.values);
}

main().catch(fail);
