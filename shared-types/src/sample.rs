//! One closed-loop sample as every runner hands it on, and the fixed maxima that size every
//! per-step buffer (and the iceoryx2 messages, which carry arrays of these lengths).

/// Most plant states any plant of this project has.
pub const MAX_DIM: usize = 8;
/// Most control inputs any plant has.
pub const MAX_INPUTS: usize = 4;
/// Most named controller state values (weight norms, estimates) a controller reports.
pub const MAX_STATE_VALUES: usize = 4;

/// One sample at t_k: the plant state, the input u_k, ‖r‖ and the controller's state values.
#[derive(Debug, Clone, Copy)]
pub struct SampleView<'a> {
    pub k: u64,
    pub t: f64,
    pub x: &'a [f64],
    pub u: &'a [f64],
    pub r_norm: f64,
    pub controller_state: &'a [f64],
}
