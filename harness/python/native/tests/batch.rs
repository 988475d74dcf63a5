//! The batch of the Python package's native extension, without Python: its episodes are the
//! trainer's for the same seed, its numbers do not depend on the thread count, its autoreset
//! follows Gymnasium's two modes, and a nominal episode earns the paper's full reward.
//! (Bitwise agreement with the FMU environment: tests/python/test_vector_env.py.)

use _native::batch::{Autoreset, Batch};
use _native::episode::{config, Episodes};
use _native::params::with_start_values;
use _native::plant::Settings;
use caev_core::DefenderMode;
use caev_train::config::CaevEnvConfig;
use caev_train::env::CaevEnv;
use caev_train::ppo::Env;
use caev_train::rng::Stream;
use serde_json::json;

fn settings(max_steps: usize) -> Settings {
    Settings::new(
        with_start_values(&[]).unwrap(),
        DefenderMode::External,
        0.01,
        max_steps,
        1e-3,
        [100.0, 100.0],
    )
    .unwrap()
}

/// Every profile kind, attacks that end, several leaders and starts.
fn rich() -> CaevEnvConfig {
    let text = json!({"leaders": ["us06", "udds", "hwfet", "constant"], "time_offset_max": 100.0,
                      "p_ramp": 0.25, "p_sine": 0.25, "p_pulse": 0.25, "p_attack_end": 0.5})
    .to_string();
    config(&text, 40, 0.1).unwrap()
}

#[test]
fn episodes_are_the_trainers_for_the_same_seed() {
    let cfg = rich();
    for seed in [0u64, 7, 123_456_789] {
        let mut ours = Episodes::new(cfg.clone(), seed);
        let mut trainer = CaevEnv::new(cfg.clone(), caev_core::Params::default(), Stream::from_u64(seed));
        let mut obs = vec![0.0; trainer.obs_dim()];
        for _ in 0..20 {
            trainer.reset(&mut obs);
            assert_eq!(ours.next(None).unwrap(), trainer.spec);
        }
    }
}

/// Per step and environment: the observation's and reward's bits, terminated, truncated.
type Row = (u32, u32, u64, bool, bool);

fn run(threads: usize, mode: Autoreset, n: usize, steps: usize) -> Vec<Vec<Row>> {
    let mut b = Batch::new(n, settings(25), rich(), mode, threads).unwrap();
    let seeds: Vec<u64> = (0..n as u64).map(|i| 40 + i).collect();
    b.reset(Some(&seeds), None).unwrap();
    let mut rng = Stream::from_u64(9);
    let mut trace = Vec::new();
    for _ in 0..steps {
        let a: Vec<f32> = (0..n).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        b.step(&a).unwrap();
        trace.push(
            b.out
                .iter()
                .map(|s| {
                    (
                        s.obs[0].to_bits(),
                        s.obs[1].to_bits(),
                        s.paper_reward.to_bits(),
                        s.terminated,
                        s.truncated,
                    )
                })
                .collect(),
        );
    }
    trace
}

#[test]
fn the_thread_count_changes_no_bit() {
    let one = run(1, Autoreset::NextStep, 6, 60);
    assert_eq!(one, run(3, Autoreset::NextStep, 6, 60));
    assert!(one.iter().flatten().any(|r| r.4), "episodes are truncated within the run");
}

#[test]
fn next_step_autoreset_returns_the_first_observation_with_reward_zero() {
    let mut b = Batch::new(2, settings(3), rich(), Autoreset::NextStep, 1).unwrap();
    b.reset(Some(&[5, 6]), None).unwrap();
    let first = b.out.clone();
    for k in 0..3 {
        b.step(&[0.2, -0.4]).unwrap();
        assert!(b.out.iter().all(|s| s.truncated == (k == 2)));
        assert!(!b.reset_now.iter().any(|r| *r));
    }
    b.step(&[0.9, 0.9]).unwrap();
    assert_eq!(b.reset_now, vec![true, true]);
    for (s, f) in b.out.iter().zip(&first) {
        assert_eq!((s.paper_reward, s.terminated, s.truncated), (0.0, false, false));
        // Every episode starts at rest behind the leader: e = r_v = 0 (to round-off of the
        // leader's speed at a start inside its cycle).
        assert!(s.obs.iter().chain(&f.obs).all(|x| x.abs() < 1e-9), "{:?} {:?}", s.obs, f.obs);
    }
    // The second episode of environment 0 is its stream's second draw.
    let mut e = Episodes::new(b.plant(0).episodes.config.clone(), 5);
    e.next(None).unwrap();
    assert_eq!(b.plant(0).spec, e.next(None).unwrap());
}

