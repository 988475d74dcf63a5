//! The PyO3 module `secure_caev._native`: the batch as a class whose `reset`/`step` return
//! numpy arrays (no per-environment Python), stepped with the GIL released, and the episode
//! stream and attack values `SecureCaev-v0` uses. Episodes and options cross as JSON text (the
//! trainer's serde format); errors are `ValueError`s with the message of the Rust side.

use crate::batch::{Autoreset, Batch};
use crate::episode::{self, Episodes};
use crate::params::with_start_values;
use crate::plant::Settings;
use caev_core::enumeration::Enumeration;
use caev_core::DefenderMode;
use caev_train::episodes::{evaluation_specs, EpisodeSpec};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use serde_json::Value;

fn err(e: String) -> PyErr {
    PyValueError::new_err(e)
}

fn json(text: &str, what: &str) -> PyResult<Value> {
    serde_json::from_str(text).map_err(|e| err(format!("{what}: {e}")))
}

/// N environments of the plant (`secure_caev.vector_env` wraps it as a Gymnasium VectorEnv).
#[pyclass(module = "secure_caev._native")]
struct VecPlant {
    batch: Batch,
}

#[pymethods]
impl VecPlant {
    /// `start_values`: (name, number) pairs; `episodes`: JSON object of the trainer's episode
    /// fields; `autoreset`: "next_step" or "same_step"; `threads`: 0 = one per core;
    /// `defender`: `external` (the agent acts) or a built-in defender's name.
    #[new]
    #[pyo3(signature = (num_envs, start_values, episodes, max_episode_steps, comm_step, reward_scale, obs_high, autoreset, threads, defender="external"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_envs: usize,
        start_values: Vec<(String, f64)>,
        episodes: &str,
        max_episode_steps: usize,
        comm_step: f64,
        reward_scale: f64,
        obs_high: (f32, f32),
        autoreset: &str,
        threads: usize,
        defender: &str,
    ) -> PyResult<VecPlant> {
        let params = with_start_values(&start_values).map_err(err)?;
        let mode = DefenderMode::from_name(defender).ok_or_else(|| {
            err(format!("defender `{defender}`: allowed {}", DefenderMode::NAMES.join(", ")))
        })?;
        let settings =
            Settings::new(params, mode, comm_step, max_episode_steps, reward_scale, [obs_high.0, obs_high.1])
                .map_err(err)?;
        let config =
            episode::config(episodes, max_episode_steps, params.defender.sample_time).map_err(err)?;
        let autoreset = match autoreset {
            "next_step" => Autoreset::NextStep,
            "same_step" => Autoreset::SameStep,
            other => return Err(err(format!("autoreset_mode `{other}`: allowed next_step, same_step"))),
        };
        Ok(VecPlant { batch: Batch::new(num_envs, settings, config, autoreset, threads).map_err(err)? })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.len()
    }
    #[getter]
    fn threads(&self) -> usize {
        self.batch.threads()
    }
    /// The episode distribution in use (JSON of the trainer's `[env]` fields, defaults filled in).
    #[getter]
    fn distribution(&self) -> PyResult<String> {
        serde_json::to_string(&self.batch.plant(0).episodes.config).map_err(|e| err(e.to_string()))
    }

    /// Reset all environments; `seeds` one per environment (or none), `options` a JSON list
    /// of one options object per environment (or none). Returns the arrays of `step`.
    #[pyo3(signature = (seeds=None, options=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
        options: Option<&str>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let options = match options {
            Some(t) => match json(t, "reset(options=...)")? {
                Value::Array(v) => Some(v),
                _ => {
                    return Err(err("reset(options=...): expected one options object per environment".into()))
                }
            },
            None => None,
        };
        let batch = &mut self.batch;
        py.detach(|| batch.reset(seeds.as_deref(), options.as_deref())).map_err(err)?;
        self.arrays(py)
    }

    /// One agent step with `actions` (float32, one normalised action per environment).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let actions = actions.as_slice().map_err(|e| err(format!("actions: {e}")))?.to_vec();
        let batch = &mut self.batch;
        py.detach(|| batch.step(&actions)).map_err(err)?;
        self.arrays(py)
    }

    /// The current episode of environment `i` (JSON).
    fn episode(&self, i: usize) -> PyResult<String> {
        if i >= self.batch.len() {
            return Err(err(format!("environment {i}: there are {}", self.batch.len())));
        }
        serde_json::to_string(&self.batch.plant(i).spec).map_err(|e| err(e.to_string()))
    }
}

