//! The 42 systematic-error parameters of a 9-DoF IMU (DESIGN §3, Chow 2017 eqs. 1–3).
//!
//! Forward models (true → measured):
//!
//! ```text
//! y_a = S_a N_a a + b_a
//! y_ω = S_ω N_ω R_ω ω + b_ω + G_ω a
//! y_m = D_m m + o_m
//! ```
//!
//! Inverse models (measured → corrected), which is what the solver differentiates:
//!
//! ```text
//! a = (S_a N_a)⁻¹ (y_a − b_a)
//! ω = (S_ω N_ω R_ω)⁻¹ (y_ω − b_ω − G_ω a)
//! m = D_m⁻¹ (y_m − o_m)
//! ```
//!
//! `X = 0` is the identity model. The magnetometer blocks act on the field *normalised* by a
//! reference magnitude (the solver uses the median raw magnitude), so `o_m` is dimensionless
//! inside the solver; [`Calibration`](crate::Calibration) reports it in µT.

use glam::{DMat3, DVec3};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Number of calibration parameters.
pub const N_PARAMS: usize = 42;

/// A 3×42 Jacobian of a corrected 3-vector with respect to X.
pub type Jac3 = SMatrix<f64, 3, N_PARAMS>;
/// A parameter vector.
pub type ParamVector = SVector<f64, N_PARAMS>;

/// Offsets of the parameter blocks in X.
pub mod idx {
    /// Accelerometer bias `b_a` (3, m/s²).
    pub const B_A: usize = 0;
    /// Accelerometer scale-factor errors `s_a` (3, dimensionless).
    pub const S_A: usize = 3;
    /// Accelerometer non-orthogonalities `n_a` (3, rad).
    pub const N_A: usize = 6;
    /// Gyroscope bias `b_g` (3, rad/s).
    pub const B_G: usize = 9;
    /// Gyroscope scale-factor errors `s_g` (3, dimensionless).
    pub const S_G: usize = 12;
    /// Gyroscope non-orthogonalities `n_g` (3, rad).
    pub const N_G: usize = 15;
    /// Gyroscope g-sensitivity `G_g` (9, row-major, rad/s per m/s²).
    pub const G_G: usize = 18;
    /// Gyro-to-accelerometer misalignment `r_g` (3, rotation vector, rad).
    pub const R_G: usize = 27;
    /// Magnetometer soft iron `D_m − I` (9, row-major, dimensionless).
    pub const D_M: usize = 30;
    /// Magnetometer hard iron `o_m` (3; µT in a [`Calibration`](crate::Calibration)).
    pub const O_M: usize = 39;
}

/// The corrected accelerometer and gyro depend on the first `INERTIAL` parameters only (the
/// magnetometer blocks come after them), and the corrected field on the rest: Jacobians of
/// rotations and velocities have zero magnetometer columns, those of the field zero inertial
/// ones. The hot loops use this to skip the zeros.
pub const INERTIAL: usize = idx::D_M;
/// The accelerometer's parameters (b_a, s_a, n_a) come first; the corrected specific force
/// depends on them alone.
pub const ACC_PARAMS: usize = idx::B_G;
/// Number of magnetometer parameters (`D_m`, `o_m`), the columns after [`INERTIAL`].
pub const MAG_PARAMS: usize = N_PARAMS - INERTIAL;
/// The inertial columns of a 3-row Jacobian (rotation, velocity, ω, f).
pub type JacInertial = SMatrix<f64, 3, INERTIAL>;
/// The inertial columns of a 3-row Jacobian stored row by row, `rows[r][c] = ∂y_r/∂X_c`: the
/// form the running preintegration keeps its Jacobians in, so that a step updates three
/// contiguous rows (which vectorise) instead of thirty 3-vectors.
pub type InertialRows = [[f64; INERTIAL]; 3];

/// A 3×42 Jacobian stored row by row, `rows[r][c] = ∂y_r/∂X_c`: the form in which the
/// solver accumulates a factor's normal equations (over contiguous rows).
pub type JacRows = [[f64; N_PARAMS]; 3];

