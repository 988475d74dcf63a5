//! FMI 3.0 Co-Simulation allowed-state masks (the standard's state machine without Event,
//! Configuration, Clock-Activation and Intermediate-Update Mode, which this FMU does not
//! enter; see `hasEventMode` in `modelDescription.xml`).
//!
//! FMI 3.0 allows getting start values in Instantiated; the calculated outputs have none there
//! (`Instance::get` refuses them). `StepFailed` is still Step Mode in the standard's terms (after
//! `terminateSimulation = fmi3True`), so inputs may be set there, but no further step is taken.

use crate::common::phase::{mask as m, Phase::*, ANY_LIVE};

pub const SET_DEBUG_LOGGING: u32 = ANY_LIVE;
pub const RESET: u32 = ANY_LIVE;
pub const FMU_STATE: u32 = ANY_LIVE;
/// Functions this FMU does not support answer in every live state with the reason.
pub const UNSUPPORTED: u32 = ANY_LIVE;
pub const ENTER_INIT: u32 = m(&[Instantiated]);
pub const EXIT_INIT: u32 = m(&[InitializationMode]);
pub const TERMINATE: u32 = m(&[StepComplete, StepFailed]);
pub const GET: u32 = m(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated]);
pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete, StepFailed]);
pub const DO_STEP: u32 = m(&[StepComplete]);
