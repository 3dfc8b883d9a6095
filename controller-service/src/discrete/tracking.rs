//! The discrete-time tracking loop of chapters 7–8 as a [`LoopController`]: the reference,
//! the errors and the filtered error of §7.1.3, and the timing of the discrete tuning laws.
//!
//! For the discrete Brunovsky plant with n = 2 (state as transports see it `[y, x1, x2]`):
//!
//! ```text
//! x_d(k) = [y_d(k−1), y_d(k)],   e_i(k) = x_i(k) − x_id(k),   r(k) = e2(k) + λ1 e1(k)
//! v(k) = x_2d(k+1) + k_v r(k) − λ1 e2(k)          (u = v − f̂ in Tables 7.2.x / 7.3.x)
//! ⇒ r(k+1) = k_v r(k) + f̃(x(k)) + d(k)
//! ```
//!
//! **The reference one step ahead.** The discrete law needs x_nd(k+1) = y_d(k+1) at step k.
//! The controller owns its reference (a function of t, [`Reference`]) and the sample time h
//! (`run.period`, given at build), and evaluates y_d at t_{k−1}, t_k and t_{k+1} = (k ± 1)·h
//! (computed from k, never accumulated): the book's assumption that the desired trajectory is
//! known one step ahead. Consecutive samples share two of the three values, so each control
//! evaluates y_d once and reuses the other two (the same bits: y_d is a pure function of t_j).
//!
//! **Timing** (docs/semantics.md, "Discrete plants"): [`LoopController::control`] at step k
//! first lets the law finish the update of step k − 1, which needed r(k) (now known), then
//! computes u(k) and stores φ(k) & co. for the next step. [`LoopController::advance`] does
//! nothing: the weights Ŵ(k+1) need r(k+1), i.e. x(k+1), which the controller only sees at the
//! next sample. The pending quantities are part of the saved state.

use crate::build_error::BuildError;
use crate::loop_controller::LoopController;
use crate::saved_state::{self, SavedState, StateError};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use shared_types::config::Scenario;
use shared_types::reference::Reference;

/// The signals of one sample k the discrete laws use.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackingSample {
    /// The plant state x(k) = [x1, x2].
    pub x: [f64; 2],
    /// x_d(k) = [y_d(k−1), y_d(k)].
    pub xd: [f64; 2],
    /// x_2d(k+1) = y_d(k+1).
    pub xd_next: f64,
    /// e(k) = x(k) − x_d(k).
    pub e: [f64; 2],
    /// r(k) = e2 + λ1 e1.
    pub r: f64,
    /// The PD part v(k) = x_2d(k+1) + k_v r(k) − λ1 e2(k).
    pub v: f64,
}

/// λ1 and k_v of §7.1.3 (validated: |λ1| < 1, |k_v| < 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingGains {
    pub lambda1: f64,
    pub kv: f64,
}

impl TrackingGains {
    /// The sample's errors and v from x(k), y_d(k−1), y_d(k), y_d(k+1).
    #[inline]
    pub fn sample(&self, x: [f64; 2], yd_prev: f64, yd: f64, yd_next: f64) -> TrackingSample {
        let xd = [yd_prev, yd];
        let e = [x[0] - xd[0], x[1] - xd[1]];
        let r = e[1] + self.lambda1 * e[0];
        TrackingSample {
            x,
            xd,
            xd_next: yd_next,
            e,
            r,
            v: yd_next + self.kv * r - self.lambda1 * e[1],
        }
    }
}

/// A discrete control law under [`DiscreteLoop`].
pub trait DiscreteLaw: Send {
    /// The mutable state (weights, the pending update, counters).
    type Learned: Clone + core::fmt::Debug + Serialize + DeserializeOwned;
    /// Names of the values [`DiscreteLaw::values`] writes (at most
    /// [`shared_types::sample::MAX_STATE_VALUES`]).
    const NAMES: &'static [&'static str];
    /// u(k): first the update pending from step k − 1 with r(k) = `s.r`, then the control from
    /// the sample; stores what the next update needs.
    fn control(&mut self, s: &TrackingSample) -> f64;
    /// Writes the current named values.
    fn values(&self, out: &mut [f64]);
    /// A copy of the mutable state.
    fn learned(&self) -> Self::Learned;
    /// Restores a state taken with [`DiscreteLaw::learned`] from a law built from the same
    /// configuration.
    fn set_learned(&mut self, l: Self::Learned);
    /// Whole-run figures for summary.json ([`LoopController::run_figures`]); none by default.
    fn run_figures(&self, _out: &mut dyn FnMut(&'static str, f64)) {}
    /// [`LoopController::begin_new_run`]: drops the pending update and the run's counts.
    fn begin_new_run(&mut self) {}
    /// [`LoopController::one_layer_view`] with the sample's v(k) = `v`; None by default.
    fn one_layer_view(&self, _v: f64) -> Option<crate::nets::one_layer_view::OneLayerView<'_>> {
        None
    }
}

