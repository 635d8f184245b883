#!/usr/bin/env node
// Speed benchmark: `npm run bench` (issue 6). Calibrates simulated walking recordings of 1, 10
// and 60 minutes (100 Hz, 9-DoF) natively (release build of src/bin/bench_speed.rs) and as
// WebAssembly under Node (the package's JS API on the release build in pkg/), prints a table
// of median wall time, CPU time, samples per second per solver iteration, iterations, peak
// memory and the wasm/native ratio, checks the targets, and writes bench/speed.json.
//
// Fairness: the native side simulates each recording once and writes it to bench/out/ in a
// small binary format; both sides calibrate exactly those samples (bit-identical), with the
// default options. Each side runs its repetitions in one fresh process per length; the wasm
// process' first run is also reported on its own ("cold": V8 starts on its baseline compiler
// and tiers up while it runs). The table's medians come from those runs. The targets' ratios
// (wasm/native, 60/10 min) come from paired rounds (`paired` below), in which a native and a
// wasm run of each length follow each other at once, so that the machine's drift affects both
// alike.
//
// What is timed:
//   native  wall: `calibrate()` only (the recording is already built).
//   wasm    wall: the JS `calibrate(rec)` call: copying the arrays into wasm memory,
//           re-validating them, the calibration, and converting the result back to JS — what
//           a page pays. `solver_time_ms` (summary.time_ms, measured inside the crate) is
//           shown too, so the boundary's share is visible.
//   cpu:    CPU time of the calibrating thread (/proc/thread-self/schedstat), i.e. the time
//           "on one core" even when other processes compete for the machine.
//   floor:  one pass that reads every acc/gyr/mag component once (a serial sum): natively in
//           Rust, in wasm by a 70-byte hand-assembled module with the same loop, and in JS.
//
// Memory:
//   native  peak heap of the calibration above what was live before it (counting global
//           allocator in bench_speed; the input recording is not counted, the result is),
//           and the process' VmHWM.
//   wasm    growth of the wasm linear memory (memory.buffer.byteLength) over the first
//           calibration (it never shrinks, so this is the peak the calibration needed,
//           including its own copy of the input), and the growth of process.memoryUsage()
//           `arrayBuffers` (the JS-side result arrays).
//
// Options: --no-build (use the existing builds), --quick (1 and 10 min only, fewer reps),
// --profile (also profile the 10-minute case: callgrind on native, ~50× its run time, and
// node --cpu-prof on wasm).
// Everything runs locally; nothing is sent anywhere.

import { spawnSync } from 'node:child_process';
import { readFileSync, writeFileSync, mkdirSync, existsSync, rmSync, readdirSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import os from 'node:os';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..');
const outDir = path.join(here, 'out');

// ---------------------------------------------------------------------------------------------
// Shared helpers

const MAGIC = 'IMUSPD01';

/** Read the bench's binary recording (see src/bin/bench_speed.rs): t, acc, gyr, mag (f64 LE). */
function readRecording(file) {
  const buf = readFileSync(file);
  if (buf.length < 24 || buf.toString('latin1', 0, 8) !== MAGIC) {
    throw new Error(`${file}: not a bench recording (magic ${MAGIC} missing)`);
  }
  const n = Number(buf.readBigUInt64LE(8));
  const hasMag = buf.readBigUInt64LE(16) === 1n;
  const per = hasMag ? 10 : 7;
  if (buf.length !== 24 + 8 * per * n) {
    throw new Error(`${file}: ${buf.length} bytes, expected ${24 + 8 * per * n} for ${n} samples`);
  }
  // Copy into an aligned buffer (the Buffer may sit at any offset of Node's pool).
  const all = new Float64Array(per * n);
  new Uint8Array(all.buffer).set(buf.subarray(24));
  return {
    n,
    t: all.subarray(0, n),
    acc: all.subarray(n, 4 * n),
    gyr: all.subarray(4 * n, 7 * n),
    mag: hasMag ? all.subarray(7 * n, 10 * n) : null,
  };
}

function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  if (s.length === 0) return NaN;
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
}

/** CPU time of the calling thread (ms); Node's fs calls run on the main thread. */
function threadCpuMs() {
  try {
    return Number(readFileSync('/proc/thread-self/schedstat', 'latin1').split(' ')[0]) * 1e-6;
  } catch {
    return NaN;
  }
}

// ---------------------------------------------------------------------------------------------
// The floor in wasm: `sum(ptr, n) -> f64` adds n f64 from linear memory, one serial sum (the
// same loop as bench_speed's floor_pass). Assembled here so that no tool is needed.

