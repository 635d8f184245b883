// Time series (uPlot): raw vs calibrated signals of one sensor, and the magnetometer weight.
// Long recordings are decimated to at most MAX_POINTS by keeping each bucket's extreme sample
// (so peaks survive), the same sample index for every series.

import uPlot from './gen/vendor/uplot/uPlot.esm.js';

const MAX_POINTS = 3000;
const RAD2DEG = 180 / Math.PI;
const AXES = ['x', 'y', 'z'];

/** The plots' colours: the page's CSS variables (light or dark theme), read at each drawing. */
function theme() {
  const cs = getComputedStyle(document.documentElement);
  const v = (name, fallback) => cs.getPropertyValue(name).trim() || fallback;
  const list = (name, fallback) => v(name, fallback).split(',').map((c) => c.trim());
  return {
    axis: v('--plot-axis', '#3c4854'),
    grid: v('--plot-grid', 'rgba(0, 0, 0, 0.08)'),
    raw: list('--plot-raw', '#f4a3a8, #a8d5a2, #a9c6ef'),
    cal: list('--plot-cal', '#c0392b, #2e8b3d, #1f5fbf'),
    weight: v('--plot-weight', '#2a9d8f'),
  };
}

/** uPlot axes in the theme's colours (values, labels, ticks and grid). */
function themed(axes, th) {
  return axes.map((a) => ({ stroke: th.axis, ...a, grid: { stroke: th.grid, ...a.grid }, ticks: { stroke: th.grid, ...a.ticks } }));
}

/** Indices to plot: every sample when short; else per bucket the sample furthest from the bucket mean of `ref`. */
function pickIndices(n, ref) {
  if (n <= MAX_POINTS) return Uint32Array.from({ length: n }, (_, i) => i);
  const buckets = Math.floor(MAX_POINTS / 2);
  const out = [];
  for (let b = 0; b < buckets; b++) {
    const i0 = Math.floor((b * n) / buckets);
    const i1 = Math.max(i0 + 1, Math.floor(((b + 1) * n) / buckets));
    let lo = i0;
    let hi = i0;
    for (let i = i0; i < i1; i++) {
      if (ref[i] < ref[lo]) lo = i;
      if (ref[i] > ref[hi]) hi = i;
    }
    if (lo === hi) out.push(lo);
    else out.push(Math.min(lo, hi), Math.max(lo, hi));
  }
  return Uint32Array.from(out);
}

/**
 * The magnetometer weight as a line that can be read: per-sample weights of a fast sensor swing
 * between 0 and 1 from one sample to the next (a solid band when drawn). Buckets of at least
 * 0.25 s (and at most MAX_POINTS / 2 of them), and their mean: a disturbance (weights near 0
 * for a while) still shows as a dip. Returns [t, mean] with `window` (words).
 */
function weightSeries(t, w) {
  const n = t.length;
  const dur = n > 1 ? t[n - 1] - t[0] : 0;
  const rate = dur > 0 ? (n - 1) / dur : 1;
  const size = Math.max(1, Math.round(rate * 0.25), Math.ceil(n / (MAX_POINTS / 2)));
  const ts = [];
  const mean = [];
  for (let i0 = 0; i0 < n; i0 += size) {
    const i1 = Math.min(n, i0 + size);
    let sum = 0;
    for (let i = i0; i < i1; i++) sum += w[i];
    ts.push((t[i0] + t[i1 - 1]) / 2);
    mean.push(sum / (i1 - i0));
  }
  // (the line spans the recording's whole time, as the signals' plot does: the two share one axis)
  if (n > 0) {
    ts[0] = t[0];
    if (ts.length === 1) ts.push(t[n - 1]), mean.push(mean[0]);
    else ts[ts.length - 1] = t[n - 1];
  }
  const out = [ts, mean];
  out.window = size === 1 ? 'each sample' : `${(size / rate).toFixed(2)} s`;
  return out;
}

function norms(v, n) {
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) out[i] = Math.hypot(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  return out;
}

// Shade the rest periods (times in s) behind the series, within the plotting area: zoomed in, a
// rest that starts before the shown range must not spill over the axis and its label.
function restShading(spans) {
  return (u) => {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    ctx.save();
    ctx.fillStyle = 'rgba(46, 196, 182, 0.13)';
    for (const s of spans) {
      const a = Math.max(left, u.valToPos(s.t_start, 'x', true));
      const b = Math.min(left + width, u.valToPos(s.t_end, 'x', true));
      if (b <= left || a >= left + width) continue; // outside the range shown
      ctx.fillRect(a, top, Math.max(1, b - a), height);
    }
    ctx.restore();
  };
}

// The two plots share one time axis: the same cursor (uPlot's sync by key), the same zoom (the
// setScale hook below passes a plot's x range to the other) and the same plotting area (equal
// left and right axis sizes), so that a time is at the same x in both.
const SYNC_KEY = 'imu-selfcal-time';
const LEFT = 56; // the left axis (its values), plus its label's 30 px
const RIGHT = 50; // the signals' second (µT) axis, and the weight plot's blank one that matches it