/// A [`DiscreteLaw`] with its reference, as a [`LoopController`].
#[derive(Debug, Clone)]
pub struct DiscreteLoop<L> {
    pub law: L,
    pub gains: TrackingGains,
    reference: Reference,
    /// The sample time h (`run.period`).
    period: f64,
    kind: &'static str,
    last: TrackingSample,
    /// The last sample's k (as the f64 it was computed from) and [y_d(k−1), y_d(k), y_d(k+1)].
    reference_window: Option<(f64, [f64; 3])>,
}

/// The saved state of a [`DiscreteLoop`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DiscreteLoopState<S> {
    pub law: S,
    /// r(k) of the last sample.
    pub r: f64,
}

impl<L: DiscreteLaw> DiscreteLoop<L> {
    /// `law` tracking `reference` (channel 0) with sample time `period`.
    pub fn new(
        law: L,
        gains: TrackingGains,
        reference: Reference,
        period: f64,
        kind: &'static str,
    ) -> Self {
        Self {
            law,
            gains,
            reference,
            period,
            kind,
            last: TrackingSample::default(),
            reference_window: None,
        }
    }

    /// The last sample's signals.
    pub fn last_sample(&self) -> &TrackingSample {
        &self.last
    }

    /// The tracking sample of plant state `x` (`[y, x1, x2]`) at t.
    #[inline]
    pub fn sample(&self, t: f64, x: &[f64]) -> TrackingSample {
        // k from t_k = k·h (exact for the runners' computed t_k), then t_{k±1} = (k ± 1)·h.
        let k = (t / self.period).round();
        let yd = |j: f64| self.reference.value(0, 0, j * self.period);
        self.gains
            .sample([x[1], x[2]], yd(k - 1.0), yd(k), yd(k + 1.0))
    }

    /// [`DiscreteLoop::sample`] with the reference window of the previous sample reused: at
    /// k = k_prev + 1, y_d(k − 1) and y_d(k) were computed at k_prev (as its y_d(k) and
    /// y_d(k + 1)), so only y_d(k + 1) is evaluated (the sum-of-sines reference costs two `sin`
    /// per value). y_d is a pure function of t_j = j·h, and a value is reused only when its j is
    /// bit for bit the j that [`DiscreteLoop::sample`] would use, so the sample is identical.
    #[inline]
    fn sample_reusing_reference(&mut self, t: f64, x: &[f64]) -> TrackingSample {
        let k = (t / self.period).round();
        let (reference, period) = (&self.reference, self.period);
        let yd = |j: f64| reference.value(0, 0, j * period);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        let window = match self.reference_window {
            Some((last, w)) if same(k, last) => w,
            Some((last, w)) if same(k - 1.0, last) && same(last + 1.0, k) => {
                [w[1], w[2], yd(k + 1.0)]
            }
            _ => [yd(k - 1.0), yd(k), yd(k + 1.0)],
        };
        self.reference_window = Some((k, window));
        self.gains
            .sample([x[1], x[2]], window[0], window[1], window[2])
    }
}

impl<L: DiscreteLaw> LoopController for DiscreteLoop<L> {
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        let s = self.sample_reusing_reference(t, x);
        u[0] = self.law.control(&s);
        self.last = s;
    }
    /// Nothing: see the module's timing note.
    #[inline]
    fn advance(&mut self, _h: f64) {}
    fn r_norm(&self) -> f64 {
        self.last.r.abs()
    }
    fn state_names(&self) -> &'static [&'static str] {
        L::NAMES
    }
    fn state_values(&self, out: &mut [f64]) {
        self.law.values(out)
    }
    fn kind(&self) -> &'static str {
        self.kind
    }
    fn save_state(&self) -> Result<SavedState, StateError> {
        saved_state::encode(
            self.kind,
            &DiscreteLoopState {
                law: self.law.learned(),
                r: self.last.r,
            },
        )
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let state: DiscreteLoopState<L::Learned> = saved_state::decode(self.kind, s)?;
        self.law.set_learned(state.law);
        self.last.r = state.r;
        Ok(())
    }
    fn run_figures(&self, out: &mut dyn FnMut(&'static str, f64)) {
        self.law.run_figures(out)
    }
    fn begin_new_run(&mut self) {
        self.law.begin_new_run()
    }
    fn one_layer_view(&self) -> Option<crate::nets::one_layer_view::OneLayerView<'_>> {
        self.law.one_layer_view(self.last.v)
    }
}

