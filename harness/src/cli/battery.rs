//! `caev battery`: drive the cell alone with a current-vs-time profile.

use anyhow::{Context, Result};
use caev_core::battery::{Cell, CellParams, CellRun, CellRunEnd, CurrentProfile};
use caev_harness::{csvout, limits};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV with a header naming `time` [s] and `current` [A] (> 0 discharge).
    #[arg(long)]
    pub current: PathBuf,
    /// Output CSV: time, current, voltage, surface concentrations, SOC.
    #[arg(long, default_value = "battery.csv")]
    pub out: PathBuf,
    /// Cell parameters as a TOML file (the `[battery]` table of a scenario, without the header).
    #[arg(long)]
    pub cell: Option<PathBuf>,
    /// Radial resolution M (shells per particle).
    #[arg(long)]
    pub shells: Option<usize>,
    /// Internal RK4 step [s].
    #[arg(long, default_value_t = 0.1)]
    pub dt: f64,
    /// Write every n-th step.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
    /// End time [s] (default: the profile's last time).
    #[arg(long)]
    pub until: Option<f64>,
    /// Keep going past the voltage window instead of stopping at the cut-off.
    #[arg(long)]
    pub no_cutoff: bool,
}

/// The cell the options describe: the parameter file (or the defaults), with `--shells`.
fn cell_params(args: &Args) -> Result<CellParams> {
    let mut params = match &args.cell {
        Some(p) => {
            let t = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
            toml::from_str::<CellParams>(&t).map_err(|e| anyhow::anyhow!("{}: {}", p.display(), e))?
        }
        None => CellParams::default(),
    };
    if let Some(m) = args.shells {
        params.shells = m;
    }
    Ok(params)
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let (current, out) = (&args.current, &args.out);
    let text =
        std::fs::read_to_string(current).with_context(|| format!("{}: cannot read", current.display()))?;
    let prof = CurrentProfile::parse(&text, &current.display().to_string())?;
    let cell = Cell::new(cell_params(args)?)?;
    let mut run = CellRun::new(cell);
    let t_end = args.until.unwrap_or(prof.end());
    limits::check_step("--dt", args.dt).map_err(anyhow::Error::msg)?;
    if args.every == 0 {
        anyhow::bail!("--every 0: must be >= 1 (write every n-th step)");
    }
    if !(t_end.is_finite() && t_end > 0.0) {
        anyhow::bail!("--until {t_end:?}: must be finite and > 0 s");
    }
    // The step the run takes (capped at the stability limit), the grid of the time column.
    let grid = args.dt.min(run.cell.max_stable_step());
    limits::check_run("--until/--dt/--every", t_end, grid, args.every).map_err(anyhow::Error::msg)?;
    let mut w = csvout::Writer::create(out, ["time", "current", "voltage", "cs_anode", "cs_cathode", "soc"])?;
    let mut io_err = None;
    let res = run.run(&prof, t_end, args.dt, args.every, !args.no_cutoff, |s| {
        let t = csvout::on_grid(s.time, grid);
        if let Err(e) = w.row([t, s.current, s.voltage, s.cs_anode, s.cs_cathode, s.soc]) {
            io_err.get_or_insert(e);
        }
    });
    if let Some(e) = io_err {
        return Err(e.into());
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
