//! The episode-reward curve as a PNG (like the paper's training figure): every episode's
//! reward and a moving average. Text uses DejaVu Sans Mono from the `dejavu` crate (no system fonts).

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;

/// Moving average over the last `window` values.
pub fn moving_average(v: &[f64], window: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(v.len());
    let mut sum = 0.0;
    for i in 0..v.len() {
        sum += v[i];
        if i >= window {
            sum -= v[i - window];
        }
        out.push(sum / (i + 1).min(window) as f64);
    }
    out
}

/// Draw `rewards` (one per episode) with their moving average into `path`.
pub fn reward_curve(path: &Path, title: &str, rewards: &[f64], window: usize) -> Result<(), String> {
    // Registering twice is harmless (the second registration replaces the first).
    register_font("sans-serif", FontStyle::Normal, dejavu::sans_mono::regular())
        .map_err(|_| "cannot load the embedded font".to_string())?;
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (960, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let n = rewards.len().max(2);
    let (mut lo, mut hi) =
        rewards.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| (a.min(r), b.max(r)));
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(95)
        .build_cartesian_2d(0f64..n as f64, (lo - pad)..(hi + pad))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("episode reward")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(rewards.iter().enumerate().map(|(i, &r)| (i as f64, r)), BLUE.mix(0.35)))
        .map_err(|e| err(&e))?
        .label("episode reward")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.mix(0.35)));
    let ma = moving_average(rewards, window);
    chart
        .draw_series(LineSeries::new(ma.iter().enumerate().map(|(i, &r)| (i as f64, r)), RED.stroke_width(2)))
        .map_err(|e| err(&e))?
        .label(format!("moving average ({window})"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_is_causal() {
        assert_eq!(moving_average(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn writes_a_png() {
        let dir = std::env::temp_dir().join(format!("caev-train-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("curve.png");
        let r: Vec<f64> = (0..50).map(|i| -3000.0 + 60.0 * i as f64).collect();
        reward_curve(&p, "test", &r, 10).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).ok();
    }
}
