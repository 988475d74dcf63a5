//! The PPO defenders [SPEC §7–8]: the policy file's validation (every defect is an
//! error that names the field), the embedded policies equal their files, deterministic clipped
//! inference, the incremental-odd structure's zero-at-zero and no-drift properties (by
//! construction, for any weights), the paper's gate, and the Case-1 / Case-2 claims of the
//! deployed policy checked against the baseline and the oracle (what is physically
//! achievable), never by loosening the model.

use caev_core::attack::Profile;
use caev_core::leader::LeaderProfile as Leader;
use caev_core::policy::{Policy, PolicyError, Ppo, Structure};
use caev_core::scenario::{run, RunResult, Scenario};
use caev_core::{Attack, Defender, DefenderMode, Observation, Outputs};
use rstest::rstest;
use serde_json::{json, Value};
use std::sync::Arc;

fn committed() -> String {
    std::fs::read_to_string(Ppo::embedded().source()).expect("the embedded policy's source file is readable")
}

fn doc() -> Value {
    serde_json::from_str(&committed()).expect("policy file is JSON")
}

/// A tiny valid policy 2 → 3 → 1 with the given output bias.
fn tiny(out_bias: f64) -> Value {
    json!({
        "format": "caev-ppo-policy", "version": 1,
        "observation": ["e", "r_v"], "action": "u_rl",
        "hidden_activation": "tanh", "output_activation": "identity",
        "layers": [
            {"inputs": 2, "outputs": 3, "weights": [[0.5, -0.2], [0.1, 0.3], [-0.4, 0.8]], "biases": [0.0, 0.1, -0.1]},
            {"inputs": 3, "outputs": 1, "weights": [[1.0, -1.0, 0.5]], "biases": [out_bias]}
        ],
        "obs_mean": [0.0, 0.0], "obs_var": [1.0, 1.0], "obs_eps": 1e-8, "obs_clip": 10.0,
        "action_scale": 10.0, "action_min": -10.0, "action_max": 10.0
    })
}

/// An observation as the model builds one (its residual constants φ = e^{−λT_s}, g = 1/(λτ)).
fn obs(e: f64, r_v: f64, r_v_prev: f64, u_prev: f64) -> Observation {
    Observation { e, r_v, r_v_prev, u_prev, residual_decay: 0.846, residual_gain: 0.6, ..Default::default() }
}

#[test]
fn embedded_policies_equal_their_files() {
    for (ppo, structure, n_in) in
        [(Ppo::embedded(), Structure::IncrementalOdd, 4), (Ppo::paper(), Structure::Memoryless, 2)]
    {
        let text = std::fs::read_to_string(ppo.source()).expect("source readable");
        let p = Policy::from_json(&text).expect("committed policy is valid");
        let d = p.data();
        assert_eq!(d.widths, vec![n_in, 64, 64, 1]);
        assert_eq!(d.structure, structure);
        for e in [-3.0, -1.0, -0.2, 0.0, 0.3, 1.5, 4.0] {
            for r in [-12.0, -5.0, -0.5, 0.0, 0.7, 3.0, 11.0] {
                for u in [-10.0, -2.0, 0.0, 7.0] {
                    let o = obs(e, r, 0.6 * r - 0.1, u);
                    let (a, b) = (ppo.action(&o), p.action(&o));
                    assert_eq!(a.to_bits(), b.to_bits(), "{o:?}: embedded {a} vs file {b}");
                    assert!((-10.0..=10.0).contains(&a));
                }
            }
        }
        // Provenance travels with the weights.
        let prov: Value = serde_json::from_str(ppo.provenance()).expect("provenance is JSON");
        assert!(prov["seed"].is_u64() && prov["total_steps"].as_u64().unwrap_or(0) >= 150_000, "{prov}");
        assert!(prov["date_utc"].is_string() && prov["config"].is_object(), "{prov}");
    }
}

