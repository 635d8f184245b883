// imu-selfcal web page: choose a recording (sample, files, this device's sensors), calibrate it
// in a Web Worker, show the trajectory, the signals, the 42 parameters and the solver summary.
// Everything runs here; the only requests go to this page's own origin (its own files).

import * as lib from './gen/js/index.js';
import { View3D } from './view3d.js';
import { TopView } from './topview.js';
import { Plots } from './plots.js';

const $ = (id) => document.getElementById(id);
const el = (tag, props = {}, ...kids) => {
  const e = Object.assign(document.createElement(tag), props);
  for (const k of kids) e.append(k);
  return e;
};

const SAMPLE = { scenario: 'torso_walk', seed: 1 };
const MAX_PATH_POINTS = 20000;
const MAX_REF_POINTS = 5000;

const state = {
  wasm: null,
  info: new Map(),
  run: 0,
  controller: null,
  current: null, // {src, result, path}
  colorMode: 'time',
  sensor: 'acc',
  recorder: null,
  recTimer: null,
  place: null, // {lat_deg, lon_deg, date, model}: the World Magnetic Model look-up in Options
  columns: null, // {file, refs}: the CSV whose columns the chooser is asking for
  pendingRef: null, // {run, refs}: reference files given while run `run` was calibrating
  runningName: null, // the name of the recording being calibrated (while state.controller is set)
  recorded: null, // {stem, recording}: the last recording of this device, savable whatever its calibration does
  // Where the earth field under Options came from: {kind, label}; kind 'sample' (the sample's
  // "Use it": the simulated place's, for the sample only), 'place' (the World Magnetic Model
  // look-up: where the user recorded, for their recordings, not the simulated sample) or 'typed'.
  earthFrom: null,
  cancelled: null, // the source whose calibration was cancelled last ("Run again")
  refAsk: null, // {refs, src, scores}: a reference waiting for the user's yes (it may be another recording's)
};

// For the browser tests (and curious users): timings and checks of what is drawn.
const debug = {
  sampleResultsMs: null,
  runs: [],
  pathPixels: () => view3d?.pathPixels() ?? 0,
  plotX: () => plots?.xState() ?? null, // the two plots' time ranges and plotting areas (they are synced)
  topPixels: () => topView?.litPixels() ?? 0,
  refPixels: () => topView?.refPixels() ?? 0,
  scenePoints: () => view3d?.points ?? 0,
  // the 3-D camera: its distance to the orbit target and its azimuth (rad)
  camera: () => (view3d?.ok ? { distance: view3d.camera.position.distanceTo(view3d.controls.target), azimuth: view3d.controls.getAzimuthalAngle() } : null),
};
globalThis.__imuSelfcal = debug;

let view3d = null;
let topView = null;
let plots = null;

function setState(s) {
  // Every calibration that starts bumps data-runs, so that a test (or anything observing the
  // page) can tell a new run from the previous one even when it finishes within a frame.
  if (s === 'running') document.body.dataset.runs = String(Number(document.body.dataset.runs || 0) + 1);
  document.body.dataset.state = s;
}

// ------------------------------------------------------------------ formatting

function fmt(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (!Number.isFinite(v)) return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}

function fmtDuration(s) {
  if (s < 60) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  return `${m} min ${Math.round(s - 60 * m)} s`;
}

function stemOf(name) {
  let b = name.replace(/^.*[\\/]/, '');
  for (const ext of ['.zip', '.csv', '.json', '.txt']) if (b.toLowerCase().endsWith(ext)) b = b.slice(0, -ext.length);
  if (b.endsWith('.imu')) b = b.slice(0, -4);
  return b.replace(/[^\w.-]+/g, '_') || 'recording';
}

// ------------------------------------------------------------------ errors and progress

// The form fields behind the library's option paths: an options error names what the user typed
// in, not the internal key, and marks that field.
const OPTION_FIELDS = {
  'earth_field.magnitude_ut': ['opt-earth-f', "Options → the earth's field → intensity (µT)"],
  'earth_field.inclination_deg': ['opt-earth-i', "Options → the earth's field → inclination (°)"],
  gravity: ['opt-lat', 'Options → World Magnetic Model → latitude (its normal gravity)'],
};

// The library's messages name its options by their keys; the page says what to do in its form.
// (Options the page has no field for are said to be the library's.)
const OPTION_WORDS = [
  [/\(use_magnetometer: false\)/g, '(untick Options → “Use the magnetometer”)'],
  [/set use_magnetometer: false/g, 'untick Options → “Use the magnetometer”'],
  [/use_magnetometer: false/g, 'Options → “Use the magnetometer” unticked'],
  [/\(options\.instability\.gyr_bias\)/g, '(the gyro-bias instability the library assumes; this page has no field for it)'],
  // (this page gives no prior: its prior values are no calibration, said without the nesting)
  [/\(uncalibrated, unless options\.prior gave a calibration\)/g, '(uncalibrated: this page starts from no calibration)'],
  [/, which are no calibration unless options\.prior gave one/g, ', which are no calibration (this page starts from none)'],
  [/unless options\.prior gave a calibration/g, 'unless a prior calibration was given (the library can take one; this page does not)'],
  [/unless options\.prior gave one/g, 'unless a prior calibration was given (the library can take one; this page does not)'],
  [/or pass it as `options\.prior`/g, '(this page cannot start from a calibration; the library and the command line can, as a prior)'],
  [/^returns_to_start needs/g, 'Options → “The recording ends where it started” needs'],
  [/\breturns_to_start\b/g, 'Options → “The recording ends where it started”'],
];
function plainOptions(text) {
  let t = String(text);
  for (const [re, words] of OPTION_WORDS) t = t.replace(re, words);
  return t;
}

function clearInvalid() {
  for (const e of document.querySelectorAll('#options [aria-invalid]')) e.removeAttribute('aria-invalid');
}

/** `title`: the card's heading when the default (by the code) would mislead. */
function showError(e, context, title) {
  const err = $('error');
  const code = (e && e.code) || 'INTERNAL';
  let message = plainOptions((e && e.message) || e);
  clearInvalid();
  $('error-title').textContent = title ?? (code === 'INVALID_OPTIONS' ? 'Could not use these options' : 'Could not use this recording');
  if (code === 'INVALID_OPTIONS' && !title) {
    // `option \`earth_field.magnitude_ut\` must be …` → the field's label, and that field marked
    const key = e.field ? null : /option `([\w.]+)`/.exec(message)?.[1];
    const [id, label] = e.field ? [e.field, e.label] : (OPTION_FIELDS[key] ?? []);
    if (key && label) message = message.replace(`option \`${key}\``, label);
    if (id) {
      $(id).setAttribute('aria-invalid', 'true');
      $('options').open = true;
    }
    context = 'Options';
  }
  $('error-code').textContent = code;
  $('error-message').textContent = message;
  // what to do next: bad options fail every source alike, so another file would not help
  $('error-hint').textContent =
    code === 'INVALID_OPTIONS' && !title ? 'The page is still working: correct the option under Options, then run again (the sample and your files use the same options).' : 'The page is still working: try another file, or run the sample.';
  const where = [];
  if (e && e.file) where.push(`file ${e.file}`);
  else if (context) where.push(context);
  if (e && e.line !== undefined) where.push(`line ${e.line}`);
  if (e && e.column !== undefined) where.push(`column ${e.column}`);
  if (e && e.sample !== undefined) where.push(`sample ${e.sample}`);
  // The library's messages usually name the place already; repeat it only when they do not.
  const msg = $('error-message').textContent;
  $('error-where').textContent = where.filter((w) => !msg.includes(w.replace(/^file /, ''))).join(', ');
  err.hidden = false;
  $('status').hidden = true;
  markPrevious('kept');
  markSource(state.current?.src.kind); // the highlighted source is that of the results shown
  setState('error');
  err.scrollIntoView({ block: 'nearest', behavior: 'smooth' });
}

function hideError() {
  $('error').hidden = true;
}

const STAGES = { detect: 'detecting rest periods', solve: 'adjusting the 42 parameters', glrt: 'testing for magnetic disturbances', navigate: 'reconstructing the trajectory', done: 'done' };

// The solver reports its iterations per round (rest poses alone, the magnetometer, then all
// parameters, again after each disturbance test): its iteration count restarts each round, so
// the page counts the rounds from every report (not only the drawn ones).
let roundsSeen = { stage: null, iteration: 0, round: 0 };

/** The progress line's text of one report (`round`: the solver round it belongs to). */
function progressText(q, round, pct, secs) {
  const parts = [STAGES[q.stage] ?? q.stage];
  if (q.stage === 'solve') parts.push(`round ${round}, iteration ${q.iteration}`);
  else if (q.stage === 'glrt') parts.push(`test ${q.iteration}`);
  // one notation for every cost (it spans orders of magnitude between rounds)
  if (q.stage === 'solve' || q.stage === 'glrt') parts.push(`cost ${Number.isFinite(q.cost) ? q.cost.toExponential(3) : '—'}`);
  parts.push(`${pct} %`, `${secs} s`);
  return parts.join(' · ');
}

let pendingProgress = null;

/** Say `text` through the status card's polite live region (and only there). */
function announce(text) {
  $('status-live').textContent = text;
}

/** An empty bar for a new import or run, at once (not shrinking from the last run's 100 %). */
function resetProgress() {
  pendingProgress = null; // (a report of the last run still queued for the next frame)
  const fill = $('progress-fill');
  fill.style.transition = 'none';
  fill.style.width = '0%';
  void fill.offsetWidth; // (applied before the transition comes back)
  fill.style.transition = '';
  $('progress').setAttribute('aria-valuenow', '0');
}
function onProgress(p, t0) {
  const r = roundsSeen;
  // a new round: the first solver report after another stage, or an iteration count that restarts
  if (p.stage === 'solve' && (r.stage !== 'solve' || p.iteration <= r.iteration)) r.round++;
  // assistive technology hears the stages, not every iteration (the line changes ~13 times a second)
  if (p.stage !== r.stage) announce(`${STAGES[p.stage] ?? p.stage}…`);
  r.stage = p.stage;
  r.iteration = p.iteration;
  // Many reports per second can arrive: draw at most once per frame.
  const first = pendingProgress === null;
  pendingProgress = { p, t0, round: r.round };
  if (!first) return;
  requestAnimationFrame(() => {
    if (!pendingProgress) return; // cancelled meanwhile
    const { p: q, t0: t, round } = pendingProgress;
    pendingProgress = null;
    const pct = Math.round(100 * Math.min(1, Math.max(0, q.fraction || 0)));
    $('progress-fill').style.width = `${pct}%`;
    $('progress').setAttribute('aria-valuenow', String(pct));
    const secs = ((performance.now() - t) / 1000).toFixed(1);
    $('status-line').textContent = progressText(q, round, pct, secs);
  });
}

/**
 * Say whose results are on the page while they are not the current input's: `running` (a new
 * calibration is computing: dimmed until its results replace them), `kept` (it was cancelled or
 * failed: they stay, undimmed, labelled), or null (they are the latest).
 */
function markPrevious(mode) {
  const name = state.current?.src.name;
  const on = Boolean(mode && name);
  $('results').classList.toggle('stale', on && mode === 'running');
  $('res-stale').hidden = !on;
  $('res-stale').textContent = !on ? '' : mode === 'running' ? `Previous results: ${name} — a new calibration is running; these are replaced when it ends.` : `The results shown are still those of ${name}.`;
  for (const b of document.querySelectorAll('[data-dl]')) b.title = on ? `the previous results: ${name}` : '';
  checkOptionsChanged();
}

/**
 * Options edited after the results were computed apply to the next run only: say so under the
 * Options, with a button that runs the results' recording again with them (not automatically:
 * a long recording takes a while, and several fields are often edited one after the other).
 */
