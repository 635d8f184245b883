// The calibration worker (a module Web Worker in browsers, a worker thread in Node). It
// receives {type: 'calibrate', recording, options, flag, wasm} and answers with
// {type: 'progress', progress}*, then {type: 'result', result} or {type: 'error', error}.
//
// No top-level await: bundlers that emit workers as classic scripts (Vite's default `iife`
// worker format) reject it. The module is initialised on the first message instead.

import { init, calibrate, Recording } from './index.js';

const isWebWorker =
  typeof self !== 'undefined' && typeof self.postMessage === 'function' && typeof window === 'undefined' &&
  !(typeof process !== 'undefined' && process.versions && process.versions.node);

// Typed arrays of the result are transferred, not copied.
function transferables(result) {
  const out = [];
  const add = (o) => {
    if (!o) return;
    for (const v of Object.values(o)) if (ArrayBuffer.isView(v) && !out.includes(v.buffer)) out.push(v.buffer);
  };
  add(result.corrected);
  add(result.trajectory);
  return out;
}

async function handle(m, post) {
  if (!m || m.type !== 'calibrate') return;
  try {
    await init(m.wasm ?? undefined);
    const flag = m.flag ? new Int32Array(m.flag) : null;
    const rec = new Recording(m.recording);
    const result = calibrate(rec, m.options, (progress) => {
      post({ type: 'progress', progress });
      return !(flag && Atomics.load(flag, 0) !== 0);
    });
    const plain = { ...result, corrected: result.corrected.toData() };
    post({ type: 'result', result: plain }, transferables(plain));
  } catch (e) {
    const error = { message: String(e && e.message), code: (e && e.code) || 'INTERNAL' };
    for (const k of ['file', 'line', 'column', 'sample']) if (e && e[k] !== undefined) error[k] = e[k];
    post({ type: 'error', error });
  }
}

if (isWebWorker) {
  // Listen synchronously at start-up: a message arriving before a listener exists is lost.
  const post = (m, transfer) => self.postMessage(m, transfer);
  self.onmessage = (ev) => handle(ev.data, post);
} else {
  // A worker thread: its port queues messages until the listener is attached.
  const name = 'node:worker_threads';
  import(/* webpackIgnore: true */ /* @vite-ignore */ name).then(({ parentPort }) => {
    if (!parentPort) return; // imported outside a worker: nothing to serve
    const post = (m, transfer) => parentPort.postMessage(m, transfer);
    parentPort.on('message', (m) => handle(m, post));
  });
}
