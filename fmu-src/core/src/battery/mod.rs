//! Battery cell (single particle model); split into one-concern files in the next commit.

mod rk4_map;
pub use rk4_map::*;
