//! Writing a trained agent as a `caev-ppo-policy` v1 file (format documented in
//! `caev_core::policy`): the policy network, the frozen observation normaliser, the action
//! scaling and the training provenance. The value network is not exported.

use crate::ppo::Agent;
use caev_core::policy::{Policy, PolicyError, FORMAT_TAG, FORMAT_VERSION, OBSERVATION};
use serde_json::{json, Value};

/// The policy document for `agent` (2 observations); `provenance` is stored as given.
pub fn policy_json(agent: &Agent, action_min: f64, action_max: f64, provenance: Value) -> Value {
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
        (vec![0.0; 2], vec![1.0; 2], 0.0, 1e300)
    };
    json!({
        "format": FORMAT_TAG,
        "version": FORMAT_VERSION,
        "description": "PPO defender of the secure CAEV follower: u_RL = clamp(action_scale * mu(x), action_min, action_max), \
    x = clip((obs - obs_mean) / sqrt(obs_var + obs_eps), -obs_clip, obs_clip), obs = [e (m), r_v (m/s^2)], \
    hidden layers tanh(W x + b) (W is outputs x inputs), linear output mu. Written by caev-train.",
        "observation": OBSERVATION,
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
