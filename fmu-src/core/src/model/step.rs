//! Time stepping of a [`Model`]: the communication step split at the internal step, leader
//! breakpoints and agent samples; the defender's sample; one RK4 step (fast states stage by
//! stage, particles by their closed-form map) and its commit.

use super::closed_loop::Loop;
use super::instance::Model;
use super::link::Controller;
use super::params::{Inputs, WindowPolicy, MAX_WORK_PER_CALL};
use super::state::{
    first_non_finite, padded, residual_vec, shells, shells_mut, FAST, OBS_N, OBS_P, PLANT_N, PLANT_P, VEH,
};
use crate::defender::{paper_reward, Observation};
use crate::error::ModelError;
use crate::leader::Segment;
use crate::noise;
use crate::vehicle::{self, VehicleState};

impl Model {
    /// Set the inputs and advance by `dt`.
    pub fn step(&mut self, dt: f64, inputs: Inputs) -> Result<(), ModelError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModelError::BadStep { dt });
        }
        self.set_inputs(inputs)?;
        self.advance_to(self.s.t + dt)
    }

    /// Advance to absolute time `t_end` with the current inputs. On error the state stays at
    /// the last successful internal step. The work is bounded: a call that would take more than
    /// [`MAX_WORK_PER_CALL`] internal steps or agent samples is refused, and so is a time where
    /// the grid's tolerance exceeds 1 % of a step; every other iteration either takes an agent
    /// sample or advances the time.
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), ModelError> {
        if !t_end.is_finite() || t_end < self.s.t {
            return Err(ModelError::BadStep { dt: t_end - self.s.t });
        }
        let h = self.sys.p.solver.internal_step;
        let ts = self.sys.p.defender.sample_time;
        let tol = 1e-12 * (1.0 + t_end.abs());
        let finest = h.min(ts);
        if (t_end - self.s.t) / finest > MAX_WORK_PER_CALL {
            let (from, to, limit) = (self.s.t, t_end, MAX_WORK_PER_CALL);
            return Err(ModelError::TooMuchWork { from, to, step: finest, limit });
        }
        // (Also when t_end equals the time: a step of the caller's can be lost in the rounding.)
        if tol > 0.01 * finest {
            return Err(ModelError::TimeResolution { time: t_end, step: finest, tolerance: tol });
        }
        self.work.iterations = 0;
        while t_end - self.s.t > tol {
            self.work.iterations += 1;
            let t = self.s.t;
            // A packet slot of a link that can lose packets (before the agent sample at the
            // same time, so the defender sees the link's state).
            let slot = self.next_link_slot();
            if t >= slot - 1e-9 {
                self.link_slot()?;
                continue;
            }
            let next_sample = self.sys.t_start + self.s.next_sample as f64 * ts;
            if t >= next_sample - 1e-9 {
                self.sample_defender()?;
                continue;
            }
            let seg = self.segment(t);
            let ctl = self.controller(t)?;
            let mut t_next = (t + h).min(seg.end).min(next_sample).min(t_end).min(slot);
            if let Some(c) = &ctl {
                // The received data's kinks (shifted by a delay) split the step too.
                t_next = t_next.min(c.rx.end);
            }
            if t_end - t_next <= tol {
                t_next = t_end;
            }
            if let Some(t_stop) = self.rk4_step(t, t_next, &seg, ctl, Mode::Free)? {
                if self.s.x[VEH + 1] == 0.0 {
                    // At rest already (the actuator pushing, a > 0): the car cannot reverse, so
                    // the step is taken in the standstill mode, ẇ = max(a, 0). Locating a stop
                    // at the start of the step would make no progress. (The stored k1 holds for
                    // this mode too: with a > 0, max(a, 0) = a.)
                    self.rk4_step(t, t_next, &seg, ctl, Mode::Held)?;
                    continue;
                }
                // The car comes to rest inside the step: integrate up to the located crossing of
                // w = 0, then hold it there (the next step starts in the standstill mode).
                if t_stop - t > tol {
                    self.rk4_step(t, t_stop, &seg, ctl, Mode::ToStop)?;
                }
                self.s.x[VEH + 1] = 0.0;
                self.s.aux_valid = false;
                self.s.metrics.stops += 1;
            }
        }
        // Land exactly on the requested time (drift-free bookkeeping for the caller).
        self.s.t = t_end;
        Ok(())
    }

    pub(super) fn segment(&self, t: f64) -> Segment {
        let s = &self.s;
        if self.sys.leader.is_external() {
            // w_c(t) = w_c,k + a_c,k·(t − t_k) over the input interval.
            Segment { t0: s.t_inputs, w0: s.inputs.w_c, slope: s.inputs.a_c, end: f64::INFINITY }
        } else {
            self.sys.leader.segment(t, (s.inputs.w_c, s.inputs.a_c))
        }
    }

    pub(super) fn ensure_aux(&mut self) -> Result<(), ModelError> {
        if !self.s.aux_valid {
            let seg = self.segment(self.s.t);
            let ctl = self.controller(self.s.t)?;
            let (sys, s) = (&self.sys, &mut self.s);
            let hold = vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&s.x[VEH..VEH + 3]));
            let at = Loop { sys, seg, inp: s.inputs, u_rl: s.u_rl, hold, noise: s.noise.held, ctl };
            let (mut k1, mut guess) = (s.k1, s.i_guess);
            let aux = at.point(s.t, &s.x, &mut guess, &mut k1)?;
            // New inputs can make the algebraic values non-finite at a finite state: an error,
            // and nothing non-finite is stored.
            if let Some((quantity, value)) = first_non_finite(None, &aux, &k1) {
                return Err(ModelError::NonFinite { time: s.t, quantity, value });
            }
            s.k1 = k1;
            s.i_guess = guess;
            s.aux = aux;
            s.aux_valid = true;
        }
        Ok(())
    }

    fn sample_defender(&mut self) -> Result<(), ModelError> {
        if self.sys.noise_random {
            // A new sensor sample: fresh noise on every measured channel, held until the next.
            self.s.noise.sample(&self.sys.p.noise);
            self.s.aux_valid = false;
        }
        self.ensure_aux()?;
        let lv = self.link_view()?;
        let (sys, s) = (&self.sys, &mut self.s);
        let aux = &s.aux;
        let nz = &s.noise.held;
        let r = residual_vec(&s.x, nz);
        // The spacing error from the measured gap and speed.
        let e_m = aux.e + nz[noise::GAP] - sys.p.cacc.h * nz[noise::SPEED];
        // The voltage sensor reads the attack ΔV too.
        let v_m = aux.cell.v + nz[noise::VOLTAGE] + s.inputs.delta_v;
        let obs = Observation {
            time: s.t,
            e: e_m,
            r_v: r[2],
            r_v_vec: r,
            r_b: v_m - aux.v_hat,
            voltage: v_m,
            u_prev: s.u_rl,
            r_v_prev: s.r_v_prev,
            u_external: s.inputs.u_rl,
            delta_a: s.inputs.delta_a,
            delta_i: s.inputs.delta_i,
            r_link: lv.r_link,
            r_u: lv.r_u,
            u_req: aux.u_req,
            link_lost: s.link.lost,
            current_sensed: aux.current_sensed + nz[noise::CURRENT],
            delta_w: s.inputs.delta_w,
            delta_v: s.inputs.delta_v,
            u_nominal: lv.u_nominal,
            request_error: lv.request_error,
            kappa: sys.p.nominal.kappa,
            residual_decay: sys.residual_decay,
            residual_gain: sys.residual_gain,
        };
        let quiet = crate::defender::is_quiet(sys.p.defender.threshold, obs.r_v);
        let raw = match sys.defender.quiet_action(&obs) {
            Some(u) if quiet => u,
            _ => sys.defender.act(&obs),
        };
        if !raw.is_finite() {
            return Err(ModelError::NonFinite { time: s.t, quantity: "u_RL (defender action)", value: raw });
        }
        let u = raw.clamp(sys.p.defender.a_min, sys.p.defender.a_max);
        s.metrics.reward += paper_reward(aux.e);
        s.metrics.agent_steps += 1;
        s.r_v_prev = r[2];
        s.next_sample += 1;
        if u != s.u_rl {
            s.u_rl = u;
            s.aux_valid = false;
        }
        if self.s.metrics.agent_steps == 1 {
            // The initial point of the run, with the first action applied.
            self.ensure_aux()?;
            let s = &mut self.s;
            let d = s.x[VEH];
            let dr = self.sys.p.cacc.dr;
            s.metrics.record(s.t, 0.0, d - dr, d, s.aux.e, s.aux.current, s.aux.limit);
        }
        Ok(())
    }

    /// One RK4 step from `t` to `t_next`, committed unless the car, moving at the start, would
    /// end it with w < 0 with brakes that hold: then nothing is committed and the located time
    /// of the crossing of w = 0 is returned (`Mode::ToStop`: this is the step to that crossing;
    /// commit it whatever the sign of w at its end; `Mode::Held`: take it in the standstill mode).
    fn rk4_step(
        &mut self,
        t: f64,
        t_next: f64,
        seg: &Segment,
        ctl: Option<Controller>,
        mode: Mode,
    ) -> Result<Option<f64>, ModelError> {
        self.ensure_aux()?;
        // The controller at the end point (the received data's next piece at a kink).
        let ctl_next = if ctl.is_some() { self.controller(t_next)? } else { None };
        let (sys, s, w) = (&self.sys, &mut self.s, &mut *self.work);
        let h = sys.p.solver.internal_step;
        // A full internal step (its length off h only by the rounding of the time grid) uses the
        // precomputed particle map; a shorter one (at a breakpoint, a sample time or the caller's
        // end time) a map built for it, kept for the next such step.
        // "Up to rounding": a few ulps of the time, the resolution of the time grid itself.
        let grid = 8.0 * f64::EPSILON * t.abs().max(t_next.abs());
        let len = t_next - t;
        let (dt, map) = if (len - h).abs() <= grid {
            (h, &sys.step_map)
        } else {
            if w.short.as_ref().is_none_or(|m| (m.dt() - len).abs() > grid) {
                w.short = Some(sys.cell.step_map(len));
            }
            let map = w.short.as_ref().expect("built above");
            (map.dt(), map)
        };
        let m = sys.m;
        let (inp, u_rl) = (s.inputs, s.u_rl);
        let x = &s.x;
        let hold =
            mode == Mode::Held || vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&x[VEH..VEH + 3]));
        let nz = s.noise.held;
        let (cn, cp) = (shells(x, m, PLANT_N), shells(x, m, PLANT_P));
        let k1 = &s.k1;
        // Predict each stage's current from the last step's dI/dt, so that one Newton
        // evaluation usually suffices.
        let i1 = s.aux.current;
        let mut guess = i1 + s.i_rate * 0.5 * dt;
        let half = 0.5 * dt;
        let mut xf = [0.0; FAST];
        let (mut k2, mut k3, mut k4) = ([0.0; FAST], [0.0; FAST], [0.0; FAST]);
        axpy(&mut xf, &x[..FAST], half, k1);
        let surf = map.stage_surfaces(cn, cp);
        let bases = map.stage_bases(2, &surf, &[i1, 0.0, 0.0]);
        let lp = Loop { sys, seg: *seg, inp, u_rl, hold, noise: nz, ctl };
        let i2 = lp.stage(t + half, &xf, bases, &mut guess, &mut k2)?;
        axpy(&mut xf, &x[..FAST], half, &k2);
        let bases = map.stage_bases(3, &surf, &[i1, i2, 0.0]);
        let i3 = lp.stage(t + half, &xf, bases, &mut guess, &mut k3)?;
        axpy(&mut xf, &x[..FAST], dt, &k3);
        let bases = map.stage_bases(4, &surf, &[i1, i2, i3]);
        guess = i1 + 2.0 * (guess - i1);
        let i4 = lp.stage(t_next, &xf, bases, &mut guess, &mut k4)?;
        let sixth = dt / 6.0;
        let xs = &mut w.xs;
        for j in 0..FAST {
            xs[j] = x[j] + sixth * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
        if sys.p.vehicle.brake_hold && !hold && mode == Mode::Free && xs[VEH + 1] < 0.0 {
            // Moving at the start, w < 0 at the end: locate w = 0 on the cubic Hermite
            // interpolant of w (ẇ = a at both ends in the moving mode).
            let theta = hermite_root(x[VEH + 1], k1[VEH + 1] * dt, xs[VEH + 1], xs[VEH + 2] * dt);
            return Ok(Some(t + theta * (t_next - t)));
        }
        // Particles: the plant at the stage currents; the observer at the sensed currents, with
        // its output injection ℓ·(V − V̂) held over the step (a uniform source on its shells).
        let [new_pn, new_pp, new_on, new_op] = shells_mut(xs, m);
        let currents = [i1, i2, i3, i4];
        let (pn, pp) = (padded(x, m, PLANT_N), padded(x, m, PLANT_P));
        map.advance((pn, pp), &currents, (0.0, 0.0), (new_pn, new_pp));
        // The observer's current sensor: the attack and the sensor's noise.
        // The observer's cell is the nominal one: its flux per ampere scales the sensed
        // currents on the plant's step map (the map is linear in the current; the particles'
        // radius and diffusivity are the plant's), exactly ×1 without an aging mismatch.
        let di = inp.delta_i + nz[noise::CURRENT];
        let sensed = [i1 + di, i2 + di, i3 + di, i4 + di];
        let (rn, rp) = sys.obs_flux_ratio;
        let inj = dt * s.aux.injection;
        let (on, op) = (padded(x, m, OBS_N), padded(x, m, OBS_P));
        map.anode.advance(on, &sensed.map(|i| i * rn), inj * sys.cell.params.anode.c_max, new_on);
        map.cathode.advance(op, &sensed.map(|i| i * rp), -inj * sys.cell.params.cathode.c_max, new_op);
        // The observer's shells stay inside the valid range.
        sys.cell.clamp_observer(new_on, new_op);
        // Algebraic values at the new point: outputs, metrics, and the next step's k1.
        let seg_next =
            if sys.leader.is_external() { *seg } else { sys.leader.segment(t_next, (inp.w_c, inp.a_c)) };
        let mut k1_next = [0.0; FAST];
        let hold_next = vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&xs[VEH..VEH + 3]));
        let at = Loop { seg: seg_next, hold: hold_next, ctl: ctl_next, ..lp };
        let aux = at.point(t_next, xs, &mut guess, &mut k1_next)?;
        // Every fast state, algebraic value and rate finite (the shells show in the surfaces), or
        // an error naming the first that is not.
        if let Some((quantity, value)) = first_non_finite(Some(&xs[..FAST]), &aux, &k1_next) {
            return Err(ModelError::NonFinite { time: t_next, quantity, value });
        }
        // With the current limit on, V stays in the window up to the edge solve's round-off.
        let tol = if sys.window.is_some() { 1e-9 } else { 0.0 };
        let out_of_window =
            aux.cell.v < sys.cell.params.v_min - tol || aux.cell.v > sys.cell.params.v_max + tol;
        if out_of_window {
            match sys.p.solver.voltage_window {
                WindowPolicy::Error => sys.cell.check_window(t_next, aux.cell.v)?,
                WindowPolicy::Warn => s.window_violations += 1,
            }
        }
        // Commit.
        let n = sys.n;
        s.x[..n].copy_from_slice(&xs[..n]);
        s.k1 = k1_next;
        s.aux = aux;
        s.aux_valid = true;
        s.i_guess = aux.current;
        s.i_rate = (aux.current - i1) / dt;
        s.t = t_next;
        let d = s.x[VEH];
        s.metrics.record(t_next, t_next - t, d - sys.p.cacc.dr, d, aux.e, aux.current, aux.limit);
        Ok(None)
    }
}

/// How [`Model::rk4_step`] takes its step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// In the vehicle's mode at the start; locate a stop if the car would reverse.
    Free,
    /// Up to a located stop: commit whatever the sign of w at its end.
    ToStop,
    /// In the standstill mode (brakes holding: ẇ = max(a, 0)), from rest.
    Held,
}

/// out = x + h·k
#[inline]
fn axpy(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
    for ((o, x), k) in out.iter_mut().zip(x).zip(k) {
        *o = x + h * k;
    }
}

/// The root θ ∈ [0, 1] of the cubic Hermite interpolant with values `w0 ≥ 0`, `w1 < 0` and
/// slopes (per unit θ) `s0`, `s1`, by bisection on its sign change (to round-off).
fn hermite_root(w0: f64, s0: f64, w1: f64, s1: f64) -> f64 {
    let h = |th: f64| {
        let (t2, t3) = (th * th, th * th * th);
        (2.0 * t3 - 3.0 * t2 + 1.0) * w0
            + (t3 - 2.0 * t2 + th) * s0
            + (3.0 * t2 - 2.0 * t3) * w1
            + (t3 - t2) * s1
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if h(mid) >= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // The last point where the interpolant is still ≥ 0: the step to it ends with w ≈ 0.
    lo
}
