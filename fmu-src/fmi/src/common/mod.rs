//! The FMI glue both versions share, written once: the variable table ([`variables`], with
//! [`units`]), an instance and its state machine ([`instance`], [`phase`], [`clock`],
//! [`status`]), FMU states and their checked envelope ([`snapshot`]), logging ([`logging`]),
//! the C-boundary helpers every exported function uses ([`abi`]), `modelDescription.xml`
//! ([`xml`]: the document and the identity; each version adds its dialect) and the
//! documentation ([`docs`]). No physics: the numbers come from `caev_core`.

pub(crate) mod abi;
pub mod clock;
pub mod docs;
pub mod instance;
pub mod logging;
pub mod phase;
pub mod snapshot;
pub mod status;
pub mod units;
pub mod variables;
pub mod xml;
