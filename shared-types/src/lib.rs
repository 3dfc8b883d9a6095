//! Types shared by the plant, the controller and every transport between them.
//!
//! * [`config`]: the scenario file (TOML) with validation and documented defaults.
//! * [`two_link_arm`]: the rigid-body model of the book's two-link planar elbow arm (ch. 3),
//!   used by the plant and by the model-based controllers alike.
//! * [`reference`]: desired trajectories q_d(t), q̇_d(t), q̈_d(t).
//! * [`error`]: typed errors.

pub mod cli;
pub mod config;
pub mod error;
pub mod ipc;
pub mod messages;
pub mod nonlinear_models;
pub mod plot;
pub mod recorder;
pub mod reference;
pub mod rng;
pub mod rt;
pub mod transport;
pub mod two_link_arm;

pub use config::Scenario;
pub use error::ConfigError;

/// Two-vector of joint quantities (angles, rates, torques).
pub type Vec2 = nalgebra::SVector<f64, 2>;
/// 2×2 matrix (inertia, Coriolis).
pub type Mat2 = nalgebra::SMatrix<f64, 2, 2>;
