//! Training the CAEV defender end to end (`caev train` without `--pendulum`): PPO with
//! checkpoint selection on a validation set, the exported policy re-read by the core, the
//! evaluation of every defender on the fixed evaluation set, Case 1, the summary and the report.

use crate::agent::Agent;
use crate::cli::on_update;
use crate::config::TrainConfig;
use crate::env::CaevEnv;
use crate::episodes::{evaluation_specs, validation_specs, EpisodeSpec};
use crate::export::{policy_json, policy_text};
use crate::plot::moving_average;
use crate::ppo::{train, Outcome};
use crate::rng::{Stream, StreamId};
use anyhow::{Context, Result};
use caev_core::policy::Policy;
use caev_core::scenario::{run as run_scenario, Scenario};
use caev_core::{Defender, DefenderMode, Params};
use indicatif::ProgressBar;
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::Instant;

/// Result of a CAEV training run.
pub struct CaevResult {
    pub outcome: Outcome,
    pub wall_s: f64,
    pub policy: Policy,
    pub policy_text: String,
    pub summary: Value,
    pub report: String,
}

/// One defender's scores over the fixed evaluation set (means per episode).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct EvalRow {
    pub defender: &'static str,
    /// The paper's reward per episode (max 3000 for 300 steps).
    pub paper_reward: f64,
    pub max_abs_e_m: f64,
    pub unsafe_time_s: f64,
    pub min_margin_m: f64,
    /// Mean |u_k − u_{k−1}| per agent step [m/s²] (chattering).
    pub mean_abs_du: f64,
    /// Mean |u_RL| per agent step in the attack-free episodes [m/s²] (needless action).
    pub nominal_mean_abs_u: f64,
    /// Mean over episodes of the peak |I| [A].
    pub mean_peak_current: f64,
}

/// Each defender (PPO, off, baseline, oracle) on a fixed list of episodes.
pub fn evaluate_defenders(cfg: &TrainConfig, agent: &Agent, specs: &[EpisodeSpec]) -> Vec<EvalRow> {
    let n = specs.len() as f64;
    let score = |name: &'static str, builtin: Option<DefenderMode>| {
        let mut env = CaevEnv::fixed(cfg.env.clone(), Params::default(), specs.to_vec(), builtin);
        let mut row = EvalRow {
            defender: name,
            paper_reward: 0.0,
            max_abs_e_m: 0.0,
            unsafe_time_s: 0.0,
            min_margin_m: 0.0,
            mean_abs_du: 0.0,
            nominal_mean_abs_u: 0.0,
            mean_peak_current: 0.0,
        };
        let steps = cfg.env.episode_steps as f64;
        let n_nominal = specs.iter().filter(|s| s.is_nominal()).count().max(1) as f64;
        for spec in specs {
            row.paper_reward += env.run_episode(&|o| agent.act_deterministic(o)) / n;
            row.mean_abs_du += env.action_variation / steps / n;
            row.mean_peak_current += env.peak_current / n;
            if spec.is_nominal() {
                row.nominal_mean_abs_u += env.action_effort / steps / n_nominal;
            }
            if let Some(m) = env.metrics() {
                row.max_abs_e_m += m.max_abs_e / n;
                row.unsafe_time_s += m.unsafe_time / n;
                row.min_margin_m += m.min_margin / n;
            }
        }
        row
    };
    let mut rows = vec![score("ppo", None)];
    for mode in [DefenderMode::Off, DefenderMode::Baseline, DefenderMode::Oracle] {
        rows.push(score(mode.name(), Some(mode)));
    }
    rows
}

/// Case 1 (US06, Δa = 10, ΔI = −2 A from t = 0, 600 s) through the core for a defender.
pub fn case1_metrics(mode: DefenderMode, policy: Option<Arc<dyn Defender>>) -> Result<Value> {
    let sc = Scenario::case1(mode);
    let r = run_scenario(&sc, policy, |_| {})?;
    let m = r.metrics;
    Ok(json!({
        "defender": mode.name(),
        "min_margin_m": m.min_margin,
        "max_abs_e_m": m.max_abs_e,
        "unsafe_time_s": m.unsafe_time,
        "collision": m.collision,
        "paper_reward": m.reward,
        "agent_steps": m.agent_steps,
        "error": r.error.map(|e| e.to_string()),
    }))
}

