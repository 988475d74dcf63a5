//! The closed loop evaluated at one point: CACC → u/P → BMS ⇄ battery (the algebraic power
//! loop) → P/u → vehicle, the motion estimator, and at step points the battery observer.

use super::instance::System;
use super::link::Controller;
use super::params::Inputs;
use super::state::{shells, Aux, CHARGE, EST, FAST, OBS_N, OBS_P, PLANT_N, PLANT_P, VEH};
use crate::battery::Cell;
use crate::bms::{solve_current_in, solve_limited, OperatingPoint, Sensors, SolveFailure};
use crate::error::{Electrode, ModelError};
use crate::leader::Segment;
use crate::noise::{self, CHANNELS};
use crate::vehicle::{self, VehicleState};

/// What the closed loop is evaluated with over one step: the instance's constants, the leader's
/// piece, the inputs and the held defender action.
#[derive(Clone, Copy)]
pub(super) struct Loop<'a> {
    pub(super) sys: &'a System,
    pub(super) seg: Segment,
    pub(super) inp: Inputs,
    pub(super) u_rl: f64,
    /// The vehicle's mode over the step (brakes holding at standstill).
    pub(super) hold: bool,
    /// The held measurement errors of the detection layer's channels.
    pub(super) noise: [f64; CHANNELS],
    /// The controller when anything on its side is attacked (`None`: the nominal law).
    pub(super) ctl: Option<Controller>,
}

