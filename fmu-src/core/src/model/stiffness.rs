//! Stiffness limits of the integration [SPEC §9]: whether fixed-step RK4 with the internal
//! step h (and the battery observer's held output injection) is stable on the linear fast
//! dynamics the model integrates. A combination of parameters that is not is refused before a
//! run starts, with the parameters, the value and the bound in the message ([`StiffnessError`]).
//!
//! RK4 on `ẋ = μx` multiplies the state by `R(hμ) = 1 + z + z²/2 + z³/6 + z⁴/24` (z = hμ) per
//! step. The modes checked, for every power-path gain g the vehicle can see ([`power_gains`]):
//! - the vehicle/CACC closed loop [d, w, a] moving: the roots of
//!   `τs³ + (1 + g·h·k_d)s² + g(k_d + h·k_p)s + g·k_p` (complex ones included);
//!   brakes holding at rest: `−(1 + g·k_d·h)/τ`; BMS window saturated (u constant): `−1/τ`;
//! - the motion estimator: `−λ` (λ = 1/τ when `residual.lambda` = 0);
//! - each particle's diffusion: real modes in `[−κ_M·D/Δ², 0]` (Δ = R/M, κ_M ≈ 4.12 from the
//!   discrete operator), with the existing margin `h·|λ|max ≤ 2.7` (RK4's real-axis limit is
//!   2.785);
//! - the battery observer: its output injection `ℓ·(V − V̂)` is held over each step (forward
//!   Euler), so the voltage error maps by `1 − h·ℓ·g_V` per step, g_V the cell's voltage
//!   sensitivity to the injected stoichiometry shift; required: `h·ℓ·g_V ≤ 1` with g_V the
//!   largest OCP slopes over the cell's window (half the Euler limit 2: an observer driven out of
//!   the window by a biased current sensor sees steeper slopes).
//!
//! A decaying or neutral mode (Re μ ≤ 0) must lie in RK4's stability region, `|R(hμ)| ≤ 1`
//! (plus 10⁻¹² for round-off on the imaginary axis). A mode that grows in the model itself (an
//! unstable controller setting, e.g. a powertrain lag far above the headway) is physics, not
//! an integration artefact; it is accepted while RK4 follows its growth to 0.1 % per step,
//! `|R(hμ)·e^{−hμ} − 1| ≤ 10⁻³` (|hμ| ≲ 0.65).
//!
//! [`check_vehicle`] takes the gains as arguments, so it can be called again when they change
//! during a run; it allocates only when it fails.

use super::params::{MAX_INTERNAL_STEP, MIN_INTERNAL_STEP};
use crate::battery::{ocp_anode, ocp_cathode, Cell};
use crate::bms::PowerLoop;
use crate::cacc::CaccParams;
use crate::error::{round_sig, sig4};
pub use crate::error::{Remedy, StiffnessError};
use crate::Params;
use nalgebra::Complex;

type C64 = Complex<f64>;

/// Relative accuracy per step RK4 must keep on a mode that grows in the model itself.
const GROWTH_TOLERANCE: f64 = 1e-3;
/// Round-off allowance on |R| for neutral modes (on the imaginary axis |R| is 1 − O(z⁶)).
const NEUTRAL_TOLERANCE: f64 = 1e-12;
/// `h·ℓ·g_V` allowed on the battery observer's held injection (forward Euler is stable to 2).
pub const OBSERVER_MARGIN: f64 = 1.0;
/// Number of power-path gains sampled over the voltage window in the literal mode.
pub const GAINS: usize = 5;

/// RK4's stability function `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`.
pub fn rk4_factor(z: C64) -> C64 {
    C64::new(1.0, 0.0) + z * (1.0 + z * 0.5 * (1.0 + z * (1.0 / 3.0) * (1.0 + z * 0.25)))
}

