//! The cell alone driven by a current profile: stage-by-stage RK4 with steps split at the
//! profile's breakpoints and the voltage cut-off located by bisection.

use super::cell::Cell;
use super::params::MAX_SHELLS;
use super::profile::CurrentProfile;
use crate::error::{check, ModelError, Range};
use serde::Serialize;

/// One sample of a standalone cell run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CellSample {
    pub time: f64,
    pub current: f64,
    pub voltage: f64,
    pub cs_anode: f64,
    pub cs_cathode: f64,
    pub soc: f64,
}

/// How a standalone cell run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellRunEnd {
    /// Reached the requested end time.
    Completed { time: f64 },
    /// The terminal voltage reached v_min (discharge) or v_max (charge); `time` located to 1e-6 s.
    CutOff { time: f64, voltage: f64 },
}

/// Length of a run's state vector for the largest radial resolution: both particles' shells
/// and ∫I dt.
const RUN_LEN: usize = 2 * MAX_SHELLS + 1;

/// Scratch of a run's RK4 steps, on the stack for the whole run: the stage derivatives, the
/// stage state, and the step's result `x1` (a trial until the run commits it).
struct Scratch {
    k1: [f64; RUN_LEN],
    k2: [f64; RUN_LEN],
    k3: [f64; RUN_LEN],
    k4: [f64; RUN_LEN],
    xs: [f64; RUN_LEN],
    x1: [f64; RUN_LEN],
}

impl Scratch {
    fn new() -> Scratch {
        let z = [0.0; RUN_LEN];
        Scratch { k1: z, k2: z, k3: z, k4: z, xs: z, x1: z }
    }
}

/// The sample of the run's state `x` (anode shells, cathode shells, ∫I dt) at time `t` for
/// current `i`.
fn sample_at(cell: &Cell, t: f64, x: &[f64], i: f64) -> Result<CellSample, ModelError> {
    let m = cell.params.shells;
    let (n, p) = (&x[..m], &x[m..2 * m]);
    let bases = cell.surface_bases(n, p);
    let ev = cell.voltage(bases, i).map_err(|(electrode, theta)| ModelError::Stoichiometry {
        time: t,
        electrode,
        theta,
    })?;
    Ok(CellSample {
        time: t,
        current: i,
        voltage: ev.v,
        cs_anode: ev.cs_n,
        cs_cathode: ev.cs_p,
        soc: cell.soc(n),
    })
}

/// The cell driven by a current profile, integrated by RK4 with steps split at the
/// profile's breakpoints (the cell alone, as people validate SPMs against cell data).
#[derive(Debug, Clone)]
pub struct CellRun {
    pub cell: Cell,
    pub t: f64,
    /// Anode shells, cathode shells, then ∫I dt.
    x: Vec<f64>,
}

impl CellRun {
    pub fn new(cell: Cell) -> CellRun {
        let m = cell.params.shells;
        let mut x = vec![0.0; 2 * m + 1];
        let (n, p) = x.split_at_mut(m);
        cell.initial_state(n, &mut p[..m]);
        CellRun { cell, t: 0.0, x }
    }

    pub fn anode(&self) -> &[f64] {
        &self.x[..self.cell.params.shells]
    }
    pub fn cathode(&self) -> &[f64] {
        let m = self.cell.params.shells;
        &self.x[m..2 * m]
    }
    /// ∫ I dt [C] by the same quadrature as the concentrations.
    pub fn charge(&self) -> f64 {
        self.x[2 * self.cell.params.shells]
    }
    /// Lithium stored in (anode, cathode) [mol].
    pub fn lithium(&self) -> (f64, f64) {
        (self.cell.anode.lithium(self.anode()), self.cell.cathode.lithium(self.cathode()))
    }

    /// Voltage and surface values at the current state for current `i`.
    pub fn sample(&self, i: f64) -> Result<CellSample, ModelError> {
        sample_at(&self.cell, self.t, &self.x, i)
    }

    fn deriv(&self, x: &[f64], i: f64, dx: &mut [f64]) {
        let m = self.cell.params.shells;
        let (n, rest) = x.split_at(m);
        let (dn, drest) = dx.split_at_mut(m);
        let (dp, dq) = drest.split_at_mut(m);
        self.cell.rates(n, &rest[..m], i, dn, dp);
        dq[0] = i;
    }

