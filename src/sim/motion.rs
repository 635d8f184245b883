//! Smooth analytic motions of the sensor: position (m, ENU) and orientation `q_ns` as
//! functions of time. Positions are C² (in fact C³) and orientations have a continuous
//! angular velocity; rest phases return exactly the same pose, so that the sampled signals
//! are exactly static there.
//!
//! Frames: the walker's body frame is FLU (x forward, y left, z up); the path frame is the
//! body frame without the gait sway (heading of the route only).

use super::route::{smoothstep5, LoopSpec, Route, RoutePoint};
use crate::strapdown::quat_exp;
use glam::{DMat3, DQuat, DVec3};
use rand::Rng;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

const DEG: f64 = PI / 180.0;

/// A fixed-frequency sinusoid per axis: `amp ⊙ sin(2π freq t + phase)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sine {
    pub amp: DVec3,
    pub freq: f64,
    pub phase: DVec3,
}

impl Sine {
    fn random(rng: &mut impl Rng, amp: (f64, f64), freq: (f64, f64)) -> Sine {
        let mut a = || rng.gen_range(amp.0..amp.1);
        let amp = DVec3::new(a(), a(), a());
        Sine {
            amp,
            freq: rng.gen_range(freq.0..freq.1),
            phase: DVec3::new(
                rng.gen_range(0.0..TAU),
                rng.gen_range(0.0..TAU),
                rng.gen_range(0.0..TAU),
            ),
        }
    }
    fn at(&self, t: f64) -> DVec3 {
        let w = TAU * self.freq * t;
        DVec3::new(
            self.amp.x * (w + self.phase.x).sin(),
            self.amp.y * (w + self.phase.y).sin(),
            self.amp.z * (w + self.phase.z).sin(),
        )
    }
}

fn sum_sines(s: &[Sine], t: f64) -> DVec3 {
    s.iter().fold(DVec3::ZERO, |acc, x| acc + x.at(t))
}

/// A random small rotation with each rotation-vector component uniform in ±`max` (rad).
fn small_rotation(rng: &mut impl Rng, max: f64) -> DQuat {
    let mut c = || rng.gen_range(-max..max);
    quat_exp(DVec3::new(c(), c(), c()))
}

