//! Strapdown integration (DESIGN §5): rotation, velocity and position increments over a
//! window, with their forward-propagated Jacobians with respect to the 42 parameters.
//!
//! # Time stamps
//!
//! A sample is what the sensor reports for the interval that *ends* at its time stamp,
//! `(t_{k−1}, t_k]`: an IMU (or a phone) integrates and filters, then stamps. Every output state
//! is the state at a sample's stamp, after that sample ([`integrate_orientation`],
//! [`integrate_navigation`], the navigation). On BROAD, pairing a sample with the interval after
//! its stamp instead had put every state one sample (3.5 ms) early: on the fast rotations of
//! BROAD 31 that alone made 12.5 m of position error @ 10 s out of 5.9.
//!
//! The increments below run over the samples of a window, whatever their stamps: sample k
//! takes the state from the start of its interval (index k here) to its end (k + 1).
//!
//! # Discretisation
//!
//! Each sample holds over its interval (as in the paper), with the specific force rotated at the
//! interval's *midpoint*:
//!
//! ```text
//! ΔR_{a,k+1} = ΔR_{a,k} Exp(ω_k Δt_k)
//! f̃_k        = f_k + ½ Δt_k (ω_k × f_k)          (≈ Exp(½ ω_k Δt_k) f_k)
//! Δv_{a,k+1} = Δv_{a,k} + ΔR_{a,k} f̃_k Δt_k
//! Δp_{a,k+1} = Δp_{a,k} + Δv_{a,k} Δt_k + ½ ΔR_{a,k} f̃_k Δt_k²
//! ```
//!
//! Why the midpoint: an accelerometer averages the specific force over its interval while the
//! sensor turns, so its sample is the force in the frame of the interval's middle. Rotating it
//! with the orientation at the interval's start (the paper's first-order form, DESIGN §5) turns
//! it by half a sample's rotation too little; under a rotation about a horizontal axis that
//! leaks `½ Δt g` per radian turned into the velocity, the same way every time: 1.4 m/s after
//! 80 rad (BROAD 31: 20 s at 230°/s, 285 Hz) — more than the whole zero-velocity misclosure an
//! accelerometer bias could explain, so the adjustment had fitted a 0.3 m/s² bias to it.
//!
//! Jacobians, the rotation's as a perturbation in the window-start frame (left:
//! `ΔR(X + δ) ≈ Exp(J_θ δ) ΔR(X)`), which a step only adds to:
//!
//! ```text
//! J_θ(k+1) = J_θ(k) + ΔR_{a,k+1} J_r(φ_k) Δt ∂ω_k/∂X
//! ∂f̃_k     = ∂f_k + ½ Δt (ω_k × ∂f_k − f_k × ∂ω_k)
//! ∂Δv(k+1) = ∂Δv(k) + (ΔR_{a,k} ∂f̃_k − [ΔR_{a,k} f̃_k]× J_θ(k)) Δt
//! ∂Δp(k+1) = ∂Δp(k) + ∂Δv(k) Δt + ½ (ΔR_{a,k} ∂f̃_k − [ΔR_{a,k} f̃_k]× J_θ(k)) Δt²
//! ```
//!
//! (The right, body-frame form `ΔR Exp(J_r δ)` has `J_r = ΔRᵀ J_θ`; it costs a rotation of
//! every column at every sample, `J_r(k+1) = Exp(φ_k)ᵀ J_r(k) + …`, which the left form saves.)

use crate::params::{
    exp_and_right_jacobian_so3, exp_so3, rows_to_jac3, skew, to_na3, InertialRows, Jac3,
    ACC_PARAMS, INERTIAL,
};
use glam::{DMat3, DQuat, DVec3};

