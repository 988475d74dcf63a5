//! `caev train`: train the PPO defender (or, with `--pendulum`, the Pendulum-v1 benchmark)
//! and write the reward curve (CSV + PNG), the policy file and a summary into `--out`.

use crate::agent::Agent;
use crate::config::{PpoConfig, TrainConfig};
use crate::defender::train_caev;
use crate::pendulum::{Pendulum, EPISODE_STEPS};
use crate::plot::{moving_average, reward_curve};
use crate::ppo::{evaluate, train, EpisodeRecord, Outcome, UpdateStats};
use crate::rng::{Stream, StreamId};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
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
    /// The defenders' study: train every seed of --seeds (reusing a seed folder of --out
    /// trained with the same configuration), choose checkpoint and seed on the validation
    /// set, and score every defender and ablation on the held-out test set (tables in --out;
    /// --policy-out receives the selected seed's policy).
    #[arg(long)]
    pub study: bool,
    /// Seeds of the study (comma-separated).
    #[arg(long, default_value = "1,2,3,4,5")]
    pub seeds: String,
    /// Write the first N episodes of the study's held-out test set as the FMU runs them (start
    /// values and the attack inputs per agent sample) to `--out`/fmu_episodes.json, and exit.
    #[arg(long, value_name = "N")]
    pub fmu_episodes: Option<usize>,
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
    cfg.ppo.total_steps = cfg.env.episodes.checked_mul(cfg.env.episode_steps).with_context(|| {
        format!(
            "env.episodes · env.episode_steps = {} · {} overflows (--episodes)",
            cfg.env.episodes, cfg.env.episode_steps
        )
    })?;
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
    if let Some(n) = args.fmu_episodes {
        let path = args.out.join("fmu_episodes.json");
        write_json(&path, &crate::study::fmu_episodes::document(&cfg, n)?)?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    if args.study {
        return crate::study::run(args, &cfg);
    }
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

pub(crate) fn progress_bar(total: usize, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(total as u64),
        if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
    );
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} steps {per_sec} eta {eta} {msg}") {
        pb.set_style(style);
    }
    pb
}

pub(crate) fn on_update(pb: &ProgressBar) -> impl FnMut(&UpdateStats, &[EpisodeRecord], &Agent) + '_ {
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

pub(crate) fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

pub(crate) fn write_json(path: &Path, v: &Value) -> Result<()> {
    write_text(path, &(serde_json::to_string_pretty(v)? + "\n"))
}

/// `<stem>.csv` (episode, total_steps, length, reward, moving average 50) and `<stem>.png`.
pub(crate) fn write_curve(dir: &Path, stem: &str, title: &str, eps: &[EpisodeRecord]) -> Result<()> {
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
