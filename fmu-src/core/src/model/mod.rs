//! The closed loop; split into one-concern files in the next commit.

mod step;
pub use step::*;
