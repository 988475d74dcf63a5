//! The string-stability study of `caev reproduce`: a platoon of 8 on US06 with the attack on
//! follower 1 (the paper's Case 1 and a Case-2 magnitude) under every defender mode, through
//! the FMU with the master; tables, figures and the comparison with the CACC's condition.

use super::figures;
use super::study::{self, PlatoonRun};
use super::system::{Follower, Platoon};
use super::theory::{self, Gains};
use super::{io, Result};
use crate::importer::Fmu;
use crate::modes;
use crate::run::case1_attack;
use crate::ssp::master::{Loaded, Options};
use caev_core::leader::LeaderProfile;
use caev_core::{param, DefenderMode};
use std::fmt::Write as _;
use std::path::Path;

/// Platoon length of the study.
pub const N: usize = 8;

/// The attacks on follower 1: (label, file stem, Δa, ΔI): Case 1 (the core's) and a Case-2
/// magnitude.
pub fn cases() -> [(String, &'static str, f64, f64); 2] {
    let (da, di) = case1_attack();
    [
        (format!("Case 1: Δa = {da} m/s², ΔI = −{} A on follower 1 from t = 0", -di), "case1", da, di),
        ("Case-2 magnitude: Δa = 5 m/s² on follower 1 from t = 0".into(), "case2_da5", 5.0, 0.0),
    ]
}

/// The CACC gains as the FMU declares them (start values).
pub fn gains_of(fmu: &Fmu) -> Gains {
    let g = Gains::default();
    let get = |n: &str, d: f64| fmu.variable(n).ok().and_then(|v| v.start).unwrap_or(d);
    Gains {
        h: get(param!(cacc.h), g.h),
        kp: get(param!(cacc.kp), g.kp),
        kd: get(param!(cacc.kd), g.kd),
        tau: get(param!(vehicle.tau), g.tau),
    }
}

/// The defenders of the study (the FMU always embeds the PPO policy).
const DEFENDERS: [DefenderMode; 4] =
    [DefenderMode::Off, DefenderMode::Baseline, DefenderMode::Ppo, DefenderMode::Oracle];

/// One study run: the platoon written as a package and run by the master; with d_r.
pub fn run_case(
    fmu_path: &Path,
    ssp: &Path,
    da: f64,
    di: f64,
    mode: DefenderMode,
) -> Result<(PlatoonRun, f64)> {
    let mut followers = vec![Follower { defender: mode, ..Follower::default() }; N];
    followers[0].delta_a = da;
    followers[0].delta_i = di;
    let p = Platoon {
        cycle: caev_core::leader::LeaderProfile::Us06,
        followers,
        stop_time: 600.0,
        step: 0.01,
        stop_and_go: None,
    };
    p.write_package(fmu_path, ssp)?;
    let loaded = Loaded::open(ssp)?;
    let opts = Options { start: 0.0, stop: 600.0, step: 0.01, parallel: true };
    let dr = loaded.real_parameter(0, param!(cacc.dr)).unwrap_or(0.0);
    Ok((study::run(&loaded, &opts, None, 10)?, dr))
}

fn row(s: &mut String, label: &str, values: impl Iterator<Item = String>) {
    let _ = write!(s, "| {label} |");
    for v in values {
        let _ = write!(s, " {v} |");
    }
    s.push('\n');
}

/// The attack's effect on follower i: Δe_i = e_i(attack) − e_i(nominal, same defender), and
/// ‖Δe_i‖₂ from the 0.1-s samples.
pub fn effect(attacked: &PlatoonRun, nominal: &PlatoonRun) -> Vec<f64> {
    let dt = if attacked.t.len() > 1 { attacked.t[1] - attacked.t[0] } else { 0.0 };
    attacked
        .e
        .iter()
        .zip(&nominal.e)
        .map(|(a, b)| (a.iter().zip(b).skip(1).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() * dt).sqrt())
        .collect()
}

/// Below this ‖Δe‖₂ [m·√s] a follower is taken as unaffected (ratios are not formed).
const UNAFFECTED: f64 = 1e-9;

fn ratio_text(prev: f64, this: f64) -> String {
    if prev < UNAFFECTED {
        "— (no effect upstream)".into()
    } else {
        format!("{:.4}", this / prev)
    }
}

/// Whether the attack's effect decays down the string, in numbers.
fn verdict(r: &PlatoonRun, eff: &[f64]) -> String {
    let mut s = format!(
        "max |e| {:.3} m at follower 1, {:.4} m at follower {N}; ‖Δe_1‖₂ = {:.4} m·√s",
        r.stats[0].max_abs_e,
        r.stats[N - 1].max_abs_e,
        eff[0]
    );
    if eff[0] < UNAFFECTED {
        s += ": the defender cancels the attack on follower 1 entirely, nothing propagates";
        return s;
    }
    let ratios: Vec<f64> = eff.windows(2).map(|w| w[1] / w[0]).collect();
    let tail = &ratios[1..];
    let lo = tail.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = tail.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let _ = write!(
        s,
        " → ‖Δe_{N}‖₂ = {:.3e} (×{:.2e}); ‖Δe_2‖₂/‖Δe_1‖₂ = {:.4}, ‖Δe_i‖₂/‖Δe_(i−1)‖₂ for i = 3…{N} in [{lo:.4}, {hi:.4}]: \
         the effect {} down the string",
        eff[N - 1],
        eff[N - 1] / eff[0],
        ratios[0],
        if ratios.iter().all(|&x| x < 1.0) { "decays" } else { "grows somewhere" }
    );
    s
}

/// Run the study: figures into `out`, packages into `out/platoon`; returns the report section.
pub fn section(fmu_path: &Path, out: &Path) -> Result<String> {
    let packages = out.join("platoon");
    std::fs::create_dir_all(&packages).map_err(io(format!("{}: cannot create", packages.display())))?;
    let fmu = Fmu::open(fmu_path)?;
    let external = modes::code(LeaderProfile::External)?;
    let mut md = theory_text(&gains_of(&fmu), &packages, external);
    let (nominal, nominal_md) = nominal_runs(fmu_path, &packages)?;
    md += &nominal_md;
    for (label, stem, da, di) in cases() {
        md += &attacked(fmu_path, out, &packages, (&label, stem, da, di), &nominal)?;
    }
    Ok(md)
}

/// The section's opening: the setting (`external`: the external leader's code) and the CACC's
/// string-stability condition for `g`.
fn theory_text(g: &Gains, packages: &Path, external: u32) -> String {
    let (w_peak, peak) = theory::peak_gain(g);
    format!(
        "## String stability: a platoon of {N} on US06, attack on follower 1\n\n\
         Follower 1 follows the US06 lead vehicle (the FMU's cycle); follower i+1 receives follower i's `w` and `a` \
         (`leader.profile = {external}`), one communication step (0.01 s) late (Jacobi master, SPEC §14.3). Every \
         follower runs the same defender. Each run is an SSP package (`{}/…ssp`) run by `caev platoon`'s master.\n\n\
         **Theory.** For the predecessor-following CACC with the feed-forward a_c, \
         Γ(s) = E_i/E_(i−1) = (s² + k_d s + k_p)/(τ s³ + (1 + h k_d) s² + (k_d + h k_p) s + k_p); |Γ(jω)| ≤ 1 for all ω \
         iff τ ≤ h + h² k_d/2. Here h = {} s, k_p = {} s⁻², k_d = {} s⁻¹, τ = {} s: bound {:.3} s, so the string is \
         {}; sup |Γ(jω)| = {:.6} (at ω = {:.3} rad/s; for τ = h, Γ = 1/(1 + h s)). A disturbance of follower 1 should \
         therefore shrink in ‖·‖₂ from each follower to the next from follower 3 on.\n\n",
        packages.display(),
        g.h,
        g.kp,
        g.kd,
        g.tau,
        theory::tau_bound(g),
        if theory::string_stable(g) { "string stable" } else { "NOT string stable" },
        peak,
        w_peak
    )
}

/// The nominal platoon with each defender (the reference of the attack's effect Δe) and its
/// table.
fn nominal_runs(fmu_path: &Path, packages: &Path) -> Result<(Vec<PlatoonRun>, String)> {
    let mut nominal = Vec::new();
    let mut nominal_rows = String::new();
    for mode in DEFENDERS {
        let name = mode.name();
        let (r, _) = run_case(fmu_path, &packages.join(format!("nominal_{name}.ssp")), 0.0, 0.0, mode)?;
        row(
            &mut nominal_rows,
            &format!("{name} | max \\|e_i\\| [m]"),
            r.stats.iter().map(|s| format!("{:.4}", s.max_abs_e)),
        );
        nominal.push(r);
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "**Without an attack** the followers' errors come from the drive cycle seen one communication step late \
         (follower 1 sees the cycle itself and keeps e ≡ 0 without a defender):\n\n| defender | metric |{}\n|---|---|{}\n{nominal_rows}\n\
         The tables below give e_i under attack and the attack's effect Δe_i = e_i − e_i(nominal, same defender), whose \
         ratios are what Γ predicts (ℓ₂ from the 0.1-s samples).\n",
        (1..=N).map(|i| format!(" {i} |")).collect::<String>(),
        "---|".repeat(N)
    );
    Ok((nominal, md))
}

/// One attack on follower 1 with every defender: the table, the verdicts and the figures.
fn attacked(
    fmu_path: &Path,
    out: &Path,
    packages: &Path,
    (label, stem, da, di): (&str, &str, f64, f64),
    nominal: &[PlatoonRun],
) -> Result<String> {
    let mut md = String::new();
    let _ = writeln!(md, "### {label}\n");
    let mut table = String::from("| defender | metric |");
    for i in 1..=N {
        let _ = write!(table, " {i} |");
    }
    table += "\n|---|---|";
    table += &"---|".repeat(N);
    table.push('\n');
    let mut verdicts = String::new();
    let mut figs = String::new();
    for (k, mode) in DEFENDERS.into_iter().enumerate() {
        let name = mode.name();
        let ssp = packages.join(format!("{stem}_{name}.ssp"));
        let (r, dr) = run_case(fmu_path, &ssp, da, di, mode)?;
        let eff = effect(&r, &nominal[k]);
        rows(&mut table, name, &r, &eff);
        let _ = writeln!(verdicts, "- **{name}**: {}.", verdict(&r, &eff));
        if let Some(e) = &r.outcome.error {
            let _ = writeln!(verdicts, "  The run stopped at t = {} s: {e}.", r.outcome.end_time);
        }
        let gap = format!("platoon_{stem}_{name}_gaps.png");
        let heat = format!("platoon_{stem}_{name}_e.png");
        figures::gaps(&out.join(&gap), &format!("{label}; defender {name}: gaps"), &r, dr)?;
        figures::heat_map(&out.join(&heat), &format!("defender {name}: e_i(t)"), &r)?;
        let _ = writeln!(figs, "![{stem} {name} gaps]({gap})\n![{stem} {name} e]({heat})");
    }
    md += &table;
    md.push('\n');
    md += &verdicts;
    md.push('\n');
    md += &figs;
    md.push('\n');
    Ok(md)
}

/// A defender's rows of an attack's table: max |e_i|, the ℓ₂ ratios of e and of Δe, min margin.
fn rows(table: &mut String, name: &str, r: &PlatoonRun, eff: &[f64]) {
    row(table, &format!("{name} | max \\|e_i\\| [m]"), r.stats.iter().map(|s| format!("{:.4}", s.max_abs_e)));
    row(
        table,
        &format!("{name} | ‖e_i‖₂/‖e_(i−1)‖₂"),
        std::iter::once("—".to_string()).chain(r.stats.windows(2).map(|w| ratio_text(w[0].l2_e, w[1].l2_e))),
    );
    row(table, &format!("{name} | ‖Δe_i‖₂ [m·√s]"), eff.iter().map(|x| format!("{x:.3e}")));
    row(
        table,
        &format!("{name} | ‖Δe_i‖₂/‖Δe_(i−1)‖₂"),
        std::iter::once("—".to_string()).chain(eff.windows(2).map(|w| ratio_text(w[0], w[1]))),
    );
    row(
        table,
        &format!("{name} | min(d_i − d_r) [m]"),
        r.stats
            .iter()
            .map(|s| format!("{:.3}{}", s.min_margin, if s.collision { " (collision)" } else { "" })),
    );
}