impl VecPlant {
    /// (obs, reward, terminated, truncated, reset_now, final_obs, paper_reward, e, r_v, d,
    /// min_margin, u_rl, failed).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let b = &self.batch;
        let n = b.len();
        let out = &b.out;
        let f64s = |f: &dyn Fn(usize) -> f64| PyArray1::from_vec(py, (0..n).map(f).collect());
        let bools = |f: &dyn Fn(usize) -> bool| PyArray1::from_vec(py, (0..n).map(f).collect());
        let obs = PyArray1::from_vec(py, out.iter().flat_map(|s| s.obs).collect()).reshape([n, 2])?;
        let final_obs: Bound<'py, PyArray2<f32>> =
            PyArray1::from_vec(py, b.final_obs.iter().flat_map(|o| *o).collect()).reshape([n, 2])?;
        let scale = b.settings.reward_scale;
        let items: Vec<Bound<'py, PyAny>> = vec![
            obs.into_any(),
            f64s(&|i| out[i].paper_reward * scale).into_any(),
            bools(&|i| out[i].terminated).into_any(),
            bools(&|i| out[i].truncated).into_any(),
            bools(&|i| b.reset_now[i]).into_any(),
            final_obs.into_any(),
            f64s(&|i| out[i].paper_reward).into_any(),
            f64s(&|i| out[i].e).into_any(),
            f64s(&|i| out[i].r_v).into_any(),
            f64s(&|i| out[i].d).into_any(),
            f64s(&|i| out[i].min_margin).into_any(),
            f64s(&|i| out[i].u_rl).into_any(),
            bools(&|i| out[i].failed).into_any(),
        ];
        PyTuple::new(py, items)
    }
}

/// The episode stream of one FMU environment (`SecureCaev-v0`).
#[pyclass(module = "secure_caev._native")]
struct EpisodeStream {
    episodes: Episodes,
}

#[pymethods]
impl EpisodeStream {
    #[new]
    fn new(episodes: &str, max_episode_steps: usize, sample_time: f64, seed: u64) -> PyResult<EpisodeStream> {
        let c = episode::config(episodes, max_episode_steps, sample_time).map_err(err)?;
        Ok(EpisodeStream { episodes: Episodes::new(c, seed) })
    }
    fn seed(&mut self, seed: u64) {
        self.episodes.seed(seed);
    }
    /// The episode distribution in use (JSON of the trainer's `[env]` fields, defaults filled in).
    #[getter]
    fn distribution(&self) -> PyResult<String> {
        serde_json::to_string(&self.episodes.config).map_err(|e| err(e.to_string()))
    }
    /// The next episode (JSON), with what `options` (JSON object, or none) forces.
    #[pyo3(signature = (options=None))]
    fn next(&mut self, options: Option<&str>) -> PyResult<String> {
        let o = options.map(|t| json(t, "reset(options=...)")).transpose()?;
        let s = self.episodes.next(o.as_ref()).map_err(err)?;
        serde_json::to_string(&s).map_err(|e| err(e.to_string()))
    }
}

type Floats<'py> = Bound<'py, PyArray1<f64>>;

/// Δa, ΔI of episode `spec` (JSON) at t = k·h for k = 0..n (the attack inputs of each
/// communication step).
#[pyfunction]
fn attack_inputs<'py>(py: Python<'py>, spec: &str, n: usize, h: f64) -> PyResult<(Floats<'py>, Floats<'py>)> {
    let s: EpisodeSpec = serde_json::from_str(spec).map_err(|e| err(format!("episode: {e}")))?;
    let (da, di): (Vec<f64>, Vec<f64>) = (0..n).map(|k| s.attack.value(k as f64 * h)).unzip();
    Ok((PyArray1::from_vec(py, da), PyArray1::from_vec(py, di)))
}

/// The core-limited rate: agent steps/s of `num_envs` models advanced `steps` agent steps each
/// by the core's own loop on `threads` threads (0: one per core), the GIL released.
#[pyfunction]
#[pyo3(signature = (num_envs, steps, threads=0))]
fn core_rate(py: Python<'_>, num_envs: usize, steps: usize, threads: usize) -> PyResult<f64> {
    let params = with_start_values(&[]).map_err(err)?;
    let s = Settings::new(params, DefenderMode::External, 0.01, steps.max(1), 1.0, [100.0, 100.0])
        .map_err(err)?;
    let (rate, check) = py.detach(|| crate::bench::core_rate(&s, num_envs, steps, threads)).map_err(err)?;
    if !check.is_finite() {
        return Err(err("core_rate: a model failed".into()));
    }
    Ok(rate)
}

/// The trainer's deterministic evaluation episodes (JSON list; the episodes its summary scores
/// the learned defender, the baseline and the oracle on).
#[pyfunction]
fn evaluation_episodes() -> PyResult<String> {
    serde_json::to_string(&evaluation_specs()).map_err(|e| err(e.to_string()))
}

/// The paper's reward of a spacing error e [m] (the core's).
#[pyfunction]
fn paper_reward(e: f64) -> f64 {
    caev_core::defender::paper_reward(e)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VecPlant>()?;
    m.add_class::<EpisodeStream>()?;
    m.add_function(wrap_pyfunction!(attack_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(paper_reward, m)?)?;
    m.add_function(wrap_pyfunction!(core_rate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation_episodes, m)?)?;
    m.add("OPTIONS", episode::OPTIONS.to_vec())?;
    Ok(())
}