function checkOptionsChanged() {
  const cur = state.current;
  let now;
  let valid = true;
  try {
    const o = cur && options(cur.src);
    now = cur && JSON.stringify(o);
    if (o) lib.validateOptions(o);
  } catch {
    // (running says what is wrong with them; "Run again" would only fail the same way)
    valid = false;
  }
  const changed = Boolean(cur) && !state.controller && valid && now !== JSON.stringify(cur.opts);
  updateOptActive();
  $('opt-changed').hidden = !changed;
  $('opt-changed-text').textContent = changed ? `Options changed — run again to apply them to ${cur.src.name}; the results shown used the previous options.` : '';
}

function markSource(which) {
  for (const id of ['src-sample', 'src-files', 'src-record']) $(id).classList.toggle('active', id === `src-${which}`);
}

/** The options of a run; `src` decides whether the looked-up place's gravity applies. */
function options(src) {
  const o = {
    returns_to_start: $('opt-returns').checked,
    use_magnetometer: $('opt-mag').checked,
    robust: $('opt-robust').checked,
  };
  // The earth's field: both numbers or neither (the library names an out-of-range value). An
  // input that is not a number reads as empty.
  // The fields' own limits (min/max in the page) are checked before anything runs.
  for (const [id, name, unit] of [['opt-earth-f', 'intensity', 'µT'], ['opt-earth-i', 'inclination', '°']]) {
    const inp = $(id);
    const v = inp.validity;
    if (v.rangeUnderflow || v.rangeOverflow || v.badInput) {
      const label = `Options → the earth's field → ${name} (${unit})`;
      throw Object.assign(new Error(`${label} must be from ${inp.min} to ${inp.max} ${unit}, got ${v.badInput ? 'something that is not a number' : inp.value}`), { code: 'INVALID_OPTIONS', field: id, label });
    }
  }
  const [f, i] = [$('opt-earth-f').value.trim(), $('opt-earth-i').value.trim()];
  if ((f === '') !== (i === '')) {
    const missing = f === '' ? ['opt-earth-f', 'intensity'] : ['opt-earth-i', 'inclination'];
    throw Object.assign(new Error(`Options: the earth's field needs both its intensity (µT) and its inclination (°), or neither; the ${missing[1]} is missing or not a number`), { code: 'INVALID_OPTIONS', field: missing[0], label: `Options → the earth's field → ${missing[1]}` });
  }
  // (a looked-up place is where the user recorded: not the simulated sample's, see earthSkipped)
  if (f !== '' && !earthSkipped(src)) o.earth_field = { magnitude_ut: Number(f), inclination_deg: Number(i) };
  // the place's normal gravity for the user's own recordings (the sample has its own)
  if (state.place && src.kind !== 'sample') o.gravity = state.place.model.normal_gravity_mps2;
  return o;
}

/** Both earth-field numbers are typed in (whether valid or not). */
function earthFieldSet() {
  return $('opt-earth-f').value.trim() !== '' && $('opt-earth-i').value.trim() !== '';
}

/** The earth field under Options is the looked-up place's and `src` is the sample (simulated elsewhere). */
function earthSkipped(src) {
  return src.kind === 'sample' && state.earthFrom?.kind === 'place';
}

/** The Options summary (closed, usually) names the settings that are not the defaults. */
function updateOptActive() {
  const on = [];
  if (earthFieldSet()) on.push(`earth field ${$('opt-earth-f').value} µT, ${$('opt-earth-i').value}°${state.earthFrom?.kind === 'sample' ? ' (the sample\'s)' : ''}`);
  if ($('opt-returns').checked) on.push('loop closure');
  if (!$('opt-mag').checked) on.push('magnetometer off');
  if (!$('opt-robust').checked) on.push('not robust');
  if (state.place) on.push(`place ${state.place.lat_deg}°, ${state.place.lon_deg}°`);
  $('opt-active').textContent = on.length ? `— ${on.join(' · ')}` : '';
}

/**
 * Beside the results: the earth field their heading was checked against (and where it came
 * from), with one click to clear it; or that the sample's was cleared for this recording, or
 * that the looked-up place's was not applied to the sample.
 */
function renderEarthNote(src, opts, earthCleared) {
  const note = $('res-earth');
  const btn = $('btn-earth-clear');
  let text = '';
  btn.hidden = true;
  if (opts.earth_field) {
    const from = state.earthFrom?.label ?? 'typed in under Options';
    text = `The heading was checked against the earth field set under Options: ${opts.earth_field.magnitude_ut} µT, inclination ${opts.earth_field.inclination_deg}° (${from}).${src.kind === 'sample' && state.earthFrom?.kind === 'sample' ? '' : ` If it is not where ${src.kind === 'sample' ? 'the sample was simulated' : 'this was recorded'}, its warnings are false.`}`;
    btn.hidden = false;
  } else if (earthCleared) {
    text = `The earth field the sample set under Options (${earthCleared.f} µT, ${earthCleared.i}°: the simulated place's) was cleared: it is not where ${src.name} was recorded. Look up your place under Options → World Magnetic Model to have its heading checked.`;
  } else if (earthSkipped(src) && earthFieldSet()) {
    text = `The earth field under Options (${$('opt-earth-f').value} µT, ${$('opt-earth-i').value}°, ${state.earthFrom.label}) is for your recordings: the sample is simulated at its own place and was calibrated without it.`;
  }
  $('res-earth-text').textContent = text;
  note.hidden = text === '';
}

/**
 * Options → World Magnetic Model: the earth's field at the place and date typed in, computed by
 * the library (nothing is looked up anywhere); fills the intensity and inclination, and keeps the
 * place for the GeoJSON export (placed there, turned to true north by the declination when the
 * heading is absolute).
 */
function lookUpEarthField() {
  state.place = null;
  geoNote();
  const out = $('wmm-out');
  const num = (id) => ($(id).value.trim() === '' ? NaN : Number($(id).value));
  const place = { lat_deg: num('opt-lat'), lon_deg: num('opt-lon'), date: $('opt-date').value };
  try {
    if (!Number.isFinite(place.lat_deg) || !Number.isFinite(place.lon_deg)) throw new Error('enter the latitude and the longitude in degrees');
    if (!place.date) throw new Error('enter the date of the recording');
    const m = lib.earthFieldAt(place);
    $('opt-earth-f').value = m.magnitude_ut.toFixed(1);
    $('opt-earth-i').value = m.inclination_deg.toFixed(1);
    state.place = { ...place, model: m };
    state.earthFrom = { kind: 'place', label: `the World Magnetic Model at ${place.lat_deg}°, ${place.lon_deg}° on ${place.date}` };
    geoNote();
    out.textContent = `World Magnetic Model at ${place.lat_deg}°, ${place.lon_deg}° on ${place.date}: ${m.magnitude_ut.toFixed(2)} ± ${m.magnitude_sigma_ut.toFixed(2)} µT, inclination ${m.inclination_deg.toFixed(2)} ± ${m.inclination_sigma_deg.toFixed(2)}°, declination ${Math.abs(m.declination_deg).toFixed(2)}° ${m.declination_deg >= 0 ? 'E' : 'W'}, normal gravity ${m.normal_gravity_mps2.toFixed(4)} m/s² — the field is filled in above; your recordings use it and that gravity (the simulated sample keeps its own), and the GeoJSON download is placed there.`;
    out.classList.remove('bad');
  } catch (e) {
    out.textContent = `Could not compute the field: ${e.message}`;
    out.classList.add('bad');
  }
  checkOptionsChanged(); // (the field filled in, or the place's gravity gone)
}

/** Where the GeoJSON download puts the track: the looked-up place, else latitude 0, longitude 0. */
function geoNote() {
  const p = state.place;
  $('geo-note').textContent = p
    ? `GeoJSON: placed at ${p.lat_deg}°, ${p.lon_deg}° (the place under Options).`
    : 'GeoJSON: placed at latitude 0°, longitude 0° — set the place under Options → World Magnetic Model (latitude, longitude, Look up) to put it where you recorded.';
}

/** What each constraint (factor) of the adjustment says, for the summary (DESIGN §5). */
const FACTOR_WORDS = {
  gravity: 'at a rest the accelerometer reads gravity',
  zero_rate: 'at a rest the gyro reads no rotation',
  rest_mag: "the field's direction at one rest, turned as the gyro turned, is its direction at another",
  rel_mag: 'the field turns as the gyro says, over short spans (0.01 and 0.1 s by default)',
  levelling: 'from one rest to the next the gyro turns gravity as the accelerometer sees it',
  zupt: 'from one rest to the next the velocity returns to zero',
  cupt: 'the declared loop closure: back where it started',
};

/** The summary's heading line: what the heading is referred to, and whether that was checked. */
function headingText(tr, opts) {
  const r = tr.headingReference;
  const where = r ? `the field at t = ${r.t_start.toFixed(1)}–${r.t_end.toFixed(1)} s (${r.magnitude_ut.toFixed(1)} µT, inclination ${r.inclination_deg.toFixed(1)}°)` : '';
  if (tr.heading === 'relative') return 'relative (no magnetometer heading: none, left out or rejected; heading at the start = 0)';
  if (tr.heading === 'local') return `local: ${where} is not the earth's, so the heading is consistent but not referred to magnetic north${upwardField(r)}`;
  if (r?.is_earth_field) {
    // what was compared, and within which tolerances (the library's defaults unless given)
    const e = lib.validateOptions(opts).earth_field;
    const dF = (100 * Math.abs(r.magnitude_ut - e.magnitude_ut)) / e.magnitude_ut;
    const dI = Math.abs(r.inclination_deg - e.inclination_deg);
    return `absolute (magnetic north): ${where} is within ${fmt(100 * e.magnitude_tolerance)} % and ${fmt(e.inclination_tolerance_deg)}° of the declared earth field (${e.magnitude_ut.toFixed(1)} µT, inclination ${e.inclination_deg.toFixed(1)}°): it differs by ${dF.toFixed(0)} % and ${dI.toFixed(1)}°`;
  }
  return `absolute (magnetic north), if ${where} is the earth's: declare the earth's field under Options to check${upwardField(r)}`;
}

/** Said where the field's inclination is negative and was not checked against the place's. */
function upwardField(r) {
  if (!r || r.is_earth_field === true || !(r.inclination_deg < 0)) return '';
  return ". A field pointing up is the southern hemisphere's — or that of an accelerometer of the opposite sign (iOS Core Motion's, −1 g up at rest), which mirrors the trajectory: negate its acceleration columns (the CLI's and the package's import option negate_acc does)";
}

// ------------------------------------------------------------------ calibration

/**
 * `src`: {kind, name, stem, recording, report[], reference?: {csv, truth?, label}}.
 */
