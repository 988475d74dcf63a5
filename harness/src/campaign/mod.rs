//! Attack campaigns: a scenario space given by a spec ([`spec`], with its axes; read from TOML by
//! `parse.rs`), planned into stably keyed scenarios and shards ([`plan`]), run through the FMU
//! with rayon inside a shard ([`runner`], over the harness's one attacked run),
//! written one row per scenario with resume and a bitwise merge ([`results`]). `caev campaign`
//! ([`cli`]) is the command line; `harness/python/secure_caev/ray_driver.py` fans the shards
//! out on Ray.

pub mod cli;
pub mod identity;
mod parse;
pub mod plan;
pub mod results;
pub mod runner;
pub mod spec;

use crate::error::IoError;
use crate::importer::{Fmu, ImportError};
use plan::{Plan, Shard};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Why a campaign could not be planned, run or merged.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The spec is malformed (the message names the file, the line and the key).
    #[error("{0}")]
    Spec(String),
    /// A shard or scenario outside the plan.
    #[error("{0}")]
    Plan(String),
    /// A result file or log that does not fit the plan (the message names the file and line).
    #[error("{0}")]
    Results(String),
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Import(#[from] ImportError),
    /// A scenario's run failed.
    #[error("scenario {index} (key {key}): {canonical}")]
    Scenario { index: u64, key: String, canonical: String, source: Box<ImportError> },
    #[error("{0}: lock poisoned (a worker panicked)")]
    Poisoned(&'static str),
}

pub(crate) type Result<T, E = CampaignError> = std::result::Result<T, E>;

/// What a shard run did.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Scenarios of the shard.
    pub scenarios: u64,
    /// Found done in the log and skipped.
    pub skipped: u64,
    /// Run now.
    pub ran: u64,
    /// Wall time of the runs [s].
    pub seconds: f64,
    /// The shard's sorted result file.
    pub path: PathBuf,
}

/// Scenarios handed to rayon at a time (bounds memory on huge shards).
const CHUNK: usize = 1 << 16;

/// Run the shard's scenarios that are not in its log yet, then write its sorted result file.
pub fn run_shard(fmu_path: &Path, spec: &spec::Spec, shard: Shard, out: &Path) -> Result<Summary> {
    let plan = Plan::new(spec);
    let fmu = Fmu::open(fmu_path)?;
    runner::check_against(spec, &fmu)?;
    // One idle instance held for the whole shard: the importer loads the FMU's binary per
    // instance, and without a live one the last instance to finish unloads it and the next
    // loads and relocates it again (~25 page faults and an openat per scenario, measured).
    let _keep_loaded = fmu.instantiate("campaign-keep-loaded", false)?;
    let log = results::Log::open(out, &plan, shard)?;
    identity::check_or_write(out, shard, &fmu)?;
    let scenarios = plan.shard_len(shard);
    let skipped = log.done.lock().map(|d| d.len() as u64).unwrap_or(0);
    let pb = crate::sweep::bar(scenarios, "campaign");
    pb.set_position(skipped);
    let t0 = std::time::Instant::now();
    let mut todo = plan.shard_indices(shard).filter(|&i| !log.is_done(i)).peekable();
    let mut ran = 0u64;
    while todo.peek().is_some() {
        let chunk: Vec<u64> = todo.by_ref().take(CHUNK).collect();
        chunk.par_iter().try_for_each(|&i| -> Result<()> {
            let s = plan.scenario(i)?;
            let key = plan.key(&s);
            let o = runner::run(&fmu, spec, &s).map_err(|source| CampaignError::Scenario {
                index: i,
                key: key.clone(),
                canonical: plan.canonical(&s),
                source: Box::new(source),
            })?;
            log.append(i, results::row(&key, &s, &o)?)?;
            pb.inc(1);
            Ok(())
        })?;
        ran += chunk.len() as u64;
    }
    pb.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();
    let path = out.join(format!("{}.csv", shard.file_stem()));
    let done = log.done.lock().map_err(|_| CampaignError::Poisoned("results log"))?;
    results::write_sorted(&path, &results::header(&plan), &done, plan.shard_indices(shard))?;
    Ok(Summary { scenarios, skipped, ran, seconds, path })
}