/// ±1 with equal probability.
fn sgn(rng: &mut impl Rng) -> f64 {
    if rng.gen_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

/// Rotation whose columns are the sensor axes expressed in the parent frame.
fn frame_from_axes(y: DVec3, z: DVec3) -> DQuat {
    DQuat::from_mat3(&DMat3::from_cols(y.cross(z), y, z)).normalize()
}

/// Gait of a walker (amplitudes at full walking speed; they scale with speed).
#[derive(Debug, Clone)]
pub(crate) struct Gait {
    /// Step frequency (Hz); sway, torso yaw and arm swing run at half of it (stride).
    pub f_step: f64,
    pub phase0: f64,
    /// Vertical bounce amplitude (m) at the step frequency, and its second harmonic.
    pub bounce: f64,
    pub bounce2: f64,
    pub bounce2_phase: f64,
    /// Lateral sway amplitude (m) at the stride frequency.
    pub sway: f64,
    pub sway_phase: f64,
    /// Forward surge amplitude (m) at the step frequency.
    pub surge: f64,
    pub surge_phase: f64,
    /// Torso pitch (step frequency), roll and yaw (stride frequency) amplitudes (rad).
    pub pitch: f64,
    pub pitch_phase: f64,
    pub roll: f64,
    pub roll_phase: f64,
    pub yaw: f64,
    pub yaw_phase: f64,
    /// Forward lean while walking (rad).
    pub lean_fwd: f64,
    /// Fraction of the centripetal lean angle atan(v²κ/g) taken into turns.
    pub turn_lean: f64,
}

/// A swinging arm (pendulum about the shoulder), for a watch on the wrist.
#[derive(Debug, Clone)]
pub(crate) struct Arm {
    /// Shoulder position in the body frame (m).
    pub shoulder: DVec3,
    /// Shoulder-to-wrist distance (m).
    pub length: f64,
    /// Swing amplitude (rad, forward/backward) at the stride frequency.
    pub amp: f64,
    pub phase: f64,
    /// Forearm pronation/supination amplitude (rad) about the arm axis.
    pub pron: f64,
    pub pron_phase: f64,
}

/// A walk along a route: rest, smooth start, walking, smooth stop, rest.
#[derive(Debug, Clone)]
pub(crate) struct Walk {
    pub route: Route,
    /// Motion starts at `t_a` and ends at `t_b` (s); speed ramps take `tau` (s).
    pub t_a: f64,
    pub t_b: f64,
    pub tau: f64,
    /// Cruise speed (m/s).
    pub v_c: f64,
    /// Arc length walked (m).
    pub s_total: f64,
    /// Height of the torso reference point (m).
    pub height: f64,
    pub gait: Gait,
    pub arm: Option<Arm>,
    /// Sensor frame in the body frame (torso) or in the forearm frame (wrist).
    pub q_bs: DQuat,
}

const G_LEAN: f64 = 9.81;

impl Walk {
    /// Arc length and speed at time t. Speed ramps with the quintic smoothstep, so the
    /// acceleration is continuous and zero at the start and stop.
    fn progress(&self, t: f64) -> (f64, f64) {
        if t <= self.t_a {
            return (0.0, 0.0);
        }
        if t >= self.t_b {
            return (self.s_total, 0.0);
        }
        // ∫ smoothstep5 = u⁶ − 3u⁵ + 2.5u⁴
        let ramp_s = |u: f64| u * u * u * u * (2.5 + u * (-3.0 + u));
        let (v, tau) = (self.v_c, self.tau);
        if t < self.t_a + tau {
            let u = (t - self.t_a) / tau;
            (v * tau * ramp_s(u), v * smoothstep5(u))
        } else if t > self.t_b - tau {
            let w = (self.t_b - t) / tau;
            (self.s_total - v * tau * ramp_s(w), v * smoothstep5(w))
        } else {
            (v * tau * 0.5 + v * (t - self.t_a - tau), v)
        }
    }

    /// Torso reference point, and what the orientation needs: (position, route point,
    /// speed, envelope e = speed / cruise speed, gait phase).
    fn body_position(&self, t: f64) -> (DVec3, RoutePoint, f64, f64, f64) {
        let (s, sd) = self.progress(t);
        let rp = self.route.eval(s);
        let e = sd / self.v_c;
        let g = &self.gait;
        let phi = TAU * g.f_step * (t - self.t_a) + g.phase0;
        let mut pos = DVec3::new(rp.pos.x, rp.pos.y, self.height);
        if e != 0.0 {
            let fwd = e * g.surge * (phi + g.surge_phase).sin();
            let left = e * g.sway * (0.5 * phi + g.sway_phase).sin();
            let up = e * (g.bounce * phi.cos() + g.bounce2 * (2.0 * phi + g.bounce2_phase).cos());
            let (sn, cs) = rp.psi.sin_cos();
            pos += DVec3::new(cs * fwd - sn * left, sn * fwd + cs * left, up);
        }
        (pos, rp, sd, e, phi)
    }

    /// Torso reference point and body orientation `q_nb`, envelope and gait phase.
    fn body(&self, t: f64) -> (DVec3, DQuat, f64, f64) {
        let (pos, rp, sd, e, phi) = self.body_position(t);
        let g = &self.gait;
        let (yaw, pitch, roll) = if e == 0.0 {
            (rp.psi, 0.0, 0.0)
        } else {
            (
                rp.psi + e * g.yaw * (0.5 * phi + g.yaw_phase).sin(),
                e * (g.lean_fwd + g.pitch * (phi + g.pitch_phase).sin()),
                e * g.roll * (0.5 * phi + g.roll_phase).sin()
                    - g.turn_lean * (sd * sd * rp.kappa / G_LEAN).atan(),
            )
        };
        let q = DQuat::from_rotation_z(yaw)
            * DQuat::from_rotation_y(pitch)
            * DQuat::from_rotation_x(roll);
        (pos, q, e, phi)
    }

    /// Arm rotation (body → forearm) for envelope `e` and gait phase `phi`.
    fn arm_rotation(arm: &Arm, e: f64, phi: f64) -> DQuat {
        if e == 0.0 {
            return DQuat::IDENTITY;
        }
        let alpha = e * arm.amp * (0.5 * phi + arm.phase).sin();
        let pron = e * arm.pron * (0.5 * phi + arm.phase + arm.pron_phase).sin();
        // Ry(−α) swings the hanging arm (0,0,−L) forward for α > 0.
        DQuat::from_rotation_y(-alpha) * DQuat::from_rotation_z(pron)
    }

    fn pose(&self, t: f64) -> (DVec3, DQuat) {
        let (p, q_nb, e, phi) = self.body(t);
        match &self.arm {
            None => (p, q_nb * self.q_bs),
            Some(arm) => {
                let q_arm = Self::arm_rotation(arm, e, phi);
                let wrist = p + q_nb * (arm.shoulder + q_arm * DVec3::new(0.0, 0.0, -arm.length));
                (wrist, q_nb * q_arm * self.q_bs)
            }
        }
    }

    /// Nominal sensor offset in the path frame (no sway), for placing dipoles.
    pub fn nominal_offset(&self) -> DVec3 {
        match &self.arm {
            None => DVec3::new(0.0, 0.0, self.height),
            Some(a) => {
                DVec3::new(0.0, 0.0, self.height) + a.shoulder - DVec3::new(0.0, 0.0, a.length)
            }
        }
    }
}

/// A touch on the screen or a swipe: a smooth sin⁴ pulse of rotation and displacement.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tap {
    pub t0: f64,
    pub dur: f64,
    /// Peak rotation vector (rad, phone frame).
    pub rot: DVec3,
    /// Peak displacement (m, phone frame).
    pub disp: DVec3,
}