async function calibrateSource(src) {
  hideColumns();
  hideRefAsk();
  // The sample's "Use it" earth field is the simulated place's: it must not carry over to another
  // recording (a false FIELD_NOT_EARTH there). Cleared, and said so with the results.
  let earthCleared = null;
  if (state.earthFrom?.kind === 'sample' && src.kind !== 'sample' && earthFieldSet()) {
    earthCleared = { f: $('opt-earth-f').value, i: $('opt-earth-i').value };
    $('opt-earth-f').value = '';
    $('opt-earth-i').value = '';
    state.earthFrom = null;
    updateOptActive();
  }
  let opts;
  try {
    opts = options(src);
  } catch (e) {
    showError(e, 'Options');
    return;
  }
  state.controller?.abort();
  const my = ++state.run;
  const ctl = new AbortController();
  state.controller = ctl;
  state.runningName = src.name;
  hideError();
  clearInvalid();
  markSource(src.kind);
  $('status').hidden = false;
  $('status-title').textContent = `Calibrating: ${src.name}`;
  $('status-line').textContent = `${src.recording.length} samples · starting the worker…`;
  resetProgress();
  $('progress').hidden = false;
  $('btn-cancel').disabled = false;
  $('btn-cancel').hidden = false;
  $('btn-run-again').hidden = true;
  state.cancelled = null;
  announce(`Calibrating ${src.name}…`);
  roundsSeen = { stage: null, iteration: 0, round: 0 };
  markPrevious('running');
  setState('running');
  const t0 = performance.now();
  let result;
  try {
    result = await lib.calibrateInWorker(src.recording, opts, {
      wasm: state.wasm,
      signal: ctl.signal,
      onProgress: (p) => {
        if (my === state.run) onProgress(p, t0);
      },
    });
  } catch (e) {
    if (my !== state.run) return; // superseded by a newer run
    state.controller = null;
    if (e && e.code === 'CANCELLED') {
      // a progress report still queued for the next frame must not overwrite this
      pendingProgress = null;
      $('status-title').textContent = 'Cancelled';
      $('status-line').textContent = state.current
        ? `Cancelled; the results shown are still those of ${state.current.src.name}.`
        : 'Cancelled. Choose a recording to start again.';
      $('btn-cancel').hidden = true;
      $('progress').hidden = true;
      // (focus was on Cancel, now hidden: it goes to the button that undoes the cancel)
      state.cancelled = src;
      $('btn-run-again').textContent = `Run ${src.kind === 'sample' ? 'the sample' : 'it'} again`;
      $('btn-run-again').hidden = false;
      $('btn-run-again').focus();
      announce($('status-line').textContent);
      markPrevious(null); // the status card says whose they are
      markSource(state.current?.src.kind); // the highlighted source is the results' again
      setState(state.current ? 'results' : 'idle');
      return;
    }
    showError(e, src.name);
    return;
  }
  if (my !== state.run) return;
  state.controller = null;
  const ms = performance.now() - t0;
  try {
    render(src, result, ms, opts, { earthCleared });
  } catch (e) {
    showError(e, src.name);
    return;
  }
  $('status').hidden = true;
  announce(`Results of ${src.name} shown.`);
  markPrevious(null);
  setState('results');
  const pending = state.pendingRef;
  state.pendingRef = null;
  if (pending?.run === my) addReference(pending.refs);
  debug.runs.push({ kind: src.kind, name: src.name, ms, samples: src.recording.length });
  if (src.kind === 'sample' && debug.sampleResultsMs === null) {
    debug.sampleResultsMs = performance.now();
    performance.mark('sample-results');
  }
}

function runSample() {
  hideColumns();
  let sim;
  try {
    sim = lib.simulate(SAMPLE.scenario, { seed: SAMPLE.seed });
  } catch (e) {
    showError(e, 'the sample');
    return;
  }
  return calibrateSource({
    kind: 'sample',
    name: `sample — simulated ${SAMPLE.scenario} (seed ${SAMPLE.seed})`,
    stem: `sample_${SAMPLE.scenario}`,
    recording: sim.recording,
    report: [
      'Simulated in this browser with the true 42 parameters and noise of a phone-grade IMU.',
      // the page knows the simulated place's field: one click puts it in the Options and runs again
      (opts) => {
        const [f, i] = [sim.truth.earthField.magnitude_ut.toFixed(1), sim.truth.earthField.inclination_deg.toFixed(1)];
        const text = `The simulated place's earth field is ${f} µT at an inclination of ${i}°`;
        const used = opts.earth_field && opts.earth_field.magnitude_ut === Number(f) && opts.earth_field.inclination_deg === Number(i);
        if (used) return el('li', { textContent: `${text}: the heading was checked against it (Options → the earth's field).` });
        const use = el('button', { type: 'button', className: 'inline', textContent: 'Use it', title: "Fill it in under Options → the earth's field and run the sample again" });
        use.addEventListener('click', () => {
          $('opt-earth-f').value = f;
          $('opt-earth-i').value = i;
          // (the simulated place's: for the sample only, cleared when another recording is run)
          state.earthFrom = { kind: 'sample', label: "the sample's simulated place, for the sample only" };
          updateOptActive();
          clearInvalid();
          if (state.current) calibrateSource(state.current.src);
        });
        return el('li', {}, `${text}: use it to have the heading checked against it. `, use);
      },
    ],
    sample: true,
    reference: { csv: sim.refCsv, truth: sim.truth, label: "scored against the simulation's truth", name: "the simulation's truth" },
  });
}

// A reference file (`t_s,qw,qx,qy,qz,pos_x_m,…`, e.g. BROAD's *.ref.csv) is not a recording.
function isReference(name, head) {
  return /\.ref\.csv$/i.test(name) || /^\uFEFF?t_s,qw,qx,qy,qz/.test(head);
}

async function handleFiles(fileList) {
  const files = [...fileList];
  if (files.length === 0) return;
  // Any new input replaces the previous one's column chooser, whatever becomes of it.
  hideColumns();
  hideError();
  markSource('files');
  $('status').hidden = false;
  $('status-title').textContent = `Reading ${files.map((f) => f.name).join(', ')}`;
  $('status-line').textContent = 'Importing…';
  resetProgress();
  let inputs;
  try {
    inputs = await Promise.all(files.map(async (f) => ({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) })));
  } catch (e) {
    showError({ code: 'IO', message: `could not read the file: ${e.message}` });
    return;
  }
  const head = (b) => new TextDecoder().decode(b.subarray(0, 64));
  const refs = inputs.filter((f) => isReference(f.name, head(f.bytes)));
  const data = inputs.filter((f) => !refs.includes(f));
  if (data.length === 0) return addReference(refs);
  // Let the browser paint "Importing…" before the (synchronous) import of a large file.
  await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0)));
  let imp;
  try {
    imp = lib.importFiles(data);
  } catch (e) {
    // The importer's code for several complete recordings at once is INVALID_OPTIONS, but no
    // option is wrong: say what to do instead of pointing at the Options.
    if (e.code === 'INVALID_OPTIONS' && /several files hold a complete recording/.test(e.message)) {
      showError({ code: e.code, message: `${e.message}: choose one recording (with its *.ref.csv reference, if any) per calibration` }, null, 'Several recordings at once');
      return;
    }
    // One CSV whose column names say nothing: let the user choose them. The chooser is the
    // remedy the library's message asks for (a column mapping): a calm line above it, no error.
    if (e.code === 'MISSING_COLUMN' && data.length === 1 && !/linear/.test(e.message) && offerColumns(data[0], refs)) {
      $('status').hidden = true;
      markPrevious('kept');
      setState('columns');
      return;
    }
    // (an importer's INVALID_OPTIONS is the file's — "unknown unit 'furlongs' in acc_unit", two
    // JSON files — not the page's Options: titled as the recording's, with its hint)
    showError(e, data.map((f) => f.name).join(', '), e.code === 'INVALID_OPTIONS' ? 'Could not use this recording' : undefined);
    return;
  }
  return calibrateImported(imp, data, refs);
}

/**
 * Only reference file(s) were given: score the results on the page against the first one
 * (the before/after table, as when it comes with its recording), without recalibrating. With no
 * results to score it is an error (no recording, no samples); while a calibration runs, its
 * results are scored when they come.
 */
function addReference(refs) {
  const ref = refs[0];
  const cur = state.current;
  const names = refs.map((f) => f.name).join(', ');
  if (state.controller) {
    // a calibration is running: its results are scored when they come
    state.pendingRef = { run: state.run, refs };
    $('status').hidden = false;
    $('status-title').textContent = `Calibrating: ${state.runningName} — then scoring it against ${ref.name}`;
    return;
  }
  if (!cur) {
    const why = `only a reference file was given (${names}): choose the recording itself (e.g. *.imu.csv) together with it, or calibrate the recording first and then add its reference`;
    showError({ code: 'TOO_FEW_SAMPLES', message: why }, null, 'No recording to score against');
    return;
  }
  const src = { ...cur.src, reference: { csv: new TextDecoder().decode(ref.bytes), label: `scored against ${ref.name}`, name: ref.name } };
  hideRefAsk();
  let scores;
  try {
    // (scores first: a reference that cannot be read leaves the page as it was)
    scores = scoreReference(src, cur.result);
  } catch (e) {
    // the recording and its results are fine, this reference cannot score them: said apart
    showRefProblem(e, ref.name, cur.src.name, 'added');
    $('status').hidden = true;
    markPrevious(null);
    setState('results');
    $('ref-problem').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
    return;
  }
  const extra = refs.length > 1 ? ` (only the first reference is used; ${refs.length - 1} more given)` : '';
  // A reference whose time does not cover the recording is probably another recording's: it
  // does not replace the scoring shown (or score results without one) until the user says so.
  if (scores.cal.reference_note) {
    askReference(src, scores, extra, cur.src.name, cur.src.reference?.name);
    $('status').hidden = true;
    markPrevious(null);
    setState('results');
    return;
  }
  applyReference(src, scores, extra);
}

/**
 * A reference whose times do not match the recording's (`scores.cal.reference_note`) is
 * probably another recording's: its figures would mean nothing, so it scores nothing until
 * the user says so. `keeps`: the reference the results stay scored against, if any.
 */
function askReference(src, scores, extra, recName, keeps) {
  state.refAsk = { src, scores, extra };
  hideRefProblem();
  $('ref-ask-title').textContent = `${src.reference.name} is probably not the reference of ${recName}`;
  $('ref-ask-text').textContent = `${scores.cal.reference_note.replace(/^./, (c) => c.toUpperCase())}. ${keeps ? `The results keep their scoring against ${keeps} unless you choose otherwise.` : 'The results stay unscored unless you choose otherwise.'}`;
  $('ref-ask').hidden = false;
  $('ref-ask').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
  $('ref-ask-keep').focus({ preventScroll: true });
}

/** Score the results shown against the reference of `src` (already computed: `scores`). */
function applyReference(src, scores, extra = '') {
  const cur = state.current;
  hideRefAsk();
  hideRefProblem();
  const cal = renderMetrics(src, cur.result, scores);
  const path = preparePath(cur.result, cur.opts, parseReference(src.reference.csv));
  state.current = { ...cur, src, path };
  view3d.setPath(path, state.colorMode);
  topView.setPath(path, state.colorMode);
  renderLegend(state.colorMode, path);
  renderHeadingLabels(path);
  renderCaveat(cal, path);
  $('status').hidden = false;
  $('progress').hidden = true;
  $('btn-cancel').hidden = true;
  $('btn-run-again').hidden = true;
  $('status-title').textContent = `Reference ${src.reference.name} added to ${cur.src.name}`;
  $('status-line').textContent = `The results shown were scored against it, without calibrating again: see the before/after table${extra}.`;
  markPrevious(null);
  setState('results');
  $('metrics-card').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
}

function hideRefAsk() {
  state.refAsk = null;
  $('ref-ask').hidden = true;
}

function hideRefProblem() {
  $('ref-problem').hidden = true;
}

/**
 * A reference that cannot score the results (its time does not cover the recording's, it cannot
 * be read): said in its own card; the recording's results stay usable. `how`: 'together' (given
 * with the recording: it was left out) or 'added' (given afterwards: nothing changed).
 */
function showRefProblem(e, refName, recName, how) {
  $('ref-problem-title').textContent = `The reference ${refName} cannot score ${recName}`;
  $('ref-problem-code').textContent = (e && e.code) || 'INTERNAL';
  $('ref-problem-message').textContent = plainOptions((e && e.message) || e);
  $('ref-problem-hint').textContent =
    how === 'together'
      ? 'The recording itself is fine: it was calibrated without this reference (no before/after table). Add its own *.ref.csv to score it.'
      : `Nothing changed: the results shown${state.current?.src.reference ? ` and their scoring against ${state.current.src.reference.name}` : ''} are as before. Add ${recName}'s own *.ref.csv to score it.`;
  $('ref-problem').hidden = false;
}

