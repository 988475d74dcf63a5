//! `caev campaign plan | run | merge`.

use super::plan::{Plan, Shard};
use super::spec::Spec;
use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Cmd,
}

#[derive(clap::Subcommand)]
pub enum Cmd {
    /// How many scenarios and shards a spec gives (with --json: machine-readable, for drivers).
    Plan {
        /// Campaign spec (TOML).
        spec: PathBuf,
        /// Shard count (default: the spec's run.shards).
        #[arg(long)]
        shards: Option<u64>,
        /// Print JSON: scenarios, shards, per-shard counts, result columns.
        #[arg(long)]
        json: bool,
    },
    /// Run a spec's scenarios (or one shard of them) through the FMU, resuming from the log.
    Run {
        /// Campaign spec (TOML).
        spec: PathBuf,
        /// Run shard I of N (0-based), writing shard-I-of-N.csv; default: all, into results.csv.
        #[arg(long)]
        shard: Option<String>,
        /// Output folder.
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
        /// The FMU.
        #[arg(long, default_value = "dist/SecureCaev.fmu")]
        fmu: PathBuf,
        /// Worker threads inside the shard (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Merge the finished shard files of a spec into results.csv (bitwise the unsharded run).
    Merge {
        /// Campaign spec (TOML).
        spec: PathBuf,
        /// Folder holding shard-I-of-N.csv.
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
        /// Shard count N (default: the spec's run.shards).
        #[arg(long)]
        shards: Option<u64>,
    },
}

pub fn main(args: &Args) -> Result<()> {
    match &args.command {
        Cmd::Plan { spec, shards, json } => {
            let sp = Spec::load(spec)?;
            let plan = Plan::new(&sp);
            let n = shard_count(shards, &sp)?;
            let per: Vec<u64> = (0..n).map(|i| plan.shard_len(Shard { index: i, count: n })).collect();
            if *json {
                let v = serde_json::json!({
                    "scenarios": plan.total,
                    "shards": n,
                    "per_shard": per,
                    "axis_lengths": sp.axis_lengths(),
                    "columns": super::results::header(&plan).split(',').collect::<Vec<_>>(),
                });
                println!("{v}");
            } else {
                let names = super::spec::AXES.iter().map(|a| a.name);
                let mut axes: Vec<String> =
                    names.zip(sp.axis_lengths()).map(|(n, l)| format!("{n} {l}")).collect();
                axes.extend(sp.params.iter().map(|p| format!("{} {}", p.0, p.1.len())));
                println!("{}: {} scenarios ({})", spec.display(), plan.total, axes.join(" × "));
                println!(
                    "{n} shards of {}–{} scenarios; each runs up to {} s at step {} s",
                    per.iter().min().unwrap_or(&0),
                    per.iter().max().unwrap_or(&0),
                    sp.stop_time,
                    sp.step
                );
            }
        }
        Cmd::Run { spec, shard, out, fmu, threads } => {
            if let Some(t) = threads {
                crate::limits::check_threads("--threads", *t).map_err(anyhow::Error::msg)?;
            }
            let sp = Spec::load(spec)?;
            let sh = match shard {
                Some(s) => Shard::parse(s)?,
                None => Shard::ALL,
            };
            let go = || super::run_shard(fmu, &sp, sh, out);
            let sum = match threads {
                Some(t) => rayon::ThreadPoolBuilder::new()
                    .num_threads(*t)
                    .build()
                    .context("cannot start the worker threads")?
                    .install(go)?,
                None => go()?,
            };
            println!(
                "{}: {} scenarios ({} already done, {} run in {:.2} s, {:.0} scenarios/s)",
                sum.path.display(),
                sum.scenarios,
                sum.skipped,
                sum.ran,
                sum.seconds,
                sum.ran as f64 / sum.seconds.max(1e-9)
            );
        }
        Cmd::Merge { spec, out, shards } => {
            let sp = Spec::load(spec)?;
            let plan = Plan::new(&sp);
            let n = shard_count(shards, &sp)?;
            let p = super::results::merge(out, &plan, n)?;
            println!("{}: {} scenarios from {n} shards", p.display(), plan.total);
        }
    }
    Ok(())
}

fn shard_count(shards: &Option<u64>, sp: &Spec) -> Result<u64> {
    match shards {
        Some(0) => anyhow::bail!("--shards 0: needs at least 1"),
        Some(n) => Ok(*n),
        None => Ok(sp.shards as u64),
    }
}