/// Phone picked up from a desk, held in front of the face, put back.
#[derive(Debug, Clone)]
pub(crate) struct Phone {
    /// Pick-up from `t_up0` to `t_up1`, put-down from `t_dn0` to `t_dn1` (s).
    pub t_up0: f64,
    pub t_up1: f64,
    pub t_dn0: f64,
    pub t_dn1: f64,
    pub p_desk: DVec3,
    pub q_desk: DQuat,
    pub p_face: DVec3,
    pub q_face: DQuat,
    pub p_back: DVec3,
    pub q_back: DQuat,
    /// Rotation vectors desk→face (in the desk pose frame) and face→back (face frame).
    up_rot: DVec3,
    dn_rot: DVec3,
    /// Heading of the user (the direction they face).
    pub q_user: DQuat,
    /// Ramp of the hand motions at the start and end of the hold (s).
    ramp: f64,
    wander_pos: Vec<Sine>,
    wander_rot: Vec<Sine>,
    tremor_pos: Vec<Sine>,
    tremor_rot: Vec<Sine>,
    taps: Vec<Tap>,
}

impl Phone {
    /// Envelope of the hand motions during the hold (0 at its ends, C²).
    fn hold_env(&self, t: f64) -> f64 {
        smoothstep5((t - self.t_up1) / self.ramp) * smoothstep5((self.t_dn0 - t) / self.ramp)
    }

    /// The active tap at t and its sin⁴ pulse value.
    fn tap(&self, t: f64) -> Option<(&Tap, f64)> {
        let i = self.taps.partition_point(|x| x.t0 <= t).checked_sub(1)?;
        let tap = &self.taps[i];
        let u = (t - tap.t0) / tap.dur;
        if u >= 1.0 {
            return None;
        }
        let s = (PI * u).sin();
        Some((tap, s * s * s * s))
    }

    /// Phone position (m, ENU) at t (s).
    pub fn position(&self, t: f64) -> DVec3 {
        if t <= self.t_up0 {
            return self.p_desk;
        }
        if t >= self.t_dn1 {
            return self.p_back;
        }
        if t < self.t_up1 {
            // Lift first, then bring it towards the face.
            let u = (t - self.t_up0) / (self.t_up1 - self.t_up0);
            let d = self.p_face - self.p_desk;
            let (bz, bxy) = (smoothstep5(u / 0.8), smoothstep5((u - 0.2) / 0.8));
            return self.p_desk + DVec3::new(d.x * bxy, d.y * bxy, d.z * bz);
        }
        if t > self.t_dn0 {
            let u = (t - self.t_dn0) / (self.t_dn1 - self.t_dn0);
            let d = self.p_back - self.p_face;
            let (bxy, bz) = (smoothstep5(u / 0.8), smoothstep5((u - 0.2) / 0.8));
            return self.p_face + DVec3::new(d.x * bxy, d.y * bxy, d.z * bz);
        }
        let e = self.hold_env(t);
        if e == 0.0 {
            return self.p_face;
        }
        let mut local = sum_sines(&self.tremor_pos, t);
        if let Some((tap, b)) = self.tap(t) {
            local += tap.disp * b;
        }
        self.p_face + (self.q_user * sum_sines(&self.wander_pos, t) + self.q_face * local) * e
    }

