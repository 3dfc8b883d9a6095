//! The in-process closed loop: the reference implementation of the sampled-data contract.
//!
//! For k = 0..=N: t_k = k·h; the controller samples x_k and its reference at t_k and returns
//! u_k; the sample is recorded; then (for k < N) the controller advances its state to t_{k+1}
//! by forward Euler and the plant integrates [t_k, t_{k+1}] with u_k held.
//!
//! A sample with a non-finite value (plant state, input, controller state or ‖r‖) ends the run
//! as [`LoopEnd::Diverged`] before it is observed: the observer sees only finite samples. The
//! check is a scan of the sample's few values, no allocation.

use crate::plant::Plant;
use controller_service::{LoopController, MAX_STATE_VALUES};
use std::ops::ControlFlow;

pub use shared_types::sample::{Divergence, SampleView, SignalNames, MAX_DIM};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum LoopEnd {
    /// All N steps done.
    Completed,
    /// The observer asked to stop after sample `k` (e.g. Ctrl-C).
    Stopped { reason: String },
    /// Sample `k` had a non-finite value; samples 0..k were observed, k was not.
    Diverged(Divergence),
}

impl LoopEnd {
    /// summary.json's `ended`.
    pub fn describe(&self) -> String {
        match self {
            LoopEnd::Completed => "completed".to_owned(),
            LoopEnd::Stopped { reason } => reason.clone(),
            LoopEnd::Diverged(d) => d.to_string(),
        }
    }
}

/// Runs `steps` control periods of length `period`. `observe` sees every sample k = 0..=steps
/// and may stop the run by returning `ControlFlow::Break(reason)`.
pub fn run_in_process(
    plant: &mut dyn Plant,
    controller: &mut dyn LoopController,
    period: f64,
    steps: u64,
    mut observe: impl FnMut(&SampleView<'_>) -> ControlFlow<String>,
) -> LoopEnd {
    let n_u = plant.input_names().len();
    let n_c = controller.state_names().len().min(MAX_STATE_VALUES);
    let mut u = [0.0; MAX_DIM];
    let mut cs = [0.0; MAX_STATE_VALUES];
    for k in 0..=steps {
        let t = k as f64 * period;
        controller.control(t, plant.state(), &mut u[..n_u]);
        controller.state_values(&mut cs);
        let view = SampleView {
            k,
            t,
            x: plant.state(),
            u: &u[..n_u],
            r_norm: controller.r_norm(),
            controller_state: &cs[..n_c],
        };
        if let Some(which) = view.first_non_finite() {
            let names = SignalNames {
                state: plant.state_names(),
                input: plant.input_names(),
                controller_state: controller.state_names(),
            };
            return LoopEnd::Diverged(Divergence {
                k,
                t,
                signal: names.describe(which),
                value: view.value(which),
            });
        }
        if let ControlFlow::Break(reason) = observe(&view) {
            return LoopEnd::Stopped { reason };
        }
        if k < steps {
            controller.advance(period);
            plant.step(t, period, &u[..n_u]);
        }
    }
    LoopEnd::Completed
}
