//! `caev train --study`: train every seed, choose checkpoint and seed on the validation set,
//! tune the linear ablation there, and score every defender on the held-out test set
//! ([`crate::episodes::test_set`]) with paired differences against the baseline.
//!
//! Writes into `--out`: `seed_<S>/` per seed (learning curve and validation curve as CSV and
//! PNG, summary, policy, configuration), `ablation_no_base/` (the same for the policy without
//! the baseline base), and the tables `seeds.md`, `linear_grid.csv`, `test_summary.md`/`.csv`,
//! `paired.md`/`.csv`, `per_episode.csv`, `targets.md`, and `PROVENANCE.md`. A seed whose
//! folder already holds a policy trained with the same configuration is not trained again, so
//! the command can be rerun to refresh the tables alone.

pub mod fmu_episodes;
pub mod mismatch;
pub mod quiet;
pub mod tables;

use crate::agent::Agent;
use crate::cli::{progress_bar, write_curve, write_json, write_text, TrainArgs};
use crate::config::TrainConfig;
use crate::defender::train_caev;
use crate::episodes::{self, params_for, reward, EpisodeMetrics, EpisodeSpec, MetricsAcc};
use crate::export::{policy_json, policy_text};
use crate::plot::reward_curve;
use crate::rng::{Stream, StreamId};
use anyhow::{bail, Context, Result};
use caev_core::policy::{baseline_increment, Base, Policy};
use caev_core::{Defender, DefenderMode, Inputs, Model, Observation, Params};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// The baseline plus a linear term on the residual: `u_k = u_{k−1} + b(o) − k·r_v` (the
/// incremental structure with a hand-tuned "network"; odd in the residuals, so exactly
/// u_{k−1} at zero residual).
#[derive(Debug, Clone, Copy)]
pub struct LinearOnBaseline {
    pub k: f64,
}

impl Defender for LinearOnBaseline {
    fn act(&self, o: &Observation) -> f64 {
        o.u_prev + baseline_increment(o) - self.k * o.r_v
    }
    fn quiet_action(&self, o: &Observation) -> Option<f64> {
        Some(o.u_prev)
    }
}

/// A defender under study.
#[derive(Debug, Clone)]
pub enum Who {
    Builtin(DefenderMode),
    Custom(Arc<dyn Defender>),
    /// The oracle with an exact model of the plant (knows the attack and the plant): what a
    /// canceller of the attack can reach at best.
    ExactOracle,
    /// No defender and the attack removed: the mismatched plant's own tracking error, the
    /// floor of any canceller of the attack.
    AttackFree,
}

/// A named defender.
#[derive(Debug, Clone)]
pub struct Contender {
    pub name: String,
    pub who: Who,
}

impl Contender {
    pub fn builtin(mode: DefenderMode) -> Contender {
        Contender { name: mode.name().into(), who: Who::Builtin(mode) }
    }
    pub fn custom(name: &str, d: Arc<dyn Defender>) -> Contender {
        Contender { name: name.into(), who: Who::Custom(d) }
    }
}

/// The model parameters the study runs episode `ep` with (before the defender is chosen):
/// the environment's settings (agent sample, the voltage window flagged instead of stopping)
/// and [`params_for`] the episode.
pub fn episode_params(cfg: &TrainConfig, ep: &EpisodeSpec) -> Params {
    let mut base = Params::default();
    base.defender.sample_time = cfg.env.sample_time;
    base.solver.voltage_window = caev_core::model::WindowPolicy::Warn;
    params_for(&base, ep, cfg.env.threshold)
}

