//! `calibrate` on tiny arbitrary recordings (at most 300 samples, with gaps in the time stamps
//! now and then): values are built around a phone at rest so that many inputs pass validation
//! and reach the solver.
#![no_main]

use arbitrary::Arbitrary;
use glam::DVec3;
use imu_selfcal::options::{EarthField, EstimateBlocks};
use imu_selfcal::{calibrate, CalibrationOptions, Recording};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Sample {
    dt: u8,
    acc: [i8; 3],
    gyr: [i8; 3],
    mag: [i8; 3],
}

#[derive(Arbitrary, Debug)]
struct Input {
    samples: Vec<Sample>,
    with_mag: bool,
    robust: bool,
    use_magnetometer: bool,
    /// Repeat each sample this many times (creates rest periods).
    hold: u8,
    /// Which of the ten blocks are estimated (bit i = block i of `EstimateBlocks`, in order).
    estimate: u16,
    reuse_normal_matrix: bool,
    /// The absolute cost tolerance off (0) instead of its default.
    no_absolute_cost_tolerance: bool,
    /// A declared earth field: intensity 15 + (a % 66) µT, inclination (b % 91)°.
    earth: Option<(u8, i8)>,
    /// Gaps in the time stamps: after the samples with these indices (mod the count), 0.1–25.6 s
    /// of nothing (the recording paused).
    gaps: Vec<(u8, u8)>,
}

fuzz_target!(|inp: Input| {
    let hold = 1 + (inp.hold % 16) as usize;
    if inp.samples.len() * hold > 300 {
        return;
    }
    let mut t = Vec::new();
    let (mut acc, mut gyr, mut mag) = (Vec::new(), Vec::new(), Vec::new());
    let mut now = 0.0;
    let n_in = inp.samples.len().max(1);
    for (i, s) in inp.samples.iter().enumerate() {
        for (at, len) in inp.gaps.iter().take(4) {
            if *at as usize % n_in == i {
                now += 0.1 * (1.0 + *len as f64);
            }
        }
        for _ in 0..hold {
            now += 0.01 * (1.0 + s.dt as f64 / 64.0);
            t.push(now);
            let f = |a: [i8; 3], k: f64| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64) * k;
            acc.push(DVec3::new(0.0, 0.0, 9.81) + f(s.acc, 0.1));
            gyr.push(f(s.gyr, 0.02));
            mag.push(DVec3::new(20.0, 0.0, -40.0) + f(s.mag, 0.3));
        }
    }
    let Ok(rec) = Recording::new(t, acc, gyr, inp.with_mag.then_some(mag)) else {
        return;
    };
    let bit = |i: u32| inp.estimate & (1 << i) != 0;
    let opts = CalibrationOptions {
        robust: inp.robust,
        use_magnetometer: inp.use_magnetometer,
        estimate: EstimateBlocks {
            b_a: bit(0),
            s_a: bit(1),
            n_a: bit(2),
            b_g: bit(3),
            s_g: bit(4),
            n_g: bit(5),
            g_g: bit(6),
            r_g: bit(7),
            d_m: bit(8),
            o_m: bit(9),
        },
        reuse_normal_matrix: inp.reuse_normal_matrix,
        absolute_cost_tolerance: if inp.no_absolute_cost_tolerance {
            0.0
        } else {
            CalibrationOptions::default().absolute_cost_tolerance
        },
        earth_field: inp
            .earth
            .map(|(a, b)| EarthField::new(15.0 + (a % 66) as f64, (b % 91) as f64)),
        ..Default::default()
    };
    if let Ok(r) = calibrate(&rec, &opts) {
        assert_eq!(r.navigation.q.len(), rec.len());
        assert_eq!(r.corrected.len(), rec.len());
        // what the heading is referred to is consistent with the reference reported
        let nav = &r.navigation;
        match (nav.heading.as_str(), nav.heading_reference) {
            ("relative", None) => {}
            ("absolute", Some(h)) => assert_ne!(h.is_earth_field, Some(false)),
            ("local", Some(h)) => assert_eq!(h.is_earth_field, Some(false)),
            other => panic!("inconsistent heading {other:?}"),
        }
    }
});
