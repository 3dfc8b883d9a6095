//! The plant abstraction every transport drives.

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
}