function floorModuleBytes() {
  const body = [
    0x01, 0x01, 0x7c, // one local: f64 acc (local 2)
    0x20, 0x01, 0x41, 0x03, 0x74, 0x20, 0x00, 0x6a, 0x21, 0x01, // end = ptr + (n << 3)
    0x02, 0x40, 0x03, 0x40, // block, loop
    0x20, 0x00, 0x20, 0x01, 0x4f, 0x0d, 0x01, // if ptr >= end break
    0x20, 0x02, 0x20, 0x00, 0x2b, 0x03, 0x00, 0xa0, 0x21, 0x02, // acc += f64.load(ptr)
    0x20, 0x00, 0x41, 0x08, 0x6a, 0x21, 0x00, // ptr += 8
    0x0c, 0x00, 0x0b, 0x0b, // continue; end loop; end block
    0x20, 0x02, 0x0b, // return acc
  ];
  const code = [0x01, body.length, ...body];
  const sec = (id, bytes) => [id, bytes.length, ...bytes];
  return new Uint8Array([
    0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00,
    ...sec(0x01, [0x01, 0x60, 0x02, 0x7f, 0x7f, 0x01, 0x7c]), // type (i32, i32) -> f64
    ...sec(0x03, [0x01, 0x00]), // one function of type 0
    ...sec(0x05, [0x01, 0x00, 0x01]), // memory, min 1 page
    ...sec(0x07, [0x02, 0x03, 0x73, 0x75, 0x6d, 0x00, 0x00, 0x03, 0x6d, 0x65, 0x6d, 0x02, 0x00]),
    ...sec(0x0a, code),
  ]);
}

function timeFloor(fn, reps) {
  const ms = [];
  let sink = 0;
  for (let i = 0; i < reps; i++) {
    const t0 = performance.now();
    sink += fn();
    ms.push(performance.now() - t0);
  }
  return { median_ms: median(ms), reps, checksum: sink / reps };
}

/** One JS `calibrate(rec)` call, timed: its wall and thread-CPU time (ms) and the result. */
function calibrateTimed(api, rec) {
  const c0 = threadCpuMs();
  const t0 = performance.now();
  const res = api.calibrate(rec, null);
  return { wall_ms: performance.now() - t0, cpu_ms: threadCpuMs() - c0, res };
}

/** A bench recording as plain recording data, as a worker receives it. */
function plainRecording(r) {
  return { t: r.t, acc: r.acc, gyr: r.gyr, mag: r.mag, warnings: [] };
}

// ---------------------------------------------------------------------------------------------
// Worker: `node bench/speed.mjs --worker FILE REPS` calibrates in wasm, prints one JSON line.

async function worker(file, reps) {
  const glue = await import('../pkg/imu_selfcal.js');
  const api = await import('../js/index.js');
  const wasmBytes = readFileSync(path.join(root, 'pkg', 'imu_selfcal_bg.wasm'));
  // Instantiate through the glue to get at the exports' memory; the façade then reuses the
  // same instance (the glue's initSync returns the existing one).
  const exportsObj = glue.initSync({ module: wasmBytes });
  api.initSync(wasmBytes);
  const memory = exportsObj.memory;

  const r = readRecording(file);
  // Plain recording data (as a worker receives it), not Recording.fromArrays: that would run
  // the validation in wasm first and leave freed memory behind that the calibration reuses,
  // hiding part of its peak. calibrate() validates the arrays itself.
  const rec = plainRecording(r);
  globalThis.gc?.();
  const mem0 = memory.buffer.byteLength;
  const ab0 = process.memoryUsage().arrayBuffers;
  const rss0 = process.memoryUsage().rss;
  const runs = [];
  let firstGrowth = 0;
  let abGrowth = 0;
  for (let i = 0; i < reps; i++) {
    const { wall_ms: wall, cpu_ms: cpu, res } = calibrateTimed(api, rec);
    if (i === 0) {
      firstGrowth = memory.buffer.byteLength - mem0;
      abGrowth = process.memoryUsage().arrayBuffers - ab0;
    }
    const s = res.summary;
    runs.push({
      wall_ms: wall,
      cpu_ms: cpu,
      iterations: s.iterations,
      solver_time_ms: s.time_ms,
      solver_samples: s.solver_samples,
      termination: s.termination,
      final_cost: s.final_cost,
    });
  }
  const memEnd = memory.buffer.byteLength;
  const rssEnd = process.memoryUsage().rss;

  // Floors: the same components (acc, gyr, mag) the native floor reads, 9n values.
  const comps = [r.acc, r.gyr, r.mag].filter(Boolean);
  const values = comps.reduce((a, c) => a + c.length, 0);
  const floorReps = 21;
  const inst = new WebAssembly.Instance(new WebAssembly.Module(floorModuleBytes()), {});
  const fmem = inst.exports.mem;
  const need = Math.ceil((values * 8) / 65536);
  const have = fmem.buffer.byteLength / 65536;
  if (need > have) fmem.grow(need - have);
  const view = new Float64Array(fmem.buffer, 0, values);
  let off = 0;
  for (const c of comps) {
    view.set(c, off);
    off += c.length;
  }
  const floorWasm = timeFloor(() => inst.exports.sum(0, values), floorReps);
  const floorJs = timeFloor(() => {
    let s = 0;
    for (const c of comps) for (let i = 0; i < c.length; i++) s += c[i];
    return s;
  }, floorReps);

  console.log(
    JSON.stringify({
      file,
      samples: r.n,
      runs,
      wasm_memory_before_bytes: mem0,
      wasm_memory_growth_first_run_bytes: firstGrowth,
      wasm_memory_growth_all_runs_bytes: memEnd - mem0,
      js_array_buffers_growth_first_run_bytes: abGrowth,
      rss_growth_bytes: rssEnd - rss0,
      floor: { ...floorWasm, values_read: values },
      floor_js: { ...floorJs, values_read: values },
      node: process.version,
    }),
  );
}

