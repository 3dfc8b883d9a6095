//! The book's claims, chapter by chapter, in process (no second process, no timing), as one
//! executable.
//!
//! Each file is one module (its tests are named `file::test`); they stay beside this one, so
//! the links to them hold: one test executable links once instead of once per file.

mod book_behaviour;
mod brunovsky_book_claims;
mod brunovsky_design_conditions;
mod ch5_open_loop_claims;
mod discrete_ch7_claims;
mod discrete_ch8_9_claims;
mod discrete_ch8_long_run_claims;
mod discrete_g_leakage_claims;
mod discrete_g_long_run_claims;
mod discrete_passivity_claims;
mod flexible_link_claims;
mod force_position_claims;
mod n_joint_arms;
mod partitioned_nn_claims;
mod rled_claims;
mod soak_boundedness;
