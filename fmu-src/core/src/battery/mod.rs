//! Battery cell: single particle model (SPM) with both electrodes as diffusing spheres
//! [paper Eq. 6–8, SPEC §4].
//!
//! One particle type ([`Particle`]) with two parameter sets ([`ElectrodeParams`]); the anode
//! surface concentration is the paper's state `c_a`. The radial diffusion
//! `∂c/∂t = (D/r²) ∂/∂r (r² ∂c/∂r)`, `∂c/∂r(0) = 0`, `D ∂c/∂r(R) = −j/F`
//! is discretised by a finite-volume scheme on `M` equal-width spherical shells: the
//! semi-discrete system conserves lithium exactly (to round-off, for any Runge–Kutta method),
//! which the SPEC prefers over the finite-difference form of Dey et al. 2015.
//! The surface concentration is reconstructed from the two outer shells and the boundary flux
//! by a quadratic, second-order accurate in `Δ = R/M`.
//!
//! Sign convention: `I > 0` is discharge; lithium leaves the anode and enters the cathode.
//! `j_n = +I/(a_n A L_n)`, `j_p = −I/(a_p A L_p)`, `a = 3ε_s/R_p`.
//!
//! One concern per file (`README.md` lists them and derives the RK4 map); every public item is
//! re-exported here, so callers name it `battery::Item`.

mod cell;
mod ocp;
mod params;
mod particle;
mod profile;
mod rk4_map;
mod run;
mod voltage;

pub use cell::{Cell, ElectrodeModel};
pub use ocp::{ocp_anode, ocp_cathode};
pub use params::{
    CellParams, ElectrodeParams, FARADAY, GAS_CONSTANT, MAX_SHELLS, MIN_SHELLS, OBSERVER_THETA_CLAMP,
    PARTICLE_STEP_MARGIN,
};
pub use particle::Particle;
pub use profile::{CurrentProfile, ProfileError};
pub use rk4_map::{CellStep, Rk4Map, StageSurfaces, SHELL_PAD};
pub use run::{CellRun, CellRunEnd, CellSample};
pub use voltage::VoltageEval;
