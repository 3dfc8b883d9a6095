//! The three-state feedback-linearization example of §2.4.1 (eq. 2.4.2, Example 2.4.1).

use super::Dynamics;
use nalgebra::Vector3;

/// The three-state feedback-linearization example of §2.4.1 (eq. 2.4.2, Example 2.4.1):
///
/// ```text
/// x1' = x1 x2 + x3
/// x2' = −2 x2 + x1 u
/// x3' = sin x1 + 2 x1 x2 + u,        y = x1
/// ```
///
/// Differentiating y twice (eq. 2.4.4): `ÿ = f(x) + g(x) u` with
/// `f = sin x1 + x2 x3 + x1 x2²`, `g = 1 + x1²` (relative degree 2, well defined).
/// The internal dynamics is x2 (eq. 2.4.17); the zero dynamics `x2' = −2 x2` (2.4.18) is AS.
pub use shared_types::nonlinear_models::ThreeStateModel as ThreeStateExample;

impl Dynamics<3> for ThreeStateExample {
    #[inline]
    fn derivative(&self, _t: f64, x: &Vector3<f64>, u: f64) -> Vector3<f64> {
        Vector3::new(
            x[0] * x[1] + x[2],
            -2.0 * x[1] + x[0] * u,
            x[0].sin() + 2.0 * x[0] * x[1] + u,
        )
    }
}
