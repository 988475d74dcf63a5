//! A port of Gymnasium's `Pendulum-v1` (classic_control/pendulum.py), the trainer's
//! correctness anchor: same constants, dynamics, reward, limits, initial distribution and
//! 200-step time limit (`TimeLimit` truncation).

use crate::ppo::{Env, StepResult};
use crate::rng::Stream;
use std::f64::consts::PI;

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
const DT: f64 = 0.05;
const G: f64 = 10.0;
const M: f64 = 1.0;
const L: f64 = 1.0;
/// `max_episode_steps` of the registered environment.
pub const EPISODE_STEPS: usize = 200;

/// `((x + π) mod 2π) − π` with Python's floor modulo.
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// Pendulum-v1: observation [cos θ, sin θ, θ̇], action torque ∈ [−2, 2].
#[derive(Debug, Clone)]
pub struct Pendulum {
    th: f64,
    thdot: f64,
    steps: usize,
    rng: Stream,
}

impl Pendulum {
    pub fn new(rng: Stream) -> Pendulum {
        Pendulum { th: 0.0, thdot: 0.0, steps: 0, rng }
    }

    fn write_obs(&self, obs: &mut [f64]) {
        obs[0] = self.th.cos();
        obs[1] = self.th.sin();
        obs[2] = self.thdot;
    }

    /// Set the state directly (tests).
    pub fn set_state(&mut self, th: f64, thdot: f64) {
        self.th = th;
        self.thdot = thdot;
        self.steps = 0;
    }
}

impl Env for Pendulum {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_scale(&self) -> f64 {
        MAX_TORQUE
    }
    fn reset(&mut self, obs: &mut [f64]) {
        // high = [π, 1]; state ~ U(−high, high).
        self.th = self.rng.range(-PI, PI);
        self.thdot = self.rng.range(-1.0, 1.0);
        self.steps = 0;
        self.write_obs(obs);
    }
    fn step(&mut self, action: f64, obs: &mut [f64]) -> StepResult {
        let u = action.clamp(-MAX_TORQUE, MAX_TORQUE);
        let costs = angle_normalize(self.th).powi(2) + 0.1 * self.thdot.powi(2) + 0.001 * u * u;
        let newthdot = (self.thdot + (3.0 * G / (2.0 * L) * self.th.sin() + 3.0 / (M * L * L) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.th += newthdot * DT;
        self.thdot = newthdot;
        self.steps += 1;
        self.write_obs(obs);
        StepResult { reward: -costs, shaping: 0.0, terminated: false, truncated: self.steps >= EPISODE_STEPS }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamId;

    #[test]
    fn matches_gymnasium_step() {
        // Reference values computed from pendulum.py's formulas by hand:
        // th = 1, thdot = 0.5, u = 1.5.
        let mut p = Pendulum::new(Stream::new(0, StreamId::Env));
        p.set_state(1.0, 0.5);
        let mut o = [0.0; 3];
        let r = p.step(1.5, &mut o);
        let cost = 1.0 + 0.1 * 0.25 + 0.001 * 2.25;
        assert!((r.reward + cost).abs() < 1e-15);
        let thdot = 0.5 + (15.0 * 1f64.sin() + 3.0 * 1.5) * 0.05;
        assert!((o[2] - thdot).abs() < 1e-15);
        assert!((o[0] - (1.0 + thdot * 0.05).cos()).abs() < 1e-15);
        // Torque and speed limits.
        p.set_state(0.0, 7.9);
        let r = p.step(100.0, &mut o);
        assert_eq!(o[2], 8.0);
        assert!((r.reward + (0.1 * 7.9f64.powi(2) + 0.001 * 4.0)).abs() < 1e-12);
        assert!((angle_normalize(3.5 * PI) - (-0.5 * PI)).abs() < 1e-12);
        assert!((angle_normalize(-3.5 * PI) - (0.5 * PI)).abs() < 1e-12);
    }

    #[test]
    fn truncates_after_200_steps() {
        let mut p = Pendulum::new(Stream::new(0, StreamId::Env));
        let mut o = [0.0; 3];
        p.reset(&mut o);
        for k in 1..=EPISODE_STEPS {
            let r = p.step(0.0, &mut o);
            assert!(!r.terminated);
            assert_eq!(r.truncated, k == EPISODE_STEPS);
        }
    }
}
