//! End-to-end behaviour of the trainer: determinism (same seed ⇒ bit-identical weights,
//! every random stream seeded), the Pendulum-v1 correctness anchor, and a short CAEV run
//! whose exported policy the core accepts.

use caev_core::policy::Policy;
use caev_train::agent::Agent;
use caev_train::cli::pendulum_benchmark;
use caev_train::defender::train_caev;
use caev_train::env::{CaevEnv, CaevEnvConfig};
use caev_train::pendulum::Pendulum;
use caev_train::ppo::train;
use caev_train::rng::Stream;
use caev_train::{PpoConfig, TrainConfig};
use indicatif::ProgressBar;

fn small_caev() -> TrainConfig {
    let env = CaevEnvConfig { episodes: 8, episode_steps: 100, ..CaevEnvConfig::default() };
    let ppo = PpoConfig {
        total_steps: 800,
        n_steps: 200,
        batch_size: 50,
        n_epochs: 3,
        reward_scale: 1e-3,
        ..PpoConfig::default()
    };
    TrainConfig { ppo, env, select: Default::default() }
}

fn weights(a: &Agent) -> Vec<u64> {
    let mut v: Vec<u64> = Vec::new();
    for net in [&a.actor, &a.critic] {
        for (w, b) in net.w.iter().zip(&net.b) {
            v.extend(w.iter().map(|x| x.to_bits()));
            v.extend(b.iter().map(|x| x.to_bits()));
        }
    }
    v.push(a.log_std.to_bits());
    v.extend(a.obs_norm.rms.mean.iter().map(|x| x.to_bits()));
    v.extend(a.obs_norm.rms.var.iter().map(|x| x.to_bits()));
    v
}

#[test]
fn same_seed_gives_identical_weights_caev() {
    let cfg = small_caev();
    let a = train_caev(&cfg, ProgressBar::hidden()).expect("trains");
    let b = train_caev(&cfg, ProgressBar::hidden()).expect("trains");
    assert_eq!(weights(&a.outcome.agent), weights(&b.outcome.agent));
    let rewards = |r: &caev_train::defender::CaevResult| {
        r.outcome.episodes.iter().map(|e| e.reward).collect::<Vec<_>>()
    };
    assert_eq!(rewards(&a), rewards(&b));
    let mut other = cfg.clone();
    other.ppo.seed = 2;
    let c = train_caev(&other, ProgressBar::hidden()).expect("trains");
    assert_ne!(weights(&a.outcome.agent), weights(&c.outcome.agent));
    // The exported file is accepted by the core and acts like the trained agent.
    let p = Policy::from_json(&a.policy_text).expect("valid policy");
    for (e, r) in [(0.0, 0.0), (0.7, -2.0), (-1.5, 4.0)] {
        let want = a.outcome.agent.act_deterministic(&[e, r]);
        let got = p.action(&caev_core::Observation { e, r_v: r, ..Default::default() });
        assert!((got - want).abs() < 1e-9, "({e}, {r}): {got} vs {want}");
    }
}

/// Determinism per seed for the recommended (incremental-odd, checkpoint-selected) trainer:
/// the same seed gives the same selected checkpoint and bit-identical policy files; another
/// seed differs.
#[test]
fn same_seed_gives_identical_policy_recommended() {
    let mut cfg = TrainConfig::recommended();
    cfg.env.episodes = 6;
    cfg.env.episode_steps = 100;
    cfg.ppo.total_steps = 600;
    cfg.ppo.n_steps = 200;
    cfg.ppo.batch_size = 50;
    cfg.ppo.n_epochs = 2;
    cfg.select.episodes = 3;
    cfg.select.every = 1;
    let a = train_caev(&cfg, ProgressBar::hidden()).expect("trains");
    let b = train_caev(&cfg, ProgressBar::hidden()).expect("trains");
    assert_eq!(weights(&a.outcome.agent), weights(&b.outcome.agent));
    assert_eq!(a.summary["selected_update"], b.summary["selected_update"]);
    let strip = |t: &str| {
        let mut v: serde_json::Value = serde_json::from_str(t).unwrap();
        v["provenance"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip(&a.policy_text), strip(&b.policy_text));
    cfg.ppo.seed = 2;
    let c = train_caev(&cfg, ProgressBar::hidden()).expect("trains");
    assert_ne!(weights(&a.outcome.agent), weights(&c.outcome.agent));
    let p = Policy::from_json(&a.policy_text).expect("valid policy");
    assert_eq!(p.data().structure, caev_core::policy::Structure::IncrementalOdd);
}

#[test]
fn same_seed_gives_identical_weights_pendulum_multi_env() {
    let cfg = PpoConfig { total_steps: 2048, n_envs: 2, n_steps: 256, n_epochs: 2, ..PpoConfig::pendulum() };
    let run = |seed: u64| {
        let mut envs: Vec<Pendulum> =
            (0..2).map(|k| Pendulum::new(Stream::from_u64(seed * 10 + k))).collect();
        train(&PpoConfig { seed, ..cfg.clone() }, &mut envs, |_, _, _| {}).agent
    };
    assert_eq!(weights(&run(5)), weights(&run(5)));
    assert_ne!(weights(&run(5)), weights(&run(6)));
}

/// The correctness anchor: Pendulum-v1, 100 k steps (rl-baselines3-zoo settings, plain
/// Gaussian actions), mean return over 20 deterministic episodes ≥ −250 (zoo's tuned PPO:
/// −172 ± 104). About 10 s in release.
#[test]
fn pendulum_reaches_minus_250_in_100k_steps() {
    let r = pendulum_benchmark(&PpoConfig::pendulum(), ProgressBar::hidden()).expect("runs");
    assert!(r.outcome.total_steps >= 100_000);
    assert_eq!(r.eval_returns.len(), 20);
    assert!(r.mean >= -250.0, "mean return {:.1} ± {:.1} (wall {:.1} s)", r.mean, r.std, r.wall_s);
}

/// Episodes really vary: across a training run's first episodes the attack differs.
#[test]
fn training_episodes_randomise_attacks() {
    let cfg = CaevEnvConfig::default();
    let mut env = CaevEnv::new(cfg, caev_core::Params::default(), Stream::from_u64(9));
    let mut seen = std::collections::HashSet::new();
    for _ in 0..20 {
        env.run_episode(&|_| 0.0);
        seen.insert(format!("{:?}", env.spec.attack));
    }
    assert!(seen.len() >= 18, "only {} distinct attacks in 20 episodes", seen.len());
}
