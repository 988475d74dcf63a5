//! Power path and battery-management current loop [paper Eq. 8–12, 14; SPEC §3].
//!
//! ```text
//! u_cmd = u_req' + u_RL          (u_RL enters before the u/P converter)
//! P_req = κ·u_cmd
//! BMS:  I = K_b (P_req − V(I)(I + ΔI))      literal mode (paper Eq. 10 with P_f' = V(I+ΔI))
//!       V(I)(I + ΔI) = P_req                 ideal mode (K_b → ∞): sensed power = request
//! P = V(I)·I,  u = P/κ
//! ```
//! Both modes are the root of one function, `F(I) = α·I + V(I)(I + ΔI) − P_req` with
//! `α = 1/K_b` (literal) or `α = 0` (ideal), which is solved at every evaluation by a
//! safeguarded Newton iteration: exact derivative, a bracket kept on the physical branch
//! (where `F` increases with `I`), bisection whenever a Newton step leaves it, and a search for
//! the maximum of `F` when no bracket exists — which proves there is no real root.

use crate::battery::{Cell, VoltageEval};
use serde::{Deserialize, Serialize};

crate::enumeration! {
    /// How the BMS closes its power loop [SPEC §3]. The codes are the FMU's `bms.mode` codes.
    pub enum PowerLoop: "power loop" {
        /// The default: it keeps the attack mechanism and reproduces the paper's nominal e = 0.
        #[default]
        Ideal = "ideal": "The BMS drives the sensed power to the request (K_b -> infinity).",
        Literal = "literal": "Paper Eq. 10 with the literal K_b (u = 0.29 u_cmd: the attack-free follower collides).",
    }
}

/// Power-path parameters [paper Table 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BmsParams {
    pub mode: PowerLoop,
    /// u/P converter gain κ [W·s²/m].
    pub kappa: f64,
    /// BMS proportional gain K_b [A/W] (literal mode).
    pub kb: f64,
    /// Whether the BMS limits the current to its window (`false`: the unlimited loop, whose
    /// infeasible requests and voltage-window violations stop the run).
    pub current_limit: bool,
    /// Discharge current limit I_dis [A] (> 0).
    pub i_discharge_max: f64,
    /// Charge (regeneration) current limit I_ch [A] (> 0): I ≥ −I_ch.
    pub i_charge_max: f64,
}

impl Default for BmsParams {
    fn default() -> Self {
        BmsParams {
            mode: PowerLoop::Ideal,
            kappa: 10.0,
            kb: 0.1,
            current_limit: true,
            i_discharge_max: 30.0,
            i_charge_max: 15.0,
        }
    }
}

impl BmsParams {
    /// α in F(I) = α·I + V(I)(I + ΔI) − P_req.
    #[inline]
    pub fn alpha(&self) -> f64 {
        match self.mode {
            PowerLoop::Ideal => 0.0,
            PowerLoop::Literal => 1.0 / self.kb,
        }
    }
}

/// What the BMS's sensors add to the true current and voltage (the attacks ΔI, ΔV): it closes
/// its loop on V_m·(I + ΔI) with V_m = V(I) + ΔV.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    pub delta_i: f64,
    pub delta_v: f64,
}

impl Sensors {
    /// A current-sensor attack alone.
    pub fn current(delta_i: f64) -> Sensors {
        Sensors { delta_i, delta_v: 0.0 }
    }
}

/// The BMS current window: `[−I_ch, I_dis] ∩ {I : v_min ≤ V(I) ≤ v_max}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentWindow {
    /// −I_ch [A].
    pub i_lo: f64,
    /// I_dis [A].
    pub i_hi: f64,
    pub v_min: f64,
    pub v_max: f64,
}

/// Which edge of the window holds the current: 0 none, +1 the discharge side (I_dis or
/// V = v_min), −1 the charge side (−I_ch or V = v_max).
pub type LimitSide = i8;