#[test]
fn same_step_autoreset_keeps_the_final_observation() {
    let next = run(1, Autoreset::NextStep, 3, 26);
    let same = run(1, Autoreset::SameStep, 3, 26);
    // The 25th step truncates: in same-step mode its observation is the next episode's
    // first (zeros), the rest as in next-step mode; the 26th step of next-step mode is its reset.
    for i in 0..3 {
        let (n, s) = (next[24][i], same[24][i]);
        assert!(n.4 && s.4);
        assert_eq!((n.2, n.3), (s.2, s.3));
        assert!(f32::from_bits(s.0).abs() < 1e-9 && f32::from_bits(s.1).abs() < 1e-9);
    }
    let mut b = Batch::new(1, settings(2), rich(), Autoreset::SameStep, 1).unwrap();
    b.reset(Some(&[1]), None).unwrap();
    b.step(&[0.5]).unwrap();
    let before = b.out[0].obs;
    b.step(&[0.5]).unwrap();
    assert!(b.reset_now[0] && b.out[0].truncated);
    assert_ne!(b.final_obs[0], before);
    assert!(b.out[0].obs.iter().all(|x| x.abs() < 1e-9));
}

#[test]
fn a_nominal_episode_with_u_zero_earns_the_full_reward() {
    let mut b = Batch::new(1, settings(300), rich(), Autoreset::NextStep, 1).unwrap();
    let nominal =
        json!({"episode": {"leader": "us06", "time_offset": 0.0, "attack": {"delta_a": [], "delta_i": []}}});
    b.reset(Some(&[0]), Some(&[nominal])).unwrap();
    let mut total = 0.0;
    for _ in 0..300 {
        b.step(&[0.0]).unwrap();
        total += b.out[0].paper_reward;
        assert!(b.out[0].e.abs() < 1e-12 && b.out[0].r_v.abs() < 1e-12, "{:?}", b.out[0]);
    }
    assert_eq!(total, 3000.0);
    assert!(b.out[0].truncated && !b.out[0].terminated);
}

#[test]
fn bad_settings_and_options_are_named() {
    fn err<T>(r: Result<T, String>) -> String {
        r.err().unwrap()
    }
    assert!(err(with_start_values(&[("cacc.hh".into(), 1.0)])).contains("`cacc.hh` is not a parameter"));
    assert!(err(with_start_values(&[("cacc.h".into(), -1.0)])).contains("cacc.h"));
    assert!(err(with_start_values(&[("defender.mode".into(), 0.0)])).contains("set by the environment"));
    assert!(err(config(r#"{"structure": "memoryless"}"#, 10, 0.1)).contains("`structure` is the trainer's"));
    assert!(err(config(r#"{"leaders": ["external"]}"#, 10, 0.1)).contains("not a built-in leader"));
    assert!(err(config(r#"{"p_nominal": 2}"#, 10, 0.1)).contains("p_nominal"));
    assert!(err(config(r#"{"delta_b_max": 2}"#, 10, 0.1)).contains("delta_b_max"));
    let mut b = Batch::new(1, settings(3), rich(), Autoreset::NextStep, 1).unwrap();
    let bad = |o: serde_json::Value| {
        let mut b2 = Batch::new(1, settings(3), rich(), Autoreset::NextStep, 1).unwrap();
        b2.reset(None, Some(&[o])).err().unwrap()
    };
    assert!(bad(json!({"delta_A": 1}))
        .contains("unknown option 'delta_A' (allowed: delta_a, delta_i, onset, episode)"));
    assert!(bad(json!({"onset": -1})).contains("onset = -1 must be finite and >= 0"));
    assert!(bad(json!({"episode": {"leader": "us06", "time_offset": 0, "attack": {"delta_a": [{"kind": "step", "magnitude": 1, "onset": 2, "end": 1}], "delta_i": []}}}))
        .contains("attack.delta_a[0].end"));
    assert!(b.step(&[0.0, 0.0]).err().unwrap().contains("2 actions for 1 environments"));
    assert!(Batch::new(0, settings(3), rich(), Autoreset::NextStep, 1).is_err());
}
