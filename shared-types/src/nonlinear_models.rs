//! Input–output models of the nonlinear systems of chapters 2 and 6, shared by the plants and
//! by the controllers that use the model (feedback linearization), like [`crate::two_link_arm`]
//! is for the arm: one definition of f and g.

pub use crate::config::VdpInputGain;

/// Controlled Van der Pol system in Brunovsky form, Examples 6.3.1 / 6.3.2:
/// `x1' = x2`, `x2' = f(x) + g(x) u` with `f(x) = (1 − x1²) x2 − x1` and `g` per
/// [`VdpInputGain`] (`Unit` is the Ex 2.1.2 oscillator with an additive input).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VanDerPolModel {
    /// Which example's input gain is used.
    pub gain: VdpInputGain,
}

impl VanDerPolModel {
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
    /// Drift `f(x) = (1 − x1²) x2 − x1`.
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

/// The three-state example of §2.4.1 (eq. 2.4.2): `x1' = x1 x2 + x3`, `x2' = −2 x2 + x1 u`,
/// `x3' = sin x1 + 2 x1 x2 + u`, `y = x1`; differentiating y twice (eq. 2.4.4) gives
/// `ÿ = f(x) + g(x) u`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThreeStateModel;

impl ThreeStateModel {
    /// `f(x) = sin x1 + x2 x3 + x1 x2²` (eq. 2.4.4).
    #[inline]
    pub fn f(x: &[f64]) -> f64 {
        x[0].sin() + x[1] * x[2] + x[0] * x[1] * x[1]
    }
    /// `g(x) = 1 + x1²` (eq. 2.4.4).
    #[inline]
    pub fn g(x: &[f64]) -> f64 {
        1.0 + x[0] * x[0]
    }
    /// `ẏ = x1 x2 + x3`.
    #[inline]
    pub fn y_dot(x: &[f64]) -> f64 {
        x[0] * x[1] + x[2]
    }
}
