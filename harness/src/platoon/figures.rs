//! Platoon figures: every follower's gap over time, and the space-time heat map of the
//! spacing error e (follower index × time, a diverging colour scale symmetric about 0 and
//! logarithmic in |e| from 1 mm, so that errors 10⁻³ of follower 1's still show).

use super::study::PlatoonRun;
use crate::plots::{self, draw, fonts, Panel, PlotError, Series};
use plotters::prelude::*;
use std::path::Path;

/// Every follower's gap d_i(t), with the unsafe region d < d_r shaded.
pub fn gaps(path: &Path, title: &str, run: &PlatoonRun, dr: f64) -> Result<(), PlotError> {
    let series = run
        .d
        .iter()
        .enumerate()
        .map(|(i, d)| Series { label: format!("d_{}", i + 1), t: run.t.clone(), y: d.clone() })
        .collect();
    plots::panels(
        path,
        title,
        "t [s]",
        &[Panel { ylabel: "gap d_i [m]".into(), series, shade_below: Some(dr) }],
    )
}

/// Blue (e < 0, closer than the spacing policy) – white – red (e > 0).
fn diverging(x: f64) -> RGBColor {
    let x = x.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if x < 0.0 {
        let s = -x;
        RGBColor(lerp(255.0, 33.0, s), lerp(255.0, 102.0, s), lerp(255.0, 172.0, s))
    } else {
        RGBColor(lerp(255.0, 178.0, x), lerp(255.0, 24.0, x), lerp(255.0, 43.0, x))
    }
}

/// Colour coordinate in [−1, 1]: sign(e)·log(1 + |e|/E0)/log(1 + e_max/E0).
const E0: f64 = 1e-3;
fn symlog(e: f64, emax: f64) -> f64 {
    e.signum() * (e.abs() / E0).ln_1p() / (emax / E0).ln_1p()
}

/// The space-time heat map of e_i(t).
pub fn heat_map(path: &Path, title: &str, run: &PlatoonRun) -> Result<(), PlotError> {
    fonts();
    let n = run.e.len();
    let (t0, t1) = match (run.t.first(), run.t.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        _ => return Err(PlotError(format!("{}: no samples to draw", path.display()))),
    };
    let emax = run.e.iter().flatten().fold(0.0f64, |m, x| if x.is_finite() { m.max(x.abs()) } else { m });
    let emax = if emax > 0.0 { emax } else { 1.0 };
    let root = BitMapBackend::new(path, (1100, 200 + 40 * n.min(25) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| PlotError(format!("{}: {e}", path.display())))?;
    let (main, bar) = root.split_horizontally(980);
    let mut chart = ChartBuilder::on(&main)
        .caption(format!("{title} (colour: e, log scale from 1 mm to {emax:.3} m)"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, 0.5..n as f64 + 0.5)
        .map_err(draw)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("t [s]")
        .y_desc("follower i")
        .y_labels(n.min(20))
        .y_label_formatter(&|y| format!("{}", y.round() as i64))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw)?;
    let dt = if run.t.len() > 1 { run.t[1] - run.t[0] } else { 1.0 };
    for (i, e) in run.e.iter().enumerate() {
        let y = (i + 1) as f64;
        chart
            .draw_series(run.t.iter().zip(e).map(|(&t, &v)| {
                Rectangle::new([(t, y - 0.5), (t + dt, y + 0.5)], diverging(symlog(v, emax)).filled())
            }))
            .map_err(draw)?;
    }
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, -1.0..1.0)
        .map_err(draw)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("e [m]")
        .y_label_formatter(&|c: &f64| {
            // Invert the symlog for the labels.
            let e = c.signum() * E0 * ((c.abs() * (emax / E0).ln_1p()).exp() - 1.0);
            format!("{e:.1e}")
        })
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(draw)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = -1.0 + 2.0 * k as f64 / steps as f64;
        let b = a + 2.0 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], diverging(0.5 * (a + b)).filled())
    }))
    .map_err(draw)?;
    root.present().map_err(|e| PlotError(format!("{}: {e}", path.display())))?;
    Ok(())
}
