//! The column layout of a run and one kept point of the plot series: what the recorder writes
//! and the figures draw, shared by both without either knowing the other.

use shared_types::sample::MAX_DIM;
use shared_types::sample::MAX_STATE_VALUES;

/// Column layout of a run (all names are `'static`, taken from the plant and controller).
#[derive(Debug, Clone)]
pub struct Layout {
    pub state_names: &'static [&'static str],
    pub output_names: &'static [&'static str],
    pub input_names: &'static [&'static str],
    pub controller_state_names: &'static [&'static str],
}

/// One kept point of the plot series.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlotPoint {
    pub t: f64,
    pub y: [f64; MAX_DIM],
    pub yd: [f64; MAX_DIM],
    pub u: [f64; MAX_DIM],
    pub r_norm: f64,
    pub controller_state: [f64; MAX_STATE_VALUES],
}
