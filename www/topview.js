// The top view (x east, y north when the heading is magnetic; level axes otherwise) on a 2-D canvas: equal scale, metre grid, rest markers, loop
// closures, start/end, the reference path when there is one.

import { colorOf, COLORS } from './colors.js';

// The colours of the canvas: the page's CSS variables (light or dark theme). The reference path
// is pure black on the light background, pure white on the dark one: a colour nothing else here
// is drawn in (see refPixels).
function theme() {
  const cs = getComputedStyle(document.documentElement);
  const v = (name, fallback) => cs.getPropertyValue(name).trim() || fallback;
  return { bg: v('--top-bg', '#fbfcfd'), grid: v('--top-grid', '#e5eaef'), label: v('--top-label', '#6b7a89'), ref: v('--top-ref', '#000000'), halo: v('--top-halo', '') };
}

/** `#rrggbb` → [r, g, b]. */
function rgb(hex) {
  const m = /^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(hex);
  return m ? [1, 2, 3].map((i) => parseInt(m[i], 16)) : [0, 0, 0];
}

function niceStep(span) {
  const raw = span / 6;
  const p = 10 ** Math.floor(Math.log10(raw || 1));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function fmtM(v, step) {
  const d = step >= 1 ? 0 : Math.min(3, Math.ceil(-Math.log10(step)));
  return `${v.toFixed(d)} m`;
}

export class TopView {
  constructor(canvas, scaleLabel) {
    this.canvas = canvas;
    this.scaleLabel = scaleLabel;
    this.path = null;
    this.mode = 'time';
    this.axisWords = 'x east, y north'; // set by the page from the navigation's heading kind
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  setPath(path, mode) {
    this.path = path;
    this.mode = mode;
    this.draw();
  }

  setMode(mode) {
    this.mode = mode;
    this.draw();
  }

  draw() {
    const cv = this.canvas;
    const dpr = Math.min(2, window.devicePixelRatio || 1);
    const W = Math.max(1, Math.round(cv.clientWidth * dpr));
    const H = Math.max(1, Math.round(cv.clientHeight * dpr));
    if (cv.width !== W || cv.height !== H) {
      cv.width = W;
      cv.height = H;
    }
    const ctx = cv.getContext('2d');
    const th = theme();
    this.theme = th;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = th.bg;
    ctx.fillRect(0, 0, W, H);
    const path = this.path;
    if (!path) return;
    ctx.scale(dpr, dpr);
    const w = W / dpr;
    const h = H / dpr;
    const pad = 34;
    const { p, n } = path;
    // Bounds over the path and the reference (x, y only).
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    const grow = (a) => {
      for (let i = 0; i + 2 < a.length; i += 3) {
        if (a[i] < x0) x0 = a[i];
        if (a[i] > x1) x1 = a[i];
        if (a[i + 1] < y0) y0 = a[i + 1];
        if (a[i + 1] > y1) y1 = a[i + 1];
      }
    };
    grow(p);
    if (path.ref) grow(path.ref);
    const span = Math.max(x1 - x0, y1 - y0, 0.5);
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    const s = Math.min((w - 2 * pad) / span, (h - 2 * pad) / span);
    const X = (x) => w / 2 + (x - cx) * s;
    const Y = (y) => h / 2 - (y - cy) * s;

    // Grid with metre labels.
    const step = niceStep(Math.max((w - 2 * pad) / s, (h - 2 * pad) / s));
    ctx.lineWidth = 1;
    ctx.strokeStyle = th.grid;
    ctx.fillStyle = th.label;
    ctx.font = '10px system-ui, sans-serif';
    const gx0 = Math.floor((cx - w / 2 / s) / step) * step;
    const gy0 = Math.floor((cy - h / 2 / s) / step) * step;
    ctx.beginPath();
    for (let gx = gx0; X(gx) <= w; gx += step) {
      ctx.moveTo(Math.round(X(gx)) + 0.5, 0);
      ctx.lineTo(Math.round(X(gx)) + 0.5, h);
    }
    for (let gy = gy0; Y(gy) >= 0; gy += step) {
      ctx.moveTo(0, Math.round(Y(gy)) + 0.5);
      ctx.lineTo(w, Math.round(Y(gy)) + 0.5);
    }
    ctx.stroke();
    ctx.textBaseline = 'top';
    // (a label that would not fit whole before the right edge is left out, not cut)
    for (let gx = gx0; X(gx) <= w; gx += step) {
      const label = fmtM(gx, step);
      if (X(gx) > 24 && X(gx) + 3 + ctx.measureText(label).width <= w - 2) ctx.fillText(label, X(gx) + 3, h - 13);
    }
    for (let gy = gy0; Y(gy) >= 0; gy += step) if (Y(gy) < h - 26) ctx.fillText(fmtM(gy, step), 3, Y(gy) + 2);
    if (this.scaleLabel) this.scaleLabel.textContent = `grid ${fmtM(step, step)} · ${this.axisWords}`;

    // North arrow (the frame is ENU).
    ctx.save();
    ctx.translate(w - 18, 22);
    ctx.fillStyle = th.label;
    ctx.beginPath();
    ctx.moveTo(0, -10);
    ctx.lineTo(6, 6);
    ctx.lineTo(0, 2);
    ctx.lineTo(-6, 6);
    ctx.closePath();
    ctx.fill();
    ctx.font = 'bold 10px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.fillText(path.heading === 'absolute' ? 'N' : 'y', 0, 8);
    ctx.restore();

    // The path, one segment per decimated step (coloured).
    const u = this.mode === 'mag' ? path.uMag : path.uTime;
    ctx.lineCap = 'round';
    // On the dark background the time ramp's dark purple start would vanish: a light halo under
    // the whole path keeps every part of it visible.
    if (th.halo) {
      ctx.strokeStyle = th.halo;
      ctx.lineWidth = 4.6;
      ctx.lineJoin = 'round';
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        if (i === 0) ctx.moveTo(X(p[0]), Y(p[1]));
        else ctx.lineTo(X(p[3 * i]), Y(p[3 * i + 1]));
      }
      ctx.stroke();
    }
    ctx.lineWidth = 2.2;
    for (let i = 1; i < n; i++) {
      const [r, g, b] = colorOf(this.mode, u[i]);
      ctx.strokeStyle = `rgb(${r | 0},${g | 0},${b | 0})`;
      ctx.beginPath();
      ctx.moveTo(X(p[3 * i - 3]), Y(p[3 * i - 2]));
      ctx.lineTo(X(p[3 * i]), Y(p[3 * i + 1]));
      ctx.stroke();
    }

    // Loop closures, rest periods, start and end.
    ctx.save();
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = COLORS.loop;
    ctx.lineWidth = 2;
    for (const [a, b] of path.loops) {
      ctx.beginPath();
      ctx.moveTo(X(a[0]), Y(a[1]));
      ctx.lineTo(X(b[0]), Y(b[1]));
      ctx.stroke();
    }
    ctx.restore();
    const dot = (x, y, r, fill) => {
      ctx.beginPath();
      ctx.arc(X(x), Y(y), r, 0, 2 * Math.PI);
      ctx.fillStyle = fill;
      ctx.fill();
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = th.bg; // (not the reference's colour)
      ctx.stroke();
    };
    // Rest periods as rings: they often sit under the start and end dots.
    ctx.lineWidth = 3;
    ctx.strokeStyle = COLORS.rest;
    for (const q of path.rest) {
      ctx.beginPath();
      ctx.arc(X(q[0]), Y(q[1]), 11, 0, 2 * Math.PI);
      ctx.stroke();
    }
    dot(p[0], p[1], 6.5, COLORS.start);
    dot(p[3 * n - 3], p[3 * n - 2], 6.5, COLORS.end);

    // The reference last, above the estimate (which may drift far from it) and the markers (a
    // device that moved centimetres has its whole reference under the start's rest ring).
    if (path.ref) {
      ctx.save();
      ctx.setLineDash([5, 4]);
      ctx.strokeStyle = th.ref;
      ctx.lineWidth = 2.5;
      ctx.beginPath();
      for (let i = 0; i + 2 < path.ref.length; i += 3) {
        const fx = X(path.ref[i]);
        const fy = Y(path.ref[i + 1]);
        if (i === 0) ctx.moveTo(fx, fy);
        else ctx.lineTo(fx, fy);
      }
      ctx.stroke();
      ctx.restore();
    }
  }

  /** For tests: the number of pixels of the reference's colour (visible, not covered by the estimate). */
  refPixels() {
    const ctx = this.canvas.getContext('2d');
    const d = ctx.getImageData(0, 0, this.canvas.width, this.canvas.height).data;
    const ref = rgb(this.theme?.ref ?? '#000000');
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - ref[0]) + Math.abs(d[i + 1] - ref[1]) + Math.abs(d[i + 2] - ref[2]) < 24) n++;
    return n;
  }

  /** For tests: the number of pixels that differ from the background. */
  litPixels() {
    const ctx = this.canvas.getContext('2d');
    const d = ctx.getImageData(0, 0, this.canvas.width, this.canvas.height).data;
    const bg = rgb(this.theme?.bg ?? '#fbfcfd');
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 60) lit++;
    return lit;
  }
}
