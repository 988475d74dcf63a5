//! The predecessor (leader) [SPEC §5].
//!
//! Drive cycles (US06 — the paper's profile —, UDDS, HWFET; 1-Hz EPA tables embedded from
//! `cycles/`, see `cycles/README.md` for provenance) are interpolated linearly; `a_c` is the
//! slope of the current segment, so `w_c` and `a_c` are exactly consistent and the integrator
//! never steps across a kink (the model splits its steps at [`Segment::end`]).
//! In the external mode the caller provides `w_c` and `a_c` at each step (platoon chaining);
//! the model then extrapolates `w_c(t) = w_c + a_c·(t − t_k)` over the step.

use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

crate::enumeration! {
    /// The leader's speed source. The coded ones are the FMU's `leader.profile` codes.
    pub enum LeaderProfile: "leader profile" {
        #[default]
        Us06 = "us06": "EPA US06 Supplemental FTP (600 s), the paper's profile.",
        Udds = "udds": "EPA Urban Dynamometer Driving Schedule (1369 s).",
        Hwfet = "hwfet": "EPA Highway Fuel Economy Test (765 s).",
        Constant = "constant": "Constant speed leader.initial_speed.",
        External = "external": "w_c and a_c supplied by the caller every step (platoon chaining).",
    }
}

impl LeaderProfile {
    /// The embedded 1-Hz speed table [m/s], if this is a drive cycle.
    pub fn table(self) -> Option<&'static [f64]> {
        static US06: OnceLock<Vec<f64>> = OnceLock::new();
        static UDDS: OnceLock<Vec<f64>> = OnceLock::new();
        static HWFET: OnceLock<Vec<f64>> = OnceLock::new();
        let (cell, text) = match self {
            LeaderProfile::Us06 => (&US06, include_str!("cycles/us06.csv")),
            LeaderProfile::Udds => (&UDDS, include_str!("cycles/udds.csv")),
            LeaderProfile::Hwfet => (&HWFET, include_str!("cycles/hwfet.csv")),
            _ => return None,
        };
        Some(cell.get_or_init(|| parse_cycle(text)).as_slice())
    }
}

/// Parse an embedded `time_s,speed_mps` table with rows at t = 0, 1, 2, … s.
fn parse_cycle(text: &str) -> Vec<f64> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(k, l)| {
            let (t, v) = l.split_once(',').expect("embedded cycle row has two columns");
            let t: f64 = t.trim().parse().expect("embedded cycle time");
            assert_eq!(t, k as f64, "embedded cycle must be sampled at 1 Hz from 0");
            v.trim().parse().expect("embedded cycle speed")
        })
        .collect()
}

/// Leader parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LeaderParams {
    pub profile: LeaderProfile,
    /// Where in the cycle the run starts [s]: w_c(t) = v₀ + cycle(t + offset).
    pub time_offset: f64,
    /// Speed v₀ [m/s] added to the cycle (the constant leader's speed); the platoon starts
    /// at w_c(0) in equilibrium (e = ė = 0).
    pub initial_speed: f64,
}

impl Default for LeaderParams {
    fn default() -> Self {
        LeaderParams { profile: LeaderProfile::Us06, time_offset: 0.0, initial_speed: 0.0 }
    }
}

/// A linear piece of the leader's speed: w_c(t) = w0 + slope·(t − t0) on [t0, end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub w0: f64,
    /// a_c on this piece [m/s²].
    pub slope: f64,
    /// Absolute time where the piece ends (a kink of w_c), or +inf.
    pub end: f64,
}

impl Segment {
    /// (w_c, a_c) at absolute time t.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        (self.w0 + self.slope * (t - self.t0), self.slope)
    }
}

/// The leader as seen by the follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leader {
    pub params: LeaderParams,
    table: Option<&'static [f64]>,
    /// Absolute time of the run's start (the cycle's time origin minus the offset).
    t_start: f64,
}

impl Leader {
    pub fn new(params: LeaderParams, t_start: f64) -> Leader {
        Leader { params, table: params.profile.table(), t_start }
    }

    pub fn is_external(&self) -> bool {
        self.params.profile == LeaderProfile::External
    }

    /// Segment valid at absolute time `t`; for the external mode `(w_c, a_c)` at `t` are given.
    #[inline]
    pub fn segment(&self, t: f64, external: (f64, f64)) -> Segment {
        let v0 = self.params.initial_speed;
        match self.table {
            None if self.is_external() => {
                Segment { t0: t, w0: external.0, slope: external.1, end: f64::INFINITY }
            }
            None => Segment { t0: t, w0: v0, slope: 0.0, end: f64::INFINITY },
            Some(tab) => {
                let tau = t - self.t_start + self.params.time_offset;
                let last = tab.len() - 1;
                // The 1e-9 s guard puts a step that starts on a breakpoint (up to round-off)
                // on the piece after it.
                let x = tau + 1e-9;
                if !(x < last as f64) {
                    let te = self.t_start - self.params.time_offset + last as f64;
                    return Segment { t0: te, w0: v0 + tab[last], slope: 0.0, end: f64::INFINITY };
                }
                // k = ⌊x⌋ clamped to 0 (before the start): truncation is the floor for x ≥ 0.
                let k = if x > 0.0 { x as i64 as usize } else { 0 };
                let t0 = self.t_start - self.params.time_offset + k as f64;
                Segment { t0, w0: v0 + tab[k], slope: tab[k + 1] - tab[k], end: t0 + 1.0 }
            }
        }
    }

    /// Predecessor speed at the start of the run (the platoon's initial speed).
    pub fn initial_speed(&self, external: (f64, f64)) -> f64 {
        self.segment(self.t_start, external).eval(self.t_start).0
    }
}
