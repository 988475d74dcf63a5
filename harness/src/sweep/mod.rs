//! Attack-bound sweeps through an FMU (the paper's Case 2).
//!
//! A point is one run: US06 (or the chosen leader, from `time_offset` into its cycle, with
//! `initial_speed` added) with a step attack of the given magnitude on one channel on
//! [`onset`, `end`) — Δa = +m, or ΔI = −m (the sign that pushes the ego forward) — and the
//! chosen defender, for `stop_time` seconds. It is **safe** when the criterion holds for the whole
//! run: d ≥ d_r (the FMU's running `min_margin` ≥ −1e-6 m, a round-off allowance) or, with
//! `--criterion collision`, d > 0. A run stops as soon as it is decided unsafe.
//! The threshold of a (defender, channel) pair is the largest safe magnitude, by bisection to
//! 0.01 (lo safe, hi unsafe). Every run is appended to `sweep_points.csv` as it finishes, with
//! the settings in its key, so an interrupted sweep resumes from the cache.
//!
//! Files: [`settings`] (what a point runs), [`point`] (one run), [`cache`] (results file and
//! resume), [`bisection`], [`thresholds`] (the 1-D sweep and its tables), [`map`] and
//! [`boundary`] (the 2-D safe region).

pub mod bisection;
pub mod boundary;
pub mod cache;
pub mod map;
pub mod point;
pub mod settings;
pub mod thresholds;

pub use bisection::{bisect, threshold, Bracket, Threshold};
pub use cache::Cache;
pub use map::{sweep_map, sweep_map_grid, MapCell};
pub use point::{run_point, Point};
pub use settings::{closed_form_delta_a, leader_label, Channel, Settings};
pub use thresholds::{sweep_1d, thresholds_markdown};

use crate::error::IoError;
use crate::importer::ImportError;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Why a sweep could not run or resume.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A setting out of its range (the message names the option).
    #[error("{0}")]
    Setting(String),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    File(#[from] IoError),
    /// A results file that cannot be resumed from.
    #[error("{}:{line}: {message}", path.display())]
    Results { path: PathBuf, line: usize, message: String },
    #[error("{0}: lock poisoned (a worker panicked)")]
    Poisoned(&'static str),
}

type Result<T, E = SweepError> = std::result::Result<T, E>;

/// The progress bar of a sweep or map.
pub(crate) fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} runs, {per_sec}, ETA {eta}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}
