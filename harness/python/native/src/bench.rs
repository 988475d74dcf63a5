//! The core-limited rate the batched environment is measured against: N models of the core
//! (external defender, Case-1 steps attack) advanced agent step by agent step on the pool, each
//! agent step its T_s / h communication steps of set_inputs + advance_to and one outputs
//! evaluation, with no environment bookkeeping and no Python.

use crate::plant::Settings;
use caev_core::{Inputs, Model};
use rayon::prelude::*;
use std::time::Instant;

/// Agent steps per second of `n` models advanced `steps` agent steps each on `threads` threads
/// (0: one per core), and the spacing errors at the end (kept so nothing is optimised away).
pub fn core_rate(s: &Settings, n: usize, steps: usize, threads: usize) -> Result<(f64, f64), String> {
    // Settings::new has selected the external defender: u_RL is the input.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
    let mut models: Vec<Model> = (0..n)
        .map(|_| Model::with_start(s.params, 0.0, None).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let h = s.comm_step;
    let t0 = Instant::now();
    let sum = pool.install(|| {
        models
            .par_iter_mut()
            .enumerate()
            .map(|(i, m)| {
                let mut k = 0u64;
                let mut e = 0.0;
                for j in 0..steps {
                    let u = ((i + j) % 7) as f64 - 3.0;
                    for _ in 0..s.substeps {
                        let inp = Inputs { delta_a: 4.0, delta_i: -2.0, u_rl: u, ..Default::default() };
                        if m.set_inputs(inp).and_then(|_| m.advance_to((k + 1) as f64 * h)).is_err() {
                            return f64::NAN;
                        }
                        k += 1;
                    }
                    e = m.outputs().map_or(f64::NAN, |o| o.e);
                }
                e
            })
            .sum::<f64>()
    });
    let dt = t0.elapsed().as_secs_f64();
    Ok(((n * steps) as f64 / dt, sum))
}