// ---------------------------------------------------------------------------------------------
// Paired rounds: `node bench/speed.mjs --paired EXE ROUNDS FILE...` (ROUNDS: one count per file,
// comma-separated). A shared machine's speed drifts by tens of per cent within a minute (on
// 2026-12-25 the same build's 10-min wasm median was 2029 ms and, a minute later, 1183 ms), so
// ratios of medians taken minutes apart mostly measure the drift. Here each round runs, for
// every file in turn, one native calibration (a fresh process, its second of two runs: warm like
// the wasm one) and one wasm calibration in this process (after a warm-up run per file), native
// first in even rounds and wasm first in odd ones.
// The ratios the targets use (wasm/native, 60/10 min) are taken within a round, and their
// median over the rounds is reported.

async function paired(exe, rounds, files) {
  const api = await import('../js/index.js');
  api.initSync(readFileSync(path.join(root, 'pkg', 'imu_selfcal_bg.wasm')));
  const recs = files.map((f) => plainRecording(readRecording(f)));
  const wasmOnce = (rec) => {
    const { wall_ms, cpu_ms, res } = calibrateTimed(api, rec);
    return { wall_ms, cpu_ms, iterations: res.summary.iterations };
  };
  for (const rec of recs) wasmOnce(rec); // warm-up (V8 tiers up; linear memory grows once)
  const out = files.map((file) => ({ file, native: [], wasm: [] }));
  const most = Math.max(...rounds);
  for (let r = 0; r < most; r++) {
    files.forEach((file, i) => {
      if (r >= rounds[i]) return;
      const native = () => {
        const nat = lastJson(run(exe, ['run', '--input', file, '--reps', '2', '--floor-reps', '1']));
        const warm = nat.runs[1];
        out[i].native.push({ wall_ms: warm.wall_ms, cpu_ms: warm.cpu_ms, iterations: warm.iterations });
      };
      // native first in even rounds, wasm first in odd ones: a drift within a pair cancels
      if (r % 2 === 0) native();
      out[i].wasm.push(wasmOnce(recs[i]));
      if (r % 2 === 1) native();
    });
  }
  console.log(JSON.stringify({ files: out }));
}

// ---------------------------------------------------------------------------------------------
// Orchestrator

function run(cmd, args, opts = {}) {
  const p = spawnSync(cmd, args, { cwd: root, encoding: 'utf8', maxBuffer: 1 << 28, ...opts });
  if (p.error) throw new Error(`${cmd}: ${p.error.message}`);
  if (p.status !== 0) {
    throw new Error(`${cmd} ${args.join(' ')} failed (exit ${p.status}):\n${p.stderr}`);
  }
  return p.stdout;
}

function lastJson(stdout) {
  const lines = stdout.trim().split('\n');
  return JSON.parse(lines[lines.length - 1]);
}

