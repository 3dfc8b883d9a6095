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

/// Controlled Van der Pol system in Brunovsky form, Examples 6.3.1 / 6.3.2:
/// `x1' = x2`, `x2' = f(x) + g(x) u` with `f(x) = (1 − x1²) x2 − x1` and `g` per [`VdpInputGain`]
/// (`Unit` is [`VanDerPol`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlledVanDerPol {
    /// Which example's input gain is used.
    pub gain: VdpInputGain,
}

impl ControlledVanDerPol {
    /// Example 6.3.1 (g = 1 + x1² + x2²).
    pub const fn ex_6_3_1() -> Self {
        Self {
            gain: VdpInputGain::WellDefined,
        }
    }
    /// Example 6.3.2 (g = x1²).
    pub const fn ex_6_3_2() -> Self {
        Self {
            gain: VdpInputGain::IllDefined,
        }
    }
    /// Drift `f(x) = (1 − x1²) x2 − x1` (unknown to the NN controller; used by tests only).
    #[inline]
    pub fn f(&self, x: &[f64]) -> f64 {
        (1.0 - x[0] * x[0]) * x[1] - x[0]
    }
    /// Input gain `g(x)`.
    #[inline]
    pub fn g(&self, x: &[f64]) -> f64 {
        match self.gain {
            VdpInputGain::Unit => 1.0,
            VdpInputGain::WellDefined => 1.0 + x[0] * x[0] + x[1] * x[1],
            VdpInputGain::IllDefined => x[0] * x[0],
        }
    }
}

impl Dynamics<2> for ControlledVanDerPol {
    #[inline]
    fn derivative(&self, _t: f64, x: &Vector2<f64>, u: f64) -> Vector2<f64> {
        let s = [x[0], x[1]];
        Vector2::new(x[1], self.f(&s) + self.g(&s) * u)
    }
}
