//! `caev train`: train the PPO defender (or, with `--pendulum`, the Pendulum-v1 benchmark)
//! and write the reward curve (CSV + PNG), the policy file and a summary into `--out`.

use crate::config::{PpoConfig, TrainConfig};
use crate::env::{CaevEnv, EpisodeSpec};
use crate::export::{policy_json, policy_text};
use crate::pendulum::{Pendulum, EPISODE_STEPS};
use crate::plot::{moving_average, reward_curve};
use crate::agent::Agent;
use crate::ppo::{evaluate, train, EpisodeRecord, Outcome, UpdateStats};
use crate::rng::{Stream, StreamId};
use anyhow::{bail, Context, Result};
use caev_core::policy::Policy;
use caev_core::scenario::{run as run_scenario, Scenario};
use caev_core::{Defender, DefenderMode, Params};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `caev train`.
#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    /// Configuration file (TOML, or JSON by extension) with `[ppo]` and `[env]` tables;
    /// fields left out take the preset's values' defaults (see caev_train::config).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Preset used without --config: `paper` (500 episodes × 300 agent steps, the paper's
    /// budget) or `recommended`.
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Train on Pendulum-v1 instead (the trainer's correctness benchmark; 100 k steps,
    /// 20 deterministic evaluation episodes).
    #[arg(long)]
    pub pendulum: bool,
    /// Override the seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the number of training episodes (CAEV).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Override the total agent steps (Pendulum).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/train")]
    pub out: PathBuf,
    /// Also write the policy file here (e.g. fmu-src/core/policy/ppo_defender.json).
    #[arg(long)]
    pub policy_out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Resolve the configuration from the arguments.
pub fn resolve_config(args: &TrainArgs) -> Result<TrainConfig> {
    let mut cfg = match &args.config {
        Some(p) => TrainConfig::load(p)?,
        None => match args.preset.as_str() {
            "paper" => TrainConfig::paper(),
            "recommended" => TrainConfig::recommended(),
            other => bail!("unknown preset `{other}` (allowed: paper, recommended)"),
        },
    };
    if let Some(s) = args.seed {
        cfg.ppo.seed = s;
    }
    if let Some(n) = args.episodes {
        cfg.env.episodes = n;
    }
    // The CAEV budget is counted in episodes: total_steps follows env.episodes.
    cfg.ppo.total_steps = cfg.env.episodes * cfg.env.episode_steps;
    cfg.validate()?;
    Ok(cfg)
}

/// Entry point of `caev train`.
pub fn run(args: &TrainArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    if args.pendulum {
        let mut cfg = PpoConfig::pendulum();
        if let Some(s) = args.seed {
            cfg.seed = s;
        }
        if let Some(n) = args.steps {
            cfg.total_steps = n;
        }
        cfg.validate()?;
        let r = pendulum_benchmark(&cfg, progress_bar(cfg.total_steps, args.quiet))?;
        write_curve(&args.out, "pendulum", "Pendulum-v1 — PPO training episodes", &r.outcome.episodes)?;
        let summary = json!({
            "benchmark": "Pendulum-v1",
            "config": cfg,
            "total_steps": r.outcome.total_steps,
            "wall_s": r.wall_s,
            "eval_episodes": r.eval_returns.len(),
            "eval_mean_return": r.mean,
            "eval_std_return": r.std,
            "threshold": -250.0,
            "passed": r.mean >= -250.0,
        });
        write_json(&args.out.join("summary.json"), &summary)?;
        println!(
            "Pendulum-v1: {} steps in {:.1} s; mean return over {} deterministic episodes: {:.1} ± {:.1} (threshold −250: {})",
            r.outcome.total_steps,
            r.wall_s,
            r.eval_returns.len(),
            r.mean,
            r.std,
            if r.mean >= -250.0 { "pass" } else { "FAIL" }
        );
        return Ok(());
    }

    let cfg = resolve_config(args)?;
    write_text(
        &args.out.join("config.toml"),
        &toml::to_string(&cfg).context("serialising the configuration")?,
    )?;
    let r = train_caev(&cfg, progress_bar(cfg.ppo.total_steps, args.quiet))?;
    write_curve(
        &args.out,
        "reward_curve",
        "CAEV defender — PPO training (paper's reward per episode)",
        &r.outcome.episodes,
    )?;
    write_text(&args.out.join("ppo_defender.json"), &r.policy_text)?;
    if let Some(p) = &args.policy_out {
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        write_text(p, &r.policy_text)?;
    }
    write_json(&args.out.join("summary.json"), &r.summary)?;
    println!("{}", r.report);
    Ok(())
}

fn progress_bar(total: usize, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(total as u64),
        if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
    );
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} steps {per_sec} eta {eta} {msg}") {
        pb.set_style(style);
    }
    pb
}