/** Build the native bench binary; returns its path (from cargo's JSON messages). */
function buildNative(noBuild) {
  if (noBuild) {
    const dir = process.env.CARGO_TARGET_DIR
      ? path.resolve(root, process.env.CARGO_TARGET_DIR)
      : path.join(root, 'target');
    const exe = path.join(dir, 'release', 'bench_speed');
    if (!existsSync(exe)) throw new Error(`${exe} is missing: run without --no-build`);
    return exe;
  }
  const args = ['build', '--release', '--bin', 'bench_speed', '--message-format=json'];
  const out = run('cargo', args, { stdio: ['ignore', 'pipe', 'inherit'] });
  let exe = null;
  for (const line of out.split('\n')) {
    if (!line.startsWith('{')) continue;
    const m = JSON.parse(line);
    if (m.reason === 'compiler-artifact' && m.target?.name === 'bench_speed' && m.executable) {
      exe = m.executable;
    }
  }
  if (!exe) throw new Error('cargo did not report the bench_speed executable');
  return exe;
}

const fmtMs = (x) => (x >= 100 ? x.toFixed(0) : x >= 1 ? x.toFixed(1) : x.toFixed(3));
const fmtRate = (x) => (x >= 1e6 ? `${(x / 1e6).toFixed(2)} M` : `${(x / 1e3).toFixed(0)} k`);
const fmtMB = (b) => `${(b / 1048576).toFixed(1)} MB`;

function summarise(side, minutes, samples, res, memBytes) {
  const runs = res.runs;
  const wall = median(runs.map((r) => r.wall_ms));
  const cpu = median(runs.map((r) => r.cpu_ms));
  const iters = median(runs.map((r) => r.iterations));
  return {
    side,
    minutes,
    samples,
    reps: runs.length,
    wall_ms: wall,
    wall_ms_all: runs.map((r) => r.wall_ms),
    cpu_ms: cpu,
    solver_time_ms: median(runs.map((r) => r.solver_time_ms)),
    iterations: iters,
    iterations_all: runs.map((r) => r.iterations),
    termination: runs.map((r) => r.termination),
    final_cost: runs.map((r) => r.final_cost),
    samples_per_s_per_iteration: samples / (wall / 1e3 / iters),
    samples_per_s_per_iteration_cpu: samples / (cpu / 1e3 / iters),
    floor_ms: res.floor.median_ms,
    wall_over_floor: wall / res.floor.median_ms,
    cpu_over_floor: cpu / res.floor.median_ms,
    peak_bytes: memBytes,
    bytes_per_sample: memBytes / samples,
  };
}

