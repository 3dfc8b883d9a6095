//! One closed-loop sample as every runner hands it on, and the fixed maxima that size every
//! per-step buffer (and the iceoryx2 messages, which carry arrays of these lengths).

/// Most joints of a serial arm (URDF plants, the n-joint laws). Twelve covers the 6- and 7-joint
/// industrial arms and a 7-joint arm on a linear axis or with a 2-joint gripper/turret, while keeping the fixed-size messages and per-step buffers small (a state message
/// is 264 bytes).
pub const MAX_JOINTS: usize = 12;
/// Most plant states any plant of this project has: [q, q̇] of [`MAX_JOINTS`] joints.
pub const MAX_DIM: usize = 2 * MAX_JOINTS;
/// Most control inputs any plant has: a torque per joint.
pub const MAX_INPUTS: usize = MAX_JOINTS;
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

/// Which value of a sample is not a finite number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonFinite {
    /// `x[i]`, the plant state.
    State(usize),
    /// `u[i]`, the control input.
    Input(usize),
    /// `controller_state[i]`.
    ControllerState(usize),
    /// ‖r‖.
    RNorm,
}

/// Index of the first non-finite entry of `xs` (a scan, no allocation).
#[inline]
pub fn first_non_finite(xs: &[f64]) -> Option<usize> {
    xs.iter().position(|v| !v.is_finite())
}

impl SampleView<'_> {
    /// The first non-finite value of the sample, in the order state, input, controller state,
    /// ‖r‖; `None` if every value is finite. Cheap enough for every step (no allocation).
    #[inline]
    pub fn first_non_finite(&self) -> Option<NonFinite> {
        if let Some(i) = first_non_finite(self.x) {
            return Some(NonFinite::State(i));
        }
        if let Some(i) = first_non_finite(self.u) {
            return Some(NonFinite::Input(i));
        }
        if let Some(i) = first_non_finite(self.controller_state) {
            return Some(NonFinite::ControllerState(i));
        }
        if !self.r_norm.is_finite() {
            return Some(NonFinite::RNorm);
        }
        None
    }

    /// The value `which` points at.
    pub fn value(&self, which: NonFinite) -> f64 {
        match which {
            NonFinite::State(i) => self.x[i],
            NonFinite::Input(i) => self.u[i],
            NonFinite::ControllerState(i) => self.controller_state[i],
            NonFinite::RNorm => self.r_norm,
        }
    }
}

/// The signal names of a run, to name a non-finite value.
#[derive(Debug, Clone, Copy)]
pub struct SignalNames {
    pub state: &'static [&'static str],
    pub input: &'static [&'static str],
    pub controller_state: &'static [&'static str],
}

impl SignalNames {
    /// E.g. "plant state q1", "control input tau2", "controller state W_norm".
    pub fn describe(&self, which: NonFinite) -> String {
        let name =
            |names: &[&str], i: usize| names.get(i).map_or(format!("#{i}"), |s| s.to_string());
        match which {
            NonFinite::State(i) => format!("plant state {}", name(self.state, i)),
            NonFinite::Input(i) => format!("control input {}", name(self.input, i)),
            NonFinite::ControllerState(i) => {
                format!("controller state {}", name(self.controller_state, i))
            }
            NonFinite::RNorm => "controller r_norm".to_owned(),
        }
    }
}

/// A run stopped because a value became non-finite (NaN or ±inf).
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The sample index k and its time t_k.
    pub k: u64,
    pub t: f64,
    /// Which signal, e.g. "plant state q1".
    pub signal: String,
    /// Its value (NaN, inf or -inf).
    pub value: f64,
}

impl std::fmt::Display for Divergence {
    /// summary.json's `ended`: `diverged at t = 0.123: plant state q1 = NaN`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "diverged at t = {}: {} = {}",
            self.t, self.signal, self.value
        )
    }
}

/// True if summary.json's `ended` reports a divergence.
pub fn is_divergence(ended: &str) -> bool {
    ended.starts_with("diverged at t = ")
}