/// The first `N` columns of a 3×42 Jacobian as rows: all of them (`JacRows`), or the inertial
/// ones (`InertialRows`, the magnetometer columns dropped).
pub fn jac3_rows<const N: usize>(j: &Jac3) -> [[f64; N]; 3] {
    const { assert!(N <= N_PARAMS) };
    let mut rows = [[0.0; N]; 3];
    for (r, row) in rows.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = j[(r, c)];
        }
    }
    rows
}

/// A 3×42 Jacobian (magnetometer columns zero) from its inertial rows.
pub fn rows_to_jac3(rows: &InertialRows) -> Jac3 {
    let mut j = Jac3::zeros();
    for (r, row) in rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            j[(r, c)] = *v;
        }
    }
    j
}

/// Column `c` of a column-major 3-row matrix stored as a slice.
#[inline(always)]
pub fn col3(s: &[f64], c: usize) -> DVec3 {
    DVec3::new(s[3 * c], s[3 * c + 1], s[3 * c + 2])
}

/// Set column `c` of a column-major 3-row matrix stored as a slice.
#[inline(always)]
pub fn put3(s: &mut [f64], c: usize, v: DVec3) {
    s[3 * c] = v.x;
    s[3 * c + 1] = v.y;
    s[3 * c + 2] = v.z;
}

/// Description of one parameter block.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BlockInfo {
    /// Short name used in JSON (`b_a`, `s_a`, …).
    pub name: &'static str,
    /// Offset in X.
    pub offset: usize,
    /// Number of parameters.
    pub len: usize,
    /// Unit of the block in reports (SI; the magnetometer hard iron in µT).
    pub unit: &'static str,
    /// What the block means.
    pub meaning: &'static str,
}

/// The ten parameter blocks in X order.
pub const BLOCKS: [BlockInfo; 10] = [
    BlockInfo {
        name: "b_a",
        offset: idx::B_A,
        len: 3,
        unit: "m/s^2",
        meaning: "accelerometer bias",
    },
    BlockInfo {
        name: "s_a",
        offset: idx::S_A,
        len: 3,
        unit: "1",
        meaning: "accelerometer scale-factor error, S_a = diag(1 + s_a)",
    },
    BlockInfo {
        name: "n_a",
        offset: idx::N_A,
        len: 3,
        unit: "rad",
        meaning: "accelerometer non-orthogonality, N_a = [[1,0,0],[n1,1,0],[n2,n3,1]]",
    },
    BlockInfo {
        name: "b_g",
        offset: idx::B_G,
        len: 3,
        unit: "rad/s",
        meaning: "gyroscope bias",
    },
    BlockInfo {
        name: "s_g",
        offset: idx::S_G,
        len: 3,
        unit: "1",
        meaning: "gyroscope scale-factor error, S_g = diag(1 + s_g)",
    },
    BlockInfo {
        name: "n_g",
        offset: idx::N_G,
        len: 3,
        unit: "rad",
        meaning: "gyroscope non-orthogonality (lower triangular, as N_a)",
    },
    BlockInfo {
        name: "G_g",
        offset: idx::G_G,
        len: 9,
        unit: "rad/s per m/s^2",
        meaning: "gyroscope g-sensitivity, full 3x3, row-major",
    },
    BlockInfo {
        name: "r_g",
        offset: idx::R_G,
        len: 3,
        unit: "rad",
        meaning: "gyro-to-accelerometer misalignment, R_g = Exp([r_g]x)",
    },
    BlockInfo {
        name: "D_m",
        offset: idx::D_M,
        len: 9,
        unit: "1",
        meaning: "magnetometer soft iron, D_m = I + d, row-major",
    },
    BlockInfo {
        name: "o_m",
        offset: idx::O_M,
        len: 3,
        unit: "uT",
        meaning: "magnetometer hard iron",
    },
];