/// Train the CAEV defender, export and re-validate the policy, evaluate it: [`select`] (PPO
/// with checkpoint selection), evaluation, [`export`], [`case1`], then the summary and the
/// report text.
pub fn train_caev(cfg: &TrainConfig, pb: ProgressBar) -> Result<CaevResult> {
    let t = select(cfg, pb);
    let eval = evaluate_defenders(cfg, &t.outcome.agent, &evaluation_specs());
    let val_rows = if t.validation.is_empty() {
        Vec::new()
    } else {
        evaluate_defenders(cfg, &t.outcome.agent, &t.validation)
    };
    let (policy_text, policy) = export(cfg, &t, &eval)?;
    let case1 = case1(&policy)?;
    let rewards: Vec<f64> = t.outcome.episodes.iter().map(|e| e.reward).collect();
    let last50 = moving_average(&rewards, 50).last().copied().unwrap_or(f64::NAN);
    let summary = json!({
        "config": cfg,
        "total_steps": t.outcome.total_steps,
        "episodes": t.outcome.episodes.len(),
        "wall_s": t.wall_s,
        "steps_per_s": t.outcome.total_steps as f64 / t.wall_s,
        "model_errors_in_training": t.model_errors,
        "last_model_error": t.last_model_error,
        "last50_mean_episode_reward": last50,
        "evaluation": eval,
        "eval_episodes": evaluation_specs().len(),
        "validation": val_rows,
        "validation_curve": t.curve,
        "selected_update": t.selected_update,
        "validation_score": t.selected_score,
        "case1": case1,
    });
    let report = report(&t, last50, &eval, &val_rows, &case1);
    Ok(CaevResult { outcome: t.outcome, wall_s: t.wall_s, policy, policy_text, summary, report })
}

/// A training run with its checkpoint selected.
struct Selected {
    /// The outcome, its agent the selected checkpoint's.
    outcome: Outcome,
    selected_update: usize,
    /// The selected checkpoint's validation score (none without a validation set).
    selected_score: Option<f64>,
    /// (update, validation score) of every checkpoint evaluated.
    curve: Vec<(usize, f64)>,
    validation: Vec<EpisodeSpec>,
    /// Wall time of the training [s].
    wall_s: f64,
    model_errors: usize,
    last_model_error: Option<String>,
}

/// PPO on the configured environments; every `select.every` updates (and after the last) the
/// deterministic policy is scored on the validation set and the best checkpoint kept (without
/// a validation set, the final weights).
fn select(cfg: &TrainConfig, pb: ProgressBar) -> Selected {
    let start = Instant::now();
    let mut env_rng = Stream::new(cfg.ppo.seed, StreamId::Env);
    let mut envs: Vec<CaevEnv> = (0..cfg.ppo.n_envs)
        .map(|_| CaevEnv::new(cfg.env.clone(), Params::default(), Stream::from_u64(env_rng.next_u64())))
        .collect();
    let validation = validation_specs(&cfg.env, cfg.select.episodes);
    let mut val_env = CaevEnv::fixed(cfg.env.clone(), Params::default(), validation.clone(), None);
    let n_updates = cfg.ppo.total_steps.div_ceil(cfg.ppo.n_envs * cfg.ppo.n_steps);
    // (update, validation score, agent) of the best checkpoint so far.
    let mut best: Option<(usize, f64, Agent)> = None;
    let mut curve: Vec<(usize, f64)> = Vec::new();
    let mut progress = on_update(&pb);
    let mut outcome = train(&cfg.ppo, &mut envs, |st, eps, agent| {
        progress(st, eps, agent);
        let last = st.update + 1 == n_updates;
        if validation.is_empty() || !((st.update + 1) % cfg.select.every == 0 || last) {
            return;
        }
        let score = validation_score(&mut val_env, agent, validation.len());
        curve.push((st.update, score));
        if best.as_ref().is_none_or(|b| score > b.1) {
            best = Some((st.update, score, agent.clone()));
        }
    });
    drop(progress);
    pb.finish_and_clear();
    let final_update = outcome.updates.len().saturating_sub(1);
    let (selected_update, selected_score) = match best {
        Some((u, s, agent)) => {
            outcome.agent = agent;
            (u, Some(s))
        }
        None => (final_update, None),
    };
    let wall_s = start.elapsed().as_secs_f64();
    let model_errors: usize = envs.iter().map(|e| e.model_errors).sum();
    let last_model_error = envs.iter().find_map(|e| e.last_error.clone());
    Selected {
        outcome,
        selected_update,
        selected_score,
        curve,
        validation,
        wall_s,
        model_errors,
        last_model_error,
    }
}

