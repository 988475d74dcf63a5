//! The robustness study's runner agrees with `caev sweep` where they overlap: without noise its
//! Case-2 threshold in a setting with an attack end and an added cycle speed is the sweep's.

use caev_core::DefenderMode;
use caev_harness::importer::Fmu;
use caev_harness::report::robustness;
use caev_harness::sweep::{self, Channel, Settings};

mod common;
use common::fmu;

#[test]
fn noise_free_thresholds_equal_the_sweep_in_settings_with_an_end_and_a_speed() {
    let baseline = DefenderMode::Baseline;
    let settings = [
        // Cruise: HWFET, attack only while cruising (the end matters: HWFET stops at 765 s).
        Settings::cruise(),
        // The cycle + 5 m/s (the added speed matters: US06 alone starts at standstill).
        Settings { initial_speed: 5.0, ..Settings::default() },
    ];
    let f = Fmu::open(fmu()).unwrap();
    for (k, s) in settings.iter().enumerate() {
        let out = std::env::temp_dir().join(format!("caev-robust-sweep-{}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let (th, _) = sweep::sweep_1d(fmu(), &out, &[baseline], &[Channel::DeltaA], s).unwrap();
        let swept = th[0].value;
        let robust = robustness::threshold(&f, baseline, Channel::DeltaA, s, 0.0, 1).unwrap();
        // Both bisect (to 0.01 and 0.02): they bracket the same boundary.
        assert!(swept > 10.5, "setting {k}: the sweep's threshold {swept} should exceed the action bound");
        assert!((swept - robust).abs() <= 0.03, "setting {k}: sweep {swept} vs robustness runner {robust}");
    }
}