/// The running increment since the start of a window, with (optionally) its Jacobians w.r.t.
/// X: what a pass integrates sample by sample. Its Jacobians are kept row by row
/// ([`InertialRows`]: only the inertial columns, the others are zero), so that a step updates
/// contiguous rows; [`Preintegration::increment`] gives them as 3×42 matrices for the factors.
#[derive(Debug, Clone)]
pub struct Preintegration {
    /// `ΔR_{a,k}`: sensor frame at k → sensor frame at the window start.
    pub rot: DMat3,
    /// `Δv_{a,k}` (m/s), gravity not included.
    pub vel: DVec3,
    /// `Δp_{a,k}` (m), gravity not included.
    pub pos: DVec3,
    /// Elapsed time (s).
    pub dt_sum: f64,
    /// `∂θ/∂X` of the rotation perturbed in the window-start frame:
    /// `ΔR(X + δ) ≈ Exp(J_θ δ) ΔR(X)` (rad per unit of each parameter).
    pub j_rot: InertialRows,
    /// `∂Δv/∂X` (m/s per unit).
    pub j_vel: InertialRows,
    /// `∂Δp/∂X` (m per unit).
    pub j_pos: InertialRows,
}

/// Rotation, velocity and position increments over a window with their Jacobians w.r.t. X as
/// 3×42 matrices (zero magnetometer columns): what the window factors take. Fields as in
/// [`Preintegration`].
#[derive(Debug, Clone)]
pub struct Increment {
    /// `ΔR_{a,b}`: sensor frame at b → sensor frame at a.
    pub rot: DMat3,
    /// `Δv_{a,b}` (m/s), gravity not included.
    pub vel: DVec3,
    /// `Δp_{a,b}` (m), gravity not included.
    pub pos: DVec3,
    /// Elapsed time (s).
    pub dt_sum: f64,
    /// `∂θ/∂X`, perturbed in frame a.
    pub j_rot: Jac3,
    /// `∂Δv/∂X`.
    pub j_vel: Jac3,
    /// `∂Δp/∂X`.
    pub j_pos: Jac3,
}

impl Default for Preintegration {
    fn default() -> Self {
        Self::new()
    }
}

impl Preintegration {
    /// The empty increment (identity rotation, zero velocity and position, zero Jacobians).
    pub fn new() -> Self {
        Preintegration {
            rot: DMat3::IDENTITY,
            vel: DVec3::ZERO,
            pos: DVec3::ZERO,
            dt_sum: 0.0,
            j_rot: [[0.0; INERTIAL]; 3],
            j_vel: [[0.0; INERTIAL]; 3],
            j_pos: [[0.0; INERTIAL]; 3],
        }
    }

    /// The increment so far, its Jacobians as 3×42 matrices.
    pub fn increment(&self) -> Increment {
        Increment {
            rot: self.rot,
            vel: self.vel,
            pos: self.pos,
            dt_sum: self.dt_sum,
            j_rot: rows_to_jac3(&self.j_rot),
            j_vel: rows_to_jac3(&self.j_vel),
            j_pos: rows_to_jac3(&self.j_pos),
        }
    }

    /// Advance by one interval without Jacobians.
    #[inline]
    pub fn step(&mut self, w: DVec3, f: DVec3, dt: f64) {
        let rf = self.rot * midpoint_force(w, f, dt);
        self.pos += self.vel * dt + rf * (0.5 * dt * dt);
        self.vel += rf * dt;
        self.rot *= exp_so3(w * dt);
        self.dt_sum += dt;
    }

