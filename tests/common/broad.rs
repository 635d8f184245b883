//! Where the BROAD recordings are (real data, CC BY 4.0): `$IMU_SELFCAL_BROAD_DIR`, else
//! `../shared/data/broad` next to the crate, as for `bench_accuracy` and the JS tests.
//!
//! Without them, a test on real data passes without running and says so on stderr (shown with
//! `--nocapture`; `scripts/test.sh` says at its start and end whether they were found). With
//! `IMU_SELFCAL_REQUIRE_BROAD=1` (anything but empty, `0`, `false` or `no`) it fails instead,
//! for a machine that must run them.

use std::path::PathBuf;

/// The directory of the BROAD files, or `None` (with a line on stderr) when `file` is not in it.
pub fn broad_dir(file: &str) -> Option<PathBuf> {
    // (set but empty counts as unset, as in scripts/test.sh)
    let dir = match std::env::var_os("IMU_SELFCAL_BROAD_DIR").filter(|d| !d.is_empty()) {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/broad"),
    };
    if dir.join(file).is_file() {
        return Some(dir);
    }
    let msg = format!(
        "BROAD data not found: no {} (set IMU_SELFCAL_BROAD_DIR to their directory)",
        dir.join(file).display()
    );
    let required = std::env::var("IMU_SELFCAL_REQUIRE_BROAD")
        .is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false" | "no"));
    if required {
        panic!("{msg}; IMU_SELFCAL_REQUIRE_BROAD is set");
    }
    eprintln!("skipped (test passes without running): {msg}");
    None
}
