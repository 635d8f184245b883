//! The robust batch adjustment (DESIGN §6): iteratively reweighted Gauss–Newton with
//! Levenberg–Marquardt damping over the 42 unknowns only.
//!
//! Each iteration streams once over the (block-averaged) samples: it corrects each sample with
//! the current X, integrates the strapdown once from the first sample with its Jacobians
//! (window factors are differences of snapshots, see [`crate::strapdown::relative`]), evaluates
//! every factor as soon as its inputs are known and accumulates `H = Σ w JᵀJ/σ²` and
//! `g = Σ w Jᵀr/σ²` into the dense 42×42 normal equations. The full Jacobian is never built:
//! memory is O(N) for the data and O(42²) for the normal equations.
//!
//! Robust weights: Huber for the accelerometer-driven factors, Huber then Tukey for the
//! magnetometer (a redescending loss needs a good start). After convergence, a GLRT over
//! sliding windows marks gradual magnetic disturbances; their factors get weight 0 and the
//! adjustment is repeated until the set stops changing.

use crate::calibration::{
    Calibration, CalibrationResult, Heading, NoiseLevels, Progress, Span, Stage, Summary,
    Termination,
};
use crate::detect::{detect_rest, estimate_noise_without_spikes};
use crate::error::{Error, ErrorCode, Result};
use crate::factors::*;
use crate::options::CalibrationOptions;
use crate::params::{
    idx, InertialRows, Jac3, ModelMatrices, ParamVector, SensorModel, BLOCKS, INERTIAL, N_PARAMS,
};
use crate::recording::{median, Recording, Warning, WarningCode};
use crate::robust::Loss;
use crate::strapdown::{relative, Increment, Preintegration};
use glam::{DMat3, DQuat, DVec3};
use nalgebra::SMatrix;
use std::borrow::Cow;
use std::collections::BTreeMap;

type Mat42 = SMatrix<f64, N_PARAMS, N_PARAMS>;

/// χ² quantile with 3 degrees of freedom at 1 − p.
pub fn chi2_3_quantile(p: f64) -> f64 {
    chi2_quantile(3.0, p)
}

/// χ² quantile with k degrees of freedom at 1 − p (Wilson–Hilferty approximation).
pub fn chi2_quantile(k: f64, p: f64) -> f64 {
    // z for the upper tail p via a rational approximation of the inverse normal (Abramowitz–Stegun 26.2.23)
    let t = (-2.0 * p.ln()).sqrt();
    let z = t
        - (2.515517 + 0.802853 * t + 0.010328 * t * t)
            / (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
    k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
}

/// Pass a progress report to the caller; `false` from the callback cancels.
fn report(progress: &mut dyn FnMut(Progress) -> bool, p: Progress) -> Result<()> {
    if progress(p) {
        Ok(())
    } else {
        Err(Error::new(
            ErrorCode::Cancelled,
            "calibration cancelled by the caller",
        ))
    }
}

/// Samples as the adjustment sees them (block-averaged, magnetometer normalised).
struct SolverData<'r> {
    t: Cow<'r, [f64]>,
    acc: Cow<'r, [DVec3]>,
    gyr: Cow<'r, [DVec3]>,
    /// Raw field (µT); the solver divides by `mag_scale` as it reads it.
    mag: Option<Cow<'r, [DVec3]>>,
    mag_scale: f64,
}

impl<'r> SolverData<'r> {
    /// Block averages of `block` samples; at block 1 the recording is borrowed, not copied
    /// (memory per sample is a product target).
    fn new(rec: &'r Recording, block: usize, mag_scale: f64, use_mag: bool) -> SolverData<'r> {
        let n = rec.len() / block;
        let avg = |v: &'r [DVec3]| -> Cow<'r, [DVec3]> {
            if block == 1 {
                Cow::Borrowed(v)
            } else {
                Cow::Owned(
                    (0..n)
                        .map(|k| {
                            v[k * block..(k + 1) * block].iter().copied().sum::<DVec3>()
                                / block as f64
                        })
                        .collect(),
                )
            }
        };
        SolverData {
            t: if block == 1 {
                Cow::Borrowed(&rec.t)
            } else {
                Cow::Owned(
                    (0..n)
                        .map(|k| {
                            rec.t[k * block..(k + 1) * block].iter().sum::<f64>() / block as f64
                        })
                        .collect(),
                )
            },
            acc: avg(&rec.acc),
            gyr: avg(&rec.gyr),
            mag: rec
                .mag
                .as_deref()
                .filter(|_| use_mag)
                .map(|m| match held_field_retimed(m) {
                    // (at one sample per block the retimed field is the solver's as it is)
                    Some(r) if block == 1 => Cow::Owned(r),
                    Some(r) => Cow::Owned(mag_at_block_starts(&r, block, n).into_owned()),
                    None => mag_at_block_starts(m, block, n),
                }),
            mag_scale,
        }
    }
    fn len(&self) -> usize {
        self.t.len()
    }
    fn dt(&self, k: usize) -> f64 {
        let n = self.t.len();
        if k + 1 < n {
            self.t[k + 1] - self.t[k]
        } else {
            self.t[n - 1] - self.t[n - 2]
        }
    }
}

/// A magnetometer slower than the inertial sensors, whose samples are held (repeated
/// exactly) until its next reading, as BROAD's is: each value goes with the first sample that
/// shows it, the samples between two readings are interpolated. A held value lags by up to
/// its repeat count; that lag, paired with the gyro's rotation, reads as a rotation between
/// the sensors. `None` when under a tenth of the samples repeat their predecessor (a sensor
/// at the inertial rate; a few exact repeats of a quantised field change nothing).
pub(crate) fn held_field_retimed(m: &[DVec3]) -> Option<Vec<DVec3>> {
    let repeats = m.windows(2).filter(|w| w[0] == w[1]).count();
    if m.len() < 3 || repeats * 10 < m.len() {
        return None;
    }
    let starts: Vec<usize> = (0..m.len())
        .filter(|&k| k == 0 || m[k] != m[k - 1])
        .collect();
    let mut out = m.to_vec();
    for w in starts.windows(2) {
        let (a, b) = (w[0], w[1]);
        for (k, o) in out.iter_mut().enumerate().take(b).skip(a + 1) {
            let f = (k - a) as f64 / (b - a) as f64;
            *o = m[a].lerp(m[b], f);
        }
    }
    Some(out)
}

/// Above this share of samples whose magnetic update was excluded (GLRT) or down-weighted,
/// outside the stuck stretches, the magnetometer is named as rejected (`MAG_REJECTED`).
/// Measured: clean simulations 0.23–0.59, with the strong dipole (the phone in front of a
/// computer) up to 0.74, a phone with the strong dipole and 30 % of it stuck 0.83, a walk stuck
/// for 90 % 0.25; swapped or inverted magnetometer axes on the walks 0.87–0.88, where the
/// heading was 41–72° off with no warning (R8). Not caught: the phone with swapped axes (0.73,
/// heading 170° off) — the margin to the strong dipole is too thin to go lower. (Swapped or
/// inverted axes on the walks are now `MAG_AXES`, found before the adjustment; the phone, with
/// too few turns for that check, is still not caught.) Above it, the magnetometer is left out of
/// the result: inertial-only solution, no heading. 5-min phone checks beside the desk's magnets:
/// seed 5 0.854 (rejected), seed 12 0.75; the other fourteen down-weight 11–50 % of all their
/// relative updates (`Summary::downweighted_fraction`).
const MAG_REJECTED_SHARE: f64 = 0.85;

/// The share of solver samples whose shortest-span update the GLRT excluded or the robust
/// weights down-weighted, over the samples outside the stuck stretches (`MAG_STUCK`) and the
/// spikes (`MAG_SPIKES`): those are left out by design and say nothing of the sensor's axes
/// (R10: stuck for 90 % of a walk, the share over all updates was 0.93). `Some` above
/// [`MAG_REJECTED_SHARE`]: the magnetometer is rejected (`MAG_REJECTED`).
fn mag_rejected_share(last: &Pass, left_out: &[bool]) -> Option<f64> {
    let (mut count, mut down) = (0usize, 0usize);
    for (w, s) in last.mag_weight.iter().zip(left_out) {
        if !*s {
            count += 1;
            down += usize::from(*w < 0.5);
        }
    }
    let share = down as f64 / count.max(1) as f64;
    (count > 0 && share > MAG_REJECTED_SHARE).then_some(share)
}

/// `MAG_REJECTED`: the robust weights rejected most of the magnetometer's relative updates
/// (`share`), so the gyro was calibrated without it (`inertial`: the inertial-only solution
/// was kept), its blocks stayed at their priors, and the navigation takes no heading from it.
fn mag_rejected_warning(share: f64, inertial: bool) -> Warning {
    // (`inertial` is false only without robust weights, which reject nothing: kept for safety)
    let kept = if inertial {
        "Those it kept, if any, are no evidence on the gyro (they are the ones that happened to fit it), so the gyro and accelerometer were calibrated from the inertial sensors alone, and the magnetometer was not calibrated: it keeps its prior values (uncalibrated, unless options.prior gave a calibration)"
    } else {
        "The magnetometer is as good as uncalibrated"
    };
    Warning {
        code: WarningCode::MagRejected,
        message: format!(
            "{:.1} % of the magnetometer's relative updates disagree with the gyro and were down-weighted or excluded (over {:.0} % is more than a disturbed place explains): spikes, a swapped or inverted magnetometer axis, or a field that changes everywhere. {kept}. It gives no heading either: the heading is relative (0 at the start), not north. Check its axes against the gyro's, record away from magnets and steel, or switch it off (use_magnetometer: false)",
            100.0 * share,
            100.0 * MAG_REJECTED_SHARE
        ),
        sample: None,
    }
}

/// `MAG_AXES`: the magnetometer's axes, as written, do not turn with the gyro's, and another
/// reading of them does (`mag_axes`).
fn mag_axes_warning(v: &crate::mag_axes::AxesVerdict) -> Warning {
    Warning {
        code: WarningCode::MagAxes,
        message: format!(
            "the magnetometer's axes do not turn with the gyro's: as written, its field changes unlike the gyro's rotations ({} residual {:.0} % of the change over {} turns of 30°), but read as {} it fits them ({:.0} %). Its axes are in another order or have wrong signs (or the gyro's are). The calibration and the trajectory go on without the magnetometer (its data are kept as they are); fix its columns and run again for a magnetic heading",
            v.statistic,
            100.0 * v.given.sqrt(),
            v.spans,
            v.reading(),
            100.0 * v.best.sqrt()
        ),
        sample: None,
    }
}

/// The field of each block at the time its rotation state stands for. The strapdown steps
/// from block to block with the block's mean rate, so the state of block `k` is the rotation
/// at its first sample `kB` (at one sample per block the state of sample `k` goes with the
/// field of sample `k`). A plain block mean is the field `(B − 1)/2` samples later: turning
/// at ω, the pair was off by ω(B − 1)/2 of rotation, which the adjustment absorbed into the
/// g-sensitivity and scale of the gyro (R8: G_g.zy at −8.6σ at 400 Hz, −7.6σ at 200 Hz and a
/// PRIOR_CONFLICT at 285.7 Hz on the wrist walk). So the mean is taken over `B` samples
/// centred on `kB`: `kB ± (B − 1)/2` for odd `B`, and for even `B` the `B + 1` samples
/// `kB ± B/2` with half weight at both ends. The first block's window is cut at sample 0.
fn mag_at_block_starts(m: &[DVec3], block: usize, n_blocks: usize) -> Cow<'_, [DVec3]> {
    if block == 1 {
        return Cow::Borrowed(m);
    }
    let h = block / 2;
    let even = block % 2 == 0;
    Cow::Owned(
        (0..n_blocks)
            .map(|k| {
                let c = k * block;
                let (lo, hi) = (c.saturating_sub(h), (c + h).min(m.len() - 1));
                let mut sum = DVec3::ZERO;
                let mut weight = 0.0;
                for (j, v) in m.iter().enumerate().take(hi + 1).skip(lo) {
                    let w = if even && (j + h == c || j == c + h) {
                        0.5
                    } else {
                        1.0
                    };
                    sum += w * *v;
                    weight += w;
                }
                sum / weight
            })
            .collect(),
    )
}

/// Where the time stamps have gaps (an interval longer than [`crate::recording::is_gap`]
/// allows), found on the recording's own samples: on block averages a 60-ms gap at 285 Hz is
/// shorter than ten block intervals and would pass unseen. Nothing is known of the motion in a
/// gap, so no constraint crosses one.
struct Gaps {
    /// Per block: gaps before its first sample.
    from: Vec<u32>,
    /// Per block: gaps before its last sample (a block straddling a gap averages both sides).
    /// `None` when a block is one sample (then equal to `from`).
    to: Option<Vec<u32>>,
}