    /// Advance by one interval, propagating the Jacobians; `dw`, `df` are ∂ω_k/∂X (its
    /// inertial rows), ∂f_k/∂X.
    pub fn step_with_jacobians(
        &mut self,
        w: DVec3,
        dw: &InertialRows,
        f: DVec3,
        df: &Jac3,
        dt: f64,
    ) {
        let phi = w * dt;
        let (exp_phi, jr) = exp_and_right_jacobian_so3(phi);
        let fm = midpoint_force(w, f, dt);
        let rf = self.rot * fm;
        // ∂(ΔR f̃) = ΔR ∂f̃ − [ΔR f̃]× J_θ with ∂f̃ = ∂f + ½Δt (ω × ∂f − f × ∂ω):
        //         = A ∂f − B ∂ω − rf × J_θ,  A = ΔR (I + ½Δt [ω]×), B = ½Δt ΔR [f]×
        let a = self.rot * (DMat3::IDENTITY + skew(w) * (0.5 * dt));
        let b = self.rot * skew(f) * (0.5 * dt);
        let rot_next = self.rot * exp_phi;
        let m_w = rot_next * jr * dt;
        let (h, h2) = (dt, 0.5 * dt * dt);
        let Preintegration {
            j_rot,
            j_vel,
            j_pos,
            ..
        } = self;
        // Row by row over the inertial columns, the sums in the order of the column-wise form
        // this replaced (the same bits). First d = −B ∂ω − rf × J_θ ...
        let mut d = [[0.0; INERTIAL]; 3];
        {
            let [t0, t1, t2] = &*j_rot;
            let [w0, w1, w2] = dw;
            let [d0, d1, d2] = &mut d;
            let (bx, by, bz) = (b.x_axis, b.y_axis, b.z_axis);
            for c in 0..INERTIAL {
                let (u0, u1, u2) = (w0[c], w1[c], w2[c]);
                d0[c] = -(bx.x * u0 + by.x * u1 + bz.x * u2) - (rf.y * t2[c] - t1[c] * rf.z);
                d1[c] = -(bx.y * u0 + by.y * u1 + bz.y * u2) - (rf.z * t0[c] - t2[c] * rf.x);
                d2[c] = -(bx.z * u0 + by.z * u1 + bz.z * u2) - (rf.x * t1[c] - t0[c] * rf.y);
            }
        }
        // ... + A ∂f on the accelerometer's columns (f depends on those alone; ∂f comes
        // column-major) ...
        let dfs = df.as_slice();
        for (c, f) in dfs.chunks_exact(3).take(ACC_PARAMS).enumerate() {
            let v = a * DVec3::new(f[0], f[1], f[2]);
            d[0][c] += v.x;
            d[1][c] += v.y;
            d[2][c] += v.z;
        }
        // ... then J_p, J_v and J_θ.
        for r in 0..3 {
            let (p, v, dr) = (&mut j_pos[r], &mut j_vel[r], &d[r]);
            for c in 0..INERTIAL {
                p[c] = p[c] + v[c] * h + dr[c] * h2;
                v[c] += dr[c] * h;
            }
        }
        add_rotation_step(j_rot, &m_w, dw);
        // the state itself (as `step`, reusing Exp(φ))
        self.pos += self.vel * dt + rf * (0.5 * dt * dt);
        self.vel += rf * dt;
        self.rot = rot_next;
        self.dt_sum += dt;
    }
}

/// The rotation Jacobian's step on rows, `J_θ += M ∂ω` with `M = ΔR_{a,k+1} J_r(φ_k) Δt`
/// (module docs): [`Preintegration::step_with_jacobians`]'s, and the drift module's.
#[inline]
pub fn add_rotation_step(j: &mut InertialRows, m: &DMat3, dw: &InertialRows) {
    let [w0, w1, w2] = dw;
    for (r, row) in j.iter_mut().enumerate() {
        let (m0, m1, m2) = (m.x_axis[r], m.y_axis[r], m.z_axis[r]);
        for (c, v) in row.iter_mut().enumerate() {
            *v += m0 * w0[c] + m1 * w1[c] + m2 * w2[c];
        }
    }
}

