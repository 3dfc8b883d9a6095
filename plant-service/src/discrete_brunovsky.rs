//! The discrete-time Brunovsky plant of §7.1.3 (chapters 7–9), n = 2, m = 1:
//!
//! ```text
//! x1(k+1) = x2(k)
//! x2(k+1) = f(x(k)) + g(x(k)) u(k) + d(k)
//! ```
//!
//! with the Narendra–Parthasarathy f(x) = x1 x2 (x2 + 2.5) / (1 + x1² + x2²) **[rec]** of the
//! sheet, g(x) = g_bias + g_amplitude · sin x1 (ch. 7: g = 1; ch. 8: 1.5 + 0.5 sin x1) and the
//! bounded disturbance d(k) = a sin(2π t_k / T_d). It is a difference equation, not a sampled
//! ODE: [`Plant::step`] applies the map **exactly once** whatever h is (h is the sample time,
//! t_k = k·h as for every plant; `run.substeps` is ignored). The transports see the state as
//! `[y, x1, x2]` with the tracked output y = x2 first ([`DISCRETE_BRUNOVSKY_LAYOUT`]).

use crate::plant::Plant;
use shared_types::config::{
    DiscreteBrunovskyConfig, DiscreteNonlinearity, DISCRETE_BRUNOVSKY_LAYOUT,
};
use shared_types::saved_state::{self, SavedState, StateError};

/// The map x(k) ↦ x(k+1) and its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteBrunovsky {
    pub nonlinearity: DiscreteNonlinearity,
    pub g_bias: f64,
    pub g_amplitude: f64,
    pub disturbance_amplitude: f64,
    pub disturbance_period: f64,
}

impl DiscreteBrunovsky {
    /// The model of a validated `[plant]` table.
    pub fn from_config(c: &DiscreteBrunovskyConfig) -> Self {
        Self {
            nonlinearity: c.nonlinearity,
            g_bias: c.g_bias,
            g_amplitude: c.g_amplitude,
            disturbance_amplitude: c.disturbance.amplitude,
            disturbance_period: c.disturbance.period,
        }
    }

    /// f(x).
    #[inline]
    pub fn f(&self, x: &[f64; 2]) -> f64 {
        match self.nonlinearity {
            DiscreteNonlinearity::NarendraParthasarathy => {
                let [x1, x2] = *x;
                x1 * x2 * (x2 + 2.5) / (1.0 + x1 * x1 + x2 * x2)
            }
        }
    }

    /// g(x) (≥ g_bias − |g_amplitude| > 0 by validation).
    #[inline]
    pub fn g(&self, x: &[f64; 2]) -> f64 {
        self.g_bias + self.g_amplitude * x[0].sin()
    }

    /// d(k) at t_k.
    #[inline]
    pub fn disturbance(&self, t: f64) -> f64 {
        if self.disturbance_amplitude == 0.0 {
            0.0
        } else {
            self.disturbance_amplitude * (std::f64::consts::TAU * t / self.disturbance_period).sin()
        }
    }

    /// x(k+1) from x(k), u(k) at t_k.
    #[inline]
    pub fn next(&self, t: f64, x: &[f64; 2], u: f64) -> [f64; 2] {
        [x[1], self.f(x) + self.g(x) * u + self.disturbance(t)]
    }
}

/// [`DiscreteBrunovsky`] as a [`Plant`].
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteBrunovskyPlant {
    pub model: DiscreteBrunovsky,
    /// `[y, x1, x2]`, y = x2.
    exposed: [f64; 3],
}

impl DiscreteBrunovskyPlant {
    pub const KIND: &'static str = "discrete_brunovsky";

    /// The plant of a validated `[plant]` table in its initial state.
    pub fn from_config(c: &DiscreteBrunovskyConfig) -> Self {
        let mut p = Self {
            model: DiscreteBrunovsky::from_config(c),
            exposed: [0.0; 3],
        };
        p.set_x(c.x0);
        p
    }

    /// The state [x1, x2].
    pub fn x(&self) -> [f64; 2] {
        [self.exposed[1], self.exposed[2]]
    }