/// Names of the 42 parameters, e.g. `b_a.x`, `G_g.xy`, `D_m.zz`.
pub fn param_names() -> Vec<String> {
    const AX: [&str; 3] = ["x", "y", "z"];
    const NON_ORTHO: [&str; 3] = ["yx", "zx", "zy"];
    let mut out = Vec::with_capacity(N_PARAMS);
    for b in BLOCKS.iter() {
        for i in 0..b.len {
            let suffix = match (b.len, b.name) {
                (9, _) => format!("{}{}", AX[i / 3], AX[i % 3]),
                (3, "n_a") | (3, "n_g") => NON_ORTHO[i].to_string(),
                _ => AX[i].to_string(),
            };
            out.push(format!("{}.{}", b.name, suffix));
        }
    }
    out
}

/// The block a parameter index belongs to.
pub fn block_of(index: usize) -> &'static BlockInfo {
    BLOCKS
        .iter()
        .find(|b| index >= b.offset && index < b.offset + b.len)
        .expect("parameter index < 42")
}

/// A way to read a sensor's three axes: entry `i` is the input axis (0, 1, 2) and the sign
/// that make axis `i` (`fixed_i = sign_i · input_{axis_i}`).
pub(crate) type AxisReading = [(usize, f64); 3];

/// The 48 signed permutations of three axes: the identity first, then the other signs of that
/// order, then each other order with its 8 signs (sign of entry `i` negative when bit `i` of
/// the sign index is set). The importer's gyro check and the magnetometer's (`MAG_AXES`) try
/// them.
pub(crate) fn signed_permutations() -> Vec<AxisReading> {
    const ORDERS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let sign = |signs: u8, i: u8| if signs & (1 << i) != 0 { -1.0 } else { 1.0 };
    ORDERS
        .iter()
        .flat_map(|p| {
            (0..8u8).map(move |g| [(p[0], sign(g, 0)), (p[1], sign(g, 1)), (p[2], sign(g, 2))])
        })
        .collect()
}

/// Skew-symmetric matrix `[v]×`.
pub fn skew(v: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, v.z, -v.y),
        DVec3::new(-v.z, 0.0, v.x),
        DVec3::new(v.y, -v.x, 0.0),
    )
}

/// SO(3) exponential map (Rodrigues).
pub fn exp_so3(phi: DVec3) -> DMat3 {
    let th2 = phi.length_squared();
    let k = skew(phi);
    let (a, b, _, _) = so3_coefficients(th2);
    DMat3::IDENTITY + k * a + (k * k) * b
}

/// Below this squared angle (rad², θ < 0.05 rad) the SO(3) coefficients come from their Taylor
/// series, exact to the last bit there (the next term is < 2e-16), with no sine, cosine or
/// cancellation: at 100 Hz every step of a walk is far below it, and a libm sine is a large
/// share of a strapdown step (more so in wasm, where it is software).
const SO3_SERIES_TH2: f64 = 2.5e-3;

/// `(sin θ/θ, (1 − cos θ)/θ², (1 − cos θ)/θ², (θ − sin θ)/θ³)` for `θ² = th2`: the coefficients
/// of `Exp` (`I + a K + b K²`) and of `J_r` (`I − c K + d K²`).
#[inline]
fn so3_coefficients(th2: f64) -> (f64, f64, f64, f64) {
    if th2 < SO3_SERIES_TH2 {
        let a = 1.0 - th2 / 6.0 * (1.0 - th2 / 20.0 * (1.0 - th2 / 42.0));
        let b = 0.5 - th2 / 24.0 * (1.0 - th2 / 30.0 * (1.0 - th2 / 56.0));
        let d = 1.0 / 6.0 - th2 / 120.0 * (1.0 - th2 / 42.0 * (1.0 - th2 / 72.0));
        (a, b, b, d)
    } else {
        let th = th2.sqrt();
        let (s, co) = th.sin_cos();
        let b = (1.0 - co) / th2;
        (s / th, b, b, (th - s) / (th2 * th))
    }
}

/// Right Jacobian of SO(3): `Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ)`.
pub fn right_jacobian_so3(phi: DVec3) -> DMat3 {
    let th2 = phi.length_squared();
    let k = skew(phi);
    let (_, _, c, d) = so3_coefficients(th2);
    DMat3::IDENTITY - k * c + (k * k) * d
}