/** Calibrate what `importFiles` returned (`data`: its files; `refs`: reference files). */
function calibrateImported(imp, data, refs) {
  const names = data.map((f) => f.name);
  const report = [...imp.report];
  if (!report.some((r) => r.includes(imp.format))) report.unshift(`Format: ${imp.format}.`);
  // (the importer's report may name the platform already)
  if (imp.platform && !report.some((r) => /platform/i.test(r))) report.push(`Platform: ${imp.platform}.`);
  // (the recording's warnings are the calibration's too: listed with them)
  const ref = refs[0] ? { csv: new TextDecoder().decode(refs[0].bytes), label: `scored against ${refs[0].name}`, name: refs[0].name } : null;
  return calibrateSource({
    kind: 'files',
    name: names.length === 1 ? names[0] : `${names.length} files (${names.join(', ')})`,
    stem: stemOf(names[0]),
    recording: imp.recording,
    report,
    reference: ref,
    // epoch time stamps: the trajectory downloads keep the absolute time (t_unix_s)
    unixTimeOriginS: imp.timeOriginUnix ? imp.timeOriginS : null,
  });
}

// ------------------------------------------------------------------ column chooser

const ROLES = [
  ['time', [['t', 'column']]],
  ['accelerometer', [['acc_x', 'x'], ['acc_y', 'y'], ['acc_z', 'z']]],
  ['gyroscope', [['gyr_x', 'x'], ['gyr_y', 'y'], ['gyr_z', 'z']]],
  ['magnetometer (optional)', [['mag_x', 'x'], ['mag_y', 'y'], ['mag_z', 'z']]],
];
// '' (auto) = the unit in the column's name, else SI
const UNITS = {
  time_unit: [['', 'auto'], ['s', 's'], ['ms', 'ms'], ['us', 'µs'], ['ns', 'ns']],
  acc_unit: [['', 'auto'], ['mps2', 'm/s²'], ['g', 'g']],
  gyr_unit: [['', 'auto'], ['radps', 'rad/s'], ['dps', 'deg/s']],
  mag_unit: [['', 'auto'], ['uT', 'µT'], ['nT', 'nT'], ['mG', 'mG'], ['G', 'G']],
};
const UNIT_OF_GROUP = ['time_unit', 'acc_unit', 'gyr_unit', 'mag_unit'];

function hideColumns() {
  $('columns').hidden = true;
  state.columns = null;
}

/**
 * Show the column chooser for `file` (what `inspectCsv` says of it, pre-filled with what the
 * header detection found); false when the generic reader cannot open it (then the import's
 * error is the one to show).
 */
function offerColumns(file, refs) {
  let layout;
  try {
    layout = lib.inspectCsv(file);
  } catch {
    return false;
  }
  // Fewer than seven columns cannot hold a recording, whatever their names (the import's
  // error says so): a chooser there would only lead to a second error.
  if (layout.columns.length < 7) return false;
  state.columns = { file, refs };
  $('columns-file').textContent = file.name;
  $('columns-info').textContent = `The columns of ${file.name} were not recognised: choose them below.`;
  $('columns-msg').textContent = '';
  const grid = $('columns-grid');
  grid.replaceChildren();
  const d = layout.detected;
  // Each dropdown's accessible name is its group's and its own ("accelerometer x", "gyroscope
  // unit"), not the bare "x" or "unit" shown beside it.
  ROLES.forEach(([group, roles], gi) => {
    const gid = `col-group-${gi}`;
    grid.append(el('div', { className: 'group', id: gid, textContent: group }));
    const pick = (sel, label) => {
      const lid = `${sel.id}-label`;
      sel.setAttribute('aria-labelledby', `${gid} ${lid}`);
      grid.append(el('label', { htmlFor: sel.id }, el('span', { id: lid, textContent: label }), ' ', sel));
    };
    for (const [role, label] of roles) {
      const sel = el('select', { id: `col-${role}` }, el('option', { value: '', textContent: '—' }));
      layout.columns.forEach((c, i) => sel.append(el('option', { value: String(i), textContent: `${i + 1}: ${c}` })));
      if (typeof d[role] === 'number') sel.value = String(d[role]);
      pick(sel, label);
    }
    const key = UNIT_OF_GROUP[gi];
    const us = el('select', { id: `col-${key}` }, ...UNITS[key].map(([v, t]) => el('option', { value: v, textContent: t })));
    if (d[key] && UNITS[key].some(([v]) => v === d[key])) us.value = d[key];
    pick(us, 'unit');
  });
  const table = $('columns-preview');
  table.replaceChildren(
    el('thead', {}, el('tr', {}, ...layout.columns.map((c, i) => el('th', { textContent: `${i + 1}: ${c}` })))),
    el('tbody', {}, ...layout.preview.map((r) => el('tr', {}, ...r.map((v) => el('td', { textContent: v }))))),
  );
  grid.onchange = () => {
    $('columns-msg').textContent = '';
  };
  $('columns').hidden = false;
  $('columns').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
  return true;
}

/** Roles in words, an axis list folded: ['t', 'acc_x', 'acc_y'] → "the time, the accelerometer's x and y". */
function humanColumns(roles) {
  const names = { t: 'the time', acc: "the accelerometer's", gyr: "the gyroscope's", mag: "the magnetometer's" };
  const parts = [];
  for (const s of ['t', 'acc', 'gyr', 'mag']) {
    const axes = roles.filter((r) => r.startsWith(`${s}_`)).map((r) => r.slice(4));
    if (s === 't' && roles.includes('t')) parts.push(names.t);
    else if (axes.length) parts.push(`${names[s]} ${axes.length === 3 ? 'x, y and z' : axes.join(' and ')}`);
  }
  return parts.length > 1 ? `${parts.slice(0, -1).join(', ')} and ${parts[parts.length - 1]}` : parts[0];
}

/** Import the chooser's file with the columns and units picked. */
function importWithColumns() {
  const c = state.columns;
  if (!c) return;
  const mapping = {};
  for (const [, roles] of ROLES) for (const [role] of roles) {
    const v = $(`col-${role}`).value;
    if (v !== '') mapping[role] = Number(v);
  }
  for (const key of UNIT_OF_GROUP) {
    const v = $(`col-${key}`).value;
    if (v !== '') mapping[key] = v;
  }
  const missing = ['t', 'acc_x', 'acc_y', 'acc_z', 'gyr_x', 'gyr_y', 'gyr_z'].filter((r) => mapping[r] === undefined);
  if (missing.length) {
    $('columns-msg').textContent = `Choose a column for ${humanColumns(missing)}.`;
    $(`col-${missing[0]}`).focus();
    return;
  }
  // one column for two quantities (the library refuses it too; here in the chooser's words)
  const picked = Object.entries(mapping).filter(([k]) => !k.endsWith('_unit'));
  for (const [role, col] of picked) {
    const same = picked.filter(([, c]) => c === col).map(([r]) => r);
    if (same.length > 1) {
      $('columns-msg').textContent = `${humanColumns(same).replace(/^./, (x) => x.toUpperCase())} are ${same.length === 2 ? 'both' : 'all'} column ${col + 1}: choose a column of its own for each.`;
      $(`col-${role}`).focus();
      return;
    }
  }
  let imp;
  try {
    imp = lib.importFiles([c.file], { format: 'generic_csv', mapping });
  } catch (e) {
    $('columns-msg').textContent = `${e.code}: ${e.message}`;
    return;
  }
  hideColumns();
  // (the library says the format was "requested": the user chose the columns)
  imp.report = imp.report.map((r) => r.replace(/^Format (\S+) \(as requested\)\.$/, 'Format $1, with the columns you chose.'));
  return calibrateImported(imp, [c.file], c.refs);
}

// ------------------------------------------------------------------ live recording

function recMsg(text, bad = false) {
  $('rec-msg').textContent = text;
  $('rec-msg').classList.toggle('bad', bad);
}

function noSensors(e) {
  if (e && e.code === 'NO_SENSORS') {
    recMsg('No motion sensors are available to this page (desktop computers usually have none). Open the page on a phone, or use the sample or a file.', true);
  } else if (e && e.code === 'PERMISSION_DENIED') {
    recMsg('Permission to use the motion sensors was refused. Allow “Motion & orientation” for this site and try again.', true);
  } else {
    recMsg(`${(e && e.code) || 'ERROR'}: ${(e && e.message) || e}`, true);
  }
}

/** Real sensor readings have arrived (tens a second; not a desktop's one empty devicemotion event). */
function realReadings(c) {
  return c.acc >= 10 || c.gyr >= 10;
}

/** Nothing was recorded: the card as before (no counts, no time), only its message stays. */
function recIdle() {
  $('rec-timer').textContent = '0:00.0';
  $('rec-counts').textContent = '';
  $('src-record').classList.remove('active');
}

function stopRecorder() {
  const rec = state.recorder;
  state.recorder = null;
  clearInterval(state.recTimer);
  const btn = $('btn-record');
  btn.textContent = 'Start recording';
  btn.classList.remove('recording');
  return rec.stop();
}

async function toggleRecording() {
  const btn = $('btn-record');
  if (!state.recorder) {
    btn.disabled = true;
    hideColumns(); // a new input: the previous file's chooser no longer applies
    recMsg('Waiting for the sensors…');
    $('rec-timer').textContent = '0:00.0';
    $('rec-counts').textContent = '';
    markSource('record');
    try {
      state.recorder = await lib.recordSensors({ frequency: 100 });
    } catch (e) {
      btn.disabled = false;
      state.recorder = null;
      recIdle();
      noSensors(e);
      return;
    }
    btn.disabled = false;
    btn.textContent = 'Stop';
    btn.classList.add('recording');
    const src = state.recorder.source === 'generic-sensor' ? 'the Generic Sensor API' : 'DeviceMotion events';
    // Nothing is recorded until real readings arrive: the page says it waits, not that it records.
    recMsg(`Waiting for the motion sensors (${src})…`);
    const recorder = state.recorder;
    const t0 = performance.now();
    let live = false;
    state.recTimer = setInterval(() => {
      if (state.recorder !== recorder) return;
      // The recorder's own counts (polled: its update callback is per reading), once real
      // readings arrive (not the one empty event of a device without sensors, see below).
      const c = recorder.counts;
      if (!live && realReadings(c)) {
        live = true;
        btn.textContent = 'Stop and calibrate';
        recMsg(`Recording from the motion sensors (${src})…`);
      }
      if (live) {
        const s = recorder.elapsedMs / 1000;
        $('rec-timer').textContent = `${Math.floor(s / 60)}:${(s % 60).toFixed(1).padStart(4, '0')}`;
      }
      $('rec-counts').textContent = live ? `samples: accelerometer ${c.acc} · gyroscope ${c.gyr} · magnetometer ${c.mag || '—'}` : '';
      // A desktop browser without sensors may still fire one empty devicemotion event, which
      // starts the recorder: real sensors deliver tens of readings per second.
      if (performance.now() - t0 > 2500 && c.acc < 10) {
        stopRecorder();
        recIdle();
        noSensors({ code: 'NO_SENSORS' });
      }
    }, 100);
    return;
  }
  // Stopped before any real reading: nothing was recorded (no error, nothing to save).
  if (!realReadings(state.recorder.counts)) {
    stopRecorder();
    recIdle();
    recMsg('Stopped before the motion sensors delivered any reading: nothing was recorded.');
    return;
  }
  const cap = stopRecorder();
  const stamp = new Date().toISOString().slice(0, 19).replace(/[:T]/g, '-');
  let recording;
  try {
    recording = lib.Recording.fromCapture(cap);
  } catch (e) {
    // Not a valid recording (e.g. its timestamps), but still the user's only copy: the raw
    // capture stays savable, as JSON the importer reads.
    state.recorded = { stem: `recording_${stamp}`, capture: cap };
    $('btn-rec-save').textContent = 'Save the capture (JSON)';
    $('btn-rec-save').hidden = false;
    recMsg(`The capture is not a valid recording (${e.code}); save it to keep it.`, true);
    showError(e, 'the recording of this device');
    return;
  }
  recMsg(`Recorded ${fmtDuration(recording.duration)}, ${recording.length} samples${recording.hasMag ? '' : ' (no magnetometer)'}.`);
  const report = [...cap.warnings]; // the recording's own warnings are listed with the calibration's
  // The user's motion exists nowhere else: keep it savable, whether the calibration succeeds,
  // fails or is cancelled.
  state.recorded = { stem: `recording_${stamp}`, recording };
  $('btn-rec-save').textContent = 'Save the recording (CSV)';
  $('btn-rec-save').hidden = false;
  return calibrateSource({ kind: 'record', name: `this device (${cap.source}, ${fmtDuration(recording.duration)})`, stem: `recording_${stamp}`, recording, report });
}

