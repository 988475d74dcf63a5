//! `caev verify`: the golden cases (regression) and the external references through an FMU.

use anyhow::{bail, Result};
use caev_harness::verify::{cell, closed_loop, golden};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The FMU to verify.
    #[arg(default_value = "dist/SecureCaev.fmu")]
    pub fmu: PathBuf,
    /// Folder of golden cases.
    #[arg(long, default_value = "tests/golden")]
    pub golden: PathBuf,
    /// Rewrite the golden traces from this FMU (the only way they change) and report what moved.
    #[arg(long)]
    pub regenerate: bool,
    /// Also write each case's result as <OUT>/<case>/SecureCaev_out.csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only the cell references: our cell against PyBaMM's traces (no FMU needed).
    #[arg(long)]
    pub battery: bool,
    /// Only the closed-loop references: the FMU against the independent solver's traces.
    #[arg(long = "loop")]
    pub closed_loop: bool,
    /// With --battery: rerun the shells convergence study; with --loop: the FMU's step halving;
    /// each rewrites the cases' tolerance.json.
    #[arg(long)]
    pub convergence: bool,
    /// Folder of the external reference traces (cell/ from PyBaMM, closed_loop/ from the
    /// independent solver).
    #[arg(long, default_value = "tests/reference")]
    pub references: PathBuf,
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let (cells, loops) = (args.references.join("cell"), args.references.join("closed_loop"));
    if args.convergence && !(args.battery || args.closed_loop) {
        bail!("--convergence needs --battery or --loop (which study to rerun)");
    }
    let ok = if args.battery || args.closed_loop {
        let mut ok = true;
        if args.battery {
            ok &= cell::verify_cells(&cells, args.convergence)?;
        }
        if args.closed_loop {
            ok &= closed_loop::verify_loop(&args.fmu, &loops, args.convergence)?;
        }
        ok
    } else if args.regenerate {
        golden::regenerate(&args.fmu, &args.golden)?;
        true
    } else {
        // Regression (goldens recorded from this FMU), then the references from outside.
        let regression = golden::verify(&args.fmu, &args.golden, args.out.as_deref())?;
        println!();
        let cell_ok = cell::verify_cells(&cells, false)?;
        println!();
        let lp = closed_loop::verify_loop(&args.fmu, &loops, false)?;
        println!(
            "\nverify summary: regression (tests/golden, recorded from this FMU) {}; reference: cell vs PyBaMM {}, \
             closed loop vs independent solver {}",
            if regression { "pass" } else { "FAIL" },
            if cell_ok { "pass" } else { "FAIL" },
            if lp { "pass" } else { "FAIL" }
        );
        regression && cell_ok && lp
    };
    Ok(super::exit(ok))
}
