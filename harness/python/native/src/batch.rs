//! N environments stepped together on a rayon pool, with Gymnasium's autoreset: in
//! `NextStep` mode (Gymnasium's default) an environment that ended is reset by the next
//! step, which returns its first observation with reward 0 and ignores its action; in
//! `SameStep` mode (Stable-Baselines3's) it is reset in the step that ended it, which returns
//! the new episode's first observation and keeps the last one in `final_obs`.

use crate::episode::Episodes;
use crate::plant::{Plant, Sample, Settings};
use caev_train::config::CaevEnvConfig;
use rayon::prelude::*;
use serde_json::Value;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    NextStep,
    SameStep,
}

/// The batch and the arrays a step fills (one row per environment).
pub struct Batch {
    pub settings: Settings,
    pub autoreset: Autoreset,
    plants: Vec<Plant>,
    /// Whether the environment ended on the previous step (NextStep mode: reset now).
    ended: Vec<bool>,
    pub out: Vec<Sample>,
    /// SameStep mode: the last observation of an episode that ended in this step.
    pub final_obs: Vec<[f32; 2]>,
    pub reset_now: Vec<bool>,
    pool: rayon::ThreadPool,
    /// Environments per rayon task.
    chunk: usize,
}

impl Batch {
    pub fn new(
        n: usize,
        settings: Settings,
        config: CaevEnvConfig,
        autoreset: Autoreset,
        threads: usize,
    ) -> Result<Batch, String> {
        if n < 1 {
            return Err("num_envs must be >= 1".into());
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| format!("cannot start {threads} threads: {e}"))?;
        let threads = pool.current_num_threads();
        let plants = (0..n).map(|i| Plant::new(Episodes::new(config.clone(), i as u64))).collect();
        Ok(Batch {
            settings,
            autoreset,
            plants,
            ended: vec![false; n],
            out: vec![Sample::default(); n],
            final_obs: vec![[0.0; 2]; n],
            reset_now: vec![false; n],
            pool,
            // A few tasks per thread balance the load; more only cost scheduling.
            chunk: n.div_ceil(4 * threads).max(1),
        })
    }

    pub fn len(&self) -> usize {
        self.plants.len()
    }
    pub fn is_empty(&self) -> bool {
        self.plants.is_empty()
    }
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    pub fn plant(&self, i: usize) -> &Plant {
        &self.plants[i]
    }

    /// Reset every environment: seeds (one per environment) restart their streams first;
    /// `options` (one per environment, or none) force episodes.
    pub fn reset(&mut self, seeds: Option<&[u64]>, options: Option<&[Value]>) -> Result<(), String> {
        let n = self.len();
        if let Some(s) = seeds {
            if s.len() != n {
                return Err(format!("reset: {} seeds for {n} environments", s.len()));
            }
        }
        if let Some(o) = options {
            if o.len() != n {
                return Err(format!("reset: {} options for {n} environments", o.len()));
            }
        }
        // Draw (and check) every episode before touching the plants' state.
        let mut specs = Vec::with_capacity(n);
        for (i, p) in self.plants.iter_mut().enumerate() {
            if let Some(s) = seeds {
                p.episodes.seed(s[i]);
            }
            specs.push(p.episodes.next(options.map(|o| &o[i])).map_err(|e| format!("environment {i}: {e}"))?);
        }
        let settings = &self.settings;
        let results: Vec<Result<Sample, String>> = self.pool.install(|| {
            self.plants.par_iter_mut().zip(specs).map(|(p, spec)| p.start(settings, spec)).collect()
        });
        for (i, r) in results.into_iter().enumerate() {
            self.out[i] = r.map_err(|e| format!("environment {i}: {e}"))?;
        }
        self.ended.fill(false);
        self.reset_now.fill(false);
        Ok(())
    }

    /// One agent step of every environment with `actions` (normalised, one per environment).
    pub fn step(&mut self, actions: &[f32]) -> Result<(), String> {
        let n = self.len();
        if actions.len() != n {
            return Err(format!("step: {} actions for {n} environments", actions.len()));
        }
        let (settings, mode, chunk) = (&self.settings, self.autoreset, self.chunk);
        let rows = self
            .plants
            .par_chunks_mut(chunk)
            .zip(self.out.par_chunks_mut(chunk))
            .zip(self.ended.par_chunks_mut(chunk))
            .zip(self.final_obs.par_chunks_mut(chunk))
            .zip(self.reset_now.par_chunks_mut(chunk))
            .zip(actions.par_chunks(chunk));
        let failures: Vec<String> = self.pool.install(|| {
            rows.flat_map_iter(|(((((plants, out), ended), final_obs), reset_now), actions)| {
                let mut errors = Vec::new();
                for j in 0..plants.len() {
                    if let Err(e) = step_one(
                        settings,
                        mode,
                        &mut plants[j],
                        &mut out[j],
                        &mut ended[j],
                        &mut final_obs[j],
                        &mut reset_now[j],
                        actions[j],
                    ) {
                        errors.push(e);
                    }
                }
                errors
            })
            .collect()
        });
        match failures.into_iter().next() {
            None => Ok(()),
            Some(e) => Err(e),
        }
    }
}

/// One environment's part of a step (autoreset included).
#[allow(clippy::too_many_arguments)]
fn step_one(
    s: &Settings,
    mode: Autoreset,
    plant: &mut Plant,
    out: &mut Sample,
    ended: &mut bool,
    final_obs: &mut [f32; 2],
    reset_now: &mut bool,
    action: f32,
) -> Result<(), String> {
    *reset_now = false;
    if mode == Autoreset::NextStep && *ended {
        let spec = plant.episodes.next(None)?;
        *out = plant.start(s, spec)?;
        *ended = false;
        *reset_now = true;
        return Ok(());
    }
    let r = plant.step(s, action);
    *out = r;
    if r.terminated || r.truncated {
        match mode {
            Autoreset::NextStep => *ended = true,
            Autoreset::SameStep => {
                *final_obs = r.obs;
                let spec = plant.episodes.next(None)?;
                let first = plant.start(s, spec)?;
                out.obs = first.obs;
                *reset_now = true;
            }
        }
    }
    Ok(())
}