/**
 * A capture as the JSON importer's per-sensor streams (`{time_unit, acc: {t, x, y, z}, …}`):
 * what is saved when the capture could not be made into a recording.
 */
function captureJson(cap) {
  const axes = (t, v, order = [0, 1, 2]) => ({
    t: Array.from(t),
    x: Array.from({ length: t.length }, (_, k) => v[3 * k + order[0]]),
    y: Array.from({ length: t.length }, (_, k) => v[3 * k + order[1]]),
    z: Array.from({ length: t.length }, (_, k) => v[3 * k + order[2]]),
  });
  if (cap.source === 'devicemotion') {
    const d = cap.deviceMotion;
    // rotationRate is [alpha (about z), beta (about x), gamma (about y)] in deg/s
    const out = { time_unit: 'ms', gyr_unit: 'dps', acc: axes(d.timeStamp, d.acc), gyr: axes(d.timeStamp, d.rotationRate, [1, 2, 0]) };
    if (d.mag) out.mag = axes(d.mag.t, d.mag.values);
    return out;
  }
  const st = cap.streams;
  const out = { time_unit: st.timeUnit ?? 's', acc: axes(st.acc.t, st.acc.values), gyr: axes(st.gyr.t, st.gyr.values) };
  if (st.mag) out.mag = axes(st.mag.t, st.mag.values);
  return out;
}

// ------------------------------------------------------------------ results

/**
 * The reference's rows (decimated to MAX_REF_POINTS): times `t` (s; null without a t_s column),
 * positions `pos` (m, 3 per row) and orientations `q` ([w, x, y, z] per row, NaN where the
 * reference has none); null without position columns or with fewer than two rows.
 */
function parseReference(csv) {
  const lines = csv.split(/\r?\n/).filter((l) => l.trim() !== '');
  const header = (lines[0] || '').replace(/^\uFEFF/, '').split(',').map((h) => h.trim());
  const ix = ['pos_x_m', 'pos_y_m', 'pos_z_m'].map((c) => header.indexOf(c));
  if (ix.some((i) => i < 0)) return null;
  const it = header.indexOf('t_s');
  const iq = ['qw', 'qx', 'qy', 'qz'].map((c) => header.indexOf(c));
  const t = [];
  const pos = [];
  const q = [];
  const step = Math.max(1, Math.ceil((lines.length - 1) / MAX_REF_POINTS));
  for (let k = 1; k < lines.length; k += step) {
    const f = lines[k].split(',');
    const v = ix.map((i) => Number(f[i]));
    if (!v.every(Number.isFinite)) continue;
    pos.push(...v);
    t.push(it >= 0 ? Number(f[it]) : NaN);
    q.push(...iq.map((i) => (i >= 0 ? Number(f[i]) : NaN)));
  }
  if (pos.length < 6) return null;
  return { t: t.every(Number.isFinite) ? Float64Array.from(t) : null, pos: Float64Array.from(pos), q: Float64Array.from(q) };
}

/** The row of `ref` nearest to time `time` (the first row without times). */
function refRowAt(ref, time) {
  if (!ref.t) return 0;
  let lo = 0;
  let hi = ref.t.length - 1;
  while (hi - lo > 1) {
    const m = (lo + hi) >> 1;
    if (ref.t[m] <= time) lo = m;
    else hi = m;
  }
  return Math.abs(ref.t[hi] - time) < Math.abs(ref.t[lo] - time) ? hi : lo;
}

/** Rotation matrix (row-major 3×3) of the Hamilton quaternion [w, x, y, z]. */
function rotOf(w, x, y, z) {
  const n = Math.hypot(w, x, y, z) || 1;
  [w, x, y, z] = [w / n, x / n, y / n, z / n];
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ];
}

/**
 * The turn about the vertical (rad) that takes the reference's orientation at its row `k` to the
 * trajectory's at its sample `i`: R_path · R_refᵀ, read as a rotation about z. null when the
 * reference has no valid orientation near there.
 */
function startYaw(tr, i, ref, k) {
  for (let j = k; j < Math.min(ref.q.length / 4, k + 50); j++) {
    const r = ref.q.subarray(4 * j, 4 * j + 4);
    if (!Array.from(r).every(Number.isFinite)) continue;
    const A = rotOf(tr.q[4 * i], tr.q[4 * i + 1], tr.q[4 * i + 2], tr.q[4 * i + 3]);
    const B = rotOf(r[0], r[1], r[2], r[3]);
    // D = A Bᵀ: D[r][c] = Σ A[r][m] B[c][m]
    const d = (a, b) => A[a][0] * B[b][0] + A[a][1] * B[b][1] + A[a][2] * B[b][2];
    return Math.atan2(d(1, 0) - d(0, 1), d(0, 0) + d(1, 1));
  }
  return null;
}

/**
 * The magnetometer weight where the field is homogeneous: Tukey's weight (1 − u²/c²)² of a
 * 3-D residual that is noise alone (u² ~ χ²₃, so E w = 1 − 6/c² + 15/c⁴: 0.76 at the default
 * c = 4.685); 1 without robust weights. A weight at this level is not a partly disturbed field.
 * (Tukey's cut at u = c is left out: exact to 10⁻⁴ at the default, off below c ≈ 3, which this
 * page never sets.)
 */
function homogeneousWeight(opts) {
  const o = lib.validateOptions(opts);
  if (!o.robust) return 1;
  const c2 = o.tukey_c * o.tukey_c;
  return 1 - 6 / c2 + 15 / (c2 * c2);
}

/** Decimated path, colour parameters, rest markers and loop closures for the two views. */
function preparePath(result, opts, refPos) {
  const tr = result.trajectory;
  const N = tr.t.length;
  const stride = Math.max(1, Math.ceil(N / MAX_PATH_POINTS));
  // The path's magnetic colour: the weight's mean over ±⅛ s (at least the decimation's step:
  // one sample's weight swings with its noise) against the homogeneous level, so that a
  // homogeneous field is drawn as one (teal) and only a disturbance dips.
  const level = homogeneousWeight(opts);
  const rate = N > 1 ? (N - 1) / (tr.t[N - 1] - tr.t[0] || 1) : 1;
  const half = Math.max(Math.ceil(stride / 2), Math.round(rate / 8));
  const cum = new Float64Array(N + 1);
  for (let i = 0; i < N; i++) cum[i + 1] = cum[i] + tr.magWeight[i];
  const meanWeight = (i) => {
    const a = Math.max(0, i - half);
    const b = Math.min(N, i + half + 1);
    return (cum[b] - cum[a]) / (b - a);
  };
  const n = Math.ceil(N / stride);
  const p = new Float64Array(3 * n);
  const uTime = new Float32Array(n);
  const uMag = new Float32Array(n);
  const t0 = tr.t[0];
  const T = tr.t[N - 1] - t0 || 1;
  const box = { min: [Infinity, Infinity, Infinity], max: [-Infinity, -Infinity, -Infinity] };
  for (let k = 0; k < n; k++) {
    const i = Math.min(N - 1, k * stride);
    for (let a = 0; a < 3; a++) {
      const v = tr.p[3 * i + a];
      p[3 * k + a] = v;
      if (v < box.min[a]) box.min[a] = v;
      if (v > box.max[a]) box.max[a] = v;
    }
    uTime[k] = (tr.t[i] - t0) / T;
    uMag[k] = Math.min(1, meanWeight(i) / level);
  }
  const meanPos = (s) => {
    const q = [0, 0, 0];
    const a = Math.max(0, s.start);
    const b = Math.min(N, s.end);
    for (let i = a; i < b; i++) for (let j = 0; j < 3; j++) q[j] += tr.p[3 * i + j];
    return q.map((v) => v / Math.max(1, b - a));
  };
  const rest = result.restPeriods.map(meanPos);
  // The only loop closure this page declares is "returns to start": first rest ↔ last rest.
  const loops = opts.returns_to_start && (result.summary.factor_counts.cupt ?? 0) > 0 && rest.length >= 2 ? [[rest[0], rest[rest.length - 1]]] : [];
  // The reference, shifted so that at the trajectory's first time it is where the trajectory
  // starts (its origin is arbitrary). Its frame is ENU: against a heading that is not referred
  // to north (relative: no magnetometer heading; local: a local field) it is also turned about the
  // vertical to the trajectory's heading there, and the legend says so.
  let ref = null;
  let turned = null;
  let stats = null;
  if (refPos) {
    const P = refPos.pos;
    const m = P.length / 3;
    const k0 = refRowAt(refPos, tr.t[0]);
    const yaw = tr.heading === 'absolute' ? null : startYaw(tr, 0, refPos, k0);
    turned = yaw === null ? null : (yaw * 180) / Math.PI;
    const [c, s] = yaw === null ? [1, 0] : [Math.cos(yaw), Math.sin(yaw)];
    ref = new Float64Array(P.length);
    for (let j = 0; j < m; j++) {
      const dx = P[3 * j] - P[3 * k0];
      const dy = P[3 * j + 1] - P[3 * k0 + 1];
      const dz = P[3 * j + 2] - P[3 * k0 + 2];
      const v = [tr.p[0] + c * dx - s * dy, tr.p[1] + s * dx + c * dy, tr.p[2] + dz];
      for (let a = 0; a < 3; a++) {
        ref[3 * j + a] = v[a];
        // the 3-D view frames both
        if (v[a] < box.min[a]) box.min[a] = v[a];
        if (v[a] > box.max[a]) box.max[a] = v[a];
      }
    }
    // What the reference says the device did, and how far the path is from it: the reference's
    // greatest distance from its start (over the recording's time), the path's, and the path's
    // error at its end and at worst (against the reference row nearest in time).
    const kEnd = refRowAt(refPos, tr.t[N - 1]);
    const [ka, kb] = refPos.t ? [Math.min(k0, kEnd), Math.max(k0, kEnd)] : [0, m - 1];
    const dist = (a, i, b, j) => Math.hypot(a[3 * i] - b[3 * j], a[3 * i + 1] - b[3 * j + 1], a[3 * i + 2] - b[3 * j + 2]);
    let refReach = 0;
    for (let j = ka; j <= kb; j++) refReach = Math.max(refReach, dist(ref, j, ref, k0));
    let pathReach = 0;
    let worst = 0;
    for (let i = 0; i < N; i += stride) {
      pathReach = Math.max(pathReach, dist(tr.p, i, tr.p, 0));
      if (refPos.t) worst = Math.max(worst, dist(tr.p, i, ref, refRowAt(refPos, tr.t[i])));
    }
    pathReach = Math.max(pathReach, dist(tr.p, N - 1, tr.p, 0));
    stats = { refReach, pathReach, endError: dist(tr.p, N - 1, ref, kEnd), worst: refPos.t ? Math.max(worst, dist(tr.p, N - 1, ref, kEnd)) : null };
  }
  // north is checked only against a declared earth field: otherwise the axes' words say so
  const checked = tr.headingReference?.is_earth_field === true;
  return { n, p, uTime, uMag, box, rest, loops, ref, turned, stats, heading: tr.heading, checked };
}

