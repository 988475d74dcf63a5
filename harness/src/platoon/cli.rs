//! `caev platoon`: write a platoon as an SSP package and run it with the master.

use super::system::{self, Follower, Platoon};
use super::{figures, study};
use crate::importer::{Fmu, VarType};
use crate::ssp::master::{Loaded, Options, Source};
use crate::ssp::Value;
use crate::{limits, modes};
use anyhow::{bail, Context, Result};
use caev_core::leader::LeaderProfile;
use caev_core::scenario::Scenario;
use caev_core::{param, DefenderMode};
use std::path::{Path, PathBuf};

/// Options of `caev platoon`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlatoonArgs {
    /// Output folder: platoon.ssp, follower<i>.csv, summary.csv/.md, gaps.png, e_heatmap.png.
    #[arg(long, default_value = "out/platoon")]
    pub out: PathBuf,
    /// Number of followers N.
    #[arg(short = 'n', long = "followers", default_value_t = 8)]
    pub followers: usize,
    /// The lead vehicle's drive cycle (or the constant leader).
    #[arg(long, default_value = "us06", ignore_case = true, value_parser = modes::value_parser(modes::built_in))]
    pub cycle: LeaderProfile,
    /// Attack on follower I (repeatable; several followers at once): `I=DA,DI[@T]` (constant
    /// Δa [m/s²], ΔI [A]), `I=CH:V[,CH:V…][@T]` (constant values on any attack input, e.g.
    /// `2=delta_w:1.5,delta_kp:0.5@30`: delta_a, delta_i, delta_w, delta_v, delta_kp, delta_kd,
    /// delta_h, loss, delay) or `I=FILE` (a scenario file whose attack profiles are steps from
    /// t = 0). The attack starts at T [s] (default 0): the same T on several followers is a
    /// coordinated attack, different T a staggered one.
    #[arg(long = "attack")]
    pub attacks: Vec<String>,
    /// Congestion: follower 1 follows a stop-and-go leader `V,P` (speed V·(1 − cos 2πt/P)/2 [m/s],
    /// from standstill to V and back every P seconds) instead of --cycle.
    #[arg(long = "stop-and-go")]
    pub stop_and_go: Option<String>,
    /// Defender (repeatable): `MODE` for every follower, or `I=MODE` for follower I
    /// (off, baseline, oracle, ppo, ppo_paper).
    #[arg(long = "defender")]
    pub defenders: Vec<String>,
    /// Parameter binding on every follower (repeatable): `NAME=VALUE`, e.g. `cacc.kp=0.5`.
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// Stop time [s].
    #[arg(long, default_value_t = 600.0)]
    pub stop_time: f64,
    /// Communication step [s].
    #[arg(long, default_value_t = 0.01)]
    pub step: f64,
    /// The FMU to package.
    #[arg(long, default_value = "dist/SecureCaev.fmu")]
    pub fmu: PathBuf,
    /// Run this existing package (.ssp or .ssd) instead of writing one.
    #[arg(long)]
    pub run: Option<PathBuf>,
    /// Only write the package.
    #[arg(long)]
    pub write_only: bool,
    /// Write every n-th communication point to the CSVs and figures.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
    /// Step the instances one after the other on one thread (default: rayon's threads).
    #[arg(long)]
    pub serial: bool,
    /// Skip the per-follower CSVs and the figures (timing runs).
    #[arg(long)]
    pub no_signals: bool,
    /// Run the string-stability study of `caev reproduce` instead (platoon of 8 on US06,
    /// attack on follower 1, every defender): study.md, figures and packages in --out.
    #[arg(long)]
    pub study: bool,
}

fn parse_defender(s: &str) -> Result<DefenderMode> {
    Ok(modes::parse(s, "defender", modes::unattended)?)
}

fn follower_index(s: &str, n: usize, opt: &str) -> Result<usize> {
    let i: usize =
        s.trim().parse().with_context(|| format!("{opt} `{s}`: the follower index must be 1..{n}"))?;
    if i == 0 || i > n {
        bail!("{opt}: follower {i} is not in the platoon (1..{n})");
    }
    Ok(i)
}