    /// One RK4 step of length `h` from the current state, written into `w.x1`.
    fn rk4(&self, t: f64, h: f64, prof: &CurrentProfile, k: usize, w: &mut Scratch) {
        let x0 = &self.x[..];
        let n = x0.len();
        let Scratch { k1, k2, k3, k4, xs, x1 } = w;
        let (k1, k2, k3, k4, xs) = (&mut k1[..n], &mut k2[..n], &mut k3[..n], &mut k4[..n], &mut xs[..n]);
        self.deriv(x0, prof.on_piece(k, t), k1);
        xs.iter_mut().zip(x0).zip(&*k1).for_each(|((s, x), d)| *s = x + 0.5 * h * d);
        self.deriv(xs, prof.on_piece(k, t + 0.5 * h), k2);
        xs.iter_mut().zip(x0).zip(&*k2).for_each(|((s, x), d)| *s = x + 0.5 * h * d);
        self.deriv(xs, prof.on_piece(k, t + 0.5 * h), k3);
        xs.iter_mut().zip(x0).zip(&*k3).for_each(|((s, x), d)| *s = x + h * d);
        self.deriv(xs, prof.on_piece(k, t + h), k4);
        for (j, o) in x1[..n].iter_mut().enumerate() {
            *o = x0[j] + h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
    }

    /// Run to `t_end` with internal step `dt`, calling `sink` at t = 0 and after every
    /// `output_every`-th step; stop at the voltage window (the cut-off) if `cutoff`. Allocates
    /// nothing: trial steps and the cut-off bisection share one scratch on the stack.
    pub fn run(
        &mut self,
        prof: &CurrentProfile,
        t_end: f64,
        dt: f64,
        output_every: usize,
        cutoff: bool,
        mut sink: impl FnMut(&CellSample),
    ) -> Result<CellRunEnd, ModelError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModelError::BadStep { dt });
        }
        let min_step = crate::model::MIN_INTERNAL_STEP;
        check("dt (internal step of the cell run)", dt, Range::at_least(min_step))?;
        let (v_min, v_max) = (self.cell.params.v_min, self.cell.params.v_max);
        // Explicit RK4 on the diffusion operator: never exceed the stability limit, and refuse
        // a diffusion too fast for any allowed step.
        let dt = dt.min(self.cell.max_stable_step());
        if dt < min_step {
            self.cell.check_particles(min_step, min_step)?;
        }
        let tolerance = 1e-12 * (1.0 + t_end.abs());
        if tolerance > 0.01 * dt {
            return Err(ModelError::TimeResolution { time: t_end, step: dt, tolerance });
        }
        sink(&self.sample(prof.at(self.t))?);
        let n = self.x.len();
        let mut w = Scratch::new();
        let mut steps = 0usize;
        while t_end - self.t > 1e-12 * (1.0 + t_end.abs()) {
            let k = prof.piece(self.t);
            let t_next = (self.t + dt).min(prof.next_break(self.t)).min(t_end);
            let h = t_next - self.t;
            self.rk4(self.t, h, prof, k, &mut w);
            let s1 = sample_at(&self.cell, t_next, &w.x1[..n], prof.on_piece(k, t_next));
            let crossed = match &s1 {
                Ok(s) => cutoff && (s.voltage < v_min || s.voltage > v_max),
                Err(_) => cutoff,
            };
            if crossed {
                // Locate the crossing by bisection on the step length.
                let target =
                    if s1.as_ref().map(|s| s.voltage > v_max).unwrap_or(false) { v_max } else { v_min };
                let (mut lo, mut hi) = (0.0, h);
                while hi - lo > 1e-7 {
                    let mid = 0.5 * (lo + hi);
                    self.rk4(self.t, mid, prof, k, &mut w);
                    let probe =
                        sample_at(&self.cell, self.t + mid, &w.x1[..n], prof.on_piece(k, self.t + mid));
                    let outside = match probe {
                        Ok(s) => {
                            (s.voltage < v_min && target == v_min) || (s.voltage > v_max && target == v_max)
                        }
                        Err(_) => true,
                    };
                    if outside {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                self.rk4(self.t, lo, prof, k, &mut w);
                self.x.copy_from_slice(&w.x1[..n]);
                self.t += lo;
                let s = self.sample(prof.on_piece(k, self.t))?;
                sink(&s);
                return Ok(CellRunEnd::CutOff { time: self.t, voltage: s.voltage });
            }
            let s1 = s1?;
            self.x.copy_from_slice(&w.x1[..n]);
            self.t = t_next;
            steps += 1;
            if output_every > 0 && steps.is_multiple_of(output_every) {
                sink(&s1);
            }
        }
        Ok(CellRunEnd::Completed { time: self.t })
    }
}
