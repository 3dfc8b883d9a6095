//! Continuous stirred-tank reactor, Example 6.3.3, dimensionless model (6.3.37).

use super::{rk4_interval, Dynamics};
use crate::plant::Plant;
use nalgebra::{SVector, Vector2};
pub use shared_types::config::InletDisturbanceScaling;
use shared_types::config::{CstrConfig, CstrStart, CSTR_LAYOUT};
use shared_types::saved_state::{self, SavedState, StateError};

/// The CSTR has no steady state the solver can bracket (only for `x2c ≤ −γ`, which scenario
/// validation refuses for `start = "steady_state"`).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("no CSTR steady state above x2 = -gamma: (1+beta) x2 - B x1(x2) - beta x2c does not change sign (x2c = {x2c}, gamma = {gamma})")]
pub struct NoSteadyState {
    /// The nominal coolant temperature x2c.
    pub x2c: f64,
    /// γ.
    pub gamma: f64,
}

/// Grid cells of the steady-state scan (two equilibria closer than one cell, ≈ 0.006 in x2
/// for the book's cases, would be missed; the book's cases have none).
const STEADY_STATE_SCAN_CELLS: usize = 4096;

/// The three parameter cases of the CSTR, Example 6.3.3 (table after eq. 6.3.37).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CstrCase {
    /// B = 7, β = 0.5, Da = 0.110.
    Case1,
    /// B = 8, β = 0.3, Da = 0.072.
    Case2,
    /// B = 11, β = 1.5, Da = 0.135.
    Case3,
}

impl CstrCase {
    /// `(B, β, Da)` of the case.
    pub const fn params(self) -> (f64, f64, f64) {
        match self {
            CstrCase::Case1 => (7.0, 0.5, 0.110),
            CstrCase::Case2 => (8.0, 0.3, 0.072),
            CstrCase::Case3 => (11.0, 1.5, 0.135),
        }
    }
}

/// Continuous stirred-tank reactor, Example 6.3.3, dimensionless model (6.3.37):
///
/// ```text
/// x1' = −x1 + Da (1 − x1) exp(x2 / (1 + x2/γ))
/// x2' = −x2 + B Da (1 − x1) exp(x2 / (1 + x2/γ)) − β (x2 − x2c) + d(t) + β u
/// ```
///
/// x1: dimensionless conversion (C_Af − C_A)/C_Af ≤ 1; x2: dimensionless temperature,
/// `T = T_fd (1 + x2/γ)` (K). Control `u`: dimensionless coolant-temperature deviation, entering
/// as `β u` (book: "the control input is the coolant temperature"). Time is dimensionless
/// (t' = t F/V). `d(t)` is the inlet-temperature disturbance: 0 before `step_time`,
/// the scaled `step_kelvin` after (t ≥ step_time).
///
/// Control structure (documented reasoning): the measured/controlled output is x2 (T), and
/// `∂x2'/∂u = β ≠ 0`, so the system has **relative degree 1 in x2** — a first-order Brunovsky
/// system `x2' = f(x) + g u` with `f = −x2 + B Da(1−x1)e^{…} − β(x2 − x2c) + d`, `g = β`
/// (constant, positive, unknown to the NN controller). x1 is the internal dynamics; with x2 held
/// at 0 it is `x1' = −(1 + Da) x1 + Da`, exponentially stable (x1 → Da/(1+Da)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cstr {
    /// Heat of reaction parameter B.
    pub b: f64,
    /// Dimensionless heat-transfer coefficient β.
    pub beta: f64,
    /// Damköhler number Da.
    pub da: f64,
    /// Dimensionless activation energy γ (= 20 in the book).
    pub gamma: f64,
    /// Nominal coolant temperature in dimensionless form, x2c. **\[rec\]** 0 (coolant at the nominal
    /// inlet temperature).
    pub x2c: f64,
    /// Nominal inlet (feed) temperature T_fd in K (300 K in the book).
    pub t_fd: f64,
    /// Time (dimensionless) of the inlet-temperature step (40 in the book).
    pub step_time: f64,
    /// Size of the inlet-temperature step in K (+5 K in the book; 0 disables it).
    pub step_kelvin: f64,
    /// How the step enters the model.
    pub scaling: InletDisturbanceScaling,
}

impl Cstr {
    /// The book's configuration for a case: γ = 20, x2c = 0, T_fd = 300 K, +5 K step at t = 40,
    /// [`InletDisturbanceScaling::Dimensionless`].
    pub const fn book(case: CstrCase) -> Self {
        let (b, beta, da) = case.params();
        Self {
            b,
            beta,
            da,
            gamma: 20.0,
            x2c: 0.0,
            t_fd: 300.0,
            step_time: 40.0,
            step_kelvin: 5.0,
            scaling: InletDisturbanceScaling::Dimensionless,
        }
    }

