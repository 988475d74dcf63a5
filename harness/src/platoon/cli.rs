//! `caev platoon`: write a platoon as an SSP package and run it with the master.

use super::system::{self, Follower, Platoon};
use super::{figures, study};
use crate::importer::{Fmu, VarType};
use crate::modes;
use crate::ssp::master::{Loaded, Options};
use crate::ssp::Value;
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
    /// Attack on follower I (repeatable): `I=DA,DI` (constant Δa [m/s²], ΔI [A] from t = 0) or
    /// `I=FILE` (a scenario file whose attack profiles are steps from t = 0).
    #[arg(long = "attack")]
    pub attacks: Vec<String>,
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

/// The platoon the options describe; `fmu` gives the types of `--set` variables.
pub fn platoon_from(args: &PlatoonArgs, fmu: &Fmu) -> Result<Platoon> {
    let n = args.followers;
    if n == 0 {
        bail!("--followers 0: a platoon needs at least one follower");
    }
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
            bail!("--attack `{a}`: expected I=DA,DI or I=FILE");
        };
        let i = follower_index(i, n, "--attack")?;
        let (da, di) = match what.split_once(',') {
            Some((x, y)) => {
                let p = |v: &str, name: &str| -> Result<f64> {
                    v.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .with_context(|| format!("--attack `{a}`: {name} = `{v}` is not a finite number"))
                };
                (p(x, "Δa")?, p(y, "ΔI")?)
            }
            None => {
                let sc = Scenario::load(Path::new(what))?;
                system::constant_attack(&sc, what)?
            }
        };
        followers[i - 1].delta_a = da;
        followers[i - 1].delta_i = di;
    }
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
    Ok(Platoon { cycle: args.cycle, followers, stop_time: args.stop_time, step: args.step })
}

/// Run a package with the master into `out` and print the summary; returns whether it completed.
pub fn run_package(ssp_path: &Path, out: &Path, every: usize, serial: bool, signals: bool) -> Result<bool> {
    let loaded = Loaded::open(ssp_path)?;
    let sys = &loaded.package.system;
    let opts = Options {
        start: sys.start_time,
        stop: sys.stop_time.context("the package's DefaultExperiment has no stopTime")?,
        step: sys.step_size.context("the package names no step (osp:FixedStepAlgorithm baseStepSize)")?,
        parallel: !serial,
    };
    let t0 = std::time::Instant::now();
    let run = study::run(&loaded, &opts, signals.then_some(out), every)?;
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
    if args.study {
        let t0 = std::time::Instant::now();
        let md = super::string_stability::section(&args.fmu, &args.out)?;
        let p = args.out.join("study.md");
        std::fs::write(&p, &md).with_context(|| format!("{}: write", p.display()))?;
        print!("{md}");
        println!("\nstudy written to {} ({:.1} s)", p.display(), t0.elapsed().as_secs_f64());
        return Ok(true);
    }
    let ssp_path = match &args.run {
        Some(p) => p.clone(),
        None => {
            let fmu = Fmu::open(&args.fmu)?;
            let platoon = platoon_from(args, &fmu)?;
            let p = args.out.join("platoon.ssp");
            platoon.write_package(&args.fmu, &p)?;
            println!("wrote {}", p.display());
            p
        }
    };
    if args.write_only {
        return Ok(true);
    }
    run_package(&ssp_path, &args.out, args.every, args.serial, !args.no_signals)
}
