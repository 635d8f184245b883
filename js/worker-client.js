// calibrateInWorker: run the calibration in a Web Worker (browsers) or a worker thread
// (Node), with progress and cancellation, so that the page (or event loop) stays responsive.
import { codedError, kindOf } from './errors.js';
import { _compiledModule } from './index.js';

const isNode =
  typeof process !== 'undefined' && !!(process.versions && process.versions.node) &&
  typeof window === 'undefined';


// Cancellation is cooperative when a SharedArrayBuffer can be shared with the worker (Node
// always; browsers only when the page is cross-origin isolated): the worker's progress callback
// reads the flag and the solver stops with CANCELLED. Otherwise the worker is terminated.
function sharedFlag() {
  try {
    if (typeof SharedArrayBuffer === 'undefined') return null;
    if (!isNode && typeof crossOriginIsolated !== 'undefined' && !crossOriginIsolated) return null;
    return new Int32Array(new SharedArrayBuffer(4));
  } catch {
    return null;
  }
}

async function spawn() {
  if (typeof import.meta.url !== 'string') {
    // A CommonJS bundle of this ES module (esbuild --format=cjs): `new URL('./worker.js',
    // undefined)` was a bare ERR_INVALID_URL.
    throw codedError(
      'IO',
      'calibrateInWorker cannot locate its worker script (js/worker.js): imu-selfcal is an ES module (ESM only) and this copy runs without import.meta.url, as in a CommonJS bundle (esbuild --format=cjs). Bundle as ESM (--format=esm) with js/worker.js as a second entry point (README, "Using the package"), or call calibrate() in this thread',
    );
  }
  if (isNode) {
    const name = 'node:worker_threads';
    const { Worker } = await import(/* webpackIgnore: true */ /* @vite-ignore */ name);
    const url = new URL('./worker.js', import.meta.url);
    const w = new Worker(url);
    return {
      url: url.href,
      post: (m) => w.postMessage(m),
      on: (f) => {
        w.on('message', f);
        w.on('error', (e) => f({ type: 'crash', message: String(e && e.message) }));
      },
      terminate: () => w.terminate(),
    };
  }
  // This literal form lets bundlers (Vite, webpack 5, esbuild) find and bundle the worker.
  const w = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  return {
    url: new URL('./worker.js', import.meta.url).href,
    post: (m) => w.postMessage(m),
    on: (f) => {
      w.onmessage = (ev) => f(ev.data);
      w.onerror = (ev) => {
        ev.preventDefault?.();
        f({ type: 'crash', message: String(ev.message || 'the script was not found or did not evaluate') });
      };
    },
    terminate: () => w.terminate(),
  };
}

/**
 * Calibrate in a worker. `rec`: a Recording (or its plain data); `options`: calibration
 * options; `opts.onProgress(progress)`; `opts.signal`: an AbortSignal that cancels (the promise
 * then rejects with code CANCELLED); `opts.wasm`: the .wasm bytes or a WebAssembly.Module for
 * the worker (default: the module init() compiled in this thread; without one, the worker
 * loads the package's own file). A worker that does not start rejects with code IO naming its
 * URL.
 */
export async function calibrateInWorker(rec, options, opts = {}) {
  // The arguments are checked here, as calibrate() checks them: in the worker a wrong one
  // surfaced as an INTERNAL error (or a bare TypeError for `opts` = null).
  if (opts != null && (typeof opts !== 'object' || Array.isArray(opts))) {
    throw codedError('INVALID_OPTIONS', `calibrateInWorker: its third argument must be an object {onProgress?, signal?, wasm?}, got ${kindOf(opts)}`);
  }
  const { onProgress, signal, wasm } = opts ?? {};
  if (onProgress != null && typeof onProgress !== 'function') {
    throw codedError('INVALID_OPTIONS', `calibrateInWorker: onProgress must be a function (or omitted), got ${kindOf(onProgress)}`);
  }
  if (!(rec && typeof rec === 'object' && (typeof rec.toData === 'function' || 't' in rec))) {
    throw codedError('INVALID_OPTIONS', `calibrateInWorker: its first argument: expected a Recording (from Recording.fromArrays, importFiles, simulate, …) or its data {t, acc, gyr, mag}, got ${kindOf(rec)}`);
  }
  if (signal && signal.aborted) throw codedError('CANCELLED', 'calibration cancelled before it started');
  const data = typeof rec.toData === 'function' ? rec.toData() : rec;
  const flag = sharedFlag();
  // Listen before spawning: an abort while the worker module loads must not be missed (it
  // was, and the promise then resolved with a full result).
  let abortedEarly = false;
  const onEarlyAbort = () => {
    abortedEarly = true;
  };
  if (signal) signal.addEventListener?.('abort', onEarlyAbort, { once: true });
  let worker;
  try {
    worker = await spawn();
  } finally {
    if (signal) signal.removeEventListener?.('abort', onEarlyAbort);
  }
  if (abortedEarly || (signal && signal.aborted)) {
    worker.terminate();
    throw codedError('CANCELLED', 'calibration cancelled before it started');
  }
  return new Promise((resolve, reject) => {
    let done = false;
    let killTimer = null;
    const finish = (fn, v) => {
      if (done) return;
      done = true;
      if (killTimer) clearTimeout(killTimer);
      if (signal) signal.removeEventListener?.('abort', onAbort);
      worker.terminate();
      fn(v);
    };
    const onAbort = () => {
      if (flag) {
        Atomics.store(flag, 0, 1);
        // If no progress call comes soon (a long step), stop the worker the hard way.
        killTimer = setTimeout(
          () => finish(reject, codedError('CANCELLED', 'calibration cancelled (worker terminated)')),
          2000,
        );
      } else {
        finish(reject, codedError('CANCELLED', 'calibration cancelled (worker terminated)'));
      }
    };
    if (signal) signal.addEventListener?.('abort', onAbort, { once: true });
    let started = false;
    worker.on((m) => {
      if (!m || typeof m !== 'object') return;
      const before = started;
      if (m.type !== 'crash') started = true;
      if (m.type === 'progress') {
        if (typeof onProgress === 'function') {
          let r;
          try {
            r = onProgress(m.progress);
          } catch (e) {
            finish(reject, e);
            return;
          }
          if (r === false) onAbort();
        }
      } else if (m.type === 'result') {
        finish(resolve, m.result);
      } else if (m.type === 'error') {
        const { message, ...rest } = m.error || {};
        finish(reject, codedError(rest.code || 'INTERNAL', message || 'calibration failed', rest));
      } else if (m.type === 'crash' && !before) {
        // The script did not load or evaluate (not found, not bundled, a syntax error): the
        // usual cause is a bundler that did not emit js/worker.js where this module looks.
        finish(
          reject,
          codedError(
            'IO',
            `the calibration worker ${worker.url} failed to start (${m.message}). A bundler must emit imu-selfcal's js/worker.js as a module worker at that URL (Vite does; with esbuild, build it as a second entry point next to your bundle: README, "Using the package")`,
            { file: worker.url },
          ),
        );
      } else if (m.type === 'crash') {
        finish(reject, codedError('INTERNAL', `the calibration worker failed: ${m.message}`));
      }
    });
    // By default the worker instantiates the module this thread compiled (if any).
    const module = wasm ?? _compiledModule();
    worker.post({ type: 'calibrate', recording: data, options: options ?? null, flag: flag ? flag.buffer : null, wasm: module ?? null });
  });
}
