//! Plants and their integrators, and the closed-loop machinery every transport shares.
//!
//! * [`plant`]: the [`Plant`] abstraction; [`two_link_arm`]: the arm of chapter 3; [`rk4`].
//! * [`closed_loop`]: the in-process runner, the reference implementation of the sampled-data
//!   contract (docs/semantics.md).
//! * [`recorder`]: trajectory.csv, the summary statistics and the trajectory digest;
//!   [`plot`]: tracking.png.
//! * [`setup`]: plant and controller from a scenario.

pub mod closed_loop;
pub mod plant;
pub mod plot;
pub mod recorder;
pub mod rk4;
pub mod setup;
pub mod simulate;
pub mod two_link_arm;

pub use plant::Plant;
