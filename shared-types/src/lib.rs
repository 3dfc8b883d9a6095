//! The pure core's data: everything the plant, the controller and every runner share, with no
//! I/O, no clocks and no `unsafe` (the I/O side — messages, transports, recorder, plots — is the
//! `shared-io` crate in `shared-io/`).
//!
//! * [`config`]: the scenario file (TOML) with validation and documented defaults.
//! * [`two_link_arm`]: the rigid-body model of the book's two-link planar elbow arm (ch. 3),
//!   used by the plant and by the model-based controllers alike.
//! * [`nonlinear_models`]: f and g of the chapter 2 and 6 systems.
//! * [`rigid_body`]: rigid-body dynamics (RNEA, CRBA, forward dynamics) of serial arms read
//!   from URDF.
//! * [`reference`]: desired trajectories q_d(t), q̇_d(t), q̈_d(t).
//! * [`sample`]: one closed-loop sample and the fixed maxima that size per-step buffers.
//! * [`rng`]: the seeded PRNG of random initial weights.
//! * [`saved_state`]: the one state-save mechanism of every controller and plant.
//! * [`state_file`]: `controller_state.bin`, a learned state with the scenario it belongs to.
//! * [`float_fields`]: every float field of a value by name (the finite check of saved states).
//! * [`error`]: typed errors.

#![forbid(unsafe_code)]

pub mod config;
pub mod error;
pub mod flexible_beam;
pub mod float_fields;
pub mod nonlinear_models;
pub mod reference;
pub mod rigid_body;
pub mod rng;
pub mod sample;
pub mod saved_state;
pub mod state_file;
pub mod two_link_arm;

pub use config::Scenario;
pub use error::ConfigError;
pub use saved_state::{SavedState, StateError};

/// Two-vector of joint quantities (angles, rates, torques).
pub type Vec2 = nalgebra::SVector<f64, 2>;
/// 2×2 matrix (inertia, Coriolis).
pub type Mat2 = nalgebra::SMatrix<f64, 2, 2>;
