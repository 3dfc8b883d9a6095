//! Desired trajectories. The controller owns the reference: it evaluates q_d(t_k), q̇_d(t_k),
//! q̈_d(t_k) (and higher derivatives for the Brunovsky systems) at each sample time.

use crate::config::ReferenceConfig;

/// Most derivatives a reference provides (y_d … y_d^(4)).
pub const MAX_DERIVATIVE: usize = 4;
/// Most reference channels: one per joint of the largest arm.
pub const MAX_CHANNELS: usize = crate::sample::MAX_JOINTS;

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

    /// Derivatives 0..K at `t` from one `sin_cos` (the per-step path: the same numbers as K
    /// calls of [`SineChannel::derivative`], bit for bit, for a third of the cost at K = 3).
    #[inline]
    pub fn derivatives<const K: usize>(&self, t: f64) -> [f64; K] {
        let arg = self.omega * t + self.phase;
        let (s, c) = arg.sin_cos();
        let w = self.omega;
        let a = self.amplitude;
        let mut out = [0.0; K];
        for (order, v) in out.iter_mut().enumerate() {
            *v = match order {
                0 => self.offset + a * s,
                1 => a * w * c,
                2 => -a * w * w * s,
                3 => -a * w * w * w * c,
                _ => a * w * w * w * w * s,
            };
        }
        out
    }
}

/// The rest-to-rest quintic `p(s) = 10s³ − 15s⁴ + 6s⁵` on s ∈ [0, 1] and its derivatives
/// d^n p/ds^n (order ≤ [`MAX_DERIVATIVE`]): p(0) = 0, p(1) = 1, p' = p'' = 0 at both ends.
#[inline]
fn quintic_shape(order: usize, s: f64) -> f64 {
    match order {
        0 => s * s * s * (10.0 + s * (-15.0 + 6.0 * s)),
        1 => 30.0 * s * s * (1.0 + s * (-2.0 + s)),
        2 => 60.0 * s * (1.0 + s * (-3.0 + 2.0 * s)),
        3 => 60.0 + s * (-360.0 + 360.0 * s),
        _ => -360.0 + 720.0 * s,
    }
}

/// One quintic channel: `start` before `t0`, `end` after `t0 + duration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuinticChannel {
    pub start: f64,
    pub end: f64,
    pub t0: f64,
    pub duration: f64,
}

impl QuinticChannel {
    /// The `order`-th time derivative at `t`: (end − start)·p⁽ⁿ⁾(s)/durationⁿ inside the move,
    /// the held end point (derivatives 0) outside it.
    #[inline]
    pub fn derivative(&self, order: usize, t: f64) -> f64 {
        let s = (t - self.t0) / self.duration;
        if s <= 0.0 || s >= 1.0 {
            return match order {
                0 if s <= 0.0 => self.start,
                0 => self.end,
                _ => 0.0,
            };
        }
        let scale = (0..order).fold(self.end - self.start, |acc, _| acc / self.duration);
        let shape = quintic_shape(order, s);
        if order == 0 {
            self.start + scale * shape
        } else {
            scale * shape
        }
    }
}
/// Ex 5.1.1's position channel (rad): `start + amplitude (1 − cos omega t)` for
/// t < `switch_time`, `hold` after (the book's −90° + 52.5°(1 − cos 1.26t), then 15°).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepThenHold {
    pub start: f64,
    pub amplitude: f64,
    pub omega: f64,
    pub switch_time: f64,
    pub hold: f64,
}

impl SweepThenHold {
    /// Derivatives 0..K at `t` (one `sin_cos`); every order from [`Self::derivative`]'s formula.
    #[inline]
    pub fn derivatives<const K: usize>(&self, t: f64) -> [f64; K] {
        let mut out = [0.0; K];
        if t >= self.switch_time {
            if let Some(v) = out.first_mut() {
                *v = self.hold;
            }
            return out;
        }
        let (s, c) = (self.omega * t).sin_cos();
        for (order, v) in out.iter_mut().enumerate() {
            *v = self.sweep(order, s, c);
        }
        out
    }

    /// The `order`-th derivative at `t`.
    #[inline]
    pub fn derivative(&self, order: usize, t: f64) -> f64 {
        if t >= self.switch_time {
            return if order == 0 { self.hold } else { 0.0 };
        }
        let (s, c) = (self.omega * t).sin_cos();
        self.sweep(order, s, c)
    }

