//! `caev case1`: the paper's Case 1 with each defender, the metrics side by side.

use anyhow::{Context, Result};
use caev_core::scenario::Scenario;
use caev_core::DefenderMode;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Also write each run's CSV into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<ExitCode> {
    if let Some(dir) = &args.out {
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
        // One run each, its CSV written as it goes when --out is given.
        let path = args.out.as_ref().map(|d| d.join(format!("{}.csv", sc.name)));
        let res = super::simulate::run_scenario(sc, path.as_deref())?;
        if let Some(e) = &res.error {
            eprintln!("error: `{label}` stopped: {e}");
            all_ok = false;
        }
        table.push((label, res.metrics));
    }
    let (da, di) = caev_harness::run::case1_attack();
    println!(
        "Paper Case 1: US06 leader, Δa = +{da} m/s² and ΔI = −{} A from t = 0 (ideal power loop)\n",
        -di
    );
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
    Ok(super::exit(all_ok))
}
