//! The one controller trait every runner, transport and FMU drives ([`LoopController`]): the
//! controller owns the reference trajectory, receives the plant state x_k at t_k, answers with
//! u_k, advances its learned state, and saves/restores that state ([`crate::saved_state`]).
//! Families supply their laws beneath it: the arm laws ([`crate::arm::law::ArmControlLaw`],
//! closed in [`crate::arm::controller::ArmController`]) through
//! [`crate::arm::tracking::ReferencedArmController`], the chapter 2/6 laws
//! ([`crate::brunovsky::law::Controller`]) through [`crate::brunovsky::tracking::BrunovskyLoop`];
//! [`crate::from_scenario`] picks the one a scenario names. This file knows none of them.

use crate::nets::one_layer_view::OneLayerView;
use crate::saved_state::{SavedState, StateError};

/// A controller with its reference, under the sampled-data contract (docs/semantics.md).
pub trait LoopController: Send {
    /// u_k for the plant state `x` at `t` (= t_k); writes `u[..n_inputs]`.
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]);
    /// Advances the internal state from t_k to t_{k+1} (forward Euler, step `h`).
    fn advance(&mut self, h: f64);
    /// Told t_{k+1} after `advance`, before x_{k+1} exists: a controller may evaluate there
    /// what depends on t alone (its reference), so that the controller process keeps it off
    /// the path from receiving x_{k+1} to sending u_{k+1}. `control` gives the same bits
    /// whether or not this was called, and for any t (a prepared value is used only for that
    /// exact t, and is made of the reference as it is: the process calls `prepare` and the
    /// next `control` with nothing in between). Nothing by default.
    fn prepare(&mut self, _t_next: f64) {}
    /// ‖r‖ of the last sample.
    fn r_norm(&self) -> f64;
    /// Names of the internal state values (see [`ArmControlLaw::state_names`]).
    fn state_names(&self) -> &'static [&'static str];
    /// Current internal state values.
    fn state_values(&self, out: &mut [f64]);
    /// Names of the learned-weight norms reported besides the state values (‖W‖, ‖V‖ of the
    /// chapter 6 nets, whose state values are f̂, ĝ, …); default none. The arm NNs report theirs
    /// as state values (`W_norm`, `V_norm`).
    fn weight_norm_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// The norms named by [`LoopController::weight_norm_names`] at t_k, into
    /// `out[..weight_norm_names().len()]`.
    fn weight_norms(&self, _out: &mut [f64]) {}
    /// The scenario `kind` of the controller.
    fn kind(&self) -> &'static str;
    /// The mutable state (weights, estimates, integrals, the last sample's diagnostics) — the
    /// one state-save mechanism of every controller: FMU state, checkpoints ([`crate::saved_state`]).
    fn save_state(&self) -> Result<SavedState, StateError>;
    /// Restores a state saved by a controller built from the same configuration; a state of
    /// another kind, a corrupted one or one with a non-finite number is refused and leaves the
    /// controller unchanged.
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError>;
    /// Starts a new run from the restored learned state (the warm start): forgets what the
    /// last sample of the saved run left for its next one (an update waiting for r(k+1), a
    /// prediction) and the run's own counts, keeps the weights and estimates. Nothing to forget
    /// by default (the continuous-time laws overwrite it at their first sample).
    fn begin_new_run(&mut self) {}
    /// Whole-run figures for summary.json that are not per-sample values — e.g. counts of the
    /// samples that violated a state-dependent design condition (Theorem 8.3.2), an
    /// identifier's late relative error — as `(name, value)` pairs; none by default. Called
    /// once after the run (no allocation in the controller).
    fn run_figures(&self, _out: &mut dyn FnMut(&'static str, f64)) {}
    /// The one-layer discrete net (Tables 7.2.1 / 7.2.2) after the last `control`, read-only,
    /// for the §7.4 passivity monitor; None for every other controller (the default).
    fn one_layer_view(&self) -> Option<OneLayerView<'_>> {
        None
    }
}