/// Solve the power loop inside the current window. The root of F is taken when it lies in the
/// window; otherwise (a root beyond an edge, or no root at all: a request above what the cell
/// can deliver) the current is the window's edge on that side, so the delivered power is
/// continuous across the switch. Never fails.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn solve_limited(
    cell: &Cell,
    bases: (f64, f64),
    domain: (f64, f64),
    p_req: f64,
    sensed: Sensors,
    alpha: f64,
    guess: f64,
    w: &CurrentWindow,
) -> (OperatingPoint, LimitSide) {
    let side: LimitSide = match solve_current_in(cell, bases, domain, p_req, sensed, alpha, guess) {
        Ok(op) => {
            let (i, v) = (op.current, op.eval.v);
            if i >= w.i_lo && i <= w.i_hi && v >= w.v_min && v <= w.v_max {
                return (op, 0);
            }
            // V decreases with I: too much current or too low a voltage is the discharge side.
            if i > w.i_hi || v < w.v_min {
                1
            } else {
                -1
            }
        }
        Err(SolveFailure::NoRoot { .. }) => 1,
    };
    let i = window_edge(cell, bases, domain, w, side);
    let eval = match cell.voltage(bases, i) {
        Ok(e) => e,
        // Only at the very edge of the stoichiometry domain through round-off.
        Err(_) => VoltageEval { v: cell.voltage_value_clamped(bases, i), ..Default::default() },
    };
    (OperatingPoint { current: i, eval, evaluated_at: i, step: 0.0, evaluations: 0 }, side)
}

/// The current at the window's edge on `side` (+1 discharge, −1 charge): the current limit, or
/// the current where V reaches the voltage limit if that comes first.
fn window_edge(
    cell: &Cell,
    bases: (f64, f64),
    (dom_lo, dom_hi): (f64, f64),
    w: &CurrentWindow,
    side: LimitSide,
) -> f64 {
    let span = dom_hi - dom_lo;
    let inner = (dom_lo + 1e-9 * span, dom_hi - 1e-9 * span);
    let (lo, hi) = (w.i_lo.max(inner.0), w.i_hi.min(inner.1));
    let v_at = |i: f64| cell.voltage(bases, i).ok();
    if side > 0 {
        // V(hi) ≥ v_min: the current limit holds; else the current where V = v_min.
        match v_at(hi) {
            Some(e) if e.v >= w.v_min => hi,
            _ => voltage_crossing(cell, bases, w.v_min, inner.0, hi).max(lo.min(hi)),
        }
    } else {
        match v_at(lo) {
            Some(e) if e.v <= w.v_max => lo,
            _ => voltage_crossing(cell, bases, w.v_max, lo, inner.1).min(hi.max(lo)),
        }
    }
}

/// The current in [a, b] where V(I) = target (V decreases with I), by Newton's method safeguarded
/// by bisection; an end of the interval when V stays on one side of the target there. Points
/// outside the stoichiometry domain count as beyond the window on their side.
fn voltage_crossing(cell: &Cell, bases: (f64, f64), target: f64, a: f64, b: f64) -> f64 {
    // g(I) = V(I) − target: > 0 below the crossing, < 0 above it.
    let g = |i: f64| -> (f64, f64) {
        match cell.voltage(bases, i) {
            Ok(e) => (e.v - target, e.dv_di),
            Err((crate::error::Electrode::Anode, th)) if th <= 0.0 => (-1.0, 0.0),
            Err((crate::error::Electrode::Cathode, th)) if th >= 1.0 => (-1.0, 0.0),
            Err(_) => (1.0, 0.0),
        }
    };
    let (mut lo, mut hi) = (a, b);
    if g(lo).0 <= 0.0 {
        return lo;
    }
    if g(hi).0 >= 0.0 {
        return hi;
    }
    let mut i = 0.5 * (lo + hi);
    for _ in 0..MAX_EVALS {
        let (f, fp) = g(i);
        if f == 0.0 {
            return i;
        }
        if f > 0.0 {
            lo = i;
        } else {
            hi = i;
        }
        let newton = if fp < 0.0 { i - f / fp } else { f64::NAN };
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - i).abs() <= 1e-13 * (1.0 + i.abs()) || hi - lo <= 1e-13 * (1.0 + i.abs()) {
            return next;
        }
        i = next;
    }
    lo
}

/// Why the power loop could not be solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolveFailure {
    /// No real root: the largest value of `V(I)(I+ΔI) + αI` on the physical branch.
    NoRoot { p_max: f64 },
}

/// The solved operating point of the power loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatingPoint {
    /// Battery current I [A] (> 0 discharge).
    pub current: f64,
    pub eval: VoltageEval,
    /// The current of the last evaluation and the Newton step taken from it:
    /// `current = evaluated_at + step`, and `eval` is the evaluation extrapolated by `step`
    /// (exact to round-off: |step| ≤ 1e-7 A, so the neglected terms are O(step²)).
    pub evaluated_at: f64,
    pub step: f64,
    /// Newton/bisection evaluations used.
    pub evaluations: u32,
}