impl Loop<'_> {
    /// The closed loop at one point: CACC, u/P, the power loop solved for the plant's surface
    /// `bases`, the vehicle and the estimator. Writes the fast states' derivative into `dx`.
    #[inline(always)]
    fn closed_loop(
        &self,
        t: f64,
        xf: &[f64],
        bases: (f64, f64),
        guess: &mut f64,
        dx: &mut [f64; FAST],
    ) -> Result<(Aux, OperatingPoint), ModelError> {
        let (sys, inp, u_rl) = (self.sys, &self.inp, self.u_rl);
        let p = &sys.p;
        let cell = &sys.cell;
        let veh = VehicleState::from_slice(&xf[VEH..VEH + 3]);
        let (w_c, a_c) = self.seg.eval(t);

        // CACC and the u/P converter.
        let e = p.cacc.spacing_error(&veh);
        let e_dot = p.cacc.spacing_error_rate(&veh, w_c);
        let u_req = match &self.ctl {
            None => p.cacc.control(e, e_dot, a_c, inp.delta_a),
            Some(c) => c.request(t, &veh, w_c, inp.delta_a),
        };
        let u_cmd = u_req + u_rl;
        let p_req = p.bms.kappa * u_cmd;

        // BMS ⇄ battery: the algebraic power loop.
        let domain = cell.current_domain(bases);
        if !(domain.0 < domain.1) {
            return Err(stoichiometry_error(cell, bases, t));
        }
        // The BMS reads the current and voltage sensors (with their attacks).
        let sensed = Sensors { delta_i: inp.delta_i, delta_v: inp.delta_v };
        let (op_point, limit) = match &sys.window {
            Some(w) => solve_limited(cell, bases, domain, p_req, sensed, sys.alpha, *guess, w),
            None => (
                solve_current_in(cell, bases, domain, p_req, sensed, sys.alpha, *guess).map_err(
                    |f| match f {
                        SolveFailure::NoRoot { p_max } => {
                            ModelError::NoPowerSolution { time: t, p_req, p_max, mode: p.bms.mode.name() }
                        }
                    },
                )?,
                0,
            ),
        };
        let current = op_point.current;
        *guess = current;
        let ev = op_point.eval;
        let power = ev.v * current;
        let u = power * (1.0 / p.bms.kappa);

        // Vehicle.
        let dv = vehicle::rate(&p.vehicle, &veh, w_c, u, self.hold);
        dx[VEH..VEH + 3].copy_from_slice(&dv);

        // Motion estimator on the measured state, driven by the attack-free leader prediction as
        // received (û = [w_c, a_c, d_r]), in the plant's mode.
        let nz = &self.noise;
        let xv = [veh.d + nz[noise::GAP], veh.w + nz[noise::SPEED], veh.a + nz[noise::ACCEL]];
        let xh = [xf[EST], xf[EST + 1], xf[EST + 2]];
        let (w_m, a_m) = (w_c + nz[noise::PRED_SPEED], a_c + nz[noise::PRED_ACCEL]);
        dx[EST..EST + 3].copy_from_slice(&sys.est.rate(&xv, &xh, w_m, a_m, self.hold));
        dx[CHARGE] = current;

        let aux = Aux {
            w_c,
            a_c,
            e,
            e_dot,
            u_req,
            u_cmd,
            p_req,
            current,
            current_sensed: current + inp.delta_i,
            cell: ev,
            power,
            u,
            v_hat: f64::NAN,
            injection: 0.0,
            a_real: dv[1],
            limit: limit as f64,
        };
        Ok((aux, op_point))
    }

    /// An RK4 stage: the fast states' derivative at (t, xf) for the stage's surface bases; returns
    /// the battery current there.
    #[inline]
    pub(super) fn stage(
        &self,
        t: f64,
        xf: &[f64; FAST],
        bases: (f64, f64),
        guess: &mut f64,
        dx: &mut [f64; FAST],
    ) -> Result<f64, ModelError> {
        Ok(self.closed_loop(t, xf, bases, guess, dx)?.0.current)
    }

    /// The closed loop at a step point (t, x), with the battery observer's voltage V̂ and its
    /// output injection ℓ·(V − V̂) (sampled here and held over the following step: a digital
    /// observer). Writes the fast states' derivative into `dx`.
    #[inline]
    pub(super) fn point(
        &self,
        t: f64,
        x: &[f64],
        guess: &mut f64,
        dx: &mut [f64; FAST],
    ) -> Result<Aux, ModelError> {
        let (sys, inp) = (self.sys, &self.inp);
        let cell = &sys.cell;
        let m = sys.m;
        let (cn, cp) = (shells(x, m, PLANT_N), shells(x, m, PLANT_P));
        let (on, op) = (shells(x, m, OBS_N), shells(x, m, OBS_P));
        let bases = cell.surface_bases(cn, cp);
        let (mut aux, op_point) = self.closed_loop(t, &x[..FAST], bases, guess, dx)?;
        // The same operations as the plant's solve (evaluate at its last iterate, extrapolate by its
        // Newton step), so without a current attack V̂ equals V bitwise. An estimate driven to the
        // edge of the range by a biased sensor is clamped, not an error.
        // V̂ is the nominal cell's voltage (the defender's model, SPEC §6).
        let ocell = &sys.obs_cell;
        let obases = ocell.surface_bases(on, op);
        let n_i = self.noise[noise::CURRENT];
        let at = op_point.evaluated_at + inp.delta_i + n_i;
        let v_hat = match ocell.voltage(obases, at) {
            Ok(e) => e.v + e.dv_di * op_point.step,
            Err(_) => ocell.voltage_value_clamped(obases, aux.current_sensed + n_i),
        };
        aux.v_hat = v_hat;
        // The voltage sensor: its noise and the attack ΔV.
        let v_m = aux.cell.v + self.noise[noise::VOLTAGE] + inp.delta_v;
        aux.injection = sys.p.residual.observer_gain * (v_m - v_hat);
        Ok(aux)
    }
}

fn stoichiometry_error(cell: &Cell, bases: (f64, f64), t: f64) -> ModelError {
    // No current keeps both surfaces inside (0, 1): name the electrode nearest to its limit.
    let th_n = bases.0 / cell.params.anode.c_max;
    let th_p = bases.1 / cell.params.cathode.c_max;
    let edge = |th: f64| th.min(1.0 - th);
    let (electrode, theta) =
        if edge(th_n) <= edge(th_p) { (Electrode::Anode, th_n) } else { (Electrode::Cathode, th_p) };
    ModelError::Stoichiometry { time: t, electrode, theta }
}
