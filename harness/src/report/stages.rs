//! The studies of `caev reproduce` as named stages: which ones run (`--only`), a progress bar
//! over them with the current one's name and the elapsed time and ETA, and each stage's time
//! on stderr when it ends.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::time::Instant;

/// A study of the report, in the report's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Study {
    /// Paper Case 1: the nominal run and the attacked one with each defender, its figures.
    Case1,
    /// Paper Case 2: the attack limits in every setting, Case 1 at speed, the grid figures.
    Case2,
    /// Whole 600-s runs on leaders and attacks of the training distribution's families.
    Generalisation,
    /// Measurement noise: residuals, Case 1 and the Case-2 thresholds at three levels.
    Robustness,
    /// The campaign over attack onset × Δa.
    OnsetMap,
    /// The 2-D safe regions (Δa × |ΔI|) per defender.
    SafeMaps,
    /// String stability of the platoon.
    Platoon,
    /// The paper's claims checked against the reference runs.
    Claims,
}

impl Study {
    /// Every study, in the report's order.
    pub const ALL: [Study; 8] = [
        Study::Case1,
        Study::Case2,
        Study::Generalisation,
        Study::Robustness,
        Study::OnsetMap,
        Study::SafeMaps,
        Study::Platoon,
        Study::Claims,
    ];

    /// The name on the command line and in the progress output.
    pub fn name(self) -> &'static str {
        match self {
            Study::Case1 => "case1",
            Study::Case2 => "case2",
            Study::Generalisation => "generalisation",
            Study::Robustness => "robustness",
            Study::OnsetMap => "onset-map",
            Study::SafeMaps => "safe-maps",
            Study::Platoon => "platoon",
            Study::Claims => "claims",
        }
    }
}

/// The bar over the selected studies; the studies' own bars (sweeps, campaigns, runs) appear
/// below it.
pub struct Stages {
    bars: MultiProgress,
    top: ProgressBar,
    started: Instant,
    total: Instant,
}

impl Stages {
    pub fn new(studies: &[Study]) -> Stages {
        let bars = MultiProgress::new();
        let top = bars.add(ProgressBar::new(studies.len() as u64));
        if let Ok(style) =
            ProgressStyle::with_template("reproduce [{bar:20}] {pos}/{len} studies, {elapsed} elapsed: {msg}")
        {
            top.set_style(style.progress_chars("=> "));
        }
        Stages { bars, top, started: Instant::now(), total: Instant::now() }
    }

    /// Study `s` begins.
    pub fn begin(&mut self, s: Study) {
        self.top.set_message(s.name());
        self.started = Instant::now();
    }

    /// The study begun last has ended: its time on stderr.
    pub fn end(&self, s: Study) {
        self.top.inc(1);
        let line = format!("{:<15} {:6.1} s", s.name(), self.started.elapsed().as_secs_f64());
        if self.top.is_hidden() {
            eprintln!("{line}");
        } else {
            self.top.println(line);
        }
    }

    /// A bar of `len` runs for the current study, with its ETA (finish it when done).
    pub fn runs(&self, len: u64, what: &str) -> ProgressBar {
        let pb = self.bars.add(ProgressBar::new(len));
        if let Ok(style) =
            ProgressStyle::with_template("  {msg} [{bar:30}] {pos}/{len} runs, {per_sec}, ETA {eta}")
        {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_message(what.to_string());
        pb
    }

    /// All studies done: the bar is cleared; the total time.
    pub fn finish(&self) -> f64 {
        self.top.finish_and_clear();
        self.total.elapsed().as_secs_f64()
    }
}