/// The selected agent as a `caev-ppo-policy` document with its provenance, re-read by the
/// core's validation: (text, policy).
fn export(cfg: &TrainConfig, t: &Selected, eval: &[EvalRow]) -> Result<(String, Policy)> {
    let outcome = &t.outcome;
    let provenance = json!({
        "trainer": format!("caev-train {}", env!("CARGO_PKG_VERSION")),
        "algorithm": "PPO (clipped surrogate, GAE), CleanRL/SB3 semantics",
        "seed": cfg.ppo.seed,
        "config": cfg,
        "total_steps": outcome.total_steps,
        "episodes": outcome.episodes.len(),
        "updates": outcome.updates.len(),
        "wall_s": t.wall_s,
        "date_utc": utc_now(),
        "final_log_std": outcome.agent.log_std,
        "selected_update": t.selected_update,
        "validation_score": t.selected_score,
        "validation_episodes": t.validation.len(),
        "eval_mean_paper_reward": eval.iter().map(|r| (r.defender.to_string(), json!(r.paper_reward))).collect::<serde_json::Map<_, _>>(),
    });
    let (a_min, a_max) = (Params::default().defender.a_min, Params::default().defender.a_max);
    let spec = cfg.env.structure_spec()?;
    let doc = policy_json(&outcome.agent, &spec, a_min, a_max, provenance);
    policy_text(&doc).context("the exported policy failed the core's validation")
}

/// Case 1 through the core with the built-in defenders and the trained policy (as `ppo`).
fn case1(policy: &Policy) -> Result<Vec<Value>> {
    let shared: Arc<dyn Defender> = Arc::new(policy.clone());
    Ok(vec![
        case1_metrics(DefenderMode::Off, None)?,
        case1_metrics(DefenderMode::Baseline, None)?,
        case1_metrics(DefenderMode::Oracle, None)?,
        {
            let mut v = case1_metrics(DefenderMode::Policy, Some(shared))?;
            v["defender"] = json!("ppo");
            v
        },
    ])
}

/// The report printed after training: throughput, the evaluation, the validation, Case 1.
fn report(t: &Selected, last50: f64, eval: &[EvalRow], val_rows: &[EvalRow], case1: &[Value]) -> String {
    let (outcome, wall_s, selected_update) = (&t.outcome, t.wall_s, t.selected_update);
    let mut report = format!(
        "trained {} steps ({} episodes) in {:.1} s ({:.0} steps/s); last-50 mean episode reward {:.0}\n\
         evaluation ({} fixed 30-s attacks; means per episode): defender | paper reward (max 3000) | max|e| m | unsafe s | min(d − d_r) m",
        outcome.total_steps,
        outcome.episodes.len(),
        wall_s,
        outcome.total_steps as f64 / wall_s,
        last50,
        evaluation_specs().len()
    );
    for r in eval {
        report += &format!(
            "\n  {:8} | {:9.1} | {:7.3} | {:6.2} | {:7.3}",
            r.defender, r.paper_reward, r.max_abs_e_m, r.unsafe_time_s, r.min_margin_m
        );
        if r.defender == "ppo" {
            report += &format!(
                " | mean |Δu| {:.3} m/s² per step, nominal mean |u| {:.3} m/s²",
                r.mean_abs_du, r.nominal_mean_abs_u
            );
        }
    }
    if !val_rows.is_empty() {
        report += &format!(
            "\nvalidation ({} episodes, checkpoint of update {selected_update}, score {:.1}): defender | paper reward | max|e| m | unsafe s | min(d − d_r) m | peak |I| A",
            t.validation.len(),
            t.selected_score.unwrap_or(f64::NAN)
        );
        for r in val_rows {
            report += &format!(
                "\n  {:8} | {:9.1} | {:7.3} | {:6.2} | {:7.3} | {:6.1}",
                r.defender,
                r.paper_reward,
                r.max_abs_e_m,
                r.unsafe_time_s,
                r.min_margin_m,
                r.mean_peak_current
            );
        }
    }
    report += "\nCase 1 (600 s): defender | min(d − d_r) m | max|e| m | unsafe s | paper reward";
    for c in case1 {
        report += &format!(
            "\n  {:8} | {:9.3} | {:8.3} | {:7.2} | {}",
            c["defender"].as_str().unwrap_or("?"),
            c["min_margin_m"].as_f64().unwrap_or(f64::NAN),
            c["max_abs_e_m"].as_f64().unwrap_or(f64::NAN),
            c["unsafe_time_s"].as_f64().unwrap_or(f64::NAN),
            c["paper_reward"]
        );
    }
    report
}

/// The checkpoint-selection score: mean over the validation episodes of the paper's reward
/// plus the learning shaping (what training maximises), with the deterministic policy.
pub fn validation_score(env: &mut CaevEnv, agent: &Agent, n: usize) -> f64 {
    let mut total = 0.0;
    for _ in 0..n {
        let (r, sh) = env.run_episode_shaped(&|o| agent.act_deterministic(o));
        total += r + sh;
    }
    total / n.max(1) as f64
}

/// Current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, no time-zone database).
fn utc_now() -> String {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}