impl Gaps {
    fn new(t: &[f64], block: usize) -> Gaps {
        let dt_med = median(t.windows(2).map(|w| w[1] - w[0]).collect());
        let n = t.len() / block.max(1);
        let mut before = 0u32;
        let mut from = Vec::with_capacity(n);
        let mut to = (block > 1).then(|| Vec::with_capacity(n));
        for k in 0..n {
            let first = k * block;
            if first > 0 && crate::recording::is_gap(t[first] - t[first - 1], dt_med) {
                before += 1;
            }
            from.push(before);
            if let Some(to) = to.as_mut() {
                for j in first + 1..first + block {
                    before += u32::from(crate::recording::is_gap(t[j] - t[j - 1], dt_med));
                }
                to.push(before);
            }
        }
        Gaps { from, to }
    }
    /// Whether a window from block `a` to block `b` (a ≤ b) touches a gap, the blocks' own
    /// samples included.
    fn crosses(&self, a: usize, b: usize) -> bool {
        let end = self.to.as_ref().map_or(self.from[b], |to| to[b]);
        end != self.from[a]
    }
    /// Whether the recording has any gap.
    fn any(&self) -> bool {
        let last = self.to.as_ref().unwrap_or(&self.from).last();
        last.is_some_and(|&g| g > 0)
    }
}

const NOT_AT_REST: u32 = u32::MAX;

fn rest_of(v: u32) -> Option<usize> {
    (v != NOT_AT_REST).then_some(v as usize)
}

/// A window factor between two snapshot indices.
#[derive(Debug, Clone, Copy)]
struct Window {
    kind: FactorKind,
    /// Rest period (index into `rests`) whose mean is used at the start.
    rest_a: usize,
    /// Second rest (levelling only).
    rest_b: usize,
    from: usize,
    to: usize,
    sigma_place: f64,
}

/// Everything fixed during the adjustment.
struct Problem<'a> {
    data: &'a SolverData<'a>,
    /// Passes made, and how many of them reused the normal matrix (for the summary).
    passes: std::cell::Cell<(usize, usize)>,
    rests: Vec<Span>,
    /// Rest period of each sample (`NOT_AT_REST` outside them); u32 keeps it 4 bytes a sample.
    in_rest: Vec<u32>,
    windows: Vec<Window>,
    /// The closure (t_a, t_b, which) of each CUPT window, in the order of `windows`; `which`
    /// is its index in `loop_closures`, `None` for `returns_to_start`.
    cupt_times: Vec<(f64, f64, Option<usize>)>,
    /// Gaps in the time stamps: the relative magnetic factors and the GLRT windows skip a pair
    /// of samples with a gap between them.
    gaps: Gaps,
    /// Sorted unique snapshot indices.
    snaps: Vec<usize>,
    spans: Vec<usize>,
    sigma_a: f64,
    sigma_w: f64,
    /// σ_m of the normalised raw field per span (after variance-component scaling).
    sigma_m: Vec<f64>,
    gravity: f64,
    robust: bool,
    huber: Loss,
    tukey: Loss,
    prior: ParamVector,
    prior_sigma: ParamVector,
    free: [bool; N_PARAMS],
    /// Whether the long-window factors (levelling, ZUPT, CUPT) take part. They are strongly
    /// nonlinear in the gyro errors (a 0.3 °/s bias tilts the frame by 10° in 30 s), so the
    /// first stage calibrates from the rest and magnetic factors alone and adds them after.
    use_windows: bool,
    /// Bias instability (acc m/s², gyro rad/s) for the window factors.
    instability: (f64, f64),
    /// Whether the relative magnetic factors take part (off in the first stage).
    use_mag_factors: bool,
    /// Only the longest span's relative magnetic factors (the magnetometer stage; see there).
    longest_span_only: bool,
    /// A trial predicted to converge also keeps the per-sample rotation and field
    /// (`Pass::rot`, `mag`, `dip`): the full stage's last pass then serves the GLRT round that
    /// follows at the same model, instead of a cost pass of its own. (Only a trial that keeps
    /// the normal matrix is predicted so: with `reuse_normal_matrix` off, each round makes its
    /// cost pass as before.)
    keep_converging: bool,
    /// How much the field's direction may differ between the places of two rest periods (rad):
    /// the noise floor of the rest-to-rest magnetic factor.
    rest_mag_tolerance: f64,
}

/// Result of one pass.
struct Pass {
    cost: f64,
    h: Mat42,
    /// `h` was taken over from an earlier pass (only the gradient is this pass' own).
    h_reused: bool,
    g: ParamVector,
    counts: BTreeMap<FactorKind, (usize, usize)>,
    /// Per solver sample, the robust weight of the shortest-span magnetic factor ending there.
    mag_weight: Vec<f64>,
    /// Robust scale estimate per span: median standardised residual norm / median of χ(3).
    mag_scale: Vec<f64>,
    /// Global rotation and corrected field per sample (only when asked for, for the GLRT).
    rot: Vec<DQuat>,
    mag: Vec<DVec3>,
    /// Dip angle (rad) per sample, NaN unless the sample is quasi-static (same condition).
    dip: Vec<f64>,
    /// Per rest period: the mean raw zero-rate residual `ȳ_ω − b_ω − G_ω f̄` and its sample count.
    rest_gyro: Vec<(DVec3, usize)>,
    /// Per rest period: the mean corrected specific force `f̄` (m/s², sensor frame) and its
    /// sample count.
    rest_force: Vec<(DVec3, usize)>,
    /// Per CUPT window (in order): its standardised residual norm.
    cupt_u: Vec<f64>,
}

impl Pass {
    /// Frees the per-sample rotation, field and dip (`keep`), which only the GLRT reads.
    fn drop_per_sample(&mut self) {
        self.rot = Vec::new();
        self.mag = Vec::new();
        self.dip = Vec::new();
    }

    /// Gyro bias instability seen in the data (rad/s per axis): the RMS change of the mean
    /// zero-rate residual between consecutive rest periods, less what white noise explains.
    /// Also the test of "no more wander than `assumed` (rad/s)": the changes over their
    /// variance under it (white noise of the two means plus `assumed`²), χ² with 3 degrees of
    /// freedom per pair of consecutive rests, returned as (statistic, degrees of freedom).
    fn gyro_bias_change(&self, sigma_w: f64, assumed: f64) -> Option<(f64, f64, f64)> {
        let means: Vec<(DVec3, usize)> = self
            .rest_gyro
            .iter()
            .filter(|(_, n)| *n > 0)
            .copied()
            .collect();
        if means.len() < 2 {
            return None;
        }
        let mut excess = 0.0;
        let mut chi2 = 0.0;
        for w in means.windows(2) {
            let d = w[1].0 - w[0].0;
            let d2 = d.length_squared() / 3.0;
            let noise = sigma_w * sigma_w * (1.0 / w[0].1 as f64 + 1.0 / w[1].1 as f64);
            excess += (d2 - noise).max(0.0);
            chi2 += d.length_squared() / (noise + assumed * assumed).max(1e-300);
        }
        let pairs = (means.len() - 1) as f64;
        Some(((excess / pairs).sqrt(), chi2, 3.0 * pairs))
    }

    /// Accelerometer bias instability seen in the data (m/s²): the RMS change of `‖f̄‖ − g`
    /// between rest periods in the same pose, less what white noise explains, and the test of
    /// "no more than `assumed`" as for the gyro (χ², one degree of freedom per pair). Each rest
    /// is compared with the latest earlier one in its pose (mean forces within
    /// [`SAME_POSE_DEG`]): across poses, an accelerometer model that cannot fit every pose (its
    /// scale held, say) reads as a change too. Only the change along gravity is seen: a change
    /// across it tilts the mean as a new pose would (a warming accelerometer drifts on every
    /// axis, so this one stands for each). A drift the constant-bias model cannot follow
    /// otherwise bends the gyro through the window factors: a 0.002 m/s³ drift took wrist walks
    /// from 0.7–1.9° to 8–18°.
    fn acc_bias_change(&self, sigma_a: f64, assumed: f64) -> Option<(f64, f64, f64)> {
        let rests: Vec<(DVec3, usize)> = self
            .rest_force
            .iter()
            .filter(|(_, n)| *n > 0)
            .copied()
            .collect();
        let same_pose = SAME_POSE_DEG.to_radians();
        let (mut excess, mut chi2, mut pairs) = (0.0, 0.0, 0usize);
        for (i, &(f, n)) in rests.iter().enumerate() {
            let Some(&(f0, n0)) = rests[..i]
                .iter()
                .rev()
                .find(|(f0, _)| f0.angle_between(f) < same_pose)
            else {
                continue;
            };
            let d = f.length() - f0.length();
            let noise = sigma_a * sigma_a * (1.0 / n0 as f64 + 1.0 / n as f64);
            excess += (d * d - noise).max(0.0);
            chi2 += d * d / (noise + assumed * assumed).max(1e-300);
            pairs += 1;
        }
        (pairs > 0).then(|| {
            let pairs = pairs as f64;
            ((excess / pairs).sqrt(), chi2, pairs)
        })
    }
}

/// A loop closure whose standardised misfit exceeds this is rejected (`LOOP_CLOSURE_REJECTED`):
/// far beyond what its noise (the declared σ and the drift it propagates) explains.
const CUPT_REJECT_U: f64 = 5.0;

/// Two rest periods are in the same pose when their mean specific forces are within this angle
/// (degrees): a drift of 0.15 m/s² across gravity tilts the mean by 0.9°.
const SAME_POSE_DEG: f64 = 5.0;

/// Significance of the `GYRO_BIAS_WANDER` and `ACC_BIAS_WANDER` tests (χ² of the bias changes
/// between rests).
const BIAS_WANDER_P: f64 = 1e-3;

/// What a relative magnetic factor needs of an earlier sample.
struct RingEntry {
    m: DVec3,
    rot: DMat3,
    t: f64,
}

impl<'a> Problem<'a> {
    fn mag_loss(&self, tukey: bool) -> Loss {
        if !self.robust {
            Loss::Trivial
        } else if tukey {
            self.tukey
        } else {
            self.huber
        }
    }

    /// Mean corrected field (normalised units, with its Jacobian) over the undisturbed samples
    /// of each rest period, for the rest-to-rest magnetic factor. A loop of its own: the few
    /// rest samples are read again rather than the hot per-sample loop carrying it.
    #[inline(never)]
    fn rest_field_means(
        &self,
        mm: &ModelMatrices,
        jac: bool,
        disturbed: &[bool],
        out: &mut [RestMean],
    ) {
        let d = self.data;
        let Some(mag) = d.mag.as_deref() else {
            return;
        };
        let mut jm = Jac3::zeros();
        for (span, mean) in self.rests.iter().zip(out.iter_mut()) {
            for k in span.start..span.end {
                if disturbed[k] {
                    continue;
                }
                let y_m = mag[k] / d.mag_scale;
                let m = if jac {
                    mm.correct_mag_jac(y_m, &mut jm)
                } else {
                    mm.correct_mag(y_m)
                };
                mean.add(m, &jm);
            }
        }
    }