    #[inline]
    fn sweep(&self, order: usize, s: f64, c: f64) -> f64 {
        let (a, w) = (self.amplitude, self.omega);
        match order {
            0 => self.start + a * (1.0 - c),
            1 => a * w * s,
            2 => a * w * w * c,
            3 => -a * w * w * w * s,
            _ => -a * w * w * w * w * c,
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
    /// Rest-to-rest quintic per channel.
    Quintic {
        channels: [QuinticChannel; MAX_CHANNELS],
        len: usize,
    },
    /// One channel, the sum of `terms` sines (omega = 2π / period).
    SumOfSines {
        terms: [SineChannel; MAX_CHANNELS],
        len: usize,
    },
    /// Ex 5.1.1: channel 0 the position sweep, channel 1 the constant desired force.
    SweepAndForce { position: SweepThenHold, force: f64 },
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
            ReferenceConfig::SumOfSines {
                amplitude,
                period,
                phase,
            } => {
                let mut terms = [SineChannel {
                    amplitude: 0.0,
                    omega: 0.0,
                    phase: 0.0,
                    offset: 0.0,
                }; MAX_CHANNELS];
                let len = amplitude.len().min(MAX_CHANNELS);
                for (i, term) in terms.iter_mut().enumerate().take(len) {
                    *term = SineChannel {
                        amplitude: amplitude[i],
                        omega: std::f64::consts::TAU / period[i],
                        phase: phase.as_ref().map_or(0.0, |p| p[i]),
                        offset: 0.0,
                    };
                }
                Reference::SumOfSines { terms, len }
            }
            ReferenceConfig::Constant { value } => {
                let mut v = [0.0; MAX_CHANNELS];
                v[..value.len()].copy_from_slice(value);
                Reference::Constant {
                    value: v,
                    len: value.len(),
                }
            }
            ReferenceConfig::Quintic {
                start,
                end,
                duration,
                start_time,
            } => {
                let mut channels = [QuinticChannel {
                    start: 0.0,
                    end: 0.0,
                    t0: *start_time,
                    duration: *duration,
                }; MAX_CHANNELS];
                for (i, ch) in channels.iter_mut().enumerate().take(start.len()) {
                    ch.start = start[i];
                    ch.end = end.get(i).copied().unwrap_or(start[i]);
                }
                Reference::Quintic {
                    channels,
                    len: start.len(),
                }
            }
            ReferenceConfig::SweepAndForce(c) => {
                let deg = c.angle_scale();
                Reference::SweepAndForce {
                    position: SweepThenHold {
                        start: c.start * deg,
                        amplitude: c.amplitude * deg,
                        omega: c.omega,
                        switch_time: c.switch_time,
                        hold: c.hold * deg,
                    },
                    force: c.force,
                }
            }
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        match self {
            Reference::Sinusoid { len, .. }
            | Reference::Constant { len, .. }
            | Reference::Quintic { len, .. } => *len,
            Reference::SumOfSines { .. } => 1,
            Reference::SweepAndForce { .. } => 2,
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
            Reference::SumOfSines { terms, len } => terms[..*len]
                .iter()
                .map(|term| term.derivative(order, t))
                .sum(),
            Reference::Constant { value, .. } => {
                if order == 0 {
                    value[channel]
                } else {
                    0.0
                }
            }
            Reference::Quintic { channels, .. } => channels[channel].derivative(order, t),
            Reference::SweepAndForce { position, force } => match (channel, order) {
                (0, _) => position.derivative(order, t),
                (_, 0) => *force,
                _ => 0.0,
            },
        }
    }

    /// Derivatives 0..K of channel `channel` at `t` (one `sin_cos` for a sinusoid).
    #[inline]
    pub fn derivatives<const K: usize>(&self, channel: usize, t: f64) -> [f64; K] {
        match self {
            Reference::Sinusoid { channels, .. } => channels[channel].derivatives(t),
            Reference::SumOfSines { terms, len } => {
                let mut out = [0.0; K];
                for term in &terms[..*len] {
                    for (o, d) in out.iter_mut().zip(term.derivatives::<K>(t)) {
                        *o += d;
                    }
                }
                out
            }
            Reference::Constant { value, .. } => {
                let mut out = [0.0; K];
                if let Some(v) = out.first_mut() {
                    *v = value[channel];
                }
                out
            }
            Reference::Quintic { channels, .. } => {
                let mut out = [0.0; K];
                for (order, v) in out.iter_mut().enumerate() {
                    *v = channels[channel].derivative(order, t);
                }
                out
            }
            Reference::SweepAndForce { position, force } => {
                if channel == 0 {
                    return position.derivatives(t);
                }
                let mut out = [0.0; K];
                if let Some(v) = out.first_mut() {
                    *v = *force;
                }
                out
            }
        }
    }

    /// Position, velocity and acceleration of two joint channels at `t`.
    #[inline]
    pub fn joint2(&self, t: f64) -> (crate::Vec2, crate::Vec2, crate::Vec2) {
        use crate::Vec2;
        let ([p0, v0, a0], [p1, v1, a1]) = match self {
            // the per-step case, one match for both channels (the same numbers as below)
            Reference::Sinusoid { channels, .. } => {
                (channels[0].derivatives(t), channels[1].derivatives(t))
            }
            _ => (self.derivatives::<3>(0, t), self.derivatives::<3>(1, t)),
        };
        (Vec2::new(p0, p1), Vec2::new(v0, v1), Vec2::new(a0, a1))
    }

    /// Position, velocity and acceleration of the first `qd.len()` channels at `t` (an n-joint
    /// arm's q_d, q̇_d, q̈_d; each channel the numbers of [`Reference::derivatives`]).
    #[inline]
    pub fn joints(&self, t: f64, qd: &mut [f64], dqd: &mut [f64], ddqd: &mut [f64]) {
        for (i, ((p, v), a)) in qd.iter_mut().zip(dqd).zip(ddqd).enumerate() {
            [*p, *v, *a] = match self {
                Reference::Sinusoid { channels, .. } => channels[i].derivatives(t),
                _ => self.derivatives::<3>(i, t),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Ex 5.1.1 kind of reference: a cosine sweep, then a hold, and a force set-point.
    fn sweep_and_force() -> Reference {
        Reference::SweepAndForce {
            position: SweepThenHold {
                start: -1.5,
                amplitude: 0.9,
                omega: 1.26,
                switch_time: 2.5,
                hold: 0.26,
            },
            force: 10.0,
        }
    }

    /// `joint2`'s sinusoid case (both channels in one match) is the per-channel path, bit for
    /// bit, and so is every other kind's.
    #[test]
    fn joint2_equals_the_per_channel_derivatives_bit_for_bit() {
        let ch = |amplitude, omega, phase, offset| SineChannel {
            amplitude,
            omega,
            phase,
            offset,
        };
        let mut channels = [ch(1.0, 1.0, 0.0, 0.0); MAX_CHANNELS];
        channels[1] = ch(0.7, 2.3, std::f64::consts::FRAC_PI_2, -0.1);
        let refs = [Reference::Sinusoid { channels, len: 2 }, sweep_and_force()];
        for r in &refs {
            for k in 0..3000 {
                let t = k as f64 * 1.1e-3 + 1e3 * (k % 5) as f64;
                let (p, v, a) = r.joint2(t);
                for channel in 0..2 {
                    let d = r.derivatives::<3>(channel, t);
                    let got = [p[channel], v[channel], a[channel]];
                    assert_eq!(got.map(f64::to_bits), d.map(f64::to_bits), "{r:?} t {t}");
                }
            }
        }
    }

    /// `joints` fills n channels with each channel's own derivatives, bit for bit, for every
    /// kind an n-joint arm uses (sinusoid, constant, quintic).
    #[test]
    fn joints_equal_the_per_channel_derivatives() {
        let n = 7;
        let cfgs = [
            ReferenceConfig::Sinusoid {
                amplitude: (0..n).map(|i| 0.1 * i as f64).collect(),
                omega: (0..n).map(|i| 1.0 + i as f64).collect(),
                phase: Some((0..n).map(|i| 0.3 * i as f64).collect()),
                offset: None,
            },
            ReferenceConfig::Constant {
                value: (0..n).map(|i| -0.5 + 0.2 * i as f64).collect(),
            },
            ReferenceConfig::Quintic {
                start: vec![0.0; n],
                end: (0..n).map(|i| 0.1 * i as f64).collect(),
                duration: 2.0,
                start_time: 0.5,
            },
        ];
        for cfg in &cfgs {
            let r = Reference::from_config(cfg);
            assert_eq!(r.len(), n);
            for k in 0..400 {
                let t = k as f64 * 7.3e-3;
                let (mut p, mut v, mut a) = ([0.0; 7], [0.0; 7], [0.0; 7]);
                r.joints(t, &mut p, &mut v, &mut a);
                for i in 0..n {
                    let d = r.derivatives::<3>(i, t);
                    assert_eq!([p[i], v[i], a[i]].map(f64::to_bits), d.map(f64::to_bits));
                }
            }
        }
    }

    /// The one-`sin_cos` path is the per-order formula, bit for bit (digests depend on it).
    #[test]
    fn derivatives_equal_per_order_values_bit_for_bit() {
        let ch = SineChannel {
            amplitude: 1.3,
            omega: 2.7,
            phase: 0.4,
            offset: -0.2,
        };
        let r = Reference::Sinusoid {
            channels: [ch; MAX_CHANNELS],
            len: 2,
        };
        for k in 0..2000 {
            let t = k as f64 * 1.7e-3 + 1e3 * (k % 7) as f64;
            let d = r.derivatives::<{ MAX_DERIVATIVE + 1 }>(1, t);
            for (order, v) in d.iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    r.value(1, order, t).to_bits(),
                    "order {order}, t {t}"
                );
            }
        }
        let sweep = sweep_and_force();
        for k in 0..4000 {
            let t = k as f64 * 1.3e-3;
            for channel in 0..2 {
                let d = sweep.derivatives::<{ MAX_DERIVATIVE + 1 }>(channel, t);
                for (order, v) in d.iter().enumerate() {
                    assert_eq!(v.to_bits(), sweep.value(channel, order, t).to_bits());
                }
            }
        }
        let mut value = [0.0; MAX_CHANNELS];
        value[..2].copy_from_slice(&[0.5, -1.0]);
        let c = Reference::Constant { value, len: 2 };
        assert_eq!(c.derivatives::<3>(1, 3.0), [-1.0, 0.0, 0.0]);
    }

    /// The quintic rests at both ends, passes the midpoint at half time, and each derivative is
    /// the central difference of the one below it.
    #[test]
    fn quintic_is_rest_to_rest_with_consistent_derivatives() {
        let ch = QuinticChannel {
            start: 0.2,
            end: 1.2,
            t0: 0.5,
            duration: 2.0,
        };
        assert_eq!(ch.derivative(0, 0.0), 0.2);
        assert_eq!(ch.derivative(0, 3.0), 1.2);
        assert!((ch.derivative(0, 1.5) - 0.7).abs() < 1e-15);
        for order in 1..3 {
            for t in [0.5, 2.5] {
                assert!(
                    ch.derivative(order, t).abs() < 1e-12,
                    "order {order} at {t}"
                );
            }
        }
        let d = 1e-6;
        for order in 0..MAX_DERIVATIVE {
            for t in [0.7, 1.1, 1.9, 2.3] {
                let fd = (ch.derivative(order, t + d) - ch.derivative(order, t - d)) / (2.0 * d);
                let exact = ch.derivative(order + 1, t);
                assert!(
                    (fd - exact).abs() < 1e-5 * (1.0 + exact.abs()),
                    "order {order} at {t}: {fd} vs {exact}"
                );
            }
        }
    }
    /// The chapter 7 reference y_d(k) = sin(2πk/100) + 0.5 sin(2πk/37) at h = 1.
    #[test]
    fn sum_of_sines_is_the_chapter_7_reference() {
        let r = Reference::from_config(&ReferenceConfig::SumOfSines {
            amplitude: vec![1.0, 0.5],
            period: vec![100.0, 37.0],
            phase: None,
        });
        assert_eq!(r.len(), 1);
        for k in [0.0, 1.0, 25.0, 37.0, 1234.0] {
            let expected = (std::f64::consts::TAU * k / 100.0).sin()
                + 0.5 * (std::f64::consts::TAU * k / 37.0).sin();
            assert!((r.value(0, 0, k) - expected).abs() < 1e-12, "k = {k}");
            assert_eq!(
                r.value(0, 0, k).to_bits(),
                r.derivatives::<3>(0, k)[0].to_bits()
            );
        }
    }
}