    fn orientation(&self, t: f64) -> DQuat {
        if t <= self.t_up0 {
            return self.q_desk;
        }
        if t >= self.t_dn1 {
            return self.q_back;
        }
        if t < self.t_up1 {
            let u = (t - self.t_up0) / (self.t_up1 - self.t_up0);
            return self.q_desk * quat_exp(self.up_rot * smoothstep5(u));
        }
        if t > self.t_dn0 {
            let u = (t - self.t_dn0) / (self.t_dn1 - self.t_dn0);
            return self.q_face * quat_exp(self.dn_rot * smoothstep5(u));
        }
        let e = self.hold_env(t);
        if e == 0.0 {
            return self.q_face;
        }
        let mut th = sum_sines(&self.wander_rot, t) + sum_sines(&self.tremor_rot, t);
        if let Some((tap, b)) = self.tap(t) {
            th += tap.rot * b;
        }
        self.q_face * quat_exp(th * e)
    }
}

/// A simulated motion.
#[derive(Debug, Clone)]
pub(crate) enum Motion {
    Walk(Walk),
    Phone(Phone),
}

impl Motion {
    /// Sensor position (m, ENU) at t (s).
    pub fn position(&self, t: f64) -> DVec3 {
        match self {
            Motion::Walk(w) => match &w.arm {
                None => w.body_position(t).0,
                Some(_) => w.pose(t).0,
            },
            Motion::Phone(p) => p.position(t),
        }
    }
    /// Sensor orientation `q_ns` at t (s).
    pub fn orientation(&self, t: f64) -> DQuat {
        match self {
            Motion::Walk(w) => w.pose(t).1,
            Motion::Phone(p) => p.orientation(t),
        }
    }
}

