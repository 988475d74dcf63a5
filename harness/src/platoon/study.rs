//! Running a platoon package with the master and recording what the string-stability study
//! needs: every follower's signals (CSV), and per follower max |e_i|, ‖e_i‖₂ (rectangle rule
//! over the communication points), ‖e_i‖₂ / ‖e_(i−1)‖₂ and min(d_i − d_r) (the FMU's running
//! `min_margin`, which sees every internal step).

use super::system::instance;
use super::{io, Result};
use crate::ssp::master::{self, Loaded, Options, Outcome, Source};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The signals written per follower (all Real outputs of SecureCaev).
pub const RECORD: [&str; 12] =
    ["d", "w", "a", "e", "w_c", "u_cmd", "u_rl", "current", "voltage", "soc", "min_margin", "collision"];
const D: usize = 0;
const E: usize = 3;
const MIN_MARGIN: usize = 10;
const COLLISION: usize = 11;

/// One follower's string-stability figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerStats {
    pub max_abs_e: f64,
    /// ‖e_i‖₂ = sqrt(Σ e² h) [m·√s].
    pub l2_e: f64,
    /// min(d_i − d_r) [m].
    pub min_margin: f64,
    pub collision: bool,
}

/// A recorded platoon run.
pub struct PlatoonRun {
    pub stats: Vec<FollowerStats>,
    /// Sample times of `e` and `d` (every `every`-th communication point).
    pub t: Vec<f64>,
    pub e: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    pub outcome: Outcome,
}

impl PlatoonRun {
    /// ‖e_i‖₂ / ‖e_(i−1)‖₂ for i = 2…N (index 0 is follower 2); 0 where ‖e_i‖₂ = 0 (nothing
    /// amplified, also when ‖e_(i−1)‖₂ = 0: never the NaN of 0/0).
    pub fn l2_ratios(&self) -> Vec<f64> {
        self.stats.windows(2).map(|w| if w[1].l2_e == 0.0 { 0.0 } else { w[1].l2_e / w[0].l2_e }).collect()
    }
}

/// Run a loaded platoon; with `csv_dir`, write `follower<i>.csv` there (every `every`-th point).
pub fn run(loaded: &Loaded, opts: &Options, csv_dir: Option<&Path>, every: usize) -> Result<PlatoonRun> {
    run_driven(loaded, opts, &[], csv_dir, every)
}

/// [`run`] with the master's `sources` (later attack onsets, a stop-and-go leader:
/// [`super::system::Platoon::sources`]).
pub fn run_driven(
    loaded: &Loaded,
    opts: &Options,
    sources: &[Source],
    csv_dir: Option<&Path>,
    every: usize,
) -> Result<PlatoonRun> {
    let n = loaded.package.system.components.len();
    let every = every.max(1);
    let mut writers = Vec::new();
    if let Some(dir) = csv_dir {
        std::fs::create_dir_all(dir).map_err(io(format!("{}: cannot create", dir.display())))?;
        for c in &loaded.package.system.components {
            let p = dir.join(format!("{}.csv", c.name));
            let f = std::fs::File::create(&p).map_err(io(format!("{}: cannot create", p.display())))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "time,{}", RECORD.join(",")).map_err(io(format!("{}: write", p.display())))?;
            writers.push((p, w));
        }
    }
    let mut max_e = vec![0.0f64; n];
    let mut sum_e2 = vec![0.0f64; n];
    let mut last = vec![[0.0f64; RECORD.len()]; n];
    let (mut t_s, mut e_s, mut d_s) = (Vec::new(), vec![Vec::new(); n], vec![Vec::new(); n]);
    let mut k = 0usize;
    let outcome = master::run_driven(loaded, opts, sources, &RECORD, |t, frame| {
        let keep = k.is_multiple_of(every);
        for i in 0..n {
            let e = frame.get(i, E);
            if k > 0 {
                max_e[i] = max_e[i].max(e.abs());
                sum_e2[i] += e * e * opts.step;
            }
            for (j, v) in last[i].iter_mut().enumerate() {
                *v = frame.get(i, j);
            }
            if keep {
                e_s[i].push(e);
                d_s[i].push(frame.get(i, D));
            }
        }
        if keep {
            t_s.push(t);
            for (i, (p, w)) in writers.iter_mut().enumerate() {
                let mut line = format!("{t}");
                for v in &last[i] {
                    let _ = write!(line, ",{v}");
                }
                writeln!(w, "{line}").map_err(crate::ssp::io(format!("{}: write", p.display())))?;
            }
        }
        k += 1;
        Ok(())
    })?;
    for (p, mut w) in writers {
        w.flush().map_err(io(format!("{}: write", p.display())))?;
    }
    let stats = (0..n)
        .map(|i| FollowerStats {
            max_abs_e: max_e[i],
            l2_e: sum_e2[i].sqrt(),
            min_margin: last[i][MIN_MARGIN],
            collision: last[i][COLLISION] != 0.0,
        })
        .collect();
    Ok(PlatoonRun { stats, t: t_s, e: e_s, d: d_s, outcome })
}

/// The summary table (markdown) of a run.
pub fn summary_markdown(run: &PlatoonRun) -> String {
    let mut s = String::from(
        "| follower | max \\|e_i\\| [m] | ‖e_i‖₂ [m·√s] | ‖e_i‖₂ / ‖e_(i−1)‖₂ | min(d_i − d_r) [m] | collision |\n|---|---|---|---|---|---|\n",
    );
    let ratios = run.l2_ratios();
    for (k, f) in run.stats.iter().enumerate() {
        let r = if k == 0 { "—".to_string() } else { format!("{:.4}", ratios[k - 1]) };
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} | {r} | {:.4} | {} |",
            k + 1,
            f.max_abs_e,
            f.l2_e,
            f.min_margin,
            if f.collision { "yes" } else { "no" }
        );
    }
    if let Some(e) = &run.outcome.error {
        let _ = writeln!(s, "\nThe run stopped at t = {} s: {e}", run.outcome.end_time);
    }
    s
}

/// The summary as CSV.
pub fn summary_csv(run: &PlatoonRun) -> String {
    let mut s = String::from("follower,instance,max_abs_e,l2_e,l2_ratio,min_margin,collision\n");
    let ratios = run.l2_ratios();
    for (k, f) in run.stats.iter().enumerate() {
        let r = if k == 0 { String::new() } else { format!("{}", ratios[k - 1]) };
        let _ = writeln!(
            s,
            "{},{},{},{},{r},{},{}",
            k + 1,
            instance(k + 1),
            f.max_abs_e,
            f.l2_e,
            f.min_margin,
            u8::from(f.collision)
        );
    }
    s
}