    /// One streaming pass: cost, and (with `jac`) the normal equations. With `reuse_h` the
    /// pass computes the gradient only and returns that `H` as its own (see `lm_iterations`).
    fn pass(
        &self,
        model: &SensorModel,
        jac: bool,
        tukey: bool,
        disturbed: &[bool],
        keep: bool,
        reuse_h: Option<&Mat42>,
    ) -> Result<Pass> {
        let (p, r) = self.passes.get();
        self.passes.set((p + 1, r + usize::from(reuse_h.is_some())));
        let mm = model.matrices().ok_or_else(|| {
            Error::new(
                ErrorCode::SolverFailure,
                "the model matrices became singular during the adjustment",
            )
        })?;
        let d = self.data;
        let n = d.len();
        let (sigma_a, sigma_w) = (self.sigma_a, self.sigma_w);
        let acc_loss = if self.robust {
            self.huber
        } else {
            Loss::Trivial
        };
        let mag_loss = self.mag_loss(tukey);
        let mut out = Pass {
            cost: 0.0,
            h: reuse_h.copied().unwrap_or_else(Mat42::zeros),
            h_reused: reuse_h.is_some(),
            g: ParamVector::zeros(),
            counts: BTreeMap::new(),
            mag_weight: vec![0.0; n],
            mag_scale: vec![1.0; self.spans.len()],
            rot: Vec::new(),
            mag: Vec::new(),
            dip: Vec::new(),
            rest_gyro: vec![(DVec3::ZERO, 0); self.rests.len()],
            rest_force: vec![(DVec3::ZERO, 0); self.rests.len()],
            cupt_u: Vec::new(),
        };
        let mut mag_u: Vec<Vec<f64>> = vec![Vec::new(); self.spans.len()];
        let free_idx: Vec<usize> = (0..N_PARAMS).filter(|&i| self.free[i]).collect();
        // The strapdown Jacobians are needed only by the window and magnetic factors.
        // (and only when an inertial parameter is free: stage 2 fits the magnetometer alone)
        let inertial_free = self.free[..INERTIAL].iter().any(|f| *f);
        let need_j =
            jac && inertial_free && (self.use_windows || (self.use_mag_factors && d.mag.is_some()));
        // The normal equations of the free parameters, accumulated compactly (nf × nf,
        // column-major, upper triangle) so that the hot loop below runs over contiguous rows
        // whether all 42 parameters are free or a stage fits a subset; scattered into `out.h`
        // at the end of the pass.
        let nf = free_idx.len();
        let new_h = jac && reuse_h.is_none();
        let mut h_free = if new_h {
            vec![0.0f64; nf * nf]
        } else {
            Vec::new()
        };
        let mut add =
            |out: &mut Pass, kind: FactorKind, lin: &Linearized, loss: Loss, ext: f64| -> f64 {
                let u = lin.u();
                let w = loss.weight(u) * ext;
                out.cost += loss.rho(u) * ext;
                let e = out.counts.entry(kind).or_insert((0, 0));
                e.0 += 1;
                if w < 0.5 {
                    e.1 += 1;
                }
                // (nothing to accumulate when a stage has no free parameter, e.g. the
                // magnetometer stage when its blocks are not estimated)
                if jac && w > 0.0 && nf > 0 {
                    // The hot loop: H += s JᵀJ, g += s Jᵀr over the free columns only, upper
                    // triangle (mirrored once at the end of the pass). J comes as three rows
                    // (`Linearized::j`; a one-row factor's rows 1 and 2 are zero); a stage that
                    // fits a subset gathers its free columns into three contiguous rows, so
                    // that the inner loop vectorises either way.
                    debug_assert!(
                        lin.j[lin.dim..].iter().flatten().all(|v| *v == 0.0),
                        "the rows of a factor beyond its dimension must be zero"
                    );
                    let s = w / (lin.sigma * lin.sigma);
                    let r = [lin.r.x, lin.r.y, lin.r.z];
                    let mut gathered = [[0.0f64; N_PARAMS]; 3];
                    let rows = if nf == N_PARAMS {
                        // all free, the common case: the factor's own rows
                        &lin.j
                    } else {
                        for (ci, &c) in free_idx.iter().enumerate() {
                            for (g, row) in gathered.iter_mut().zip(&lin.j) {
                                g[ci] = row[c];
                            }
                        }
                        &gathered
                    };
                    let [r0, r1, r2] = rows;
                    if !new_h {
                        for (ci, &c) in free_idx.iter().enumerate() {
                            let (a0, a1, a2) = (s * r0[ci], s * r1[ci], s * r2[ci]);
                            out.g[c] += a0 * r[0] + a1 * r[1] + a2 * r[2];
                        }
                        return w;
                    }
                    for (ci, col) in h_free.chunks_exact_mut(nf).enumerate() {
                        let (a0, a1, a2) = (s * r0[ci], s * r1[ci], s * r2[ci]);
                        for (((h, x0), x1), x2) in col[..=ci]
                            .iter_mut()
                            .zip(&r0[..=ci])
                            .zip(&r1[..=ci])
                            .zip(&r2[..=ci])
                        {
                            *h += a0 * x0 + a1 * x1 + a2 * x2;
                        }
                        out.g[free_idx[ci]] += a0 * r[0] + a1 * r[1] + a2 * r[2];
                    }
                }
                w
            };
        let mut pre = Preintegration::new();
        let mut snaps: Vec<Increment> = Vec::with_capacity(self.snaps.len());
        let mut snap_i = 0;
        let mut means: Vec<RestMean> = vec![RestMean::new(); self.rests.len()];
        // mean corrected field per rest (normalised units), for the rest-to-rest factor
        let mut mag_means: Vec<RestMean> = vec![RestMean::new(); self.rests.len()];
        let mut gyr_sum = vec![DVec3::ZERO; self.rests.len()];
        let longest = self.spans.iter().max().copied().unwrap_or(0);
        let ring_len = longest + 1;
        let mut ring: Vec<RingEntry> = Vec::with_capacity(ring_len);
        // the rotation Jacobians of the same samples, kept only when they are needed (720 B each)
        let mut ring_j: Vec<InertialRows> = Vec::with_capacity(if need_j { ring_len } else { 0 });
        let mut j_rel: InertialRows = [[0.0; INERTIAL]; 3];
        let (mut ja, mut jw) = (Jac3::zeros(), [[0.0; INERTIAL]; 3]);
        // reused per magnetic factor: its Jacobian is 1 KB
        let (mut lin_buf, mut cost_buf) = (Linearized::zeroed3(), Linearized::zeroed3());
        if keep {
            out.rot.reserve(n);
            out.mag.reserve(n);
            out.dip.reserve(n);
        }
        // Rest factors alone (the first stage) need the rest samples only.
        let rests_only = !(self.use_windows || keep || self.use_mag_factors && d.mag.is_some());
        if rests_only {
            for (r, span) in self.rests.iter().enumerate() {
                for k in span.start..span.end {
                    let a = if jac && inertial_free {
                        mm.correct_acc_jac(d.acc[k], &mut ja)
                    } else {
                        mm.correct_acc(d.acc[k])
                    };
                    means[r].add(a, &ja);
                    gyr_sum[r] += d.gyr[k];
                }
            }
        }
        for k in 0..if rests_only { 0 } else { n } {
            while snap_i < self.snaps.len() && self.snaps[snap_i] == k {
                snaps.push(pre.increment());
                snap_i += 1;
            }
            let a = if jac && inertial_free {
                mm.correct_acc_jac(d.acc[k], &mut ja)
            } else {
                mm.correct_acc(d.acc[k])
            };
            let w = if need_j {
                mm.correct_gyr_jac(d.gyr[k], a, &ja, &mut jw)
            } else {
                mm.correct_gyr(d.gyr[k], a)
            };
            if let Some(r) = rest_of(self.in_rest[k]) {
                means[r].add(a, &ja);
                gyr_sum[r] += d.gyr[k];
            }
            if let Some(mag) = d.mag.as_deref().filter(|_| self.use_mag_factors) {
                let y_m = mag[k] / d.mag_scale;
                // (the factor has the field's Jacobian in closed form)
                let m = mm.correct_mag(y_m);
                let entry = RingEntry {
                    m,
                    rot: pre.rot,
                    t: pre.dt_sum,
                };
                if need_j {
                    let j = pre.j_rot;
                    if ring_j.len() < ring_len {
                        ring_j.push(j);
                    } else {
                        ring_j[k % ring_len] = j;
                    }
                }
                if keep {
                    out.rot.push(DQuat::from_mat3(&pre.rot));
                    out.mag.push(m);
                    // the dip (angle between field and gravity) where the accelerometer shows
                    // gravity: slow, quasi-static motion
                    let quiet = (a.length() - self.gravity).abs() < 0.3 && w.length() < 1.0;
                    out.dip
                        .push(if quiet { m.angle_between(a) } else { f64::NAN });
                }
                if ring.len() < ring_len {
                    ring.push(entry);
                } else {
                    ring[k % ring_len] = entry;
                }
                let cur = &ring[k % ring_len];
                for (si, &span) in self.spans.iter().enumerate() {
                    if self.longest_span_only && span < longest {
                        continue;
                    }
                    // Every pair (t, t+T) (DESIGN §5 #3). Tried: the longer span only on a grid of
                    // step T (non-overlapping, statistically cleaner) lost too much: BROAD 05
                    // orientation 1.1° → 4.9°.
                    if k < span || self.gaps.crosses(k - span, k) {
                        continue;
                    }
                    let i = k - span;
                    let old = &ring[i % ring_len];
                    let rot = old.rot.transpose() * cur.rot;
                    let lin: &Linearized = if jac {
                        // J_θ of the relative rotation in the origin's frame: J_k − J_i
                        // (strapdown::relative); the factor turns it into frame i with R_i.
                        if need_j {
                            let (jc, jo) = (&ring_j[k % ring_len], &ring_j[i % ring_len]);
                            for ((x, c), o) in j_rel.iter_mut().zip(jc).zip(jo) {
                                for ((x, c), o) in x.iter_mut().zip(c).zip(o) {
                                    *x = c - o;
                                }
                            }
                        }
                        RelMagFactor::linearize(
                            &mut lin_buf,
                            &mm.d_m,
                            &mm.d_m_inv,
                            old.m,
                            cur.m,
                            &rot,
                            need_j.then_some((&old.rot, &j_rel)),
                            cur.t - old.t,
                            self.sigma_m[si],
                            sigma_w,
                            d.dt(k),
                        );
                        &lin_buf
                    } else {
                        // cost only: no Jacobian (`cost_buf`'s stays zero)
                        let (r, sigma) = RelMagFactor::residual(
                            &mm.d_m,
                            old.m,
                            cur.m,
                            &rot,
                            cur.t - old.t,
                            self.sigma_m[si],
                            sigma_w,
                            d.dt(k),
                        );
                        cost_buf.r = r;
                        cost_buf.sigma = sigma;
                        &cost_buf
                    };
                    let ext = if disturbed[i] || disturbed[k] {
                        0.0
                    } else {
                        1.0
                    };
                    if ext > 0.0 {
                        mag_u[si].push(lin.u());
                    }
                    let wgt = add(&mut out, FactorKind::RelMag, lin, mag_loss, ext);
                    if si == 0 {
                        out.mag_weight[i..=k].iter_mut().for_each(|x| *x = wgt);
                    }
                }
            } else if keep {
                out.rot.push(DQuat::from_mat3(&pre.rot));
            }
            if k + 1 < n {
                if need_j {
                    pre.step_with_jacobians(w, &jw, a, &ja, d.dt(k));
                } else {
                    pre.step(w, a, d.dt(k));
                }
            }
        }
        while snap_i < self.snaps.len() {
            snaps.push(pre.increment());
            snap_i += 1;
        }
        if d.mag.is_some() && self.use_mag_factors && self.use_windows {
            self.rest_field_means(&mm, jac, disturbed, &mut mag_means);
        }
        for m in means.iter_mut().chain(mag_means.iter_mut()) {
            m.finish();
        }
        // Rest factors, one per rest period on its means (DESIGN §5 #1, #2). Per-sample factors
        // would treat thousands of samples of one rest as independent evidence; real sensors
        // are not that stable (temperature, bias wander), so a rest mean is worth σ²/n plus a
        // floor — the bias instability — and no more. Otherwise the adjustment fits
        // millimetre-per-second² differences between rests with metre-per-second² biases.
        // They are plain least squares: a rest mean is the most reliable evidence there is, and
        // under Huber a rest that other (possibly disturbed) factors pull away is down-weighted
        // for being pulled — a vicious circle that let a magnet set the gyro bias (BROAD 31).
        let (floor_a, floor_w) = self.instability;
        for (r, mean) in means.iter().enumerate() {
            if mean.n == 0 {
                continue;
            }
            let n = mean.n as f64;
            let y_w = gyr_sum[r] / n;
            let s_a = (sigma_a * sigma_a / n + floor_a * floor_a).sqrt();
            let s_w = (sigma_w * sigma_w / n + floor_w * floor_w).sqrt();
            add(
                &mut out,
                FactorKind::Gravity,
                &GravityFactor::linearize(&mm, mean.f, &mean.j, self.gravity, s_a),
                Loss::Trivial,
                1.0,
            );
            let zr = ZeroRateFactor::linearize(&mm, y_w, mean.f, &mean.j, s_w);
            out.rest_gyro[r] = (zr.r, mean.n);
            out.rest_force[r] = (mean.f, mean.n);
            add(&mut out, FactorKind::ZeroRate, &zr, Loss::Trivial, 1.0);
        }
        let snap = |k: usize| {
            &snaps[self
                .snaps
                .binary_search(&k)
                .expect("snapshot index registered")]
        };
        let dt = d.dt(0);
        let windows: &[Window] = if self.use_windows { &self.windows } else { &[] };
        let wn = WindowNoise {
            acc: sigma_a,
            gyr: sigma_w,
            acc_bias: self.instability.0,
            gyr_bias: self.instability.1,
            dt,
        };
        // The tilt mismatch the levelling factor leaves at the end of a window, θ, is error the
        // gyro model did not explain; it also corrupts that window's ZUPT by about g θ T/2, which
        // the accelerometer must not be made to absorb: the ZUPT noise is widened by it
        // (evaluated at the current X, like every IRLS weight).
        let mut tilt_left = 0.0;
        for win in windows {
            let inc = relative(snap(win.from), snap(win.to));
            if win.kind == FactorKind::RestMag {
                if self.use_mag_factors {
                    let lin = RestMagFactor::linearize(
                        &mag_means[win.rest_a],
                        &mag_means[win.rest_b],
                        &means[win.rest_a],
                        &means[win.rest_b],
                        &inc,
                        self.sigma_m.first().copied().unwrap_or(0.0),
                        self.rest_mag_tolerance,
                        need_j,
                        &wn,
                    );
                    if let Some(lin) = lin {
                        add(&mut out, win.kind, &lin, acc_loss, 1.0);
                    }
                }
                continue;
            }
            let mut lin = match win.kind {
                FactorKind::Levelling => {
                    let l = LevellingFactor::linearize(
                        &means[win.rest_a],
                        &means[win.rest_b],
                        &inc,
                        &wn,
                    );
                    tilt_left = l.r.length();
                    l
                }
                FactorKind::Zupt => ZuptFactor::linearize(&mm, &means[win.rest_a], &inc, &wn),
                _ => CuptFactor::linearize(&mm, &means[win.rest_a], &inc, win.sigma_place, &wn),
            };
            if win.kind == FactorKind::Zupt {
                let e = self.gravity * tilt_left * inc.dt_sum / 2.0;
                lin.sigma = (lin.sigma * lin.sigma + e * e).sqrt();
            }
            if win.kind == FactorKind::Cupt {
                out.cupt_u.push(lin.u());
            }
            add(&mut out, win.kind, &lin, acc_loss, 1.0);
        }
        // L2 prior (DESIGN §5 #7)
        for i in 0..N_PARAMS {
            let r = (model.x[i] - self.prior[i]) / self.prior_sigma[i];
            out.cost += 0.5 * r * r;
            if jac {
                let s = 1.0 / (self.prior_sigma[i] * self.prior_sigma[i]);
                if new_h {
                    out.h[(i, i)] += s;
                }
                out.g[i] += s * (model.x[i] - self.prior[i]);
            }
        }
        if new_h {
            // scatter the free block accumulated above, mirroring its upper triangle
            for (ci, &c) in free_idx.iter().enumerate() {
                for (ri, &r) in free_idx[..=ci].iter().enumerate() {
                    let v = h_free[nf * ci + ri];
                    out.h[(r, c)] += v;
                    if r != c {
                        out.h[(c, r)] += v;
                    }
                }
            }
        }
        const CHI3_MEDIAN: f64 = 1.5382; // median of a χ(3) variable
        for (si, u) in mag_u.iter_mut().enumerate() {
            if !u.is_empty() {
                let mid = u.len() / 2;
                u.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
                out.mag_scale[si] = u[mid] / CHI3_MEDIAN;
            }
        }
        Ok(out)
    }
}

