//! `Recording::new` from arbitrary f64 arrays (lengths may differ), and
//! `Recording::from_streams` from arbitrary streams and resampling rate.
#![no_main]

use arbitrary::Arbitrary;
use glam::DVec3;
use imu_selfcal::{Recording, Stream};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    t: Vec<f64>,
    acc: Vec<[f64; 3]>,
    gyr: Vec<[f64; 3]>,
    mag: Option<Vec<[f64; 3]>>,
    /// Second time base for the gyro stream (from_streams).
    t_gyr: Vec<f64>,
    rate: Option<f64>,
}

fn v(a: &[[f64; 3]]) -> Vec<DVec3> {
    a.iter().map(|x| DVec3::from_array(*x)).collect()
}

fuzz_target!(|inp: Input| {
    if let Ok(r) = Recording::new(
        inp.t.clone(),
        v(&inp.acc),
        v(&inp.gyr),
        inp.mag.as_deref().map(v),
    ) {
        assert!(r.len() >= 2 && r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(r.acc.iter().chain(&r.gyr).all(|v| v.is_finite()));
        let _ = (r.duration(), r.median_dt(), r.dt(r.len() - 1));
    }
    let acc = Stream {
        t: inp.t,
        v: v(&inp.acc),
    };
    let gyr = Stream {
        t: inp.t_gyr,
        v: v(&inp.gyr),
    };
    let mag = inp.mag.as_deref().map(|m| Stream {
        t: acc.t.clone(),
        v: v(m),
    });
    if let Ok(r) = Recording::from_streams(&acc, &gyr, mag.as_ref(), inp.rate) {
        assert!(r.len() >= 2 && r.t.windows(2).all(|w| w[1] > w[0]));
    }
});