async function main(argv) {
  const noBuild = argv.includes('--no-build');
  const quick = argv.includes('--quick');
  const profile = argv.includes('--profile');
  const started = performance.now();
  mkdirSync(outDir, { recursive: true });

  // Reps per length: the 60-minute wasm runs are the slowest part, so fewer of them.
  const plan = quick
    ? [
        { minutes: 1, native: 3, wasm: 3, paired: 5 },
        { minutes: 10, native: 3, wasm: 3, paired: 3 },
      ]
    : [
        { minutes: 1, native: 5, wasm: 5, paired: 7 },
        { minutes: 10, native: 5, wasm: 5, paired: 5 },
        { minutes: 60, native: 3, wasm: 2, paired: 3 },
      ];

  console.error('bench: building (cargo release bench_speed, wasm release pkg/) …');
  const exe = buildNative(noBuild);
  if (!noBuild) run('bash', ['scripts/build.sh'], { stdio: ['ignore', 'inherit', 'inherit'] });
  if (!existsSync(path.join(root, 'pkg', 'imu_selfcal_bg.wasm'))) {
    throw new Error('pkg/imu_selfcal_bg.wasm is missing: run `bash scripts/build.sh`');
  }

  const rows = [];
  const raw = [];
  for (const p of plan) {
    const file = path.join(outDir, `walk-${p.minutes}min.bin`);
    const gen = lastJson(run(exe, ['gen', '--minutes', String(p.minutes), '--seed', '1', '--out', file]));
    console.error(`bench: ${p.minutes} min (${gen.samples} samples): native ×${p.native} …`);
    const nat = lastJson(run(exe, ['run', '--input', file, '--reps', String(p.native)]));
    console.error(`bench: ${p.minutes} min: wasm ×${p.wasm} …`);
    const was = lastJson(
      run(process.execPath, ['--expose-gc', fileURLToPath(import.meta.url), '--worker', file, String(p.wasm)]),
    );
    const natPeak = Math.max(...nat.runs.map((r) => r.peak_heap_bytes));
    const n = summarise('native', p.minutes, gen.samples, nat, natPeak);
    n.vm_hwm_bytes = nat.vm_hwm_bytes;
    n.input_bytes = nat.input_bytes;
    n.result_heap_bytes = Math.max(...nat.runs.map((r) => r.result_heap_bytes));
    const w = summarise('wasm', p.minutes, gen.samples, was, was.wasm_memory_growth_first_run_bytes);
    w.cold_wall_ms = was.runs[0].wall_ms;
    w.js_array_buffers_growth_bytes = was.js_array_buffers_growth_first_run_bytes;
    w.wasm_memory_growth_all_runs_bytes = was.wasm_memory_growth_all_runs_bytes;
    w.floor_js_ms = was.floor_js.median_ms;
    w.wasm_over_native = w.wall_ms / n.wall_ms;
    w.wasm_over_native_cpu = w.cpu_ms / n.cpu_ms;
    w.wasm_over_native_solver = w.solver_time_ms / n.solver_time_ms;
    w.same_iterations = JSON.stringify(w.iterations_all.slice(0, 1)) === JSON.stringify(n.iterations_all.slice(0, 1));
    rows.push(n, w);
    raw.push({ minutes: p.minutes, gen, native: nat, wasm: was });
  }

  // ---- Paired rounds (see `paired`): the ratios within one round.
  const pairedFiles = plan.map((p) => path.join(outDir, `walk-${p.minutes}min.bin`));
  console.error(`bench: paired rounds (a native and a wasm run in turn, per length; ${plan.map((p) => p.paired).join('/')} rounds) …`);
  const pr = lastJson(
    run(process.execPath, [fileURLToPath(import.meta.url), '--paired', exe, plan.map((p) => p.paired).join(','), ...pairedFiles]),
  ).files;
  const ratioMedian = (a, b, key) => median(a.map((x, i) => x[key] / b[i][key]));
  const pairedRows = plan.map((p, i) => ({
    minutes: p.minutes,
    rounds: pr[i].native.length,
    native_wall_ms: median(pr[i].native.map((x) => x.wall_ms)),
    wasm_wall_ms: median(pr[i].wasm.map((x) => x.wall_ms)),
    wasm_over_native: ratioMedian(pr[i].wasm, pr[i].native, 'wall_ms'),
    wasm_over_native_cpu: ratioMedian(pr[i].wasm, pr[i].native, 'cpu_ms'),
    wasm_over_native_all: pr[i].wasm.map((x, j) => x.cpu_ms / pr[i].native[j].cpu_ms),
    // The fastest run of each side (load only ever adds time): its ratio is the steadiest.
    native_fastest_cpu_ms: Math.min(...pr[i].native.map((x) => x.cpu_ms)),
    wasm_fastest_cpu_ms: Math.min(...pr[i].wasm.map((x) => x.cpu_ms)),
  }));
  raw.push({ paired: pr });
  console.log('paired rounds (one native and one wasm run after another, per length, in each round):');
  for (const q of pairedRows) {
    console.log(
      `  ${q.minutes} min, ${q.rounds} rounds: native ${fmtMs(q.native_wall_ms)} ms, wasm ${fmtMs(q.wasm_wall_ms)} ms (medians); ` +
        `wasm/native within a round: median ${q.wasm_over_native.toFixed(2)} wall, ${q.wasm_over_native_cpu.toFixed(2)} cpu ` +
        `(cpu per round: ${q.wasm_over_native_all.map((x) => x.toFixed(2)).join(' ')}); fastest runs ` +
        `${fmtMs(q.native_fastest_cpu_ms)} / ${fmtMs(q.wasm_fastest_cpu_ms)} ms cpu: ` +
        `${(q.wasm_fastest_cpu_ms / q.native_fastest_cpu_ms).toFixed(2)}`,
    );
  }

  // ---- Table
  const head = [
    'length', 'side', 'reps', 'wall ms', 'cpu ms', 'iter', 'samples/s/iter', '(cpu)', 'floor ms',
    'cpu/floor', 'peak mem', 'B/sample', 'wasm/native',
  ];
  const body = rows.map((r) => [
    `${r.minutes} min`, r.side, String(r.reps), fmtMs(r.wall_ms), fmtMs(r.cpu_ms),
    String(r.iterations), fmtRate(r.samples_per_s_per_iteration),
    fmtRate(r.samples_per_s_per_iteration_cpu), fmtMs(r.floor_ms),
    r.cpu_over_floor.toFixed(0), fmtMB(r.peak_bytes), r.bytes_per_sample.toFixed(0),
    r.side === 'wasm' ? `${r.wasm_over_native.toFixed(2)} (cpu ${r.wasm_over_native_cpu.toFixed(2)})` : '',
  ]);
  const widths = head.map((h, i) => Math.max(h.length, ...body.map((b) => b[i].length)));
  const line = (cells) => cells.map((c, i) => (i < 2 ? c.padEnd(widths[i]) : c.padStart(widths[i]))).join('  ');
  console.log(line(head));
  console.log(widths.map((w) => '-'.repeat(w)).join('  '));
  for (const b of body) console.log(line(b));
  console.log(
    'wall: median; native = calibrate() only, wasm = the JS calibrate() call (copy in, validate, ' +
      'calibrate, result out). cpu: CPU time of the calibrating thread. peak mem: native = peak heap ' +
      'above the input (counting allocator), wasm = linear-memory growth over the first run (incl. ' +
      'its copy of the input). floor: one serial read of every acc/gyr/mag component (native Rust / wasm).',
  );
  for (const r of rows.filter((x) => x.side === 'native')) {
    console.log(
      `  ${r.minutes} min native: of the peak heap, the returned result holds ` +
        `${fmtMB(r.result_heap_bytes)} (${(r.result_heap_bytes / r.samples).toFixed(0)} B/sample); ` +
        `input ${(r.input_bytes / r.samples).toFixed(0)} B/sample (not counted); VmHWM ${fmtMB(r.vm_hwm_bytes)}`,
    );
  }
  for (const r of rows.filter((x) => x.side === 'wasm')) {
    console.log(
      `  ${r.minutes} min wasm: cold first run ${fmtMs(r.cold_wall_ms)} ms; in-crate solver time ` +
        `${fmtMs(r.solver_time_ms)} ms (wasm/native ${r.wasm_over_native_solver.toFixed(2)}); JS result ` +
        `arrays ${fmtMB(r.js_array_buffers_growth_bytes)}; JS floor ${fmtMs(r.floor_js_ms)} ms`,
    );
  }

  // ---- Targets
  const get = (side, minutes) => rows.find((r) => r.side === side && r.minutes === minutes);
  const targets = [];
  const w10 = get('wasm', 10);
  if (w10) {
    targets.push({
      target: '10-min 100 Hz recording calibrated in < 1 s as wasm on one core',
      measured:
        `${fmtMs(w10.wall_ms)} ms wall, ${fmtMs(w10.cpu_ms)} ms cpu; in the paired rounds ` +
        `${fmtMs(pairedRows.find((q) => q.minutes === 10).wasm_wall_ms)} ms wall (median), ` +
        `fastest ${fmtMs(pairedRows.find((q) => q.minutes === 10).wasm_fastest_cpu_ms)} ms cpu`,
      met: w10.wall_ms < 1000,
      met_cpu: w10.cpu_ms < 1000,
    });
  }
  for (const side of ['native', 'wasm']) {
    const a = get(side, 10);
    const b = get(side, 60);
    const i10 = plan.findIndex((p) => p.minutes === 10);
    const i60 = plan.findIndex((p) => p.minutes === 60);
    if (a && b && i10 >= 0 && i60 >= 0) {
      // within a round: the 60-min run against the 10-min run just before it
      const m = Math.min(pr[i10][side].length, pr[i60][side].length);
      const s10 = pr[i10][side].slice(0, m);
      const s60 = pr[i60][side].slice(0, m);
      const k = ratioMedian(s60, s10, 'wall_ms');
      const kc = ratioMedian(s60, s10, 'cpu_ms');
      targets.push({
        target: `cost linear in length, ${side}: 60 min ≤ 6.5 × 10 min`,
        measured:
          `${k.toFixed(2)} × wall, ${kc.toFixed(2)} × cpu in ${s10.length} paired rounds; medians apart ` +
          `${(b.cpu_ms / a.cpu_ms).toFixed(2)} × cpu (iterations ${a.iterations} → ${b.iterations})`,
        met: k <= 6.5,
        met_cpu: kc <= 6.5,
      });
    }
  }
  for (const r of rows.filter((x) => x.side === 'wasm')) {
    const q = pairedRows.find((x) => x.minutes === r.minutes);
    targets.push({
      target: `wasm ≤ 1.5 × native, ${r.minutes} min`,
      measured:
        `${q.wasm_over_native.toFixed(2)} × wall, ${q.wasm_over_native_cpu.toFixed(2)} × cpu in ${q.rounds} paired rounds; ` +
        `medians apart ${r.wasm_over_native_cpu.toFixed(2)} × cpu`,
      met: q.wasm_over_native <= 1.5,
      met_cpu: q.wasm_over_native_cpu <= 1.5,
    });
  }
  for (const r of rows) {
    targets.push({
      target: `memory ≤ 300 bytes/sample, ${r.side} ${r.minutes} min`,
      measured: `${r.bytes_per_sample.toFixed(0)} B/sample (${fmtMB(r.peak_bytes)})`,
      met: r.bytes_per_sample <= 300,
      met_cpu: r.bytes_per_sample <= 300,
    });
  }
  console.log('');
  const tw = Math.max(...targets.map((t) => t.target.length));
  const mw = Math.max(...targets.map((t) => t.measured.length));
  const verdict = (ok) => (ok ? 'met' : 'NOT MET');
  console.log(`${'target'.padEnd(tw)}  ${'measured'.padEnd(mw)}  by wall   by cpu`);
  for (const t of targets) {
    console.log(
      `${t.target.padEnd(tw)}  ${t.measured.padEnd(mw)}  ${verdict(t.met).padEnd(8)}  ${verdict(t.met_cpu)}`,
    );
  }
  console.log(
    'by cpu: judged on the CPU time of the calibrating thread, which other processes on a shared ' +
      'machine do not inflate; by wall: on the median wall time.',
  );

  // ---- Profile (optional)
  let prof = null;
  if (profile) prof = runProfile(path.join(outDir, 'walk-10min.bin'));

  const load = os.loadavg();
  const total_s = (performance.now() - started) / 1e3;
  console.log(
    `\nmachine: ${os.cpus().length} × ${os.cpus()[0]?.model ?? '?'}; load average ${load.map((x) => x.toFixed(2)).join(' ')}; ` +
      `node ${process.version}; total ${total_s.toFixed(0)} s`,
  );
  if (rows.some((r) => r.wall_ms > 1.15 * r.cpu_ms)) {
    console.log('note: some wall times exceed the thread CPU time by > 15 %: other processes competed for the cores.');
  }
  const report = {
    generated: new Date().toISOString(),
    machine: { cpus: os.cpus().length, model: os.cpus()[0]?.model, loadavg: load, node: process.version },
    rows,
    paired: pairedRows,
    targets,
    profile: prof,
    raw,
    total_s,
  };
  writeFileSync(path.join(here, 'speed.json'), JSON.stringify(report, null, 2) + '\n');
  console.log('wrote bench/speed.json');
}