/// The sizes the options ask for, bounded before anything is opened or allocated.
fn check_sizes(args: &PlatoonArgs) -> Result<()> {
    let n = args.followers;
    if n > limits::MAX_FOLLOWERS {
        bail!("--followers {n}: at most {} (one FMU instance each)", limits::MAX_FOLLOWERS);
    }
    if args.every == 0 {
        bail!("--every 0: must be >= 1 (write every n-th communication point)");
    }
    limits::check_step("--step", args.step).map_err(anyhow::Error::msg)?;
    if !(args.stop_time.is_finite() && args.stop_time > 0.0) {
        bail!("--stop-time {:?}: must be finite and > 0 s", args.stop_time);
    }
    limits::check_run("--stop-time/--step/--every", args.stop_time, args.step, args.every)
        .map_err(anyhow::Error::msg)
}

/// The platoon the options describe; `fmu` gives the types of `--set` variables.
pub fn platoon_from(args: &PlatoonArgs, fmu: &Fmu) -> Result<Platoon> {
    let n = args.followers;
    if n == 0 {
        bail!("--followers 0: a platoon needs at least one follower");
    }
    check_sizes(args)?;
    let mut followers = vec![Follower::default(); n];
    for d in &args.defenders {
        match d.split_once('=') {
            Some((i, m)) => followers[follower_index(i, n, "--defender")? - 1].defender = parse_defender(m)?,
            None => {
                let m = parse_defender(d)?;
                followers.iter_mut().for_each(|f| f.defender = m);
            }
        }
    }
    for a in &args.attacks {
        let Some((i, what)) = a.split_once('=') else {
            bail!("--attack `{a}`: expected I=DA,DI[@T], I=CH:V[,CH:V…][@T] or I=FILE");
        };
        let f = &mut followers[follower_index(i, n, "--attack")? - 1];
        if !f.attack().is_empty() {
            bail!(
                "--attack `{a}`: follower {} is attacked twice (give all its channels in one --attack)",
                i.trim()
            );
        }
        parse_attack(a, what, f)?;
    }
    let stop_and_go = args.stop_and_go.as_deref().map(parse_stop_and_go).transpose()?;
    for s in &args.sets {
        let Some((name, v)) = s.split_once('=') else { bail!("--set `{s}`: expected NAME=VALUE") };
        let var = fmu.variable(name.trim())?;
        let x: f64 = v.trim().parse().with_context(|| format!("--set `{s}`: `{v}` is not a number"))?;
        let value = match var.kind {
            VarType::Real => Value::Real(x),
            VarType::Integer | VarType::Enumeration if x.fract() == 0.0 => Value::Integer(x as i64),
            VarType::Boolean => Value::Boolean(x != 0.0),
            other => bail!("--set `{s}`: `{name}` is {other:?}; give it a value of that type"),
        };
        for f in &mut followers {
            f.params.push((name.trim().to_string(), value));
        }
    }
    Ok(Platoon { cycle: args.cycle, followers, stop_time: args.stop_time, step: args.step, stop_and_go })
}

fn number(a: &str, name: &str, v: &str) -> Result<f64> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .with_context(|| format!("--attack `{a}`: {name} = `{v}` is not a finite number"))
}

/// One `--attack` value after `I=` into follower `f`.
fn parse_attack(a: &str, what: &str, f: &mut Follower) -> Result<()> {
    let (what, onset) = match what.rsplit_once('@') {
        Some((w, t)) => {
            let t = number(a, "the onset", t)?;
            if t < 0.0 {
                bail!("--attack `{a}`: the onset {t} s must be ≥ 0");
            }
            (w, t)
        }
        None => (what, 0.0),
    };
    f.onset = onset;
    if what.contains(':') {
        for part in what.split(',') {
            let Some((ch, v)) = part.split_once(':') else {
                bail!("--attack `{a}`: `{part}` is not CH:V");
            };
            let Some(input) = system::attack_input(ch.trim()) else {
                let names: Vec<&str> = caev_core::inputs::inputs()
                    .iter()
                    .filter_map(|i| i.name.strip_prefix("attack."))
                    .collect();
                bail!(
                    "--attack `{a}`: `{}` is not an attack input (allowed: {})",
                    ch.trim(),
                    names.join(", ")
                );
            };
            let v = number(a, input.name, v)?;
            match input.name {
                caev_core::inputs::DELTA_A => f.delta_a = v,
                caev_core::inputs::DELTA_I => f.delta_i = v,
                name => f.channels.push((name, v)),
            }
        }
        return Ok(());
    }
    let (da, di) = match what.split_once(',') {
        Some((x, y)) => (number(a, "Δa", x)?, number(a, "ΔI", y)?),
        None if onset == 0.0 => {
            let sc = Scenario::load(Path::new(what))?;
            system::constant_attack(&sc, what)?
        }
        None => {
            bail!("--attack `{a}`: a scenario file carries its own onsets (steps from t = 0 here); drop `@T`")
        }
    };
    f.delta_a = da;
    f.delta_i = di;
    Ok(())
}