/// Outcome of a series of LM iterations.
struct Solve {
    model: SensorModel,
    iterations: usize,
    termination: Termination,
    last: Pass,
}

/// LM iterations over a subset of the parameters (`keep`: indices inside the estimated ones,
/// e.g. only the magnetometer blocks); the rest held. Returns the solve and the subset's mask
/// (for its covariance); the problem's own mask is left as it was.
#[allow(clippy::too_many_arguments)]
fn lm_on_subset(
    prob: &mut Problem,
    keep: std::ops::Range<usize>,
    start: SensorModel,
    max_iter: usize,
    tukey: bool,
    disturbed: &[bool],
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
    fraction: (f64, f64),
) -> Result<(Solve, [bool; N_PARAMS])> {
    let all_free = prob.free;
    for (i, f) in prob.free.iter_mut().enumerate() {
        *f = *f && keep.contains(&i);
    }
    let subset = prob.free;
    let sol = lm_iterations(
        prob,
        start,
        max_iter,
        tukey,
        disturbed,
        opts,
        progress,
        Stage::Solve,
        fraction,
    );
    prob.free = all_free;
    Ok((sol?, subset))
}

#[allow(clippy::too_many_arguments)] // the stage's settings, kept explicit
fn lm_iterations(
    prob: &mut Problem,
    start: SensorModel,
    max_iter: usize,
    tukey: bool,
    disturbed: &[bool],
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
    stage: Stage,
    fraction: (f64, f64),
) -> Result<Solve> {
    let mut model = start;
    let mut lambda = 1e-6;
    let mut termination = Termination::MaxIterations;
    let mut it = 0;
    let mut cur = prob.pass(&model, true, tukey, disturbed, false, None)?;
    'iterations: while it < max_iter {
        it += 1;
        report(
            progress,
            Progress {
                stage,
                iteration: it,
                cost: cur.cost,
                // Half of the stage's share every two iterations: most stages converge in a
                // handful of their 30 allowed, and counted against the limit the fraction then
                // leapt at the stage's end (0.42 → 0.75).
                // (iterations done before this one: a stage's first report is its start)
                fraction: fraction.0
                    + (fraction.1 - fraction.0) * (1.0 - 0.5f64.powf((it - 1) as f64 / 2.0)),
            },
        )?;
        let mut accepted = false;
        for _ in 0..8 {
            let mut h = cur.h;
            for i in 0..N_PARAMS {
                if prob.free[i] {
                    h[(i, i)] *= 1.0 + lambda;
                } else {
                    h.row_mut(i).fill(0.0);
                    h.column_mut(i).fill(0.0);
                    h[(i, i)] = 1.0;
                }
            }
            let mut g = cur.g;
            for i in 0..N_PARAMS {
                if !prob.free[i] {
                    g[i] = 0.0;
                }
            }
            let Some(chol) = nalgebra::Cholesky::new(h) else {
                lambda *= 10.0;
                continue;
            };
            let mut step = -chol.solve(&g);
            // Trust region in prior sigmas: no parameter moves by more than 3σ_prior per step.
            let largest = (0..N_PARAMS)
                .map(|i| (step[i] / prob.prior_sigma[i]).abs())
                .fold(0.0, f64::max);
            if largest > 3.0 {
                step *= 3.0 / largest;
            }
            let mut trial = model;
            for i in 0..N_PARAMS {
                trial.x[i] += step[i];
            }
            // The trial is linearised right away: a Gauss–Newton step from a good start is
            // nearly always accepted, and its normal equations are the next iteration's, so
            // one pass per iteration instead of a cost pass and then a linearising one. (A
            // rejected trial costs a linearising pass instead of a cost-only one.)
            // A trial that the quadratic model predicts to converge (decrease below either cost
            // tolerance) is most likely the stage's last pass, whose H only gives the
            // covariance: it keeps the current H, one small step old, and accumulates the
            // gradient only, half a pass's work (`reuse_normal_matrix`).
            let predicted = -g.dot(&step) - 0.5 * step.dot(&(cur.h * step));
            // the two cost tolerances: relative, and absolute where the cost is small
            let (rel_tol, abs_tol) = (opts.cost_tolerance * cur.cost, opts.absolute_cost_tolerance);
            let reuse =
                opts.reuse_normal_matrix && !cur.h_reused && predicted < rel_tol.max(abs_tol);
            let trial_pass = prob
                .pass(
                    &trial,
                    true,
                    tukey,
                    disturbed,
                    reuse && prob.keep_converging,
                    reuse.then_some(&cur.h),
                )
                .ok();
            let trial_cost = trial_pass.as_ref().map_or(f64::INFINITY, |p| p.cost);
            if let (Some(next), true) =
                (trial_pass, trial_cost.is_finite() && trial_cost <= cur.cost)
            {
                let decrease = cur.cost - trial_cost;
                let max_step = (0..N_PARAMS)
                    .map(|i| (step[i] / prob.prior_sigma[i]).abs())
                    .fold(0.0, f64::max);
                // Converged: no decrease at all; a decrease below the relative tolerance; or one
                // below the absolute tolerance that the quadratic model predicted too. The
                // prediction bounds the step just taken: a damped or clipped LM step has
                // `predicted ≥ ½ sᵀHs`, so no parameter moved by more than √(2·predicted) of its
                // σ under this stage's H (the actual decrease alone bounds nothing where the
                // residuals are nonlinear).
                let converged = decrease <= 0.0
                    || decrease < rel_tol
                    || (decrease < abs_tol && predicted < abs_tol);
                model = trial;
                cur = next;
                lambda = (lambda / 3.0).max(1e-9);
                accepted = true;
                if converged {
                    termination = Termination::ConvergedCost;
                } else if max_step < opts.step_tolerance {
                    termination = Termination::ConvergedStep;
                } else {
                    break;
                }
                break 'iterations;
            }
            if cur.h_reused {
                // The step came from a normal matrix one step old (the trial it was kept for
                // did not converge after all): refresh it before damping. A chord step can be
                // poor where the robust weights move; an earlier rule that reused the matrix
                // after any small step had the 60-min walk reject four of them in a row.
                cur = prob.pass(&model, true, tukey, disturbed, false, None)?;
                continue;
            }
            lambda *= 10.0;
        }
        if !accepted {
            termination = Termination::ConvergedNoDecrease;
            break;
        }
    }
    // The stage's share is done: a stage that converges in 5 of its 30 allowed iterations
    // reported 0.42 and the next event 0.75 before this.
    report(
        progress,
        Progress {
            stage,
            iteration: it,
            cost: cur.cost,
            fraction: fraction.1,
        },
    )?;
    Ok(Solve {
        model,
        iterations: it,
        termination,
        last: cur,
    })
}

/// Covariance `H⁻¹` of the free parameters from the undamped normal equations of the last
/// pass of a solve, or of the pass before it when the last one kept them (`Pass::h_reused`:
/// one small step earlier). Fixed parameters get a unit diagonal and are not meaningful.
fn covariance(h: &Mat42, free: &[bool; N_PARAMS]) -> Result<Mat42> {
    let mut h = *h;
    for i in 0..N_PARAMS {
        if !free[i] {
            h.row_mut(i).fill(0.0);
            h.column_mut(i).fill(0.0);
            h[(i, i)] = 1.0;
        }
    }
    h.try_inverse().ok_or_else(|| {
        Error::new(
            ErrorCode::SolverFailure,
            "the normal equations are singular at the solution",
        )
    })
}

/// GLRT (DESIGN §6): over sliding windows of length W, the shortest-span relative updates
/// telescope to the update across the whole window, `m_a − ΔR_{a,b} m_b`, whose mean shift is
/// tested against χ²(3) at level p. Windows that fail mark their samples as disturbed.
/// `left_out`: the samples the magnetometer takes no part at anyway (stuck, spiked): no window
/// is tested from or to one, and the quarter means leave them out (a 200-µT spike in a quarter
/// moved its mean magnitude by 10 µT: with spikes every 50 samples, every window failed).
fn glrt(prob: &Problem, pass: &Pass, opts: &CalibrationOptions, left_out: &[bool]) -> Vec<bool> {
    let d = prob.data;
    let n = d.len();
    let mut out = vec![false; n];
    if pass.mag.len() != n {
        return out;
    }
    let dt = d.dt(0);
    let w = ((opts.glrt.window_s / dt).round() as usize)
        .max(2)
        .min(n - 1);
    let thr = chi2_3_quantile(opts.glrt.p_value);
    // (the noise of the shortest span; none without the magnetometer's factors)
    let Some(&sig_m) = prob.sigma_m.first() else {
        return out;
    };
    let step = (w / 4).max(1);
    let mut stats = Vec::new();
    let mut a = 0;
    let gaps = &prob.gaps;
    while a + w < n {
        let b = a + w;
        if gaps.crosses(a, b) || left_out[a] || left_out[b] {
            // the rotation across a gap is unknown: no test there
            a += step;
            continue;
        }
        let r = pass.mag[a] - (pass.rot[a].inverse() * pass.rot[b]) * pass.mag[b];
        let t = d.t[b] - d.t[a];
        let var = 2.0 * sig_m * sig_m
            + pass.mag[b].length_squared() * prob.sigma_w * prob.sigma_w * t * dt;
        stats.push((a, b, r.length_squared() / var));
        a += step;
    }
    if stats.is_empty() {
        return out;
    }
    // Self-normalisation: over 1 s the white-noise model understates the error of the gyro
    // (bias instability, residual calibration error). Scale so that the median window follows
    // χ²(3) (median 2.366) when it does not already; a disturbance must then stand out.
    let mut v: Vec<f64> = stats.iter().map(|s| s.2).collect();
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let scale = (v[mid] / 2.366).max(1.0);
    for (a, b, st) in stats {
        if st / scale > thr {
            out[a..=b].iter_mut().for_each(|x| *x = true);
        }
    }
    // Two tests that need no gyro, each on the means of the window's first and last quarter
    // (one sample is too noisy: compared sample to sample, the dip — ~1° of noise on BROAD's
    // magnetometer — fired in 7 % of the windows of an undisturbed rest):
    //  - magnitude: in a homogeneous field ‖m‖ does not change whatever the motion, so a field
    //    that turns with the motion (the gyro can be bent to follow it) still betrays itself;
    //  - dip, where the accelerometer shows gravity (slow, quasi-static motion; NaN elsewhere).
    let q = (w / 4).max(1);
    let kept = |k: usize, v: f64| if left_out[k] { f64::NAN } else { v };
    let norm = PrefixMean::new(
        pass.mag
            .iter()
            .enumerate()
            .map(|(k, m)| kept(k, m.length())),
    );
    let dip = PrefixMean::new(pass.dip.iter().enumerate().map(|(k, d)| kept(k, *d)));
    let (tol_m, tol_dip) = (
        opts.glrt.magnitude_tolerance,
        opts.glrt.dip_tolerance_deg.to_radians(),
    );
    let mut a = 0;
    while a + w < n {
        let b = a + w;
        if gaps.crosses(a, b) {
            a += step;
            continue;
        }
        let (first, last) = ((a, a + q), (b + 1 - q, b + 1));
        let magnitude_changed = match (norm.mean(first), norm.mean(last)) {
            (Some(na), Some(nb)) => (na - nb).abs() > tol_m * na.max(nb),
            _ => false,
        };
        let dip_changed = match (dip.mean(first), dip.mean(last)) {
            (Some(da), Some(db)) => (da - db).abs() > tol_dip,
            _ => false,
        };
        if magnitude_changed || dip_changed {
            out[a..=b].iter_mut().for_each(|x| *x = true);
        }
        a += step;
    }
    out
}

/// Means over index ranges by prefix sums; non-finite values (NaN: not measured there) are
/// skipped, and a range with fewer than half of its values measured has no mean.
struct PrefixMean {
    sum: Vec<f64>,
    count: Vec<usize>,
}

impl PrefixMean {
    fn new(values: impl Iterator<Item = f64>) -> PrefixMean {
        let (mut sum, mut count) = (vec![0.0], vec![0usize]);
        for x in values {
            let ok = x.is_finite();
            sum.push(sum[sum.len() - 1] + if ok { x } else { 0.0 });
            count.push(count[count.len() - 1] + usize::from(ok));
        }
        PrefixMean { sum, count }
    }