/// Run one episode with a defender through the core: its metrics, the learning shaping
/// summed (as the environment computes it), and whether the model stopped early (the
/// remaining steps then count as |e| > 1 m for the paper's reward).
pub fn run_episode(cfg: &TrainConfig, ep: &EpisodeSpec, who: &Who) -> Result<(EpisodeMetrics, f64, bool)> {
    let env = &cfg.env;
    let ts = env.sample_time;
    let mut p = episode_params(cfg, ep);
    let mut m = match who {
        Who::Builtin(mode) => {
            p.defender.mode = *mode;
            Model::new(p)
        }
        Who::Custom(d) => {
            p.defender.mode = DefenderMode::Policy;
            Model::with_defender(p, d.clone())
        }
        Who::ExactOracle => {
            p.defender.mode = DefenderMode::Oracle;
            p.nominal = caev_core::nominal::NominalParams::of_plant(&p);
            Model::new(p)
        }
        Who::AttackFree => {
            p.defender.mode = DefenderMode::Off;
            Model::new(p)
        }
    }
    .with_context(|| format!("episode {ep:?}"))?;
    let c = &p.cacc;
    let mut acc = MetricsAcc::new(ts);
    let (mut shaping, mut u_prev, mut stopped) = (0.0, 0.0, false);
    for k in 0..env.episode_steps {
        let inputs =
            if matches!(who, Who::AttackFree) { Inputs::default() } else { ep.attack.inputs(k as f64 * ts) };
        let step = m.set_inputs(inputs).and_then(|_| m.advance_to((k + 1) as f64 * ts));
        match step.and_then(|_| m.outputs()) {
            Ok(o) => {
                acc.push(o.e, o.u_rl);
                let margin = o.d - (c.dr + c.h * o.w);
                shaping += reward::shaping(env, o.e, margin, o.u_rl, o.u_rl - u_prev);
                u_prev = o.u_rl;
            }
            Err(_) => {
                stopped = true;
                for _ in k..env.episode_steps {
                    acc.push(f64::INFINITY, 0.0);
                }
                break;
            }
        }
    }
    Ok((acc.finish(m.metrics(), m.charge()), shaping, stopped))
}

/// The checkpoint criterion on a fixed list: mean paper reward + shaping per episode.
fn validation_score(cfg: &TrainConfig, specs: &[EpisodeSpec], who: &Who) -> Result<f64> {
    let mut total = 0.0;
    for ep in specs {
        let (m, shaping, _) = run_episode(cfg, ep, who)?;
        total += m.paper_reward + shaping;
    }
    Ok(total / specs.len().max(1) as f64)
}

/// The metrics the tables report: (column, unit, accessor, higher is better).
/// A table metric: column, unit, accessor, whether higher is better.
pub type Metric = (&'static str, &'static str, fn(&EpisodeMetrics) -> f64, bool);

pub const METRICS: [Metric; 9] = [
    ("∫e²", "m²·s", |m| m.ise, false),
    ("max |e|", "m", |m| m.max_abs_e, false),
    ("min(d − d_r)", "m", |m| m.min_margin, true),
    ("time d < d_r", "s", |m| m.unsafe_time, false),
    ("peak |I|", "A", |m| m.peak_current, false),
    ("mean |Δu|", "m/s²", |m| m.mean_abs_du, false),
    ("rms u_RL", "m/s²", |m| m.rms_u, false),
    ("charge", "Ah", |m| m.charge_ah, false),
    ("paper reward", "", |m| m.paper_reward, true),
];

/// Mean and 95 % confidence interval (normal, 1.96·sd/√n) of `v`.
pub fn mean_ci(v: &[f64]) -> (f64, f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let h = 1.96 * (var / n).sqrt();
    (m, m - h, m + h)
}

/// Train (or reuse) one seed into `dir`; returns its validation score and policy.
fn seed_run(cfg: &TrainConfig, dir: &Path, quiet: bool) -> Result<(f64, Policy)> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let config_text = toml::to_string(cfg).context("serialising the configuration")?;
    let policy_path = dir.join("ppo_defender.json");
    let summary_path = dir.join("summary.json");
    let same = std::fs::read_to_string(dir.join("config.toml")).is_ok_and(|t| t == config_text);
    if !(same && policy_path.exists() && summary_path.exists()) {
        let r = train_caev(cfg, progress_bar(cfg.ppo.total_steps, quiet))?;
        write_curve(
            dir,
            "reward_curve",
            "CAEV defender — PPO training (paper's reward per episode)",
            &r.outcome.episodes,
        )?;
        write_text(&policy_path, &r.policy_text)?;
        write_json(&summary_path, &r.summary)?;
        write_text(&dir.join("config.toml"), &config_text)?;
        let curve: Vec<(f64, f64)> = r.summary["validation_curve"]
            .as_array()
            .map(|a| a.iter().filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?))).collect())
            .unwrap_or_default();
        let mut csv = String::from("update,validation_score\n");
        for (u, s) in &curve {
            writeln!(csv, "{u},{s}")?;
        }
        write_text(&dir.join("validation_curve.csv"), &csv)?;
        let scores: Vec<f64> = curve.iter().map(|c| c.1).collect();
        reward_curve(
            &dir.join("validation_curve.png"),
            "Validation score per checkpoint (every 20th update)",
            &scores,
            1,
        )
        .map_err(anyhow::Error::msg)?;
        if !quiet {
            println!("{}: {}", dir.display(), r.report.lines().next().unwrap_or(""));
        }
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&summary_path)?)?;
    let score = summary["validation_score"].as_f64().unwrap_or(f64::NEG_INFINITY);
    let policy = Policy::from_json(&std::fs::read_to_string(&policy_path)?)
        .map_err(|e| anyhow::anyhow!("{}: {e}", policy_path.display()))?;
    Ok((score, policy))
}

