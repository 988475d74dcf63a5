#![allow(dead_code)]
use caev_core::scenario::{run, RunResult, Scenario};
use caev_core::Outputs;

/// Run a scenario and keep every output row.
pub fn trace(sc: &Scenario) -> (Vec<Outputs>, RunResult) {
    let mut rows = Vec::new();
    let r = run(sc, None, |o| rows.push(*o)).expect("valid scenario");
    (rows, r)
}

/// A constant-speed leader at `v` with constant attacks from t = 0.
pub fn constant_leader(v: f64, delta_a: f64, delta_i: f64, stop: f64) -> Scenario {
    let mut sc = Scenario { name: "const".into(), stop_time: stop, ..Default::default() };
    sc.leader.profile = caev_core::leader::LeaderProfile::Constant;
    sc.leader.initial_speed = v;
    sc.attack = caev_core::Attack::steps(delta_a, delta_i, 0.0);
    sc
}