    /// The dimensionless disturbance `d(t)` entering the x2 equation.
    #[inline]
    pub fn disturbance(&self, t: f64) -> f64 {
        if t < self.step_time {
            return 0.0;
        }
        match self.scaling {
            InletDisturbanceScaling::Dimensionless => self.gamma * self.step_kelvin / self.t_fd,
            InletDisturbanceScaling::Raw => self.step_kelvin,
        }
    }

    /// Reactor temperature in K: `T = T_fd (1 + x2/γ)`.
    #[inline]
    pub fn temperature(&self, x2: f64) -> f64 {
        self.t_fd * (1.0 + x2 / self.gamma)
    }

    /// Inverse of [`Cstr::temperature`]: `x2 = γ (T/T_fd − 1)`.
    #[inline]
    pub fn x2_from_temperature(&self, t_kelvin: f64) -> f64 {
        self.gamma * (t_kelvin / self.t_fd - 1.0)
    }

    /// Reaction term `Da (1 − x1) exp(x2 / (1 + x2/γ))`.
    #[inline]
    pub fn reaction(&self, x1: f64, x2: f64) -> f64 {
        self.da * (1.0 - x1) * (x2 / (1.0 + x2 / self.gamma)).exp()
    }
}

impl Cstr {
    /// The steady state `[x1, x2]` with the nominal coolant (u = 0) and the nominal inlet
    /// temperature (d = 0): the **lowest-temperature** equilibrium, the one a cold start (x = 0)
    /// settles at. On the CSTR's equilibria x1' = 0 gives `x1 = a/(1 + a)`,
    /// `a = Da e^{x2/(1+x2/γ)}`, so they are the roots of the scalar
    /// `F(x2) = (1+β) x2 − B x1(x2) − β x2c` (x2' = 0 with x1 eliminated, exactly). F < 0 just
    /// above x2 = −γ when x2c > −γ, and F > 0 beyond `(B + β x2c)/(1+β)`, so a scan upward
    /// finds the first sign change and bisection refines it to the last bit. Equilibria of
    /// case 1 / 2 / 3: T = 317.13 / 313.29 (lowest of three) / 329.67 K.
    pub fn steady_state(&self) -> Result<[f64; 2], NoSteadyState> {
        let x1_of = |x2: f64| {
            let a = self.da * (x2 / (1.0 + x2 / self.gamma)).exp();
            a / (1.0 + a)
        };
        let residual = |x2: f64| (1.0 + self.beta) * x2 - self.b * x1_of(x2) - self.beta * self.x2c;
        let fail = NoSteadyState {
            x2c: self.x2c,
            gamma: self.gamma,
        };
        // Just above the domain's edge x2 = −γ (T = 0 K); 1e-9 keeps (1+β)·1e-9 < 1 for every
        // β scenario validation allows, so F(lo) < 0 whenever x2c > −γ.
        let lo = -self.gamma * (1.0 - 1e-9);
        let hi = lo.max((self.b + self.beta * self.x2c) / (1.0 + self.beta)) + 1.0;
        // Both ends must have the sign the bracket needs; NaN (from a NaN parameter) has none.
        let bracketed = residual(lo).partial_cmp(&0.0) == Some(core::cmp::Ordering::Less)
            && residual(hi).partial_cmp(&0.0) == Some(core::cmp::Ordering::Greater);
        if !bracketed {
            return Err(fail);
        }
        let cell = (hi - lo) / STEADY_STATE_SCAN_CELLS as f64;
        let mut bracket = None;
        for i in 0..STEADY_STATE_SCAN_CELLS {
            let (a, b) = (lo + i as f64 * cell, lo + (i + 1) as f64 * cell);
            if residual(a) < 0.0 && residual(b) >= 0.0 {
                bracket = Some((a, b));
                break;
            }
        }
        let (mut a, mut b) = bracket.ok_or(fail)?;
        loop {
            let mid = 0.5 * (a + b);
            if mid <= a || mid >= b {
                break;
            }
            if residual(mid) < 0.0 {
                a = mid;
            } else {
                b = mid;
            }
        }
        Ok([x1_of(b), b])
    }

    /// The initial `[x1, x2]` of a validated `[plant]` table: `x0`, or the steady state.
    pub fn initial_state(c: &CstrConfig) -> Result<[f64; 2], NoSteadyState> {
        match c.start {
            CstrStart::X0 => Ok(c.x0),
            CstrStart::SteadyState => Cstr::from_config(c).steady_state(),
        }
    }
}

impl Dynamics<2> for Cstr {
    #[inline]
    fn derivative(&self, t: f64, x: &SVector<f64, 2>, u: f64) -> SVector<f64, 2> {
        let k = self.reaction(x[0], x[1]);
        Vector2::new(
            -x[0] + k,
            -x[1] + self.b * k - self.beta * (x[1] - self.x2c)
                + self.disturbance(t)
                + self.beta * u,
        )
    }

