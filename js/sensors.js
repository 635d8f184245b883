// recordSensors: record this device's motion sensors into the stream input of
// Recording.fromStreams / fromDeviceMotionArrays (via Recording.fromCapture).
//
// Order of preference: the Generic Sensor API (Accelerometer — which includes gravity —,
// Gyroscope, Magnetometer; timestamps in ms), else DeviceMotionEvent (accelerationIncludingGravity
// in m/s², rotationRate in deg/s, no magnetometer), asking iOS's
// DeviceMotionEvent.requestPermission() first. Call it from a user gesture (a click): iOS
// refuses the permission request otherwise. Nothing leaves the device.

function codedError(code, message) {
  const e = new Error(message);
  e.name = 'ImuSelfcalError';
  e.code = code;
  return e;
}

function growable() {
  let t = new Float64Array(1024);
  let v = new Float64Array(3 * 1024);
  let n = 0;
  return {
    push(ts, x, y, z) {
      if (n === t.length) {
        const t2 = new Float64Array(2 * t.length);
        t2.set(t);
        t = t2;
        const v2 = new Float64Array(2 * v.length);
        v2.set(v);
        v = v2;
      }
      t[n] = ts;
      v[3 * n] = x;
      v[3 * n + 1] = y;
      v[3 * n + 2] = z;
      n++;
    },
    get length() {
      return n;
    },
    take() {
      return { t: t.slice(0, n), values: v.slice(0, 3 * n) };
    },
  };
}

async function permitted(env, name) {
  const q = env.navigator && env.navigator.permissions && env.navigator.permissions.query;
  if (!q) return true;
  try {
    const r = await env.navigator.permissions.query({ name });
    return r.state !== 'denied';
  } catch {
    return true; // the browser does not know this permission name: try the sensor anyway
  }
}

// Start one Generic Sensor; resolves once it delivered a reading, rejects on error/timeout.
// `skipped.n` counts the readings without a value (null before the sensor is active), which are
// not recorded: a NaN in a stream made the whole capture fail.
function startSensor(Ctor, frequency, buf, onReading, timeoutMs, skipped) {
  return new Promise((resolve, reject) => {
    let s;
    try {
      s = new Ctor({ frequency, referenceFrame: 'device' });
    } catch (e) {
      reject(e);
      return;
    }
    let first = true;
    const timer = setTimeout(() => {
      try {
        s.stop();
      } catch {}
      reject(codedError('NO_SENSORS', `${Ctor.name || 'sensor'} delivered no reading`));
    }, timeoutMs);
    s.addEventListener('reading', () => {
      if (![s.timestamp, s.x, s.y, s.z].every(Number.isFinite)) {
        skipped.n++;
        return;
      }
      buf.push(s.timestamp, s.x, s.y, s.z);
      onReading();
      if (first) {
        first = false;
        clearTimeout(timer);
        resolve(s);
      }
    });
    s.addEventListener('error', (ev) => {
      clearTimeout(timer);
      const err = ev && ev.error ? ev.error : ev;
      const denied = err && (err.name === 'NotAllowedError' || err.name === 'SecurityError');
      if (first) {
        first = false;
        reject(codedError(denied ? 'PERMISSION_DENIED' : 'NO_SENSORS', `${Ctor.name || 'sensor'}: ${err && (err.message || err.name)}`));
      }
    });
    s.start();
  });
}

/**
 * Start recording. Options: `frequency` (Hz, default 100), `useMagnetometer` (default true),
 * `preferDeviceMotion` (skip the Generic Sensor API), `onUpdate(counts)` (called per reading,
 * throttled by the caller), `timeoutMs` (wait for a first reading, default 2000), `env` (the
 * global object to use; for tests).
 * Resolves to a recorder `{source, counts, elapsedMs, stop()}`; `stop()` returns the capture for
 * `Recording.fromCapture`. Rejects with code `NO_SENSORS` or `PERMISSION_DENIED`.
 */
