//! The `[reference]` table: the desired trajectory.

use super::validate::Validator;
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// The desired trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceConfig {
    /// Per channel `offset + amplitude · sin(omega · t + phase)`; omega in rad/s.
    Sinusoid {
        amplitude: Vec<f64>,
        omega: Vec<f64>,
        phase: Option<Vec<f64>>,
        offset: Option<Vec<f64>>,
    },
    /// Constant set point.
    Constant { value: Vec<f64> },
    /// Rest-to-rest quintic per channel: `start` until `start_time`, then
    /// `start + (end − start)·(10s³ − 15s⁴ + 6s⁵)` with `s = (t − start_time)/duration`, `end`
    /// after `start_time + duration` (zero velocity and acceleration at both ends; §5.3's smooth
    /// slew **[rec]**). This is the minimum-jerk point-to-point move (the quintic that
    /// minimises ∫ (d³q/dt³)² over the move from rest to rest; q̈_d is continuous and zero at both
    /// ends), so `kind = "minimum_jerk"` reads the same table.
    #[serde(alias = "minimum_jerk")]
    Quintic {
        start: Vec<f64>,
        end: Vec<f64>,
        /// Length of the move (s), > 0.
        duration: f64,
        /// When the move starts (s), default 0.
        #[serde(default)]
        start_time: f64,
    },
    /// One channel, a sum of sines: `Σ_i amplitude[i] · sin(2π t / period[i] + phase[i])`
    /// (at most [`crate::reference::MAX_CHANNELS`] terms), periods in units of t — samples
    /// with `run.period = 1`: the chapter 7–8 reference y_d(k) = sin(2πk/100) + 0.5 sin(2πk/37).
    SumOfSines {
        amplitude: Vec<f64>,
        period: Vec<f64>,
        phase: Option<Vec<f64>>,
    },
    /// Ex 5.1.1's hybrid force/position reference, two channels: the position
    /// `start + amplitude (1 − cos omega t)` for t < `switch_time`, then `hold`; and the
    /// constant desired force `force` (in the plant's force unit).
    SweepAndForce(SweepAndForceConfig),
}

/// Unit of the angles of a [`ReferenceConfig::SweepAndForce`] (converted to rad when built).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleUnit {
    #[default]
    Radian,
    /// The book prints Ex 5.1.1's trajectory in degrees.
    Degree,
}

/// See [`ReferenceConfig::SweepAndForce`]; `omega` in rad/s, `switch_time` in s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepAndForceConfig {
    #[serde(default)]
    pub angle_unit: AngleUnit,
    pub start: f64,
    pub amplitude: f64,
    pub omega: f64,
    pub switch_time: f64,
    pub hold: f64,
    pub force: f64,
}

impl SweepAndForceConfig {
    /// rad per unit of `angle_unit`.
    pub fn angle_scale(&self) -> f64 {
        match self.angle_unit {
            AngleUnit::Radian => 1.0,
            AngleUnit::Degree => std::f64::consts::PI / 180.0,
        }
    }
}

impl ReferenceConfig {
    /// The lowest value channel `i` takes (offset − |amplitude| for a sinusoid).
    pub fn lowest(&self, i: usize) -> f64 {
        match self {
            ReferenceConfig::Sinusoid {
                amplitude, offset, ..
            } => {
                let o = offset
                    .as_ref()
                    .and_then(|o| o.get(i))
                    .copied()
                    .unwrap_or(0.0);
                o - amplitude.get(i).copied().unwrap_or(0.0).abs()
            }
            ReferenceConfig::Constant { value } => value.get(i).copied().unwrap_or(0.0),
            // The quintic stays between its end points.
            ReferenceConfig::Quintic { start, end, .. } => {
                let a = start.get(i).copied().unwrap_or(0.0);
                a.min(end.get(i).copied().unwrap_or(0.0))
            }
            ReferenceConfig::SumOfSines { amplitude, .. } => {
                -amplitude.iter().map(|a| a.abs()).sum::<f64>()
            }
            ReferenceConfig::SweepAndForce(c) => match i {
                0 => c.angle_scale() * c.hold.min(c.start.min(c.start + 2.0 * c.amplitude)),
                _ => c.force,
            },
        }
    }

    /// The key that sets the reference's level: `reference.value` or `reference.offset`.
    pub fn level_key(&self) -> &'static str {
        match self {
            ReferenceConfig::Sinusoid { .. } => "reference.offset",
            ReferenceConfig::Constant { .. } => "reference.value",
            ReferenceConfig::Quintic { .. } => "reference.start",
            ReferenceConfig::SumOfSines { .. } => "reference.amplitude",
            ReferenceConfig::SweepAndForce(_) => "reference.start",
        }
    }

    /// Checks every value range against the plant's `channels` outputs.
    pub(crate) fn validate(&self, v: &Validator<'_>, channels: usize) -> Result<(), ConfigError> {
        match self {
            ReferenceConfig::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                v.channels("reference.amplitude", amplitude, channels)?;
                v.channels("reference.omega", omega, channels)?;
                for (i, w) in omega.iter().enumerate() {
                    v.nonneg(&format!("reference.omega[{i}]"), *w)?;
                }
                if let Some(p) = phase {
                    v.channels("reference.phase", p, channels)?;
                }
                if let Some(o) = offset {
                    v.channels("reference.offset", o, channels)?;
                }
                Ok(())
            }
            ReferenceConfig::Constant { value } => v.channels("reference.value", value, channels),
            ReferenceConfig::Quintic {
                start,
                end,
                duration,
                start_time,
            } => {
                v.channels("reference.start", start, channels)?;
                v.channels("reference.end", end, channels)?;
                v.positive("reference.duration", *duration)?;
                v.nonneg("reference.start_time", *start_time)
            }
            ReferenceConfig::SumOfSines {
                amplitude,
                period,
                phase,
            } => {
                if channels != 1 {
                    return Err(v.err(
                        "reference.kind",
                        "\"sum_of_sines\"",
                        &format!("has one channel; this plant has {channels} outputs"),
                    ));
                }
                let terms = amplitude.len();
                if terms == 0 || terms > crate::reference::MAX_CHANNELS {
                    return Err(v.err(
                        "reference.amplitude",
                        format!("{amplitude:?}"),
                        &format!("must have 1..={} terms", crate::reference::MAX_CHANNELS),
                    ));
                }
                v.finite_arr("reference.amplitude", amplitude)?;
                v.channels_named("reference.period", period, terms, "term")?;
                for (i, p) in period.iter().enumerate() {
                    v.positive(&format!("reference.period[{i}]"), *p)?;
                }
                if let Some(p) = phase {
                    v.channels_named("reference.phase", p, terms, "term")?;
                    v.finite_arr("reference.phase", p)?;
                }
                Ok(())
            }
            ReferenceConfig::SweepAndForce(c) => {
                if channels != 2 {
                    return Err(v.err(
                        "reference.kind",
                        "\"sweep_and_force\"",
                        &format!(
                            "has 2 channels (position, force); the plant has {channels} outputs"
                        ),
                    ));
                }
                v.finite("reference.start", c.start)?;
                v.finite("reference.amplitude", c.amplitude)?;
                v.nonneg("reference.omega", c.omega)?;
                v.nonneg("reference.switch_time", c.switch_time)?;
                v.finite("reference.hold", c.hold)?;
                v.finite("reference.force", c.force)
            }
        }
    }
}
