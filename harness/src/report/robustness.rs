//! Robustness of the defenders to measurement noise, through the FMU: the attack-free
//! residuals' distribution and false-alarm rates, Case 1 and the Case-2 thresholds at three
//! noise levels (none, typical automotive sensors, 3× typical), several seeds with the spread.
//!
//! The noise levels scale `caev_core::noise::TYPICAL_SIGMA` (sources in docs/SPEC.md
//! §12.3); they enter the FMU as its `noise.<channel>.sigma`
//! parameters. The PPO defender is the policy embedded in the FMU (trained without noise).

use super::Stages;
use crate::importer::{Fmu, ImportError};
use crate::run;
use crate::sweep::{bisect, Channel, Settings};
use caev_core::noise::TYPICAL_SIGMA;
use caev_core::{param, DefenderMode, Params};
use rayon::prelude::*;
use std::fmt::Write as _;

/// Why the robustness study could not run.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error("writing the report section: {0}")]
    Format(#[from] std::fmt::Error),
}

type Result<T, E = RobustnessError> = std::result::Result<T, E>;

/// The noise levels: (label, factor on the typical σ).
pub const LEVELS: [(&str, f64); 3] = [("none", 0.0), ("typical", 1.0), ("3× typical", 3.0)];
/// Seeds of the noisy levels (the noise-free level is deterministic: one run).
pub const SEEDS: [i32; 3] = [1, 2, 3];
/// The σ parameter of each measured channel, in the order of [`TYPICAL_SIGMA`].
const SIGMA_PARAMS: [&str; 7] = [
    param!(noise.gap.sigma),
    param!(noise.speed.sigma),
    param!(noise.accel.sigma),
    param!(noise.pred_speed.sigma),
    param!(noise.pred_accel.sigma),
    param!(noise.voltage.sigma),
    param!(noise.current.sigma),
];
/// Bisection tolerance of the thresholds here [m/s², A].
const TOL: f64 = 0.02;

/// One run's outcome.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    safe: bool,
    min_margin: f64,
    max_abs_e: f64,
    unsafe_time: f64,
}

/// A noise level: the factor on the typical σ and the seed.
#[derive(Debug, Clone, Copy)]
struct Noise {
    k: f64,
    seed: i32,
}

/// One run through a fresh instance ([`run::run`], the harness's attacked run): step attack
/// (Δa, ΔI) on the settings' window, with `noise`; stops early once unsafe when
/// `stop_when_unsafe`. `sample` sees (r_v, r_b) at every agent sample (every 0.1 s).
fn run(
    fmu: &Fmu,
    s: &Settings,
    defender: DefenderMode,
    (delta_a, delta_i): (f64, f64),
    noise: Noise,
    stop_when_unsafe: bool,
    mut sample: impl FnMut(f64, f64),
) -> Result<Outcome, ImportError> {
    let mut params = vec![(param!(noise.seed), noise.seed as f64)];
    for (name, sigma) in SIGMA_PARAMS.iter().zip(TYPICAL_SIGMA) {
        params.push((name, noise.k * sigma));
    }
    let per_sample = (0.1 / s.step).round().max(1.0) as u64;
    let dr = Params::default().cacc.dr;
    let (mut max_e, mut unsafe_time) = (0.0_f64, 0.0);
    let attack = s.step_attack(delta_a, delta_i);
    let setup = run::Setup {
        params: &params,
        outputs: &["e", "r_v", "r_b"],
        stop_when_unsafe,
        ..s.setup(defender, &attack)
    };
    // y: min_margin, d, u_rl, e, r_v, r_b.
    let o = run::run(fmu, &setup, |k, y| {
        if k == 0 {
            max_e = y[3].abs();
            return;
        }
        max_e = max_e.max(y[3].abs());
        if y[1] < dr {
            unsafe_time += s.step;
        }
        if k % per_sample == 0 {
            sample(y[4], y[5]);
        }
    })?;
    Ok(Outcome { safe: o.safe, min_margin: o.min_margin, max_abs_e: max_e, unsafe_time })
}

/// Largest safe magnitude by bisection to [`TOL`] on [0, upper] at noise level `k` (× the
/// typical σ) and `seed`; NaN when unsafe at 0.
pub fn threshold(
    fmu: &Fmu,
    defender: DefenderMode,
    ch: Channel,
    s: &Settings,
    k: f64,
    seed: i32,
) -> Result<f64> {
    let b = bisect(ch.upper(), TOL, None, |m| -> Result<bool> {
        Ok(run(fmu, s, defender, ch.inputs(m), Noise { k, seed }, true, |_, _| {})?.safe)
    })?;
    Ok(b.value)
}