/// `Exp(φ)` and `J_r(φ)` together, sharing one set of coefficients (the strapdown needs both
/// at every sample).
pub fn exp_and_right_jacobian_so3(phi: DVec3) -> (DMat3, DMat3) {
    let th2 = phi.length_squared();
    let k = skew(phi);
    let k2 = k * k;
    let (a, b, c, d) = so3_coefficients(th2);
    (
        DMat3::IDENTITY + k * a + k2 * b,
        DMat3::IDENTITY - k * c + k2 * d,
    )
}

/// Convert a glam matrix into nalgebra's.
pub fn to_na3(m: DMat3) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_column_slice(&m.to_cols_array())
}

/// Convert a glam vector into nalgebra's.
pub fn to_na(v: DVec3) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(v.x, v.y, v.z)
}

/// The 42 calibration parameters (DESIGN §3), in X order. All zero = identity model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorModel {
    /// X, in the order of [`BLOCKS`]. The hard iron `o_m` here is in the same unit as the
    /// magnetometer samples the model is applied to.
    #[serde(with = "serde_x")]
    pub x: [f64; N_PARAMS],
}

mod serde_x {
    use super::N_PARAMS;
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(x: &[f64; N_PARAMS], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(x.iter())
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; N_PARAMS], D::Error> {
        let v: Vec<f64> = Vec::deserialize(d)?;
        v.try_into()
            .map_err(|v: Vec<f64>| serde::de::Error::invalid_length(v.len(), &"42 numbers"))
    }
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel { x: [0.0; N_PARAMS] }
    }
}

fn v3(x: &[f64], o: usize) -> DVec3 {
    DVec3::new(x[o], x[o + 1], x[o + 2])
}

fn lower_tri(n: DVec3) -> DMat3 {
    // rows: [1,0,0],[n1,1,0],[n2,n3,1] (glam is column-major)
    DMat3::from_cols(
        DVec3::new(1.0, n.x, n.y),
        DVec3::new(0.0, 1.0, n.z),
        DVec3::new(0.0, 0.0, 1.0),
    )
}

fn full3(x: &[f64], o: usize) -> DMat3 {
    // row-major storage in X
    DMat3::from_cols(
        DVec3::new(x[o], x[o + 3], x[o + 6]),
        DVec3::new(x[o + 1], x[o + 4], x[o + 7]),
        DVec3::new(x[o + 2], x[o + 5], x[o + 8]),
    )
}

/// Matrices derived from X once, so that correcting a sample is a few mat-vec products.
#[derive(Debug, Clone, Copy)]
pub struct ModelMatrices {
    /// Accelerometer bias (m/s²).
    pub b_a: DVec3,
    /// Accelerometer scale-factor errors (`S_a = diag(1 + s_a)`).
    pub s_a: DVec3,
    /// Accelerometer non-orthogonality `N_a` (unit lower triangular).
    pub n_a: DMat3,
    /// `S_a N_a`
    pub m_a: DMat3,
    /// `(S_a N_a)⁻¹`
    pub m_a_inv: DMat3,
    /// Gyroscope bias (rad/s).
    pub b_g: DVec3,
    /// Gyroscope scale-factor errors (`S_g = diag(1 + s_g)`).
    pub s_g: DVec3,
    /// Gyroscope non-orthogonality `N_g` (unit lower triangular).
    pub n_g: DMat3,
    /// Gyro-to-accelerometer misalignment `R_g = Exp([r_g]×)` (a rotation matrix).
    pub r_g: DMat3,
    /// Its rotation vector `r_g` (rad).
    pub r_g_vec: DVec3,
    /// `J_r(r_g)`, the right Jacobian of `Exp` at `r_g` (for `∂ω/∂r_g`).
    pub jr_g: DMat3,
    /// Gyroscope g-sensitivity `G_g` (rad/s per m/s²).
    pub g_g: DMat3,
    /// `S_g N_g R_g`
    pub m_g: DMat3,
    /// `(S_g N_g R_g)⁻¹`
    pub m_g_inv: DMat3,
    /// `∂ω/∂a = −M_g⁻¹ G_g`.
    pub dw_da: DMat3,
    /// Magnetometer soft iron `D_m = I + d`.
    pub d_m: DMat3,
    /// `D_m⁻¹`
    pub d_m_inv: DMat3,
    /// Magnetometer hard iron, in the unit of the samples the model is applied to (µT for a
    /// [`Calibration`](crate::Calibration)'s model).
    pub o_m: DVec3,
}