/// The increment from window start `a` to `b`, both integrated from a common origin
/// (the solver integrates once from the first sample and snapshots where windows begin and
/// end, which keeps every window factor O(1) and the whole pass O(N)). With `J_a`, `J_b` the
/// rotation Jacobians in the origin's frame and `J_a' = R_aᵀ J_a` the one in frame a:
///
/// ```text
/// ΔR_{a,b} = R_aᵀ R_b                      J_θ = R_aᵀ (J_b − J_a)
/// Δv_{a,b} = R_aᵀ (V_b − V_a)              ∂Δv = [Δv]× J_a' + R_aᵀ (∂V_b − ∂V_a)
/// Δp_{a,b} = R_aᵀ (P_b − P_a − V_a T)      ∂Δp = [Δp]× J_a' + R_aᵀ (∂P_b − ∂P_a − ∂V_a T)
/// ```
pub fn relative(a: &Increment, b: &Increment) -> Increment {
    let rot = a.rot.transpose() * b.rot;
    let t = b.dt_sum - a.dt_sum;
    let vel = a.rot.transpose() * (b.vel - a.vel);
    let pos = a.rot.transpose() * (b.pos - a.pos - a.vel * t);
    let rat = to_na3(a.rot.transpose());
    let ja = rat * a.j_rot;
    Increment {
        rot,
        vel,
        pos,
        dt_sum: t,
        j_rot: rat * b.j_rot - ja,
        j_vel: to_na3(skew(vel)) * ja + rat * (b.j_vel - a.j_vel),
        j_pos: to_na3(skew(pos)) * ja + rat * (b.j_pos - a.j_pos - a.j_vel * t),
    }
}

/// The specific force of a sample in the frame of its interval's middle,
/// `f + ½ Δt (ω × f) ≈ Exp(½ ω Δt) f` (see the module docs): what the frame at the interval's
/// start must rotate. Every integration of the specific force uses it.
#[inline]
pub fn midpoint_force(w: DVec3, f: DVec3, dt: f64) -> DVec3 {
    f + w.cross(f) * (0.5 * dt)
}

/// The inverse of [`midpoint_force`]: the sample `f` whose midpoint force is `u`,
/// `f = (I + [a]×)⁻¹ u` with `a = ½ Δt ω` and `(I + [a]×)⁻¹ = (I − [a]× + a aᵀ) / (1 + |a|²)`.
/// The simulator makes its accelerometer samples with it.
pub fn force_for_midpoint(w: DVec3, u: DVec3, dt: f64) -> DVec3 {
    let a = w * (0.5 * dt);
    (u - a.cross(u) + a * a.dot(u)) / (1.0 + a.length_squared())
}

/// Hamilton quaternion of a rotation matrix, normalised.
pub fn quat_from_mat(m: DMat3) -> DQuat {
    DQuat::from_mat3(&m).normalize()
}

/// Gravity vector in ENU for local gravity `g` (m/s²).
pub fn gravity_enu(g: f64) -> DVec3 {
    DVec3::new(0.0, 0.0, -g)
}

/// Orientation by strapdown of a gyro signal from `q0` (q_ns at `t[0]`). One output per sample:
/// the orientation at its time stamp. Sample k covers the interval that ends at its stamp,
/// `(t_{k−1}, t_k]` (module docs), so `q_k = q_{k−1} Exp(ω_k (t_k − t_{k−1}))`; sample 0's interval
/// lies before `t[0]` and is not used.
pub fn integrate_orientation(q0: DQuat, t: &[f64], gyr: &[DVec3]) -> Vec<DQuat> {
    let mut out = Vec::with_capacity(t.len());
    let mut q = q0.normalize();
    for k in 0..t.len() {
        if k > 0 {
            let phi = gyr[k] * (t[k] - t[k - 1]);
            q = (q * quat_exp(phi)).normalize();
        }
        out.push(q);
    }
    out
}

/// Unit quaternion of a rotation vector. Small angles (θ < 0.05 rad, every step at 100 Hz)
/// by the Taylor series of cos(θ/2) and sin(θ/2)/θ, exact to the last bit there, without libm.
pub fn quat_exp(phi: DVec3) -> DQuat {
    let th2 = phi.length_squared();
    if th2 < 2.5e-3 {
        let x = th2 / 4.0; // (θ/2)²
        let w = 1.0 - x / 2.0 * (1.0 - x / 12.0 * (1.0 - x / 30.0));
        let s = 0.5 * (1.0 - x / 6.0 * (1.0 - x / 20.0 * (1.0 - x / 42.0)));
        DQuat::from_xyzw(phi.x * s, phi.y * s, phi.z * s, w)
    } else {
        let th = th2.sqrt();
        DQuat::from_axis_angle(phi / th, th)
    }
}

