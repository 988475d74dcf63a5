//! Running observation normalisation (Gymnasium's `NormalizeObservation`, SB3's
//! `RunningMeanStd`), frozen at export.

use serde::{Deserialize, Serialize};

/// Running mean and variance (parallel-update form, as Gymnasium/SB3 `RunningMeanStd`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl RunningMeanStd {
    pub fn new(dim: usize) -> RunningMeanStd {
        RunningMeanStd { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4 }
    }
    pub fn update(&mut self, x: &[f64]) {
        let tot = self.count + 1.0;
        for ((m, v), &xi) in self.mean.iter_mut().zip(self.var.iter_mut()).zip(x) {
            let delta = xi - *m;
            let new_mean = *m + delta / tot;
            let m2 = *v * self.count + delta * delta * self.count / tot;
            *m = new_mean;
            *v = m2 / tot;
        }
        self.count = tot;
    }
}

/// Observation normaliser state (identity when disabled).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNorm {
    pub enabled: bool,
    pub rms: RunningMeanStd,
    pub clip: f64,
    pub eps: f64,
}

impl ObsNorm {
    pub fn apply(&self, raw: &[f64], out: &mut [f64]) {
        for (k, (o, &r)) in out.iter_mut().zip(raw).enumerate() {
            *o = if self.enabled {
                ((r - self.rms.mean[k]) / (self.rms.var[k] + self.eps).sqrt()).clamp(-self.clip, self.clip)
            } else {
                r
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_mean_std_matches_batch_moments() {
        let mut r = RunningMeanStd::new(1);
        let xs = [1.0, 4.0, -2.0, 7.5, 0.5];
        for x in xs {
            r.update(&[x]);
        }
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0;
        assert!((r.mean[0] - mean).abs() < 1e-3);
        assert!((r.var[0] - var).abs() < 1e-3 * var);
    }
}
