//! The noise question of `caev train --study`: without an attack, under typical sensor noise,
//! is every shipped defender as safe as no defender and quiet — with the detector off and at
//! the study's threshold — and what detection delay the threshold costs under attack.

use crate::cli::write_text;
use anyhow::Result;
use caev_core::leader::LeaderProfile as Leader;
use caev_core::noise::NoiseParams;
use caev_core::scenario::{run, Scenario};
use caev_core::{Attack, Defender, DefenderMode};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// The noise seed of the quiet check (the measurement used seed 4).
pub const SEED: u64 = 4;

/// One attack-free run: min(d − d_r), rms u_RL and the fraction of agent samples with
/// |r_v| > θ (the detector's false alarms; with θ = 0 every nonzero residual).
fn quiet_run(
    leader: Leader,
    mode: DefenderMode,
    policy: Option<Arc<dyn Defender>>,
    theta: f64,
) -> Result<(f64, f64, f64)> {
    let mut sc = Scenario { name: "quiet".into(), output_interval: 0.1, ..Default::default() };
    sc.leader.profile = leader;
    sc.stop_time = match leader.table() {
        Some(t) => (t.len() - 1) as f64,
        None => {
            sc.leader.initial_speed = 20.0;
            300.0
        }
    };
    sc.noise = NoiseParams::typical(1.0, SEED);
    sc.defender.mode = mode;
    sc.defender.threshold = theta;
    let (mut n, mut u2, mut alarms) = (0usize, 0.0, 0usize);
    let r = run(&sc, policy, |o| {
        n += 1;
        u2 += o.u_rl * o.u_rl;
        alarms += (o.r_v.abs() > theta) as usize;
    })?;
    let n = n.max(1) as f64;
    Ok((r.metrics.min_margin, (u2 / n).sqrt(), alarms as f64 / n))
}

/// Detection delay [s]: from the onset to the first 0.1-s sample where |r_v| > θ, on US06
/// from 100 s with typical noise (seed 4), and the run's max |e| with the baseline.
fn delay(delta_a: f64, delta_i: f64, theta: f64) -> Result<(f64, f64)> {
    let onset = 10.0;
    let mut sc =
        Scenario { name: "delay".into(), output_interval: 0.1, stop_time: 40.0, ..Default::default() };
    sc.leader.time_offset = 100.0;
    sc.noise = NoiseParams::typical(1.0, SEED);
    sc.defender.mode = DefenderMode::Baseline;
    sc.defender.threshold = theta;
    sc.attack = Attack::steps(delta_a, delta_i, onset);
    let mut first = f64::NAN;
    let r = run(&sc, None, |o| {
        if first.is_nan() && o.time > onset + 1e-9 && o.r_v.abs() > theta.max(1e-12) && o.u_rl != 0.0 {
            first = o.time;
        }
    })?;
    Ok((first - onset, r.metrics.max_abs_e))
}

/// A shipped defender of the check: name, mode, the policy it runs (for a caller's policy).
type Entry = (&'static str, DefenderMode, Option<Arc<dyn Defender>>);

/// Write `quiet.md` and `detection.md` for the selected policy and threshold `theta`.
pub fn write(out: &Path, selected: Arc<dyn Defender>, theta: f64) -> Result<(String, String)> {
    let leaders = [Leader::Us06, Leader::Udds, Leader::Hwfet, Leader::Constant];
    let mut md = format!(
        "Attack-free runs under typical sensor noise (seed {SEED}), whole cycles (constant leader: 20 m/s, 300 s). \
         `Δ margin` = min(d − d_r) − the undefended run's (target ≥ −0.02 m); target rms u_RL ≤ 0.1 m/s²; \
         `alarms` = fraction of 0.1-s samples with |r_v| > θ.\n\n\
         | leader | defender | θ [m/s²] | min(d − d_r) [m] | Δ margin [m] | rms u_RL [m/s²] | alarms | verdict |\n|---|---|---|---|---|---|---|---|\n"
    );
    for leader in leaders {
        let (off, _, _) = quiet_run(leader, DefenderMode::Off, None, 0.0)?;
        writeln!(md, "| {} | off | – | {off:.3} | 0.000 | 0.000 | – | – |", leader.name())?;
        let defenders: [Entry; 3] = [
            ("baseline", DefenderMode::Baseline, None),
            ("ppo (selected seed)", DefenderMode::Policy, Some(selected.clone())),
            ("ppo_paper", DefenderMode::PpoPaper, None),
        ];
        for (name, mode, policy) in defenders {
            for th in [0.0, theta] {
                let (m, rms, alarms) = quiet_run(leader, mode, policy.clone(), th)?;
                let ok = m - off >= -0.02 && rms <= 0.1;
                writeln!(
                    md,
                    "| {} | {name} | {th} | {m:.3} | {:.3} | {rms:.3} | {alarms:.5} | {} |",
                    leader.name(),
                    m - off,
                    if ok { "met" } else { "not met" }
                )?;
            }
        }
    }
    write_text(&out.join("quiet.md"), &md)?;
    let mut dm = format!(
        "Detection delay of the threshold: baseline, US06 from 100 s, typical noise (seed {SEED}), step attack at 10 s; \
         delay = first 0.1-s sample after the onset at which the defender acts on |r_v| > θ.\n\n\
         | Δa [m/s²] | ΔI [A] | delay θ = 0 [s] | max \\|e\\| θ = 0 [m] | delay θ = {theta} [s] | max \\|e\\| θ = {theta} [m] |\n|---|---|---|---|---|---|\n"
    );
    for (da, di) in [(0.5, 0.0), (1.0, 0.0), (2.0, 0.0), (5.0, 0.0), (0.0, -5.0), (0.0, -20.0), (0.0, 20.0)] {
        let (d0, e0) = delay(da, di, 0.0)?;
        let (d1, e1) = delay(da, di, theta)?;
        writeln!(dm, "| {da} | {di} | {d0:.1} | {e0:.3} | {d1:.1} | {e1:.3} |")?;
    }
    write_text(&out.join("detection.md"), &dm)?;
    Ok((md, dm))
}
