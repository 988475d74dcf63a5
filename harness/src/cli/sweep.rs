//! `caev sweep`: attack-bound sweeps through the FMU (paper Case 2), 1-D thresholds or the
//! 2-D safe-region map, with their figures.

use anyhow::{bail, Context, Result};
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;
use caev_harness::run::Criterion;
use caev_harness::sweep::{self as sw, Channel, Settings};
use caev_harness::{importer, limits, modes, plots, report};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The FMU to sweep.
    #[arg(default_value = "dist/SecureCaev.fmu")]
    pub fmu: PathBuf,
    /// Output folder (sweep_points.csv, thresholds.csv/.md; map_points.csv with --map).
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Defenders (repeatable). Default: off, baseline, oracle.
    #[arg(long = "defender", ignore_case = true, value_parser = modes::value_parser(modes::unattended))]
    pub defenders: Vec<DefenderMode>,
    /// Channels (repeatable). Default: both.
    #[arg(long = "channel", value_enum)]
    pub channels: Vec<Channel>,
    /// Attack onset [s].
    #[arg(long, default_value_t = 0.0)]
    pub onset: f64,
    /// Start this far into the drive cycle [s] (a start at speed).
    #[arg(long, default_value_t = 0.0)]
    pub time_offset: f64,
    /// End of the attack [s] (exclusive; default: it lasts to the end of the run).
    #[arg(long)]
    pub end: Option<f64>,
    /// Length of each run [s].
    #[arg(long, default_value_t = 600.0)]
    pub stop_time: f64,
    /// Leader.
    #[arg(long, default_value = "us06", ignore_case = true, value_parser = modes::value_parser(modes::built_in))]
    pub leader: LeaderProfile,
    /// Speed added to the leader's cycle (the constant leader's speed) [m/s].
    #[arg(long, default_value_t = 0.0)]
    pub initial_speed: f64,
    /// Safety criterion.
    #[arg(long, value_enum, default_value = "margin")]
    pub criterion: Criterion,
    /// The 2-D (Δa × |ΔI|) safe-region map instead of the 1-D thresholds.
    #[arg(long)]
    pub map: bool,
    /// Grid points per axis for --map.
    #[arg(long, default_value_t = 100)]
    pub grid: usize,
}

impl Args {
    /// The run settings the options give.
    pub fn settings(&self) -> Settings {
        Settings {
            onset: self.onset,
            end: self.end,
            time_offset: self.time_offset,
            stop_time: self.stop_time,
            profile: self.leader,
            initial_speed: self.initial_speed,
            criterion: self.criterion,
            ..Default::default()
        }
    }
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let s = args.settings();
    let (fmu, out, grid) = (&args.fmu, &args.out, args.grid);
    let defs: Vec<DefenderMode> = if args.defenders.is_empty() {
        vec![DefenderMode::Off, DefenderMode::Baseline, DefenderMode::Oracle]
    } else {
        args.defenders.clone()
    };
    let chans =
        if args.channels.is_empty() { vec![Channel::DeltaA, Channel::DeltaI] } else { args.channels.clone() };
    s.validate()?;
    if args.map && !(2..=limits::MAX_GRID).contains(&grid) {
        bail!("--grid {grid}: must be in 2..={} points per axis", limits::MAX_GRID);
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let t0 = std::time::Instant::now();
    if args.map {
        let pts = sw::sweep_map(fmu, out, &defs, grid, &s)?;
        for &d in &defs {
            let mine: Vec<(f64, f64, bool, bool)> = pts
                .iter()
                .filter(|p| p.defender == d)
                .map(|p| (p.delta_a, p.delta_i, p.safe, p.model_stop))
                .collect();
            let safe = mine.iter().filter(|p| p.2).count();
            println!("{:<9} {safe}/{} grid points safe", d.name(), mine.len());
            let png = out.join(format!("map_{d}.png"));
            let crit = s.criterion.condition();
            plots::safe_map(&png, &format!("safe region ({crit}), defender {d}"), &mine, grid)?;
            println!("figure: {}", png.display());
        }
    } else {
        let (th, _) = sw::sweep_1d(fmu, out, &defs, &chans, &s)?;
        print!("{}", sw::thresholds_markdown(&th, &s));
        // Figures like the paper's Fig. cs2a / cs2I, for the last defender named.
        let f = importer::Fmu::open(fmu)?;
        let best = defs[defs.len() - 1];
        for &c in &chans {
            let png = out.join(format!("sweep_{}_{best}.png", c.name()));
            report::case2_figure(&f, best, c, &png)?;
            println!("figure: {}", png.display());
        }
    }
    println!("results in {} ({:.1} s)", out.display(), t0.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}