/** A key's pan or zoom of a plot's time axis; false for a key that does nothing. */
function keyZoom(u, key) {
  const xs = u.data[0];
  if (!xs || xs.length < 2) return false;
  const [lo, hi] = [xs[0], xs[xs.length - 1]];
  const { min, max } = u.scales.x;
  const span = max - min;
  let next = null;
  if (key === 'ArrowLeft' || key === 'ArrowRight') {
    const shift = (key === 'ArrowLeft' ? -0.2 : 0.2) * span;
    const a = Math.min(Math.max(min + shift, lo), hi - span);
    next = { min: a, max: a + span };
  } else if (key === '+' || key === '=' || key === '-' || key === '_') {
    const f = key === '+' || key === '=' ? 0.8 : 1.25;
    const mid = (min + max) / 2;
    const half = Math.min((span * f) / 2, (hi - lo) / 2);
    const a = Math.min(Math.max(mid - half, lo), hi - 2 * half);
    next = { min: a, max: a + 2 * half };
  } else if (key === '0' || key === 'Home') {
    next = { min: lo, max: hi };
  }
  if (!next) return false;
  u.setScale('x', next);
  return true;
}

export class Plots {
  constructor(signalsEl, weightEl) {
    this.signalsEl = signalsEl;
    this.weightEl = weightEl;
    this.sig = null;
    this.wt = null;
    this.wtRight = false;
    this.syncing = false;
    new ResizeObserver(() => this.resize()).observe(signalsEl);
    // Keyboard: each plot takes focus; ← → pan, + − zoom the time axis (the other plot follows),
    // 0 or Home shows it all.
    for (const [el, plot] of [[signalsEl, () => this.sig], [weightEl, () => this.wt]]) {
      el.tabIndex = 0;
      el.setAttribute('role', 'img');
      el.setAttribute('aria-label', `${el === signalsEl ? 'Signals' : 'Magnetometer weight'} over time. Keys: left and right arrows pan, + and − zoom, 0 shows all`);
      el.addEventListener('keydown', (e) => {
        const u = plot();
        if (u && keyZoom(u, e.key)) e.preventDefault();
      });
    }
  }

  /** Options both plots share: the synced cursor and drag-zoom, and zoom passed to the other plot. */
  common(other) {
    return {
      cursor: { drag: { x: true, y: false }, sync: { key: SYNC_KEY, scales: ['x', null] } },
      hooks: {
        drawClear: [restShading(this.rest)],
        setScale: [
          (u, key) => {
            const o = other();
            if (key !== 'x' || this.syncing || !o) return;
            const { min, max } = u.scales.x;
            if (o.scales.x.min === min && o.scales.x.max === max) return;
            this.syncing = true;
            try {
              o.setScale('x', { min, max });
            } finally {
              this.syncing = false;
            }
          },
        ],
      },
    };
  }

  /** The x (time) range each plot shows, and where its plotting area is on the page (CSS px). */
  xState() {
    const one = (u) => {
      if (!u) return null;
      const r = u.over.getBoundingClientRect();
      // (bbox: the plotting area in canvas pixels)
      return { min: u.scales.x.min, max: u.scales.x.max, left: r.left, width: r.width, bbox: { ...u.bbox } };
    };
    return { sig: one(this.sig), wt: one(this.wt) };
  }

  width() {
    return Math.max(260, this.signalsEl.clientWidth || 600);
  }

  resize() {
    const w = this.width();
    if (this.sig && Math.abs(this.sig.width - w) > 2) this.sig.setSize({ width: w, height: this.sig.height });
    if (this.wt && Math.abs(this.wt.width - w) > 2) this.wt.setSize({ width: w, height: this.wt.height });
  }

  /**
   * `raw`, `cal`: recording data; `traj`: the trajectory (t, magWeight); `rest`: spans;
   * `level`: the weight of a homogeneous field (noise alone), drawn as a dashed line.
   */
  setData(raw, cal, traj, rest, level = null) {
    this.raw = raw;
    this.cal = cal;
    this.traj = traj;
    this.rest = rest;
    this.level = level;
    // a new recording: its plots start unzoomed (the signals plot is redrawn by show())
    this.sig?.destroy();
    this.sig = null;
    this.drawWeight();
  }

  destroy() {
    this.sig?.destroy();
    this.wt?.destroy();
    this.sig = this.wt = null;
  }

  /** Draw both plots again in the current theme's colours, keeping the zoom. */
  retheme() {
    if (!this.raw) return;
    this.drawWeight(this.wt ? { min: this.wt.scales.x.min, max: this.wt.scales.x.max } : null);
    this.show(this.sensor);
  }

