//! A small multilayer perceptron with tanh hidden layers and a linear output, forward and
//! backward by hand on `nalgebra` (batches are columns). At 2 → 64 → 64 → 1 this is several
//! times faster per PPO update than a general tensor library; `tests` check every gradient
//! against central finite differences.

use crate::rng::Stream;
use nalgebra::{DMatrix, DVector};

/// Weights `w[l]` (out × in) and biases `b[l]` of each layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    pub w: Vec<DMatrix<f64>>,
    pub b: Vec<DVector<f64>>,
}

/// Activations kept by [`Mlp::forward`] for [`Mlp::backward`]: the input and every hidden
/// layer's tanh output (each `width × batch`).
#[derive(Debug, Clone)]
pub struct Cache {
    acts: Vec<DMatrix<f64>>,
}

/// Gradients with the shapes of an [`Mlp`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grads {
    pub w: Vec<DMatrix<f64>>,
    pub b: Vec<DVector<f64>>,
}

impl Grads {
    pub fn zeros_like(m: &Mlp) -> Grads {
        Grads {
            w: m.w.iter().map(|w| DMatrix::zeros(w.nrows(), w.ncols())).collect(),
            b: m.b.iter().map(|b| DVector::zeros(b.len())).collect(),
        }
    }
    pub fn sum_sq(&self) -> f64 {
        self.w.iter().map(|w| w.norm_squared()).sum::<f64>()
            + self.b.iter().map(|b| b.norm_squared()).sum::<f64>()
    }
    pub fn scale(&mut self, s: f64) {
        self.w.iter_mut().for_each(|w| *w *= s);
        self.b.iter_mut().for_each(|b| *b *= s);
    }
    /// All gradient tensors as flat slices, in the order of [`Mlp::tensors_mut`].
    pub fn tensors(&self) -> Vec<&[f64]> {
        let mut v = Vec::with_capacity(2 * self.w.len());
        for (w, b) in self.w.iter().zip(&self.b) {
            v.push(w.as_slice());
            v.push(b.as_slice());
        }
        v
    }
}

/// Orthogonal matrix (rows × cols) scaled by `gain`, as `torch.nn.init.orthogonal_`.
fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Stream) -> DMatrix<f64> {
    let (r, c) = if rows < cols { (cols, rows) } else { (rows, cols) };
    let a = DMatrix::from_fn(r, c, |_, _| rng.normal());
    let qr = a.qr();
    let mut q = qr.q(); // r × c
    let rr = qr.r();
    for j in 0..c {
        let s = if rr[(j, j)] < 0.0 { -1.0 } else { 1.0 };
        q.column_mut(j).scale_mut(s);
    }
    let q = if rows < cols { q.transpose() } else { q };
    q * gain
}

