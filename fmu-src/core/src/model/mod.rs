//! The closed loop: leader → CACC → u/P → BMS ⇄ battery → P/u → vehicle, with the attack
//! inputs, the residual generators and the defender, integrated by fixed-step RK4.
//!
//! The whole model state is the plain-data [`State`] (`Copy`, fixed-size arrays), so a run can
//! be snapshotted and restored exactly. The internal step is independent of the caller's step:
//! [`Model::advance_to`] splits its interval at the internal step, at every leader breakpoint
//! (so RK4 never integrates across a kink of w_c) and at every agent sample time.
//!
//! One concern per file (`README.md` lists them and the order of one step); the public items
//! are re-exported here (`model::Params`, `model::State`, …).

mod closed_loop;
pub mod codec;
pub mod dependencies;
mod instance;
mod link;
mod outputs;
mod params;
mod state;
mod step;
pub mod stiffness;

pub use instance::Model;
pub use outputs::{Outputs, Signal, SIGNALS};
pub use params::{
    Inputs, Params, SolverParams, WindowPolicy, MAX_INTERNAL_STEP, MAX_WORK_PER_CALL, MIN_INTERNAL_STEP,
};
pub use state::{Aux, State, FAST, STATE_LEN};
pub use stiffness::StiffnessError;