fn on_update(pb: &ProgressBar) -> impl FnMut(&UpdateStats, &[EpisodeRecord], &Agent) + '_ {
    move |st, eps, _| {
        pb.set_position(st.total_steps as u64);
        let last: Vec<f64> = eps.iter().rev().take(10).map(|e| e.reward).collect();
        if !last.is_empty() {
            let m = last.iter().sum::<f64>() / last.len() as f64;
            pb.set_message(format!("ep {} reward(10) {m:.0} σ {:.2}", eps.len(), st.std));
        }
    }
}

/// Result of the Pendulum benchmark.
pub struct PendulumResult {
    pub outcome: Outcome,
    pub wall_s: f64,
    pub eval_returns: Vec<f64>,
    pub mean: f64,
    pub std: f64,
}

/// Train on Pendulum-v1 and evaluate 20 deterministic episodes (own seeded stream).
pub fn pendulum_benchmark(cfg: &PpoConfig, pb: ProgressBar) -> Result<PendulumResult> {
    let start = Instant::now();
    let mut env_rng = Stream::new(cfg.seed, StreamId::Env);
    let mut envs: Vec<Pendulum> =
        (0..cfg.n_envs).map(|_| Pendulum::new(Stream::from_u64(env_rng.next_u64()))).collect();
    let outcome = train(cfg, &mut envs, on_update(&pb));
    pb.finish_and_clear();
    let wall_s = start.elapsed().as_secs_f64();
    let mut eval_env = Pendulum::new(Stream::new(cfg.seed, StreamId::Eval));
    let eval_returns = evaluate(&outcome.agent, &mut eval_env, 20, EPISODE_STEPS);
    let (mean, std) = mean_std(&eval_returns);
    Ok(PendulumResult { outcome, wall_s, eval_returns, mean, std })
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt())
}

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