const MAX_EVALS: u32 = 200;

/// Solve F(I) = α·I + (V(I) + ΔV)(I + ΔI) − P_req = 0 on the physical branch, starting from
/// `guess`, inside the stoichiometry domain of I (`Cell::current_domain` of the surface `bases`).
#[inline]
pub fn solve_current_in(
    cell: &Cell,
    bases: (f64, f64),
    (dom_lo, dom_hi): (f64, f64),
    p_req: f64,
    Sensors { delta_i, delta_v }: Sensors,
    alpha: f64,
    guess: f64,
) -> Result<OperatingPoint, SolveFailure> {
    // Work strictly inside the stoichiometry domain.
    let span = dom_hi - dom_lo;
    let mut lo = dom_lo; // F(lo) < 0 on the increasing branch (F → −∞ at the lower end)
    let mut right = dom_hi; // right end of the search region while no F > 0 point is known
    let mut hi: Option<f64> = None; // a point with F > 0
    let mut best_f = f64::NEG_INFINITY;
    let mut i = if guess.is_finite() && guess > dom_lo && guess < dom_hi {
        guess
    } else {
        0.5 * (dom_lo.max(-1e6) + dom_hi.min(1e6))
    };
    let eval_at = |i: f64| -> Option<(f64, f64, VoltageEval)> {
        let ev = cell.voltage(bases, i).ok()?;
        // ΔV is added last, so with ΔV = 0 these are bitwise the loop without it.
        let f = alpha * i + (ev.v + delta_v) * (i + delta_i) - p_req;
        let fp = alpha + ev.dv_di * (i + delta_i) + ev.v + delta_v;
        Some((f, fp, ev))
    };
    let scale = 1.0 + p_req.abs();
    for n in 1..=MAX_EVALS {
        let Some((f, fp, ev)) = eval_at(i) else {
            // Outside the domain through round-off at its very edge: step inward.
            i = if i <= lo { lo + 1e-9 * span } else { 0.5 * (lo + i) };
            continue;
        };
        best_f = best_f.max(f + p_req);
        if f == 0.0 || f.abs() <= 1e-15 * scale {
            return Ok(OperatingPoint { current: i, eval: ev, evaluated_at: i, step: 0.0, evaluations: n });
        }
        if f > 0.0 {
            hi = Some(i);
        } else if fp > 0.0 {
            lo = i;
        } else {
            right = i; // past the power maximum
        }
        let upper = hi.unwrap_or(right);
        let newton = if fp > 0.0 { i - f / fp } else { f64::NAN };
        // Quadratic convergence: once a Newton step is this small, the point after it is
        // exact to round-off (error ≈ |F''/2F'|·step² < 1e-15 A for this cell), and the
        // voltage there follows from the last evaluation to the same order.
        let step = newton - i;
        if newton > lo && newton < upper && step.abs() <= 1e-7 * (1.0 + i.abs()) {
            // Extrapolating the last evaluation by the (tiny) Newton step is exact to round-off;
            // a battery observer fed the same current repeats these operations bitwise.
            let mut done = ev;
            done.v += ev.dv_di * step;
            done.cs_n += cell.anode.cs_per_amp * step;
            done.cs_p += cell.cathode.cs_per_amp * step;
            return Ok(OperatingPoint { current: newton, eval: done, evaluated_at: i, step, evaluations: n });
        }
        let next = if newton > lo && newton < upper {
            newton
        } else if let Some(h) = hi {
            0.5 * (lo + h)
        } else {
            // No point above the request yet: bisect on the sign of F' towards the maximum.
            0.5 * (lo + right)
        };
        if (next - i).abs() <= 4.0 * f64::EPSILON * (1.0 + i.abs()) {
            return Ok(OperatingPoint { current: i, eval: ev, evaluated_at: i, step: 0.0, evaluations: n });
        }
        if hi.is_none() && (right - lo) <= 1e-12 * (1.0 + lo.abs()) {
            return Err(SolveFailure::NoRoot { p_max: best_f });
        }
        i = next;
    }
    match hi {
        Some(_) => {
            let ev = cell.voltage(bases, i).unwrap_or_default();
            Ok(OperatingPoint { current: i, eval: ev, evaluated_at: i, step: 0.0, evaluations: MAX_EVALS })
        }
        None => Err(SolveFailure::NoRoot { p_max: best_f }),
    }
}
