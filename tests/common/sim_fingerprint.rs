//! A few values of each simulated scenario (seeds 1–4), written natively to
//! `tests/fixtures/sim_fingerprint.csv`, by which the native tests and the wasm tests both check
//! that one seed gives one recording on every target. (A draw of a `usize` range once took 32 bits
//! on wasm32 and 64 natively, so the browser simulated another route for the same seed.)

use imu_selfcal::sim::{simulate, Scenario, SimConfig};

pub const FIXTURE: &str = include_str!("../fixtures/sim_fingerprint.csv");
pub const HEADER: &str = "scenario,seed,samples,k,p_x,p_y,p_z,acc_x,acc_y,acc_z";

/// The fingerprint of this build's simulations, in the fixture's format.
pub fn compute() -> String {
    let mut out = String::from(HEADER);
    out.push('\n');
    for sc in Scenario::ALL {
        for seed in 1..=4u64 {
            let s = simulate(&SimConfig::new(sc, seed)).expect("the default simulation runs");
            let n = s.recording.len();
            for k in [n / 4, n / 2, 3 * n / 4, n - 1] {
                let (p, a) = (s.truth.p[k], s.recording.acc[k]);
                out += &format!(
                    "{},{seed},{n},{k},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
                    sc.name(),
                    p.x,
                    p.y,
                    p.z,
                    a.x,
                    a.y,
                    a.z
                );
            }
        }
    }
    out
}

/// Compares two fingerprints: the same rows, sample counts and indices, and every value within
/// `tol` (the targets' maths libraries differ in the last bits; another route differs by metres).
pub fn compare(expected: &str, actual: &str, tol: f64) -> Result<(), String> {
    let (e, a): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    if e.len() != a.len() {
        return Err(format!("{} rows expected, {} computed", e.len(), a.len()));
    }
    for (le, la) in e.iter().zip(&a) {
        if le == la {
            continue; // the header, and rows equal to the last digit
        }
        let (fe, fa): (Vec<&str>, Vec<&str>) = (le.split(',').collect(), la.split(',').collect());
        if fe.len() != fa.len() || fe[..4] != fa[..4] {
            return Err(format!("expected `{le}`, computed `{la}`"));
        }
        for (x, y) in fe[4..].iter().zip(&fa[4..]) {
            let (x, y): (f64, f64) = (x.parse().unwrap_or(f64::NAN), y.parse().unwrap_or(f64::NAN));
            if (x - y).abs().is_nan() || (x - y).abs() > tol {
                return Err(format!("expected `{le}`, computed `{la}`"));
            }
        }
    }
    Ok(())
}