/// Train the CAEV defender, export and re-validate the policy, evaluate it.
pub fn train_caev(cfg: &TrainConfig, pb: ProgressBar) -> Result<CaevResult> {
    let start = Instant::now();
    let mut env_rng = Stream::new(cfg.ppo.seed, StreamId::Env);
    let mut envs: Vec<CaevEnv> = (0..cfg.ppo.n_envs)
        .map(|_| CaevEnv::new(cfg.env.clone(), Params::default(), Stream::from_u64(env_rng.next_u64())))
        .collect();
    let validation = CaevEnv::validation_specs(&cfg.env, cfg.select.episodes);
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

    let eval = evaluate_defenders(cfg, &outcome.agent, &CaevEnv::evaluation_specs());
    let val_rows =
        if validation.is_empty() { Vec::new() } else { evaluate_defenders(cfg, &outcome.agent, &validation) };
    let rewards: Vec<f64> = outcome.episodes.iter().map(|e| e.reward).collect();
    let last50 = moving_average(&rewards, 50).last().copied().unwrap_or(f64::NAN);
    let provenance = json!({
        "trainer": format!("caev-train {}", env!("CARGO_PKG_VERSION")),
        "algorithm": "PPO (clipped surrogate, GAE), CleanRL/SB3 semantics",
        "seed": cfg.ppo.seed,
        "config": cfg,
        "total_steps": outcome.total_steps,
        "episodes": outcome.episodes.len(),
        "updates": outcome.updates.len(),
        "wall_s": wall_s,
        "date_utc": utc_now(),
        "final_log_std": outcome.agent.log_std,
        "selected_update": selected_update,
        "validation_score": selected_score,
        "validation_episodes": validation.len(),
        "eval_mean_paper_reward": eval.iter().map(|r| (r.defender.to_string(), json!(r.paper_reward))).collect::<serde_json::Map<_, _>>(),
    });
    let (a_min, a_max) = (Params::default().defender.a_min, Params::default().defender.a_max);
    let spec = cfg.env.structure_spec()?;
    let doc = policy_json(&outcome.agent, &spec, a_min, a_max, provenance);
    let (policy_text, policy) =
        policy_text(&doc).context("the exported policy failed the core's validation")?;

    let shared: Arc<dyn Defender> = Arc::new(policy.clone());
    let case1 = vec![
        case1_metrics(DefenderMode::Off, None)?,
        case1_metrics(DefenderMode::Baseline, None)?,
        case1_metrics(DefenderMode::Oracle, None)?,
        {
            let mut v = case1_metrics(DefenderMode::Policy, Some(shared))?;
            v["defender"] = json!("ppo");
            v
        },
    ];
    let summary = json!({
        "config": cfg,
        "total_steps": outcome.total_steps,
        "episodes": outcome.episodes.len(),
        "wall_s": wall_s,
        "steps_per_s": outcome.total_steps as f64 / wall_s,
        "model_errors_in_training": model_errors,
        "last_model_error": last_model_error,
        "last50_mean_episode_reward": last50,
        "evaluation": eval,
        "eval_episodes": CaevEnv::evaluation_specs().len(),
        "validation": val_rows,
        "validation_curve": curve,
        "selected_update": selected_update,
        "validation_score": selected_score,
        "case1": case1,
    });
    let mut report = format!(
        "trained {} steps ({} episodes) in {:.1} s ({:.0} steps/s); last-50 mean episode reward {:.0}\n\
         evaluation ({} fixed 30-s attacks; means per episode): defender | paper reward (max 3000) | max|e| m | unsafe s | min(d − d_r) m",
        outcome.total_steps,
        outcome.episodes.len(),
        wall_s,
        outcome.total_steps as f64 / wall_s,
        last50,
        CaevEnv::evaluation_specs().len()
    );
    for r in &eval {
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
            validation.len(),
            selected_score.unwrap_or(f64::NAN)
        );
        for r in &val_rows {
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
    for c in &case1 {
        report += &format!(
            "\n  {:8} | {:9.3} | {:8.3} | {:7.2} | {}",
            c["defender"].as_str().unwrap_or("?"),
            c["min_margin_m"].as_f64().unwrap_or(f64::NAN),
            c["max_abs_e_m"].as_f64().unwrap_or(f64::NAN),
            c["unsafe_time_s"].as_f64().unwrap_or(f64::NAN),
            c["paper_reward"]
        );
    }
    Ok(CaevResult { outcome, wall_s, policy, policy_text, summary, report })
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

fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

fn write_json(path: &Path, v: &Value) -> Result<()> {
    write_text(path, &(serde_json::to_string_pretty(v)? + "\n"))
}

/// `<stem>.csv` (episode, total_steps, length, reward, moving average 50) and `<stem>.png`.
fn write_curve(dir: &Path, stem: &str, title: &str, eps: &[EpisodeRecord]) -> Result<()> {
    let rewards: Vec<f64> = eps.iter().map(|e| e.reward).collect();
    let ma = moving_average(&rewards, 50);
    let path = dir.join(format!("{stem}.csv"));
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    writeln!(f, "episode,total_steps,length,reward,reward_ma50")?;
    for (e, m) in eps.iter().zip(&ma) {
        writeln!(f, "{},{},{},{},{}", e.episode, e.total_steps, e.length, e.reward, m)?;
    }
    f.flush()?;
    reward_curve(&dir.join(format!("{stem}.png")), title, &rewards, 50).map_err(anyhow::Error::msg)?;
    Ok(())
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