/// Build a walk: rest until `t_a`, `duration` seconds of motion, rest. `wrist`: a watch on
/// the left wrist with a swinging arm; else a phone near the torso (chest pocket / belt).
pub(crate) fn build_walk(rng: &mut impl Rng, wrist: bool, t_a: f64, duration: f64) -> Walk {
    let tau = (duration / 3.0).min(2.0);
    let v_target = rng.gen_range(1.1..1.35);
    let s_target = v_target * (duration - tau);
    // Stop 1–6 cm short of the start: "ends near the start".
    let stop_short = rng.gen_range(0.01..0.06);
    let laps = ((duration / 70.0).round() as usize).max(1);
    let lap_len = (s_target + stop_short) / laps as f64;
    let dir = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let psi0 = rng.gen_range(0.0..TAU);
    let r_min: f64 = rng.gen_range(0.7..1.1);
    // Rectangle (4 corners) or L-shaped office loop (5 corners one way, 1 the other); a lap
    // too short for the L falls back to the rectangle, and one too short for that to a
    // straight walk.
    let rectangle = vec![dir * FRAC_PI_2; 4];
    let mut shapes = Vec::with_capacity(2);
    if rng.gen_bool(0.5) {
        // u64, not usize: rand draws a usize range from 32 bits on wasm32 and from 64 natively,
        // so a usize draw would give the same seed a different route in the browser.
        let reflex = rng.gen_range(0..6u64) as usize;
        let l_shape: Vec<f64> = (0..6)
            .map(|i| if i == reflex { -dir } else { dir } * FRAC_PI_2)
            .collect();
        shapes.push(l_shape);
    }
    shapes.push(rectangle);
    let aspect = rng.gen_range(1.2..2.5);
    let mut route = None;
    'shapes: for turns in shapes {
        // Peak curvature of a smoothstep turn is 1.875 Δψ / len.
        let turn_len: Vec<f64> = turns.iter().map(|d| 1.875 * d.abs() * r_min).collect();
        for attempt in 0..40 {
            let leg_weights: Vec<f64> = (0..turns.len())
                .map(|i| {
                    let base = if turns.len() == 4 && i % 2 == 0 {
                        aspect
                    } else {
                        1.0
                    };
                    // Random proportions first, then the plain shape.
                    if attempt < 30 {
                        base * rng.gen_range(0.7..1.3)
                    } else {
                        base
                    }
                })
                .collect();
            let spec = LoopSpec {
                psi0,
                turns: turns.clone(),
                turn_len: turn_len.clone(),
                leg_weights,
                lap_len,
                min_leg: 2.0,
            };
            if let Some(r) = Route::closed_loop(&spec, laps) {
                route = Some(r);
                break 'shapes;
            }
        }
    }
    let (route, s_total) = match route {
        Some(r) => {
            let s = r.total_len() - stop_short;
            (r, s)
        }
        // Too short for a loop: walk straight.
        None => (Route::straight(psi0, s_target), s_target),
    };
    let v_c = s_total / (duration - tau);
    let f_step = rng.gen_range(1.8..2.1);
    let bounce_pp = rng.gen_range(0.035..0.045);
    let mut ph = || rng.gen_range(0.0..TAU);
    let phases: [f64; 8] = [ph(), ph(), ph(), ph(), ph(), ph(), ph(), ph()];
    let gait = Gait {
        f_step,
        phase0: phases[0],
        bounce: 0.5 * bounce_pp,
        bounce2: 0.5 * bounce_pp * rng.gen_range(0.1..0.2),
        bounce2_phase: phases[1],
        sway: rng.gen_range(0.01..0.02),
        sway_phase: phases[2],
        surge: rng.gen_range(0.005..0.012),
        surge_phase: phases[3],
        pitch: rng.gen_range(1.0..2.0) * DEG,
        pitch_phase: phases[4],
        roll: rng.gen_range(1.5..3.0) * DEG,
        roll_phase: phases[5],
        yaw: rng.gen_range(2.0..4.0) * DEG,
        yaw_phase: phases[6],
        lean_fwd: rng.gen_range(1.0..4.0) * DEG,
        turn_lean: rng.gen_range(0.3..0.6),
    };
    let (arm, q_bs) = if wrist {
        let arm = Arm {
            shoulder: DVec3::new(0.0, 0.18, 0.25),
            length: rng.gen_range(0.55..0.65),
            amp: rng.gen_range(25.0..35.0) * DEG,
            phase: phases[7],
            pron: rng.gen_range(5.0..15.0) * DEG,
            pron_phase: rng.gen_range(-0.5..0.5),
        };
        // Watch on the left wrist: x towards the hand, z out of the face (outwards).
        let base = frame_from_axes(DVec3::new(-1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0));
        (Some(arm), base * small_rotation(rng, 10.0 * DEG))
    } else {
        // Phone upright in a chest pocket or on a belt: long axis (y) up or down, screen
        // forward or backward, plus a random tilt — a pocketed phone is never level.
        let y = if rng.gen_bool(0.5) {
            DVec3::Z
        } else {
            -DVec3::Z
        };
        let z = if rng.gen_bool(0.5) {
            DVec3::X
        } else {
            -DVec3::X
        };
        (
            None,
            frame_from_axes(y, z) * small_rotation(rng, 15.0 * DEG),
        )
    };
    Walk {
        route,
        t_a,
        t_b: t_a + duration,
        tau,
        v_c,
        s_total,
        height: rng.gen_range(1.05..1.25),
        gait,
        arm,
        q_bs,
    }
}