/// Rotation vector of a unit quaternion (angle ≤ π).
pub fn quat_log(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-12 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// Navigation state along a trajectory (one entry per sample, the state at its time stamp).
#[derive(Debug, Clone, Default)]
pub struct NavStates {
    /// Orientation `q_ns` (Hamilton, sensor → ENU).
    pub q: Vec<DQuat>,
    /// Velocity (m/s, ENU).
    pub v: Vec<DVec3>,
    /// Position (m, ENU, from `p0`).
    pub p: Vec<DVec3>,
}

/// Full strapdown in ENU with gravity `g_n = [0,0,-g]`, from `(q0, v0, p0)` at `t[0]`; one
/// state per sample, at its time stamp (sample k covers `(t_{k−1}, t_k]`, as in
/// [`integrate_orientation`]).
pub fn integrate_navigation(
    q0: DQuat,
    v0: DVec3,
    p0: DVec3,
    t: &[f64],
    gyr: &[DVec3],
    acc: &[DVec3],
    g: f64,
) -> NavStates {
    let n = t.len();
    let mut out = NavStates {
        q: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        p: Vec::with_capacity(n),
    };
    let gn = gravity_enu(g);
    let (mut q, mut v, mut p) = (q0.normalize(), v0, p0);
    for k in 0..n {
        if k > 0 {
            // sample k over (t_{k−1}, t_k], from the state at t_{k−1}
            let dt = t[k] - t[k - 1];
            let a = q * midpoint_force(gyr[k], acc[k], dt) + gn;
            p += v * dt + a * (0.5 * dt * dt);
            v += a * dt;
            q = (q * quat_exp(gyr[k] * dt)).normalize();
        }
        out.q.push(q);
        out.v.push(v);
        out.p.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{SensorModel, N_PARAMS};
    use rand::{Rng, SeedableRng};

    fn log_mat(m: DMat3) -> DVec3 {
        quat_log(quat_from_mat(m))
    }

    /// Preintegrate corrected signals of raw samples under model X; optional Jacobians.
    fn preint(model: &SensorModel, ya: &[DVec3], yw: &[DVec3], dt: f64) -> Preintegration {
        let mm = model.matrices().unwrap();
        let mut p = Preintegration::new();
        let mut ja = Jac3::zeros();
        let mut jw = [[0.0; INERTIAL]; 3];
        for k in 0..ya.len() {
            let a = mm.correct_acc_jac(ya[k], &mut ja);
            let w = mm.correct_gyr_jac(yw[k], a, &ja, &mut jw);
            p.step_with_jacobians(w, &jw, a, &ja, dt);
        }
        p
    }

    #[test]
    fn preintegration_jacobians_match_finite_differences() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let mut model = SensorModel::default();
        for v in model.x[..30].iter_mut() {
            *v = rng.gen_range(-0.02..0.02);
        }
        let n = 300;
        let dt = 0.01;
        let ya: Vec<DVec3> = (0..n)
            .map(|k| {
                let s = k as f64 * dt;
                DVec3::new(
                    (3.0 * s).sin() * 2.0,
                    (2.0 * s).cos(),
                    9.8 + (5.0 * s).sin(),
                )
            })
            .collect();
        let yw: Vec<DVec3> = (0..n)
            .map(|k| {
                let s = k as f64 * dt;
                DVec3::new(
                    (2.0 * s).sin(),
                    0.5 * (1.5 * s).cos(),
                    0.8 * (s).sin() + 0.3,
                )
            })
            .collect();
        let base = preint(&model, &ya, &yw, dt).increment();
        let h = 1e-6;
        let (mut er, mut ev, mut ep) = (0.0f64, 0.0f64, 0.0f64);
        let sr = base.j_rot.abs().max();
        let sv = base.j_vel.abs().max();
        let sp = base.j_pos.abs().max();
        for k in 0..N_PARAMS {
            let mut a = model;
            a.x[k] += h;
            let mut b = model;
            b.x[k] -= h;
            let pa = preint(&a, &ya, &yw, dt);
            let pb = preint(&b, &ya, &yw, dt);
            // rotation, perturbed in the start frame: log(ΔR(X±h) ΔR₀ᵀ) / 2h
            let dr = (log_mat(pa.rot * base.rot.transpose())
                - log_mat(pb.rot * base.rot.transpose()))
                / (2.0 * h);
            let dv = (pa.vel - pb.vel) / (2.0 * h);
            let dp = (pa.pos - pb.pos) / (2.0 * h);
            for r in 0..3 {
                er = er.max((dr[r] - base.j_rot[(r, k)]).abs() / sr);
                ev = ev.max((dv[r] - base.j_vel[(r, k)]).abs() / sv);
                ep = ep.max((dp[r] - base.j_pos[(r, k)]).abs() / sp);
            }
        }
        assert!(er < 1e-5, "rotation jacobian rel err {er}");
        assert!(ev < 1e-5, "velocity jacobian rel err {ev}");
        assert!(ep < 1e-5, "position jacobian rel err {ep}");
    }

    #[test]
    fn relative_increment_equals_direct_integration() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let mut model = SensorModel::default();
        for v in model.x[..30].iter_mut() {
            *v = rng.gen_range(-0.02..0.02);
        }
        let mm = model.matrices().unwrap();
        let n = 400;
        let (ia, ib) = (120, 350);
        let dt = 0.01;
        let mut global = Preintegration::new();
        let mut direct = Preintegration::new();
        let mut snap_a = None;
        let (mut ja, mut jw) = (Jac3::zeros(), [[0.0; INERTIAL]; 3]);
        for k in 0..n {
            if k == ia {
                snap_a = Some(global.clone());
            }
            if k == ib {
                break;
            }
            let s = k as f64 * dt;
            let ya = DVec3::new(s.sin(), (2.0 * s).cos(), 9.8);
            let yw = DVec3::new(0.5 * s.cos(), 0.8, -(3.0 * s).sin());
            let a = mm.correct_acc_jac(ya, &mut ja);
            let w = mm.correct_gyr_jac(yw, a, &ja, &mut jw);
            global.step_with_jacobians(w, &jw, a, &ja, dt);
            if k >= ia {
                direct.step_with_jacobians(w, &jw, a, &ja, dt);
            }
        }
        let rel = relative(&snap_a.unwrap().increment(), &global.increment());
        let direct = direct.increment();
        assert!((rel.rot - direct.rot).abs_diff_eq(DMat3::ZERO, 1e-12));
        assert!((rel.vel - direct.vel).length() < 1e-10);
        assert!((rel.pos - direct.pos).length() < 1e-10);
        assert!((rel.j_rot - direct.j_rot).abs().max() < 1e-9);
        assert!((rel.j_vel - direct.j_vel).abs().max() < 1e-8);
        assert!((rel.j_pos - direct.j_pos).abs().max() < 1e-8);
    }

    #[test]
    fn quaternion_and_matrix_strapdown_agree() {
        let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let w: Vec<DVec3> = t
            .iter()
            .map(|s| DVec3::new(s.sin(), 0.3, (2.0 * s).cos()))
            .collect();
        let q = integrate_orientation(DQuat::IDENTITY, &t, &w);
        // the stamped strapdown skips sample 0 (its interval lies before t[0])
        let mut p = Preintegration::new();
        for wk in &w[1..] {
            p.step(*wk, DVec3::ZERO, 0.01);
        }
        let qm = quat_from_mat(p.rot);
        assert!(q.last().unwrap().angle_between(qm) < 1e-9);
    }

    #[test]
    fn log_exp_roundtrip() {
        let phi = DVec3::new(0.3, -1.2, 2.0);
        assert!((quat_log(quat_exp(phi)) - phi).length() < 1e-12);
    }
}
