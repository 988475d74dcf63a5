//! `caev` — the project's command line.
//!
//! - `caev simulate SCENARIO` runs a scenario file (TOML/JSON), writes every signal to CSV and
//!   prints the run's metrics.
//! - `caev battery --current PROFILE.csv` drives the cell alone with a current profile.
//! - `caev case1` runs the paper's Case 1 with each defender and prints the metrics side by side.
//! - `caev pack` builds the FMU; `caev reproduce` packs it and runs Case 1 (the README's main job).

mod csvout;

mod pack;

use anyhow::{bail, Context, Result};
use caev_core::battery::{Cell, CellParams, CellRun, CellRunEnd, CurrentProfile};
use caev_core::leader::LeaderProfile;
use caev_core::scenario::{self, Scenario};
use caev_core::{DefenderMode, SIGNALS};
use caev_harness::modes;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "caev",
    version,
    about = "Secure control of a connected autonomous electric vehicle: model, FMU and verification"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job on embedded defaults: pack the FMU into dist/, run the paper's case studies
    /// through it, and write figures, sweeps and report.md into the output folder.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "out/reproduce")]
        out: PathBuf,
        /// Grid points per axis of the 2-D safe-region maps (0: skip them).
        #[arg(long, default_value_t = 20)]
        map_grid: usize,
    },
    /// Build the release cdylib and write the FMU (modelDescription.xml, binary, documentation).
    Pack {
        /// Output .fmu file, or a folder that receives SecureCaev.fmu.
        #[arg(long, default_value = "dist/SecureCaev.fmu")]
        out: PathBuf,
        /// Workspace root (default: the one this binary was built from).
        #[arg(long)]
        root: Option<PathBuf>,
        /// Platforms to pack, comma-separated: linux64, win64, darwin64; `auto` packs every
        /// one whose toolchain is present and names the skipped ones with the reason.
        #[arg(long, value_delimiter = ',', default_value = "auto")]
        platforms: Vec<String>,
    },
    /// Run every golden case (tests/golden) through an FMU and compare strictly and with
    /// FMPy's band rule; exits non-zero on any failure.
    Verify {
        /// The FMU to verify.
        #[arg(default_value = "dist/SecureCaev.fmu")]
        fmu: PathBuf,
        /// Folder of golden cases.
        #[arg(long, default_value = "tests/golden")]
        golden: PathBuf,
        /// Rewrite the golden traces from this FMU (the only way they change) and report what moved.
        #[arg(long)]
        regenerate: bool,
        /// Also write each case's result as <OUT>/<case>/SecureCaev_out.csv.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only the cell references: our cell against PyBaMM's traces (no FMU needed).
        #[arg(long)]
        battery: bool,
        /// Only the closed-loop references: the FMU against the independent solver's traces.
        #[arg(long = "loop")]
        closed_loop: bool,
        /// With --battery: rerun the shells convergence study; with --loop: the FMU's step halving;
        /// each rewrites the cases' tolerance.json.
        #[arg(long)]
        convergence: bool,
        /// Folder of the external reference traces (cell/ from PyBaMM, closed_loop/ from the
        /// independent solver).
        #[arg(long, default_value = "tests/reference")]
        references: PathBuf,
    },
    /// Attack-bound sweeps through the FMU (paper Case 2): thresholds by bisection for each
    /// defender and channel, or with --map the 2-D safe region. Resumes from the results file.
    Sweep {
        /// The FMU to sweep.
        #[arg(default_value = "dist/SecureCaev.fmu")]
        fmu: PathBuf,
        /// Output folder (sweep_points.csv, thresholds.csv/.md; map_points.csv with --map).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Defenders (repeatable). Default: off, baseline, oracle.
        #[arg(long = "defender", ignore_case = true, value_parser = modes::value_parser(modes::unattended))]
        defenders: Vec<DefenderMode>,
        /// Channels (repeatable). Default: both.
        #[arg(long = "channel", value_enum)]
        channels: Vec<caev_harness::sweep::Channel>,
        /// Attack onset [s].
        #[arg(long, default_value_t = 0.0)]
        onset: f64,
        /// Start this far into the drive cycle [s] (a start at speed).
        #[arg(long, default_value_t = 0.0)]
        time_offset: f64,
        /// End of the attack [s] (exclusive; default: it lasts to the end of the run).
        #[arg(long)]
        end: Option<f64>,
        /// Length of each run [s].
        #[arg(long, default_value_t = 600.0)]
        stop_time: f64,
        /// Leader.
        #[arg(long, default_value = "us06", ignore_case = true, value_parser = modes::value_parser(modes::built_in))]
        leader: LeaderProfile,
        /// Speed added to the leader's cycle (the constant leader's speed) [m/s].
        #[arg(long, default_value_t = 0.0)]
        initial_speed: f64,
        /// Safety criterion.
        #[arg(long, value_enum, default_value = "margin")]
        criterion: caev_harness::sweep::Criterion,
        /// The 2-D (Δa × |ΔI|) safe-region map instead of the 1-D thresholds.
        #[arg(long)]
        map: bool,
        /// Grid points per axis for --map.
        #[arg(long, default_value_t = 100)]
        grid: usize,
    },
    /// Run a scenario file in-process and write all signals to CSV (plain decimals, unquoted
    /// header, time on the output grid).
    Simulate {
        /// Scenario file (.toml, or .json).
        scenario: PathBuf,
        /// Output CSV (default: <scenario name>.csv in the current folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scenario's defender mode.
        #[arg(long, ignore_case = true, value_parser = modes::value_parser(modes::in_fmu))]
        defender: Option<DefenderMode>,
    },
    /// Drive the battery cell alone with a current-vs-time profile (linear interpolation; a time
    /// stamp given twice is an instantaneous step).
    Battery {
        /// CSV with a header naming `time` [s] and `current` [A] (> 0 discharge).
        #[arg(long)]
        current: PathBuf,
        /// Output CSV: time, current, voltage, surface concentrations, SOC.
        #[arg(long, default_value = "battery.csv")]
        out: PathBuf,
        /// Cell parameters as a TOML file (the `[battery]` table of a scenario, without the header).
        #[arg(long)]
        cell: Option<PathBuf>,
        /// Radial resolution M (shells per particle).
        #[arg(long)]
        shells: Option<usize>,
        /// Internal RK4 step [s].
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
        /// Write every n-th step.
        #[arg(long, default_value_t = 10)]
        every: usize,
        /// End time [s] (default: the profile's last time).
        #[arg(long)]
        until: Option<f64>,
        /// Keep going past the voltage window instead of stopping at the cut-off.
        #[arg(long)]
        no_cutoff: bool,
    },
    /// The paper's Case 1 (Δa = 10 m/s², ΔI = −2 A from t = 0, US06) with each defender.
    Case1 {
        /// Also write each run's CSV into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Train the PPO defender (reward curve CSV + PNG, policy file, summary), or with
    /// --pendulum the trainer's Pendulum-v1 benchmark.
    Train(caev_train::TrainArgs),
    /// A platoon of N SecureCaev followers as an SSP package (SystemStructure.ssd + the FMU),
    /// run by the harness's fixed-step master: signals, summary, figures.
    Platoon(caev_harness::platoon::cli::PlatoonArgs),
    /// Attack campaigns over a scenario space (TOML spec): plan, run (sharded, resumable) and
    /// merge, through the FMU.
    Campaign(caev_harness::campaign::cli::Args),
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Simulate { scenario, out, defender } => {
            let mut sc = Scenario::load(&scenario)?;
            if let Some(d) = defender {
                sc.defender.mode = d;
            }
            let out = out.unwrap_or_else(|| PathBuf::from(format!("{}.csv", sc.name)));
            let ok = simulate(&sc, Some(&out), true)?;
            Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
        }
        Command::Battery { current, out, cell, shells, dt, every, until, no_cutoff } => {
            battery(&current, &out, cell, shells, dt, every, until, !no_cutoff)
        }
        Command::Case1 { out } => case1(out),
        Command::Sweep {
            fmu,
            out,
            defenders,
            channels,
            onset,
            time_offset,
            end,
            stop_time,
            leader,
            initial_speed,
            criterion,
            map,
            grid,
        } => {
            let s = caev_harness::sweep::Settings {
                onset,
                end,
                time_offset,
                stop_time,
                profile: leader,
                initial_speed,
                criterion,
                ..Default::default()
            };
            sweep(&fmu, &out, &defenders, &channels, &s, map, grid)
        }
        Command::Platoon(args) => {
            Ok(if caev_harness::platoon::cli::main(&args)? { ExitCode::SUCCESS } else { ExitCode::FAILURE })
        }
        Command::Train(args) => caev_train::cli_main(&args).map(|_| ExitCode::SUCCESS),
        Command::Campaign(args) => caev_harness::campaign::cli::main(&args).map(|_| ExitCode::SUCCESS),
        Command::Verify { fmu, golden, regenerate, out, battery, closed_loop, convergence, references } => {
            let (cells, loops) = (references.join("cell"), references.join("closed_loop"));
            if convergence && !(battery || closed_loop) {
                anyhow::bail!("--convergence needs --battery or --loop (which study to rerun)");
            }
            let ok = if battery || closed_loop {
                let mut ok = true;
                if battery {
                    ok &= caev_harness::reference::verify_cells(&cells, convergence)?;
                }
                if closed_loop {
                    ok &= caev_harness::reference_loop::verify_loop(&fmu, &loops, convergence)?;
                }
                ok
            } else if regenerate {
                caev_harness::verify::regenerate(&fmu, &golden)?;
                true
            } else {
                // Regression (goldens recorded from this FMU), then the references from outside.
                let regression = caev_harness::verify::verify(&fmu, &golden, out.as_deref())?;
                println!();
                let cell = caev_harness::reference::verify_cells(&cells, false)?;
                println!();
                let lp = caev_harness::reference_loop::verify_loop(&fmu, &loops, false)?;
                println!(
                    "\nverify summary: regression (tests/golden, recorded from this FMU) {}; reference: cell vs PyBaMM {}, \
                     closed loop vs independent solver {}",
                    if regression { "pass" } else { "FAIL" },
                    if cell { "pass" } else { "FAIL" },
                    if lp { "pass" } else { "FAIL" }
                );
                regression && cell && lp
            };
            Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
        }
        Command::Reproduce { out, map_grid } => {
            let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
            let packed = pack::pack(&root, &root.join("dist/SecureCaev.fmu"), &pack::Selection::Auto)?;
            let fmu = packed.path.clone();
            print!("FMU written to {}\n{}", fmu.display(), packed.summary());
            case1(None)?;
            let t0 = std::time::Instant::now();
            caev_harness::report::reproduce(&fmu, &out, map_grid)?;
            println!(
                "\nfigures, sweeps and report written to {} ({:.1} s)",
                out.join("report.md").display(),
                t0.elapsed().as_secs_f64()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Pack { out, root, platforms } => {
            let root = root.unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")));
            let packed = pack::pack(&root, &out, &pack::Selection::parse(&platforms)?)?;
            print!("wrote {}\n{}", packed.path.display(), packed.summary());
            Ok(ExitCode::SUCCESS)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn sweep(
    fmu: &std::path::Path,
    out: &std::path::Path,
    defenders: &[DefenderMode],
    channels: &[caev_harness::sweep::Channel],
    s: &caev_harness::sweep::Settings,
    map: bool,
    grid: usize,
) -> Result<ExitCode> {
    use caev_harness::sweep::{self as sw, Channel};
    let criterion = s.criterion;
    let defs: Vec<DefenderMode> = if defenders.is_empty() {
        vec![DefenderMode::Off, DefenderMode::Baseline, DefenderMode::Oracle]
    } else {
        defenders.to_vec()
    };
    let chans = if channels.is_empty() { vec![Channel::DeltaA, Channel::DeltaI] } else { channels.to_vec() };
    s.validate()?;
    if map && grid < 2 {
        bail!("--grid {grid}: needs at least 2 points per axis");
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let t0 = std::time::Instant::now();
    if map {
        let pts = sw::sweep_map(fmu, out, &defs, grid, s)?;
        for d in &defs {
            let mine: Vec<(f64, f64, bool, bool)> = pts
                .iter()
                .filter(|p| p.defender == *d)
                .map(|p| (p.delta_a, p.delta_i, p.safe, p.model_stop))
                .collect();
            let safe = mine.iter().filter(|p| p.2).count();
            println!("{:<9} {safe}/{} grid points safe", d.name(), mine.len());
            let png = out.join(format!("map_{d}.png"));
            let crit = match criterion {
                sw::Criterion::Margin => "d ≥ d_r",
                sw::Criterion::Collision => "d > 0",
            };
            caev_harness::plots::safe_map(&png, &format!("safe region ({crit}), defender {d}"), &mine, grid)?;
            println!("figure: {}", png.display());
        }
    } else {
        let (th, _) = sw::sweep_1d(fmu, out, &defs, &chans, s)?;
        print!("{}", sw::thresholds_markdown(&th, s));
        // Figures like the paper's Fig. cs2a / cs2I, for the last defender named.
        let f = caev_harness::importer::Fmu::open(fmu)?;
        // `defs` is never empty (the default list stands in for none).
        let best = defs[defs.len() - 1];
        for &c in &chans {
            let png = out.join(format!("sweep_{}_{best}.png", c.name()));
            caev_harness::report::case2_figure(&f, best, c, &png)?;
            println!("figure: {}", png.display());
        }
    }
    println!("results in {} ({:.1} s)", out.display(), t0.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

/// Run one scenario, optionally writing its CSV; returns false when a model error stopped it.
fn simulate(sc: &Scenario, out: Option<&PathBuf>, print: bool) -> Result<bool> {
    let mut writer = match out {
        Some(p) => Some(csvout::Writer::create(p, SIGNALS.iter().map(|s| s.name))?),
        None => None,
    };
    let mut io_err = None;
    let res = scenario::run(sc, None, |o| {
        if let Some(w) = writer.as_mut() {
            if let Err(e) = w.row(SIGNALS.iter().map(|s| (s.get)(o))) {
                io_err.get_or_insert(e);
            }
        }
    })?;
    if let Some(e) = io_err {
        return Err(e);
    }
    if let Some(w) = writer {
        w.finish()?;
    }
    if print {
        println!("scenario `{}`: {} s", sc.name, res.end_time);
        for (name, v, unit) in res.metrics.rows() {
            println!("  {name:<22} {v:>14.6} {unit}");
        }
        if let Some(p) = out {
            println!("  signals written to {}", p.display());
        }
    }
    if let Some(e) = &res.error {
        eprintln!(
            "error: run `{}` stopped: {e} (outputs up to t = {} s were written)",
            sc.name, res.end_time
        );
        return Ok(false);
    }
    Ok(true)
}

#[allow(clippy::too_many_arguments)]
fn battery(
    current: &std::path::Path,
    out: &std::path::Path,
    cell: Option<PathBuf>,
    shells: Option<usize>,
    dt: f64,
    every: usize,
    until: Option<f64>,
    cutoff: bool,
) -> Result<ExitCode> {
    let text =
        std::fs::read_to_string(current).with_context(|| format!("{}: cannot read", current.display()))?;
    let prof = CurrentProfile::parse(&text, &current.display().to_string())?;
    let mut params = match cell {
        Some(p) => {
            let t = std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
            toml::from_str::<CellParams>(&t).map_err(|e| anyhow::anyhow!("{}: {}", p.display(), e))?
        }
        None => CellParams::default(),
    };
    if let Some(m) = shells {
        params.shells = m;
    }
    let cell = Cell::new(params)?;
    let mut run = CellRun::new(cell);
    let mut w = csvout::Writer::create(out, ["time", "current", "voltage", "cs_anode", "cs_cathode", "soc"])?;
    let mut io_err = None;
    let t_end = until.unwrap_or(prof.end());
    // The step the run takes (capped at the stability limit), the grid of the time column.
    let grid = dt.min(run.cell.max_stable_step());
    let res = run.run(&prof, t_end, dt, every, cutoff, |s| {
        let t = csvout::on_grid(s.time, grid);
        if let Err(e) = w.row([t, s.current, s.voltage, s.cs_anode, s.cs_cathode, s.soc]) {
            io_err.get_or_insert(e);
        }
    });
    if let Some(e) = io_err {
        return Err(e);
    }
    w.finish()?;
    match res {
        Ok(CellRunEnd::Completed { time }) => {
            println!(
                "completed at t = {time} s; charge delivered {:.6} C; written to {}",
                run.charge(),
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Ok(CellRunEnd::CutOff { time, voltage }) => {
            println!(
                "voltage cut-off {voltage:.4} V at t = {time:.3} s; charge delivered {:.6} C ({:.4} Ah); written to {}",
                run.charge(),
                run.charge() / 3600.0,
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("error: {e} (samples up to t = {} s were written to {})", run.t, out.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn case1(out: Option<PathBuf>) -> Result<ExitCode> {
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    let runs = [
        ("nominal", Scenario::nominal()),
        ("attack, no defender", Scenario::case1(DefenderMode::Off)),
        ("attack + baseline", Scenario::case1(DefenderMode::Baseline)),
        ("attack + ppo", Scenario::case1(DefenderMode::Ppo)),
        ("attack + oracle", Scenario::case1(DefenderMode::Oracle)),
    ];
    let mut table = Vec::new();
    let mut all_ok = true;
    for (label, sc) in &runs {
        let path = out.as_ref().map(|d| d.join(format!("{}.csv", sc.name)));
        let res = scenario::run(sc, None, |_| {})?;
        if let Some(p) = &path {
            simulate(sc, Some(p), false)?;
        }
        if let Some(e) = &res.error {
            eprintln!("error: `{label}` stopped: {e}");
            all_ok = false;
        }
        table.push((label, res.metrics));
    }
    println!("Paper Case 1: US06 leader, Δa = +10 m/s² and ΔI = −2 A from t = 0 (ideal power loop)\n");
    print!("{:<22}", "metric");
    for (label, _) in &table {
        print!(" {label:>20}");
    }
    println!();
    let rows = table[0].1.rows();
    for (k, (name, _, unit)) in rows.iter().enumerate() {
        print!("{:<22}", format!("{name} [{unit}]"));
        for (_, m) in &table {
            print!(" {:>20.4}", m.rows()[k].1);
        }
        println!();
    }
    println!(
        "\nNet disturbance 10 + (V/κ)·2 ≈ 10.8 m/s² exceeds the ±10 m/s² action bound, so even the oracle"
    );
    println!(
        "cannot hold d ≥ d_r at standstill (SPEC §8, known tension); it keeps the gap near nominal instead."
    );
    Ok(if all_ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
