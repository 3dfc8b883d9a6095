//! The plants' and the runner's integration tests (dynamics against the book's equations, saved
//! states, divergence, realtime accounting), as one executable.
//!
//! Each file is one module (its tests are named `file::test`); they stay beside this one, so
//! the links to them hold: one test executable links once instead of once per file.

mod arm_properties;
mod ch5_plant_derivatives;
mod divergence;
mod plant_derivatives;
mod plant_state;
mod realtime_accounting;
mod rled_arm;