export async function recordSensors(options = {}) {
  const env = options.env || globalThis;
  const frequency = options.frequency ?? 100;
  const timeoutMs = options.timeoutMs ?? 2000;
  const onUpdate = typeof options.onUpdate === 'function' ? options.onUpdate : null;
  const now = () => (env.performance && env.performance.now ? env.performance.now() : Date.now());
  const t0 = now();
  const warnings = [];

  const acc = growable();
  const gyr = growable();
  const mag = growable();
  const counts = () => ({ acc: acc.length, gyr: gyr.length, mag: mag.length });
  const skipped = { acc: { n: 0 }, gyr: { n: 0 }, mag: { n: 0 } };
  // The recorder's warnings and, at stop(), those about readings without a value.
  const skippedWarnings = () =>
    Object.entries(skipped)
      .filter(([, c]) => c.n > 0)
      .map(([k, c]) => `${c.n} ${k} reading(s) without a value (null) were not recorded`);
  const tick = () => onUpdate && onUpdate(counts());

  // Magnetometer (Generic Sensor API only; optional, behind a flag in Chrome).
  const startMag = async () => {
    if (options.useMagnetometer === false || typeof env.Magnetometer !== 'function') return null;
    if (!(await permitted(env, 'magnetometer'))) {
      warnings.push('magnetometer permission denied: recording 6-DoF');
      return null;
    }
    try {
      return await startSensor(env.Magnetometer, frequency, mag, tick, timeoutMs, skipped.mag);
    } catch (e) {
      warnings.push(`magnetometer unavailable (${e.message}): recording 6-DoF`);
      return null;
    }
  };

  const generic =
    !options.preferDeviceMotion && typeof env.Accelerometer === 'function' && typeof env.Gyroscope === 'function';
  if (generic) {
    const ok = (await permitted(env, 'accelerometer')) && (await permitted(env, 'gyroscope'));
    if (ok) {
      try {
        const sensors = await Promise.all([
          startSensor(env.Accelerometer, frequency, acc, tick, timeoutMs, skipped.acc),
          startSensor(env.Gyroscope, frequency, gyr, tick, timeoutMs, skipped.gyr),
        ]);
        const m = await startMag();
        if (m) sensors.push(m);
        return {
          source: 'generic-sensor',
          get counts() {
            return counts();
          },
          get elapsedMs() {
            return now() - t0;
          },
          warnings,
          stop() {
            for (const s of sensors) {
              try {
                s.stop();
              } catch {}
            }
            const streams = { acc: acc.take(), gyr: gyr.take(), timeUnit: 'ms' };
            if (mag.length > 1) streams.mag = mag.take();
            return { source: 'generic-sensor', streams, warnings: [...warnings, ...skippedWarnings()] };
          },
        };
      } catch (e) {
        warnings.push(`Generic Sensor API failed (${e.message}); falling back to DeviceMotion`);
      }
    } else {
      warnings.push('Generic Sensor permission denied; falling back to DeviceMotion');
    }
  }

  const DME = env.DeviceMotionEvent;
  if (typeof DME !== 'function' && typeof DME !== 'object') {
    throw codedError('NO_SENSORS', 'this device exposes no motion sensors (no Generic Sensor API, no DeviceMotionEvent)');
  }
  if (DME && typeof DME.requestPermission === 'function') {
    let state;
    try {
      state = await DME.requestPermission();
    } catch (e) {
      throw codedError('PERMISSION_DENIED', `motion sensor permission request failed (call recordSensors from a tap or click): ${e && e.message}`);
    }
    if (state !== 'granted') throw codedError('PERMISSION_DENIED', `motion sensor permission: ${state}`);
  }
  // Every event is kept as it came (a missing value as NaN): Recording.fromCapture drops those
  // without a value and says how many; the capture itself loses nothing.
  const ts = growable(); // t = timeStamp, values = accelerationIncludingGravity
  const rot = [];
  const intervals = [];
  const num = (v) => (typeof v === 'number' ? v : NaN);
  // Events with a complete acceleration / rotation rate (Chrome often sends the first event
  // with rotationRate null; a device without a gyroscope, every one).
  let withAcc = 0;
  let withRot = 0;
  let complete = 0;
  let resolveFirst;
  const first = new Promise((r) => (resolveFirst = r));
  const handler = (e) => {
    const a = e.accelerationIncludingGravity || {};
    const r = e.rotationRate || {};
    const av = [num(a.x), num(a.y), num(a.z)];
    const rv = [num(r.alpha), num(r.beta), num(r.gamma)];
    ts.push(num(e.timeStamp), av[0], av[1], av[2]);
    rot.push(rv[0], rv[1], rv[2]);
    intervals.push(num(e.interval));
    const okAcc = av.every(Number.isFinite);
    const okRot = rv.every(Number.isFinite);
    withAcc += okAcc ? 1 : 0;
    withRot += okRot ? 1 : 0;
    complete += okAcc && okRot ? 1 : 0;
    tick();
    resolveFirst(true);
  };
  env.addEventListener('devicemotion', handler);
  const got = await Promise.race([first, new Promise((r) => setTimeout(() => r(false), timeoutMs))]);
  if (!got) {
    env.removeEventListener('devicemotion', handler);
    throw codedError('NO_SENSORS', 'no devicemotion event arrived: this device has no motion sensors (or the page is not in a secure context)');
  }
  const magSensor = await startMag();
  return {
    source: 'devicemotion',
    get counts() {
      return { acc: withAcc, gyr: withRot, mag: mag.length };
    },
    get elapsedMs() {
      return now() - t0;
    },
    warnings,
    stop() {
      env.removeEventListener('devicemotion', handler);
      if (magSensor) {
        try {
          magSensor.stop();
        } catch {}
      }
      const taken = ts.take();
      const deviceMotion = {
        timeStamp: taken.t,
        interval: Float64Array.from(intervals),
        acc: taken.values,
        rotationRate: Float64Array.from(rot),
      };
      if (mag.length > 1) deviceMotion.mag = mag.take();
      const n = taken.t.length;
      const more = skippedWarnings();
      if (withRot === 0) {
        more.push(`none of the ${n} devicemotion events had a rotation rate: this device has no gyroscope (or the browser does not expose it); Recording.fromCapture fails with NO_SENSORS`);
      } else if (withAcc === 0) {
        more.push(`none of the ${n} devicemotion events had an acceleration; Recording.fromCapture fails with NO_SENSORS`);
      } else if (complete < n) {
        more.push(`${n - complete} of ${n} devicemotion events had no value (null; ${n - withRot} without a rotation rate, ${n - withAcc} without an acceleration): Recording.fromCapture drops them`);
      }
      return { source: 'devicemotion', deviceMotion, warnings: [...warnings, ...more] };
    },
  };
}