/// The untrained network of `cfg` (the initial weights of `seed`), as a policy.
fn untrained(cfg: &TrainConfig, seed: u64) -> Result<Policy> {
    let spec = cfg.env.structure_spec()?;
    let p = Params::default();
    let mut agent =
        Agent::new(spec.features.len(), p.defender.a_max, &cfg.ppo, &mut Stream::new(seed, StreamId::Init));
    agent.mirror = spec.odd.clone();
    agent.clip = false;
    let doc = policy_json(
        &agent,
        &spec,
        p.defender.a_min,
        p.defender.a_max,
        serde_json::json!({"untrained": seed}),
    );
    Ok(policy_text(&doc).context("untrained policy")?.1)
}

/// Entry point of `caev train --study`.
pub fn run(args: &TrainArgs, cfg: &TrainConfig) -> Result<()> {
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let seeds: Vec<u64> = args
        .seeds
        .split(',')
        .map(|s| s.trim().parse::<u64>().with_context(|| format!("--seeds: `{s}` is not a seed")))
        .collect::<Result<_>>()?;
    if seeds.len() < 2 {
        bail!("--seeds: give at least two seeds (comma-separated)");
    }
    let started = std::time::Instant::now();
    // Seeds.
    let mut runs = Vec::new();
    for &s in &seeds {
        let mut c = cfg.clone();
        c.ppo.seed = s;
        let (score, policy) = seed_run(&c, &out.join(format!("seed_{s}")), args.quiet)?;
        runs.push((s, score, policy));
    }
    let best = runs.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|r| r.0).unwrap_or(seeds[0]);
    // The no-base ablation (first seed).
    let mut nb = cfg.clone();
    nb.ppo.seed = seeds[0];
    nb.env.base = Base::None;
    let (_, no_base) = seed_run(&nb, &out.join("ablation_no_base"), args.quiet)?;

    let validation = episodes::validation_specs(&cfg.env, cfg.select.episodes);
    // The linear ablation's gain on the validation set.
    let grid = [0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0];
    let mut grid_csv = String::from("k,validation_score\n");
    let mut best_k = (0.0, f64::NEG_INFINITY);
    for &k in &grid {
        let s = validation_score(cfg, &validation, &Who::Custom(Arc::new(LinearOnBaseline { k })))?;
        writeln!(grid_csv, "{k},{s}")?;
        if s > best_k.1 {
            best_k = (k, s);
        }
    }
    write_text(&out.join("linear_grid.csv"), &grid_csv)?;

    // Seeds table.
    let mut seeds_md = format!(
        "| seed | validation score (paper reward + shaping per episode, {} episodes) | selected |\n|---|---|---|\n",
        validation.len()
    );
    for (s, score, _) in &runs {
        writeln!(seeds_md, "| {s} | {score:.1} | {} |", if *s == best { "yes" } else { "" })?;
    }
    write_text(&out.join("seeds.md"), &seeds_md)?;
    if let Some(p) = &args.policy_out {
        std::fs::copy(out.join(format!("seed_{best}")).join("ppo_defender.json"), p)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }

    // The contenders on the test set.
    let mut contenders = vec![
        Contender::builtin(DefenderMode::Off),
        Contender::builtin(DefenderMode::Baseline),
        Contender::builtin(DefenderMode::Oracle),
        Contender { name: "oracle with the exact plant".into(), who: Who::ExactOracle },
        Contender { name: "floor: attack removed, no defender".into(), who: Who::AttackFree },
    ];
    let deployed = runs.iter().find(|r| r.0 == best).map(|r| r.2.clone()).context("selected seed")?;
    contenders.push(Contender::custom("ppo (selected seed)", Arc::new(deployed)));
    for (s, _, p) in &runs {
        contenders.push(Contender::custom(&format!("ppo seed {s}"), Arc::new(p.clone())));
    }
    contenders.push(Contender::custom(
        &format!("baseline − {}·r_v (linear)", best_k.0),
        Arc::new(LinearOnBaseline { k: best_k.0 }),
    ));
    contenders.push(Contender::custom("untrained net", Arc::new(untrained(cfg, seeds[0])?)));
    contenders.push(Contender::custom("no base", Arc::new(no_base)));
    contenders.push(Contender::builtin(DefenderMode::PpoPaper));
    // The policies trained on Δa and ΔI only (an earlier study of the same configuration
    // without the further surfaces, kept in `da_di_only/`): its seed best on its validation.
    let older = out.join("da_di_only");
    let mut best_old: Option<(f64, u64, Policy)> = None;
    for s in 1..=32u64 {
        let dir = older.join(format!("seed_{s}"));
        let (Ok(sum), Ok(pol)) = (
            std::fs::read_to_string(dir.join("summary.json")),
            std::fs::read_to_string(dir.join("ppo_defender.json")),
        ) else {
            continue;
        };
        let score = serde_json::from_str::<serde_json::Value>(&sum)?["validation_score"]
            .as_f64()
            .unwrap_or(f64::NEG_INFINITY);
        if best_old.as_ref().is_none_or(|b| score > b.0) {
            let p = Policy::from_json(&pol).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
            best_old = Some((score, s, p));
        }
    }
    if let Some((_, s, p)) = best_old {
        contenders.push(Contender::custom(&format!("ppo trained on Δa/ΔI only (seed {s})"), Arc::new(p)));
    }
    let previous = out.join("previous_ppo_defender.json");
    if previous.exists() {
        let p =
            Policy::from_json(&std::fs::read_to_string(&previous)?).map_err(|e| anyhow::anyhow!("{e}"))?;
        contenders.push(Contender::custom("previous ppo (exact-model training)", Arc::new(p)));
    }

    let test = episodes::test_set(&cfg.env, cfg.env.mismatch);
    let mut results: Vec<Vec<EpisodeMetrics>> = Vec::new();
    let mut stops = Vec::new();
    for c in &contenders {
        let mut v = Vec::new();
        let mut n_stop = 0;
        for ep in &test {
            let (m, _, stopped) = run_episode(cfg, ep, &c.who)?;
            n_stop += stopped as usize;
            v.push(m);
        }
        results.push(v);
        stops.push(n_stop);
    }
    let selected = contenders.iter().find(|c| c.name == "ppo (selected seed)").map(|c| c.who.clone());
    let Some(Who::Custom(selected)) = selected else { bail!("no selected policy") };
    let (quiet, detection) = quiet::write(out, selected, cfg.env.threshold)?;
    let seed_names: Vec<u64> = runs.iter().map(|r| r.0).collect();
    let [summary, paired, targets] =
        tables::write(out, cfg, &test, &contenders, &results, &stops, &seed_names)?;
    let core: Vec<Contender> = contenders
        .iter()
        .filter(|c| {
            ["off", "baseline", "oracle", "oracle with the exact plant", "ppo (selected seed)"]
                .contains(&c.name.as_str())
                || c.name.ends_with("(linear)")
        })
        .cloned()
        .collect();
    let mismatch = mismatch::write(out, cfg, &core)?;
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let argv: Vec<String> = std::env::args().collect();
    let prov = format!(
        "# Provenance\n\n- command: `caev {}`\n- commit: {commit}\n- seeds: {seeds:?} (selected on validation: {best})\n- linear gain k = {} (validation grid {grid:?})\n- validation set: {} episodes; test set: {} episodes (`caev_train::episodes::test_set`)\n- configuration: `seed_<S>/config.toml`\n- wall time of this run: {:.0} s\n",
        argv.iter().skip(1).cloned().collect::<Vec<_>>().join(" "),
        best_k.0,
        validation.len(),
        test.len(),
        started.elapsed().as_secs_f64()
    );
    write_text(&out.join("PROVENANCE.md"), &prov)?;
    let report = format!(
        "# Defenders on the held-out test set\n\nGenerated by `caev train --study` (`PROVENANCE.md`); every table is also a \
         file of this folder.\n\n## Targets\n\n{targets}\n## Test set\n\n{summary}\n## Paired differences\n\n{paired}\n\
         ## Seeds\n\n{seeds_md}\n## Linear ablation\n\nGain k of `baseline − k·r_v` on the validation set \
         (`linear_grid.csv`): k = {}.\n\n## Quiet without an attack\n\n{quiet}\n## Detection delay\n\n{detection}\n\
         ## Mismatch and aging\n\n{mismatch}",
        best_k.0
    );
    write_text(&out.join("report.md"), &report)?;
    println!("study written to {}", out.display());
    Ok(())
}
