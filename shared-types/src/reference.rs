//! Desired trajectories. The controller owns the reference: it evaluates q_d(t_k), q̇_d(t_k),
//! q̈_d(t_k) (and higher derivatives for the Brunovsky systems) at each sample time.

use crate::config::ReferenceConfig;

/// Most derivatives a reference provides (y_d … y_d^(4)).
pub const MAX_DERIVATIVE: usize = 4;
/// Most reference channels.
pub const MAX_CHANNELS: usize = 4;

/// One sinusoidal channel: `offset + amplitude · sin(omega · t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineChannel {
    pub amplitude: f64,
    pub omega: f64,
    pub phase: f64,
    pub offset: f64,
}

impl SineChannel {
    /// The `order`-th time derivative at `t` (order ≤ [`MAX_DERIVATIVE`]).
    #[inline]
    pub fn derivative(&self, order: usize, t: f64) -> f64 {
        let arg = self.omega * t + self.phase;
        let (s, c) = arg.sin_cos();
        let w = self.omega;
        let a = self.amplitude;
        match order {
            0 => self.offset + a * s,
            1 => a * w * c,
            2 => -a * w * w * s,
            3 => -a * w * w * w * c,
            _ => a * w * w * w * w * s,
        }
    }
}

/// A reference trajectory with up to [`MAX_CHANNELS`] channels.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// Independent sinusoids per channel.
    Sinusoid {
        channels: [SineChannel; MAX_CHANNELS],
        len: usize,
    },
    /// Constant set point per channel (all derivatives zero).
    Constant {
        value: [f64; MAX_CHANNELS],
        len: usize,
    },
}

impl Reference {
    /// Builds the reference of a validated scenario.
    pub fn from_config(cfg: &ReferenceConfig) -> Self {
        match cfg {
            ReferenceConfig::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let len = amplitude.len();
                let mut channels = [SineChannel {
                    amplitude: 0.0,
                    omega: 0.0,
                    phase: 0.0,
                    offset: 0.0,
                }; MAX_CHANNELS];
                for (i, ch) in channels.iter_mut().enumerate().take(len) {
                    *ch = SineChannel {
                        amplitude: amplitude[i],
                        omega: omega[i],
                        phase: phase.as_ref().map_or(0.0, |p| p[i]),
                        offset: offset.as_ref().map_or(0.0, |o| o[i]),
                    };
                }
                Reference::Sinusoid { channels, len }
            }
            ReferenceConfig::Constant { value } => {
                let mut v = [0.0; MAX_CHANNELS];
                v[..value.len()].copy_from_slice(value);
                Reference::Constant {
                    value: v,
                    len: value.len(),
                }
            }
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        match self {
            Reference::Sinusoid { len, .. } | Reference::Constant { len, .. } => *len,
        }
    }

    /// True if the reference has no channel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `order`-th derivative of channel `channel` at time `t`.
    #[inline]
    pub fn value(&self, channel: usize, order: usize, t: f64) -> f64 {
        match self {
            Reference::Sinusoid { channels, .. } => channels[channel].derivative(order, t),
            Reference::Constant { value, .. } => {
                if order == 0 {
                    value[channel]
                } else {
                    0.0
                }
            }
        }
    }

    /// Position, velocity and acceleration of two joint channels at `t`.
    #[inline]
    pub fn joint2(&self, t: f64) -> (crate::Vec2, crate::Vec2, crate::Vec2) {
        use crate::Vec2;
        (
            Vec2::new(self.value(0, 0, t), self.value(1, 0, t)),
            Vec2::new(self.value(0, 1, t), self.value(1, 1, t)),
            Vec2::new(self.value(0, 2, t), self.value(1, 2, t)),
        )
    }
}
