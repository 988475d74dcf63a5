//! FMI 2.0 allowed-state masks (the Reference FMUs' `MASK_fmi2…`, Co-Simulation subset).

use crate::common::phase::{mask as m, Phase::*, ANY_LIVE};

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