impl SensorModel {
    /// The model of a parameter vector (X order).
    pub fn from_vector(x: &ParamVector) -> Self {
        let mut out = SensorModel::default();
        out.x.copy_from_slice(x.as_slice());
        out
    }
    /// The parameters as an nalgebra vector (X order).
    pub fn to_vector(&self) -> ParamVector {
        ParamVector::from_column_slice(&self.x)
    }
    /// Accelerometer bias (m/s²).
    pub fn b_a(&self) -> DVec3 {
        v3(&self.x, idx::B_A)
    }
    /// Gyroscope bias (rad/s).
    pub fn b_g(&self) -> DVec3 {
        v3(&self.x, idx::B_G)
    }
    /// Magnetometer hard iron (in the unit of the magnetometer samples; µT in a calibration).
    pub fn o_m(&self) -> DVec3 {
        v3(&self.x, idx::O_M)
    }

    /// Precompute the model matrices. Returns `None` when a model matrix is singular
    /// (scale factors of −100 %, soft iron that collapses an axis).
    pub fn matrices(&self) -> Option<ModelMatrices> {
        let x = &self.x;
        let s_a = v3(x, idx::S_A);
        let n_a = lower_tri(v3(x, idx::N_A));
        let m_a = DMat3::from_diagonal(DVec3::ONE + s_a) * n_a;
        let s_g = v3(x, idx::S_G);
        let n_g = lower_tri(v3(x, idx::N_G));
        let r_g_vec = v3(x, idx::R_G);
        let r_g = exp_so3(r_g_vec);
        let m_g = DMat3::from_diagonal(DVec3::ONE + s_g) * n_g * r_g;
        let d_m = DMat3::IDENTITY + full3(x, idx::D_M);
        let ok = |m: &DMat3| m.determinant().abs() > 1e-6 && m.is_finite();
        if !ok(&m_a) || !ok(&m_g) || !ok(&d_m) {
            return None;
        }
        let (g_g, m_g_inv) = (full3(x, idx::G_G), m_g.inverse());
        Some(ModelMatrices {
            b_a: v3(x, idx::B_A),
            s_a,
            n_a,
            m_a,
            m_a_inv: m_a.inverse(),
            b_g: v3(x, idx::B_G),
            s_g,
            n_g,
            r_g,
            r_g_vec,
            jr_g: right_jacobian_so3(r_g_vec),
            g_g,
            m_g,
            m_g_inv,
            dw_da: -(m_g_inv * g_g),
            d_m,
            d_m_inv: d_m.inverse(),
            o_m: v3(x, idx::O_M),
        })
    }
}

impl ModelMatrices {
    /// Forward accelerometer model: true specific force → measurement (noise-free; m/s²).
    pub fn forward_acc(&self, a: DVec3) -> DVec3 {
        DMat3::from_diagonal(DVec3::ONE + self.s_a) * self.n_a * a + self.b_a
    }
    /// Forward gyroscope model: true angular rate (rad/s) and true specific force (m/s²) →
    /// measurement (rad/s).
    pub fn forward_gyr(&self, w: DVec3, a: DVec3) -> DVec3 {
        self.m_g * w + self.b_g + self.g_g * a
    }
    /// Forward magnetometer model: true field → measurement (the unit of `o_m`, µT for a
    /// calibration's model).
    pub fn forward_mag(&self, m: DVec3) -> DVec3 {
        self.d_m * m + self.o_m
    }
    /// Inverse accelerometer model: measurement → corrected specific force (m/s²).
    pub fn correct_acc(&self, y: DVec3) -> DVec3 {
        self.m_a_inv * (y - self.b_a)
    }
    /// Inverse gyroscope model: measurement → corrected angular rate (rad/s); `a` is the
    /// corrected accelerometer of the same sample (m/s²).
    pub fn correct_gyr(&self, y: DVec3, a: DVec3) -> DVec3 {
        self.m_g_inv * (y - self.b_g - self.g_g * a)
    }
    /// Inverse magnetometer model: measurement → corrected field (same unit).
    pub fn correct_mag(&self, y: DVec3) -> DVec3 {
        self.d_m_inv * (y - self.o_m)
    }