    fn set_x(&mut self, x: [f64; 2]) {
        self.exposed = [x[1], x[0], x[1]];
    }
}

impl Plant for DiscreteBrunovskyPlant {
    fn kind(&self) -> &'static str {
        Self::KIND
    }
    fn state_names(&self) -> &'static [&'static str] {
        DISCRETE_BRUNOVSKY_LAYOUT.state_names
    }
    fn input_names(&self) -> &'static [&'static str] {
        DISCRETE_BRUNOVSKY_LAYOUT.input_names
    }
    fn output_names(&self) -> &'static [&'static str] {
        DISCRETE_BRUNOVSKY_LAYOUT.output_names
    }
    fn state(&self) -> &[f64] {
        &self.exposed
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.exposed[0];
    }
    /// One application of the map: x(k+1) = F(x(k), u(k)); `h` is not used (the plant is
    /// defined per sample, not per second).
    #[inline]
    fn step(&mut self, t: f64, _h: f64, u: &[f64]) {
        let next = self.model.next(t, &self.x(), u[0]);
        self.set_x(next);
    }
    fn save_state(&self) -> SavedState {
        saved_state::save_state_vector(Self::KIND, &self.x())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let x: [f64; 2] = saved_state::restore_state_vector(Self::KIND, s)?;
        self.set_x(x);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::config::DiscreteDisturbanceConfig;

    fn config(g_amplitude: f64, d: f64) -> DiscreteBrunovskyConfig {
        DiscreteBrunovskyConfig {
            nonlinearity: DiscreteNonlinearity::NarendraParthasarathy,
            g_bias: if g_amplitude == 0.0 { 1.0 } else { 1.5 },
            g_amplitude,
            disturbance: DiscreteDisturbanceConfig {
                amplitude: d,
                period: 13.0,
            },
            x0: [0.5, -0.5],
        }
    }

    /// One `step` is one application of the map, whatever h: the hand computation of
    /// x(1) from x(0) = (0.5, −0.5), u = 0.3 at k = 0 (d(0) = 0), for h = 1 and h = 0.01.
    #[test]
    fn one_step_is_one_application_of_the_map() {
        for h in [1.0, 0.01] {
            let mut p = DiscreteBrunovskyPlant::from_config(&config(0.0, 0.05));
            assert_eq!(p.state(), &[-0.5, 0.5, -0.5]);
            p.step(0.0, h, &[0.3]);
            // f = 0.5·(−0.5)·2.0 / 1.5 = −1/3
            let x2 = -1.0 / 3.0 + 0.3;
            assert_eq!(p.x()[0], -0.5);
            assert!((p.x()[1] - x2).abs() < 1e-15, "h = {h}");
            assert_eq!(p.state()[0], p.x()[1], "y = x2");
        }
    }

    /// The chapter 8 gain g = 1.5 + 0.5 sin x1 and d(k) = 0.05 sin(2πk/13) at k = 3 (h = 1).
    #[test]
    fn chapter_8_gain_and_disturbance_enter_as_written() {
        let m = DiscreteBrunovsky::from_config(&config(0.5, 0.05));
        let x = [0.7, 0.2];
        let u = -0.4;
        let expected = m.f(&x)
            + (1.5 + 0.5 * 0.7f64.sin()) * u
            + 0.05 * (std::f64::consts::TAU * 3.0 / 13.0).sin();
        assert!((m.next(3.0, &x, u)[1] - expected).abs() < 1e-15);
        assert_eq!(m.next(3.0, &x, u)[0], 0.2);
    }

    #[test]
    fn state_round_trips_and_refuses_other_kinds() {
        let mut p = DiscreteBrunovskyPlant::from_config(&config(0.0, 0.0));
        p.step(0.0, 1.0, &[1.0]);
        let s = p.save_state();
        let mut q = DiscreteBrunovskyPlant::from_config(&config(0.0, 0.0));
        q.restore_state(&s).unwrap();
        assert_eq!(p.state(), q.state());
        let other = saved_state::save_state_vector("van_der_pol", &[0.0, 0.0]);
        assert!(q.restore_state(&other).is_err());
    }
}
