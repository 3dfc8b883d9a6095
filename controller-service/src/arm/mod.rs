//! The robot-arm controllers of chapters 3–5: on the two-link arm the law trait and its sample
//! ([`law`]), the closed set a scenario selects ([`controller`]), the loop that owns the
//! reference ([`tracking`]), the filtered error r = ė + Λe shared by the laws
//! ([`filtered_error`]), and the laws by chapter: [`classical`] (ch. 3), [`nn`] (ch. 4) and
//! the chapter 5 [`extensions`] (force/position, flexible link, RLED), which run as loops of
//! their own; on a serial arm of n joints read from URDF, the n-joint family [`joints`].

pub mod classical;
pub mod controller;
pub mod extensions;
pub mod filtered_error;
pub mod joints;
pub mod law;
pub mod nn;
pub mod tracking;
pub mod urdf_plant_model;
