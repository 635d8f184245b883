// imu-selfcal — the JS façade over the WebAssembly build.
//
// Everything runs on the device: no function here fetches anything except the package's own
// .wasm file (in browsers, from beside this module; in Node, read from disk).
//
// Data model: a Recording is plain data (Float64Arrays, SI units: s, m/s², rad/s, µT), so it
// can be posted to a Web Worker; results are plain objects with typed arrays. See index.d.ts.

import { codedError, kindOf } from './errors.js';
import * as glue from '../pkg/imu_selfcal.js';

const isNode =
  typeof process !== 'undefined' && !!(process.versions && process.versions.node);

let ready = null;
let initialised = false;
// The compiled module, for calibrateInWorker to hand to its worker (no second fetch and
// compile there, and a bundled worker needs no URL of its own for the .wasm).
let compiledModule = null;

/** @internal The WebAssembly.Module init() instantiated, or null. */
export function _compiledModule() {
  return compiledModule;
}

/**
 * Load and instantiate the WebAssembly module. Call (and await) once before anything else.
 * `source` (optional): the .wasm bytes, a WebAssembly.Module, a URL (in Node also a file path
 * or `file:` URL) or a Response; by default the file beside this package
 * (`pkg/imu_selfcal_bg.wasm`) is read (Node) or fetched (browser). Failures are errors with a
 * code: `IO` (the file or URL could not be read; the message names it), `UNKNOWN_FORMAT` (what
 * was read is not this package's WebAssembly module), `INVALID_OPTIONS` (a source of no usable
 * kind).
 */
export function init(source) {
  if (initialised) return Promise.resolve();
  if (ready) return ready;
  ready = (async () => {
    if (source !== undefined && source !== null) {
      if (isBytesOrModule(source)) {
        instantiate(source, null);
      } else {
        const where = describeSource(source);
        const file = isNode ? nodeFilePath(where) : null;
        if (file !== null) {
          instantiate(await readNodeFile(file), file);
        } else {
          await instantiateAsync(await compileFrom(source, where), where);
        }
      }
    } else if (typeof import.meta.url !== 'string') {
      // A CommonJS bundle of this ES module (esbuild --format=cjs) has no import.meta.url, so
      // the file beside this module cannot be named (it was a bare ERR_INVALID_URL).
      throw codedError('IO', `init() cannot locate imu-selfcal's WebAssembly module: imu-selfcal is an ES module (ESM only) and this copy runs without import.meta.url, as in a CommonJS bundle (esbuild --format=cjs). Bundle as ESM (--format=esm), or give init() the module: its bytes or path, e.g. \`await init(require('node:fs').readFileSync('node_modules/imu-selfcal/pkg/imu_selfcal_bg.wasm'))\` (copy that file where your bundle runs)`);
    } else if (isNode) {
      const file = new URL('../pkg/imu_selfcal_bg.wasm', import.meta.url);
      instantiate(await readNodeFile(file, true), file.href);
    } else {
      const url = new URL('../pkg/imu_selfcal_bg.wasm', import.meta.url);
      await instantiateAsync(await compileFrom(url, url.href), url.href);
    }
    initialised = true;
  })();
  ready.catch(() => {
    ready = null;
  });
  return ready;
}

/** Synchronous initialisation from the .wasm bytes or a compiled WebAssembly.Module. */
export function initSync(source) {
  if (initialised) return;
  if (!isBytesOrModule(source)) {
    throw codedError('INVALID_OPTIONS', 'initSync expects the .wasm bytes (ArrayBuffer, Uint8Array) or a WebAssembly.Module; for a URL use `await init(url)`');
  }
  instantiate(source, null);
  initialised = true;
}

function isBytesOrModule(x) {
  return x instanceof ArrayBuffer || ArrayBuffer.isView(x) || x instanceof WebAssembly.Module;
}

// What init was given, for messages: a URL's text, else null (bytes, a Response promise).
function describeSource(source) {
  if (typeof source === 'string') return source;
  if (source && typeof source === 'object') {
    if (typeof source.href === 'string') return source.href; // URL, Location
    if (typeof source.url === 'string' && source.url) return source.url; // Request, Response
  }
  return null;
}

