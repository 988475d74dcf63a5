//! PNG figures (plotters, bitmap backend, DejaVu Sans embedded so no system font is needed).

use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

/// A figure that could not be drawn or written (plotters' message, with the file where known).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

type Result<T, E = PlotError> = std::result::Result<T, E>;

/// A plotters error as a [`PlotError`].
pub fn draw(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

/// One curve.
pub struct Series {
    pub label: String,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

/// One stacked panel of a figure.
pub struct Panel {
    pub ylabel: String,
    pub series: Vec<Series>,
    /// Shade the region below this value (the unsafe region d < d_r).
    pub shade_below: Option<f64>,
}

const COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(255, 191, 0),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Register the embedded DejaVu Sans as `sans-serif` (once per process); every figure calls it.
pub fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled TTF is valid; a failure here would only lose text, not the figure.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

fn bounds(p: &Panel) -> (f64, f64, f64, f64) {
    let (mut t0, mut t1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &p.series {
        for (&t, &y) in s.t.iter().zip(&s.y) {
            if t.is_finite() && y.is_finite() {
                t0 = t0.min(t);
                t1 = t1.max(t);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if let Some(s) = p.shade_below {
        y0 = y0.min(s);
        y1 = y1.max(s);
    }
    if !(t1 > t0) {
        t1 = t0 + 1.0;
    }
    let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 0.5 * y0.abs().max(1.0) };
    (t0, t1, y0 - pad, y1 + pad)
}

/// Stacked time-series panels sharing the time axis.
pub fn panels(path: &Path, title: &str, xlabel: &str, panels: &[Panel]) -> Result<()> {
    fonts();
    let h = 260 * panels.len() as u32 + 60;
    let root = BitMapBackend::new(path, (1100, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| PlotError(format!("{}: {e}", path.display())))?;
    let (top, rest) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22).into_font().style(FontStyle::Bold)).map_err(draw)?;
    let areas = rest.split_evenly((panels.len(), 1));
    for (p, area) in panels.iter().zip(areas) {
        let (t0, t1, y0, y1) = bounds(p);
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(draw)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(p.ylabel.as_str())
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(draw)?;
        if let Some(s) = p.shade_below {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(t0, y0), (t1, s)],
                    RGBColor(200, 200, 200).mix(0.5).filled(),
                )))
                .map_err(draw)?
                .label("unsafe (d < d_r)")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 15, y + 5)], RGBColor(200, 200, 200).filled())
                });
        }
        for (k, s) in p.series.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            chart
                .draw_series(LineSeries::new(s.t.iter().cloned().zip(s.y.iter().cloned()), c.stroke_width(2)))
                .map_err(draw)?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(draw)?;
    }
    root.present().map_err(|e| PlotError(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// A safe/unsafe map's layout: image size, axis ranges and labels, cell size.
struct MapLayout<'a> {
    size: (u32, u32),
    x: (f64, f64),
    y: (f64, f64),
    labels: (&'a str, &'a str),
    /// Cell width and height.
    cell: (f64, f64),
}

/// Draw cells (x, y, safe, model_stop): green safe, red unsafe, grey where the model stopped;
/// with `boundary`, the line through it.
fn draw_map(
    path: &Path,
    title: &str,
    layout: &MapLayout<'_>,
    cells: &[(f64, f64, bool, bool)],
    boundary: Option<Vec<(f64, f64)>>,
) -> Result<()> {
    fonts();
    let root = BitMapBackend::new(path, layout.size).into_drawing_area();
    root.fill(&WHITE).map_err(draw)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(layout.x.0..layout.x.1, layout.y.0..layout.y.1)
        .map_err(draw)?;
    chart
        .configure_mesh()
        .x_desc(layout.labels.0)
        .y_desc(layout.labels.1)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw)?;
    let (dx, dy) = layout.cell;
    chart
        .draw_series(cells.iter().map(|&(x, y, safe, stop)| {
            let c = if safe {
                RGBColor(120, 200, 120)
            } else if stop {
                RGBColor(160, 160, 160)
            } else {
                RGBColor(230, 120, 110)
            };
            Rectangle::new([(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)], c.filled())
        }))
        .map_err(draw)?;
    if let Some(line) = boundary {
        chart.draw_series(LineSeries::new(line, BLACK.stroke_width(2))).map_err(draw)?;
    }
    root.present().map_err(|e| PlotError(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// The 2-D (Δa × |ΔI|) safe-region map of an n × n grid: [`grid_map`]'s cells on axes from 0,
/// with the boundary (largest safe |ΔI| per Δa column) drawn in black.
pub fn safe_map(path: &Path, title: &str, pts: &[(f64, f64, bool, bool)], n: usize) -> Result<()> {
    let amax = pts.iter().map(|p| p.0).fold(0.0, f64::max).max(1e-9);
    let imax = pts.iter().map(|p| p.1.abs()).fold(0.0, f64::max).max(1e-9);
    let cells: Vec<(f64, f64, bool, bool)> =
        pts.iter().map(|&(a, i, safe, stop)| (a, i.abs(), safe, stop)).collect();
    // Boundary: per Δa column, the largest safe |ΔI|.
    let mut line: Vec<(f64, f64)> = Vec::new();
    let mut xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    for x in xs {
        let best = pts.iter().filter(|p| p.0 == x && p.2).map(|p| p.1.abs()).fold(f64::NAN, f64::max);
        if best.is_finite() {
            line.push((x, best));
        }
    }
    let layout = MapLayout {
        size: (800, 700),
        x: (0.0, amax),
        y: (0.0, imax),
        labels: ("Δa [m/s²]", "|ΔI| [A] (ΔI < 0)"),
        cell: (amax / (n - 1) as f64, imax / (n - 1) as f64),
    };
    draw_map(path, title, &layout, &cells, Some(line))
}

/// A safe/unsafe map over any two axes: cells (x, y, safe, model_stop) of size dx × dy.
pub fn grid_map(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    cells: &[(f64, f64, bool, bool)],
    (dx, dy): (f64, f64),
) -> Result<()> {
    let fold = |f: fn(&(f64, f64, bool, bool)) -> f64, init: f64, m: fn(f64, f64) -> f64| {
        cells.iter().map(f).fold(init, m)
    };
    let x = (
        fold(|c| c.0, f64::INFINITY, f64::min) - dx / 2.0,
        fold(|c| c.0, f64::NEG_INFINITY, f64::max) + dx / 2.0,
    );
    let y = (
        fold(|c| c.1, f64::INFINITY, f64::min) - dy / 2.0,
        fold(|c| c.1, f64::NEG_INFINITY, f64::max) + dy / 2.0,
    );
    let layout = MapLayout { size: (900, 600), x, y, labels, cell: (dx, dy) };
    draw_map(path, title, &layout, cells, None)
}
