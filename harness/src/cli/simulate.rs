//! `caev simulate`: run a scenario file in-process and write every signal to CSV.

use anyhow::Result;
use caev_core::scenario::{self, RunResult, Scenario};
use caev_core::{DefenderMode, SIGNALS};
use caev_harness::{csvout, modes};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (.toml, or .json).
    pub scenario: PathBuf,
    /// Output CSV (default: <scenario name>.csv in the current folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the scenario's defender mode.
    #[arg(long, ignore_case = true, value_parser = modes::value_parser(modes::in_fmu))]
    pub defender: Option<DefenderMode>,
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let mut sc = Scenario::load(&args.scenario)?;
    if let Some(d) = args.defender {
        sc.defender.mode = d;
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("{}.csv", sc.name)));
    let (res, rows) = run_counted(&sc, Some(&out))?;
    println!("scenario `{}`: {} s", sc.name, res.end_time);
    for (name, v, unit) in res.metrics.rows() {
        println!("  {name:<22} {v:>14.6} {unit}");
    }
    println!("  signals written to {}", out.display());
    if let Some(e) = &res.error {
        let written = if rows > 0 {
            format!("outputs up to t = {} s were written", res.end_time)
        } else {
            "only the header was written".to_string()
        };
        eprintln!("error: run `{}` stopped: {e} ({written})", sc.name);
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// Run one scenario, writing every signal to `out` when given (up to where a model error
/// stopped it: see the result's `error`).
pub fn run_scenario(sc: &Scenario, out: Option<&Path>) -> Result<RunResult> {
    Ok(run_counted(sc, out)?.0)
}

/// [`run_scenario`], and the number of output rows the run produced.
fn run_counted(sc: &Scenario, out: Option<&Path>) -> Result<(RunResult, usize)> {
    let mut writer = match out {
        Some(p) => Some(csvout::Writer::create(p, SIGNALS.iter().map(|s| s.name))?),
        None => None,
    };
    let mut io_err = None;
    let mut rows = 0;
    let res = scenario::run(sc, None, |o| {
        rows += 1;
        if let Some(w) = writer.as_mut() {
            if let Err(e) = w.row(SIGNALS.iter().map(|s| (s.get)(o))) {
                io_err.get_or_insert(e);
            }
        }
    })?;
    if let Some(e) = io_err {
        return Err(e.into());
    }
    if let Some(w) = writer {
        w.finish()?;
    }
    Ok((res, rows))
}
