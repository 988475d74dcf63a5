//! `caev` — the project's command line. This file only parses the arguments and dispatches;
//! each subcommand's options and code are in `cli/` (simulate, battery, case1, pack, verify,
//! sweep, reproduce) or beside its library code (platoon, campaign, train).

mod cli;

use anyhow::Result;
use clap::{Parser, Subcommand};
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
    Reproduce(cli::reproduce::Args),
    /// Build the release cdylib and write the FMU (modelDescription.xml, binary, documentation).
    Pack(cli::pack::Args),
    /// Run every golden case (tests/golden) through an FMU and compare strictly and with
    /// FMPy's band rule; exits non-zero on any failure.
    Verify(cli::verify::Args),
    /// Attack-bound sweeps through the FMU (paper Case 2): thresholds by bisection for each
    /// defender and channel, or with --map the 2-D safe region. Resumes from the results file.
    Sweep(cli::sweep::Args),
    /// Run a scenario file in-process and write all signals to CSV (plain decimals, unquoted
    /// header, time on the output grid).
    Simulate(cli::simulate::Args),
    /// Drive the battery cell alone with a current-vs-time profile (linear interpolation; a time
    /// stamp given twice is an instantaneous step).
    Battery(cli::battery::Args),
    /// The paper's Case 1 (Δa = 10 m/s², ΔI = −2 A from t = 0, US06) with each defender.
    Case1(cli::case1::Args),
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
            eprintln!("error: {}", cli::message(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Reproduce(args) => cli::reproduce::run(&args),
        Command::Pack(args) => cli::pack::run(&args),
        Command::Verify(args) => cli::verify::run(&args),
        Command::Sweep(args) => cli::sweep::run(&args),
        Command::Simulate(args) => cli::simulate::run(&args),
        Command::Battery(args) => cli::battery::run(&args),
        Command::Case1(args) => cli::case1::run(&args),
        Command::Train(args) => caev_train::cli_main(&args).map(|_| ExitCode::SUCCESS),
        Command::Platoon(args) => caev_harness::platoon::cli::main(&args).map(cli::exit),
        Command::Campaign(args) => caev_harness::campaign::cli::main(&args).map(|_| ExitCode::SUCCESS),
    }
}
