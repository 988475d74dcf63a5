//! The tables of `caev train --study` ([`crate::study`]): per-episode metrics, means per
//! defender (all test episodes and by mismatch class), paired differences against the
//! baseline with 95 % confidence intervals, and the targets checked.

use super::{mean_ci, Contender, METRICS};
use crate::cli::write_text;
use crate::config::TrainConfig;
use crate::episodes::{EpisodeMetrics, EpisodeSpec};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// The mismatch class of a test episode: `exact`, `in range` (level ≤ the training's) or
/// `beyond`.
pub fn class(ep: &EpisodeSpec, train_mismatch: f64) -> &'static str {
    if ep.plant.is_exact() {
        "exact"
    } else if ep.plant.level() <= train_mismatch {
        "in range"
    } else {
        "beyond"
    }
}

fn fmt(v: f64) -> String {
    if v.abs() >= 1000.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

/// Write every table of the study into `out`.
#[allow(clippy::too_many_arguments)]
pub fn write(
    out: &Path,
    cfg: &TrainConfig,
    test: &[EpisodeSpec],
    contenders: &[Contender],
    results: &[Vec<EpisodeMetrics>],
    stops: &[usize],
    seeds: &[u64],
) -> Result<[String; 3]> {
    let m_train = cfg.env.mismatch;
    // Per episode.
    let mut csv = String::from("defender,episode,leader,speed_shift,family,mismatch_level,class");
    for (name, unit, _, _) in METRICS {
        write!(csv, ",{name} [{unit}]")?;
    }
    csv.push('\n');
    for (c, rows) in contenders.iter().zip(results) {
        for (k, (ep, m)) in test.iter().zip(rows).enumerate() {
            write!(
                csv,
                "{},{k},{},{:.3},{},{:.4},{}",
                csv_field(&c.name),
                ep.leader.name(),
                ep.speed,
                ep.family(),
                ep.plant.level(),
                class(ep, m_train)
            )?;
            for (_, _, get, _) in METRICS {
                write!(csv, ",{}", get(m))?;
            }
            csv.push('\n');
        }
    }
    write_text(&out.join("per_episode.csv"), &csv)?;

    // Means per defender.
    let mut md = format!(
        "Held-out test set: {} episodes of {} s, typical sensor noise, detector threshold {} m/s² (means per episode).\n\n| defender | episodes stopped |",
        test.len(),
        cfg.env.episode_steps as f64 * cfg.env.sample_time,
        cfg.env.threshold
    );
    let mut sum_csv = String::from("defender,stopped");
    for (name, unit, _, _) in METRICS {
        write!(md, " {name} [{unit}] |")?;
        write!(sum_csv, ",{name} [{unit}]")?;
    }
    md += "\n|---|---|";
    md += &"---|".repeat(METRICS.len());
    md.push('\n');
    sum_csv.push('\n');
    for ((c, rows), s) in contenders.iter().zip(results).zip(stops) {
        write!(md, "| {} | {s} |", c.name)?;
        write!(sum_csv, "{},{s}", csv_field(&c.name))?;
        for (_, _, get, _) in METRICS {
            let v: Vec<f64> = rows.iter().map(get).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            write!(md, " {} |", fmt(mean))?;
            write!(sum_csv, ",{mean}")?;
        }
        md.push('\n');
        sum_csv.push('\n');
    }
    // ∫e² by mismatch class.
    md += "\n∫e² [m²·s] by mismatch class (mean per episode):\n\n| defender | exact | in range | beyond |\n|---|---|---|---|\n";
    for (c, rows) in contenders.iter().zip(results) {
        write!(md, "| {} |", c.name)?;
        for cl in ["exact", "in range", "beyond"] {
            let v: Vec<f64> =
                test.iter().zip(rows).filter(|(e, _)| class(e, m_train) == cl).map(|(_, m)| m.ise).collect();
            write!(md, " {} |", fmt(v.iter().sum::<f64>() / v.len().max(1) as f64))?;
        }
        md.push('\n');
    }
    write_text(&out.join("test_summary.md"), &md)?;
    write_text(&out.join("test_summary.csv"), &sum_csv)?;

    // Paired differences against the baseline.
    let base = index(contenders, "baseline");
    let mut pmd = String::from(
        "Paired differences against the baseline on the test set (defender − baseline, mean per episode, 95 % CI over episodes; \
         `ppo (all seeds)`: the mean over seeds per episode). Improvement = −difference / baseline mean for the quantities \
         lower is better.\n\n| defender | metric | baseline mean | difference | 95 % CI | improvement [%] | 95 % CI [%] |\n|---|---|---|---|---|---|---|\n",
    );
    let mut pcsv =
        String::from("defender,metric,baseline_mean,diff,ci_lo,ci_hi,improvement_pct,imp_lo,imp_hi\n");
    let seed_rows: Vec<usize> =
        seeds.iter().filter_map(|s| index(contenders, &format!("ppo seed {s}"))).collect();
    let pooled: Vec<EpisodeMetrics> = (0..test.len())
        .map(|k| {
            let n = seed_rows.len() as f64;
            let mut m = EpisodeMetrics::default();
            for &r in &seed_rows {
                let x = &results[r][k];
                m.ise += x.ise / n;
                m.max_abs_e += x.max_abs_e / n;
                m.min_margin += x.min_margin / n;
                m.unsafe_time += x.unsafe_time / n;
                m.peak_current += x.peak_current / n;
                m.mean_abs_du += x.mean_abs_du / n;
                m.rms_u += x.rms_u / n;
                m.charge_ah += x.charge_ah / n;
                m.paper_reward += x.paper_reward / n;
            }
            m
        })
        .collect();
    let mut named: Vec<(&str, &[EpisodeMetrics])> =
        contenders.iter().zip(results).map(|(c, r)| (c.name.as_str(), r.as_slice())).collect();
    named.push(("ppo (all seeds)", &pooled));
    for (name, rows) in &named {
        if Some(*name) == base.map(|b| contenders[b].name.as_str()) {
            continue;
        }
        let Some(b) = base else { break };
        for (metric, _, get, higher) in METRICS {
            let d: Vec<f64> = rows.iter().zip(&results[b]).map(|(x, y)| get(x) - get(y)).collect();
            let bm = results[b].iter().map(get).sum::<f64>() / d.len() as f64;
            let (m, lo, hi) = mean_ci(&d);
            let sign = if higher { 1.0 } else { -1.0 };
            let imp = |x: f64| sign * 100.0 * x / bm.abs();
            let (i0, i1) = if higher { (imp(lo), imp(hi)) } else { (imp(hi), imp(lo)) };
            writeln!(
                pmd,
                "| {name} | {metric} | {} | {} | [{}, {}] | {:.1} | [{:.1}, {:.1}] |",
                fmt(bm),
                fmt(m),
                fmt(lo),
                fmt(hi),
                imp(m),
                i0,
                i1
            )?;
            writeln!(pcsv, "{},{metric},{bm},{m},{lo},{hi},{},{i0},{i1}", csv_field(name), imp(m))?;
        }
    }
    write_text(&out.join("paired.md"), &pmd)?;
    write_text(&out.join("paired.csv"), &pcsv)?;
    let tmd = targets(contenders, results, test, m_train)?;
    write_text(&out.join("targets.md"), &tmd)?;
    Ok([md, pmd, tmd])
}

fn index(contenders: &[Contender], name: &str) -> Option<usize> {
    contenders.iter().position(|c| c.name == name)
}

/// The test-set targets for the selected policy, checked.
fn targets(
    contenders: &[Contender],
    results: &[Vec<EpisodeMetrics>],
    test: &[EpisodeSpec],
    m_train: f64,
) -> Result<String> {
    let (Some(b), Some(p)) = (index(contenders, "baseline"), index(contenders, "ppo (selected seed)")) else {
        return Ok("baseline or selected policy missing\n".into());
    };
    let lin = contenders.iter().position(|c| c.name.ends_with("(linear)"));
    let prev = index(contenders, "previous ppo (exact-model training)");
    let rel = |get: fn(&EpisodeMetrics) -> f64, x: usize| {
        let d: Vec<f64> = results[x].iter().zip(&results[b]).map(|(a, c)| get(a) - get(c)).collect();
        let bm = results[b].iter().map(get).sum::<f64>() / d.len() as f64;
        let (m, lo, hi) = mean_ci(&d);
        (-100.0 * m / bm, -100.0 * hi / bm, -100.0 * lo / bm)
    };
    let met = |ok: bool| if ok { "met" } else { "not met" };
    let mut s =
        String::from("| target | measured (selected policy, held-out test set) | verdict |\n|---|---|---|\n");
    let (i, lo, hi) = rel(|m| m.ise, p);
    writeln!(
        s,
        "| ∫e² ≥ 30 % better than the baseline, CI excluding 0 | {i:.1} % [{lo:.1}, {hi:.1}] | {} |",
        met(i >= 30.0 && lo > 0.0)
    )?;
    let (i, lo, hi) = rel(|m| m.max_abs_e, p);
    writeln!(
        s,
        "| max \\|e\\| ≥ 20 % better, CI excluding 0 | {i:.1} % [{lo:.1}, {hi:.1}] | {} |",
        met(i >= 20.0 && lo > 0.0)
    )?;
    let worst = results[p]
        .iter()
        .zip(&results[b])
        .map(|(x, y)| x.min_margin - y.min_margin)
        .fold(f64::INFINITY, f64::min);
    writeln!(
        s,
        "| min(d − d_r) never worse than the baseline's by > 0.05 m | worst episode {worst:.3} m | {} |",
        met(worst >= -0.05)
    )?;
    let ratio = results[p]
        .iter()
        .zip(&results[b])
        .map(|(x, y)| x.peak_current / y.peak_current.max(1e-9))
        .fold(0.0, f64::max);
    let mean = |x: usize| results[x].iter().map(|m| m.peak_current).sum::<f64>() / results[x].len() as f64;
    let mean_ratio = mean(p) / mean(b);
    writeln!(
        s,
        "| peak \\|I\\| ≤ 1.1 × the baseline's | mean peak ratio {mean_ratio:.3}; worst episode ratio {ratio:.3} | {} (mean), {} (every episode) |",
        met(mean_ratio <= 1.1),
        met(ratio <= 1.1)
    )?;
    if let (Some(f), Some(o)) = (
        index(contenders, "floor: attack removed, no defender"),
        index(contenders, "oracle with the exact plant"),
    ) {
        let avg = |x: usize| results[x].iter().map(|m| m.ise).sum::<f64>() / results[x].len() as f64;
        let room = |x: usize| 100.0 * (1.0 - avg(x) / avg(b));
        writeln!(
            s,
            "| (bound) the most a canceller of the attack improves ∫e² | oracle with the exact plant {:.1} %; floor (attack removed) {:.1} % | – |",
            room(o),
            room(f)
        )?;
    }
    if let Some(l) = lin {
        let d: Vec<f64> = results[p].iter().zip(&results[l]).map(|(x, y)| x.ise - y.ise).collect();
        let (m, lo, hi) = mean_ci(&d);
        writeln!(
            s,
            "| beats the tuned linear ablation ({}) on ∫e² | difference {m:.4} m²·s [{lo:.4}, {hi:.4}] | {} |",
            contenders[l].name,
            met(hi < 0.0)
        )?;
    }
    if let Some(q) = prev {
        let exact: Vec<usize> = (0..test.len()).filter(|&k| class(&test[k], m_train) == "exact").collect();
        let d: Vec<f64> = exact.iter().map(|&k| results[p][k].ise - results[q][k].ise).collect();
        let (m, lo, hi) = mean_ci(&d);
        writeln!(
            s,
            "| without mismatch no worse than the previous policy (∫e², exact-model test episodes) | difference {m:.4} m²·s [{lo:.4}, {hi:.4}] over {} episodes | {} |",
            exact.len(),
            met(lo <= 0.0)
        )?;
    }
    Ok(s)
}

/// A CSV field (RFC 4180): quoted, with its quotes doubled, when it holds a comma, a quote or a
/// line break (a defender's name may: "floor: attack removed, no defender").
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::csv_field;

    /// A name with a comma or a quote stays one field; others are written as they are.
    #[test]
    fn csv_fields_are_quoted_where_needed() {
        assert_eq!(csv_field("floor: attack removed, no defender"), "\"floor: attack removed, no defender\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("ppo seed 1"), "ppo seed 1");
    }
}
