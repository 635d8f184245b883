//! The three BROAD recordings (real data, see `common/broad.rs` for where they are looked for)
//! import through the generic CSV reader, fast, and survive the export round trip.

use imu_selfcal::import::{import, read_generic_csv, to_generic_csv, ImportOptions, InputFile};
use imu_selfcal::WarningCode;
use std::path::PathBuf;
use std::time::Instant;

const TRIALS: [&str; 3] = [
    "05_undisturbed_slow_rotation_with_breaks_B",
    "14_undisturbed_slow_translation_with_breaks_B",
    "31_disturbed_stationary_magnet_D",
];

#[path = "common/broad.rs"]
mod broad;

fn broad_dir() -> Option<PathBuf> {
    broad::broad_dir(&format!("{}.imu.csv", TRIALS[0]))
}

#[test]
fn broad_files_import() {
    let Some(dir) = broad_dir() else { return };
    for trial in TRIALS {
        let name = format!("{trial}.imu.csv");
        let text = std::fs::read_to_string(dir.join(&name)).unwrap();
        let lines = text.lines().count();
        let t0 = Instant::now();
        let imp = read_generic_csv(&text, &name, None).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let rec = &imp.recording;
        println!(
            "{name}: {} bytes, {} samples, {:.1} s at {:.2} Hz, parsed+checked in {ms:.1} ms",
            text.len(),
            rec.len(),
            rec.duration(),
            1.0 / rec.median_dt()
        );
        assert_eq!(rec.len(), lines - 1);
        assert!((1.0 / rec.median_dt() - 285.714).abs() < 1.0);
        assert!(rec.has_mag());
        // Real data in SI already: nothing to fix, and the gyro agrees with the accelerometer.
        let rep = imp.report.join("\n");
        assert!(
            !rep.contains("multiplied") && !rep.contains("converted"),
            "{rep}"
        );
        assert!(!rep.contains("disagreement"), "{rep}");
        // A research-grade magnetometer: no spikes (its quantisation and fast turns are none).
        assert!(
            !rec.warnings
                .iter()
                .any(|w| w.code == WarningCode::MagSpikes),
            "{:?}",
            rec.warnings
        );
        // The first data line, exactly.
        let first: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|c| c.parse().unwrap())
            .collect();
        assert_eq!(rec.t[0], first[0]);
        assert_eq!(rec.acc[0].to_array(), [first[1], first[2], first[3]]);
        assert_eq!(rec.mag.as_ref().unwrap()[0].z, first[9]);
        // Budget: well under 100 ms in release; the test profile (opt-level 2, debug
        // assertions) gets a looser bound so it is not flaky on a loaded machine.
        assert!(ms < 1000.0, "{name} took {ms} ms");
        // Export round trip.
        let out = to_generic_csv(rec);
        let back = read_generic_csv(&out, "out.csv", None).unwrap().recording;
        assert_eq!(back.acc, rec.acc);
        assert_eq!(back.t, rec.t);
    }
}

#[test]
fn broad_imu_and_ref_together_pick_the_imu_file() {
    let Some(dir) = broad_dir() else { return };
    let trial = TRIALS[2];
    let imu = std::fs::read(dir.join(format!("{trial}.imu.csv"))).unwrap();
    let reff = std::fs::read(dir.join(format!("{trial}.ref.csv"))).unwrap();
    let names = [format!("{trial}.ref.csv"), format!("{trial}.imu.csv")];
    let files = [
        InputFile {
            name: &names[0],
            bytes: &reff,
        },
        InputFile {
            name: &names[1],
            bytes: &imu,
        },
    ];
    let a = import(&files, &ImportOptions::default()).unwrap();
    let b = import(&[files[1], files[0]], &ImportOptions::default()).unwrap();
    assert_eq!(a.recording, b.recording);
    assert!(
        a.report
            .iter()
            .any(|r| r.contains("ignored") && r.contains("ref.csv")),
        "{:?}",
        a.report
    );
}

/// A trial with its gyro columns changed by `f` (on the cells of gyr x, y, z).
fn with_gyro(text: &str, f: impl Fn(&mut Vec<String>)) -> String {
    let mut out = String::with_capacity(text.len() + 1024);
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let mut c: Vec<String> = line.split(',').map(String::from).collect();
            let mut g = c[4..7].to_vec();
            f(&mut g);
            c.splice(4..7, g);
            out.push_str(&c.join(","));
        }
        out.push('\n');
    }
    out
}

