// The calibration worker (a module Web Worker in browsers, a worker thread in Node). It
// receives {type: 'calibrate', recording, options, flag, wasm} and answers with
// {type: 'progress', progress}*, then {type: 'result', result} or {type: 'error', error}.

import { init, calibrate, Recording } from './index.js';

const isWebWorker =
  typeof self !== 'undefined' && typeof self.postMessage === 'function' && typeof window === 'undefined' &&
  !(typeof process !== 'undefined' && process.versions && process.versions.node);

// In a Web Worker, listen synchronously at start-up (a message arriving before a listener
// exists would be lost) and buffer until the handler is attached.
const early = [];
let handler = null;
if (isWebWorker) {
  self.onmessage = (ev) => (handler ? handler(ev.data) : early.push(ev.data));
}

async function port() {
  if (isWebWorker) {
    return {
      post: (m, transfer) => self.postMessage(m, transfer),
      listen: (f) => {
        handler = f;
        early.splice(0).forEach(f);
      },
    };
  }
  const name = 'node:worker_threads';
  const { parentPort } = await import(/* webpackIgnore: true */ /* @vite-ignore */ name);
  return {
    post: (m, transfer) => parentPort.postMessage(m, transfer),
    listen: (f) => parentPort.on('message', f),
  };
}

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

const p = await port();
p.listen(async (m) => {
  if (!m || m.type !== 'calibrate') return;
  try {
    await init(m.wasm ?? undefined);
    const flag = m.flag ? new Int32Array(m.flag) : null;
    const rec = new Recording(m.recording);
    const result = calibrate(rec, m.options, (progress) => {
      p.post({ type: 'progress', progress });
      return !(flag && Atomics.load(flag, 0) !== 0);
    });
    const plain = { ...result, corrected: result.corrected.toData() };
    p.post({ type: 'result', result: plain }, transferables(plain));
  } catch (e) {
    const error = { message: String(e && e.message), code: (e && e.code) || 'INTERNAL' };
    for (const k of ['file', 'line', 'column', 'sample']) if (e && e[k] !== undefined) error[k] = e[k];
    p.post({ type: 'error', error });
  }
});