/// Whether one RK4 step is faithful on the mode `ẋ = μx` with `z = hμ`: inside the stability
/// region for a decaying or neutral mode, the growth to 0.1 % for a growing one.
pub fn rk4_faithful(z: C64) -> bool {
    if !(z.re.is_finite() && z.im.is_finite()) {
        return false;
    }
    // A real part at round-off level of |z| (a root computed off the imaginary axis) is neutral.
    if z.re <= 1e-9 * z.norm() {
        rk4_factor(z).norm() <= 1.0 + NEUTRAL_TOLERANCE
    } else {
        (rk4_factor(z) * (-z).exp() - 1.0).norm() <= GROWTH_TOLERANCE
    }
}

/// The largest step h with every step in (0, h] faithful on the mode μ ([`rk4_faithful`]);
/// +inf for μ = 0, 0 for a non-finite μ.
pub fn rk4_max_step(mu: C64) -> f64 {
    let r = mu.norm();
    if r == 0.0 {
        return f64::INFINITY;
    }
    if !r.is_finite() {
        return 0.0;
    }
    let dir = mu / r;
    // Every boundary of the faithful set lies within |z| < 3 (the stability region reaches
    // 2.785 on the real axis and 2√2 on the imaginary one); scan to the first exit, then bisect.
    let ok = |s: f64| rk4_faithful(dir * s);
    let (mut lo, mut hi) = (0.0, f64::NAN);
    for k in 1..=400 {
        let s = k as f64 * 0.01;
        if !ok(s) {
            hi = s;
            break;
        }
        lo = s;
    }
    if hi.is_nan() {
        return lo / r;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo / r
}

/// The roots of `a3·s³ + a2·s² + a1·s + a0` (a3 > 0), over the whole f64 range (the cubic is
/// scaled to coefficients ≤ 1 first); `None` when a coefficient is not finite.
pub fn cubic_roots(a3: f64, a2: f64, a1: f64, a0: f64) -> Option<[C64; 3]> {
    let (b2, b1, b0) = (a2 / a3, a1 / a3, a0 / a3);
    if !(a3 > 0.0 && b2.is_finite() && b1.is_finite() && b0.is_finite()) {
        return None;
    }
    let sigma = b2.abs().max(b1.abs().sqrt()).max(b0.abs().cbrt());
    if sigma == 0.0 {
        return Some([C64::new(0.0, 0.0); 3]);
    }
    // x = s/σ: x³ + c2 x² + c1 x + c0 with |c| ≤ 1, so every root has |x| ≤ 2.
    let (c2, c1, c0) = (b2 / sigma, b1 / sigma / sigma, b0 / sigma / sigma / sigma);
    let q = |x: f64| ((x + c2) * x + c1) * x + c0;
    let (mut lo, mut hi) = (-3.0, 3.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if q(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let r = 0.5 * (lo + hi);
    // Deflate: q(x) = (x − r)(x² + p x + s).
    let p = c2 + r;
    let s = c1 + r * p;
    let disc = p * p - 4.0 * s;
    let (x1, x2) = if disc >= 0.0 {
        let t = -0.5 * (p + disc.sqrt().copysign(p));
        let other = if t != 0.0 { s / t } else { 0.0 };
        (C64::new(t, 0.0), C64::new(other, 0.0))
    } else {
        let im = 0.5 * (-disc).sqrt();
        (C64::new(-0.5 * p, im), C64::new(-0.5 * p, -im))
    };
    Some([C64::new(r, 0.0) * sigma, x1 * sigma, x2 * sigma])
}

/// The gains g = ∂u/∂u_cmd the power path can give the vehicle: 1 for the ideal loop; for the
/// literal one `K_b·V/(1 + K_b·V)` at [`GAINS`] voltages over [v_min, v_max] (dV/dI neglected).
pub fn power_gains(p: &Params) -> [f64; GAINS] {
    match p.bms.mode {
        PowerLoop::Ideal => [1.0; GAINS],
        PowerLoop::Literal => {
            let (lo, hi) = (p.battery.v_min, p.battery.v_max);
            std::array::from_fn(|k| {
                let v = lo + (hi - lo) * k as f64 / (GAINS - 1) as f64;
                p.bms.kb * v / (1.0 + p.bms.kb * v)
            })
        }
    }
}

/// Every mode of the vehicle/CACC loop for power-path gain `g`: moving (the cubic's roots),
/// braked at rest, BMS saturated; `None` when a coefficient overflows.
pub fn vehicle_modes(c: &CaccParams, tau: f64, g: f64) -> Option<[C64; 5]> {
    let a2 = 1.0 + g * c.h * c.kd;
    let [m1, m2, m3] = cubic_roots(tau, a2, g * (c.kd + c.h * c.kp), g * c.kp)?;
    Some([m1, m2, m3, C64::new(-a2 / tau, 0.0), C64::new(-1.0 / tau, 0.0)])
}

/// The gains without repeats of the one before (the ideal loop's are all 1).
fn distinct(gains: &[f64]) -> impl Iterator<Item = &f64> {
    gains.iter().enumerate().filter(|(k, g)| *k == 0 || gains[k - 1] != **g).map(|(_, g)| g)
}

/// The largest internal step faithful on every vehicle/CACC mode for the gains `gains`.
fn vehicle_max_step(c: &CaccParams, tau: f64, gains: &[f64]) -> f64 {
    let mut h = f64::INFINITY;
    for &g in distinct(gains) {
        match vehicle_modes(c, tau, g) {
            Some(modes) => modes.iter().for_each(|mu| h = h.min(rk4_max_step(*mu))),
            None => return 0.0,
        }
    }
    h
}

/// The vehicle/CACC mode of the gains `gains` that RK4 with step `h` handles worst (the
/// largest |R(hμ)|), if any is not faithful.
fn vehicle_worst_mode(c: &CaccParams, tau: f64, gains: &[f64], h: f64) -> Option<C64> {
    let mut worst: Option<(f64, C64)> = None;
    for &g in distinct(gains) {
        let Some(modes) = vehicle_modes(c, tau, g) else {
            return Some(C64::new(f64::NEG_INFINITY, 0.0));
        };
        for mu in modes {
            if !rk4_faithful(mu * h) {
                let r = rk4_factor(mu * h).norm();
                if worst.is_none_or(|(w, _)| !(r <= w)) {
                    worst = Some((r, mu));
                }
            }
        }
    }
    worst.map(|(_, mu)| mu)
}

/// Check the vehicle/CACC loop with gains `c` (k_p, k_d, h), lag `tau` and power-path gains
/// `gains` ([`power_gains`]) against RK4 with the internal step `h`. Call it again when the
/// gains change during a run.
pub fn check_vehicle(c: &CaccParams, tau: f64, gains: &[f64], h: f64) -> Result<(), StiffnessError> {
    let Some(mu) = vehicle_worst_mode(c, tau, gains, h) else {
        return Ok(());
    };
    // What would be faithful, each with the other values as they are: a longer lag, smaller
    // gains or headway (the modes slow down with each), a shorter step.
    let ok = |c: &CaccParams, t: f64| vehicle_worst_mode(c, t, gains, h).is_none();
    let mut remedies = Vec::new();
    if let Some(t) = passing_bound(tau, true, |t| ok(c, t)) {
        remedies.push(Remedy::at_least("vehicle.tau", t, "s"));
    }
    type Field = fn(&mut CaccParams) -> &mut f64;
    let fields: [(&'static str, &'static str, Field); 3] = [
        ("cacc.kp", "1/s2", |c| &mut c.kp),
        ("cacc.kd", "1/s", |c| &mut c.kd),
        ("cacc.h", "s", |c| &mut c.h),
    ];
    for (name, unit, field) in fields {
        let mut probe = *c;
        let x0 = *field(&mut probe);
        let ok_at = |x: f64| {
            let mut q = *c;
            *field(&mut q) = x;
            ok(&q, tau)
        };
        if let Some(x) = passing_bound(x0, false, ok_at) {
            remedies.push(Remedy::at_most(name, x, unit));
        }
    }
    remedies.extend(step_remedy(vehicle_max_step(c, tau, gains)));
    Err(StiffnessError {
        subsystem: "vehicle/CACC closed loop",
        parameters: vec![
            ("vehicle.tau", tau, "s"),
            ("cacc.kp", c.kp, "1/s2"),
            ("cacc.kd", c.kd, "1/s"),
            ("cacc.h", c.h, "s"),
        ],
        internal_step: h,
        method: "RK4",
        detail: mode_detail(mu, h),
        remedies,
    })
}

/// Check the vehicle/CACC loop run by a tampered controller, gains k_p·(1 + δ_kp),
/// k_d·(1 + δ_kd), h·(1 + δ_h) (`delta` = [δ_kp, δ_kd, δ_h], the inputs `attack.delta_*`),
/// against RK4 with the internal step [SPEC §17.4]. The error names the inputs with the
/// parameters, and its remedies bound the inputs (a gain bound `x` becomes `δ ≤ x/gain − 1`).
pub fn check_tampered(p: &Params, delta: [f64; 3]) -> Result<(), StiffnessError> {
    let c = p.cacc.tampered(delta[0], delta[1], delta[2]);
    let Err(mut e) = check_vehicle(&c, p.vehicle.tau, &power_gains(p), p.solver.internal_step) else {
        return Ok(());
    };
    let untampered = [("cacc.kp", p.cacc.kp), ("cacc.kd", p.cacc.kd), ("cacc.h", p.cacc.h)];
    let inputs = [crate::inputs::DELTA_KP, crate::inputs::DELTA_KD, crate::inputs::DELTA_H];
    e.remedies = std::mem::take(&mut e.remedies)
        .into_iter()
        .filter_map(|r| match untampered.iter().position(|(name, _)| *name == r.name) {
            None => Some(r),
            // A remedy on an input can only be met inside its range (δ > −1).
            Some(k) => {
                let (g, b) = (untampered[k].1, r.bound / untampered[k].1 - 1.0);
                (g > 0.0 && b.is_finite() && b > -1.0).then(|| Remedy {
                    name: inputs[k],
                    at_least: r.at_least,
                    bound: round_sig(b, r.at_least),
                    unit: "",
                })
            }
        })
        .collect();
    e.subsystem = "vehicle/CACC closed loop with the tampered controller";
    let shown = (0..3).map(|k| (inputs[k], delta[k], ""));
    e.parameters.splice(0..0, shown);
    Err(e)
}

/// The bound nearest to `x0` (which fails) where `ok` starts to hold, searching up (`up`) or
/// down by factors of 2 and bisecting in log x, rounded to 4 significant digits on the passing
/// side; `None` if 2000 doublings (or halvings to below 1e-300) find no passing value.
fn passing_bound(x0: f64, up: bool, ok: impl Fn(f64) -> bool) -> Option<f64> {
    if !(x0.is_finite() && x0 > 0.0) {
        return None;
    }
    let (mut fail, mut pass) = (x0, f64::NAN);
    for _ in 0..2000 {
        let x = if up { fail * 2.0 } else { fail * 0.5 };
        if !(x.is_finite() && x > 1e-300) {
            break;
        }
        if ok(x) {
            pass = x;
            break;
        }
        fail = x;
    }
    if pass.is_nan() {
        return None;
    }
    for _ in 0..60 {
        let mid = fail.sqrt() * pass.sqrt();
        if ok(mid) {
            pass = mid
        } else {
            fail = mid
        }
    }
    let shown = round_sig(pass, up);
    Some(if ok(shown) { shown } else { pass })
}

fn mode_detail(mu: C64, h: f64) -> String {
    if !mu.re.is_finite() {
        return "its modes are too fast to compute (a coefficient of its characteristic polynomial \
                overflows)"
            .into();
    }
    let z = mu * h;
    let shown = if mu.im == 0.0 {
        format!("{} 1/s", sig4(mu.re))
    } else {
        format!("{} {} {}i 1/s", sig4(mu.re), if mu.im < 0.0 { '-' } else { '+' }, sig4(mu.im.abs()))
    };
    if z.re <= 1e-9 * z.norm() {
        let r = rk4_factor(z).norm();
        let r = if r.is_finite() { format!("= {} > 1", sig4(r)) } else { "≫ 1 (it overflows)".into() };
        format!("its mode μ = {shown} gives |R(h·μ)| {r}: the step amplifies instead of damping")
    } else {
        format!(
            "its mode μ = {shown} grows in the model itself faster than RK4 can follow \
             (|R(h·μ)·exp(−h·μ) − 1| = {} > {GROWTH_TOLERANCE})",
            sig4((rk4_factor(z) * (-z).exp() - 1.0).norm())
        )
    }
}

/// Check the motion estimator's pole −λ against RK4 with step `h`.
pub fn check_estimator(p: &Params) -> Result<(), StiffnessError> {
    let h = p.solver.internal_step;
    let tau = p.vehicle.tau;
    let lambda = p.residual.effective_lambda(tau);
    let mu = C64::new(-lambda, 0.0);
    if rk4_faithful(mu * h) {
        return Ok(());
    }
    let limit = rk4_max_step(C64::new(-1.0, 0.0));
    let mut parameters = vec![("residual.lambda", p.residual.lambda, "1/s")];
    let mut detail =
        format!("its pole −λ = {} 1/s gives h·λ = {} > {}", sig4(-lambda), sig4(h * lambda), sig4(limit));
    if p.residual.lambda == 0.0 {
        parameters.push(("vehicle.tau", tau, "s"));
        detail = format!("residual.lambda = 0 selects λ = 1/vehicle.tau; {detail}");
    }
    Err(StiffnessError {
        subsystem: "motion estimator",
        parameters,
        internal_step: h,
        method: "RK4",
        detail,
        remedies: [Remedy::at_most("residual.lambda", round_sig(limit / h, false), "1/s")]
            .into_iter()
            .chain(step_remedy(limit / lambda))
            .collect(),
    })
}

/// The largest slope of the voltage with respect to the observer's injected shift
/// (θ_n + δ, θ_p − δ): max |U_n'| over the anode's window plus max |U_p'| over the cathode's,
/// along the cell's lithium-inventory line between 0 % and 100 % state of charge [V].
pub fn observer_sensitivity(cell: &Cell) -> f64 {
    const N: usize = 65;
    let (t0, t1) = (cell.theta_n_empty, cell.theta_n_full);
    let (mut sn, mut sp) = (0.0f64, 0.0f64);
    for k in 0..N {
        let tn = t0 + (t1 - t0) * k as f64 / (N - 1) as f64;
        let tp = cell.inventory_theta_p(tn);
        sn = sn.max(ocp_anode(tn).1.abs());
        sp = sp.max(ocp_cathode(tp).1.abs());
    }
    sn + sp
}

/// Check the battery observer's held output injection: `h·ℓ·g_V ≤ 1`.
pub fn check_observer(p: &Params, cell: &Cell) -> Result<(), StiffnessError> {
    let (h, l) = (p.solver.internal_step, p.residual.observer_gain);
    let g = observer_sensitivity(cell);
    let x = h * l * g;
    if x <= OBSERVER_MARGIN {
        return Ok(());
    }
    Err(StiffnessError {
        subsystem: "battery observer's voltage injection",
        parameters: vec![("residual.observer_gain", l, "1/(V.s)")],
        internal_step: h,
        method: "its zero-order hold over the step",
        detail: format!(
            "the injection ℓ·(V − V̂) is held over each step, so the voltage error maps by 1 − h·ℓ·g \
             per step, with the cell's voltage sensitivity g = {} V over its window; h·ℓ·g = {} > \
             {OBSERVER_MARGIN}",
            sig4(g),
            sig4(x)
        ),
        remedies: [Remedy::at_most(
            "residual.observer_gain",
            round_sig(OBSERVER_MARGIN / (h * g), false),
            "1/(V.s)",
        )]
        .into_iter()
        .chain(step_remedy(OBSERVER_MARGIN / (l * g)))
        .collect(),
    })
}

/// Every stiffness limit of a model with parameters `p` on its cell `cell`: the particles, the
/// vehicle/CACC loop, the motion estimator and the battery observer.
pub fn check(p: &Params, cell: &Cell) -> Result<(), StiffnessError> {
    cell.check_particles(p.solver.internal_step, MIN_INTERNAL_STEP)?;
    check_vehicle(&p.cacc, p.vehicle.tau, &power_gains(p), p.solver.internal_step)?;
    check_estimator(p)?;
    check_observer(p, cell)
}

/// "solver.internal_step ≤ h_max" (rounded down), unless no allowed step is that short.
fn step_remedy(h_max: f64) -> Option<Remedy> {
    Remedy::internal_step(h_max, MIN_INTERNAL_STEP, MAX_INTERNAL_STEP)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_region_meets_the_axes_where_the_literature_says() {
        // Real axis: −2.785293563…; imaginary axis: ±2√2.
        let real = rk4_max_step(C64::new(-1.0, 0.0));
        assert!((real - 2.785_293_563_405_282).abs() < 1e-9, "{real}");
        let imag = rk4_max_step(C64::new(0.0, 1.0));
        assert!((imag - 8f64.sqrt()).abs() < 1e-6, "{imag}");
        assert_eq!(rk4_max_step(C64::new(0.0, 0.0)), f64::INFINITY);
        assert_eq!(rk4_max_step(C64::new(f64::NEG_INFINITY, 0.0)), 0.0);
        // A growing mode: followed to 0.1 % per step up to |z| ≈ 0.65.
        let grow = rk4_max_step(C64::new(1.0, 0.0));
        assert!(grow > 0.5 && grow < 0.8, "{grow}");
    }

    #[test]
    fn cubic_roots_match_closed_forms_over_the_f64_range() {
        // (s + 1)(s + 2)(s + 3) and, scaled by 1e100, (s + 1e100)(s² + 1e200).
        let r = cubic_roots(1.0, 6.0, 11.0, 6.0).unwrap();
        let mut re: Vec<f64> = r.iter().map(|z| z.re).collect();
        re.sort_by(f64::total_cmp);
        for (got, want) in re.iter().zip([-3.0, -2.0, -1.0]) {
            assert!((got - want).abs() < 1e-12, "{r:?}");
        }
        let r = cubic_roots(1.0, 1e100, 1e200, 1e300).unwrap();
        assert!(r.iter().any(|z| (z.re + 1e100).abs() < 1e88 && z.im.abs() < 1e88), "{r:?}");
        assert!(r.iter().any(|z| z.re.abs() < 1e88 && (z.im - 1e100).abs() < 1e88), "{r:?}");
        assert!(cubic_roots(1e-300, 1e300, 1.0, 1.0).is_none(), "overflowing coefficients");
        assert_eq!(cubic_roots(1.0, 0.0, 0.0, 0.0).unwrap(), [C64::new(0.0, 0.0); 3]);
    }

    #[test]
    fn vehicle_modes_factor_for_tau_equal_to_h() {
        // τ = h: τs³ + (1 + τk_d)s² + (k_d + τk_p)s + k_p = (τs + 1)(s² + k_d s + k_p).
        let c = CaccParams::default();
        let modes = vehicle_modes(&c, c.h, 1.0).unwrap();
        let disc = c.kd * c.kd - 4.0 * c.kp;
        let want = [
            C64::new(-1.0 / c.h, 0.0),
            C64::new(-0.5 * c.kd, 0.5 * (-disc).sqrt()),
            C64::new(-0.5 * c.kd, -0.5 * (-disc).sqrt()),
        ];
        for w in want {
            assert!(modes[..3].iter().any(|m| (m - w).norm() < 1e-12), "{modes:?} lacks {w}");
        }
    }
}
