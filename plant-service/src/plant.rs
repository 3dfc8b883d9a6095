//! The plant abstraction every transport drives.

use shared_types::saved_state::{SavedState, StateError};

/// A continuous-time plant sampled every control period. Implementations integrate their
/// dynamics over one period with the control input held (zero-order hold).
pub trait Plant: Send {
    /// The scenario `kind` of this plant.
    fn kind(&self) -> &'static str;
    /// Names of the state vector's entries (CSV column names).
    fn state_names(&self) -> &'static [&'static str];
    /// Names of the control inputs.
    fn input_names(&self) -> &'static [&'static str];
    /// Names of the tracked outputs (the reference has one channel per output).
    fn output_names(&self) -> &'static [&'static str];
    /// The current state x.
    fn state(&self) -> &[f64];
    /// Writes the tracked outputs y = h(x) into `out[..output_names().len()]`.
    fn outputs(&self, out: &mut [f64]);
    /// Integrates `[t, t + h]` with `u` held.
    fn step(&mut self, t: f64, h: f64, u: &[f64]);
    /// Told t_k while u_k is not known yet (the plant process, waiting for the command): a
    /// plant may evaluate there what its next [`Plant::step`] needs from t and the state alone
    /// (the first RK4 stage's loads), off the path from receiving u_k to publishing x_{k+1}.
    /// `step` gives the same bits whether or not this was called: a prepared value is used
    /// only for that exact t and state (and is made of the parameters as they are: the process
    /// calls `prepare` and `step` with nothing in between). Nothing by default.
    fn prepare(&mut self, _t: f64) {}
    /// The integrated state vector, tagged with [`Plant::kind`] — the one state-save mechanism
    /// the controllers use too ([`shared_types::saved_state`]), for the FMU state and any
    /// checkpoint. Never the parameters: a state is restored into a plant built from the same
    /// configuration. A plant holds no clock (t is an argument of [`Plant::step`]), so after
    /// [`Plant::restore_state`] the same steps continue the trajectory bit for bit.
    fn save_state(&self) -> SavedState;
    /// Restores a state [`Plant::save_state`] wrote; a state of another kind or version, of
    /// another length or holding a non-finite number is refused with a typed error and leaves
    /// the plant unchanged.
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError>;
    /// Whole-run figures for summary.json (name, value), e.g. the URDF arm's effort clips;
    /// none by default.
    fn run_figures(&self, _out: &mut dyn FnMut(&'static str, f64)) {}
}