/**
 * callgrind on the native 10-minute case, with a build that carries line tables (same release
 * profile otherwise, in its own target dir so the timed binary stays as it is): the top
 * functions by inclusive cost, and the source lines (inlined code included) by self cost.
 */
function runProfile(file) {
  const targetDir = path.join(
    process.env.CARGO_TARGET_DIR ? path.resolve(root, process.env.CARGO_TARGET_DIR) : path.join(root, 'target'),
    'bench-prof',
  );
  console.error('bench: building bench_speed with line tables for the profile …');
  const built = run('cargo', ['build', '--release', '--bin', 'bench_speed', '--message-format=json'], {
    stdio: ['ignore', 'pipe', 'inherit'],
    env: { ...process.env, CARGO_TARGET_DIR: targetDir, CARGO_PROFILE_RELEASE_DEBUG: 'line-tables-only' },
  });
  const exe = built
    .split('\n')
    .filter((l) => l.startsWith('{'))
    .map((l) => JSON.parse(l))
    .find((m) => m.reason === 'compiler-artifact' && m.target?.name === 'bench_speed' && m.executable)?.executable;
  if (!exe) throw new Error('cargo did not report the profiling bench_speed executable');
  const out = path.join(outDir, 'callgrind.out');
  console.error('bench: profiling the native 10-minute case with callgrind (slow) …');
  run('valgrind', ['--tool=callgrind', `--callgrind-out-file=${out}`, exe, 'run', '--input', file, '--reps', '1', '--floor-reps', '1'], {
    stdio: ['ignore', 'ignore', 'pipe'],
  });
  const text = run('callgrind_annotate', ['--inclusive=yes', out]);
  writeFileSync(path.join(outDir, 'callgrind.txt'), text);
  const boiler = /PROGRAM TOTALS|below main|ld-linux|libc_start|__rust_begin_short_backtrace|\?\?\?:main |bench_speed::main/;
  const fnSection = text.split(/^-- Auto-annotated source/m)[0];
  const top = fnSection
    .split('\n')
    .filter((l) => /^\s*[\d,]+ \(/.test(l) && !boiler.test(l))
    .slice(0, 25)
    .map((l) => l.replace(/ \[[^\]]*\]$/, '').replace(/\/root\/\.cargo\/registry\/src\/[^/]+\//, ''));
  console.log('\ncallgrind, native 10 min, top entries by inclusive instruction count (file:function;');
  console.log('with line tables, code inlined into a function is listed under its own source file):');
  for (const l of top) console.log(l.length > 160 ? l.slice(0, 160) + '…' : l);

  // Source lines by self cost (callgrind_annotate --auto=yes annotates every file it finds).
  const annotated = run('callgrind_annotate', ['--auto=yes', '--context=0', out]);
  writeFileSync(path.join(outDir, 'callgrind-lines.txt'), annotated);
  const lines = [];
  let file_ = null;
  let line = null;
  for (const l of annotated.split('\n')) {
    const f = l.match(/^-- Auto-annotated source: (.*)$/);
    if (f) {
      file_ = f[1].trim().replace(/^\/root\/\.cargo\/registry\/src\/[^/]+\//, '');
      continue;
    }
    const m = l.match(/^-- line (\d+)/);
    if (m) {
      line = Number(m[1]);
      continue;
    }
    const c = l.match(/^\s*([\d,]+) \(\s*([\d.]+)%\)  (.*)$/);
    // Skip call lines (=> callee), per-file remainders and the overall total.
    if (c && file_ && line !== null && !/^\s*(=>|<counts for|events annotated)/.test(c[3])) {
      lines.push({ share: Number(c[2]) / 100, at: `${file_}:${line}`, src: c[3].trim() });
      line += 1;
    }
  }
  lines.sort((a, b) => b.share - a.share);
  const topLines = lines.slice(0, 15);
  console.log('\ncallgrind, native 10 min, source lines by self instruction count:');
  for (const t of topLines) {
    console.log(`${(100 * t.share).toFixed(2).padStart(6)} %  ${t.at}  ${t.src.slice(0, 90)}`);
  }
  console.log('(full output: bench/out/callgrind.txt, bench/out/callgrind-lines.txt)');
  return { file: out, top, lines: topLines, wasm: profileWasm(file) };
}

/** V8's sampling profiler on one wasm calibration of `file`: functions by self time. */
function profileWasm(file) {
  const dir = path.join(outDir, 'cpuprof');
  rmSync(dir, { recursive: true, force: true });
  console.error('bench: profiling the wasm 10-minute case with node --cpu-prof …');
  run(process.execPath, ['--cpu-prof', `--cpu-prof-dir=${dir}`, fileURLToPath(import.meta.url), '--worker', file, '1']);
  const name = readdirSync(dir).find((f) => f.endsWith('.cpuprofile'));
  if (!name) throw new Error(`no .cpuprofile written in ${dir}`);
  const prof = JSON.parse(readFileSync(path.join(dir, name), 'utf8'));
  const byId = new Map(prof.nodes.map((n) => [n.id, n]));
  const self = new Map();
  let total = 0;
  prof.samples.forEach((id, i) => {
    const dt = prof.timeDeltas[i] ?? 0;
    const f = byId.get(id)?.callFrame;
    // Strip the Rust symbol hash (::h0123…) for readability.
    const fn = (f?.functionName || f?.url || '?').replace(/::h[0-9a-f]{16}$/, '');
    self.set(fn, (self.get(fn) ?? 0) + dt);
    total += dt;
  });
  const top = [...self.entries()]
    .sort((a, b) => b[1] - a[1])
    .slice(0, 15)
    .map(([fn, us]) => ({ fn, self_ms: us / 1e3, share: us / total }));
  console.log('\nnode --cpu-prof, wasm 10 min (one run, incl. start-up), top functions by self time:');
  for (const t of top) console.log(`${t.self_ms.toFixed(0).padStart(8)} ms ${(100 * t.share).toFixed(1).padStart(5)} %  ${t.fn}`);
  return { dir, top };
}

const argv = process.argv.slice(2);
if (argv[0] === '--paired') {
  paired(argv[1], argv[2].split(',').map(Number), argv.slice(3)).catch((e) => {
    console.error(e);
    process.exit(1);
  });
} else if (argv[0] === '--worker') {
  worker(argv[1], Number(argv[2]) || 1).catch((e) => {
    console.error(e);
    process.exit(1);
  });
} else {
  main(argv).catch((e) => {
    console.error(`bench: ${e.message}`);
    process.exit(1);
  });
}
