//! A walking route in the horizontal plane, parametrised by arc length `s` (m).
//!
//! The route is a sequence of straight legs joined by smooth turns. In a turn the heading
//! follows a quintic smoothstep, `ψ(σ) = ψ₀ + Δψ (10σ³ − 15σ⁴ + 6σ⁵)`, so the curvature
//! `κ = dψ/ds` starts and ends at zero and is C¹: a walker following the route at a smooth
//! speed has a C² position (continuous acceleration, no jumps of lateral acceleration at the
//! start of a turn as a line-plus-circle route would have).
//!
//! A loop route is one "lap" that closes exactly (the leg lengths are solved for closure);
//! longer walks repeat the lap, the way a person walks the same office corridors again.

use glam::DVec2;

/// Gauss–Legendre 5-point nodes and weights on [−1, 1]: exact for polynomials of degree 9,
/// i.e. at machine precision for the smooth integrands over the short pieces used here.
const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];

/// Arc length of one tabulated piece of a turn (m); keeps the quadrature at machine precision.
const TURN_PIECE_M: f64 = 0.05;

/// Quintic smoothstep `10σ³ − 15σ⁴ + 6σ⁵` (0→1 with zero first and second derivatives at the
/// ends), clamped outside [0, 1].
pub(crate) fn smoothstep5(x: f64) -> f64 {
    let u = x.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// Derivative of [`smoothstep5`] with respect to its argument.
pub(crate) fn smoothstep5_d(x: f64) -> f64 {
    if !(0.0..=1.0).contains(&x) {
        return 0.0;
    }
    30.0 * x * x * (1.0 - x) * (1.0 - x)
}

#[derive(Debug, Clone)]
enum Kind {
    Straight,
    /// Heading change `dpsi` (rad) over the segment; `nodes[j]` = position at the start of
    /// piece j relative to the segment start (m), pieces of arc length `piece`.
    Turn {
        dpsi: f64,
        piece: f64,
        nodes: Vec<DVec2>,
    },
}

#[derive(Debug, Clone)]
struct Segment {
    /// Arc length at the start of the segment within the lap (m).
    s0: f64,
    len: f64,
    /// Position at the segment start (m).
    c0: DVec2,
    /// Heading at the segment start (rad, from +x = east, counter-clockwise).
    psi0: f64,
    kind: Kind,
}

/// A point of the route.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RoutePoint {
    /// Horizontal position (m).
    pub pos: DVec2,
    /// Heading of the tangent (rad, ENU: 0 = east, counter-clockwise).
    pub psi: f64,
    /// Curvature dψ/ds (1/m, positive = turning left).
    pub kappa: f64,
}

/// A planar route: one lap of segments, repeated `laps` times (a straight route has one lap).
#[derive(Debug, Clone)]
pub(crate) struct Route {
    segs: Vec<Segment>,
    lap_len: f64,
    laps: usize,
    /// Heading change per lap (±2π for a loop, 0 for a straight route), so that the heading
    /// stays continuous from lap to lap.
    lap_turn: f64,
    /// Whether the lap closes (the end of every lap is its start).
    pub is_loop: bool,
}

/// Heading of a turn at fraction `u` of its arc length.
fn turn_psi(psi0: f64, dpsi: f64, u: f64) -> f64 {
    psi0 + dpsi * smoothstep5(u)
}

/// ∫ (cos ψ, sin ψ) ds over arc lengths [a, b] of a turn of length `len` (Gauss–Legendre).
fn turn_integral(psi0: f64, dpsi: f64, len: f64, a: f64, b: f64) -> DVec2 {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut acc = DVec2::ZERO;
    for i in 0..5 {
        let s = mid + half * GL_X[i];
        let (sn, cs) = turn_psi(psi0, dpsi, s / len).sin_cos();
        acc += DVec2::new(cs, sn) * GL_W[i];
    }
    acc * half
}

impl Segment {
    fn turn(psi0: f64, dpsi: f64, len: f64) -> (Kind, DVec2) {
        let pieces = (len / TURN_PIECE_M).ceil().max(1.0) as usize;
        let piece = len / pieces as f64;
        let mut nodes = Vec::with_capacity(pieces + 1);
        let mut c = DVec2::ZERO;
        nodes.push(c);
        for j in 0..pieces {
            c += turn_integral(psi0, dpsi, len, j as f64 * piece, (j + 1) as f64 * piece);
            nodes.push(c);
        }
        (Kind::Turn { dpsi, piece, nodes }, c)
    }