    /// Output: the dimensionless temperature x2.
    #[inline]
    fn output(&self, x: &SVector<f64, 2>) -> f64 {
        x[1]
    }
}

impl Cstr {
    /// The plant model of a validated scenario's `[plant]` table.
    pub fn from_config(c: &CstrConfig) -> Self {
        Self {
            b: c.b,
            beta: c.beta,
            da: c.da,
            gamma: c.gamma,
            x2c: c.x2c,
            t_fd: c.t_fd,
            step_time: c.step_time,
            step_kelvin: c.step_kelvin,
            scaling: c.disturbance_scaling,
        }
    }
}

/// The CSTR as a [`Plant`]: integrates `[x1, x2]` by RK4 and exposes the state vector
/// `[T_K, x1, x2]` with `T_K = T_fd (1 + x2/γ)` — the tracked output, in kelvin, first
/// (see `shared_types::config::CSTR_LAYOUT`).
#[derive(Debug, Clone, PartialEq)]
pub struct CstrPlant {
    /// The model.
    pub model: Cstr,
    /// RK4 sub-steps per control period (≥ 1).
    pub substeps: u32,
    x: SVector<f64, 2>,
    exposed: [f64; 3],
}

impl CstrPlant {
    /// The reactor in the dimensionless state `x0 = [x1, x2]`.
    pub fn new(model: Cstr, x0: [f64; 2], substeps: u32) -> Self {
        let mut p = Self {
            model,
            substeps: substeps.max(1),
            x: SVector::from(x0),
            exposed: [0.0; 3],
        };
        p.expose();
        p
    }

    fn expose(&mut self) {
        self.exposed = [self.model.temperature(self.x[1]), self.x[0], self.x[1]];
    }

    /// The dimensionless model state [x1, x2].
    pub fn x(&self) -> &SVector<f64, 2> {
        &self.x
    }
}

impl Plant for CstrPlant {
    fn kind(&self) -> &'static str {
        "cstr"
    }
    fn state_names(&self) -> &'static [&'static str] {
        CSTR_LAYOUT.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        CSTR_LAYOUT.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        CSTR_LAYOUT.output_names
    }
    fn state(&self) -> &[f64] {
        &self.exposed
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.exposed[0];
    }
    #[inline]
    fn step(&mut self, t: f64, h: f64, u: &[f64]) {
        self.x = rk4_interval(&self.model, t, h, &self.x, u[0], self.substeps);
        self.expose();
    }
    /// The integrated model state [x1, x2] (the exposed `[T_K, x1, x2]` follows from it).
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(self.kind(), self.x.as_slice())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let x: [f64; 2] = saved_state::restore_state_vector(self.kind(), s)?;
        self.x = SVector::from(x);
        self.expose();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_states_are_equilibria_of_the_full_model_and_the_lowest_one() {
        // (case, T of the lowest equilibrium in K, computed independently by a scan at 1e-3)
        for (case, t_expected) in [
            (CstrCase::Case1, 317.13),
            (CstrCase::Case2, 313.29),
            (CstrCase::Case3, 329.67),
        ] {
            let model = Cstr {
                step_kelvin: 0.0,
                ..Cstr::book(case)
            };
            let x = model.steady_state().unwrap();
            let d = model.derivative(0.0, &SVector::from(x), 0.0);
            assert!(d.norm() < 1e-12, "{case:?}: derivative {d:?} at {x:?}");
            let t = model.temperature(x[1]);
            assert!((t - t_expected).abs() < 0.01, "{case:?}: T = {t}");
            // No equilibrium below it: the x2' residual stays negative from the cold start up.
            let (b, beta, da) = case.params();
            for i in 0..1000 {
                let x2 = x[1] * i as f64 / 1000.0;
                let k = da * (x2 / (1.0 + x2 / 20.0)).exp();
                let x1 = k / (1.0 + k);
                assert!(
                    (1.0 + beta) * x2 - b * x1 < 0.0,
                    "{case:?}: lower root near {x2}"
                );
            }
        }
    }

    #[test]
    fn initial_state_follows_start() {
        let mut c = CstrConfig {
            b: 7.0,
            beta: 0.5,
            da: 0.11,
            gamma: 20.0,
            x2c: 0.0,
            t_fd: 300.0,
            step_time: 40.0,
            step_kelvin: 5.0,
            disturbance_scaling: InletDisturbanceScaling::Dimensionless,
            x0: [0.2, 0.1],
            start: CstrStart::X0,
        };
        assert_eq!(Cstr::initial_state(&c).unwrap(), [0.2, 0.1]);
        c.start = CstrStart::SteadyState;
        let x = Cstr::initial_state(&c).unwrap();
        assert!((Cstr::from_config(&c).temperature(x[1]) - 317.13).abs() < 0.01);
        // A coolant far below 0 K: no equilibrium above x2 = −γ to bracket.
        c.x2c = -1e5;
        assert!(Cstr::initial_state(&c).is_err());
    }
}