function renderLegend(mode, path) {
  const L = $('legend');
  L.replaceChildren();
  const item = (...kids) => L.append(el('span', {}, ...kids));
  if (mode === 'time') item('start', el('span', { className: 'ramp time' }), 'end');
  else item('disturbed', el('span', { className: 'ramp mag' }), 'homogeneous field');
  item(el('span', { className: 'sw start' }), 'start');
  item(el('span', { className: 'sw end' }), 'end');
  if (path.rest.length) item(el('span', { className: 'sw rest' }), `rest periods (${path.rest.length})`);
  if (path.loops.length) item(el('span', { className: 'dash loop' }), 'loop closure');
  const dark = matchMedia('(prefers-color-scheme: dark)').matches; // (the top view's reference is white on dark)
  if (path.ref) {
    const turn = path.turned === null || path.turned === undefined ? '' : `; turned ${Math.abs(path.turned).toFixed(0)}° ${path.turned >= 0 ? 'anticlockwise' : 'clockwise'} to the path's start heading, which is ${path.heading === 'relative' ? 'relative (no magnetometer heading)' : 'a local field\'s, not north'}`;
    item(el('span', { className: 'dash ref' }), `reference (drawn on top: white in 3-D, ${dark ? 'white' : 'black'} from above${turn})`);
  }
}

/** The axes' words by what the heading is referred to (north only when it is absolute). */
const AXIS_WORDS = {
  absolute: ['x east, y north (magnetic)', 'east–north–up (magnetic north)'],
  // absolute, but no earth field was declared to check the field against
  unchecked: ['x east, y north (magnetic, unchecked)', "east–north–up (magnetic north, if the field the heading was taken from is the earth's: see the summary)"],
  local: ['x, y level; heading from a local field, not north', 'level x, y and up; the heading is a local field\'s, not north'],
  relative: ['x, y level; heading 0 at the start, not north', 'level x, y and up; the heading is 0 at the start (no magnetometer heading), not north'],
};

function renderHeadingLabels(path) {
  const w = path.heading === 'absolute' && !path.checked ? AXIS_WORDS.unchecked : (AXIS_WORDS[path.heading] ?? AXIS_WORDS.absolute);
  $('view3d-caption').textContent = `Positions in metres, ${w[1]}.`;
  topView.axisWords = w[0];
  topView.draw();
}

// [key, label, unit, what it is (REF: "the reference" or, for the sample, "the simulation's
// truth"), whether the legend under the table defines it (the terms that are not self-evident)]
const METRIC_ROWS = [
  ['acc_rmse_mps2', 'accelerometer RMSE', 'm/s²', 'the accelerometer against the true specific force, over all samples (simulations only)'],
  ['gyr_rmse_dps', 'gyroscope RMSE', '°/s', 'the gyroscope against the true angular rate, over all samples (simulations only)'],
  ['orientation_rmse_deg', 'orientation RMSE', '°', 'the gyroscope alone integrated over the whole recording (strapdown), against the orientation of REF'],
  ['velocity_10s_mps', 'velocity error after 10 s', 'm/s', 'free strapdown (gyroscope and accelerometer, no constraint) for 10 s from the state of REF, RMS over the 10-s windows'],
  ['position_10s_m', 'position error after 10 s', 'm', 'free strapdown for 10 s from the state of REF, RMS over the 10-s windows'],
  ['integrated_acc_10s_mps', 'integrated-acc velocity error 10 s', 'm/s', "the accelerometer integrated for 10 s with the orientation of REF (as with a perfect gyroscope): the accelerometer's share of the velocity error", true],
  ['integrated_acc_position_10s_m', 'integrated-acc position error 10 s', 'm', "the accelerometer integrated for 10 s with the orientation of REF: the accelerometer's share of the position error", true],
  ['integrated_acc_position_10s_best_bias_m', '… with the best constant bias (oracle)', 'm', 'the same after removing the one constant accelerometer bias that fits REF best (an oracle: it needs REF): the floor for any calibration whose accelerometer error is a constant bias', true],
  // the navigation's own orientation (smoother with levelling and magnetic heading): only the
  // calibrated column has one
  ['fused_total_deg', 'navigation orientation RMSE', '°', "the orientation of this page's navigation (the smoother with levelling and the magnetic heading) against REF, as BROAD scores orientation filters; only the calibrated signals have one. It can be larger than the orientation RMSE above: that gyro-only integration is started from REF's own orientation, while the navigation finds its heading itself, from the magnetometer", true],
];

/** The before/after figures of `result` against the reference of `src` (throws what `evaluate` throws). */
function scoreReference(src, result) {
  const ev = { name: 'reference', truth: src.reference.truth };
  const raw = lib.evaluate(src.recording, src.reference.csv, ev);
  const trivial = lib.evaluate(lib.trivialBaseline(src.recording), src.reference.csv, ev);
  const cal = lib.evaluate(result.corrected, src.reference.csv, { ...ev, trajectory: result.trajectory });
  return { raw, trivial, cal };
}

// A change is "worse" (red, and listed in words) only when it is material: more than this share.
// With a few dozen 10-s windows, differences of a few per cent are within the windows' spread
// (the library reports no per-window spread yet to test against).
const MATERIAL = 0.05;

// The metric rows the accelerometer's bias across gravity (ONE_POSE) drives.
const ACC_ROWS = new Set(['acc_rmse_mps2', 'velocity_10s_mps', 'position_10s_m', 'integrated_acc_10s_mps', 'integrated_acc_position_10s_m']);

function renderMetrics(src, result, scores) {
  const card = $('metrics-card');
  if (!src.reference) {
    card.hidden = true;
    return null;
  }
  const { raw, trivial, cal } = scores ?? scoreReference(src, result);
  const t = $('metrics');
  t.replaceChildren();
  const heads = ['raw', 'trivial', 'calibrated', 'vs raw', 'vs trivial'];
  t.append(el('thead', {}, el('tr', {}, el('th', { textContent: 'metric' }), ...heads.map((h) => el('th', { className: 'num', textContent: h })))));
  // calibrated against `base` in whole per cent: "−x %" is lower (better), "+x %" higher
  // (worse), "0 %" (neither colour) a change that rounds to nothing
  const change = (base, c) => (base && c !== null ? Math.round((100 * (c - base)) / base) : null);
  // material: beyond ±5 % (coloured); within it the figure is shown, muted, as noise
  const material = (d) => d !== null && Math.abs(d) > 100 * MATERIAL;
  const vs = (base, c) => {
    const d = change(base, c);
    const cls = d === null || d === 0 ? '' : !material(d) ? 'slight' : d < 0 ? 'better' : 'worse';
    const title = d !== null && d !== 0 && !material(d) ? `within ±${100 * MATERIAL} %: not a material difference` : '';
    return el('td', { className: `num ${cls}`, title, textContent: d === null ? '—' : d === 0 ? '0 %' : `${d < 0 ? '−' : '+'}${Math.abs(d)} %` });
  };
  const worse = { raw: [], trivial: [] };
  const worseKeys = new Set();
  const body = el('tbody');
  const refWord = src.reference.truth ? "the simulation's truth" : 'the reference';
  const legend = [];
  for (const [k, label, unit, what, defined] of METRIC_ROWS) {
    const r = raw[k] ?? null;
    const b = trivial[k] ?? null;
    const c = cal[k] ?? null;
    if (r === null && c === null) continue;
    // (as the table's red cells: only a material change is a loss)
    if (material(change(r, c)) && change(r, c) > 0) worse.raw.push(label), worseKeys.add(k);
    if (material(change(b, c)) && change(b, c) > 0) worse.trivial.push(label), worseKeys.add(k);
    const best = Math.min(...[r, b, c].filter((v) => v !== null));
    const cell = (v) => el('td', { className: `num${v !== null && v === best ? ' better' : ''}`, textContent: fmt(v) });
    const meaning = what.replace(/REF/g, refWord);
    if (defined) legend.push(el('li', {}, el('strong', { textContent: label.replace(/^… /, '') }), `: ${meaning}.`));
    body.append(el('tr', {}, el('td', { title: `${label}: ${meaning}` }, `${label} `, el('span', { className: 'muted', textContent: `(${unit})` })), cell(r), cell(b), cell(c), vs(r, c), vs(b, c)));
  }
  body.append(el('tr', { className: 'dim' }, el('td', { textContent: '10-s windows scored' }), el('td', { className: 'num', textContent: String(raw.windows) }), el('td', { className: 'num', textContent: String(trivial.windows) }), el('td', { className: 'num', textContent: String(cal.windows) }), el('td'), el('td')));
  t.append(body);
  // Losing to the raw data or to the trivial baseline is said in words, not only in red.
  const notes = [];
  if (worse.raw.length) notes.push(`worse than raw on: ${worse.raw.join(', ')}`);
  if (worse.trivial.length) notes.push(`worse than the trivial baseline on: ${worse.trivial.join(', ')}`);
  const w = $('metrics-worse');
  w.replaceChildren();
  if (notes.length) {
    w.append(`The calibrated figures are ${notes.join('; ')}.`);
    // the likely cause, when the page knows it: one rest pose leaves the accelerometer's bias
    // across gravity open, which is what the accelerometer rows measure
    const onePose = result.summary.warnings.some((x) => x.code === 'ONE_POSE');
    // The oracle row has the best constant bias removed: when it is worse too, a bias is not
    // the whole story (the accelerometer's scale factors or axes were fitted worse than the
    // raw ones for this motion), and the one-pose advice alone would mislead.
    const notBias = worseKeys.has('integrated_acc_position_10s_best_bias_m');
    if (notBias && [...worseKeys].some((k) => ACC_ROWS.has(k))) {
      w.append(
        " Not only a bias: with the best constant bias removed (the oracle row) the calibrated accelerometer is still worse, so its fitted scale factors or axes do worse than the raw ones on this recording's motion — their σ are in the table of the 42 parameters (a σ near the prior σ: the motion did not determine them).",
      );
    } else if (onePose && [...worseKeys].some((k) => ACC_ROWS.has(k))) {
      const a = el('a', { href: '#res-tip', textContent: 'the advice above (one rest pose)' });
      a.addEventListener('click', (e) => {
        e.preventDefault();
        $('res-tip').scrollIntoView({ block: 'center', behavior: 'smooth' });
        $('res-tip').focus({ preventScroll: true });
      });
      w.append(' Likely cause: ', a, " — the accelerometer's bias across gravity could not be calibrated from this recording.");
    }
  }
  w.hidden = notes.length === 0;
  // a reference that does not span the recording's time may be another recording's: that puts
  // every figure in doubt, so it is said first, on its own
  $('metrics-refnote').textContent = cal.reference_note ? `This reference may belong to another recording: ${cal.reference_note}.` : '';
  $('metrics-refnote').hidden = !cal.reference_note;
  $('metrics-ref').textContent = `(${src.reference.label}; trivial = rest gyro mean removed, accelerometer scaled to g)`;
  $('metrics-legend').replaceChildren(...legend);
  $('metrics-how').textContent = `Orientation: gyro-only strapdown vs ${refWord}. Velocity and position: free strapdown over 10-s windows. Lower is better. A change is coloured (green better, red worse) only beyond ±${100 * MATERIAL} %; smaller ones (grey) are within the noise of ${cal.windows} windows.`;
  card.hidden = false;
  return cal;
}