    /// Corrected accelerometer and its Jacobian w.r.t. X (non-zero in columns 0..9).
    ///
    /// Only those columns are written: the others must be zero on entry (a buffer used for
    /// this Jacobian alone; the solver's hot loop reuses one per pass instead of zeroing 1 KB
    /// per sample). The same holds for [`Self::correct_mag_jac`]; [`Self::correct_gyr_jac`]
    /// writes every inertial column.
    pub fn correct_acc_jac(&self, y: DVec3, jac: &mut Jac3) -> DVec3 {
        let a = self.correct_acc(y);
        debug_assert!(jac.as_slice()[3 * idx::B_G..].iter().all(|&v| v == 0.0));
        let js = jac.as_mut_slice();
        // ∂a/∂b_a = −M⁻¹
        for c in 0..3 {
            put3(js, idx::B_A + c, -self.m_a_inv.col(c));
        }
        // ∂a/∂θ = −M⁻¹ (∂M/∂θ) a, M = diag(1+s) N
        let na = self.n_a * a; // N a
        let sc = DVec3::ONE + self.s_a;
        for i in 0..3 {
            // ∂M/∂s_i a = e_i (N a)_i
            put3(js, idx::S_A + i, self.m_a_inv.col(i) * -na[i]);
        }
        // n1 at (1,0), n2 at (2,0), n3 at (2,1): ∂M/∂n a = diag(1+s) E_rc a
        for (k, (r, c)) in [(1usize, 0usize), (2, 0), (2, 1)].into_iter().enumerate() {
            put3(js, idx::N_A + k, self.m_a_inv.col(r) * -(sc[r] * a[c]));
        }
        a
    }

    /// Corrected gyroscope and its Jacobian w.r.t. X, given the corrected accelerometer of the
    /// same sample and its Jacobian. ω depends on the inertial columns only: the Jacobian comes
    /// as their rows, the form the preintegration propagates ([`InertialRows`]).
    pub fn correct_gyr_jac(
        &self,
        y: DVec3,
        a: DVec3,
        jac_a: &Jac3,
        jac: &mut InertialRows,
    ) -> DVec3 {
        let w = self.correct_gyr(y, a);
        let put = |jac: &mut InertialRows, c: usize, v: DVec3| {
            jac[0][c] = v.x;
            jac[1][c] = v.y;
            jac[2][c] = v.z;
        };
        // through a: −M⁻¹ G ∂a/∂X (columns 0..9)
        let ja = jac_a.as_slice();
        for c in 0..idx::B_G {
            put(jac, c, self.dw_da * col3(ja, c));
        }
        for c in 0..3 {
            put(jac, idx::B_G + c, -self.m_g_inv.col(c));
        }
        // M = diag(1+s) N R ; ∂M/∂s_i ω = e_i (N R ω)_i
        let rw = self.r_g * w;
        let nrw = self.n_g * rw;
        let sc = DVec3::ONE + self.s_g;
        for i in 0..3 {
            put(jac, idx::S_G + i, self.m_g_inv.col(i) * -nrw[i]);
        }
        for (k, (r, c)) in [(1usize, 0usize), (2, 0), (2, 1)].into_iter().enumerate() {
            put(jac, idx::N_G + k, self.m_g_inv.col(r) * -(sc[r] * rw[c]));
        }
        // G (row-major): ∂(G a)/∂G_ij = e_i a_j
        for i in 0..3 {
            for j in 0..3 {
                put(jac, idx::G_G + 3 * i + j, self.m_g_inv.col(i) * -a[j]);
            }
        }
        // R = Exp([r]×), R(r+δ) ≈ R Exp(J_r δ) ⇒ ∂ω/∂r = [ω]× J_r(r)
        let jr = skew(w) * self.jr_g;
        for c in 0..3 {
            put(jac, idx::R_G + c, jr.col(c));
        }
        w
    }

