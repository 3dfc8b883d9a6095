//! The nonlinear plants of chapters 2 and 6 (systems in Brunovsky form
//! `x_i' = x_{i+1}`, `x_n' = f(x) + g(x)u + d`, and the §2.4.1 example with internal dynamics),
//! as [`Plant`]s integrated by the project's RK4 ([`crate::rk4`]) with u held.
//!
//! * [`van_der_pol`]: Ex 2.1.2 (open loop, limit cycle) and the controlled forms of Ex 6.3.1
//!   (g = 1 + x1² + x2²) and Ex 6.3.2 (g = x1²).
//! * [`three_state`]: the three-state example of §2.4.1 (Ex 2.4.1), internal dynamics x2.
//! * [`cstr`]: the CSTR of Ex 6.3.3, dimensionless model (6.3.37), with the inlet-temperature
//!   step. Its state vector as transports see it is `[T_K, x1, x2]` (temperature in kelvin
//!   first: it is the tracked output).
//!
//! All plants are single-input, pure parameter structs implementing [`Dynamics`].

pub mod cstr;
pub mod three_state;
pub mod van_der_pol;

pub use cstr::{Cstr, CstrCase, CstrPlant, NoSteadyState};
pub use three_state::ThreeStateExample;
pub use van_der_pol::{ControlledVanDerPol, VanDerPol};

use crate::plant::Plant;
use crate::rk4::rk4;
pub use nalgebra::SVector;
use shared_types::config::PlantLayout;
use shared_types::saved_state::{self, SavedState, StateError};

/// A single-input continuous-time plant `ẋ = F(t, x, u)` with `N` states.
///
/// Implementations must be pure: the derivative depends only on its arguments and on the
/// (immutable) parameters stored in `self`. Time-dependent exogenous inputs (e.g. the CSTR inlet
/// disturbance) are functions of `t` evaluated inside [`Dynamics::derivative`].
pub trait Dynamics<const N: usize> {
    /// State derivative `ẋ = F(t, x, u)`.
    fn derivative(&self, t: f64, x: &SVector<f64, N>, u: f64) -> SVector<f64, N>;

    /// Plant output `y = h(x)`; `x1` unless a plant states otherwise.
    fn output(&self, x: &SVector<f64, N>) -> f64 {
        x[0]
    }
}

/// Integrates `plant` over `[t, t + h]` with `u` held, by the project's RK4 with `substeps`
/// equal sub-steps (sub-step times computed, never accumulated).
#[inline]
pub fn rk4_interval<P: Dynamics<N> + ?Sized, const N: usize>(
    plant: &P,
    t: f64,
    h: f64,
    x: &SVector<f64, N>,
    u: f64,
    substeps: u32,
) -> SVector<f64, N> {
    rk4(|ti, xi| plant.derivative(ti, xi, u), t, x, h, substeps)
}

/// A [`Dynamics`] model whose state vector is exposed as is (output = x1): the Van der Pol
/// plants and the §2.4.1 example.
#[derive(Debug, Clone, PartialEq)]
pub struct BrunovskyPlant<D, const N: usize> {
    /// The model.
    pub model: D,
    /// RK4 sub-steps per control period (≥ 1).
    pub substeps: u32,
    kind: &'static str,
    layout: PlantLayout,
    x: SVector<f64, N>,
}

impl<D: Dynamics<N>, const N: usize> BrunovskyPlant<D, N> {
    /// The plant `model` in state `x0`.
    pub fn new(
        model: D,
        x0: [f64; N],
        substeps: u32,
        kind: &'static str,
        layout: PlantLayout,
    ) -> Self {
        Self {
            model,
            substeps: substeps.max(1),
            kind,
            layout,
            x: SVector::from(x0),
        }
    }

    /// The current state.
    pub fn x(&self) -> &SVector<f64, N> {
        &self.x
    }
}

impl<D: Dynamics<N> + Send, const N: usize> Plant for BrunovskyPlant<D, N> {
    fn kind(&self) -> &'static str {
        self.kind
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.layout.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        self.layout.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        self.layout.output_names
    }
    fn state(&self) -> &[f64] {
        self.x.as_slice()
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.model.output(&self.x);
    }
    #[inline]
    fn step(&mut self, t: f64, h: f64, u: &[f64]) {
        self.x = rk4_interval(&self.model, t, h, &self.x, u[0], self.substeps);
    }
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(self.kind, self.x.as_slice())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let x: [f64; N] = saved_state::restore_state_vector(self.kind, s)?;
        self.x = SVector::from(x);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    struct Decay;
    impl Dynamics<1> for Decay {
        fn derivative(&self, _t: f64, x: &Vector1<f64>, u: f64) -> Vector1<f64> {
            Vector1::new(-x[0] + u)
        }
    }

    #[test]
    fn rk4_matches_exponential() {
        let x = rk4_interval(&Decay, 0.0, 1.0, &Vector1::new(1.0), 0.0, 100);
        assert!((x[0] - (-1.0f64).exp()).abs() < 1e-10);
    }
}
