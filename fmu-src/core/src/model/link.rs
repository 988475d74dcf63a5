//! The controller's side of the attack surfaces at one point [SPEC §17]: which controller runs
//! (tampered gains, the received data of a jammed, delayed or replayed link, the ACC fallback),
//! the link's packet slots and input bookkeeping, and what the link and controller residuals
//! show.
//!
//! With every attack input neutral the model takes the nominal controller (`None`), so the
//! results are bitwise those of the model without these surfaces.

use super::instance::Model;
use super::params::Inputs;
use super::state::VEH;
use crate::cacc::CaccParams;
use crate::error::{ModelError, Range};
use crate::inputs::DELAY;
use crate::leader::LeaderProfile;
use crate::link::{Fallback, LinkState, Piece, HISTORY};
use crate::noise;
use crate::vehicle::VehicleState;

/// The controller over a step when anything on its side is attacked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Controller {
    /// The gains and headway it uses (tampered).
    pub(super) cacc: CaccParams,
    /// Whether it has fallen back to ACC (packets lost, `link.fallback = acc`).
    pub(super) acc: bool,
    /// The received predecessor data, before the additive attacks.
    pub(super) rx: Piece,
    /// The additive speed attack `dw0 + dw_rate·(t − t_in)`: Δw, plus for the coordinated
    /// attacker its ∫Δa dt.
    pub(super) dw0: f64,
    pub(super) dw_rate: f64,
    pub(super) t_in: f64,
}

impl Controller {
    /// The additive speed attack at t.
    #[inline]
    fn speed_attack(&self, t: f64) -> f64 {
        self.dw0 + self.dw_rate * (t - self.t_in)
    }

    /// The request u_req' at t for the vehicle state `veh`; `w_c` is the true predecessor speed
    /// (what the radar's closing speed gives the ACC fallback).
    #[inline]
    pub(super) fn request(&self, t: f64, veh: &VehicleState, w_c: f64, delta_a: f64) -> f64 {
        let c = &self.cacc;
        let e = c.spacing_error(veh);
        if self.acc {
            c.kp * e + c.kd * c.spacing_error_rate(veh, w_c)
        } else {
            let (w, a) = self.rx.eval(t);
            c.control(e, c.spacing_error_rate(veh, w + self.speed_attack(t)), a, delta_a)
        }
    }
}

/// What the link delivers and the link and controller residuals show at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LinkView {
    /// Received speed and acceleration, with the additive attacks (Δw, Δa).
    pub(super) w_rx: f64,
    pub(super) a_rx: f64,
    /// Link residual: received − locally predicted [speed, acceleration].
    pub(super) r_link: [f64; 2],
    /// Controller residual: the issued request − the nominal law on the measured signals.
    pub(super) r_u: f64,
    /// The attack-free request (true gains and leader data) and the issued request's deviation
    /// from it not due to Δa (exactly 0 with an untampered controller on the ideal link).
    pub(super) u_nominal: f64,
    pub(super) request_error: f64,
}

impl Model {
    /// The controller over a step starting at `t`, or `None` when nothing on its side is
    /// attacked (then the closed loop runs the nominal law, bitwise as without these surfaces).
    #[inline]
    pub(super) fn controller(&self, t: f64) -> Result<Option<Controller>, ModelError> {
        if self.nominal_controller() {
            Ok(None)
        } else {
            self.attacked_controller(t).map(Some)
        }
    }

    /// Whether nothing on the controller's side is attacked.
    #[inline]
    fn nominal_controller(&self) -> bool {
        let (p, s) = (&self.sys.p, &self.s);
        let i = &s.inputs;
        let attacked = (i.delta_w != 0.0 || i.delta_kp != 0.0 || i.delta_kd != 0.0 || i.delta_h != 0.0)
            | s.link.lost
            | self.delayed()
            | (p.link.coordinated && (s.link.drift != 0.0 || i.delta_a != 0.0));
        !attacked
    }

    #[cold]
    fn attacked_controller(&self, t: f64) -> Result<Controller, ModelError> {
        let (p, s) = (&self.sys.p, &self.s);
        let i = &s.inputs;
        let rx = if s.link.lost { Piece::held(s.t_inputs, s.link.held) } else { self.stream(t)? };
        let (dw0, dw_rate) =
            if p.link.coordinated { (i.delta_w + s.link.drift, i.delta_a) } else { (i.delta_w, 0.0) };
        Ok(Controller {
            cacc: p.cacc.tampered(i.delta_kp, i.delta_kd, i.delta_h),
            acc: s.link.lost && p.link.fallback == Fallback::Acc,
            rx,
            dw0,
            dw_rate,
            t_in: s.t_inputs,
        })
    }

    /// Whether the link delays the data (a delay changes nothing for a constant leader).
    #[inline]
    fn delayed(&self) -> bool {
        self.s.inputs.delay != 0.0 && self.sys.p.leader.profile != LeaderProfile::Constant
    }

    /// The stream as received at `t` (live or delayed), before the additive attacks.
    pub(super) fn stream(&self, t: f64) -> Result<Piece, ModelError> {
        if !self.delayed() {
            return Ok(Piece::live(self.segment(t)));
        }
        let d = self.s.inputs.delay;
        let (tau, t0) = (t - d, self.sys.t_start);
        let history = &self.s.link.history;
        let source = if self.sys.leader.is_external() {
            match history.segment(tau) {
                None if history.dropped() => {
                    let oldest = history.oldest().unwrap_or(t0);
                    return Err(ModelError::LinkHistory { time: t, needed: tau, oldest, capacity: HISTORY });
                }
                s => s,
            }
        } else {
            // The guard of `Leader::segment`: a step starting on the start time is after it.
            (tau + 1e-9 >= t0).then(|| self.sys.leader.segment(tau, (0.0, 0.0)))
        };
        Ok(match source {
            Some(s) => Piece::delayed(s, d),
            None => {
                // Before the start the sender cruised at its initial speed (the equilibrium the
                // run starts from).
                let w0 = if self.sys.leader.is_external() {
                    history.oldest_speed().unwrap_or(self.s.inputs.w_c)
                } else {
                    self.sys.leader.initial_speed((0.0, 0.0))
                };
                Piece { t0: t, w0, w_rate: 0.0, a: 0.0, end: t0 + d }
            }
        })
    }