  /** `sensor`: 'acc', 'gyr', 'mag' or 'norm'. */
  show(sensor) {
    const { raw, cal } = this;
    if (!raw) return;
    this.sensor = sensor;
    this.sig?.destroy();
    const n = raw.t.length;
    const th = theme();
    const [RAW, CAL] = [th.raw, th.cal];
    const series = [{ label: 't (s)', value: (u, v) => (v == null ? '' : v.toFixed(2)) }];
    const cols = [];
    let ylabel = '';
    if (sensor === 'norm') {
      const ra = norms(raw.acc, n);
      const ca = norms(cal.acc, n);
      cols.push(ra, ca);
      series.push(
        { label: '|f| raw (m/s²)', stroke: RAW[0], width: 1, scale: 'acc' },
        { label: '|f| calibrated (m/s²)', stroke: CAL[0], width: 1.4, scale: 'acc' },
      );
      if (raw.mag && cal.mag) {
        cols.push(norms(raw.mag, n), norms(cal.mag, n));
        series.push(
          { label: '|m| raw (µT)', stroke: RAW[2], width: 1, scale: 'mag' },
          { label: '|m| calibrated (µT)', stroke: CAL[2], width: 1.4, scale: 'mag' },
        );
      }
      ylabel = 'm/s²';
    } else {
      const src = { acc: [raw.acc, cal.acc], gyr: [raw.gyr, cal.gyr], mag: [raw.mag, cal.mag] }[sensor];
      const unit = { acc: 'm/s²', gyr: '°/s', mag: 'µT' }[sensor];
      ylabel = unit;
      if (!src[0] || !src[1]) {
        this.signalsEl.replaceChildren(Object.assign(document.createElement('p'), { className: 'muted', textContent: 'This recording has no magnetometer.' }));
        this.sig = null;
        return;
      }
      const k = sensor === 'gyr' ? RAD2DEG : 1;
      for (let a = 0; a < 3; a++) {
        const r = new Float64Array(n);
        const c = new Float64Array(n);
        for (let i = 0; i < n; i++) {
          r[i] = src[0][3 * i + a] * k;
          c[i] = src[1][3 * i + a] * k;
        }
        cols.push(r, c);
        series.push(
          { label: `${AXES[a]} raw`, stroke: RAW[a], width: 1 },
          { label: `${AXES[a]} calibrated`, stroke: CAL[a], width: 1.3 },
        );
      }
    }
    const idx = pickIndices(n, cols[1]);
    const pick = (a) => Array.from(idx, (i) => a[i]);
    const data = [pick(raw.t), ...cols.map(pick)];
    const axes = [{ label: 'time (s)', size: 36 }, { label: ylabel, size: LEFT }];
    const scales = { x: { time: false } };
    const right = sensor === 'norm' && Boolean(raw.mag);
    if (right) {
      axes.push({ side: 1, scale: 'mag', label: 'µT', size: RIGHT, grid: { show: false } });
      axes[1].scale = 'acc';
    }
    // the weight plot gets (or loses) the blank right axis that keeps the two areas equal
    if (right !== this.wtRight) {
      this.wtRight = right;
      this.drawWeight(this.sig ? { min: this.sig.scales.x.min, max: this.sig.scales.x.max } : null);
    }
    this.signalsEl.replaceChildren();
    const zoom = this.wt ? { min: this.wt.scales.x.min, max: this.wt.scales.x.max } : null;
    this.sig = new uPlot(
      {
        width: this.width(),
        height: 260,
        scales,
        series,
        axes: themed(axes, th),
        ...this.common(() => this.wt),
        legend: { live: true },
      },
      data,
      this.signalsEl,
    );
    // a new sensor keeps the time range the user zoomed to
    if (zoom && Number.isFinite(zoom.min)) this.sig.setScale('x', zoom);
  }

  /** `zoom`: the time range to show ({min, max}; default: all). */
  drawWeight(zoom = null) {
    this.wt?.destroy();
    this.weightEl.replaceChildren();
    const { traj } = this;
    const data = weightSeries(traj.t, traj.magWeight);
    // the homogeneous level only where the magnetometer was used (a 6-DoF run's weights are 0)
    const level = this.level && traj.magWeight.some((w) => w > 0) ? this.level : null;
    const th = theme();
    const axes = [{ label: 'time (s)', size: 36 }, { label: 'weight', size: LEFT, values: (u, v) => v.map((x) => x.toFixed(1)) }];
    if (this.wtRight) axes.push({ side: 1, label: '', size: RIGHT, values: (u, v) => v.map(() => ''), grid: { show: false }, ticks: { show: false } });
    this.wt = new uPlot(
      {
        width: this.width(),
        height: 150,
        scales: { x: { time: false }, y: { range: [0, 1.05] } },
        series: [
          { label: 't (s)', value: (u, v) => (v == null ? '' : v.toFixed(2)) },
          { label: `weight (mean over ${data.window})`, stroke: th.weight, fill: `${th.weight}29` /* (#rrggbb + alpha 0.16) */, width: 1.3 },
          ...(level ? [{ label: 'homogeneous field', stroke: th.axis, dash: [5, 4], width: 1 }] : []),
        ],
        axes: themed(axes, th),
        ...this.common(() => this.sig),
      },
      level ? [data[0], data[1], data[0].map(() => level)] : data.slice(0, 2),
      this.weightEl,
    );
    if (zoom && Number.isFinite(zoom.min)) this.wt.setScale('x', zoom);
  }
}
