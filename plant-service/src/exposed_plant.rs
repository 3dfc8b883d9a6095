//! A [`Plant`] over a model whose transports see its integrated state rearranged or extended
//! (outputs first, derived outputs added): the §5.2 plants. The model says how; this wrapper
//! holds the state, integrates it with the project's RK4 and keeps the exposed vector current.

use crate::brunovsky::{rk4_interval, Dynamics};
use crate::plant::Plant;
use nalgebra::SVector;
use shared_types::config::PlantLayout;
use shared_types::saved_state::{self, SavedState, StateError};

/// A model integrated in `N` states and exposed in `E` (the layout's state names).
pub trait ExposedModel<const N: usize, const E: usize>: Dynamics<N> {
    /// The scenario `kind`.
    const KIND: &'static str;
    /// The exposed signals; the first `output_names.len()` exposed states are the outputs.
    const LAYOUT: PlantLayout;
    /// The exposed state of the integrated state `x`.
    fn expose(&self, x: &SVector<f64, N>) -> [f64; E];
}

/// The plant of an [`ExposedModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExposedPlant<M, const N: usize, const E: usize> {
    /// The model.
    pub model: M,
    /// RK4 sub-steps per control period (≥ 1).
    pub substeps: u32,
    x: SVector<f64, N>,
    exposed: [f64; E],
}

impl<M: ExposedModel<N, E>, const N: usize, const E: usize> ExposedPlant<M, N, E> {
    /// `model` in the integrated state `x0`.
    pub fn new(model: M, x0: [f64; N], substeps: u32) -> Self {
        let x = SVector::from(x0);
        let exposed = model.expose(&x);
        Self {
            model,
            substeps: substeps.max(1),
            x,
            exposed,
        }
    }

    /// The integrated state.
    pub fn x(&self) -> &SVector<f64, N> {
        &self.x
    }
}

impl<M, const N: usize, const E: usize> Plant for ExposedPlant<M, N, E>
where
    M: ExposedModel<N, E> + Send,
{
    fn kind(&self) -> &'static str {
        M::KIND
    }
    fn state_names(&self) -> &'static [&'static str] {
        M::LAYOUT.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        M::LAYOUT.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        M::LAYOUT.output_names
    }
    fn state(&self) -> &[f64] {
        &self.exposed
    }
    fn outputs(&self, out: &mut [f64]) {
        let n = M::LAYOUT.output_names.len();
        out[..n].copy_from_slice(&self.exposed[..n]);
    }
    #[inline]
    fn step(&mut self, t: f64, h: f64, u: &[f64]) {
        self.x = rk4_interval(&self.model, t, h, &self.x, u[0], self.substeps);
        self.exposed = self.model.expose(&self.x);
    }
    /// The integrated state in its own order (the exposed vector follows from it).
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(M::KIND, self.x.as_slice())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let x: [f64; N] = saved_state::restore_state_vector(M::KIND, s)?;
        self.x = SVector::from(x);
        self.exposed = self.model.expose(&self.x);
        Ok(())
    }
}
