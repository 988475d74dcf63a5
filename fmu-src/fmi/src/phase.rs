//! The FMI 2.0 Co-Simulation state machine: an instance's phase and, per function, the phases
//! in which it may be called.
//!
//! A call that returns `fmi2Error` moves the instance to `Terminated`, where what may follow an
//! error is possible (reading values, `fmi2Reset`, the FMU-state functions,
//! `fmi2FreeInstance`), so there is no separate error phase; `fmi2Fatal` moves it to `Fatal`,
//! where only `fmi2FreeInstance` is possible.

use std::fmt;

/// States of the FMI 2.0 Co-Simulation state machine (bit flags, as the Reference FMUs' masks).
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

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// Allowed-state masks (the Reference FMUs' `MASK_fmi2…`, Co-Simulation subset).
pub mod mask {
    use super::Phase::*;
    const fn m(p: &[super::Phase]) -> u32 {
        let mut x = 0;
        let mut k = 0;
        while k < p.len() {
            x |= p[k] as u32;
            k += 1;
        }
        x
    }
    pub const ANY_LIVE: u32 =
        m(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated]);
    pub const SET_DEBUG_LOGGING: u32 = ANY_LIVE;
    pub const RESET: u32 = ANY_LIVE;
    pub const FMU_STATE: u32 = ANY_LIVE;
    pub const SETUP_EXPERIMENT: u32 = m(&[Instantiated]);
    pub const ENTER_INIT: u32 = m(&[Instantiated]);
    pub const EXIT_INIT: u32 = m(&[InitializationMode]);
    pub const TERMINATE: u32 = m(&[StepComplete, StepFailed]);
    pub const GET: u32 = m(&[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated]);
    pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete]);
    pub const DO_STEP: u32 = m(&[StepComplete]);
    pub const GET_STATUS: u32 = m(&[StepComplete, StepInProgress, StepFailed, Terminated]);
    pub const DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_INPUT_DERIVATIVES: u32 = m(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: u32 = m(&[StepComplete, StepFailed, StepCanceled, Terminated]);
    pub const CANCEL_STEP: u32 = m(&[StepInProgress]);
}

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
        assert_eq!(mask::ANY_LIVE & Fatal.bit(), 0);
    }
}
