//! What a sweep point runs: the settings that move the thresholds (printed in every report and
//! part of every resume key), the attacked channel, and the closed-form limit of a saturated
//! canceller that the reports compare the thresholds with.

use super::{Result, SweepError};
use crate::modes;
use crate::run::{Criterion, Setup};
use caev_core::attack::{Attack, Profile};
use caev_core::leader::LeaderProfile;
use caev_core::{DefenderMode, Params};

/// The attacked channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Channel {
    DeltaA,
    DeltaI,
}

impl Channel {
    pub fn name(self) -> &'static str {
        match self {
            Channel::DeltaA => "delta_a",
            Channel::DeltaI => "delta_i",
        }
    }
    /// The paper's Case-2 range (for the grid) and the bisection's upper end.
    pub fn paper_grid(self) -> Vec<f64> {
        match self {
            Channel::DeltaA => (11..=16).map(f64::from).collect(),
            Channel::DeltaI => (1..=10).map(|k| 5.0 * k as f64).collect(),
        }
    }
    pub fn upper(self) -> f64 {
        match self {
            Channel::DeltaA => 16.0,
            Channel::DeltaI => 50.0,
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Channel::DeltaA => "m/s²",
            Channel::DeltaI => "A",
        }
    }
    /// (Δa, ΔI) of magnitude `m` on this channel, with the sign that pushes the ego forward.
    pub fn inputs(self, m: f64) -> (f64, f64) {
        match self {
            Channel::DeltaA => (m, 0.0),
            Channel::DeltaI => (0.0, -m),
        }
    }
}

/// Scenario settings that move the thresholds; printed in every report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub stop_time: f64,
    pub step: f64,
    pub onset: f64,
    /// End of the attack [s] (exclusive); none: it lasts to the end of the run.
    pub end: Option<f64>,
    /// Where in the cycle the run starts [s] (a start at speed).
    pub time_offset: f64,
    /// The leader (`leader.profile`): a built-in one, not `external`.
    pub profile: LeaderProfile,
    /// Speed added to the cycle (the constant leader's speed) [m/s] (`leader.initial_speed`).
    pub initial_speed: f64,
    pub criterion: Criterion,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            stop_time: 600.0,
            step: 0.01,
            onset: 0.0,
            end: None,
            time_offset: 0.0,
            profile: LeaderProfile::Us06,
            initial_speed: 0.0,
            criterion: Criterion::Margin,
        }
    }
}

impl Settings {
    /// The cruise setting of the Case-2 study: HWFET, the attack only while cruising
    /// (30 s ≤ t < 740 s; the end matters, HWFET stops at 765 s), run to the cycle's end.
    pub fn cruise() -> Self {
        Settings {
            profile: LeaderProfile::Hwfet,
            onset: 30.0,
            end: Some(740.0),
            stop_time: 765.0,
            ..Settings::default()
        }
    }

    pub fn describe(&self) -> String {
        format!(
            "leader profile {}{} from t = {} s of the cycle, {} s run, communication step {} s, step attack from t = {} s{}, \
             criterion {} for the whole run",
            leader_label(self.profile),
            if self.initial_speed != 0.0 { format!(" + {} m/s", self.initial_speed) } else { String::new() },
            self.time_offset,
            self.stop_time,
            self.step,
            self.onset,
            match self.end {
                Some(e) => format!(" to t = {e} s"),
                None => String::new(),
            },
            self.criterion.condition()
        )
    }

    /// The settings' part of a resume key.
    pub(super) fn key(&self) -> String {
        // Settings added later appear only when they differ from the default, so results
        // files written before them still resume.
        let mut k = format!(
            "{}|{}|{}|{}|{}|{:?}",
            self.stop_time,
            self.step,
            self.onset,
            self.time_offset,
            modes::key(self.profile),
            self.criterion
        );
        if let Some(e) = self.end {
            k += &format!("|end {e}");
        }
        if self.initial_speed != 0.0 {
            k += &format!("|v0 {}", self.initial_speed);
        }
        k
    }