/** What the drawn trajectory is worth: an IMU alone drifts between rests; with a reference, by how much. */
function renderCaveat(cal, path) {
  const p10 = cal?.position_10s_m;
  $('traj-caveat').textContent =
    'Positions from an IMU alone drift between rests (a rest stops the velocity, not the position; only a declared loop closure ties a position): read the path as a sketch, not a survey.' +
    (Number.isFinite(p10) ? ` Against the reference, the calibrated position is off by ${fmt(p10)} m after 10 s of free integration (before/after table).` : '');
  // Beside the drawing, in words: how far the reference says the device went, and how far the
  // drawn path is from it (a path of metres for a device that moved centimetres is drift).
  const st = path?.stats;
  const note = $('traj-ref');
  note.hidden = !st;
  note.classList.remove('drift');
  if (!st) return;
  const m = (v) => `${fmt(v, v < 10 ? 2 : 3)} m`;
  let text = `The reference: the device was never more than ${m(st.refReach)} from where it started. The drawn path reaches ${m(st.pathReach)} from its start and ends ${m(st.endError)} from the reference's end point${st.worst !== null ? ` (at worst ${m(st.worst)} from it)` : ''}.`;
  if (st.endError > Math.max(0.5, 2 * st.refReach) || st.pathReach > Math.max(1, 3 * st.refReach)) {
    text += ` Most of the drawn motion is integration drift, not movement of the device.`;
    note.classList.add('drift');
  } else if (st.endError > Math.max(0.5, st.refReach)) {
    // the shape may hold, but the drift by the end exceeds everything the device did
    text += ` By its end the path is off by more than the device ever went from its start: where it ends means little.`;
    note.classList.add('drift');
  }
  note.textContent = text;
}

const hiddenFromAT = (e) => (e.setAttribute('aria-hidden', 'true'), e);
const obsWords = (p) => (p.estimated ? (p.observable ? 'observable' : 'not observable: near its prior') : 'held at its prior');

const prettyUnit = (u) => u.replace(/\^2/g, '²').replace(/^uT$/, 'µT');

/** The 42 parameters; with a known truth (the sample) also the true value and the error in σ. */
function renderParams(result, truth) {
  const t = $('params');
  t.replaceChildren();
  const tv = truth ? new Map(truth.parameters.map((p) => [p.name, p.value])) : null;
  const heads = ['parameter', 'value', '1σ', 'prior σ', ...(tv ? ['true', '|err|/σ'] : []), 'unit', 'obs.'];
  // (the headers are set in capitals, which would turn σ into Σ, a sum: σ keeps its case)
  const head = (h) => h.split(/(σ)/).filter(Boolean).map((x) => (x === 'σ' ? el('span', { className: 'lc', textContent: x }) : x));
  t.append(el('thead', {}, el('tr', {}, ...heads.map((h, i) => el('th', { className: i > 0 && i < heads.length - 2 ? 'num' : '' }, ...head(h))))));
  const body = el('tbody');
  let block = null;
  for (const p of result.parameters) {
    if (p.block !== block) {
      block = p.block;
      const meaning = state.info.get(p.name)?.meaning ?? '';
      body.append(el('tr', { className: 'block' }, el('td', { colSpan: heads.length }, el('code', { textContent: block }), ' ', el('span', { className: 'muted', textContent: meaning }))));
    }
    const cells = [
      el('td', {}, el('code', { textContent: p.name })),
      el('td', { className: 'num', textContent: fmt(p.value) }),
      el('td', { className: 'num', textContent: fmt(p.sigma, 2) }),
      el('td', { className: 'num', textContent: fmt(p.prior_sigma, 2) }),
    ];
    if (tv) {
      const v = tv.get(p.name);
      const z = v === undefined || !(p.sigma > 0) ? null : Math.abs(p.value - v) / p.sigma;
      // green only where the data determined the parameter: elsewhere its σ is about the
      // prior's, and a small |err|/σ says only that the truth was drawn within the prior
      const good = z !== null && z <= 2 && p.observable;
      cells.push(
        el('td', { className: 'num', textContent: fmt(v) }),
        el('td', { className: `num ${z === null ? '' : good ? 'better' : z > 3 ? 'worse' : ''}`, title: z !== null && !p.observable ? `${obsWords(p)}: σ is about the prior's` : '', textContent: z === null ? '—' : z.toFixed(1) }),
      );
    }
    cells.push(
      el('td', { textContent: prettyUnit(p.unit) }),
      el(
        'td',
        {},
        // (the glyph is for the eye; a screen reader reads the words)
        hiddenFromAT(el('span', { className: `obs ${p.observable ? 'yes' : 'no'}`, textContent: p.observable ? '●' : '○', title: obsWords(p) })),
        el('span', { className: 'sr-only', textContent: obsWords(p) }),
      ),
    );
    body.append(el('tr', { className: `param${p.estimated ? '' : ' dim'}` }, ...cells));
  }
  t.append(body);
}

function renderSummary(result, ms, opts) {
  const s = result.summary;
  const c = result.calibration;
  const dl = $('summary');
  dl.replaceChildren();
  const row = (k, v) => dl.append(el('dt', { textContent: k }), el('dd', { textContent: v }));
  row('termination', s.termination);
  row('iterations', `${s.iterations} (${s.passes} passes over the data, ${s.gradient_only_passes} of them gradient only)`);
  // (a cost of 10⁵–10¹² in digits, as the one after it: "106,200 → 8366", not "1.062e+5 → 8366")
  const cost = (v) => (Math.abs(v) >= 1e5 && Math.abs(v) < 1e12 ? Number(v.toPrecision(4)).toLocaleString('en') : fmt(v, 4));
  row('cost', `${cost(s.initial_cost)} → ${cost(s.final_cost)}`);
  row('solver time', `${(s.time_ms / 1000).toFixed(2)} s (total in the worker ${(ms / 1000).toFixed(2)} s)`);
  row('samples', s.solver_samples === s.samples ? String(s.samples) : `${s.samples} (${s.solver_samples} in the adjustment)`);
  row('rest periods', String(s.rest_periods));
  // (the spans include the first GLRT test's, before the full adjustment, and stuck or spiked
  // stretches; the rounds count the re-adjustments after it)
  row('disturbed spans', `${s.disturbed_spans} (the magnetometer left out there: a disturbance the GLRT test found, or stuck or spiked; ${s.glrt_rounds} re-adjustment round${s.glrt_rounds === 1 ? '' : 's'} after the GLRT)`);
  if (s.orientation_drift_deg != null) row('orientation drift', `±${fmt(s.orientation_drift_deg, 2)}° (1σ, the most over a stretch between rests, before levelling and the magnetic heading correct it)`);
  row('constraints', Object.entries(s.factor_counts).map(([k, v]) => `${k} ${v}`).join(', '));
  // the constraints' names in words (those of this run only), under their counts
  const words = Object.keys(s.factor_counts).filter((k) => FACTOR_WORDS[k]).map((k) => `${k}: ${FACTOR_WORDS[k]}`);
  if (words.length) dl.lastElementChild.append(el('span', { className: 'muted small factor-words', textContent: words.join('; ') }));
  // (a non-breaking space keeps "0.0 %" on one line on a phone)
  row('down-weighted', Object.entries(s.downweighted_fraction).map(([k, v]) => `${k} ${(100 * v).toFixed(1)}\u00a0%`).join(', '));
  row('noise per sample', `acc ${fmt(c.noise.acc)} m/s², gyr ${fmt(c.noise.gyr)} rad/s, mag ${fmt(c.noise.mag)} µT${c.noise.estimated ? ' (estimated)' : ''}`);
  row('gravity', `${fmt(c.gravity, 6)} m/s²`);
  // (the raw median includes the hard iron: not the field's magnitude, which the heading row gives)
  if (c.mag_reference_ut) row('field unit', `${fmt(c.mag_reference_ut, 4)} µT (median raw magnetometer reading; the adjustment works in this unit)`);
  row('heading', headingText(result.trajectory, opts));
  // (their messages are listed under the results' title)
  row('warnings', s.warnings.length ? s.warnings.map((w) => w.code).join(', ') : 'none');
}

// What each warning means for the results, in a few words. The serious ones (the results are
// weaker than they look, or the data are flawed) come first and stand out; a code the page does
// not know counts as serious.
const WARNINGS = {
  MAG_INCONSISTENT: ['The magnetometer was not calibrated (disturbed field)', true],
  MAG_REJECTED: ['The magnetometer disagrees with the gyro: left out of the calibration and the heading', true],
  MAG_AXES: ['The magnetometer axes look swapped: it was left out', true],
  PRIOR_CONFLICT: ['The data do not fit the sensor model', true],
  NO_REST: ['No rest period found', true],
  SATURATION: ['A sensor saturated', true],
  GAP: ['Samples are missing', true],
  SENSOR_CONSTANT: ['A sensor reads a constant', true],
  MAG_CONSTANT: ['The magnetometer reads a constant', true],
  MAG_STUCK: ['The magnetometer is stuck for a while', true],
  MAG_SPIKES: ['The magnetometer spikes (those samples are left out)', false],
  MAG_MAGNITUDE: ['The magnetometer unit looks wrong', true],
  LOW_RATE: ['Low sample rate', true],
  FIELD_NOT_EARTH: ['The heading is not magnetic north', true],
  LOOP_CLOSURE_SKIPPED: ['The loop closure was skipped', true],
  LOOP_CLOSURE_REJECTED: ['A loop closure disagrees with the motion', true],
  GYRO_BIAS_WANDER: ['The gyro bias wanders', false],
  ACC_BIAS_WANDER: ['The accelerometer bias wanders', false],
  ORIENTATION_DRIFT: ['The orientation may drift far between rests', true],
  RESAMPLED: ['Resampled to one time base', false],
};

/** The calibration's warnings as a list (ONE_POSE is the tip instead). */
function renderWarnings(warnings) {
  const list = warnings
    .filter((w) => w.code !== 'ONE_POSE')
    .map((w) => ({ w, title: WARNINGS[w.code]?.[0] ?? w.code, serious: WARNINGS[w.code]?.[1] ?? true }))
    .sort((a, b) => b.serious - a.serious);
  $('res-warn-list').replaceChildren(
    ...list.map(({ w, title, serious }) =>
      el('li', { className: serious ? 'serious' : '' }, el('strong', { textContent: title }), ' ', el('code', { textContent: w.code }), el('br'), el('span', { textContent: plainOptions(w.message) })),
    ),
  );
  $('res-warnings').hidden = list.length === 0;
}

/** A file name for a heading: may break after _ . - (not inside a word). */
function breakable(name) {
  const out = [];
  for (const part of name.split(/(?<=[_.\-/])/)) out.push(part, el('wbr'));
  return out;
}

