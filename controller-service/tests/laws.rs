//! The controllers' integration tests (the laws of chapters 2-9 against their tables, saved
//! states), as one executable.
//!
//! Each file is one module (its tests are named `file::test`); they stay beside this one, so
//! the links to them hold: one test executable links once instead of once per file.

mod brunovsky_tuning_laws;
mod discrete_fb_laws;
mod flnn_exact_basis;
mod force_position_law;
mod joint_state;
mod rled_tuning_laws;
mod saved_state;
mod singular_perturbation_design;
mod tuning_laws;