// In Node a `file:` URL or a path is read from disk (Node's fetch reads neither); null: fetch it.
function nodeFilePath(where) {
  if (where === null) return null;
  if (/^file:/i.test(where)) return where;
  if (/^[a-z][a-z0-9+.-]*:\/\//i.test(where) || /^(data|blob):/i.test(where)) return null;
  return where;
}

// `byDefault`: init() was called without a source and looked beside this module.
async function readNodeFile(file, byDefault = false) {
  // A variable specifier keeps bundlers from trying to resolve a Node built-in.
  const fsName = 'node:fs/promises';
  const fs = await import(/* webpackIgnore: true */ /* @vite-ignore */ fsName);
  const shown = typeof file === 'string' ? file : file.href;
  try {
    return await fs.readFile(typeof file === 'string' && /^file:/i.test(file) ? new URL(file) : file);
  } catch (e) {
    // Without arguments, the file is missing because this module moved without it (a bundle
    // for Node): "call init() without arguments" was the very call that failed.
    const what = byDefault
      ? `init() looks for it beside its own code (../pkg/imu_selfcal_bg.wasm), and it is not there: imu-selfcal was bundled or copied without its .wasm. Copy node_modules/imu-selfcal/pkg/imu_selfcal_bg.wasm next to your bundle and give init() its path or bytes (\`await init(new URL('./imu_selfcal_bg.wasm', import.meta.url))\`), or leave imu-selfcal out of the bundle (esbuild --external:imu-selfcal)`
      : `Pass the path or bytes of imu-selfcal's pkg/imu_selfcal_bg.wasm, or call init() without arguments to read the package's own file`;
    throw codedError('IO', `cannot read the imu-selfcal WebAssembly module from ${shown}: ${e.message}. ${what}`, { file: shown, cause: e });
  }
}

const loadHint = 'Serve pkg/imu_selfcal_bg.wasm there or give init() its URL or bytes; with a bundler, make it emit the file (README, "Using the package")';

// Fetch (a URL or Request) or await (a Response or its promise) and compile. Compiling here,
// not in the wasm-bindgen glue, lets the module be checked before the glue adopts it (an
// instance of some other module would leave the glue unusable).
async function compileFrom(source, where) {
  const at = where ?? 'the given Response';
  let resp;
  try {
    const isRequest = typeof Request === 'function' && source instanceof Request;
    resp = typeof source === 'string' || isRequest || typeof source.href === 'string'
      ? await fetch(isRequest || typeof source === 'string' ? source : source.href)
      : await source;
  } catch (e) {
    throw codedError('IO', `cannot load the imu-selfcal WebAssembly module from ${at}: ${e && e.message}. ${loadHint}`, { ...(where ? { file: where } : {}), cause: e });
  }
  if (isBytesOrModule(resp)) return compileSync(resp, where);
  if (!resp || typeof resp.arrayBuffer !== 'function') {
    throw codedError('INVALID_OPTIONS', 'init() expects the .wasm bytes, a WebAssembly.Module, a URL, a Request or a Response (or a promise of one)');
  }
  if (resp.ok === false) {
    throw codedError('IO', `cannot load the imu-selfcal WebAssembly module from ${at}: HTTP ${resp.status} ${resp.statusText || ''}`.trimEnd() + `. ${loadHint}`, where ? { file: where } : {});
  }
  const type = resp.headers && typeof resp.headers.get === 'function' ? resp.headers.get('Content-Type') : null;
  if (typeof WebAssembly.compileStreaming === 'function' && type && type.startsWith('application/wasm')) {
    // Compiles while the bytes arrive.
    let module;
    try {
      module = await WebAssembly.compileStreaming(resp);
    } catch (e) {
      if (e instanceof WebAssembly.CompileError) throw initError(e, where, at);
      throw codedError('IO', `cannot read the imu-selfcal WebAssembly module from ${at}: ${e && e.message}. ${loadHint}`, { ...(where ? { file: where } : {}), cause: e });
    }
    return checked(module, where, at);
  }
  let bytes;
  try {
    bytes = await resp.arrayBuffer();
  } catch (e) {
    throw codedError('IO', `cannot read the imu-selfcal WebAssembly module from ${at}: ${e && e.message}. ${loadHint}`, { ...(where ? { file: where } : {}), cause: e });
  }
  try {
    return checked(await WebAssembly.compile(bytes), where, at);
  } catch (e) {
    throw initError(e, where, at);
  }
}

function compileSync(bytesOrModule, where) {
  try {
    return checked(bytesOrModule instanceof WebAssembly.Module ? bytesOrModule : new WebAssembly.Module(bytesOrModule), where);
  } catch (e) {
    throw initError(e, where);
  }
}

// A module without the exports the glue calls is some other WebAssembly module.
function checked(module, where, label = where) {
  const names = new Set(WebAssembly.Module.exports(module).map((e) => e.name));
  const missing = ['memory', '__wbindgen_start', 'calibrate', 'version'].filter((n) => !names.has(n));
  if (missing.length > 0) {
    throw codedError(
      'UNKNOWN_FORMAT',
      `${subject(label)} a WebAssembly module, but not imu-selfcal's (it lacks ${missing.join(', ')}). Give init() the URL or bytes of this package's pkg/imu_selfcal_bg.wasm`,
      where ? { file: where } : {},
    );
  }
  return module;
}

function instantiate(bytesOrModule, where) {
  const module = compileSync(bytesOrModule, where);
  try {
    glue.initSync({ module });
  } catch (e) {
    throw initError(e, where);
  }
  compiledModule = module;
}

async function instantiateAsync(module, where) {
  try {
    await glue.default({ module_or_path: module });
  } catch (e) {
    throw initError(e, where);
  }
  compiledModule = module;
}

function subject(label) {
  if (!label) return 'the bytes given to init() are';
  return label === 'the given Response' ? 'the body of the given Response is' : `the file at ${label} is`;
}

// A failure to compile or instantiate the module, as an error with a code that says what to do.
function initError(e, where, label = where) {
  if (isImuSelfcalError(e)) return e;
  const what = subject(label);
  if (e instanceof WebAssembly.CompileError || e instanceof WebAssembly.LinkError) {
    const kind = e instanceof WebAssembly.LinkError ? 'a WebAssembly module of another build, not this version of imu-selfcal' : 'not a WebAssembly module';
    return codedError(
      'UNKNOWN_FORMAT',
      `${what} ${kind} (${e.message}). Give init() the URL or bytes of this package's pkg/imu_selfcal_bg.wasm (import 'imu-selfcal/wasm'); with a bundler, make it emit that file (README, "Using the package")`,
      { cause: e, ...(where ? { file: where } : {}) },
    );
  }
  return codedError('INTERNAL', `internal error while starting imu-selfcal (a bug, please report it): ${e && e.message}`, { cause: e });
}

/** Whether init() has completed. */
export function isInitialised() {
  return initialised;
}


/** Whether `e` is an error raised by this library (it has a string `code`). */
export function isImuSelfcalError(e) {
  return e instanceof Error && typeof e.code === 'string';
}

// Every call into wasm goes through here: it checks initialisation and turns a trap (a Rust
// panic aborts on wasm32) into an Error with code INTERNAL carrying the panic message.
function call(fn) {
  if (!initialised) {
    throw codedError('NOT_INITIALIZED', 'imu-selfcal is not initialised: call `await init()` first');
  }
  try {
    return fn();
  } catch (e) {
    if (e instanceof WebAssembly.RuntimeError) {
      let msg = null;
      try {
        msg = glue.takePanicMessage();
      } catch {
        // the instance may be unusable after the trap; the message is then unknown
      }
      throw codedError(
        'INTERNAL',
        `internal error (a bug in imu-selfcal, please report it): ${msg || e.message}`,
        { cause: e },
      );
    }
    throw e;
  }
}

/** The crate version. */
export function version() {
  return call(() => glue.version());
}

/** Codes that only the JS layer throws (see `errorCodes`). */
const JS_ERROR_CODES = ['NOT_INITIALIZED', 'NO_SENSORS', 'PERMISSION_DENIED'];

/** Every error code this package can throw: the Rust library's, then the JS layer's own. */
export function errorCodes() {
  return call(() => [...glue.errorCodes(), ...JS_ERROR_CODES]);
}

/** The default calibration options (every field). */
export function defaultOptions() {
  return call(() => glue.defaultOptions());
}

/** Check (partial) options; returns the full options that would be used. */
export function validateOptions(options) {
  return call(() => glue.validateOptions(options ?? null));
}

/** Options from an options file's JSON text: errors give its line and column. */
export function parseOptions(text) {
  if (typeof text !== 'string') throw codedError('INVALID_OPTIONS', `parseOptions: its argument must be the JSON text of an options file (a string), got ${kindOf(text)}`);
  return call(() => glue.parseOptions(text));
}

/**
 * The earth's field at a place and date from the World Magnetic Model (computed here, nothing is
 * looked up), and the normal gravity there: `{lat_deg, lon_deg, height_m?, date: 'YYYY-MM-DD'}`.
 * Pass `{magnitude_ut, inclination_deg}` of the result as `options.earth_field` and
 * `normal_gravity_mps2` as `options.gravity`.
 */
export function earthFieldAt(place) {
  return call(() => glue.earthFieldAt(place));
}

/** Names, blocks, units and meanings of the 42 parameters, in order. */
export function parameterInfo() {
  return call(() => glue.parameterInfo());
}

/** Names of the simulated scenarios. */
export function scenarios() {
  return call(() => glue.scenarios());
}

/**
 * A validated IMU recording on one uniform time base (SI units): `t` (s), `acc` (m/s²,
 * interleaved x,y,z), `gyr` (rad/s), `mag` (µT) or null, `warnings`.
 */
export class Recording {
  /** @internal Use the static constructors. */
  constructor(data) {
    this.t = data.t;
    this.acc = data.acc;
    this.gyr = data.gyr;
    this.mag = data.mag ?? null;
    this.warnings = data.warnings ?? [];
  }

  /** Arrays on one time base; each sensor interleaved or per axis. */
  static fromArrays(input, units) {
    if (input && typeof input === 'object') {
      nullTimes(input.t, 't');
      for (const k of ['acc', 'gyr', 'mag']) if (input[k] != null) nullVectors(input[k], k);
    }
    return new Recording(call(() => glue.recordingFromArrays(input, units ?? null)));
  }

  /** One stream per sensor with its own timestamps, resampled onto one time base. */
  static fromStreams(input) {
    if (input && typeof input === 'object') for (const k of ['acc', 'gyr', 'mag']) nullStream(input[k], k);
    return new Recording(call(() => glue.recordingFromStreams(input)));
  }

  /**
   * From DeviceMotionEvent objects (or plain objects shaped like them):
   * `{timeStamp (ms), interval (ms), accelerationIncludingGravity: {x,y,z} (m/s²),
   *   rotationRate: {alpha, beta, gamma} (deg/s)}`. An event without a value (null, as Chrome
   * sends `rotationRate: null` first) is dropped and counted in an `EVENTS_DROPPED` warning;
   * no event with a rotation rate at all is `NO_SENSORS` (no gyroscope).
   */
  static fromDeviceMotion(events, options = {}) {
    if (!Array.isArray(events)) {
      throw codedError('INVALID_OPTIONS', `Recording.fromDeviceMotion: its first argument must be an array of DeviceMotionEvent-like objects, got ${kindOf(events)}`);
    }
    const n = events.length;
    // Plain arrays: a null stays null (not NaN) in messages, and a value that is not a number
    // is reported as such by deviceMotionInput.
    const timeStamp = new Array(n);
    const interval = new Array(n);
    const acc = new Array(3 * n);
    const rot = new Array(3 * n);
    const num = (v) => (v === undefined ? null : v);
    for (let i = 0; i < n; i++) {
      const e = events[i] || {};
      timeStamp[i] = num(e.timeStamp);
      interval[i] = num(e.interval);
      const a = e.accelerationIncludingGravity || {};
      acc[3 * i] = num(a.x);
      acc[3 * i + 1] = num(a.y);
      acc[3 * i + 2] = num(a.z);
      const r = e.rotationRate || {};
      rot[3 * i] = num(r.alpha);
      rot[3 * i + 1] = num(r.beta);
      rot[3 * i + 2] = num(r.gamma);
    }
    return Recording.fromDeviceMotionArrays({
      timeStamp,
      interval,
      acc,
      rotationRate: rot,
      ...options,
    });
  }

  /**
   * DeviceMotion data already packed in arrays (see index.d.ts). Events whose acceleration or
   * rotation rate has a null or NaN member are dropped (`EVENTS_DROPPED` warning).
   */
  static fromDeviceMotionArrays(input) {
    const { input: kept, dropped } = deviceMotionInput(input);
    let rec;
    try {
      rec = call(() => glue.recordingFromDeviceMotion(kept));
    } catch (e) {
      throw dropped ? renumbered(e, dropped) : e;
    }
    if (dropped) rec.warnings = [dropped.warning, ...(rec.warnings ?? [])];
    return new Recording(rec);
  }

  /** From a capture returned by `recordSensors(...).stop()`. */
  static fromCapture(capture) {
    if (!capture || typeof capture !== 'object') {
      throw codedError('INVALID_OPTIONS', `Recording.fromCapture: its argument must be the object returned by recorder.stop(), got ${kindOf(capture)}`);
    }
    if (capture.source === 'devicemotion') return Recording.fromDeviceMotionArrays(capture.deviceMotion);
    return Recording.fromStreams(capture.streams);
  }

  /**
   * Re-validate plain recording data (e.g. received from a worker or JSON). Float64Arrays are
   * kept as they are; arrays of numbers, other typed arrays and what JSON makes of a typed
   * array (`{"0": v0, "1": v1, …}`) are converted to Float64Arrays.
   */
  static fromData(data) {
    if (!data || typeof data !== 'object') {
      throw codedError('INVALID_OPTIONS', `Recording.fromData: its argument must be an object {t, acc, gyr, mag, warnings} (what recording.toData() returns), got ${kindOf(data)}`);
    }
    const plain = {
      t: float64s(data.t, 't'),
      acc: float64s(data.acc, 'acc'),
      gyr: float64s(data.gyr, 'gyr'),
      mag: data.mag === null || data.mag === undefined ? null : float64s(data.mag, 'mag'),
      warnings: data.warnings ?? [],
    };
    const json = ' (JSON writes NaN and Infinity as null)';
    nullTimes(plain.t, 't', json);
    for (const k of ['acc', 'gyr', 'mag']) if (plain[k] !== null) nullVectors(plain[k], k, json);
    call(() => glue.describeRecording(plain));
    for (const k of ['t', 'acc', 'gyr', 'mag']) {
      if (plain[k] !== null && !(plain[k] instanceof Float64Array)) plain[k] = Float64Array.from(plain[k]);
    }
    return new Recording(plain);
  }

  /** Number of samples. */
  get length() {
    return this.t.length;
  }
  /** Duration (s). */
  get duration() {
    return this.t.length > 1 ? this.t[this.t.length - 1] - this.t[0] : 0;
  }
  /** Median sampling rate (Hz). */
  get rateHz() {
    return call(() => glue.describeRecording(this)).rateHz;
  }
  /** Whether a magnetometer is present. */
  get hasMag() {
    return this.mag !== null && this.mag !== undefined;
  }
  /** The recording in the generic CSV format. */
  toCsv() {
    return call(() => glue.toGenericCsv(this));
  }
  /** Plain data (what a worker receives). */
  toData() {
    return { t: this.t, acc: this.acc, gyr: this.gyr, mag: this.mag, warnings: this.warnings };
  }
}

// ---- null values. A null in a plain array reached the Rust side as NaN and was reported as
// "NaN", a value the caller never wrote: it is named here as written, with its sample.

const AXES = ['x', 'y', 'z'];

function nullAt(a) {
  if (!Array.isArray(a)) return -1; // a typed array holds no null
  for (let i = 0; i < a.length; i++) if (a[i] === null) return i;
  return -1;
}

function nullError(sample, what, where, hint = '') {
  return codedError('NON_FINITE', `sample ${sample}: ${what} is null (\`${where}\`)${hint}`, { sample });
}

function nullTimes(a, name, hint) {
  const i = nullAt(a);
  if (i >= 0) throw nullError(i, name, `${name}[${i}]`, hint);
}

// One sensor's vectors in any layout the Rust side reads (interleaved, [x, y, z], {x, y, z}).
function nullVectors(v, name, hint) {
  if (Array.isArray(v) && v.length === 3 && (Array.isArray(v[0]) || ArrayBuffer.isView(v[0]))) {
    v.forEach((a, c) => {
      const i = nullAt(a);
      if (i >= 0) throw nullError(i, `${name}.${AXES[c]}`, `${name}[${c}][${i}]`, hint);
    });
  } else if (v && typeof v === 'object' && !Array.isArray(v) && !ArrayBuffer.isView(v)) {
    for (const c of AXES) {
      const i = nullAt(v[c]);
      if (i >= 0) throw nullError(i, `${name}.${c}`, `${name}.${c}[${i}]`, hint);
    }
  } else {
    const i = nullAt(v);
    if (i >= 0) throw nullError(Math.floor(i / 3), `${name}.${AXES[i % 3]}`, `${name}[${i}]`, hint);
  }
}

function nullStream(s, name) {
  if (!s || typeof s !== 'object') return;
  nullTimes(s.t, `${name}.t`);
  if (s.values != null) nullVectors(s.values, `${name}.values`);
  else nullVectors({ x: s.x, y: s.y, z: s.z }, name);
}

// ---- DeviceMotion events without a value. Chrome often sends the first devicemotion event
// with `rotationRate: null`, and a device without a gyroscope sends it in every event: one
// such event made a whole capture unusable (NON_FINITE "gyr.x is NaN"). They are dropped here,
// counted in a warning; a recording without any rotation rate is a device without a gyroscope.

const ACC_NAMES = ['accelerationIncludingGravity.x', 'accelerationIncludingGravity.y', 'accelerationIncludingGravity.z'];
const ROT_NAMES = ['rotationRate.alpha', 'rotationRate.beta', 'rotationRate.gamma'];

const noValue = (v) => v === null || v === undefined || (typeof v === 'number' && Number.isNaN(v));
const shown = (v) => (v === null || v === undefined ? 'null' : String(v));

function isFlatArray(a) {
  if (ArrayBuffer.isView(a)) return !(a instanceof DataView);
  return Array.isArray(a) && !(a.length === 3 && (Array.isArray(a[0]) || ArrayBuffer.isView(a[0])));
}

// Whether one event's 3 values (at 3k) lack one; throws on a value that is not a number at all.
function lacksValue(a, k, names) {
  let lacks = false;
  for (let c = 0; c < 3; c++) {
    const v = a[3 * k + c];
    if (noValue(v)) lacks = true;
    else if (typeof v !== 'number') {
      throw codedError('INVALID_OPTIONS', `event ${k}: ${names[c]} is not a number (${typeof v} ${JSON.stringify(v)})`, { sample: k });
    } else if (!Number.isFinite(v)) {
      throw codedError('NON_FINITE', `event ${k}: ${names[c]} is ${v}`, { sample: k });
    }
  }
  return lacks;
}

/**
 * The DeviceMotion input without its events that lack an acceleration or a rotation rate:
 * `{input, dropped}`, `dropped` null when none was, else `{orig, warning}` (`orig[i]`: the
 * input index of the i-th kept event).
 */
function deviceMotionInput(input) {
  if (!input || typeof input !== 'object') return { input, dropped: null };
  if (input.mag != null) nullStream(input.mag, 'mag');
  const { acc, rotationRate: rot } = input;
  // Other layouts (per axis) and mismatched lengths: the Rust side reports them.
  if (!isFlatArray(acc) || !isFlatArray(rot) || acc.length !== rot.length || acc.length % 3 !== 0) {
    return { input, dropped: null };
  }
  const n = acc.length / 3;
  const keep = new Uint8Array(n);
  let noAcc = 0;
  let noRot = 0;
  let first = -1;
  let m = 0; // events kept
  for (let k = 0; k < n; k++) {
    const a = lacksValue(acc, k, ACC_NAMES);
    const g = lacksValue(rot, k, ROT_NAMES);
    noAcc += a ? 1 : 0;
    noRot += g ? 1 : 0;
    if (a || g) {
      if (first < 0) first = k;
    } else {
      keep[k] = 1;
      m++;
    }
  }
  const events = n === 1 ? 'the one DeviceMotion event has' : `none of the ${n} DeviceMotion events has`;
  if (n > 0 && noRot === n) {
    throw codedError('NO_SENSORS', `no gyroscope: ${events} a rotation rate (rotationRate is null): this device has no gyroscope, or the browser does not expose it, and imu-selfcal needs one`);
  }
  if (n > 0 && noAcc === n) {
    throw codedError('NO_SENSORS', `no accelerometer: ${events} an acceleration (accelerationIncludingGravity is null)`);
  }
  const orig = new Array(m);
  for (let k = 0, i = 0; k < n; k++) if (keep[k]) orig[i++] = k;
  const { timeStamp, interval } = input;
  const stamps = timeStamp != null && timeStamp.length === n ? timeStamp : null;
  const intervals = interval != null && interval.length === n ? interval : null;
  if (first < 0) {
    checkEventTimes(stamps, intervals, orig);
    return { input, dropped: null };
  }
  const acc2 = new Float64Array(3 * m);
  const rot2 = new Float64Array(3 * m);
  const ts2 = stamps ? new Array(m) : null;
  const iv2 = intervals ? new Array(m) : null;
  // `interval` is the time since the previous event: a dropped event's adds to the next one's.
  let carried = 0;
  for (let k = 0, i = 0; k < n; k++) {
    if (!keep[k]) {
      if (intervals) carried += noValue(intervals[k]) ? NaN : intervals[k];
      continue;
    }
    for (let c = 0; c < 3; c++) {
      acc2[3 * i + c] = acc[3 * k + c];
      rot2[3 * i + c] = rot[3 * k + c];
    }
    if (ts2) ts2[i] = stamps[k];
    if (iv2) iv2[i] = noValue(intervals[k]) || Number.isNaN(carried) ? null : intervals[k] + carried;
    carried = 0;
    i++;
  }
  checkEventTimes(ts2, iv2, orig);
  const parts = [];
  if (noRot) parts.push(`${noRot} without a rotation rate`);
  if (noAcc) parts.push(`${noAcc} without an acceleration`);
  const warning = {
    code: 'EVENTS_DROPPED',
    message: `${n - m} of ${n} DeviceMotion events were dropped for a missing value (null or NaN; ${parts.join(', ')}), the first at event ${first}; browsers often send the first event with rotationRate null`,
  };
  const kept = { ...input, acc: acc2, rotationRate: rot2 };
  if (timeStamp != null) kept.timeStamp = ts2 ? ts2.map((v) => (noValue(v) ? NaN : v)) : timeStamp;
  if (interval != null) kept.interval = iv2 ? iv2.map((v) => (noValue(v) ? NaN : v)) : interval;
  return { input: kept, dropped: { orig, warning } };
}

// The Rust side times the events by `timeStamp` when it is strictly increasing, else by the
// running sum of `interval` (the time since the previous event): a null where the one in use
// lacks a value is named here (it was reported as NaN).
function checkEventTimes(stamps, intervals, orig) {
  const m = orig.length;
  let bad = -1; // the first event whose stamp is missing or not after the previous one
  if (stamps) {
    for (let i = 0; i < m && bad < 0; i++) {
      if (noValue(stamps[i]) || (i > 0 && !(stamps[i] > stamps[i - 1]))) bad = i;
    }
    if (bad < 0) return;
  }
  const byInterval = intervals && !Array.prototype.every.call(intervals, noValue) ? intervals : null;
  if (!byInterval) {
    if (stamps && noValue(stamps[bad])) {
      throw codedError('NON_FINITE', `event ${orig[bad]}: timeStamp is ${shown(stamps[bad])}, and no interval was given to time the events by instead`, { sample: orig[bad] });
    }
    return; // the Rust side reports the stamp that is not increasing, or the missing arrays
  }
  let badIv = -1;
  for (let i = 1; i < m && badIv < 0; i++) if (noValue(byInterval[i])) badIv = i;
  if (badIv < 0) return;
  const why = !stamps
    ? 'there is no timeStamp'
    : noValue(stamps[bad])
      ? `event ${orig[bad]} has no timeStamp (${shown(stamps[bad])})`
      : `timeStamp is not increasing at event ${orig[bad]} (${stamps[bad - 1]} then ${stamps[bad]} ms)`;
  throw codedError('NON_FINITE', `event ${orig[badIv]}: interval is ${shown(byInterval[badIv])}, and the events are timed by their intervals: ${why}`, { sample: orig[badIv] });
}

// An error of the Rust side about a kept event, in the input's numbering.
function renumbered(e, dropped) {
  const i = e && e.sample;
  if (Number.isInteger(i) && i >= 0 && i < dropped.orig.length && dropped.orig[i] !== i) {
    const o = dropped.orig[i];
    e.message = `${String(e.message).replace(new RegExp(`\\b(sample|event) ${i}\\b`, 'g'), `$1 ${o}`)} (numbered as in the input: ${o - i} event(s) before it had no value and were dropped)`;
    e.sample = o;
  }
  return e;
}

// One field of plain recording data as an array-like of numbers (the Rust side checks the
// values and names the bad sample). JSON.stringify turns a Float64Array into an object keyed
// "0", "1", …: that form is read back in index order.
function float64s(v, what) {
  if (ArrayBuffer.isView(v) || Array.isArray(v)) return v;
  if (v && typeof v === 'object' && Object.getPrototypeOf(v) === Object.prototype) {
    const keys = Object.keys(v);
    if (keys.every((k, i) => k === String(i))) return keys.map((k) => v[k]);
  }
  throw codedError(
    'INVALID_OPTIONS',
    `\`${what}\` must be a Float64Array or an array of numbers (interleaved x, y, z for the sensors), as recording.toData() gives it`,
  );
}

// `what` names the argument in the message ("calibrate: its first argument").
function asRecording(rec, what = 'the recording') {
  if (rec instanceof Recording) return rec;
  if (rec && typeof rec === 'object' && 't' in rec) return new Recording(rec);
  throw codedError('INVALID_OPTIONS', `${what}: expected a Recording (from Recording.fromArrays, importFiles, simulate, …) or its data {t, acc, gyr, mag}, got ${kindOf(rec)}`);
}

// Options that must be a (partial) object; the Rust side checks the fields.
function optionsObject(options, what) {
  if (options !== undefined && options !== null && (typeof options !== 'object' || Array.isArray(options) || ArrayBuffer.isView(options))) {
    throw codedError('INVALID_OPTIONS', `${what} must be an object (or omitted), got ${kindOf(options)}`);
  }
  return options ?? null;
}

function wrapResult(r) {
  r.corrected = new Recording(r.corrected);
  return r;
}

/**
 * Calibrate a recording (synchronous; use calibrateInWorker in a page to keep it responsive).
 * `onProgress({stage, iteration, cost, fraction})` may return false to cancel (CANCELLED).
 */
export function calibrate(rec, options, onProgress) {
  const r = asRecording(rec, 'calibrate: its first argument');
  const o = optionsObject(options, 'calibrate: options (its second argument)');
  if (onProgress != null && typeof onProgress !== 'function') {
    throw codedError('INVALID_OPTIONS', `calibrate: onProgress (its third argument) must be a function (or omitted), got ${kindOf(onProgress)}`);
  }
  const cb = onProgress ?? undefined;
  return wrapResult(call(() => glue.calibrate(r, o, cb)));
}

/** Correct a recording with a saved calibration (its JSON text or the parsed object). */
export function apply(calibration, rec) {
  const r = asRecording(rec, 'apply: its second argument');
  return new Recording(call(() => glue.apply(calibration, r)));
}

/** Parse and check a calibration JSON. */
export function parseCalibration(json) {
  // (a number reached the glue's string copy and trapped: INTERNAL, memory access out of bounds)
  if (typeof json !== 'string') {
    throw codedError('INVALID_CALIBRATION', `parseCalibration: its argument must be a calibration's JSON text (a string), got ${kindOf(json)}`);
  }
  return call(() => glue.parseCalibration(json));
}

/** Run the simulator: `{seed, duration (s), rate (Hz), withMag, gravity, strongDipole}`. */
export function simulate(scenario, options = {}) {
  const s = call(() => glue.simulate(String(scenario), options ?? {}));
  s.recording = new Recording(s.recording);
  return s;
}

/**
 * Import a recording from files: `[{name, bytes}]` (bytes: Uint8Array, ArrayBuffer or string).
 * The format is detected from the content unless `options.format` is given.
 */
export function importFiles(files, options) {
  if (!Array.isArray(files)) {
    throw codedError('INVALID_OPTIONS', `importFiles: its first argument must be an array of files {name, bytes}, got ${kindOf(files)}`);
  }
  const o = optionsObject(options, 'importFiles: options (its second argument)');
  const r = call(() => glue.importFiles(files, o));
  r.recording = new Recording(r.recording);
  return r;
}

/** Score signals against a reference CSV (the paper's metrics; DESIGN §8). */
export function evaluate(rec, referenceCsv, options = {}) {
  if (typeof referenceCsv !== 'string') {
    // String(5) would be read as a one-line CSV and fail as "reference.csv, line 1: …"
    throw codedError('INVALID_OPTIONS', `evaluate: referenceCsv (its second argument) must be the reference's CSV text (a string), got ${kindOf(referenceCsv)}`);
  }
  const r = asRecording(rec, 'evaluate: its first argument');
  return call(() => glue.evaluate(r, referenceCsv, options ?? {}));
}

/** The columns of one CSV file and what the header detection found (see index.d.ts). */
export function inspectCsv(file) {
  return call(() => glue.inspectCsv(file));
}

/** The trivial calibration baseline (rest gyro mean removed, accelerometer scaled to g). */
export function trivialBaseline(rec, options = {}) {
  const r = asRecording(rec, 'trivialBaseline: its first argument');
  return new Recording(call(() => glue.trivialBaseline(r, options ?? {})));
}

function trajectoryOf(x) {
  if (x && x.trajectory) return x.trajectory;
  return x;
}

/**
 * Calibrated signals (a result or a Recording) as generic CSV, with fixed decimals (1 µm/s²,
 * 1e-8 rad/s, 0.1 nT). For a raw recording that must read back exactly, use `recording.toCsv()`.
 */
export function toCalibratedCsv(resultOrRecording) {
  const rec = resultOrRecording && resultOrRecording.corrected ? resultOrRecording.corrected : resultOrRecording;
  const r = asRecording(rec, 'toCalibratedCsv: its argument (a result or a Recording)');
  return call(() => glue.toCalibratedCsv(r));
}

/** The trajectory with the Unix time of its t = 0 (`options.unixTimeOriginS`), for the glue. */
function withTimeOrigin(resultOrTrajectory, options, fn, allowed = ['unixTimeOriginS']) {
  const traj = trajectoryOf(resultOrTrajectory);
  if (options === undefined || options === null) return traj;
  checkOptionKeys(options, fn, allowed);
  const v = options.unixTimeOriginS;
  if (v === undefined || v === null) return traj;
  if (!traj || typeof traj !== 'object') return traj; // the glue names what is wrong with it
  return { ...traj, timeOriginUnixS: v };
}

/**
 * The trajectory (of a result, or a trajectory object) as CSV; with
 * `options.unixTimeOriginS` a last column `t_unix_s`.
 */
export function toTrajectoryCsv(resultOrTrajectory, options) {
  return call(() => glue.toTrajectoryCsv(withTimeOrigin(resultOrTrajectory, options, 'toTrajectoryCsv')));
}

/**
 * The trajectory as GeoJSON; `origin`: `{lat_deg, lon_deg, heading_deg}` or omitted (local
 * metres); with `options.unixTimeOriginS` the absolute start and end times.
 */
export function toGeoJson(resultOrTrajectory, origin, options) {
  return call(() => glue.toGeoJson(withTimeOrigin(resultOrTrajectory, options, 'toGeoJson'), origin ?? null));
}

// ---- The CSV exports in pieces. A 60-min recording at 285 Hz made a 106-MB calibrated CSV and
// a 136-MB trajectory CSV: each was one string in wasm memory, again in JS, and once more as
// the Buffer written. In pieces of `rows` rows (about 0.5 MB of text by default) neither whole
// text exists anywhere; the pieces joined are the same bytes as the whole-text exporters'.

/** Rows per piece of the chunked exporters: about 0.5 MB of CSV text, garbage the young generation collects. */
const PIECE_ROWS = 4096;

/** `options` an object of only the `allowed` keys (undefined and null pass). */
function checkOptionKeys(options, fn, allowed) {
  if (options === undefined || options === null) return;
  if (typeof options !== 'object' || Array.isArray(options)) {
    throw codedError('INVALID_OPTIONS', `${fn}: options must be an object {${allowed.join(', ')}}, got ${kindOf(options)}`);
  }
  const unknown = Object.keys(options).filter((k) => !allowed.includes(k));
  if (unknown.length) throw codedError('INVALID_OPTIONS', `${fn}: unknown option ${unknown.map((k) => `'${k}'`).join(', ')} (expected ${allowed.join(', ')})`);
}

/** `options.rows`: a whole number ≥ 1 (default PIECE_ROWS). */
function pieceRows(options, fn) {
  const rows = options && options.rows !== undefined && options.rows !== null ? options.rows : PIECE_ROWS;
  if (typeof rows !== 'number' || !Number.isInteger(rows) || rows < 1) {
    throw codedError('INVALID_OPTIONS', `${fn}: options.rows must be a whole number of rows per piece, at least 1, got ${kindOf(rows)}`);
  }
  return rows;
}

/** Elements [i, j) of a typed array (a view, no copy) or of a plain array. */
function part(a, i, j) {
  return ArrayBuffer.isView(a) ? a.subarray(i, j) : Array.prototype.slice.call(a, i, j);
}

/**
 * The pieces of a CSV of `n` rows: `csvOf(i, j)` is the CSV (header included) of rows [i, j).
 * The first piece is made at once, so that an argument the exporter refuses throws at the
 * call, not at the first `next()`; the later pieces go without their header line.
 */
function pieces(n, rows, csvOf) {
  const first = csvOf(0, Math.min(rows, n));
  function* rest() {
    yield first;
    for (let i = rows; i < n; i += rows) {
      const s = csvOf(i, Math.min(i + rows, n));
      yield s.slice(s.indexOf('\n') + 1);
    }
  }
  return rest();
}

/** A flat array of numbers (a typed array, or an array whose first element is not an array). */
function isFlat(a) {
  if (ArrayBuffer.isView(a)) return !(a instanceof DataView);
  return Array.isArray(a) && !(a.length > 0 && a[0] !== null && typeof a[0] === 'object');
}

/** The length of a field that must be an array or a typed array (the glue names it if not). */
function lengthOf(a) {
  return a !== null && a !== undefined && typeof a.length === 'number' ? a.length : 0;
}

/**
 * toCalibratedCsv's text in pieces: an iterator of strings that joined are, for a valid recording, exactly
 * `toCalibratedCsv(resultOrRecording)`, the header in the first. `options.rows`: rows per
 * piece (default 4096). The rows are written as they are, not validated again as a recording
 * (a result's and an imported one's were); their lengths are checked.
 */
export function toCalibratedCsvChunks(resultOrRecording, options) {
  const fn = 'toCalibratedCsvChunks';
  checkOptionKeys(options, fn, ['rows']);
  const rows = pieceRows(options, fn);
  const rec = asRecording(resultOrRecording && resultOrRecording.corrected ? resultOrRecording.corrected : resultOrRecording, `${fn}: its first argument`);
  const n = lengthOf(rec.t);
  const mag = rec.mag ?? null;
  // Fewer than 2 samples is no recording, and vectors per axis ({x, y, z}) are not cut here:
  // the whole-text exporter says what is wrong, or writes the one piece.
  if (n < 2 || ![rec.t, rec.acc, rec.gyr].every(isFlat) || !(mag === null || isFlat(mag))) {
    return [toCalibratedCsv(rec)][Symbol.iterator]();
  }
  return pieces(n, rows, (i, j) =>
    call(() =>
      glue.calibratedCsvRows({
        t: part(rec.t, i, j),
        acc: part(rec.acc, 3 * i, 3 * j),
        gyr: part(rec.gyr, 3 * i, 3 * j),
        mag: mag === null ? null : part(mag, 3 * i, 3 * j),
      }),
    ),
  );
}

/**
 * toTrajectoryCsv's text in pieces: an iterator of strings that joined are exactly
 * `toTrajectoryCsv(resultOrTrajectory, {unixTimeOriginS})`. `options`: `{unixTimeOriginS, rows}`
 * (rows per piece, default 4096).
 */
export function toTrajectoryCsvChunks(resultOrTrajectory, options) {
  const fn = 'toTrajectoryCsvChunks';
  const traj = withTimeOrigin(resultOrTrajectory, options, fn, ['unixTimeOriginS', 'rows']);
  const rows = pieceRows(options, fn);
  // not a trajectory, or vectors per axis: one piece (the glue names what is wrong)
  if (!traj || typeof traj !== 'object' || !['t', 'q', 'p', 'v', 'rest', 'magWeight'].every((k) => isFlat(traj[k]))) {
    return [call(() => glue.toTrajectoryCsv(traj))][Symbol.iterator]();
  }
  const n = lengthOf(traj.t);
  return pieces(n, rows, (i, j) =>
    call(() =>
      glue.toTrajectoryCsv({
        ...traj,
        t: part(traj.t, i, j),
        q: part(traj.q, 4 * i, 4 * j),
        p: part(traj.p, 3 * i, 3 * j),
        v: part(traj.v, 3 * i, 3 * j),
        rest: part(traj.rest, i, j),
        magWeight: part(traj.magWeight, i, j),
      }),
    ),
  );
}

/** The calibration JSON of a result (re-loadable with apply() or as `options.prior`). */
export function toCalibrationJson(result) {
  if (!result || typeof result.calibrationJson !== 'string') {
    throw codedError('INVALID_OPTIONS', `toCalibrationJson: its argument must be a calibration result (from calibrate), got ${kindOf(result)}`);
  }
  return result.calibrationJson;
}

/** The exporters, grouped. */
export const exports = Object.freeze({ toCalibratedCsv, toTrajectoryCsv, toGeoJson, toCalibrationJson, toCalibratedCsvChunks, toTrajectoryCsvChunks });

export { calibrateInWorker } from './worker-client.js';
export { recordSensors } from './sensors.js';

/** @internal For tests: a Rust panic must reach JS as an Error with code INTERNAL. */
export function _debugPanic() {
  return call(() => glue.debugPanic('test'));
}
