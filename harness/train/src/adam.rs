//! Adam over every parameter of the agent, in PyTorch's update form.

use crate::agent::{Agent, AgentGrads};

/// Adam with PyTorch's update form.
#[derive(Debug, Clone)]
pub(crate) struct Adam {
    m: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    t: i32,
    eps: f64,
}

impl Adam {
    pub(crate) fn new(agent: &mut Agent, eps: f64) -> Adam {
        let shapes: Vec<usize> = agent.tensors_mut().iter().map(|t| t.len()).collect();
        Adam {
            m: shapes.iter().map(|&n| vec![0.0; n]).collect(),
            v: shapes.iter().map(|&n| vec![0.0; n]).collect(),
            t: 0,
            eps,
        }
    }
    pub(crate) fn step(&mut self, agent: &mut Agent, g: &AgentGrads, lr: f64) {
        let (b1, b2) = (0.9f64, 0.999f64);
        self.t += 1;
        let bc1 = 1.0 - b1.powi(self.t);
        let bc2_sqrt = (1.0 - b2.powi(self.t)).sqrt();
        let step = lr / bc1;
        for (k, (p, gr)) in agent.tensors_mut().into_iter().zip(g.tensors()).enumerate() {
            let (m, v) = (&mut self.m[k], &mut self.v[k]);
            for j in 0..p.len() {
                m[j] = b1 * m[j] + (1.0 - b1) * gr[j];
                v[j] = b2 * v[j] + (1.0 - b2) * gr[j] * gr[j];
                p[j] -= step * m[j] / (v[j].sqrt() / bc2_sqrt + self.eps);
            }
        }
    }
}
