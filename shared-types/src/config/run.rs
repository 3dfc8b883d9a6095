//! The `[run]` table: period, duration, sub-steps, timing mode.

use serde::{Deserialize, Serialize};

/// How the loop is run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Control period h (s), > 0.
    pub period: f64,
    /// Duration T (s), > 0. The run has N = round(T/h) steps and N + 1 samples.
    pub duration: f64,
    /// RK4 sub-steps of the plant per control period, ≥ 1.
    #[serde(default = "one")]
    pub substeps: u32,
    /// Timing mode of the two-process transports.
    #[serde(default)]
    pub mode: TimingMode,
}

fn one() -> u32 {
    1
}

/// Timing mode of the co-simulation over a transport (see docs/semantics.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingMode {
    /// The plant waits for the command answering each state: as fast as possible, exact.
    #[default]
    Lockstep,
    /// The plant runs on the wall clock with absolute deadlines.
    Realtime,
}

impl RunConfig {
    /// Number of control steps N = round(T / h).
    pub fn steps(&self) -> u64 {
        (self.duration / self.period).round() as u64
    }

    /// Sample time t_k = k·h (computed, never accumulated).
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.period
    }
}
