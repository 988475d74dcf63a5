use caev_core::scenario::{run, Scenario};
use caev_core::DefenderMode;
fn main() {
    for sc in [
        Scenario::nominal(),
        Scenario::case1(DefenderMode::Off),
        Scenario::case1(DefenderMode::Baseline),
        Scenario::case1(DefenderMode::Oracle),
    ] {
        let mut maxe: f64 = 0.0;
        let mut vmin: f64 = 9.0;
        let mut vmax: f64 = 0.0;
        let mut imax: f64 = 0.0;
        let t0 = std::time::Instant::now();
        let r = run(&sc, None, |o| {
            maxe = maxe.max(o.e.abs());
            vmin = vmin.min(o.voltage);
            vmax = vmax.max(o.voltage);
            imax = imax.max(o.current.abs());
        })
        .unwrap();
        println!(
            "{}: {:?} err={:?} maxe={maxe:e} v=[{vmin},{vmax}] imax={imax} t={:?}",
            sc.name,
            r.metrics,
            r.error,
            t0.elapsed()
        );
    }
}