/// Mean and sample standard deviation (0 for one value); NaNs are counted separately.
fn stats(v: &[f64]) -> (f64, f64, usize) {
    let ok: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let nan = v.len() - ok.len();
    if ok.is_empty() {
        return (f64::NAN, 0.0, nan);
    }
    let n = ok.len() as f64;
    let mean = ok.iter().sum::<f64>() / n;
    let sd = if ok.len() > 1 {
        (ok.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (mean, sd, nan)
}

fn cell(v: &[f64], digits: usize) -> String {
    let (m, sd, nan) = stats(v);
    let unsafe0 = if nan > 0 { format!(" ({nan}/{} unsafe at 0)", v.len()) } else { String::new() };
    if m.is_nan() {
        format!("unsafe at 0 ({nan}/{})", v.len())
    } else if v.len() > 1 {
        format!("{m:.digits$} ± {sd:.digits$}{unsafe0}")
    } else {
        format!("{m:.digits$}{unsafe0}")
    }
}

fn seeds_of(k: f64) -> &'static [i32] {
    if k == 0.0 {
        &SEEDS[..1]
    } else {
        &SEEDS
    }
}

/// A statistic of one run's (r_v, r_b) samples.
type Summary<'a> = dyn Fn(&[(f64, f64)]) -> f64 + 'a;

/// The robustness section of `out/reproduce/report.md`: the noise model, the attack-free
/// residuals, Case 1 and the Case-2 thresholds of each setting in `variants` under noise.
pub fn section(
    fmu: &Fmu,
    defenders: &[DefenderMode],
    variants: &[(&str, Settings)],
    stages: &Stages,
) -> Result<String> {
    let mut md = String::from("## Robustness to measurement noise\n\n");
    writeln!(
        md,
        "Measured channels (gap, ego speed and acceleration, predecessor speed and acceleration as received, voltage, \
         current sensor) carry Gaussian noise sampled at the agent period (0.1 s) and held; typical σ = {:?} \
         (m, m/s, m/s², m/s, m/s², V, A; sources in the spec). Levels: none, typical, 3× typical; the noisy levels over \
         seeds {:?}, mean ± sample standard deviation. The PPO policy is the embedded one, trained without noise. The \
         noise enters only the residual generators and the defenders' observation, not the CACC or the BMS.\n",
        TYPICAL_SIGMA, SEEDS
    )?;
    md += &residuals(fmu)?;
    md += &case1(fmu, defenders)?;
    md += &case2(fmu, defenders, variants, stages)?;
    Ok(md)
}

/// Attack-free residuals: their distribution and false-alarm rates at each level.
fn residuals(fmu: &Fmu) -> Result<String> {
    let mut md = String::from("### Attack-free residuals (US06, 600 s, no defender), per agent sample\n\n");
    md += "| noise | sd(r_v) [m/s²] | max \\|r_v\\| [m/s²] | P(\\|r_v\\| > 0.1) | P(\\|r_v\\| > 0.2) | P(\\|r_v\\| > 0.3) | sd(r_b) [mV] | P(\\|r_b\\| > 5 mV) | P(\\|r_b\\| > 10 mV) |\n|---|---|---|---|---|---|---|---|---|\n";
    let base = Settings::default();
    for (label, k) in LEVELS {
        let per_seed: Vec<Vec<(f64, f64)>> = seeds_of(k)
            .par_iter()
            .map(|&seed| -> Result<Vec<(f64, f64)>> {
                let mut v = Vec::with_capacity(6000);
                run(fmu, &base, DefenderMode::Off, (0.0, 0.0), Noise { k, seed }, false, |rv, rb| {
                    v.push((rv, rb))
                })?;
                Ok(v)
            })
            .collect::<Result<_>>()?;
        let col = |f: &Summary<'_>| -> Vec<f64> { per_seed.iter().map(|v| f(v)).collect() };
        let sd = |v: &[f64]| {
            let n = v.len() as f64;
            let m = v.iter().sum::<f64>() / n;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
        };
        let frac = |v: &[(f64, f64)], f: &dyn Fn(&(f64, f64)) -> bool| {
            v.iter().filter(|x| f(x)).count() as f64 / v.len() as f64
        };
        let rv_sd = col(&|v| sd(&v.iter().map(|x| x.0).collect::<Vec<_>>()));
        let rv_max = col(&|v| v.iter().map(|x| x.0.abs()).fold(0.0, f64::max));
        let p = |tau: f64| col(&|v| frac(v, &|x| x.0.abs() > tau));
        let rb_sd = col(&|v| 1e3 * sd(&v.iter().map(|x| x.1).collect::<Vec<_>>()));
        let pb = |tau: f64| col(&|v| frac(v, &|x| x.1.abs() > tau));
        writeln!(
            md,
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&rv_sd, 4),
            cell(&rv_max, 4),
            cell(&p(0.1), 4),
            cell(&p(0.2), 4),
            cell(&p(0.3), 4),
            cell(&rb_sd, 3),
            cell(&pb(0.005), 4),
            cell(&pb(0.010), 4)
        )?;
    }
    md += "\nWithout noise the nominal residuals are 0 to round-off (no false alarm at any threshold); with noise r_v is \
           roughly the accelerometer's σ (the measured a enters r_v directly), and a detector must set its threshold \
           above the noise's tail — the false-alarm columns give the rate per 0.1-s sample.\n\n";
    Ok(md)
}