/// `--stop-and-go V,P`.
fn parse_stop_and_go(s: &str) -> Result<system::StopAndGo> {
    let bad = || format!("--stop-and-go `{s}`: expected V,P (top speed in (0, 60] m/s, period ≥ 1 s)");
    let (v, p) = s.split_once(',').with_context(bad)?;
    let (v, p): (f64, f64) = (v.trim().parse().with_context(bad)?, p.trim().parse().with_context(bad)?);
    if !(v > 0.0 && v <= 60.0 && p >= 1.0 && p.is_finite()) {
        bail!(bad());
    }
    Ok(system::StopAndGo { top_speed: v, period: p })
}

/// Run a package with the master into `out` (with the master's `sources`: [`Platoon::sources`])
/// and print the summary; returns whether it completed.
pub fn run_package(
    ssp_path: &Path,
    sources: &[Source],
    out: &Path,
    every: usize,
    serial: bool,
    signals: bool,
) -> Result<bool> {
    let loaded = Loaded::open(ssp_path)?;
    let sys = &loaded.package.system;
    let opts = Options {
        start: sys.start_time,
        stop: sys.stop_time.context("the package's DefaultExperiment has no stopTime")?,
        step: sys.step_size.context("the package names no step (osp:FixedStepAlgorithm baseStepSize)")?,
        parallel: !serial,
    };
    let t0 = std::time::Instant::now();
    let run = study::run_driven(&loaded, &opts, sources, signals.then_some(out), every)?;
    let wall = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let md = study::summary_markdown(&run);
    std::fs::write(out.join("summary.md"), &md).with_context(|| format!("{}: write", out.display()))?;
    std::fs::write(out.join("summary.csv"), study::summary_csv(&run))
        .with_context(|| format!("{}: write", out.display()))?;
    println!(
        "{}: {} instances, {} steps of {} s to t = {} s in {wall:.2} s wall\n",
        ssp_path.display(),
        sys.components.len(),
        run.outcome.steps,
        opts.step,
        run.outcome.end_time
    );
    print!("{md}");
    if signals {
        // The figure shades d < d_r of follower 1 (a platoon from `caev platoon` has one d_r).
        let dr = loaded.real_parameter(0, param!(cacc.dr)).unwrap_or(0.0);
        figures::gaps(&out.join("gaps.png"), "platoon: every follower's gap", &run, dr)?;
        figures::heat_map(&out.join("e_heatmap.png"), "spacing error e_i(t)", &run)?;
        println!("signals, summary and figures in {}", out.display());
    }
    Ok(run.outcome.error.is_none())
}

/// The command.
pub fn main(args: &PlatoonArgs) -> Result<bool> {
    if args.run.is_none() && !args.study {
        check_sizes(args)?;
    } else if args.every == 0 {
        bail!("--every 0: must be >= 1 (write every n-th communication point)");
    }
    if args.study {
        let t0 = std::time::Instant::now();
        let md = super::string_stability::section(&args.fmu, &args.out)?;
        let p = args.out.join("study.md");
        std::fs::write(&p, &md).with_context(|| format!("{}: write", p.display()))?;
        print!("{md}");
        println!("\nstudy written to {} ({:.1} s)", p.display(), t0.elapsed().as_secs_f64());
        return Ok(true);
    }
    let (ssp_path, sources) = match &args.run {
        Some(p) => (p.clone(), Vec::new()),
        None => {
            let fmu = Fmu::open(&args.fmu)?;
            let platoon = platoon_from(args, &fmu)?;
            let sources = platoon.sources();
            if args.write_only && !sources.is_empty() {
                bail!(
                    "--write-only: an attack with an onset after 0 and a stop-and-go leader are fed by the master \
                     during the run; an SSP 1.0 package cannot carry them (give onsets of 0 and a --cycle)"
                );
            }
            let p = args.out.join("platoon.ssp");
            platoon.write_package(&args.fmu, &p)?;
            println!("wrote {}", p.display());
            for s in &sources {
                println!(
                    "  fed by the master (not in the package): {}.{}",
                    system::instance(s.component + 1),
                    s.input
                );
            }
            (p, sources)
        }
    };
    if args.write_only {
        return Ok(true);
    }
    run_package(&ssp_path, &sources, &args.out, args.every, args.serial, !args.no_signals)
}