    fn eval(&self, s_in_lap: f64) -> RoutePoint {
        let ds = (s_in_lap - self.s0).clamp(0.0, self.len);
        match &self.kind {
            Kind::Straight => {
                let (sn, cs) = self.psi0.sin_cos();
                RoutePoint {
                    pos: self.c0 + DVec2::new(cs, sn) * ds,
                    psi: self.psi0,
                    kappa: 0.0,
                }
            }
            Kind::Turn { dpsi, piece, nodes } => {
                let j = ((ds / piece) as usize).min(nodes.len() - 2);
                let a = j as f64 * piece;
                let pos = self.c0 + nodes[j] + turn_integral(self.psi0, *dpsi, self.len, a, ds);
                let u = ds / self.len;
                RoutePoint {
                    pos,
                    psi: turn_psi(self.psi0, *dpsi, u),
                    kappa: dpsi / self.len * smoothstep5_d(u),
                }
            }
        }
    }
}

/// Description of a loop: heading changes of its turns and the arc length of each turn.
pub(crate) struct LoopSpec {
    /// Heading at the start (rad).
    pub psi0: f64,
    /// Heading change of each turn (rad); they must sum to ±2π.
    pub turns: Vec<f64>,
    /// Arc length of each turn (m).
    pub turn_len: Vec<f64>,
    /// Desired relative leg lengths (one per turn; leg i precedes turn i).
    pub leg_weights: Vec<f64>,
    /// Total arc length of one lap (m).
    pub lap_len: f64,
    /// Shortest acceptable leg (m).
    pub min_leg: f64,
}

impl Route {
    /// A straight route of length `len` (m) with heading `psi0`, starting at the origin.
    pub fn straight(psi0: f64, len: f64) -> Route {
        Route {
            segs: vec![Segment {
                s0: 0.0,
                len,
                c0: DVec2::ZERO,
                psi0,
                kind: Kind::Straight,
            }],
            lap_len: len,
            laps: 1,
            lap_turn: 0.0,
            is_loop: false,
        }
    }

    /// A closed lap starting (and ending) at the middle of leg 0, at the origin, repeated
    /// `laps` times. Leg lengths are the weights scaled to the lap length and then minimally
    /// corrected (least-norm) so that the lap closes exactly and has exactly `lap_len`.
    /// Returns `None` when that needs a leg shorter than `min_leg`.
    pub fn closed_loop(spec: &LoopSpec, laps: usize) -> Option<Route> {
        let n = spec.turns.len();
        if n < 3 || spec.turn_len.len() != n || spec.leg_weights.len() != n || laps == 0 {
            return None;
        }
        // Headings of the legs and displacement of every turn.
        let mut psi = Vec::with_capacity(n);
        let mut h = spec.psi0;
        let mut turn_disp = DVec2::ZERO;
        let mut turn_total = 0.0;
        for i in 0..n {
            psi.push(h);
            let (_, d) = Segment::turn(h, spec.turns[i], spec.turn_len[i]);
            turn_disp += d;
            turn_total += spec.turn_len[i];
            h += spec.turns[i];
        }
        let lap_turn = h - spec.psi0;
        let legs_total = spec.lap_len - turn_total;
        if legs_total < n as f64 * spec.min_leg {
            return None;
        }
        // A L = b: closure (2 rows) and total length (1 row).
        let wsum: f64 = spec.leg_weights.iter().sum();
        let mut l: Vec<f64> = spec
            .leg_weights
            .iter()
            .map(|w| w / wsum * legs_total)
            .collect();
        let rows = |i: usize| [psi[i].cos(), psi[i].sin(), 1.0];
        let b = [-turn_disp.x, -turn_disp.y, legs_total];
        let mut r = b;
        let mut aat = glam::DMat3::ZERO;
        for (i, li) in l.iter().enumerate() {
            let a = rows(i);
            for (rr, ar) in r.iter_mut().zip(a.iter()) {
                *rr -= ar * li;
            }
            for (c, ac) in a.iter().enumerate() {
                for (rw, ar) in a.iter().enumerate() {
                    let col = aat.col_mut(c);
                    col[rw] += ar * ac;
                }
            }
        }
        if aat.determinant().abs() < 1e-9 {
            return None;
        }
        let y = aat.inverse() * glam::DVec3::from_array(r);
        for (i, li) in l.iter_mut().enumerate() {
            let a = rows(i);
            *li += a[0] * y.x + a[1] * y.y + a[2] * y.z;
        }
        if l.iter().any(|&li| li < spec.min_leg) {
            return None;
        }
        // Segments: half of leg 0, then turn i, leg i+1, …, turn n−1, other half of leg 0.
        let mut segs = Vec::with_capacity(2 * n + 1);
        let mut s0 = 0.0;
        let mut c0 = DVec2::ZERO;
        let push_straight =
            |segs: &mut Vec<Segment>, s0: &mut f64, c0: &mut DVec2, h: f64, len: f64| {
                segs.push(Segment {
                    s0: *s0,
                    len,
                    c0: *c0,
                    psi0: h,
                    kind: Kind::Straight,
                });
                let (sn, cs) = f64::sin_cos(h);
                *c0 += DVec2::new(cs, sn) * len;
                *s0 += len;
            };
        push_straight(&mut segs, &mut s0, &mut c0, psi[0], 0.5 * l[0]);
        for i in 0..n {
            let (kind, d) = Segment::turn(psi[i], spec.turns[i], spec.turn_len[i]);
            segs.push(Segment {
                s0,
                len: spec.turn_len[i],
                c0,
                psi0: psi[i],
                kind,
            });
            c0 += d;
            s0 += spec.turn_len[i];
            if i + 1 < n {
                push_straight(&mut segs, &mut s0, &mut c0, psi[i + 1], l[i + 1]);
            }
        }
        push_straight(
            &mut segs,
            &mut s0,
            &mut c0,
            spec.psi0 + lap_turn,
            0.5 * l[0],
        );
        Some(Route {
            segs,
            lap_len: s0,
            laps,
            lap_turn,
            is_loop: true,
        })
    }

