//! The plant limits through the FMU's C ABI: the BMS current window instead of a failed step, its log
//! category, and measurement noise whose generator state is part of the FMU state.

mod common;

use common::*;

const H: f64 = 0.1;

/// HWFET, ΔI = −40 A on [30, 740) s (the run; defaults otherwise): every step succeeds to
/// the end of the cycle, `bms_limit` shows both sides, and the engagement is logged once per
/// engagement under `logBmsLimit`; with `bms.current_limit = 0` the step at 740 s is discarded.
#[test]
fn sustained_current_attack_ending_at_cruise_runs_to_the_end() {
    for limit in [1, 0] {
        let f = Fmu::with_logging("di40", false);
        assert_eq!(f.set_int("leader.profile", 2), OK);
        assert_eq!(f.set_bool("bms.current_limit", limit == 1), OK);
        f.init(0.0);
        let (mut sides, mut status, mut t_end) = (Vec::new(), OK, 0.0);
        for n in 0..7650 {
            let t = n as f64 * H;
            let di = if (30.0..740.0).contains(&t) { -40.0 } else { 0.0 };
            assert_eq!(f.set_real("attack.delta_i", di), OK);
            status = f.step(t, H);
            if status != OK {
                break;
            }
            t_end = t + H;
            sides.push(f.get_real("bms_limit").1);
        }
        let warnings: Vec<_> = f.entries().into_iter().filter(|e| e.category == "logBmsLimit").collect();
        if limit == 1 {
            assert_eq!(status, OK, "{:?}", f.messages());
            assert!((t_end - 765.0).abs() < 1e-6);
            assert!(sides.contains(&1.0) && sides.contains(&-1.0));
            let engagements = sides.windows(2).filter(|w| w[1] != 0.0 && w[1] != w[0]).count();
            assert!(!warnings.is_empty() && warnings.len() <= engagements + 1, "{} warnings", warnings.len());
            assert!(warnings.iter().all(
                |e| e.status == 1 /* fmi2Warning */ && e.message.contains("BMS current window engaged")
            ));
        } else {
            assert_eq!(status, DISCARD);
            assert!(f.last_message().contains("left the window"), "{}", f.last_message());
            assert!((740.0..740.2).contains(&t_end), "stopped at {t_end}");
            assert!(warnings.is_empty());
        }
    }
}

/// A request beyond anything the cell can deliver (Δa = 10⁵ m/s²): saturation at I_dis, not a
/// discarded step (the unlimited loop's Discard is tested in `abi.rs`).
#[test]
fn an_infeasible_request_saturates_at_the_discharge_limit() {
    let f = Fmu::new("sat");
    f.init(0.0);
    assert_eq!(f.set_real("attack.delta_a", 1e5), OK);
    for n in 0..20 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK, "{:?}", f.messages());
    }
    assert_eq!(f.get_real("bms_limit"), (OK, 1.0));
    assert_eq!(f.get_real("current"), (OK, 30.0));
}

fn noisy(name: &str, seed: i32) -> Fmu {
    let f = Fmu::new(name);
    assert_eq!(f.set_int("noise.seed", seed), OK);
    for (k, v) in [
        ("noise.gap.sigma", 0.1),
        ("noise.speed.sigma", 0.05),
        ("noise.accel.sigma", 0.05),
        ("noise.pred_speed.sigma", 0.05),
        ("noise.pred_accel.sigma", 0.05),
        ("noise.voltage.sigma", 0.002),
        ("noise.current.sigma", 0.1),
        ("noise.current.bias", 0.05),
    ] {
        assert_eq!(f.set_real(k, v), OK);
    }
    assert_eq!(f.set_int("defender.mode", 1), OK);
    f.setup(0.0);
    f.enter();
    assert_eq!(f.set_real("attack.delta_a", 2.0), OK);
    assert_eq!(f.exit(), OK);
    f
}

/// The generator's state travels with the FMU state: get/set and serialize/deserialize
/// reproduce the continuation of a noisy run bit for bit; one seed gives one run, another seed
/// another.
#[test]
fn noisy_runs_are_seeded_and_their_continuation_is_reproduced_from_a_state() {
    let h = 0.01;
    let f = noisy("a", 11);
    let g = noisy("b", 11);
    let other = noisy("c", 12);
    let mut differs = false;
    for n in 0..500 {
        let t = n as f64 * h;
        for x in [&f, &g, &other] {
            assert_eq!(x.step(t, h), OK);
        }
        assert_bits_eq(&f.outputs(), &g.outputs(), "same seed");
        differs |= f.get_real("r_v").1 != other.get_real("r_v").1;
    }
    assert!(differs, "another seed gives another run");
    let s = f.get_state();
    let blob = f.serialize(s);
    let mut first = Vec::new();
    for n in 500..1000 {
        assert_eq!(f.step(n as f64 * h, h), OK);
        first.push(f.outputs());
    }
    assert_eq!(f.set_state(s), OK);
    for (k, n) in (500..1000).enumerate() {
        assert_eq!(f.step(n as f64 * h, h), OK);
        assert_bits_eq(&f.outputs(), &first[k], "after fmi2SetFMUstate");
    }
    let fresh = Fmu::new("d");
    let (st, s2) = fresh.deserialize(&blob);
    assert_eq!(st, OK, "{:?}", fresh.messages());
    assert_eq!(fresh.set_state(s2), OK);
    for (k, n) in (500..1000).enumerate() {
        assert_eq!(fresh.step(n as f64 * h, h), OK);
        assert_bits_eq(&fresh.outputs(), &first[k], "after fmi2DeSerializeFMUstate");
    }
    f.free_state(s);
    fresh.free_state(s2);
}
