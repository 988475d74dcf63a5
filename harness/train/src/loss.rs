//! The PPO loss of a minibatch — clipped surrogate, value loss (optionally clipped), entropy
//! bonus — and its gradient with respect to every agent parameter.

use crate::agent::{log_prob, Agent, AgentGrads, HALF_LN_2PI};
use crate::config::PpoConfig;
use nalgebra::DMatrix;
use serde::Serialize;

/// One minibatch of rollout data (normalised observations as columns).
#[derive(Debug, Clone)]
pub struct Minibatch {
    pub obs: DMatrix<f64>,
    /// The mirrored observations, normalised (used only when the agent has a mirror).
    pub obs_m: DMatrix<f64>,
    pub actions: Vec<f64>,
    pub old_log_prob: Vec<f64>,
    pub advantages: Vec<f64>,
    pub returns: Vec<f64>,
    pub old_values: Vec<f64>,
}

/// Loss terms of one minibatch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LossStats {
    pub loss: f64,
    pub pg_loss: f64,
    pub v_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_frac: f64,
}

/// PPO loss of a minibatch and its gradient with respect to every agent parameter (added
/// into `g`). `loss = pg − c_e·H + c_v·L_V`. (Longer than 80 lines on purpose: one pass over
/// the samples computes each term and its derivative side by side, which is what the
/// finite-difference tests check term by term.)
pub fn loss_and_grad(agent: &Agent, mb: &Minibatch, cfg: &PpoConfig, g: &mut AgentGrads) -> LossStats {
    let n = mb.actions.len();
    let nf = n as f64;
    let (mut mu, a_cache) = agent.actor.forward(&mb.obs);
    let odd = !agent.mirror.is_empty();
    let m_cache = if odd {
        let (mu_m, cache) = agent.actor.forward(&mb.obs_m);
        mu -= mu_m;
        Some(cache)
    } else {
        None
    };
    let (v, c_cache) = agent.critic.forward(&mb.obs);
    let ls = agent.log_std;
    let var = (2.0 * ls).exp();

    // Advantage normalisation (constants for the gradient; std unbiased as torch's).
    let mut adv = mb.advantages.clone();
    if cfg.norm_adv && n > 1 {
        let mean = adv.iter().sum::<f64>() / nf;
        let std = (adv.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
        adv.iter_mut().for_each(|a| *a = (*a - mean) / (std + 1e-8));
    }

    let eps = cfg.clip_range;
    let mut d_mu = DMatrix::zeros(1, n);
    let mut d_v = DMatrix::zeros(1, n);
    let mut st = LossStats::default();
    let mut d_ls = 0.0;
    for i in 0..n {
        let a = mb.actions[i];
        let m = mu[(0, i)];
        let logp = log_prob(a, m, ls);
        let logratio = logp - mb.old_log_prob[i];
        let ratio = logratio.exp();
        st.approx_kl += (ratio - 1.0) - logratio;
        if (ratio - 1.0).abs() > eps {
            st.clip_frac += 1.0;
        }
        let unclipped = -adv[i] * ratio;
        let clipped = -adv[i] * ratio.clamp(1.0 - eps, 1.0 + eps);
        st.pg_loss += unclipped.max(clipped);
        // The gradient flows through the unclipped branch when it is the max (inside the
        // clip range both branches coincide).
        if unclipped >= clipped {
            let d_logp = -adv[i] * ratio / nf;
            d_mu[(0, i)] = d_logp * (a - m) / var;
            d_ls += d_logp * ((a - m) * (a - m) / var - 1.0);
        }
        // Value loss.
        let vi = v[(0, i)];
        let r = mb.returns[i];
        match cfg.clip_range_vf {
            None => {
                st.v_loss += (vi - r).powi(2);
                d_v[(0, i)] = cfg.vf_coef * 2.0 * (vi - r) / nf;
            }
            Some(c) => {
                let vc = mb.old_values[i] + (vi - mb.old_values[i]).clamp(-c, c);
                let (lu, lc) = ((vi - r).powi(2), (vc - r).powi(2));
                st.v_loss += lu.max(lc);
                let inside = (vi - mb.old_values[i]).abs() < c;
                d_v[(0, i)] = if lu >= lc {
                    cfg.vf_coef * 2.0 * (vi - r) / nf
                } else if inside {
                    cfg.vf_coef * 2.0 * (vc - r) / nf
                } else {
                    0.0
                };
            }
        }
    }
    st.pg_loss /= nf;
    st.v_loss /= nf;
    st.approx_kl /= nf;
    st.clip_frac /= nf;
    st.entropy = 0.5 + HALF_LN_2PI + ls;
    st.loss = st.pg_loss - cfg.ent_coef * st.entropy + cfg.vf_coef * st.v_loss;
    d_ls -= cfg.ent_coef;
    agent.actor.backward(&a_cache, &d_mu, &mut g.actor);
    if let Some(cache) = m_cache {
        agent.actor.backward(&cache, &(-d_mu), &mut g.actor);
    }
    agent.critic.backward(&c_cache, &d_v, &mut g.critic);
    g.log_std += d_ls;
    st
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, StreamId};

    /// Every gradient of the full PPO loss (policy, value, log σ; clipped and unclipped
    /// samples) against central finite differences.
    fn check_loss_gradient(cfg: &PpoConfig, mirror: Vec<bool>) {
        let mut rng = Stream::new(21, StreamId::Init);
        let small = PpoConfig { hidden: vec![6, 5], log_std_init: -0.3, ..cfg.clone() };
        let mut agent = Agent::new(3, 1.0, &small, &mut rng);
        agent.mirror = mirror;
        // Larger heads than the 0.01 init so the ratios spread over both clip sides.
        agent.actor.w[2].apply(|w| *w *= 50.0);
        let n = 9;
        let obs = DMatrix::from_fn(3, n, |_, _| rng.normal());
        let (mut mu, _) = agent.actor.forward(&obs);
        let (v, _) = agent.critic.forward(&obs);
        let obs_m = if agent.mirror.is_empty() {
            DMatrix::zeros(0, 0)
        } else {
            let m = DMatrix::from_fn(3, n, |i, j| if agent.mirror[i] { -obs[(i, j)] } else { obs[(i, j)] });
            mu -= agent.actor.forward(&m).0;
            m
        };
        let actions: Vec<f64> = (0..n).map(|i| mu[(0, i)] + 0.8 * rng.normal()).collect();
        // Old log-probs perturbed by ±0.4 so some ratios are outside [1 − ε, 1 + ε].
        let old_log_prob: Vec<f64> =
            (0..n).map(|i| log_prob(actions[i], mu[(0, i)], agent.log_std) + 0.4 * rng.normal()).collect();
        let mb = Minibatch {
            obs,
            obs_m,
            actions,
            old_log_prob,
            advantages: (0..n).map(|_| rng.normal()).collect(),
            returns: (0..n).map(|_| rng.normal()).collect(),
            old_values: (0..n).map(|i| v[(0, i)] + 0.3 * rng.normal()).collect(),
        };
        let mut g = AgentGrads::zeros_like(&agent);
        let st = loss_and_grad(&agent, &mb, &small, &mut g);
        assert!(st.clip_frac > 0.0 && st.clip_frac < 1.0, "clip fraction {}", st.clip_frac);
        let analytic: Vec<f64> = g.tensors().into_iter().flat_map(|t| t.iter().copied()).collect();
        let loss = |a: &Agent| {
            let mut scratch = AgentGrads::zeros_like(a);
            loss_and_grad(a, &mb, &small, &mut scratch).loss
        };
        let eps = 1e-6;
        let mut k = 0;
        let n_tensors = agent.tensors_mut().len();
        for ti in 0..n_tensors {
            let len = agent.tensors_mut()[ti].len();
            for j in 0..len {
                let orig = agent.tensors_mut()[ti][j];
                agent.tensors_mut()[ti][j] = orig + eps;
                let lp = loss(&agent);
                agent.tensors_mut()[ti][j] = orig - eps;
                let lm = loss(&agent);
                agent.tensors_mut()[ti][j] = orig;
                let fd = (lp - lm) / (2.0 * eps);
                let a = analytic[k];
                assert!(
                    (fd - a).abs() <= 1e-6 * (1.0 + fd.abs().max(a.abs())),
                    "tensor {ti}[{j}]: analytic {a} vs finite difference {fd}"
                );
                k += 1;
            }
        }
        assert_eq!(k, agent.actor.n_params() + agent.critic.n_params() + 1);
    }

    #[test]
    fn ppo_loss_gradient_matches_finite_differences() {
        check_loss_gradient(&PpoConfig { ent_coef: 0.01, ..PpoConfig::default() }, Vec::new());
    }

    /// The odd mean μ(o) − μ(o′) (the incremental-odd defender): both evaluations' gradients.
    #[test]
    fn ppo_loss_gradient_with_odd_mean() {
        check_loss_gradient(&PpoConfig { ent_coef: 0.01, ..PpoConfig::default() }, vec![true, true, false]);
    }

    #[test]
    fn ppo_loss_gradient_with_clipped_value_loss() {
        check_loss_gradient(
            &PpoConfig { ent_coef: 0.0, clip_range_vf: Some(0.2), ..PpoConfig::default() },
            Vec::new(),
        );
    }
}