    /// `∂(S_a N_a v)/∂X` for a fixed vector v (columns of s_a and n_a; the rest zero). Used to
    /// express accelerometer residuals back in raw units (`M_a r`).
    pub fn acc_gain_derivative(&self, v: DVec3, jac: &mut Jac3) {
        jac.fill(0.0);
        let nv = self.n_a * v;
        let sc = DVec3::ONE + self.s_a;
        for i in 0..3 {
            jac[(i, idx::S_A + i)] = nv[i];
        }
        for (k, (r, c)) in [(1usize, 0usize), (2, 0), (2, 1)].iter().enumerate() {
            jac[(*r, idx::N_A + k)] = sc[*r] * v[*c];
        }
    }

    /// Corrected magnetometer and its Jacobian w.r.t. X (columns 30..42; the others must be
    /// zero on entry, see [`Self::correct_acc_jac`]).
    pub fn correct_mag_jac(&self, y: DVec3, jac: &mut Jac3) -> DVec3 {
        let m = self.correct_mag(y);
        debug_assert!(jac.as_slice()[..3 * idx::D_M].iter().all(|&v| v == 0.0));
        let js = jac.as_mut_slice();
        for i in 0..3 {
            for j in 0..3 {
                put3(js, idx::D_M + 3 * i + j, self.d_m_inv.col(i) * -m[j]);
            }
        }
        for c in 0..3 {
            put3(js, idx::O_M + c, -self.d_m_inv.col(c));
        }
        m
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn so3_series_agrees_with_the_closed_forms() {
        for th in [1e-3, 1e-2, 0.03, 0.0499, 0.05] {
            let th2 = th * th;
            let (a, b, c, d) = so3_coefficients(th2);
            let (s, co) = f64::sin_cos(th);
            assert!((a - s / th).abs() < 1e-15, "a at {th}");
            assert_eq!(b, c);
            // the closed forms of b and d cancel badly at small angles (1 − cos θ, θ − sin θ):
            // compare where they do not
            if th > 0.02 {
                assert!((b - (1.0 - co) / th2).abs() < 1e-12, "b at {th}");
                assert!((d - (th - s) / (th2 * th)).abs() < 1e-10, "d at {th}");
            }
        }
        // continuous across the switch
        let below = so3_coefficients(SO3_SERIES_TH2 * (1.0 - 1e-12));
        let above = so3_coefficients(SO3_SERIES_TH2 * (1.0 + 1e-12));
        assert!((below.0 - above.0).abs() < 1e-14 && (below.1 - above.1).abs() < 1e-13);
        assert!((below.3 - above.3).abs() < 1e-10);
    }

    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_model(rng: &mut rand::rngs::StdRng) -> SensorModel {
        let mut m = SensorModel::default();
        for v in m.x.iter_mut() {
            *v = rng.gen_range(-0.05..0.05);
        }
        m
    }

    /// Largest relative error between an analytic and a central-difference Jacobian.
    fn check(f: impl Fn(&SensorModel) -> (DVec3, Jac3), model: &SensorModel) -> f64 {
        let (_, ja) = f(model);
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        let scale = ja.abs().max().max(1e-9);
        for k in 0..N_PARAMS {
            let mut p = *model;
            p.x[k] += h;
            let mut q = *model;
            q.x[k] -= h;
            let d = (f(&p).0 - f(&q).0) / (2.0 * h);
            for r in 0..3 {
                let err = (d[r] - ja[(r, k)]).abs() / scale;
                worst = worst.max(err);
            }
        }
        worst
    }

    #[test]
    fn inverse_undoes_forward() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let model = random_model(&mut rng);
        let mm = model.matrices().unwrap();
        let a = DVec3::new(1.0, -2.0, 9.5);
        let w = DVec3::new(0.3, -0.7, 1.1);
        let m = DVec3::new(0.2, 0.5, -0.8);
        let ya = mm.forward_acc(a);
        let yw = mm.forward_gyr(w, a);
        let ym = mm.forward_mag(m);
        let a2 = mm.correct_acc(ya);
        assert!((a2 - a).length() < 1e-12);
        assert!((mm.correct_gyr(yw, a2) - w).length() < 1e-12);
        assert!((mm.correct_mag(ym) - m).length() < 1e-12);
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        for _ in 0..5 {
            let model = random_model(&mut rng);
            let ya = DVec3::new(rng.gen_range(-12.0..12.0), rng.gen_range(-12.0..12.0), 9.0);
            let yw = DVec3::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), 0.5);
            let ym = DVec3::new(0.3, -0.6, 0.7);
            let acc = |m: &SensorModel| {
                let mut j = Jac3::zeros();
                let a = m.matrices().unwrap().correct_acc_jac(ya, &mut j);
                (a, j)
            };
            let gyr = |m: &SensorModel| {
                let mm = m.matrices().unwrap();
                let mut ja = Jac3::zeros();
                let a = mm.correct_acc_jac(ya, &mut ja);
                let mut j = [[0.0; INERTIAL]; 3];
                let w = mm.correct_gyr_jac(yw, a, &ja, &mut j);
                (w, rows_to_jac3(&j))
            };
            let mag = |m: &SensorModel| {
                let mut j = Jac3::zeros();
                let v = m.matrices().unwrap().correct_mag_jac(ym, &mut j);
                (v, j)
            };
            let (ea, eg, em) = (check(acc, &model), check(gyr, &model), check(mag, &model));
            assert!(ea < 1e-7, "acc jacobian rel err {ea}");
            assert!(eg < 1e-7, "gyr jacobian rel err {eg}");
            assert!(em < 1e-7, "mag jacobian rel err {em}");
        }
    }

    #[test]
    fn right_jacobian_matches_finite_differences() {
        let phi = DVec3::new(0.4, -0.3, 0.8);
        let jr = right_jacobian_so3(phi);
        let r0 = exp_so3(phi);
        let h = 1e-6;
        for k in 0..3 {
            let mut d = DVec3::ZERO;
            d[k] = h;
            // log(R0ᵀ Exp(φ+δ)) ≈ J_r δ ; for small rotation, vee of skew part
            let m = r0.transpose() * exp_so3(phi + d);
            let v = DVec3::new(
                m.y_axis.z - m.z_axis.y,
                m.z_axis.x - m.x_axis.z,
                m.x_axis.y - m.y_axis.x,
            ) * 0.5
                / h;
            assert!((v - jr.col(k)).length() < 1e-6, "{v} vs {}", jr.col(k));
        }
    }

    #[test]
    fn shared_exp_and_right_jacobian_match_the_separate_ones() {
        for phi in [
            DVec3::new(0.3, -0.2, 0.9),
            DVec3::new(1e-7, 2e-7, -1e-7),
            DVec3::ZERO,
        ] {
            let (e, j) = exp_and_right_jacobian_so3(phi);
            assert!(e.abs_diff_eq(exp_so3(phi), 1e-14));
            assert!(j.abs_diff_eq(right_jacobian_so3(phi), 1e-14));
        }
    }

    #[test]
    fn names_are_42_and_unique() {
        let n = param_names();
        assert_eq!(n.len(), 42);
        let set: std::collections::HashSet<_> = n.iter().collect();
        assert_eq!(set.len(), 42);
        assert_eq!(n[0], "b_a.x");
        assert_eq!(n[7], "n_a.zx");
        assert_eq!(n[19], "G_g.xy");
        assert_eq!(n[41], "o_m.z");
        assert_eq!(block_of(29).name, "r_g");
    }
}