/// Case 1 under noise, per defender and level.
fn case1(fmu: &Fmu, defenders: &[DefenderMode]) -> Result<String> {
    let (da, di) = run::case1_attack();
    let mut md = format!("### Case 1 (Δa = +{da} m/s², ΔI = −{} A from t = 0, US06)\n\n", -di);
    md += "| defender | noise | min(d − d_r) [m] | max \\|e\\| [m] | time d < d_r [s] |\n|---|---|---|---|---|\n";
    let base = Settings::default();
    let plan: Vec<(DefenderMode, usize, i32)> = defenders
        .iter()
        .flat_map(|&d| {
            (0..LEVELS.len()).flat_map(move |l| seeds_of(LEVELS[l].1).iter().map(move |&s| (d, l, s)))
        })
        .collect();
    let all: Vec<Outcome> = plan
        .par_iter()
        .map(|&(d, l, seed)| {
            run(fmu, &base, d, (da, di), Noise { k: LEVELS[l].1, seed }, false, |_, _| {})
                .map_err(RobustnessError::from)
        })
        .collect::<Result<_>>()?;
    for &d in defenders {
        for (l, (label, _)) in LEVELS.iter().enumerate() {
            let outs: Vec<Outcome> = plan
                .iter()
                .zip(&all)
                .filter(|((pd, pl, _), _)| (*pd, *pl) == (d, l))
                .map(|(_, &o)| o)
                .collect();
            let f = |g: &dyn Fn(&Outcome) -> f64| outs.iter().map(g).collect::<Vec<f64>>();
            writeln!(
                md,
                "| {d} | {label} | {} | {} | {} |",
                cell(&f(&|o| o.min_margin), 3),
                cell(&f(&|o| o.max_abs_e), 3),
                cell(&f(&|o| o.unsafe_time), 1)
            )?;
        }
    }
    Ok(md)
}

/// The Case-2 thresholds under noise, per setting, defender, channel and level: every
/// bisection (one per seed) in parallel, the tables in order.
fn case2(
    fmu: &Fmu,
    defenders: &[DefenderMode],
    variants: &[(&str, Settings)],
    stages: &Stages,
) -> Result<String> {
    let mut plan = Vec::new();
    for (v, _) in variants.iter().enumerate() {
        for &d in defenders {
            for ch in [Channel::DeltaA, Channel::DeltaI] {
                for (l, (_, k)) in LEVELS.iter().enumerate() {
                    for &seed in seeds_of(*k) {
                        plan.push((v, d, ch, l, seed));
                    }
                }
            }
        }
    }
    let pb = stages.runs(plan.len() as u64, "noisy thresholds (bisections)");
    let th: Vec<f64> = plan
        .par_iter()
        .map(|&(v, d, ch, l, seed)| {
            let t = threshold(fmu, d, ch, &variants[v].1, LEVELS[l].1, seed);
            pb.inc(1);
            t
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    let of = |v: usize, d: DefenderMode, ch: Channel, l: usize| -> Vec<f64> {
        plan.iter()
            .zip(&th)
            .filter(|((pv, pd, pc, pl, _), _)| (*pv, *pd, *pc, *pl) == (v, d, ch, l))
            .map(|(_, &t)| t)
            .collect()
    };
    let mut md = String::new();
    writeln!(md, "\n### Case 2 thresholds under noise (bisection to {TOL})\n")?;
    for (v, (vlabel, _)) in variants.iter().enumerate() {
        writeln!(
            md,
            "#### {vlabel}\n\n| defender | channel | {} |\n|---|---|---|---|---|",
            LEVELS.map(|l| l.0).join(" | ")
        )?;
        for &d in defenders {
            for ch in [Channel::DeltaA, Channel::DeltaI] {
                let cells: Vec<String> = (0..LEVELS.len()).map(|l| cell(&of(v, d, ch, l), 2)).collect();
                writeln!(md, "| {d} | {} [{}] | {} |", ch.name(), ch.unit(), cells.join(" | "))?;
            }
        }
        md += "\n";
    }
    Ok(md)
}
