//! Continuous stirred-tank reactor, Example 6.3.3, dimensionless model (6.3.37).

use super::{rk4_interval, Dynamics};
use crate::plant::Plant;
use nalgebra::{SVector, Vector2};
pub use shared_types::config::InletDisturbanceScaling;
use shared_types::config::{CstrConfig, CSTR_LAYOUT};
use shared_types::saved_state::{self, SavedState, StateError};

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
