//! Writing a trained agent as a `caev-ppo-policy` v1 file (format documented in
//! `caev_core::policy`): the policy network, the frozen observation normaliser, the action
//! scaling and the training provenance. The value network is not exported.

use crate::agent::Agent;
use crate::config::StructureSpec;
use caev_core::policy::{Policy, PolicyError, FEATURES, FORMAT_TAG, FORMAT_VERSION};
use serde_json::{json, Value};

/// The policy document for `agent` with the structure `spec`; `provenance` is stored as given.
pub fn policy_json(
    agent: &Agent,
    spec: &StructureSpec,
    action_min: f64,
    action_max: f64,
    provenance: Value,
) -> Value {
    let n_in = spec.features.len();
    let layers: Vec<Value> = agent
        .actor
        .w
        .iter()
        .zip(&agent.actor.b)
        .map(|(w, b)| {
            let rows: Vec<Vec<f64>> = (0..w.nrows()).map(|i| w.row(i).iter().copied().collect()).collect();
            json!({ "inputs": w.ncols(), "outputs": w.nrows(), "weights": rows, "biases": b.as_slice() })
        })
        .collect();
    let n = &agent.obs_norm;
    let (mean, var, eps, clip) = if n.enabled {
        (n.rms.mean.clone(), n.rms.var.clone(), n.eps, n.clip)
    } else {
        (vec![0.0; n_in], vec![1.0; n_in], 0.0, 1e300)
    };
    let names: Vec<&str> = spec.features.iter().map(|&i| FEATURES[i]).collect();
    let description = match spec.structure {
        caev_core::policy::Structure::Memoryless => "PPO defender of the secure CAEV follower (memoryless): \
            u_RL = clamp(action_scale * mu(x(obs)), action_min, action_max)",
        caev_core::policy::Structure::IncrementalOdd => "PPO defender of the secure CAEV follower (incremental, odd in the residuals): \
            u_RL = clamp(u_prev + b(obs) + action_scale * (mu(x(obs)) - mu(x(obs'))), action_min, action_max), \
            obs' = obs with r_v and r_v_prev negated, b = the baseline's increment when base = baseline",
    };
    json!({
        "format": FORMAT_TAG,
        "version": FORMAT_VERSION,
        "description": format!("{description}; x(o) = clip((o - obs_mean) / sqrt(obs_var + obs_eps), -obs_clip, obs_clip), \
            hidden layers tanh(W x + b) (W is outputs x inputs), linear output mu. Written by caev-train."),
        "observation": names,
        "structure": spec.structure.name(),
        "base": spec.base.name(),
        "gate": spec.gate,
        "action": "u_rl",
        "hidden_activation": "tanh",
        "output_activation": "identity",
        "layers": layers,
        "obs_mean": mean,
        "obs_var": var,
        "obs_eps": eps,
        "obs_clip": clip,
        "action_scale": agent.action_scale,
        "action_min": action_min,
        "action_max": action_max,
        "provenance": provenance,
    })
}

/// Serialise and re-validate through the core's loader (the file is never written unless
/// the deployed code would accept it).
pub fn policy_text(doc: &Value) -> Result<(String, Policy), PolicyError> {
    let text = serde_json::to_string_pretty(doc).map_err(|e| PolicyError::Json(e.to_string()))? + "\n";
    let p = Policy::from_json(&text)?;
    Ok((text, p))
}