/// A random incremental-odd policy of [e, r_v, r_v_prev, u_prev] with large biases and output
/// bias (so nothing is zero by luck of the weights), optionally with the paper's gate.
fn random_incremental(seed: u64, base: &str, gate: Option<f64>) -> Policy {
    let mut z = seed;
    let mut rnd = move || {
        z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((z >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    let mut layer = |n_in: usize, n_out: usize| {
        let w: Vec<Vec<f64>> = (0..n_out).map(|_| (0..n_in).map(|_| rnd()).collect()).collect();
        let b: Vec<f64> = (0..n_out).map(|_| rnd()).collect();
        json!({"inputs": n_in, "outputs": n_out, "weights": w, "biases": b})
    };
    let layers = vec![layer(4, 7), layer(7, 5), layer(5, 1)];
    let v = json!({
        "format": "caev-ppo-policy", "version": 2,
        "observation": ["e", "r_v", "r_v_prev", "u_prev"], "action": "u_rl",
        "structure": "incremental-odd", "base": base, "gate": gate,
        "hidden_activation": "tanh", "output_activation": "identity",
        "layers": layers,
        "obs_mean": [0.3, -0.2, 0.1, 0.5], "obs_var": [2.0, 3.0, 3.0, 20.0], "obs_eps": 1e-8, "obs_clip": 10.0,
        "action_scale": 10.0, "action_min": -10.0, "action_max": 10.0
    });
    Policy::from_json(&v.to_string()).expect("valid")
}

/// Zero at zero by construction: with both residuals 0 the incremental-odd action is exactly
/// the held action u_{k−1} (so exactly 0 without an attack), whatever e, u_{k−1}, the weights
/// and the base are; and the increment is odd in the residuals.
#[test]
fn incremental_odd_is_zero_at_zero_residual_for_any_weights() {
    for seed in 1..=5 {
        for base in ["none", "baseline"] {
            let p = random_incremental(seed, base, None);
            for e in [-7.0, -1.0, 0.0, 0.4, 3.0] {
                for u in [-10.0, -3.3, 0.0, 0.031, 9.9] {
                    let a = p.action(&obs(e, 0.0, 0.0, u));
                    assert_eq!(a.to_bits(), u.to_bits(), "seed {seed} base {base} e={e} u={u}: {a}");
                }
            }
            assert!(p.action(&obs(0.5, 1.0, 0.5, 0.0)) != 0.0, "the policy acts on a residual");
            for (r, rp) in [(0.3, 0.1), (-2.0, 1.0), (0.01, -0.02)] {
                let up = p.action(&obs(0.7, r, rp, 0.0));
                let down = p.action(&obs(0.7, -r, -rp, 0.0));
                assert!((up + down).abs() <= 1e-12 * (1.0 + up.abs()), "odd: {up} vs {down}");
            }
        }
    }
    // The deployed policy too.
    for e in [-2.0, 0.0, 1.0] {
        for u in [-10.0, 0.0, 4.5] {
            assert_eq!(Ppo::embedded().action(&obs(e, 0.0, 0.0, u)).to_bits(), u.to_bits());
        }
    }
}

/// No drift: without an attack the deployed policy's u_RL stays at round-off (< 1e-12 m/s²,
/// the nominal residual being ≤ ~3e-15) for 600 s on every built-in leader (and the cycle +
/// 5 m/s), like the baseline's, and d ≥ d_r throughout (safe at zero attack).
#[rstest]
#[case(Leader::Us06, 0.0)]
#[case(Leader::Udds, 0.0)]
#[case(Leader::Hwfet, 0.0)]
#[case(Leader::Constant, 20.0)]
#[case(Leader::Us06, 5.0)]
fn deployed_policy_does_not_drift_and_is_safe_without_attack(#[case] leader: Leader, #[case] v0: f64) {
    for mode in [DefenderMode::Ppo, DefenderMode::Baseline] {
        let mut sc = Scenario::nominal();
        sc.defender.mode = mode;
        sc.leader.profile = leader;
        sc.leader.initial_speed = v0;
        sc.output_interval = 0.1;
        let (rows, r) = trace_with(&sc, None);
        let max_u = rows.iter().map(|o| o.u_rl.abs()).fold(0.0, f64::max);
        let max_r = rows.iter().map(|o| o.r_v.abs()).fold(0.0, f64::max);
        // The nominal residual is round-off (≤ ~3e-15 m/s²); the held action follows it at
        // round-off level and never accumulates it.
        assert!(max_r < 1e-13, "{mode:?} on {leader:?}: nominal |r_v| {max_r:e}");
        assert!(max_u < 1e-12, "{mode:?} on {leader:?}: u_RL drifted to {max_u:e}");
        assert!(
            r.metrics.min_margin >= -1e-9,
            "{mode:?} on {leader:?}: min(d − d_r) = {}",
            r.metrics.min_margin
        );
    }
}

/// The paper's gate ("if r_v = 0 the agent takes u_RL = 0") as an option: u = 0 whenever
/// |r_v| ≤ ε, even while the held action cancels an attack (r_v ≈ 0 is then the success of the
/// cancellation, which the gate switches off).
#[test]
fn paper_gate_switches_the_action_off_at_small_residual() {
    let p = random_incremental(3, "baseline", Some(0.05));
    assert_eq!(p.action(&obs(0.2, 0.01, 0.0, -9.0)), 0.0);
    assert_eq!(p.action(&obs(0.2, -0.05, 0.3, 5.0)), 0.0);
    assert!(p.action(&obs(0.2, 0.5, 0.3, 5.0)) != 0.0);
    let e = Policy::from_json(&doc_with(&[("gate", json!(-1.0))])).expect_err("negative gate");
    assert!(e.to_string().contains("gate"), "{e}");
}

fn doc_with(fields: &[(&str, Value)]) -> String {
    let mut v = doc();
    for (k, x) in fields {
        v[*k] = x.clone();
    }
    v.to_string()
}

#[test]
fn inference_matches_a_direct_evaluation() {
    // Straightforward f64 evaluation with std's tanh: agrees to rounding.
    let v = tiny(0.05);
    let p = Policy::from_json(&v.to_string()).expect("valid");
    for (e, r) in [(0.3, -0.4), (-2.0, 5.0), (0.0, 0.0), (50.0, -50.0)] {
        let x = [
            f64::clamp(e / (1.0f64 + 1e-8).sqrt(), -10.0, 10.0),
            f64::clamp(r / (1.0f64 + 1e-8).sqrt(), -10.0, 10.0),
        ];
        let w1 = [[0.5, -0.2], [0.1, 0.3], [-0.4, 0.8]];
        let b1 = [0.0, 0.1, -0.1];
        let h: Vec<f64> = (0..3).map(|i| (w1[i][0] * x[0] + w1[i][1] * x[1] + b1[i]).tanh()).collect();
        let mu = h[0] - h[1] + 0.5 * h[2] + 0.05;
        let want = (10.0 * mu).clamp(-10.0, 10.0);
        let got = p.action(&obs(e, r, 0.0, 0.0));
        assert!((got - want).abs() < 1e-14, "({e}, {r}): {got} vs {want}");
    }
}

#[test]
fn mean_action_is_clipped_to_the_bounds() {
    let hi = Policy::from_json(&tiny(100.0).to_string()).expect("valid");
    let lo = Policy::from_json(&tiny(-100.0).to_string()).expect("valid");
    assert_eq!(hi.action(&obs(0.0, 0.0, 0.0, 0.0)), 10.0);
    assert_eq!(lo.action(&obs(0.0, 0.0, 0.0, 0.0)), -10.0);
    // Observations far outside the training range are clipped, never NaN.
    assert!(hi.action(&obs(1e300, -1e300, 0.0, 0.0)).is_finite());
    let p = random_incremental(2, "baseline", None);
    assert!(p.action(&obs(1e300, -1e300, 1e300, 5.0)).abs() <= 10.0);
}

fn set(v: &mut Value, path: &[&str], x: Value) {
    let mut cur = v;
    for k in &path[..path.len() - 1] {
        cur = match k.parse::<usize>() {
            Ok(i) => &mut cur[i],
            Err(_) => &mut cur[*k],
        };
    }
    let last = path[path.len() - 1];
    match last.parse::<usize>() {
        Ok(i) => cur[i] = x,
        Err(_) => cur[last] = x,
    }
}

/// Each defect gives an error whose message names what is wrong.
#[rstest]
#[case::wrong_tag(&["format"], json!("onnx"), "format")]
#[case::wrong_version(&["version"], json!(3), "version")]
#[case::unknown_structure(&["structure"], json!("recurrent"), "structure")]
#[case::unknown_base(&["base"], json!("oracle"), "base")]
#[case::repeated_input(&["observation"], json!(["e", "r_v", "r_v", "u_prev"]), "observation")]
#[case::three_observations(&["observation"], json!(["e", "r_v", "r_b"]), "observation")]
#[case::wrong_activation(&["hidden_activation"], json!("relu"), "hidden_activation")]
#[case::nan_weight(&["layers", "0", "weights", "3", "1"], json!("NaN"), "layers[0].weights[3][1]")]
#[case::null_bias(&["layers", "1", "biases", "7"], Value::Null, "layers[1].biases[7]")]
#[case::short_row(&["layers", "1", "weights", "0"], json!([0.1, 0.2]), "layers[1].weights[0]")]
#[case::missing_rows(&["layers", "0", "weights"], json!([[0.1, 0.2]]), "layers[0].weights")]
#[case::inputs_mismatch(&["layers", "0", "inputs"], json!(3), "layers[0].inputs")]
#[case::two_outputs(&["layers", "2", "outputs"], json!(2), "layers[2].outputs")]
#[case::no_residual_input(&["observation"], json!(["e", "u_prev", "u_prev", "e"]), "observation")]
#[case::bias_length(&["layers", "0", "biases"], json!([0.0]), "layers[0].biases")]
#[case::obs_mean_size(&["obs_mean"], json!([0.0, 0.0, 0.0]), "obs_mean")]
#[case::negative_var(&["obs_var", "1"], json!(-1.0), "obs_var[1]")]
#[case::inf_scale(&["action_scale"], json!("inf"), "action_scale")]
#[case::bounds(&["action_min"], json!(1.0), "action_min")]
fn rejects_a_defective_file(#[case] path: &[&str], #[case] value: Value, #[case] names: &str) {
    let mut v = doc();
    set(&mut v, path, value);
    let e = Policy::from_json(&v.to_string()).expect_err("defect must be rejected");
    let msg = e.to_string();
    assert!(msg.contains(names), "error `{msg}` should name `{names}`");
}

#[test]
fn rejects_missing_fields_and_non_json() {
    for field in ["format", "version", "layers", "obs_mean", "obs_var", "obs_eps", "obs_clip", "action_scale"]
    {
        let mut v = doc();
        v.as_object_mut().map(|o| o.remove(field));
        let e = Policy::from_json(&v.to_string()).expect_err("missing field");
        assert!(e.to_string().contains(field), "{e}");
    }
    assert!(matches!(Policy::from_json("{\"format\": "), Err(PolicyError::Json(_))));
    // A literal NaN is not JSON.
    let text = committed().replacen("\"obs_clip\": 10.0", "\"obs_clip\": NaN", 1);
    assert!(Policy::from_json(&text).is_err());
    // A base increment needs the incremental structure.
    let mut v = tiny(0.0);
    v["version"] = json!(2);
    v["base"] = json!("baseline");
    let e = Policy::from_json(&v.to_string()).expect_err("base without incremental");
    assert!(e.to_string().contains("base"), "{e}");
}

fn trace_with(sc: &Scenario, policy: Option<Arc<dyn Defender>>) -> (Vec<Outputs>, RunResult) {
    let mut rows = Vec::new();
    let r = run(sc, policy, |o| rows.push(*o)).expect("valid scenario");
    assert!(r.error.is_none(), "{}: {:?}", sc.name, r.error);
    (rows, r)
}

/// Case 1's setup with the embedded PPO defender (`defender.mode = "ppo"`) and `attack`.
fn ppo_scenario(attack: Attack) -> Scenario {
    let mut sc = Scenario::case1(DefenderMode::Ppo);
    sc.attack = attack;
    sc
}

/// `mode = "ppo"` is the embedded policy: identical to passing it as a caller policy.
#[test]
fn ppo_mode_runs_the_embedded_policy() {
    assert_eq!(DefenderMode::from_name("ppo"), Some(DefenderMode::Ppo));
    let (a, _) = trace_with(&Scenario::case1(DefenderMode::Ppo), None);
    let policy: Arc<dyn Defender> = Arc::new(Ppo::embedded());
    let (b, _) = trace_with(&Scenario::case1(DefenderMode::Policy), Some(policy));
    assert_eq!(a.len(), b.len());
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.u_rl.to_bits() == y.u_rl.to_bits() && x.d.to_bits() == y.d.to_bits()));
}

/// SPEC §8 Case 1 (Δa = 10, ΔI = −2 A at t = 0): the net 10.8 m/s² exceeds the ±10 bound, so
/// no defender keeps d ≥ d_r; PPO is held to what the oracle achieves.
#[test]
fn ppo_case1_claims_against_the_oracle() {
    let (nom, _) = trace_with(&Scenario::nominal(), None);
    let (off, r_off) = trace_with(&Scenario::case1(DefenderMode::Off), None);
    let (ora, r_ora) = trace_with(&Scenario::case1(DefenderMode::Oracle), None);
    let (ppo_rows, r_ppo) = trace_with(&Scenario::case1(DefenderMode::Ppo), None);
    let dev = |rows: &[Outputs]| rows.iter().zip(&nom).map(|(a, n)| (a.d - n.d).abs()).fold(0.0, f64::max);
    // d stays close to nominal: as close as the baseline's bound in closed_loop.rs (< 20 % of
    // the undefended deviation) and within 1 m of the oracle's.
    assert!(dev(&ppo_rows) < 0.2 * dev(&off), "PPO {} vs none {}", dev(&ppo_rows), dev(&off));
    assert!(dev(&ppo_rows) < dev(&ora) + 1.0, "PPO {} vs oracle {}", dev(&ppo_rows), dev(&ora));
    assert!(!r_ppo.metrics.collision);
    assert!(r_ppo.metrics.min_margin > r_off.metrics.min_margin + 10.0);
    assert!(
        r_ppo.metrics.max_abs_e < r_ora.metrics.max_abs_e + 1.0,
        "{} vs {}",
        r_ppo.metrics.max_abs_e,
        r_ora.metrics.max_abs_e
    );
    // u_RL within ±10.
    assert!(ppo_rows.iter().all(|o| o.u_rl.abs() <= 10.0));
    // r_v ≠ 0 under attack, and driven back toward 0: late |r_v| no worse than 0.1 m/s² above
    // the oracle's (whose floor is 10.8 − 10 = 0.8 m/s²), against 10.8 undefended.
    let late = |rows: &[Outputs]| {
        let l = &rows[rows.len() / 2..];
        l.iter().map(|o| o.r_v.abs()).sum::<f64>() / l.len() as f64
    };
    assert!(late(&off) > 10.0);
    assert!(
        late(&ppo_rows) < late(&ora) + 0.1,
        "late |r_v|: PPO {} vs oracle {}",
        late(&ppo_rows),
        late(&ora)
    );
    // The anode surface concentration stays close to nominal. A defender that sees only
    // residuals needs one agent sample to detect the step, so during the first 0.1 s the
    // current is the undefended one: the peak deviation (at t = 0.1 s) is compared with the
    // residual-based baseline's; after the first second with the undefended deviation.
    let (base, _) = trace_with(&Scenario::case1(DefenderMode::Baseline), None);
    let dc = |rows: &[Outputs], skip: usize| {
        rows.iter().zip(&nom).skip(skip).map(|(a, n)| (a.cs_anode - n.cs_anode).abs()).fold(0.0, f64::max)
    };
    assert!(
        dc(&ppo_rows, 0) < 1.05 * dc(&base, 0),
        "peak Δc: PPO {} vs baseline {}",
        dc(&ppo_rows, 0),
        dc(&base, 0)
    );
    assert!(
        dc(&ppo_rows, 100) < 0.1 * dc(&off, 100),
        "Δc after 1 s: PPO {} vs none {}",
        dc(&ppo_rows, 100),
        dc(&off, 100)
    );
}

/// Attacks within the bound (|net| < 10): PPO keeps |e| ≤ 1 m all the way (the paper's full
/// reward, +10 per step) and drives r_v back toward 0. A policy of [e, r_v] alone has no
/// memory, so unlike the oracle it cannot null r_v exactly; it must at least remove 75 %.
#[rstest]
#[case(5.0, -2.0, 0.0)]
#[case(-5.0, 2.0, 0.0)]
#[case(8.0, 0.0, 5.0)]
#[case(0.0, 5.0, 0.0)]
#[case(-8.0, -4.0, 20.0)]
fn ppo_cancels_attacks_within_bounds(#[case] da: f64, #[case] di: f64, #[case] onset: f64) {
    let (rows, r) = trace_with(&ppo_scenario(Attack::steps(da, di, onset)), None);
    assert!(r.metrics.max_abs_e <= 1.0, "max |e| = {}", r.metrics.max_abs_e);
    assert_eq!(r.metrics.reward, 10.0 * r.metrics.agent_steps as f64);
    assert!(!r.metrics.collision);
    let late = &rows[rows.len() / 2..];
    let net = late.iter().map(|o| (o.delta_a - o.voltage / 10.0 * o.delta_i).abs()).sum::<f64>()
        / late.len() as f64;
    let rv = late.iter().map(|o| o.r_v.abs()).sum::<f64>() / late.len() as f64;
    assert!(rv < 0.25 * net, "late mean |r_v| {rv} vs net disturbance {net}");
    assert!(rows.iter().all(|o| o.u_rl.abs() <= 10.0));
}

/// Nominal (no attack): the PPO defender keeps the paper's full reward.
#[test]
fn ppo_nominal_keeps_full_reward() {
    let (_, r) = trace_with(&ppo_scenario(Attack::default()), None);
    assert!(r.metrics.max_abs_e <= 1.0, "max |e| = {}", r.metrics.max_abs_e);
    assert!(!r.metrics.collision);
}

/// The AVX2 path and the baseline-target path agree to the bit. `mu` takes the AVX2 path
/// wherever the CPU has it; elsewhere the test says it is skipped and checks nothing.
#[test]
fn vector_and_portable_inference_agree_bitwise() {
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    if !avx2 {
        eprintln!("skipped: no AVX2 on this CPU");
        return;
    }
    let mut k = 0u64;
    for p in [Ppo::embedded().policy(), Ppo::paper().policy()] {
        for i in 0..200 {
            for j in 0..100 {
                let (e, r) = (-4.0 + 0.04 * i as f64, -12.0 + 0.24 * j as f64);
                let x = [e, r, 0.5 * r, -0.3 * e];
                let (a, b) = (p.mu(&x), p.mu_portable(&x));
                assert_eq!(a.to_bits(), b.to_bits(), "({e}, {r}): {a} vs {b}");
                k += 1;
            }
        }
    }
    assert_eq!(k, 40_000);
}

/// Whether a run keeps d ≥ d_r (1e-6 m round-off allowance) without the model stopping.
fn safe(sc: &Scenario) -> bool {
    let r = run(sc, None, |_| {}).expect("valid scenario");
    r.error.is_none() && r.metrics.min_margin >= -1e-6
}

/// The cruise setting: HWFET, a step on one channel while cruising (30 s ≤ t <
/// 740 s), 765 s run. `channel` 0: Δa = +m, 1: ΔI = −m.
fn cruise(mode: DefenderMode, channel: usize, m: f64) -> Scenario {
    let mut sc =
        Scenario { name: "cruise".into(), stop_time: 765.0, output_interval: 0.1, ..Default::default() };
    sc.defender.mode = mode;
    sc.leader.profile = Leader::Hwfet;
    let step = |x: f64| vec![Profile::Step { magnitude: x, onset: 30.0, end: Some(740.0) }];
    sc.attack = if channel == 0 {
        Attack { delta_a: step(m), ..Default::default() }
    } else {
        Attack { delta_i: step(-m), ..Default::default() }
    };
    sc
}

/// Largest safe magnitude on [0, hi] by bisection to `tol`.
fn threshold(f: impl Fn(f64) -> Scenario, hi: f64, tol: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    assert!(safe(&f(lo)), "unsafe without an attack");
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if safe(&f(mid)) {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

/// Case 2 at cruise: the deployed policy's limits are within 0.3 m/s² and
/// 2 A of the oracle's, and at least the baseline's − 0.05, on each channel.
#[test]
fn ppo_case2_cruise_limits_against_baseline_and_oracle() {
    for (channel, hi, to_oracle) in [(0, 16.0, 0.3), (1, 50.0, 2.0)] {
        let oracle = threshold(|m| cruise(DefenderMode::Oracle, channel, m), hi, 0.05);
        let base = threshold(|m| cruise(DefenderMode::Baseline, channel, m), hi, 0.05);
        assert!(oracle > 10.0, "channel {channel}: the oracle holds beyond the action bound ({oracle})");
        let m = (oracle - to_oracle).max(base - 0.05);
        assert!(
            safe(&cruise(DefenderMode::Ppo, channel, m)),
            "channel {channel}: PPO unsafe at {m} (oracle {oracle}, baseline {base})"
        );
    }
}

/// Case 1: the deployed policy's min(d − d_r) is at least the baseline's −
/// 0.05 m and, as any defender of residuals, not better than the oracle's (it cannot act
/// before the first sample shows the attack).
#[test]
fn ppo_case1_margin_against_baseline_and_oracle() {
    let m = |mode| run(&Scenario::case1(mode), None, |_| {}).expect("runs").metrics.min_margin;
    let (ppo, base, oracle) = (m(DefenderMode::Ppo), m(DefenderMode::Baseline), m(DefenderMode::Oracle));
    assert!(ppo >= base - 0.05, "PPO {ppo} vs baseline {base}");
    assert!(ppo <= oracle + 1e-9, "PPO {ppo} vs oracle {oracle}");
}