/// Build the phone check: on the desk until `t_a`, `duration` seconds of motion (pick up,
/// hold, put back), then on the desk again.
pub(crate) fn build_phone(rng: &mut impl Rng, t_a: f64, duration: f64) -> Phone {
    let t_lift = (duration / 4.0).min(1.5);
    let (t_up0, t_up1) = (t_a, t_a + t_lift);
    let (t_dn0, t_dn1) = (t_a + duration - t_lift, t_a + duration);
    let hold = t_dn0 - t_up1;
    let ramp = (hold / 3.0).min(1.0);
    let p_desk = DVec3::new(rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3), 0.75);
    let psi_phone = rng.gen_range(0.0..TAU);
    // A phone on a desk is flat up to its camera bump: ≤ 1° tilt.
    let tilt = DVec3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), 0.0) * DEG;
    let q_desk = (DQuat::from_rotation_z(psi_phone) * quat_exp(tilt)).normalize();
    // The phone's top (y) points roughly away from the user.
    let psi_user = psi_phone + FRAC_PI_2 + rng.gen_range(-30.0..30.0) * DEG;
    let q_user = DQuat::from_rotation_z(psi_user);
    let p_face = p_desk
        + q_user
            * DVec3::new(
                -rng.gen_range(0.1..0.2),
                rng.gen_range(-0.08..0.08),
                rng.gen_range(0.25..0.35),
            );
    // Screen towards the face: top tilted up by β about the phone's x axis.
    let beta = rng.gen_range(45.0..70.0) * DEG;
    let q_face = (DQuat::from_rotation_z(psi_user - FRAC_PI_2)
        * DQuat::from_rotation_x(beta)
        * small_rotation(rng, 5.0 * DEG))
    .normalize();
    // Put back within 4.5 cm (uniform in the disc) of where it was, with a new yaw.
    let r = 0.045 * rng.gen_range(0.0f64..1.0).sqrt();
    let a = rng.gen_range(0.0..TAU);
    let p_back = p_desk + DVec3::new(r * a.cos(), r * a.sin(), 0.0);
    let q_back = (DQuat::from_rotation_z(psi_phone + rng.gen_range(-10.0..10.0) * DEG)
        * quat_exp(tilt))
    .normalize();
    let up_rot = crate::strapdown::quat_log(q_desk.conjugate() * q_face);
    let dn_rot = crate::strapdown::quat_log(q_face.conjugate() * q_back);
    let wander_pos = (0..2)
        .map(|_| Sine::random(rng, (0.005, 0.015), (0.05, 0.3)))
        .collect();
    let wander_rot = (0..2)
        .map(|_| Sine::random(rng, (1.0 * DEG, 3.0 * DEG), (0.05, 0.3)))
        .collect();
    let tremor_pos = (0..2)
        .map(|_| Sine::random(rng, (0.0005, 0.002), (1.0, 5.0)))
        .collect();
    let tremor_rot = (0..2)
        .map(|_| Sine::random(rng, (0.2 * DEG, 0.8 * DEG), (1.0, 5.0)))
        .collect();
    let mut taps = Vec::new();
    let mut t = t_up1 + ramp;
    loop {
        t += rng.gen_range(0.2..1.2);
        let dur = rng.gen_range(0.3..0.8);
        if t + dur > t_dn0 - ramp {
            break;
        }
        let tap = if rng.gen_bool(0.7) {
            // A touch pushes the phone back (−z) and tips it about x, the hand as pivot.
            Tap {
                t0: t,
                dur,
                rot: DVec3::new(
                    sgn(rng) * rng.gen_range(0.5..2.0),
                    rng.gen_range(-0.5..0.5),
                    0.0,
                ) * DEG,
                disp: DVec3::new(0.0, 0.0, -rng.gen_range(0.001..0.004)),
            }
        } else {
            // A swipe turns it a little about z and y and slides it sideways.
            Tap {
                t0: t,
                dur,
                rot: DVec3::new(
                    rng.gen_range(-0.5..0.5),
                    rng.gen_range(-1.5..1.5),
                    sgn(rng) * rng.gen_range(1.0..3.0),
                ) * DEG,
                disp: DVec3::new(
                    rng.gen_range(-0.003..0.003),
                    rng.gen_range(-0.003..0.003),
                    0.0,
                ),
            }
        };
        taps.push(tap);
        t += dur;
    }
    Phone {
        t_up0,
        t_up1,
        t_dn0,
        t_dn1,
        p_desk,
        q_desk,
        p_face,
        q_face,
        p_back,
        q_back,
        up_rot,
        dn_rot,
        q_user,
        ramp,
        wander_pos,
        wander_rot,
        tremor_pos,
        tremor_rot,
        taps,
    }
}