function render(src, result, ms, opts, extra = {}) {
  const rec = src.recording;
  // A reference that cannot score this recording (another recording's): the calibration is
  // still this recording's and usable; the reference's problem is said apart, and it is dropped.
  let scores = null;
  let ask = null;
  hideRefProblem();
  hideRefAsk();
  if (src.reference) {
    try {
      scores = scoreReference(src, result);
    } catch (e) {
      showRefProblem(e, src.reference.name, src.name, 'together');
      src = { ...src, reference: null };
    }
    // Given with the recording but spanning other times: probably another recording's. The
    // results are shown unscored, and the user is asked (as for a reference added later).
    if (scores?.cal.reference_note && !src.sample) {
      ask = { src, scores };
      src = { ...src, reference: null };
      scores = null;
    }
  }
  $('res-title').replaceChildren(...breakable(src.name));
  $('res-sub').textContent = `${rec.length} samples · ${fmtDuration(rec.duration)} · ${fmt(rec.length > 1 ? (rec.length - 1) / rec.duration : 0, 5)} Hz · ${rec.hasMag ? (opts.use_magnetometer ? '9-DoF' : '9-DoF, magnetometer not used') : '6-DoF (no magnetometer)'} · calibrated in ${(ms / 1000).toFixed(1)} s on this device`;
  const rep = $('res-report');
  // (a line is text, or a function of the options that makes its item; units as they are written)
  rep.replaceChildren(...src.report.map((r) => (typeof r === 'function' ? r(opts) : el('li', { textContent: r.replace(/m\/s\^2/g, 'm/s²').replace(/\buT\b/g, 'µT') }))));
  // The one thing the user can do better next time (bench: extra rest poses take the simulated
  // position @ 10 s from 4–8 m to 0.4–0.6 m).
  const onePose = result.summary.warnings.find((w) => w.code === 'ONE_POSE');
  // the warning gives what this recording left open: the bias σ across gravity, in metres after 10 s
  const left = onePose && /known to ±([\d.]+) m\/s² \(1σ\), about ([\d.]+) m of position after 10 s/.exec(onePose.message);
  $('res-tip').hidden = !onePose;
  const figures = left ? ` (here ±${left[1]} m/s², about ${left[2]} m of position after 10 s)` : '';
  const faces = 'for about 5 s on each of two or three other faces (on its side, on its edge, upside down)';
  const gain = 'On the simulations this takes the position error after 10 s from 4–8 m to 0.4–0.6 m.';
  // (the sample is nobody's recording: it says what it shows, and what to do when recording)
  $('res-tip').textContent = !onePose
    ? ''
    : src.sample
      ? `To calibrate better: this simulated walk rests in one pose, like most recordings, so the accelerometer's bias across gravity could not be told from a tilt of the gyro${figures}. When you record, start by resting the device ${faces}. ${gain}`
      : `To calibrate better: every rest in this recording is in one pose, so the accelerometer's bias across gravity could not be told from a tilt of the gyro${figures}. Start the next recording by resting the device ${faces}. ${gain}`;
  renderWarnings(result.summary.warnings);
  renderEarthNote(src, opts, extra.earthCleared);
  geoNote();
  $('results').hidden = false;
  const refPos = src.reference ? parseReference(src.reference.csv) : null;
  const path = preparePath(result, opts, refPos);
  state.current = { src, result, path, opts };
  if (ask) askReference(ask.src, ask.scores, '', src.name, null);
  view3d.setPath(path, state.colorMode);
  topView.setPath(path, state.colorMode);
  renderLegend(state.colorMode, path);
  plots.setData(rec, result.corrected, result.trajectory, result.restPeriods, homogeneousWeight(opts));
  plots.show(state.sensor);
  renderParams(result, src.reference?.truth);
  $('params-truth').hidden = !src.reference?.truth;
  renderSummary(result, ms, opts);
  renderHeadingLabels(path);
  renderCaveat(renderMetrics(src, result, scores), path);
}

// ------------------------------------------------------------------ downloads

/** `parts`: the text, or its pieces (the CSV exporters' iterators: no one long string). */
function download(name, parts, type) {
  const url = URL.createObjectURL(new Blob(typeof parts === 'string' ? [parts] : Array.from(parts), { type }));
  const a = el('a', { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

function onDownload(kind) {
  const cur = state.current;
  if (!cur) return;
  const { result, src } = cur;
  try {
    if (kind === 'params') download(`${src.stem}.calibration.json`, lib.toCalibrationJson(result), 'application/json');
    else if (kind === 'calibrated') download(`${src.stem}.calibrated.csv`, lib.toCalibratedCsvChunks(result), 'text/csv');
    else if (kind === 'trajectory') download(`${src.stem}.trajectory.csv`, lib.toTrajectoryCsvChunks(result, { unixTimeOriginS: src.unixTimeOriginS ?? null }), 'text/csv');
    else if (kind === 'geojson') {
      // at the looked-up place; an absolute (magnetic) heading is turned to true north by −D
      const p = state.place;
      const origin = p ? { lat_deg: p.lat_deg, lon_deg: p.lon_deg, heading_deg: result.trajectory.heading === 'absolute' ? -p.model.declination_deg : 0 } : null;
      download(`${src.stem}.geojson`, lib.toGeoJson(result, origin, { unixTimeOriginS: src.unixTimeOriginS ?? null }), 'application/geo+json');
    }
  } catch (e) {
    showError(e, `the ${kind} download`);
  }
}

// ------------------------------------------------------------------ wiring

/** A toggle button of a group (.seg): shown selected, and said so to assistive technology. */
function pressed(b, on) {
  b.classList.toggle('on', on);
  b.setAttribute('aria-pressed', String(on));
}

function wire() {
  $('btn-sample').addEventListener('click', () => runSample());
  $('btn-wmm').addEventListener('click', () => lookUpEarthField());
  $('columns-import').addEventListener('click', () => importWithColumns());
  $('columns-cancel').addEventListener('click', () => {
    hideColumns();
    markPrevious(null);
    setState(state.current ? 'results' : 'idle');
  });
  // a place edited after the look-up no longer matches the field filled in for it
  for (const id of ['opt-lat', 'opt-lon', 'opt-date'])
    $(id).addEventListener('input', () => {
      state.place = null;
      geoNote();
    });
  // a field typed in is the user's own (not the sample's, nor the looked-up place's)
  for (const id of ['opt-earth-f', 'opt-earth-i'])
    $(id).addEventListener('input', () => {
      state.earthFrom = earthFieldSet() ? { kind: 'typed', label: 'typed in under Options' } : null;
    });
  $('btn-earth-clear').addEventListener('click', () => {
    $('opt-earth-f').value = '';
    $('opt-earth-i').value = '';
    state.earthFrom = null;
    clearInvalid();
    updateOptActive();
    if (state.current) calibrateSource(state.current.src);
  });
  $('ref-ask-use').addEventListener('click', () => {
    const a = state.refAsk;
    if (a && state.current) applyReference(a.src, a.scores, a.extra);
  });
  $('ref-ask-keep').addEventListener('click', () => {
    hideRefAsk();
    // (focus was on this button, now hidden: it goes to the results it kept)
    $('res-title').focus({ preventScroll: true });
  });
  $('btn-run-again').addEventListener('click', () => {
    const src = state.cancelled;
    if (src) calibrateSource(src);
  });
  // an edited field is no longer the one the options error was about
  $('options').addEventListener('input', (e) => e.target.removeAttribute?.('aria-invalid'));
  $('options').addEventListener('input', () => checkOptionsChanged());
  $('options').addEventListener('change', () => checkOptionsChanged());
  $('btn-rerun').addEventListener('click', () => {
    if (state.current) calibrateSource(state.current.src);
  });
  $('opt-date').value = new Date().toISOString().slice(0, 10);
  $('btn-cancel').addEventListener('click', () => {
    $('status-line').textContent = 'Cancelling…';
    $('btn-cancel').disabled = true;
    state.controller?.abort();
  });
  const input = $('file-input');
  input.addEventListener('change', () => {
    const files = [...input.files];
    input.value = ''; // the same file may be chosen again
    handleFiles(files);
  });
  const drop = $('drop');
  const over = (on) => drop.classList.toggle('over', on);
  // Dropping anywhere on the page loads the files (instead of the browser opening them).
  document.addEventListener('dragover', (e) => {
    e.preventDefault();
    over(true);
  });
  document.addEventListener('dragleave', (e) => {
    if (e.relatedTarget === null) over(false);
  });
  document.addEventListener('drop', (e) => {
    e.preventDefault();
    over(false);
    if (e.dataTransfer?.files?.length) handleFiles(e.dataTransfer.files);
  });
  $('btn-record').addEventListener('click', () => toggleRecording());
  $('btn-rec-save').addEventListener('click', () => {
    const r = state.recorded;
    if (!r) return;
    try {
      // the raw samples (SI units, one time base), in the generic CSV format every importer reads
      // (written exactly: each number reads back to the same double)
      if (r.recording) download(`${r.stem}.csv`, r.recording.toCsv(), 'text/csv');
      else download(`${r.stem}.capture.json`, JSON.stringify(captureJson(r.capture)), 'application/json');
    } catch (e) {
      showError(e, 'saving the recording');
    }
  });
  for (const b of document.querySelectorAll('[data-color]')) {
    b.addEventListener('click', () => {
      state.colorMode = b.dataset.color;
      for (const o of document.querySelectorAll('[data-color]')) pressed(o, o === b);
      if (!state.current) return;
      view3d.setMode(state.colorMode);
      topView.setMode(state.colorMode);
      renderLegend(state.colorMode, state.current.path);
    });
  }
  for (const b of document.querySelectorAll('[data-sensor]')) {
    b.addEventListener('click', () => {
      state.sensor = b.dataset.sensor;
      for (const o of document.querySelectorAll('[data-sensor]')) pressed(o, o === b);
      plots.show(state.sensor);
    });
  }
  for (const b of document.querySelectorAll('[data-dl]')) b.addEventListener('click', () => onDownload(b.dataset.dl));
}

// Offline: a service worker keeps a copy of the page's files (network first, cache when offline).
async function registerOffline() {
  if (!('serviceWorker' in navigator) || !window.isSecureContext) return;
  try {
    await navigator.serviceWorker.register('./sw.js', { scope: './' });
    await navigator.serviceWorker.ready;
    const o = $('offline');
    o.textContent = '● works offline';
    o.title = 'The page and its files are stored in this browser: it keeps working without a network.';
    o.hidden = false;
  } catch {
    // Offline use is a convenience; the page works without it.
  }
}

async function compileWasm() {
  const url = new URL('./gen/pkg/imu_selfcal_bg.wasm', import.meta.url);
  const resp = await fetch(url);
  if (!resp.ok) throw Object.assign(new Error(`could not load ${url.pathname} (HTTP ${resp.status}): run the build first`), { code: 'IO' });
  if (WebAssembly.compileStreaming && (resp.headers.get('content-type') || '').startsWith('application/wasm')) {
    return WebAssembly.compileStreaming(resp);
  }
  return WebAssembly.compile(await resp.arrayBuffer());
}

/** Mark the table boxes whose table is wider than they are (a hint and edge shadows show it scrolls). */
function watchOverflow() {
  // A box that scrolls is a tab stop (its keys scroll it) named as one; one that does not is
  // neither: a stop that does nothing, called "scrolls sideways", misleads.
  const check = (w) => {
    const scrolls = w.scrollWidth > w.clientWidth + 1;
    w.classList.toggle('scrolls', scrolls);
    w.dataset.label ??= w.getAttribute('aria-label');
    if (scrolls) {
      w.tabIndex = 0;
      w.setAttribute('role', 'region');
      w.setAttribute('aria-label', w.dataset.label);
    } else {
      w.removeAttribute('tabindex');
      w.removeAttribute('role');
      w.removeAttribute('aria-label');
    }
  };
  const ro = new ResizeObserver((entries) => entries.forEach((e) => check(e.target)));
  for (const w of document.querySelectorAll('#results .table-wrap')) {
    ro.observe(w);
    // the table inside changes size with each result, not its box
    if (w.firstElementChild) ro.observe(w.firstElementChild);
  }
}

async function boot() {
  view3d = new View3D($('view3d'), $('view3d-msg'));
  topView = new TopView($('topview'), $('top-scale'));
  plots = new Plots($('plot-signals'), $('plot-weight'));
  wire();
  watchOverflow();
  // The theme follows the system's: the canvases and plots take their colours from CSS variables.
  matchMedia('(prefers-color-scheme: dark)').addEventListener('change', () => {
    topView.draw();
    plots.retheme();
    if (state.current) renderLegend(state.colorMode, state.current.path);
  });
  try {
    state.wasm = await compileWasm();
    await lib.init(state.wasm);
  } catch (e) {
    showError(e, 'loading the calibration engine');
    return;
  }
  $('version').textContent = `Version ${lib.version()}.`;
  state.info = new Map(lib.parameterInfo().map((p) => [p.name, p]));
  setState('idle');
  await runSample();
  registerOffline();
}

boot();
