#!/usr/bin/env python3
"""The floor of any accelerometer calibration on a BROAD recording (README, Status).

Position @ 10 s integrating the accelerometer with the optical reference's own orientation (a
perfect gyro), windows of 10 s every 5 s, with the accelerometer model
f' = f + M f + b (12 parameters) fitted *to the reference* by least squares: the position error at
each window's end is linear in (M, b). Printed: raw; the best constant bias; all 12 free; all 12
within DESIGN §9's ranges (|scale| <= 2 %, |off-diagonal| <= 1 deg, |bias| <= 0.2 m/s^2, by
projected gradient); and each fitted on the even windows, scored on the odd ones.

Usage: python3 bench/acc_oracle.py [BROAD_DIR] (default ../shared/data/broad); needs numpy.
This is a development measurement, not part of the tests.
"""
import os
import sys

import numpy as np

G = 9.8128  # Berlin (the bench's BROAD_GRAVITY)
TRIALS = [
    "05_undisturbed_slow_rotation_with_breaks_B",
    "14_undisturbed_slow_translation_with_breaks_B",
    "31_disturbed_stationary_magnet_D",
]


def rot(q):
    w, x, y, z = q.T
    r = np.empty((len(q), 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def windows(d, name):
    imu = np.genfromtxt(os.path.join(d, f"{name}.imu.csv"), delimiter=",", skip_header=1)
    ref = np.genfromtxt(os.path.join(d, f"{name}.ref.csv"), delimiter=",", skip_header=1)
    t, f, q, p = imu[:, 0], imu[:, 1:4], ref[:, 1:5], ref[:, 5:8]
    dt = np.median(np.diff(t))
    ok = np.isfinite(q).all(1) & np.isfinite(p).all(1)
    qn = np.nan_to_num(q)
    # As the metric integrates: sample k's force over (t_{k-1}, t_k], turned by the reference's
    # orientation at t_{k-1} and its rotation to the interval's middle, f + dt/2 (w x f), with w
    # the reference's own rate (small-angle: twice the vector part of q_{k-1}* q_k, over dt).
    w0, v0q = qn[:-1, 0:1], -qn[:-1, 1:4]  # conjugate of q_{k-1}
    w1, v1q = qn[1:, 0:1], qn[1:, 1:4]
    rel_v = w0 * v1q + w1 * v0q + np.cross(v0q, v1q)
    dts = np.diff(t)[:, None]
    omega = np.vstack([np.zeros((1, 3)), 2 * rel_v / dts])
    half = np.vstack([np.zeros((1, 1)), 0.5 * dts])
    skew = np.zeros((len(t), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -omega[:, 2], omega[:, 1], -omega[:, 0]
    skew[:, 1, 0], skew[:, 2, 0], skew[:, 2, 1] = omega[:, 2], -omega[:, 1], omega[:, 0]
    r_prev = rot(np.vstack([qn[:1], qn[:-1]]))
    r = np.einsum("nij,njk->nik", r_prev, np.eye(3)[None] + half[:, :, None] * skew)
    # the nav-frame contribution of each parameter: M_ij -> R[:, :, i] f_j, b_i -> R[:, :, i]
    cols = [r[:, :, i] * f[:, j : j + 1] for i in range(3) for j in range(3)]
    cols += [r[:, :, i] for i in range(3)]
    cols = np.stack(cols, 2)
    base = np.einsum("nij,nj->ni", r, f) - [0, 0, G]
    w, step = int(round(10 / dt)), int(round(5 / dt))
    h = max(1, int(round(0.05 / dt)))  # the metric's reference velocity: ±0.05 s central difference
    rows, rhs = [], []
    for s in range(h, len(t) - w, step):
        e = s + w
        if not ok[s - h : e + 1].all():
            continue
        v0 = (p[s + h] - p[s - h]) / (t[s + h] - t[s - h])
        wk = dt * (t[e] - t[s + 1 : e + 1]) + 0.5 * dt * dt
        rows.append(np.einsum("n,nij->ij", wk, cols[s + 1 : e + 1]))
        rhs.append(p[e] - p[s] - v0 * (t[e] - t[s]) - np.einsum("n,ni->i", wk, base[s + 1 : e + 1]))
    return np.concatenate(rows), np.concatenate(rhs), len(rows)


def rms(r):
    return np.sqrt((r.reshape(-1, 3) ** 2).sum(1).mean())


def box_lsq(a, b, lim, iterations=200_000):
    h, c = a.T @ a, a.T @ b
    step = 1 / np.linalg.eigvalsh(h).max()
    x = np.zeros(a.shape[1])
    for _ in range(iterations):
        x = np.clip(x - step * (h @ x - c), -lim, lim)
    return x


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../../shared/data/broad")
    lim = np.array([0.02 if i in (0, 4, 8) else np.radians(1.0) for i in range(9)] + [0.2] * 3)
    for name in TRIALS:
        a, b, n = windows(d, name)
        even = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in range(0, n, 2)])
        odd = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in range(1, n, 2)])
        xb = np.linalg.lstsq(a[:, 9:], b, rcond=None)[0]
        x = np.linalg.lstsq(a, b, rcond=None)[0]
        xe = np.linalg.lstsq(a[even], b[even], rcond=None)[0]
        xl = box_lsq(a, b, lim)
        xle = box_lsq(a[even], b[even], lim)
        print(f"{name[:2]}: {n} windows; position @ 10 s with the reference orientation (m)")
        print(f"  raw {rms(b):.3f}; best constant bias {rms(b - a[:, 9:] @ xb):.3f}")
        print(f"  12 free {rms(b - a @ x):.3f} (even -> odd {rms(b[odd] - a[odd] @ xe):.3f}); bias {np.round(x[9:], 3)}, M {np.round(x[:9], 4)}")
        print(f"  12 within DESIGN's ranges {rms(b - a @ xl):.3f} (even -> odd {rms(b[odd] - a[odd] @ xle):.3f})")


if __name__ == "__main__":
    main()