impl Mlp {
    /// Layer widths `sizes = [in, h₁, …, out]`; orthogonal weights with gain `hidden_gain` on
    /// hidden layers and `out_gain` on the output layer, zero biases (the PPO convention).
    pub fn new(sizes: &[usize], hidden_gain: f64, out_gain: f64, rng: &mut Stream) -> Mlp {
        let n = sizes.len() - 1;
        let mut w = Vec::with_capacity(n);
        let mut b = Vec::with_capacity(n);
        for l in 0..n {
            let gain = if l + 1 == n { out_gain } else { hidden_gain };
            w.push(orthogonal(sizes[l + 1], sizes[l], gain, rng));
            b.push(DVector::zeros(sizes[l + 1]));
        }
        Mlp { w, b }
    }

    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.w[0].ncols()];
        s.extend(self.w.iter().map(|w| w.nrows()));
        s
    }

    pub fn n_params(&self) -> usize {
        self.w.iter().map(|w| w.len()).sum::<usize>() + self.b.iter().map(|b| b.len()).sum::<usize>()
    }

    /// Outputs (out × batch) for inputs `x` (in × batch), with the cache for backprop.
    pub fn forward(&self, x: &DMatrix<f64>) -> (DMatrix<f64>, Cache) {
        let n = self.w.len();
        let mut acts = Vec::with_capacity(n);
        acts.push(x.clone());
        for l in 0..n - 1 {
            let mut z = &self.w[l] * &acts[l];
            for mut col in z.column_iter_mut() {
                col += &self.b[l];
                col.apply(|v| *v = v.tanh());
            }
            acts.push(z);
        }
        let mut out = &self.w[n - 1] * &acts[n - 1];
        for mut col in out.column_iter_mut() {
            col += &self.b[n - 1];
        }
        (out, Cache { acts })
    }

    /// One input vector → output vector (no cache).
    pub fn eval(&self, x: &[f64]) -> Vec<f64> {
        let mut a = DVector::from_column_slice(x);
        let n = self.w.len();
        for l in 0..n {
            let mut z = &self.w[l] * &a + &self.b[l];
            if l + 1 < n {
                z.apply(|v| *v = v.tanh());
            }
            a = z;
        }
        a.as_slice().to_vec()
    }

    /// Add ∂L/∂θ to `g` given ∂L/∂out (out × batch) and the forward cache.
    pub fn backward(&self, cache: &Cache, d_out: &DMatrix<f64>, g: &mut Grads) {
        let n = self.w.len();
        let mut delta = d_out.clone();
        for l in (0..n).rev() {
            let a = &cache.acts[l];
            g.w[l].gemm(1.0, &delta, &a.transpose(), 1.0);
            for col in delta.column_iter() {
                g.b[l] += col;
            }
            if l > 0 {
                let mut prev = self.w[l].transpose() * &delta;
                prev.zip_apply(a, |d, act| *d *= 1.0 - act * act);
                delta = prev;
            }
        }
    }

    /// All parameter tensors as flat mutable slices (w₀, b₀, w₁, b₁, …).
    pub fn tensors_mut(&mut self) -> Vec<&mut [f64]> {
        let mut v = Vec::with_capacity(2 * self.w.len());
        for (w, b) in self.w.iter_mut().zip(self.b.iter_mut()) {
            v.push(w.as_mut_slice());
            v.push(b.as_mut_slice());
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamId;

    /// L = Σ c ⊙ f(x); checks ∂L/∂θ for every weight and bias against central differences.
    fn check_all_gradients(sizes: &[usize], batch: usize, seed: u64) {
        let mut rng = Stream::new(seed, StreamId::Init);
        // Gains 1.5 on hidden layers push some units into tanh's curved region.
        let mut m = Mlp::new(sizes, 1.5, 1.0, &mut rng);
        for b in &mut m.b {
            b.apply(|v| *v = 0.3 * rng.normal());
        }
        let out = *sizes.last().unwrap_or(&1);
        let x = DMatrix::from_fn(sizes[0], batch, |_, _| rng.normal());
        let c = DMatrix::from_fn(out, batch, |_, _| rng.normal());
        let loss = |m: &Mlp| m.forward(&x).0.component_mul(&c).sum();
        let (_, cache) = m.forward(&x);
        let mut g = Grads::zeros_like(&m);
        m.backward(&cache, &c, &mut g);
        let analytic: Vec<f64> = g.tensors().into_iter().flat_map(|t| t.iter().copied()).collect();
        assert_eq!(analytic.len(), m.n_params());
        let eps = 1e-6;
        let mut k = 0;
        let n_tensors = 2 * m.w.len();
        for ti in 0..n_tensors {
            let len = m.tensors_mut()[ti].len();
            for j in 0..len {
                let orig = m.tensors_mut()[ti][j];
                m.tensors_mut()[ti][j] = orig + eps;
                let lp = loss(&m);
                m.tensors_mut()[ti][j] = orig - eps;
                let lm = loss(&m);
                m.tensors_mut()[ti][j] = orig;
                let fd = (lp - lm) / (2.0 * eps);
                let a = analytic[k];
                assert!(
                    (fd - a).abs() <= 1e-6 * (1.0 + fd.abs().max(a.abs())),
                    "tensor {ti} index {j}: analytic {a} vs finite difference {fd}"
                );
                k += 1;
            }
        }
        assert_eq!(k, m.n_params());
    }

    #[test]
    fn every_gradient_matches_finite_differences_small() {
        check_all_gradients(&[3, 5, 4, 2], 7, 11);
    }

    #[test]
    fn every_gradient_matches_finite_differences_defender_shape() {
        // The deployed architecture, 2 → 64 → 64 → 1: all 4 353 parameters.
        check_all_gradients(&[2, 64, 64, 1], 5, 12);
    }

    #[test]
    fn orthogonal_init_is_orthogonal_with_gain() {
        let mut rng = Stream::new(3, StreamId::Init);
        let w = orthogonal(64, 2, 2f64.sqrt(), &mut rng);
        let g = w.transpose() * &w; // 2 × 2 = gain² I
        assert!((g - DMatrix::identity(2, 2) * 2.0).abs().max() < 1e-12);
        let w = orthogonal(1, 64, 0.01, &mut rng);
        assert!(((w.clone() * w.transpose())[(0, 0)] - 1e-4).abs() < 1e-15);
    }

    #[test]
    fn eval_matches_forward() {
        let mut rng = Stream::new(5, StreamId::Init);
        let m = Mlp::new(&[2, 8, 8, 1], 2f64.sqrt(), 1.0, &mut rng);
        let x = [0.3, -1.2];
        let (y, _) = m.forward(&DMatrix::from_column_slice(2, 1, &x));
        assert!((m.eval(&x)[0] - y[(0, 0)]).abs() < 1e-12);
    }
}
