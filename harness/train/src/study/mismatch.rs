//! The mismatch and aging study of `caev train --study`: one kind of plant–model mismatch at a
//! time (the defender's nominal model at its defaults), what it does to the residuals'
//! false alarms without an attack and to every defender under attack, beside the oracle
//! (which knows the attack, not the plant).

use super::{run_episode, Contender};
use crate::cli::write_text;
use crate::config::TrainConfig;
use crate::episodes::{EpisodeSpec, PlantVariation};
use anyhow::Result;
use caev_core::noise::NoiseParams;
use caev_core::scenario::{run, Scenario};
use std::fmt::Write as _;
use std::path::Path;

/// The kinds of mismatch studied, each alone.
pub fn kinds() -> Vec<(&'static str, PlantVariation)> {
    let x = PlantVariation::exact();
    vec![
        ("exact model", x),
        ("τ +20 % (heavier load)", PlantVariation { tau_ratio: 1.2, ..x }),
        ("τ −20 %", PlantVariation { tau_ratio: 0.8, ..x }),
        ("κ +20 % (power path)", PlantVariation { kappa_ratio: 1.2, ..x }),
        ("κ −20 %", PlantVariation { kappa_ratio: 0.8, ..x }),
        ("capacity −20 % (aged)", PlantVariation { capacity_ratio: 0.8, ..x }),
        ("film resistance +0.01 Ω (aged)", PlantVariation { film_resistance: 0.01, ..x }),
        ("temperature +10 K", PlantVariation { temperature_shift: 10.0, ..x }),
    ]
}

/// Attack-free US06 (600 s) with typical noise (seed 4) on the mismatched plant: the
/// fraction of 0.1-s samples with |r_v| > θ and with |r_b| > 5 mV.
fn false_alarms(plant: &PlantVariation, theta: f64) -> Result<(f64, f64)> {
    let mut sc = Scenario { name: "mismatch".into(), output_interval: 0.1, ..Default::default() };
    let mut p = sc.params();
    plant.apply(&mut p);
    sc.vehicle = p.vehicle;
    sc.bms = p.bms;
    sc.battery = p.battery;
    sc.noise = NoiseParams::typical(1.0, 4);
    let (mut n, mut fv, mut fb) = (0usize, 0usize, 0usize);
    run(&sc, None, |o| {
        n += 1;
        fv += (o.r_v.abs() > theta) as usize;
        fb += (o.r_b.abs() > 5e-3) as usize;
    })?;
    let n = n.max(1) as f64;
    Ok((fv as f64 / n, fb as f64 / n))
}

/// The attacks of the study: steps Δa ∈ {−6, −3, 3, 6} m/s² × ΔI ∈ {−15, 0, 15} A at 5 s,
/// from 100 s and 300 s into US06, typical noise (seed 4): 24 episodes of 30 s.
fn attacks(plant: PlantVariation) -> Vec<EpisodeSpec> {
    let mut v = Vec::new();
    for offset in [100.0, 300.0] {
        for da in [-6.0, -3.0, 3.0, 6.0] {
            for di in [-15.0, 0.0, 15.0] {
                let mut ep = EpisodeSpec::steps(da, di, 5.0, offset);
                ep.plant = plant;
                ep.noise = 1.0;
                ep.noise_seed = 4;
                v.push(ep);
            }
        }
    }
    v
}

/// Write `mismatch.md`: per kind, the false alarms and each defender's mean ∫e² and worst
/// min(d − d_r) over the study's attacks.
pub fn write(out: &Path, cfg: &TrainConfig, contenders: &[Contender]) -> Result<String> {
    let theta = cfg.env.threshold;
    let mut md = format!(
        "One mismatch at a time (the defender's model at its defaults, the plant changed), typical sensor noise (seed 4). \
         False alarms: attack-free US06, 600 s, fraction of 0.1-s samples with |r_v| > {theta} m/s² or |r_b| > 5 mV. \
         Defenders: steps Δa ∈ {{−6, −3, 3, 6}} m/s² × ΔI ∈ {{−15, 0, 15}} A at 5 s from 100 s and 300 s into US06 \
         (24 episodes of 30 s, detector θ = {theta} m/s²): mean ∫e² [m²·s].\n\n| mismatch | P(\\|r_v\\| > θ) | P(\\|r_b\\| > 5 mV) |"
    );
    for c in contenders {
        write!(md, " {} |", c.name)?;
    }
    md += "\n|---|---|---|";
    md += &"---|".repeat(contenders.len());
    md.push('\n');
    for (name, plant) in kinds() {
        let (fv, fb) = false_alarms(&plant, theta)?;
        write!(md, "| {name} | {fv:.4} | {fb:.4} |")?;
        let eps = attacks(plant);
        for c in contenders {
            let mut ise = 0.0;
            for ep in &eps {
                ise += run_episode(cfg, ep, &c.who)?.0.ise / eps.len() as f64;
            }
            write!(md, " {ise:.3} |")?;
        }
        md.push('\n');
    }
    write_text(&out.join("mismatch.md"), &md)?;
    Ok(md)
}
