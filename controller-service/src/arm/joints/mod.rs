//! The chapter 3–4 robot-arm laws on a serial arm of n = 1…[`MAX_JOINTS`] joints (a URDF
//! plant): the n-joint sample and law trait ([`law`]), the model-free laws —
//! independent-joint PD and the ch. 4 PD baseline ([`pd`]), the FLNN of Tables
//! 4.2.1/4.2.2 with the sigmoid basis ([`functional_link`]), the two-layer NN of Tables
//! 4.3.1–4.3.3 ([`two_layer`]), — and the
//! laws that believe a URDF model: computed torque (§3.3), PD-gravity, robust saturation
//! (3.4.16) ([`model_based`]); the closed set ([`controller`]) and the loop that
//! owns the reference ([`tracking`]).
//!
//! Storage is fixed-size (nalgebra vectors and matrices of [`MAX_JOINTS`] joints and
//! `MAX_HIDDEN` neurons, the NN input of 1 + 5·[`MAX_JOINTS`] = 61 entries); only the leading n
//! joints (n_in = 1 + 5n inputs, L neurons) are computed, so a step costs O(n·L) and never
//! allocates. The two-link laws of [`crate::arm::classical`] and [`crate::arm::nn`] stay the
//! closed-form arm's (their digests are fixed); this family is the URDF plants'.
//!
//! [`MAX_JOINTS`]: shared_types::sample::MAX_JOINTS

pub mod controller;
pub mod functional_link;
pub mod law;
pub mod model_based;
pub mod partitioned;
pub mod pd;
pub mod tracking;
pub mod two_layer;