    /// A step attack (Δa, ΔI) on the settings' window [onset, end).
    pub fn step_attack(&self, delta_a: f64, delta_i: f64) -> Attack {
        let step = |magnitude: f64| vec![Profile::Step { magnitude, onset: self.onset, end: self.end }];
        Attack { delta_a: step(delta_a), delta_i: step(delta_i), ..Attack::default() }
    }

    /// The run of `defender` under `attack` with these settings, stopped once unsafe.
    pub fn setup<'a>(&self, defender: DefenderMode, attack: &'a Attack) -> Setup<'a> {
        Setup {
            instance: "sweep",
            defender,
            leader: self.profile,
            time_offset: self.time_offset,
            initial_speed: self.initial_speed,
            stop_time: self.stop_time,
            step: self.step,
            criterion: self.criterion,
            attack,
            params: &[],
            outputs: &[],
            stop_when_unsafe: true,
        }
    }

    /// Check the settings; messages name the option and its allowed range.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("--onset", self.onset),
            ("--time-offset", self.time_offset),
            ("--initial-speed", self.initial_speed),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SweepError::Setting(format!("{name} = {v}: must be finite and >= 0")));
            }
        }
        if !(self.stop_time.is_finite() && self.stop_time > 0.0) {
            return Err(SweepError::Setting(format!(
                "--stop-time = {}: must be finite and > 0",
                self.stop_time
            )));
        }
        if !(self.stop_time >= self.step) {
            return Err(SweepError::Setting(format!(
                "--stop-time = {:?}: must be >= the communication step ({} s)",
                self.stop_time, self.step
            )));
        }
        // An attack window outside the run would report "safe" for an attack never applied.
        if !(self.onset < self.stop_time) {
            return Err(SweepError::Setting(format!(
                "--onset = {}: must be < --stop-time ({}): no attack would be applied",
                self.onset, self.stop_time
            )));
        }
        if let Some(e) = self.end {
            if !(e.is_finite() && e > self.onset && e <= self.stop_time) {
                return Err(SweepError::Setting(format!(
                    "--end = {e}: must be in (--onset, --stop-time] = ({}, {}]",
                    self.onset, self.stop_time
                )));
            }
        }
        if !modes::built_in(self.profile) {
            return Err(SweepError::Setting(format!(
                "leader profile {}: allowed {}",
                self.profile,
                modes::names(modes::built_in)
            )));
        }
        Ok(())
    }
}

/// The leader as the reports write it: drive cycles as their acronyms (US06), others by name.
pub fn leader_label(p: LeaderProfile) -> String {
    if p.table().is_some() {
        p.name().to_ascii_uppercase()
    } else {
        p.name().to_string()
    }
}

/// The closed-form limit of a saturated canceller: at steady cruise d − d_r = h·w − x/k_p with
/// x the uncancelled net disturbance, so a canceller bounded by a_max holds d ≥ d_r up to
/// Δa* = a_max + k_p·h·w_min, w_min the lowest leader speed while the attack lasts (cycle
/// table, plus the added speed); ΔI* = κ·Δa*/V. a_max, k_p and h are `params`' (the FMU's
/// defaults: `Params::default()`). Returns (w_min, Δa*).
pub fn closed_form_delta_a(s: &Settings, params: &Params) -> Option<(f64, f64)> {
    let w_min = match s.profile.table() {
        Some(t) => {
            let lo = (s.time_offset + s.onset).floor() as usize;
            let hi = (s.time_offset + s.end.unwrap_or(s.stop_time).min(s.stop_time)).ceil() as usize;
            t.get(lo..=hi.min(t.len() - 1))?.iter().copied().fold(f64::INFINITY, f64::min)
        }
        None => 0.0,
    } + s.initial_speed;
    Some((w_min, params.defender.a_max + params.cacc.kp * params.cacc.h * w_min))
}