    /// Total arc length (m).
    pub fn total_len(&self) -> f64 {
        self.lap_len * self.laps as f64
    }

    /// Arc length of one lap (m).
    pub fn lap_len(&self) -> f64 {
        self.lap_len
    }

    /// The route at arc length `s` (clamped to [0, total]).
    pub fn eval(&self, s: f64) -> RoutePoint {
        let s = s.clamp(0.0, self.total_len());
        let lap = ((s / self.lap_len) as usize).min(self.laps - 1);
        let sl = s - lap as f64 * self.lap_len;
        let i = self
            .segs
            .partition_point(|seg| seg.s0 <= sl)
            .saturating_sub(1);
        let mut p = self.segs[i].eval(sl);
        p.psi += lap as f64 * self.lap_turn;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn rect() -> Route {
        let spec = LoopSpec {
            psi0: 0.3,
            turns: vec![FRAC_PI_2; 4],
            turn_len: vec![2.5; 4],
            leg_weights: vec![2.0, 1.0, 2.0, 1.0],
            lap_len: 60.0,
            min_leg: 2.0,
        };
        Route::closed_loop(&spec, 3).unwrap()
    }

    #[test]
    fn loop_closes_and_has_requested_length() {
        let r = rect();
        assert!((r.lap_len() - 60.0).abs() < 1e-9);
        let end = r.eval(r.lap_len());
        assert!(end.pos.length() < 1e-9, "lap end {:?}", end.pos);
        assert!((end.psi - 0.3 - 2.0 * std::f64::consts::PI).abs() < 1e-12);
        // The arc length parametrisation is consistent: |dc/ds| = 1 everywhere.
        let h = 1e-5;
        for k in 0..600 {
            let s = 0.1 * k as f64 + 0.05;
            let d = (r.eval(s + h).pos - r.eval(s - h).pos) / (2.0 * h);
            assert!(
                (d.length() - 1.0).abs() < 1e-6,
                "speed {} at s={s}",
                d.length()
            );
            let psi = r.eval(s).psi;
            assert!((d - DVec2::new(psi.cos(), psi.sin())).length() < 1e-6);
        }
    }

    #[test]
    fn curvature_is_derivative_of_heading() {
        let r = rect();
        let h = 1e-5;
        for k in 0..600 {
            let s = 0.1 * k as f64 + 0.013;
            let k_num = (r.eval(s + h).psi - r.eval(s - h).psi) / (2.0 * h);
            assert!((k_num - r.eval(s).kappa).abs() < 1e-5);
        }
    }

    #[test]
    fn impossible_loop_is_refused() {
        let spec = LoopSpec {
            psi0: 0.0,
            turns: vec![FRAC_PI_2; 4],
            turn_len: vec![2.5; 4],
            leg_weights: vec![1.0; 4],
            lap_len: 12.0,
            min_leg: 2.0,
        };
        assert!(Route::closed_loop(&spec, 1).is_none());
    }
}