    /// Mean over `[s, e)`.
    fn mean(&self, (s, e): (usize, usize)) -> Option<f64> {
        let c = self.count[e] - self.count[s];
        (c > 0 && 2 * c >= e - s).then(|| (self.sum[e] - self.sum[s]) / c as f64)
    }
}

fn spans_of(flags: &[bool], t: &[f64], block: usize) -> Vec<Span> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < flags.len() {
        if flags[k] {
            let s = k;
            while k < flags.len() && flags[k] {
                k += 1;
            }
            out.push(Span {
                start: s * block,
                end: k * block,
                t_start: t[s],
                t_end: t[k - 1],
            });
        } else {
            k += 1;
        }
    }
    out
}

fn now_ms() -> f64 {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use std::time::{SystemTime, UNIX_EPOCH};
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs_f64() * 1e3)
            .unwrap_or(0.0)
    }
    #[cfg(target_arch = "wasm32")]
    {
        js_sys::Date::now()
    }
}

/// The whole calibration: detection, adjustment, GLRT rounds, covariance, navigation.
pub fn run(
    rec: &Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<CalibrationResult> {
    let t_start = now_ms();
    rec.validate()?;
    let adjusted = adjust(rec, opts, progress)?;
    let mut corrected = rec.clone();
    crate::calibration::correct_in_place(&mut corrected, &adjusted.calibration)?;
    finish(adjusted, corrected, opts, progress, t_start)
}

/// [`run`] on a recording it may consume: the corrected signals overwrite the raw ones, so
/// the input, the corrected copy and the navigation are never all in memory at once (the
/// wasm API, whose input is already a copy).
pub fn run_owned(
    mut rec: Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<CalibrationResult> {
    let t_start = now_ms();
    rec.validate()?;
    let adjusted = adjust(&rec, opts, progress)?;
    crate::calibration::correct_in_place(&mut rec, &adjusted.calibration)?;
    finish(adjusted, rec, opts, progress, t_start)
}

/// What the adjustment hands to the navigation.
struct Adjusted {
    calibration: Calibration,
    /// Per input sample: the solver weight of its block, 0 where disturbed.
    mag_weight: Vec<f64>,
    /// Per input sample: its field is left out by design (`MAG_STUCK`, `MAG_SPIKES`); empty
    /// without a magnetometer in use.
    mag_left_out: Vec<bool>,
    rests: Vec<Span>,
    disturbed_spans: Vec<Span>,
    use_mag: bool,
    /// The robust weights rejected the magnetometer (`MAG_REJECTED`): it gives no heading.
    mag_rejected: bool,
    /// Complete but for `time_ms`.
    summary: Summary,
    final_cost: f64,
    /// Loop closures the motion contradicts (index in `loop_closures`, None for
    /// `returns_to_start`): the navigation does not apply them.
    rejected_closures: Vec<Option<usize>>,
}

/// Navigation with the corrected signals, and the result.
fn finish(
    adjusted: Adjusted,
    mut corrected: Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
    t_start: f64,
) -> Result<CalibrationResult> {
    let Adjusted {
        calibration,
        mag_weight,
        mag_left_out,
        rests,
        disturbed_spans,
        use_mag,
        mag_rejected,
        mut summary,
        final_cost,
        rejected_closures,
    } = adjusted;
    // A magnetometer the robust weights rejected (`MAG_REJECTED`) gives no heading: its field
    // is not the one the gyro turns (4-sample spikes on a walk: 166° off as `absolute`).
    // (The flag, not the warning list: that also holds the input's own warnings.)
    let navigation = crate::navigate::navigate(
        &corrected,
        &rests,
        mag_weight,
        opts,
        use_mag && !mag_rejected,
        &rejected_closures,
        &mag_left_out,
    )?;
    if let (Some(r), Heading::Local) = (&navigation.heading_reference, navigation.heading) {
        let why = match &opts.earth_field {
            Some(e) => format!(
                "no undisturbed rest period sees the declared earth field ({:.1} µT, inclination {:.1}°, within {:.0} % and {:.1}°)",
                e.magnitude_ut,
                e.inclination_deg,
                100.0 * e.magnitude_tolerance,
                e.inclination_tolerance_deg
            ),
            None => {
                let (lo, hi) = crate::navigate::EARTH_FIELD_RANGE_UT;
                format!("its magnitude is outside any earth field's ({lo:.0}–{hi:.0} µT)")
            }
        };
        // An accelerometer that reads −g at rest (some exports) turns the field's inclination
        // upside down, and rotations cannot show it: the declared field can.
        let flipped = match &opts.earth_field {
            Some(e)
                if (r.inclination_deg + e.inclination_deg).abs() <= e.inclination_tolerance_deg
                    && e.inclination_deg.abs() > e.inclination_tolerance_deg =>
            {
                ". Its inclination is the declared one with the sign reversed: the accelerometer's sign may be inverted (it reads −g at rest, as some exports do); negate its three columns and calibrate again".to_string()
            }
            _ => String::new(),
        };
        summary.warnings.push(Warning {
            code: WarningCode::FieldNotEarth,
            message: format!(
                "the heading is measured against the field at t = {:.1}–{:.1} s ({:.1} µT, inclination {:.1}°), which is not the earth's: {why}{flipped}. The heading is consistent over the recording, but its zero is that field's direction, not magnetic north",
                r.t_start, r.t_end, r.magnitude_ut, r.inclination_deg
            ),
            sample: corrected.t.iter().position(|&t| t >= r.t_start),
        });
    }
    // `MAG_MAGNITUDE` ("milligauss?") is the raw field's: a strong hard iron raises it as
    // much, and once calibrated the field says which it was (R8: a 200 µT hard iron, well
    // calibrated, kept the milligauss hint).
    if let (Some(m), true) = (corrected.mag.as_deref(), use_mag) {
        let med = crate::recording::median(m.iter().map(|v| v.length()).collect());
        let (lo, hi) = crate::navigate::EARTH_FIELD_RANGE_UT;
        if (lo..=hi).contains(&med) {
            for w in summary
                .warnings
                .iter_mut()
                .filter(|w| w.code == WarningCode::MagMagnitude)
            {
                w.message.push_str(&format!(
                    ". After calibration the field is {med:.1} µT, an earth field's: it was the sensor's hard iron, not the unit"
                ));
            }
        }
    }
    let mut calibration = calibration;
    calibration.warnings = summary
        .warnings
        .iter()
        .filter(|w| crate::calibration::TRUST_WARNINGS.contains(&w.code))
        .cloned()
        .collect();
    calibration.source = Some(crate::calibration::CalibrationSource {
        samples: corrected.len(),
        duration_s: corrected
            .t
            .last()
            .zip(corrected.t.first())
            .map_or(0.0, |(b, a)| b - a),
        rate_hz: 1.0 / corrected.median_dt(),
        rest_periods: rests.len(),
        magnetometer: use_mag,
    });
    // a magnetometer the adjustment did not estimate is not calibrated in `corrected` either
    crate::calibration::push_mag_not_calibrated(&mut corrected, &calibration);
    summary.time_ms = now_ms() - t_start;
    progress(Progress {
        stage: Stage::Done,
        iteration: summary.iterations,
        cost: final_cost,
        fraction: 1.0,
    });
    Ok(CalibrationResult {
        calibration,
        summary,
        corrected,
        navigation,
        rest_periods: rests,
        disturbed_spans,
    })
}

/// Rests whose gravity directions lie within this angle (deg) of each other count as one pose
/// (the `ONE_POSE` advice).
pub const ONE_POSE_SPREAD_DEG: f64 = 30.0;

/// The largest angle (deg) between the mean specific-force directions of two rest periods (0
/// for one rest), when all of them lie within [`ONE_POSE_SPREAD_DEG`] of each other; `None`
/// without a rest, or as soon as two rests are further apart (so many rests stay cheap).
pub fn rests_in_one_pose(rec: &Recording, rests: &[Span]) -> Option<f64> {
    let dirs: Vec<DVec3> = rests
        .iter()
        .filter(|r| r.end > r.start && r.end <= rec.acc.len())
        .map(|r| rec.acc[r.start..r.end].iter().copied().sum::<DVec3>())
        .filter(|v| v.length() > 0.0)
        .map(|v| v.normalize())
        .collect();
    if dirs.is_empty() {
        return None;
    }
    let mut widest = 0.0f64;
    for (i, a) in dirs.iter().enumerate() {
        for b in &dirs[i + 1..] {
            widest = widest.max(a.angle_between(*b).to_degrees());
            if widest >= ONE_POSE_SPREAD_DEG {
                return None;
            }
        }
    }
    Some(widest)
}

/// The inertial parameters' covariance with the reported σ (`sigma`, X order) on its diagonal:
/// the correlations of `cov` between free parameters, none for the others (held at their prior,
/// whose σ they report). A σ clamped to the prior's keeps its correlations, scaled down.
fn inertial_covariance(
    cov: &Mat42,
    sigma: &[f64],
    free: &[bool; N_PARAMS],
) -> crate::drift::InertialCovariance {
    let mut p = crate::drift::InertialCovariance::zeros();
    let valid = |i: usize| free[i] && cov[(i, i)].is_finite() && cov[(i, i)] > 0.0;
    for i in 0..INERTIAL {
        p[(i, i)] = sigma[i] * sigma[i];
        if !valid(i) {
            continue;
        }
        for j in 0..i {
            if valid(j) {
                let c = (cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt()).clamp(-1.0, 1.0);
                let v = if c.is_finite() {
                    c * sigma[i] * sigma[j]
                } else {
                    0.0
                };
                p[(i, j)] = v;
                p[(j, i)] = v;
            }
        }
    }
    p
}

/// The `ONE_POSE` advice. Not an error, but the one thing a user can change to calibrate
/// better: rests in one pose show the accelerometer along one direction only, and across it
/// the motion must tell a bias from a tilt of the gyro against the accelerometer, which turns
/// about the vertical cannot (both give the same residual in every factor). So the message
/// gives the bias σ across gravity that the data left, what that is worth after 10 s, and the
/// accelerometer and gyro parameters that stayed near their priors.
fn one_pose_warning(
    rec: &Recording,
    rests: &[Span],
    spread_deg: f64,
    cov: &SMatrix<f64, N_PARAMS, N_PARAMS>,
    calibration: &Calibration,
) -> Warning {
    let up = rests
        .iter()
        .filter(|r| r.end > r.start && r.end <= rec.acc.len())
        .map(|r| rec.acc[r.start..r.end].iter().copied().sum::<DVec3>())
        .sum::<DVec3>()
        .normalize_or_zero();
    // b_a's covariance across gravity: trace(P) − uᵀ P u is the sum over the two directions.
    let p = |i: usize, j: usize| cov[(idx::B_A + i, idx::B_A + j)];
    let u = [up.x, up.y, up.z];
    let along: f64 = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| u[i] * p(i, j) * u[j])
        .sum();
    let across = (((0..3).map(|i| p(i, i)).sum::<f64>() - along) / 2.0)
        .max(0.0)
        .sqrt();
    let near_prior: Vec<&str> = calibration.parameters[..idx::D_M]
        .iter()
        .filter(|r| r.estimated && !r.observable)
        .map(|r| r.name.as_str())
        .collect();
    let left = if near_prior.is_empty() {
        String::new()
    } else {
        format!(
            "; near their priors (σ over 90 % of the prior): {}",
            near_prior.join(", ")
        )
    };
    // (a bias held at its prior has no posterior σ: the covariance's row is a placeholder there)
    let bias_estimated = calibration.parameters[idx::B_A..idx::B_A + 3]
        .iter()
        .all(|p| p.estimated);
    let known = if bias_estimated {
        format!(
            ": here the bias across gravity is known to ±{across:.3} m/s² (1σ), about {:.1} m of position after 10 s (½σt²)",
            0.5 * across * 100.0
        )
    } else {
        String::new()
    };
    Warning {
        code: WarningCode::OnePose,
        message: format!(
            "the {} rest period(s) are all in one pose (gravity within {spread_deg:.1}° in the sensor frame), so they show the accelerometer along one axis only; across it, the motion must tell the accelerometer's bias from a tilt of the gyro against it, which turns about the vertical alone cannot{known}{left}. For a better calibration, also rest the device for a few seconds on two or three other faces",
            rests.len(),
        ),
        sample: None,
    }
}

/// Upper-tail probability of the prior-conflict test: a block's estimate this unlikely under its
/// prior is not a consumer IMU's error.
pub const PRIOR_CONFLICT_P: f64 = 1e-6;

/// The `PRIOR_CONFLICT` warning: the data do not fit the model (axes swapped or mislabelled, a
/// wrong unit, sensors not in one rigid device) and the adjustment bent the parameters to
/// absorb it. The test, per block: Σ ((x − x₀)/σ₀)² over its estimated parameters against the
/// χ² quantile at [`PRIOR_CONFLICT_P`] (the prior's own distribution; the posterior mean is
/// closer to the prior than a draw from it, so the test is conservative). `None` when every
/// block passes.
fn prior_conflict_warning(
    model: &SensorModel,
    prior: &ParamVector,
    prior_sigma: &ParamVector,
    free: &[bool; N_PARAMS],
) -> Option<Warning> {
    let names = crate::params::param_names();
    // (how far beyond its limit, the block's name, what to say of it)
    let mut failed: Vec<(f64, &str, String)> = Vec::new();
    for b in BLOCKS.iter() {
        let z: Vec<(f64, usize)> = (b.offset..b.offset + b.len)
            .filter(|&i| free[i] && prior_sigma[i] > 0.0)
            .map(|i| ((model.x[i] - prior[i]) / prior_sigma[i], i))
            .collect();
        if z.is_empty() {
            continue;
        }
        let chi2: f64 = z.iter().map(|(z, _)| z * z).sum();
        let limit = chi2_quantile(z.len() as f64, PRIOR_CONFLICT_P);
        if chi2 > limit {
            let (zw, iw) = z
                .iter()
                .copied()
                .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
                .unwrap_or((0.0, b.offset));
            failed.push((
                chi2 / limit,
                b.name,
                format!(
                    "{} ({}; worst {} at {:.1} prior σ)",
                    b.name,
                    b.meaning.split(',').next().unwrap_or(b.meaning),
                    names[iw],
                    zw.abs()
                ),
            ));
        }
    }
    if failed.is_empty() {
        return None;
    }
    failed.sort_by(|a, b| b.0.total_cmp(&a.0));
    // (R8: a genuinely large gyro bias, or an accelerometer bias drifting in the warmth, was
    // only told to check its axes and units)
    let widen: Vec<String> = failed
        .iter()
        .map(|(_, b, _)| format!("options.prior_sigma.{b}"))
        .collect();
    let listed: Vec<String> = failed.into_iter().map(|(_, _, s)| s).collect();
    Some(Warning {
        code: WarningCode::PriorConflict,
        message: format!(
            "the data do not fit the sensor model: the estimate of {} is far beyond a consumer IMU's errors (prior test, p < {PRIOR_CONFLICT_P:.0e}). Check the axes (swapped, or with a wrong sign), the units (deg/s vs rad/s, g, µT) and that the three sensors are in one rigid device; a bias that drifts during the recording (a sensor warming up) also does this. Until then the calibration and the trajectory are not to be trusted. If the sensor's errors really are that large, widen {} to match",
            listed.join("; "),
            widen.join(", ")
        ),
        sample: None,
    })
}

/// The χ² test of the magnetometer's consistency with the inertial sensors: the gyro bias and
/// g-sensitivity found with it (`full`, covariance `cov`) and without it (`inertial`, `cov_i`)
/// — the blocks a field that turns with the motion bends most, since at rests in one pose the
/// two trade. The covariances are added as if the estimates were independent, which makes the
/// test conservative. Returns (χ², degrees of freedom), `None` when none of them is free.
fn gyro_consistency_chi2(
    full: &SensorModel,
    cov: &Mat42,
    inertial: &SensorModel,
    cov_i: &Mat42,
    free: &[bool; N_PARAMS],
) -> Option<(f64, usize)> {
    let blocks: Vec<usize> = (idx::B_G..idx::B_G + 3)
        .chain(idx::G_G..idx::G_G + 9)
        .filter(|&i| free[i])
        .collect();
    let k = blocks.len();
    if k == 0 {
        return None;
    }
    let mut s_mat = nalgebra::DMatrix::<f64>::zeros(k, k);
    let mut d = nalgebra::DVector::<f64>::zeros(k);
    for (a, &i) in blocks.iter().enumerate() {
        d[a] = full.x[i] - inertial.x[i];
        for (b, &j) in blocks.iter().enumerate() {
            s_mat[(a, b)] = cov[(i, j)] + cov_i[(i, j)];
        }
    }
    let chi2 = s_mat
        .cholesky()
        .map(|c| d.dot(&c.solve(&d)))
        .unwrap_or(f64::INFINITY);
    Some((chi2, k))
}

/// The inertial-only solution is the reference of the magnetometer's consistency test, so it
/// must be the minimum of its own objective. Over minutes between two rests its window factors
/// are far from linear, and its solve can stop in a local minimum that the full solution beats
/// on the inertial factors alone: 5-min phone checks (seeds 4, 9, 13) failed the test against
/// such a minimum and fell back on it, 80–95° off (now 4 and 13 pass, and 9 fails against a
/// sound reference, 1.8°). When the full solution's
/// inertial parameters fit the inertial factors better, the inertial solve is run again from
/// them; its result replaces the reference if it is lower still. `None`: the reference stands.
fn inertial_from_full(
    prob: &mut Problem,
    full: &Solve,
    inertial: &Solve,
    disturbed: &[bool],
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<Option<(Solve, Mat42)>> {
    // the full solution's inertial blocks, the magnetometer's as the inertial solve held them
    // (they do not enter its factors; this keeps the prior's share of the two costs equal)
    let mut start = full.model;
    start.x[idx::D_M..].copy_from_slice(&inertial.model.x[idx::D_M..]);
    let reference = inertial.last.cost;
    let lower = |cost: f64| cost < reference - opts.cost_tolerance * reference;
    prob.use_mag_factors = false;
    let found = (|| {
        let at_full = prob.pass(&start, false, true, disturbed, false, None)?.cost;
        if !lower(at_full) {
            return Ok(None);
        }
        let (sol, subset) = lm_on_subset(
            prob,
            0..idx::D_M,
            start,
            opts.max_iterations,
            true,
            disturbed,
            opts,
            progress,
            (0.85, 0.85),
        )?;
        if !lower(sol.last.cost) {
            return Ok(None);
        }
        let cov = covariance(&sol.last.h, &subset)?;
        Ok(Some((sol, cov)))
    })();
    prob.use_mag_factors = true;
    found
}

/// Detection, adjustment, GLRT rounds and covariance: everything but the navigation.
fn adjust(
    rec: &Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<Adjusted> {
    opts.validate()?;
    if rec.len() < 20 {
        return Err(Error::new(
            ErrorCode::TooFewSamples,
            format!("calibration needs at least 20 samples, got {}", rec.len()),
        ));
    }
    report(
        progress,
        Progress {
            stage: Stage::Detect,
            iteration: 0,
            cost: 0.0,
            fraction: 0.0,
        },
    )?;
    let mut warnings: Vec<Warning> = rec.warnings.clone();
    let g = opts.gravity;
    let rests_in = detect_rest(rec, &opts.rest, g);
    // the magnetometer's spikes (`MAG_SPIKES`), for the noise estimate and the mask below
    let spikes = rec
        .mag
        .as_deref()
        .map(|m| crate::recording::mag_spikes(&rec.t, &rec.gyr, m))
        .unwrap_or_default();
    let noise_in = estimate_noise_without_spikes(rec, &rests_in, &opts.noise, &spikes);
    if rests_in.is_empty() {
        warnings.push(Warning {
            code: WarningCode::NoRest,
            message: "no rest period found: accelerometer and gyro bias rest on the magnetometer and the prior only; keep the device still for a second at the start and end".into(),
            sample: None,
        });
    }
    // Given after the adjustment: what it says depends on what the motion determined.
    let one_pose = rests_in_one_pose(rec, &rests_in);
    // Block averaging to about solver_rate_hz (DESIGN §6: the models are affine in y).
    let rate = 1.0 / rec.median_dt();
    if rate < 25.0 {
        // Strapdown over 1/rate-long intervals cannot follow hand or walking motion (1–5 Hz).
        warnings.push(Warning {
            code: WarningCode::LowRate,
            message: format!(
                "the recording is sampled at {rate:.1} Hz; below about 25 Hz the integration of walking or hand motion is inaccurate and the calibration weakly determined — record at 50–200 Hz"
            ),
            sample: None,
        });
    }
    let block = if opts.solver_rate_hz > 0.0 {
        ((rate / opts.solver_rate_hz).round() as usize).max(1)
    } else {
        1
    };
    let mut use_mag = opts.use_magnetometer
        && rec
            .mag
            .as_ref()
            .is_some_and(|m| m.iter().any(|v| *v != m[0]));
    // A magnetometer whose axes do not turn with the gyro's is left out before it bends the
    // other blocks (the `MAG_AXES` check).
    if let Some(v) = use_mag
        .then(|| crate::mag_axes::check_mag_axes(rec, &rests_in))
        .flatten()
    {
        warnings.push(mag_axes_warning(&v));
        use_mag = false;
    }
    let mag_ref = rec
        .mag
        .as_ref()
        .map(|m| median(m.iter().map(|x| x.length()).collect()))
        .unwrap_or(0.0);
    let data = SolverData::new(
        rec,
        block,
        if mag_ref > 0.0 { mag_ref } else { 1.0 },
        use_mag,
    );
    let n = data.len();
    if n < 10 {
        return Err(Error::new(
            ErrorCode::TooFewSamples,
            format!(
                "the recording is too short to calibrate: {:.2} s, {n} samples at the solver's {:.0} Hz{}; it needs at least 10, and a calibration worth having a rest, motion and a rest, tens of seconds",
                rec.duration(),
                1.0 / (rec.median_dt() * block as f64),
                if block > 1 {
                    format!(" (it averages blocks of {block} input samples)")
                } else {
                    String::new()
                }
            ),
        ));
    }
    let sb = (block as f64).sqrt();
    let (sigma_a, sigma_w) = (noise_in.acc / sb, noise_in.gyr / sb);
    let sigma_m0 = noise_in.mag / sb / mag_ref.max(1e-9);

    // Rest periods at the solver rate (shrunk to whole blocks inside the input span).
    let rests: Vec<Span> = rests_in
        .iter()
        .filter_map(|r| {
            let s = r.start.div_ceil(block);
            let e = (r.end / block).min(n);
            (e > s + 1).then(|| Span {
                start: s,
                end: e,
                t_start: data.t[s],
                t_end: data.t[e - 1],
            })
        })
        .collect();
    let mut in_rest = vec![NOT_AT_REST; n];
    for (i, r) in rests.iter().enumerate() {
        in_rest[r.start..r.end]
            .iter_mut()
            .for_each(|x| *x = i as u32);
    }
    let mut windows = Vec::new();
    let mut cupt_times = Vec::new();
    let gaps = Gaps::new(&rec.t, block);
    let across_gap = |from: usize, to: usize| gaps.crosses(from, to);
    let mut skipped_across_gaps = 0usize;
    for i in 0..rests.len().saturating_sub(1) {
        let (from, to) = (rests[i].end - 1, rests[i + 1].start);
        if across_gap(from, to) {
            skipped_across_gaps += 1;
            continue;
        }
        windows.push(Window {
            kind: FactorKind::Levelling,
            rest_a: i,
            rest_b: i + 1,
            from,
            to,
            sigma_place: 0.0,
        });
        windows.push(Window {
            kind: FactorKind::Zupt,
            rest_a: i,
            rest_b: i + 1,
            from,
            to,
            sigma_place: 0.0,
        });
        if use_mag {
            windows.push(Window {
                kind: FactorKind::RestMag,
                rest_a: i,
                rest_b: i + 1,
                from,
                to,
                sigma_place: 0.0,
            });
        }
    }
    if gaps.any() {
        // what the gaps mean for this calibration, added to the recording's own GAP warning
        let what = format!(
            " Nothing is known of the motion in a gap: no constraint crosses one ({skipped_across_gaps} between rest periods left out), and the navigation joins the trajectory across it, so the positions after a gap carry its unknown displacement"
        );
        match warnings.iter_mut().find(|w| w.code == WarningCode::Gap) {
            Some(w) => w.message.push_str(&what),
            None => warnings.push(Warning {
                code: WarningCode::Gap,
                message: format!("gap(s) in the time base.{what}"),
                sample: None,
            }),
        }
    }
    let index_at = |t: f64| data.t.partition_point(|&x| x < t).min(n - 1);
    // (t_a, t_b, σ, which: the index in `opts.loop_closures`, None for `returns_to_start`)
    let mut closures: Vec<(f64, f64, f64, Option<usize>)> = Vec::new();
    for (i, lc) in opts.loop_closures.iter().enumerate() {
        if lc.within(&rec.t) {
            closures.push((
                lc.t_a,
                lc.t_b,
                lc.sigma_m.unwrap_or(opts.cupt_sigma_m),
                Some(i),
            ));
        } else {
            warnings.push(Warning {
                code: WarningCode::LoopClosureSkipped,
                message: format!(
                    "loop closure from t = {:.3} s to {:.3} s: the recording runs from {:.3} s to {:.3} s; skipped",
                    lc.t_a,
                    lc.t_b,
                    rec.t.first().copied().unwrap_or(f64::NAN),
                    rec.t.last().copied().unwrap_or(f64::NAN)
                ),
                sample: None,
            });
        }
    }
    if opts.returns_to_start {
        if rests.len() >= 2 {
            closures.push((
                rests[0].t_end,
                rests[rests.len() - 1].t_start,
                opts.cupt_sigma_m,
                None,
            ));
        } else {
            warnings.push(Warning {
                code: WarningCode::LoopClosureSkipped,
                message:
                    "returns_to_start needs a rest period at the start and at the end; none found"
                        .into(),
                sample: None,
            });
        }
    }
    for (ta, tb, sigma, which) in closures {
        let ka = index_at(ta);
        match rest_of(in_rest[ka]).or_else(|| rests.iter().position(|r| (r.t_end - ta).abs() < 0.5)) {
            Some(ra) => {
                let from = rests[ra].end - 1;
                let to = index_at(tb);
                if to > from + 1 && across_gap(from, to) {
                    warnings.push(Warning {
                        code: WarningCode::LoopClosureSkipped,
                        message: format!("loop closure from t = {ta:.3} s to {tb:.3} s: there is a gap in the time stamps between them, and the motion during it is unknown; left out of the adjustment (the trajectory is still closed there)"),
                        sample: Some(ka * block),
                    });
                } else if to > from + 1 {
                    windows.push(Window { kind: FactorKind::Cupt, rest_a: ra, rest_b: ra, from, to, sigma_place: sigma });
                    cupt_times.push((ta, tb, which));
                }
            }
            None => warnings.push(Warning {
                code: WarningCode::LoopClosureSkipped,
                message: format!("loop closure from t = {ta:.3} s: that time is not in a rest period, so the velocity there is unknown; left out of the adjustment (the trajectory is still closed there)"),
                sample: Some(ka * block),
            }),
        }
    }
    let mut snaps: Vec<usize> = windows.iter().flat_map(|w| [w.from, w.to]).collect();
    snaps.sort_unstable();
    snaps.dedup();
    let dt_s = data.dt(0);
    // In solver intervals; a span shorter than one is one (the documented rounding). A span the
    // recording cannot hold is an error: dropped, it left no span at all when it was the only
    // one (and `sigma_m[0]` panicked), or was left out silently.
    let mut spans: Vec<usize> = Vec::new();
    if use_mag {
        for (i, &s) in opts.mag_spans_s.iter().enumerate() {
            let k = ((s / dt_s).round() as usize).max(1);
            if k >= n {
                return Err(Error::new(
                    ErrorCode::InvalidOptions,
                    format!(
                        "option `mag_spans_s[{i}]` = {s} s is not shorter than the recording ({:.3} s{}): a relative magnetic update compares the field across that span; give shorter spans (default [0.01, 0.1]), or set use_magnetometer: false",
                        data.t[n - 1] - data.t[0],
                        if block > 1 {
                            format!(", {n} samples at the solver's {:.0} Hz", 1.0 / dt_s)
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
            spans.push(k);
        }
    }
    spans.sort_unstable();
    spans.dedup();

    // Prior and free parameters.
    let mut prior = ParamVector::zeros();
    if let Some(p) = &opts.prior {
        let mut x = p.model.x;
        // the prior's hard iron is in µT; the solver works on the normalised field
        for v in x[idx::O_M..idx::O_M + 3].iter_mut() {
            *v /= mag_ref.max(1e-9);
        }
        prior = ParamVector::from_column_slice(&x);
    }
    let mut prior_sigma = ParamVector::zeros();
    let mut free = [false; N_PARAMS];
    for b in BLOCKS.iter() {
        let (Some(mut s), Some(est)) = (
            opts.prior_sigma.of_block(b.name),
            opts.estimate.of_block(b.name),
        ) else {
            return Err(Error::new(
                ErrorCode::Internal,
                format!("no prior for block {}", b.name),
            ));
        };
        if b.name == "o_m" {
            s /= mag_ref.max(1e-9);
        }
        let is_mag = b.offset >= idx::D_M;
        let est = est && (!is_mag || use_mag);
        for i in b.offset..b.offset + b.len {
            prior_sigma[i] = s;
            free[i] = est;
        }
    }
    let mut prob = Problem {
        data: &data,
        passes: std::cell::Cell::new((0, 0)),
        rests: rests.clone(),
        in_rest,
        windows,
        cupt_times,
        gaps,
        snaps,
        spans: spans.clone(),
        sigma_a,
        sigma_w,
        sigma_m: vec![sigma_m0; spans.len()],
        gravity: g,
        robust: opts.robust,
        huber: Loss::Huber(opts.huber_k),
        tukey: Loss::Tukey(opts.tukey_c),
        prior,
        prior_sigma,
        free,
        use_windows: true,
        instability: (opts.instability.acc_bias, opts.instability.gyr_bias),
        use_mag_factors: true,
        longest_span_only: false,
        keep_converging: false,
        rest_mag_tolerance: opts.rest_mag_tolerance,
    };

    // Stages (a redescending loss needs a good start, DESIGN §6):
    //  1. rest factors only: biases and what the rest poses reveal;
    //  2. the magnetometer blocks alone, with the gyro held at stage 1 (Huber: the warm-up
    //     before Tukey, `huber_warmup_iterations`), so that a disturbed field cannot bend the
    //     gyro calibration to fit itself;
    //  3. everything, with the window factors (Huber) and the magnetometer under Tukey, after a
    //     variance-component estimate of its noise.
    // A stuck magnetometer's stretches (`MAG_STUCK`) and its spikes (`MAG_SPIKES`) take no
    // part, as if disturbed: `left_out` per solver sample, `mag_left_out` per input sample
    // (for the navigation).
    let mut mag_left_out: Vec<bool> = Vec::new();
    let left_out: Vec<bool> = {
        let mut v = vec![false; n];
        if use_mag {
            if let Some(m) = rec.mag.as_deref() {
                let runs: Vec<(usize, usize)> = crate::recording::stuck_runs(m, &rec.t)
                    .into_iter()
                    .chain(spikes.iter().map(|&k| (k, k + 1)))
                    .collect();
                mag_left_out = vec![false; rec.len()];
                for &(a, b) in &runs {
                    mag_left_out[a..b].iter_mut().for_each(|x| *x = true);
                }
                // every solver sample whose field takes in one of samples a..b: block j's is
                // the mean over samples jB ± B/2 (`mag_at_block_starts`)
                let h = block / 2;
                for (a, b) in runs {
                    let ja = a.saturating_sub(h).div_ceil(block);
                    let jb = ((b - 1 + h) / block).min(n.saturating_sub(1));
                    v.iter_mut().take(jb + 1).skip(ja).for_each(|x| *x = true);
                }
            }
        }
        v
    };
    let mut disturbed = left_out.clone();
    let start = SensorModel::from_vector(&prior);
    let initial_cost = prob
        .pass(&start, false, false, &disturbed, false, None)?
        .cost;
    prob.use_windows = false;
    prob.use_mag_factors = false;
    let stage1 = lm_iterations(
        &mut prob,
        start,
        opts.max_iterations.min(10),
        false,
        &disturbed,
        opts,
        progress,
        Stage::Solve,
        (0.05, 0.15),
    )?;
    // The gyro bias of real sensors wanders between rests (BROAD: ~0.02 °/s over a minute),
    // which a constant-bias model cannot follow: measure it and widen the window factors.
    if let Some((change, chi2, dof)) = stage1.last.gyro_bias_change(sigma_w, prob.instability.1) {
        let assumed = prob.instability.1;
        // The widening follows the point estimate; the warning (a trust warning, saved with the
        // calibration) only a change the noise cannot explain: with two rests the estimate
        // alone exceeded the assumed instability in 9 of 30 simulations whose bias is constant
        // (R8).
        let significant = chi2 > chi2_quantile(dof, BIAS_WANDER_P);
        if change > assumed {
            prob.instability.1 = change;
        }
        if change > assumed && significant {
            warnings.push(Warning {
                code: WarningCode::GyroBiasWander,
                message: format!(
                    "the gyro bias changes by about {:.4} °/s between rest periods, more than the {:.4} °/s assumed (options.instability.gyr_bias): the constraints between rests (levelling, zero velocity{}) were widened to match. Usual for consumer gyros warming up; a constant-bias calibration cannot follow it",
                    change.to_degrees(),
                    assumed.to_degrees(),
                    if opts.loop_closures.is_empty() && !opts.returns_to_start {
                        ""
                    } else {
                        ", loop closures"
                    }
                ),
                sample: None,
            });
        }
    }
    // So does the accelerometer's (warming up: a few mg over minutes), seen along gravity
    // (`Pass::acc_bias_change`); the same widening and warning, for the factors that integrate
    // the specific force.
    if let Some((change, chi2, dof)) = stage1.last.acc_bias_change(sigma_a, prob.instability.0) {
        let assumed = prob.instability.0;
        if change > assumed {
            prob.instability.0 = change;
        }
        if change > assumed && chi2 > chi2_quantile(dof, BIAS_WANDER_P) {
            warnings.push(Warning {
                code: WarningCode::AccBiasWander,
                message: format!(
                    "the accelerometer bias changes by about {change:.4} m/s² between rest periods (along gravity), more than the {assumed:.4} m/s² assumed (options.instability.acc_bias): the zero-velocity constraints between rests{} and the gravity at each rest were widened to match. Usual for consumer accelerometers warming up; a constant-bias calibration cannot follow it, and positions between the rests are less certain",
                    if opts.loop_closures.is_empty() && !opts.returns_to_start {
                        ""
                    } else {
                        " and the loop closures"
                    }
                ),
                sample: None,
            });
        }
    }
    let mut total_iter = stage1.iterations;
    let mut model = stage1.model;
    if use_mag {
        prob.use_mag_factors = true;
        // With the gyro held, a relative update's information on the magnetometer blocks grows
        // with the square of the angle turned over its span: the 0.01-s span holds about 1 % of
        // what the 0.1-s one does, at half the pass's cost. This stage fits on the longest span
        // only; the full adjustment uses every span.
        prob.longest_span_only = true;
        let stage2 = lm_on_subset(
            &mut prob,
            idx::D_M..N_PARAMS,
            model,
            opts.max_iterations.min(opts.huber_warmup_iterations),
            false,
            &disturbed,
            opts,
            progress,
            (0.15, 0.3),
        );
        prob.longest_span_only = false;
        let (stage2, _) = stage2?;
        // the noise scale of every span, at the stage's solution (a cost-only pass, which also
        // keeps the rotation and field for the GLRT round below: they depend on the model only)
        let at_stage2 = prob.pass(&stage2.model, false, false, &disturbed, opts.robust, None)?;
        for (si, s) in at_stage2.mag_scale.iter().enumerate() {
            prob.sigma_m[si] *= s.clamp(0.3, 30.0);
        }
        total_iter += stage2.iterations;
        model = stage2.model;
        // A first GLRT round with the gyro as the rests alone calibrate it: a field that turns
        // as the sensor moves through it (a magnet nearby) looks like rotation, and once the
        // gyro is free it would be explained as gyro error instead of being detected.
        if opts.robust {
            disturbed = glrt(&prob, &at_stage2, opts, &left_out)
                .iter()
                .zip(&left_out)
                .map(|(a, b)| *a || *b)
                .collect();
        }
    }
    prob.use_windows = true;
    // The inertial-only solution (rests and windows, magnetometer blocks held): the reference
    // against which the magnetometer's say on the gyro is checked after the full adjustment.
    let inertial = if use_mag && opts.robust {
        prob.use_mag_factors = false;
        let (sol_i, subset) = lm_on_subset(
            &mut prob,
            0..idx::D_M,
            model,
            opts.max_iterations,
            true,
            &disturbed,
            opts,
            progress,
            (0.3, 0.4),
        )?;
        total_iter += sol_i.iterations;
        let cov_i = covariance(&sol_i.last.h, &subset)?;
        prob.use_mag_factors = true;
        Some((sol_i, cov_i))
    } else {
        None
    };
    // The last pass of each solve below serves the GLRT round after it (when one follows).
    prob.keep_converging = use_mag && opts.robust && opts.glrt.max_rounds > 0;
    let mut sol = lm_iterations(
        &mut prob,
        model,
        opts.max_iterations,
        true,
        &disturbed,
        opts,
        progress,
        Stage::Solve,
        // from where the stages before it ended (the magnetometer's and the inertial-only one
        // run only with a magnetometer)
        (
            if inertial.is_some() {
                0.4
            } else if use_mag {
                0.3
            } else {
                0.15
            },
            0.7,
        ),
    )?;
    total_iter += sol.iterations;
    let mut rounds = 0;
    if use_mag && opts.robust {
        while rounds < opts.glrt.max_rounds {
            // The rotation and field at the solution: kept by its last pass when that was the
            // trial predicted to converge (as nearly always), else from a cost pass.
            let cost_pass;
            let full = if sol.last.mag.len() == prob.data.len() {
                &sol.last
            } else {
                cost_pass = prob.pass(&sol.model, false, true, &disturbed, true, None)?;
                &cost_pass
            };
            let new = glrt(&prob, full, opts, &left_out);
            // They are the GLRT's only: not held through the next solve (64 B a sample).
            sol.last.drop_per_sample();
            let merged: Vec<bool> = new.iter().zip(&disturbed).map(|(a, b)| *a || *b).collect();
            let newly = merged
                .iter()
                .zip(&disturbed)
                .filter(|(a, b)| a != b)
                .count();
            // Another re-adjustment for a handful of samples changes nothing that matters; the
            // threshold is relative so that the number of rounds does not grow with the length.
            if (newly as f64) < 1e-3 * n as f64 {
                disturbed = merged;
                break;
            }
            rounds += 1;
            disturbed = merged;
            // no GLRT round reads the last re-solve's
            prob.keep_converging = rounds < opts.glrt.max_rounds;
            report(
                progress,
                Progress {
                    stage: Stage::Glrt,
                    iteration: rounds,
                    cost: sol.last.cost,
                    fraction: 0.7 + 0.05 * rounds as f64,
                },
            )?;
            sol = lm_iterations(
                &mut prob,
                sol.model,
                opts.max_iterations,
                true,
                &disturbed,
                opts,
                progress,
                Stage::Solve,
                (0.75, 0.85),
            )?;
            total_iter += sol.iterations;
        }
    }
    prob.keep_converging = false;
    sol.last.drop_per_sample();
    // the GLRT's share is done: whether or not it found spans to re-adjust for, or ran at all
    // (6-DoF, or not robust)
    report(
        progress,
        Progress {
            stage: Stage::Glrt,
            iteration: rounds,
            cost: sol.last.cost,
            fraction: 0.85,
        },
    )?;

    // Covariance from the undamped normal equations at the solution.
    let mut cov = covariance(&sol.last.h, &free)?;
    // The share of the magnetometer's updates the robust weights rejected at the full solution
    // (`MAG_REJECTED`): decided here, before any fallback re-weights them at another model.
    let mut rejected = if use_mag {
        mag_rejected_share(&sol.last, &left_out)
    } else {
        None
    };
    // Consistency of the magnetometer with the inertial sensors: the χ² test of the two
    // estimates of the gyro bias and g-sensitivity (`gyro_consistency_chi2`).
    let mut inertial_kept = false;
    if let Some((mut sol_i, mut cov_i)) = inertial {
        let threshold = |k: usize| chi2_quantile(k as f64, opts.glrt.p_value);
        let mut test = gyro_consistency_chi2(&sol.model, &cov, &sol_i.model, &cov_i, &free);
        // A magnetometer whose updates were nearly all rejected says nothing the test can
        // weigh: the few it kept are those that happened to fit the gyro the solver found.
        // Long phone check seed 5 (84 % of its samples disturbed, beside the desk's magnets)
        // kept 14 % and fitted G_g to them, 7σ off, with a stated drift of ±3.4° and an error of
        // 102°; from the inertial sensors alone the drift is ±75°, and says so.
        let fails = rejected.is_some() || test.is_some_and(|(chi2, k)| chi2 > threshold(k));
        if fails {
            if let Some((better, cov_b)) =
                inertial_from_full(&mut prob, &sol, &sol_i, &disturbed, opts, progress)?
            {
                total_iter += better.iterations;
                sol_i = better;
                cov_i = cov_b;
                test = gyro_consistency_chi2(&sol.model, &cov, &sol_i.model, &cov_i, &free);
            }
        }
        let inconsistent = test
            .filter(|&(chi2, k)| chi2 > threshold(k))
            .map(|(chi2, k)| (chi2, threshold(k)));
        if let (Some((chi2, thr)), None) = (inconsistent, rejected) {
            warnings.push(Warning {
                code: WarningCode::MagInconsistent,
                message: format!(
                    "the magnetometer's field disagrees with the gyro and accelerometer: it is disturbed in a way the robust weights did not catch (a magnet or steel close by). So the gyro and accelerometer were calibrated from the inertial sensors alone, and the magnetometer was not calibrated: it keeps its prior values (uncalibrated, unless options.prior gave a calibration). The heading still uses the field where it looked homogeneous; to keep it out entirely, switch the magnetometer off (use_magnetometer: false). For a calibrated magnetometer, record away from the disturbance. (Test: χ² = {chi2:.0} > {thr:.0} between the gyro bias and g-sensitivity found with and without the magnetometer)"
                ),
                sample: None,
            });
        }
        if inconsistent.is_some() || rejected.is_some() {
            inertial_kept = true;
            // Keep the inertial solution. The magnetometer keeps its prior too: its own
            // calibration comes from the relative updates through this gyro, in the field
            // that just failed the test; fitted anyway it absorbs the gyro's misalignment
            // and the disturbance as a rotation of the field (BROAD 31: 3°, which the
            // absolute heading then carries).
            let mut m = sol_i.model;
            m.x[idx::D_M..].copy_from_slice(&prob.prior.as_slice()[idx::D_M..]);
            // reported as not estimated
            for f in free[idx::D_M..].iter_mut() {
                *f = false;
            }
            // the final weights and counts at that model (its covariance is the fits')
            let last = prob.pass(&m, false, true, &disturbed, false, None)?;
            cov = cov_i;
            for i in idx::D_M..N_PARAMS {
                for j in 0..N_PARAMS {
                    cov[(i, j)] = 0.0;
                    cov[(j, i)] = 0.0;
                }
            }
            sol = Solve {
                model: m,
                iterations: sol.iterations,
                termination: sol_i.termination,
                last,
            };
            // The model delivered is the inertial one: its weights decide the heading too
            // (a magnetometer the robust weights reject there gives none).
            if rejected.is_none() && use_mag {
                rejected = mag_rejected_share(&sol.last, &left_out);
            }
        }
    }
    let final_pass = &sol.last;
    let mut model = sol.model;
    let mut sigma = [0.0; N_PARAMS];
    let mut psig = [0.0; N_PARAMS];
    for i in 0..N_PARAMS {
        // A variance that is not positive, or above the prior's, is rounding in nearly
        // singular normal equations: the data did not determine the parameter, so it keeps
        // its prior σ (and is not observable), rather than a σ of 0 (R8).
        let v = cov[(i, i)];
        sigma[i] = if free[i] && v.is_finite() && v > 0.0 {
            v.sqrt().min(prior_sigma[i])
        } else {
            prior_sigma[i]
        };
        psig[i] = prior_sigma[i];
    }
    for i in idx::O_M..idx::O_M + 3 {
        model.x[i] *= mag_ref;
        sigma[i] *= mag_ref;
        psig[i] *= mag_ref;
    }
    let noise = NoiseLevels {
        acc: noise_in.acc,
        gyr: noise_in.gyr,
        mag: match prob.sigma_m.first() {
            Some(s) if use_mag => s * sb * mag_ref,
            _ => noise_in.mag,
        },
        estimated: noise_in.estimated,
    };
    let calibration = Calibration::new(
        model,
        sigma,
        psig,
        free,
        g,
        if use_mag { mag_ref } else { 0.0 },
        noise,
    );
    let drift = crate::drift::orientation_drift(
        rec,
        &rests_in,
        &calibration.model,
        &inertial_covariance(&cov, &calibration.sigma, &free),
    );
    if let Some(d) = drift.filter(|d| d.sigma_deg > crate::drift::WARN_DEG) {
        warnings.push(Warning {
            code: WarningCode::OrientationDrift,
            message: format!(
                "the calibration leaves the gyro poorly determined: over the motion from t = {:.1} s to {:.1} s, its remaining uncertainty lets the orientation drift by ±{:.0}° (1σ; the parameters' covariance carried through this recording's motion, before levelling at rests and the magnetic heading correct it). The orientation there may be that far off. For a better determined gyro, rest the device more often and in other poses",
                d.t_start, d.t_at, d.sigma_deg
            ),
            sample: None,
        });
    }
    if let Some(spread) = one_pose {
        warnings.push(one_pose_warning(rec, &rests_in, spread, &cov, &calibration));
    }
    if let Some(w) = prior_conflict_warning(&sol.model, &prob.prior, &prior_sigma, &free) {
        warnings.push(w);
    }
    if let Some(share) = rejected {
        warnings.push(mag_rejected_warning(share, inertial_kept));
    }
    // A loop closure the motion contradicts (the places are metres apart, not the declared
    // σ): the robust weight kept it from bending the calibration, but the navigation closed
    // the trajectory onto it anyway, 21 m out, without a word (R8). It is named, and the
    // navigation leaves it out.
    let mut rejected_closures = Vec::new();
    for (&(ta, tb, which), &u) in prob.cupt_times.iter().zip(&sol.last.cupt_u) {
        if u > CUPT_REJECT_U {
            rejected_closures.push(which);
            warnings.push(Warning {
                code: WarningCode::LoopClosureRejected,
                message: format!(
                    "the loop closure from t = {ta:.3} s to {tb:.3} s disagrees with the motion ({u:.0} σ): the sensor does not seem to have been at the same place then. {} and the trajectory is not closed there; check the times",
                    if opts.robust {
                        "It was down-weighted in the adjustment"
                    } else {
                        "It kept its full weight in the adjustment (robust: false), which it may have bent,"
                    }
                ),
                sample: rec.t.iter().position(|&t| t >= tb),
            });
        }
    }
    report(
        progress,
        Progress {
            stage: Stage::Navigate,
            iteration: total_iter,
            cost: final_pass.cost,
            fraction: 0.9,
        },
    )?;
    // Per input sample magnetic weight: the solver weight of its block, 0 where disturbed.
    let mut mag_weight = vec![0.0; rec.len()];
    if use_mag {
        for (k, w) in mag_weight.iter_mut().enumerate() {
            let j = (k / block).min(n - 1);
            *w = if disturbed[j] {
                0.0
            } else {
                final_pass.mag_weight[j]
            };
        }
    }
    let disturbed_spans = spans_of(&disturbed, &data.t, block);
    let mut factor_counts = BTreeMap::new();
    let mut downweighted = BTreeMap::new();
    for (k, (c, dw)) in &final_pass.counts {
        factor_counts.insert(k.name().to_string(), *c);
        downweighted.insert(
            k.name().to_string(),
            if *c > 0 { *dw as f64 / *c as f64 } else { 0.0 },
        );
    }
    let summary = Summary {
        iterations: total_iter,
        passes: prob.passes.get().0,
        gradient_only_passes: prob.passes.get().1,
        initial_cost,
        final_cost: final_pass.cost,
        termination: sol.termination,
        time_ms: f64::NAN, // set when the navigation is done
        samples: rec.len(),
        solver_samples: n,
        factor_counts,
        downweighted_fraction: downweighted,
        rest_periods: rests_in.len(),
        disturbed_spans: disturbed_spans.len(),
        glrt_rounds: rounds,
        orientation_drift_deg: drift.map(|d| d.sigma_deg),
        warnings,
    };
    Ok(Adjusted {
        calibration,
        mag_weight,
        mag_left_out,
        rests: rests_in,
        disturbed_spans,
        use_mag,
        mag_rejected: rejected.is_some(),
        summary,
        final_cost: final_pass.cost,
        rejected_closures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_field_is_retimed_to_the_samples_that_show_each_reading() {
        let v = |x: f64| DVec3::new(x, 0.0, 0.0);
        // read at 0, 3 and 4, held in between: 1, 1, 1, 4, 2
        let m = [v(1.0), v(1.0), v(1.0), v(4.0), v(2.0)];
        let r = held_field_retimed(&m).expect("held");
        let xs: Vec<f64> = r.iter().map(|p| p.x).collect();
        assert_eq!(xs, [1.0, 2.0, 3.0, 4.0, 2.0]);
        // a field at the inertial rate is left alone
        let fresh: Vec<DVec3> = (0..50).map(|k| v(k as f64)).collect();
        assert!(held_field_retimed(&fresh).is_none());
    }

    #[test]
    fn block_field_means_are_centred_on_the_first_sample_of_each_block() {
        let m: Vec<DVec3> = (0..12).map(|k| DVec3::splat(k as f64)).collect();
        // odd block: samples kB − 1 ..= kB + 1; the first block cut at 0
        let b3 = mag_at_block_starts(&m, 3, 4);
        let xs: Vec<f64> = b3.iter().map(|p| p.x).collect();
        assert_eq!(xs, [0.5, 3.0, 6.0, 9.0]);
        // even block: kB ± 1 with half weights at the ends (a linear field reads kB)
        let b2 = mag_at_block_starts(&m, 2, 6);
        let xs: Vec<f64> = b2.iter().map(|p| p.x).collect();
        assert_eq!(&xs[1..], [2.0, 4.0, 6.0, 8.0, 10.0]);
    }

    /// A 60-ms gap at 285.7 Hz is a gap (more than ten intervals and 50 ms), but on blocks of
    /// three samples it is shorter than ten block intervals: found on the block averages it
    /// passed unseen, and the constraints crossed it.
    #[test]
    fn gaps_are_found_on_the_recordings_own_samples() {
        let dt = 1.0 / 285.714;
        let mut t: Vec<f64> = (0..600).map(|k| k as f64 * dt).collect();
        // the gap between samples 301 and 302 (inside block 100, which holds 300, 301, 302)
        t.iter_mut().skip(302).for_each(|x| *x += 0.06);
        let block_t: Vec<f64> = t
            .chunks_exact(3)
            .map(|c| c.iter().sum::<f64>() / 3.0)
            .collect();
        let old = Gaps::new(&block_t, 1);
        assert!(!old.any(), "on block averages the gap is not seen");
        let g = Gaps::new(&t, 3);
        assert!(g.any());
        assert!(g.crosses(99, 101) && g.crosses(100, 101) && g.crosses(99, 100));
        assert!(
            g.crosses(100, 100),
            "block 100 averages both sides of the gap"
        );
        assert!(!g.crosses(0, 99) && !g.crosses(101, 199));
        // one sample per block: the gap lies between samples 301 and 302
        let g1 = Gaps::new(&t, 1);
        assert!(g1.crosses(301, 302) && !g1.crosses(0, 301) && !g1.crosses(302, 599));
    }

    #[test]
    fn chi2_quantile_is_close() {
        // χ²₃ 0.999 quantile = 16.266, 0.95 quantile = 7.815
        assert!(
            (chi2_3_quantile(0.001) - 16.266).abs() < 0.3,
            "{}",
            chi2_3_quantile(0.001)
        );
        assert!(
            (chi2_3_quantile(0.05) - 7.815).abs() < 0.1,
            "{}",
            chi2_3_quantile(0.05)
        );
    }
}
