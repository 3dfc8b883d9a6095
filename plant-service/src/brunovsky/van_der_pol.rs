//! Van der Pol oscillator, Example 2.1.2, and its controlled Brunovsky forms of Examples 6.3.1 /
//! 6.3.2 (equation sheet, chapters 2 and 6).

use super::Dynamics;
use nalgebra::Vector2;
pub use shared_types::config::VdpInputGain;

/// Van der Pol oscillator, Example 2.1.2 (open loop has a stable limit cycle), with an optional
/// additive input: `x1' = x2`, `x2' = (1 − x1²) x2 − x1 + u`.
///
/// With `u ≡ 0` every non-zero initial state converges to the limit cycle (amplitude ≈ 2 in x1,
/// period ≈ 6.66 s for this unit-damping form).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VanDerPol;

impl Dynamics<2> for VanDerPol {
    #[inline]
    fn derivative(&self, _t: f64, x: &Vector2<f64>, u: f64) -> Vector2<f64> {
        Vector2::new(x[1], (1.0 - x[0] * x[0]) * x[1] - x[0] + u)
    }
}

/// Controlled Van der Pol system in Brunovsky form, Examples 6.3.1 / 6.3.2: the shared model
/// ([`shared_types::nonlinear_models::VanDerPolModel`]) integrated as a plant.
pub use shared_types::nonlinear_models::VanDerPolModel as ControlledVanDerPol;

impl Dynamics<2> for ControlledVanDerPol {
    #[inline]
    fn derivative(&self, _t: f64, x: &Vector2<f64>, u: f64) -> Vector2<f64> {
        let s = [x[0], x[1]];
        Vector2::new(x[1], self.f(&s) + self.g(&s) * u)
    }
}
