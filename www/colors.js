// Colour ramps of the trajectory views (shared by the 3-D and top views, and the legend's CSS).

const VIRIDIS = [
  [0x44, 0x01, 0x54],
  [0x3b, 0x52, 0x8b],
  [0x21, 0x91, 0x8c],
  [0x5e, 0xc9, 0x62],
  [0xfd, 0xe7, 0x25],
];
// Magnetic weight: 0 (disturbed) red → amber → 1 (homogeneous) teal.
const WEIGHT = [
  [0xd6, 0x28, 0x39],
  [0xf4, 0xa2, 0x61],
  [0x2a, 0x9d, 0x8f],
];

function ramp(stops, u) {
  const x = Math.min(1, Math.max(0, Number.isFinite(u) ? u : 0)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x));
  const f = x - i;
  const a = stops[i];
  const b = stops[i + 1];
  return [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f];
}

/** RGB (0–255) of a sample: `mode` 'time' (u = fraction of the recording) or 'mag' (u = weight). */
export function colorOf(mode, u) {
  return ramp(mode === 'mag' ? WEIGHT : VIRIDIS, u);
}

export const COLORS = {
  rest: '#2ec4b6',
  start: '#ffd166',
  end: '#ef476f',
  loop: '#f77f00',
  reference: '#8a99a8',
};
