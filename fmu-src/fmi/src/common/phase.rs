//! The Co-Simulation state machine both FMI versions share: an instance's phase. Which
//! functions each phase allows is the version's ABI (`fmi2::mask`, `fmi3::mask`).
//!
//! FMI 2.0's `StepComplete` is FMI 3.0's Step Mode; `StepFailed` is where a step the model
//! could not finish leaves the instance (FMI 2.0: after `fmi2Discard`; FMI 3.0: after
//! `terminateSimulation = fmi3True`); `StepInProgress` and `StepCanceled` exist in FMI 2.0 only
//! and are never entered (steps are synchronous). A call that returns an error moves the
//! instance to `Terminated`, where what may follow an error is possible (reading values,
//! reset, the FMU-state functions, freeing the instance), so there is no separate error phase;
//! a fatal error moves it to `Fatal`, where only freeing the instance is possible.

use super::status::Version;
use std::fmt;

/// States of the Co-Simulation state machine (bit flags, as the Reference FMUs' masks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Phase {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Fatal = 1 << 8,
}

impl Phase {
    /// Every phase, in code order.
    pub const ALL: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepInProgress,
        Phase::StepFailed,
        Phase::StepCanceled,
        Phase::Terminated,
        Phase::Fatal,
    ];
    #[inline]
    pub fn bit(self) -> u32 {
        self as u32
    }
    /// Whether `fmi2ExitInitializationMode` has happened (the model then runs).
    pub fn initialized(self) -> bool {
        !matches!(self, Phase::Instantiated | Phase::InitializationMode)
    }
    /// The code of the phase in a serialized FMU state (its position in [`Phase::ALL`]).
    pub fn code(self) -> u8 {
        Phase::ALL.iter().position(|p| *p == self).unwrap_or(0) as u8
    }
    pub fn from_code(c: u8) -> Option<Phase> {
        Phase::ALL.get(c as usize).copied()
    }
}

impl Phase {
    /// The state's name in `version`'s standard, for messages.
    pub fn label(self, version: Version) -> &'static str {
        match (self, version) {
            (Phase::StepComplete, Version::Fmi3) => "StepMode",
            (Phase::StepFailed, Version::Fmi3) => "StepMode (the simulation ended: terminateSimulation)",
            (Phase::Instantiated, _) => "Instantiated",
            (Phase::InitializationMode, _) => "InitializationMode",
            (Phase::StepComplete, _) => "StepComplete",
            (Phase::StepInProgress, _) => "StepInProgress",
            (Phase::StepFailed, _) => "StepFailed",
            (Phase::StepCanceled, _) => "StepCanceled",
            (Phase::Terminated, _) => "Terminated",
            (Phase::Fatal, _) => "Fatal",
        }
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The mask of a set of phases (bit union), for the per-version allowed-state tables
/// (`fmi2::mask`, `fmi3::mask`).
pub const fn mask(p: &[Phase]) -> u32 {
    let mut x = 0;
    let mut k = 0;
    while k < p.len() {
        x |= p[k] as u32;
        k += 1;
    }
    x
}

/// Every phase but `Fatal`: where the life-cycle functions (logging, reset, FMU states) may be
/// called in both versions.
pub const ANY_LIVE: u32 = mask(&[
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::StepComplete,
    Phase::StepFailed,
    Phase::StepCanceled,
    Phase::Terminated,
]);

#[cfg(test)]
mod tests {
    use super::*;

    /// The codes are part of the FMU-state format: the phases a state can hold keep theirs.
    #[test]
    fn codes_are_positions_and_round_trip() {
        use Phase::*;
        let stored = [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
        ];
        for (k, p) in stored.into_iter().enumerate() {
            assert_eq!(p.code() as usize, k);
        }
        for p in Phase::ALL {
            assert_eq!(Phase::from_code(p.code()), Some(p));
        }
        assert_eq!(Phase::from_code(Phase::ALL.len() as u8), None);
        assert_eq!(ANY_LIVE & Fatal.bit(), 0);
        assert_eq!(StepComplete.label(Version::Fmi3), "StepMode");
    }
}