/// λ1 and k_v of a validated discrete config.
pub fn tracking_gains(lambda: &[f64], kv: f64) -> Result<TrackingGains, BuildError> {
    match lambda {
        [lambda1] => Ok(TrackingGains {
            lambda1: *lambda1,
            kv,
        }),
        _ => Err(BuildError::Invalid(format!(
            "`lambda` has {} entries; the discrete Brunovsky plant (n = 2) needs 1",
            lambda.len()
        ))),
    }
}

/// Expands `$body` with `$nh`, `$np` bound to the compiled hidden size `$h` and `$h + 1`
/// (`$h` one of the listed sizes; another is [`BuildError::Hidden`]).
macro_rules! with_sizes {
    ($h:expr, $nh:ident, $np:ident, [$($n:literal => $p:literal),*] => $body:expr) => {
        match $h {
            $($n => {
                const $nh: usize = $n;
                const $np: usize = $p;
                $body
            })*
            h => Err(BuildError::Hidden {
                hidden: h,
                supported: format!("{:?}", [$($n),*]),
            }),
        }
    };
}

pub(crate) use with_sizes;

/// `law` with the scenario's reference and period as a [`LoopController`].
pub(crate) fn boxed<L: DiscreteLaw + 'static>(
    law: L,
    gains: TrackingGains,
    s: &Scenario,
) -> Box<dyn LoopController> {
    Box::new(DiscreteLoop::new(
        law,
        gains,
        Reference::from_config(&s.reference),
        s.run.period,
        s.controller.kind(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::config::ReferenceConfig;

    /// u = v(k) and no state: the loop's own sampling is what these tests read.
    struct VOfTheSample;

    impl DiscreteLaw for VOfTheSample {
        type Learned = ();
        const NAMES: &'static [&'static str] = &[];
        fn control(&mut self, s: &TrackingSample) -> f64 {
            s.v
        }
        fn values(&self, _out: &mut [f64]) {}
        fn learned(&self) {}
        fn set_learned(&mut self, _l: ()) {}
    }

    /// The reused reference window gives the very sample (bit for bit) that evaluating y_d at
    /// k − 1, k, k + 1 gives: stepping forward, repeating a sample, jumping, going back, and with
    /// a non-unit period whose t_k = k·h are not exact.
    #[test]
    fn reused_reference_window_is_the_evaluated_one() {
        let reference = Reference::from_config(&ReferenceConfig::SumOfSines {
            amplitude: vec![1.0, 0.5],
            period: vec![100.0, 37.0],
            phase: None,
        });
        let gains = TrackingGains {
            lambda1: 0.2,
            kv: 0.2,
        };
        for period in [1.0, 0.1] {
            let mut lp = DiscreteLoop::new(
                VOfTheSample,
                gains,
                reference.clone(),
                period,
                "discrete_pd",
            );
            let steps = (0..40).chain([40, 40, 45, 12, 13, 14, 1_000_000, 1_000_001]);
            for k in steps {
                let t = k as f64 * period;
                let x = [0.0, 0.3 * (k as f64).sin(), -0.2];
                let evaluated = lp.sample(t, &x);
                let reused = lp.sample_reusing_reference(t, &x);
                for (a, b) in [
                    (evaluated.xd[0], reused.xd[0]),
                    (evaluated.xd[1], reused.xd[1]),
                    (evaluated.xd_next, reused.xd_next),
                    (evaluated.r, reused.r),
                    (evaluated.v, reused.v),
                ] {
                    assert_eq!(a.to_bits(), b.to_bits(), "period {period}, k = {k}");
                }
            }
        }
    }

    /// r(k+1) = k_v r(k) + f̃ + d: with the exact f (f̃ = 0) and no d, u = v − f gives
    /// r(k+1) = k_v r(k) on the ch. 7 plant, step by step.
    #[test]
    fn error_dynamics_of_7_1_3_by_hand() {
        let g = TrackingGains {
            lambda1: 0.2,
            kv: 0.2,
        };
        let yd = |k: f64| (std::f64::consts::TAU * k / 100.0).sin();
        let f = |x: [f64; 2]| x[0] * x[1] * (x[1] + 2.5) / (1.0 + x[0] * x[0] + x[1] * x[1]);
        let mut x = [0.5, -0.5];
        let mut r_prev: Option<f64> = None;
        for k in 0..50 {
            let kf = k as f64;
            let s = g.sample(x, yd(kf - 1.0), yd(kf), yd(kf + 1.0));
            if let Some(rp) = r_prev {
                assert!((s.r - 0.2 * rp).abs() < 1e-12, "k = {k}: {} vs {}", s.r, rp);
            }
            let u = s.v - f(x);
            x = [x[1], f(x) + u];
            r_prev = Some(s.r);
        }
    }
}