    /// The next packet slot to process while the link can lose packets (+inf while it cannot);
    /// brings the slot counter up to the present after a lossless stretch.
    #[inline]
    pub(super) fn next_link_slot(&mut self) -> f64 {
        if !(self.s.inputs.loss > 0.0 || self.s.link.lost) {
            return f64::INFINITY;
        }
        self.slot_due()
    }

    #[cold]
    fn slot_due(&mut self) -> f64 {
        let s = &mut self.s;
        let (t0, period) = (self.sys.t_start, self.sys.p.link.packet_period);
        let due = ((s.t - t0) / period - 1e-9).ceil().max(0.0) as u64;
        s.link.next_packet = s.link.next_packet.max(due);
        t0 + s.link.next_packet as f64 * period
    }

    /// The packet slot at the current time: is its packet lost? When reception stops, the
    /// receiver holds the data received up to now.
    pub(super) fn link_slot(&mut self) -> Result<(), ModelError> {
        let t = self.s.t;
        let was = self.s.link.lost;
        let lost = self.s.link.draw_lost(self.s.inputs.loss);
        if lost && !was {
            let (w, a) = self.stream(t)?.eval(t);
            self.s.link.held = [w, a];
        }
        let link = &mut self.s.link;
        link.lost = lost;
        link.lost_packets += lost as u64;
        link.next_packet += 1;
        if lost != was {
            self.s.aux_valid = false;
        }
        Ok(())
    }

    /// The delay's bound `link.max_delay`.
    pub(super) fn check_delay(&self, new: &Inputs) -> Result<(), ModelError> {
        let max = self.sys.p.link.max_delay;
        if new.delay > max {
            let range = Range::closed(0.0, max);
            return Err(ModelError::InputRange {
                name: DELAY,
                value: new.delay,
                range,
                bound: Some("link.max_delay"),
            });
        }
        Ok(())
    }

    /// Before new inputs take effect at the current time: the coordinated attacker's
    /// accumulated speed offset, the external leader's history.
    #[inline]
    pub(super) fn link_inputs(&mut self, new: &Inputs) {
        let s = &mut self.s;
        if self.sys.p.link.coordinated {
            s.link.drift += s.inputs.delta_a * (s.t - s.t_inputs);
        }
        if self.sys.leader.is_external() {
            s.link.history.push(s.t, new.w_c, new.a_c);
        }
    }

    /// The link's state at the start of a run (with the external leader's first interval).
    pub(super) fn link_initialize(&mut self) {
        let s = &mut self.s;
        s.link = LinkState::new(&self.sys.p.link);
        if self.sys.leader.is_external() {
            s.link.history.push(self.sys.t_start, s.inputs.w_c, s.inputs.a_c);
        }
    }

    /// What the link delivers and the link and controller residuals show at the current point
    /// (its algebraic values up to date).
    pub(super) fn link_view(&self) -> Result<LinkView, ModelError> {
        let (p, s) = (&self.sys.p, &self.s);
        let (a, i, nz) = (&s.aux, &s.inputs, &s.noise.held);
        let ctl = self.controller(s.t)?;
        // Received before the additive attacks, and the speed attack.
        let (w_raw, a_raw, dw) = match &ctl {
            None => (a.w_c, a.a_c, 0.0),
            Some(c) => {
                let (w, ac) = c.rx.eval(s.t);
                (w, ac, c.speed_attack(s.t))
            }
        };
        let w_rx = if ctl.is_some() { w_raw + dw } else { w_raw };
        // The locally predicted, attack-free predecessor data (the motion estimator's û).
        let (w_pred, a_pred) = (a.w_c + nz[noise::PRED_SPEED], a.a_c + nz[noise::PRED_ACCEL]);
        let r_link = [(w_raw - w_pred) + dw, (a_raw - a_pred) + i.delta_a];
        // The monitor's nominal law on the same data the controller had (the received data, or
        // the radar's closing speed once the controller has fallen back to ACC).
        let c = &p.cacc;
        let veh = VehicleState::from_slice(&s.x[VEH..VEH + 3]);
        let tamper = match &ctl {
            None => 0.0,
            Some(k) if k.acc => a.u_req - (c.kp * a.e + c.kd * c.spacing_error_rate(&veh, a.w_c)),
            Some(_) => a.u_req - c.control(a.e, c.spacing_error_rate(&veh, w_rx), a_raw, i.delta_a),
        };
        // The same law on the measured gap, speed and acceleration differs by the noise's part.
        let (ng, ns, na) = (nz[noise::GAP], nz[noise::SPEED], nz[noise::ACCEL]);
        let measured = c.kp * (c.h * ns - ng) + c.kd * (ns + c.h * na);
        let u_nominal = c.control(a.e, a.e_dot, a.a_c, 0.0);
        let request_error = if ctl.is_some() { (a.u_req - i.delta_a) - u_nominal } else { 0.0 };
        Ok(LinkView {
            w_rx,
            a_rx: a_raw + i.delta_a,
            r_link,
            r_u: tamper + measured,
            u_nominal,
            request_error,
        })
    }

    /// Packets the link has lost so far.
    pub fn lost_packets(&self) -> u64 {
        self.s.link.lost_packets()
    }
}