#[test]
fn broad_mislabelled_gyro_axes_are_found_and_fixed() {
    let Some(dir) = broad_dir() else { return };
    let name = format!("{}.imu.csv", TRIALS[0]);
    let text = std::fs::read_to_string(dir.join(&name)).unwrap();
    let good = read_generic_csv(&text, &name, None).unwrap().recording;
    // x and y swapped: worse than no gyro at all, which once made the unit search pick
    // "deg/s read as rad/s" first and then miss the swap.
    let swapped = with_gyro(&text, |g| g.swap(0, 1));
    // z negated: the disagreement only grows from 2.6° to 4.1° per window.
    let negz = with_gyro(&text, |g| {
        g[2] = match g[2].strip_prefix('-') {
            Some(v) => v.to_string(),
            None => format!("-{}", g[2]),
        }
    });
    // x/y swapped: beyond doubt (15.6° → 2.7° per window), corrected.
    let imp = read_generic_csv(&swapped, &name, None).unwrap();
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("axes taken as (y, x, z)") && rep.contains("corrected accordingly"),
        "{rep}"
    );
    assert!(!rep.contains("deg/s read as rad/s"), "{rep}");
    for k in (0..good.len()).step_by(101) {
        assert!(
            (imp.recording.gyr[k] - good.gyr[k]).abs().max_element() < 1e-12,
            "x/y swapped: sample {k}"
        );
    }
    // z negated: found (4.7° → 2.7°) but not halved, so reported and left as it is: a wrong
    // correction of a correct gyro would be the worse error.
    let imp = read_generic_csv(&negz, &name, None).unwrap();
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("axes taken as (x, y, -z)") && rep.contains("Not clear enough to correct"),
        "{rep}"
    );
    for k in (0..good.len()).step_by(101) {
        let (w, g) = (imp.recording.gyr[k], good.gyr[k]);
        assert!(
            (w.x - g.x).abs() < 1e-12 && (w.y - g.y).abs() < 1e-12 && (w.z + g.z).abs() < 1e-12,
            "z negated, left as it is: sample {k}"
        );
    }
}

/// FNV-1a over every bit of a recording (t, acc, gyr, mag): a regression fingerprint.
fn fingerprint(rec: &imu_selfcal::Recording) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    rec.t.iter().for_each(|&x| eat(x));
    for v in rec
        .acc
        .iter()
        .chain(&rec.gyr)
        .chain(rec.mag.iter().flatten())
    {
        v.to_array().into_iter().for_each(&mut eat);
    }
    h
}

/// The BROAD files have every sensor on every row: they take the importer's one-table path
/// unchanged by the sparse-sensor and repeated-stamp rules. The fingerprints were printed by
/// this test on the importer before those rules were added (commit 8fb357f), so any change to
/// a BROAD recording, down to one bit, fails here.
#[test]
fn broad_recordings_are_bit_identical_to_before_the_sparse_rules() {
    let Some(dir) = broad_dir() else { return };
    let expected: [u64; 3] = [
        0x31ac_29fc_041f_8f13,
        0xc224_33c0_2a6c_e38c,
        0xe4bc_ddae_cc18_5303,
    ];
    let mut got_all = Vec::new();
    for trial in TRIALS {
        let name = format!("{trial}.imu.csv");
        let text = std::fs::read_to_string(dir.join(&name)).unwrap();
        let imp = read_generic_csv(&text, &name, None).unwrap();
        let got = fingerprint(&imp.recording);
        println!("{name}: fingerprint {got:#018x}");
        let rep = imp.report.join("\n");
        assert!(!rep.contains("merged") && !rep.contains("repeat"), "{rep}");
        got_all.push(got);
    }
    assert_eq!(got_all, expected);
}

/// The magnetometer's axes are checked against the gyro's (`MAG_AXES`): real data with their
/// axes right are not flagged (nor is their gyro called poorly determined, `ORIENTATION_DRIFT`),
/// and BROAD 05 with the magnetometer's x and y swapped is, with the
/// reading that fits.
#[test]
fn broad_magnetometer_axes_are_checked_against_the_gyro() {
    let Some(dir) = broad_dir() else { return };
    let opts = imu_selfcal::CalibrationOptions {
        gravity: 9.8128,
        ..Default::default()
    };
    let axes_warning = |rec: &imu_selfcal::Recording| {
        let r = imu_selfcal::calibrate(rec, &opts).unwrap();
        r.summary
            .warnings
            .into_iter()
            .find(|w| w.code == WarningCode::MagAxes)
    };
    for trial in TRIALS {
        let name = format!("{trial}.imu.csv");
        let text = std::fs::read_to_string(dir.join(&name)).unwrap();
        let rec = read_generic_csv(&text, &name, None).unwrap().recording;
        let summary = imu_selfcal::calibrate(&rec, &opts).unwrap().summary;
        let codes: Vec<_> = summary.warnings.iter().map(|w| &w.code).collect();
        assert!(
            !codes.contains(&&WarningCode::MagAxes),
            "{trial}: {codes:?}"
        );
        // A research-grade gyro, calibrated from several rests: no large drift either.
        let drift = summary.orientation_drift_deg.unwrap();
        println!("{trial}: orientation drift ±{drift:.2}° (1σ)");
        assert!(
            !codes.contains(&&WarningCode::OrientationDrift),
            "{trial}: ±{drift:.1}° {codes:?}"
        );
        if trial == TRIALS[0] {
            let mut swapped = rec.clone();
            for m in swapped.mag.as_mut().unwrap().iter_mut() {
                *m = imu_selfcal::glam::DVec3::new(m.y, m.x, m.z);
            }
            let w = axes_warning(&swapped).expect("05 with x and y swapped");
            assert!(w.message.contains("(x, y, z) ← (y, x, z)"), "{}", w.message);
        }
    }
}
