//! The held-out test set as the packed FMU runs it (`caev train --fmu-episodes N`): for each of
//! the first `N` test-set episodes, the start values that differ from the model's defaults (the
//! study's settings, the leader, the plant's deviation from the nominal model, the sensor
//! noise, the detector threshold — [`super::episode_params`]) and every attack input at every
//! agent sample (held over the sample, as [`super::run_episode`] sets them). A host replays the
//! study's episodes from this file alone and compares its scores with `per_episode.csv`
//! (`docs/results/defenders/fmu_test_set.py` with FMPy; `tests/python/test_defenders_fmu.py`).

use super::episode_params;
use crate::config::TrainConfig;
use crate::episodes::{self, TEST_EPISODES};
use anyhow::{bail, Result};
use caev_core::inputs::inputs;
use caev_core::parameters::parameters;
use caev_core::{Inputs, Params};
use serde_json::{json, Map, Value};

/// The parameter the host chooses per run (the defender under test), left out of the file.
const CHOSEN_BY_HOST: &str = "defender.mode";

/// The first `n` test-set episodes of `cfg` as FMU runs (JSON): `sample_time`, `steps`, and per
/// episode its index, leader, attack family, `start` (parameter name → value, only those that
/// differ from `Params::default()`) and `inputs` (input name → one value per agent sample,
/// only the inputs that leave their default).
pub fn document(cfg: &TrainConfig, n: usize) -> Result<Value> {
    if n == 0 || n > TEST_EPISODES {
        bail!("--fmu-episodes {n}: must be in [1, {TEST_EPISODES}] (the test set's size)");
    }
    let env = &cfg.env;
    let default = Params::default();
    let no_attack = Inputs::default();
    let test = episodes::test_set(env, env.mismatch);
    let mut list = Vec::with_capacity(n);
    for (k, ep) in test.iter().take(n).enumerate() {
        let p = episode_params(cfg, ep);
        let start: Map<String, Value> = parameters()
            .iter()
            .filter(|q| q.name != CHOSEN_BY_HOST && (q.get)(&p).to_bits() != (q.get)(&default).to_bits())
            .map(|q| (q.name.to_string(), json!((q.get)(&p))))
            .collect();
        let samples: Vec<Inputs> =
            (0..env.episode_steps).map(|j| ep.attack.inputs(j as f64 * env.sample_time)).collect();
        let attack: Map<String, Value> = inputs()
            .iter()
            .filter(|i| samples.iter().any(|s| (i.get)(s) != (i.get)(&no_attack)))
            .map(|i| (i.name.to_string(), json!(samples.iter().map(|s| (i.get)(s)).collect::<Vec<f64>>())))
            .collect();
        list.push(json!({
            "episode": k,
            "leader": ep.leader.name(),
            "family": ep.family(),
            "start": start,
            "inputs": attack,
        }));
    }
    Ok(json!({
        "generator": "caev train --preset recommended --fmu-episodes N (caev_train::study::fmu_episodes)",
        "sample_time": env.sample_time,
        "steps": env.episode_steps,
        "episodes": list,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file carries what makes an episode: a mismatched, noisy episode names the plant's
    /// changed parameters, the noise and the threshold, never the nominal model or the defender;
    /// the inputs replay the attack sample by sample.
    #[test]
    fn episodes_carry_their_start_values_and_inputs() {
        let cfg = TrainConfig::recommended();
        let doc = document(&cfg, 8).unwrap();
        let eps = doc["episodes"].as_array().unwrap();
        assert_eq!(eps.len(), 8);
        let test = episodes::test_set(&cfg.env, cfg.env.mismatch);
        for (ep, spec) in eps.iter().zip(&test) {
            let start = ep["start"].as_object().unwrap();
            assert!(!start.contains_key(CHOSEN_BY_HOST));
            assert!(start.keys().all(|k| !k.starts_with("nominal.")), "{start:?}");
            assert_eq!(start["noise.seed"], json!(spec.noise_seed as f64));
            assert_eq!(start["defender.threshold"], json!(cfg.env.threshold * spec.noise));
            assert_eq!(start.contains_key("vehicle.tau"), spec.plant.tau_ratio != 1.0);
            let inputs = ep["inputs"].as_object().unwrap();
            assert_eq!(inputs.is_empty(), spec.is_nominal());
            for (name, v) in inputs {
                let input = caev_core::inputs::by_name(name).unwrap();
                for (j, x) in v.as_array().unwrap().iter().enumerate() {
                    let want = (input.get)(&spec.attack.inputs(j as f64 * cfg.env.sample_time));
                    assert_eq!(x.as_f64().unwrap().to_bits(), want.to_bits());
                }
            }
        }
        assert!(document(&cfg, 0).is_err() && document(&cfg, TEST_EPISODES + 1).is_err());
    }

    /// The committed file is what the generator writes today (so the FMU check replays the
    /// study's episodes, not an older draw).
    #[test]
    fn committed_file_is_generated() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/results/defenders/fmu_episodes.json");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let committed: Value = serde_json::from_str(&text).unwrap();
        let n = committed["episodes"].as_array().map_or(0, |a| a.len());
        assert!(n >= 40, "{path}: {n} episodes (the FMU check needs at least 40)");
        let fresh =
            serde_json::to_string_pretty(&document(&TrainConfig::recommended(), n).unwrap()).unwrap() + "\n";
        assert!(
            text == fresh,
            "{path} is stale: rerun `caev train --preset recommended --fmu-episodes {n} --out docs/results/defenders`"
        );
    }
}
