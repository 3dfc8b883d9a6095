//! The chapter 8 u_c/u_r switching (eq. 8.3.81 and its indicator), the Theorem 8.3.2 condition
//! monitor and the ĝ ≥ g_low floor projection, shared by the one-layer controllers of Tables
//! 8.3.1/8.3.2 ([`crate::discrete::feedback::one_layer`]) and the multilayer ones of Tables 8.4.1/8.4.2
//! ([`crate::discrete::feedback::multilayer`]). Pure arithmetic, no allocation.
//!
//! ```text
//! u_c(k) = (−f̂(x(k)) + v(k)) / ĝ(x(k))                                    (certainty equivalence)
//! I      = 1 if ĝ ≥ g_low and |u_c| ≤ s, else 0
//! u      = u_c + ½(u_r − u_c) e^{ γ(|u_c| − s)}       (I = 1)
//! u      = u_r − ½(u_r − u_c) e^{−γ(|u_c| − s)}       (I = 0)            [book, 8.3.81]
//! ```
//!
//! ## u_r (eq. 8.2.31 is not in the extract) **\[rec\]** ([`RobustControl`])
//! * `CertaintyEquivalenceGLow` (default, the sheet's proposal): u_r = (−f̂ + v)/g_low. Bounded by
//!   |−f̂ + v|/g_low, the same sign as u_c, so the blend never reverses the control.
//! * `CertaintyEquivalenceFloored`: u_r = (−f̂ + v)/max(ĝ, g_low) — the other reading of the
//!   sheet's "ĝ floored at g_low": equal to u_c whenever ĝ ≥ g_low, so with I = 1 the blend
//!   vanishes and only |u_c| > s switches.
//! * `Sign { mu }`: chapter 6's u_r = −μ (|ĝ| |u_c| / g_low) sgn(r) (eq. 6.3.15 as the sheet
//!   reconstructs it). **Hazard**: with γ < ln2/s the blending factor is
//!   ½e^{γ(|u_c|−s)} ≥ ½e^{−γs} > ¼ even with I = 1, so at least a quarter of u_r − u_c is
//!   in u at every sample. In continuous time that term is integrated over an infinitesimal step
//!   and ṙ is pushed towards 0; in discrete time it is applied in full for a whole sample:
//!   r(k+1) gains g·c·(u_r − u_c), of size ≥ ¼·μ·|−f̂ + v|·g/g_low ≥ ½|−f̂ + v|, with the sign
//!   of −r, every sample — it overshoots and the loop diverges (the claim test
//!   `sign_type_robust_control_diverges_in_discrete_time` runs Table 8.3.2 with it).
//!
//! ## Design conditions checked at load ([`SwitchingDesign::validate`])
//! s > 0, 0 < γ < ln2/s (keeps the I = 0 blend a convex combination of u_r and u_c: with
//! |u_c| ≤ s the factor ½e^{γ(s−|u_c|)} < ½e^{γs} < 1), g_low > 0, μ ≥ 2 for the sign type.

use crate::brunovsky::law::SignApprox;
use crate::brunovsky::nn_unknown_g::smooth_switch;
use crate::design_error::{finite, positive, DesignError};

/// The robustifying control u_r (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RobustControl {
    /// **\[rec\]** u_r = (−f̂ + v)/g_low (default).
    CertaintyEquivalenceGLow,
    /// **\[rec\]** u_r = (−f̂ + v)/max(ĝ, g_low).
    CertaintyEquivalenceFloored,
    /// Chapter 6's u_r = −μ (|ĝ||u_c|/g_low) sgn(r) — diverges in discrete time (module docs).
    Sign {
        /// μ ≥ 2.
        mu: f64,
    },
}

/// The switching parameters of Theorem 8.3.2's controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchingDesign {
    /// Known lower bound g_low > 0 of g(x).
    pub g_low: f64,
    /// Switching level s > 0 on |u_c|.
    pub s: f64,
    /// Smoothing exponent γ, 0 < γ < ln2/s.
    pub gamma: f64,
    /// u_r.
    pub robust: RobustControl,
}

impl SwitchingDesign {
    /// Checks s > 0, 0 < γ < ln2/s, g_low > 0 and μ ≥ 2 (sign type), all finite.
    pub fn validate(&self) -> Result<(), DesignError> {
        positive("g_low", self.g_low)?;
        let s = positive("s", self.s)?;
        let gamma = positive("gamma", self.gamma)?;
        let limit = core::f64::consts::LN_2 / s;
        if gamma >= limit {
            return Err(DesignError::GammaTooLarge {
                value: gamma,
                s,
                limit,
            });
        }
        if let RobustControl::Sign { mu } = self.robust {
            if finite("mu", mu)? < 2.0 {
                return Err(DesignError::MuTooSmall { value: mu });
            }
        }
        Ok(())
    }

    /// One sample of the switching: `numerator` = −f̂ + v (= ĝ u_c), `g_hat` = ĝ(x(k)), `r` =
    /// r(k) (only the sign type uses it).
    #[inline]
    pub fn switch(&self, numerator: f64, g_hat: f64, r: f64) -> Switched {
        let u_c = numerator / g_hat;
        let indicator = g_hat >= self.g_low && u_c.abs() <= self.s;
        let u_r = match self.robust {
            RobustControl::CertaintyEquivalenceGLow => numerator / self.g_low,
            RobustControl::CertaintyEquivalenceFloored => numerator / g_hat.max(self.g_low),
            // |ĝ||u_c| = |−f̂ + v|: finite even at ĝ = 0.
            RobustControl::Sign { mu } => {
                -mu * numerator.abs() / self.g_low * SignApprox::Sign.eval(r)
            }
        };
        // The blend of Table 6.3.1 (6.3.13–6.3.14), the same in discrete time.
        let (u, blend) = smooth_switch(u_c, u_r, indicator, self.gamma, self.s);
        Switched {
            u_c,
            u_r,
            u,
            indicator,
            blend,
        }
    }
}

/// One sample's switching result.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Switched {
    /// u_c (±∞ when ĝ = 0).
    pub u_c: f64,
    /// u_r.
    pub u_r: f64,
    /// The applied u.
    pub u: f64,
    /// I.
    pub indicator: bool,
    /// The blending factor c (u = u_c + c(u_r − u_c) for I = 1, u_r − c(u_r − u_c) for I = 0).
    pub blend: f64,
}

/// The state-dependent quantities of Theorem 8.3.2 at one update (eqs. 8.3.67–8.3.80).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateConditions {
    /// α‖φ_f‖² (condition (2): < 1).
    pub alpha_phi_f: f64,
    /// β‖φ_g u_c‖² (condition (1): < 1); 0 when I = 0 (the g-net is not updated).
    pub beta_phi_g_uc: f64,
    /// δ‖I − αφ_fφ_fᵀ‖.
    pub delta_term: f64,
    /// ρ‖I − βφ_gφ_gᵀ‖ (0 when I = 0).
    pub rho_term: f64,
}

impl UpdateConditions {
    /// η = α‖φ_f‖² + β‖φ_g u_c‖² (I = 1) or α‖φ_f‖² (I = 0) [book, 8.3.73].
    #[inline]
    pub fn eta(&self) -> f64 {
        self.alpha_phi_f + self.beta_phi_g_uc
    }

    /// η + max(P1, P3, P4), with P3 = (η + δ‖·‖)², P4 = (η + ρ‖·‖)² [book, 8.3.79–80] and the
    /// cross term P1 = (η + δ‖·‖)(η + ρ‖·‖) **\[rec\]** (≤ max(P3, P4), so it never decides).
    #[inline]
    pub fn eta_plus_p(&self) -> f64 {
        let eta = self.eta();
        let a = eta + self.delta_term;
        let b = eta + self.rho_term;
        eta + (a * a).max(b * b).max(a * b)
    }
}

/// Counts of samples violating the state-dependent conditions of Theorem 8.3.2 (and, for the
/// multilayer Tables 8.4.x, of the inner-layer rates α_if‖φ̂_if‖² < 2, β_ig‖φ̂_ig‖² < 2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ConditionCounts {
    /// Updates with β‖φ_g u_c‖² ≥ 1 (condition (1)).
    pub beta_phi_g_uc: u64,
    /// Updates with α‖φ_f‖² ≥ 1 (condition (2)).
    pub alpha_phi_f: u64,
    /// Updates with η + max(P1, P3, P4) ≥ 1 (condition (3)).
    pub eta_p: u64,
    /// Updates with an inner-layer α_i‖φ̂_i‖² ≥ 2 or β_i‖φ̂_i‖² ≥ 2 (Tables 8.4.x only).
    pub inner_layers: u64,
}

impl ConditionCounts {
    /// Counts the violated conditions of one update (a NaN counts as violated).
    #[inline]
    pub fn record(&mut self, c: &UpdateConditions) {
        self.beta_phi_g_uc += u64::from(not_below(c.beta_phi_g_uc, 1.0));
        self.alpha_phi_f += u64::from(not_below(c.alpha_phi_f, 1.0));
        self.eta_p += u64::from(not_below(c.eta_plus_p(), 1.0));
    }

    /// Counts one update whose inner-layer rates `alpha_phi_sq` (α_i‖φ̂_i‖², i = 1, 2 of both
    /// nets) are not all < 2.
    #[inline]
    pub fn record_inner(&mut self, alpha_phi_sq: &[f64]) {
        self.inner_layers += u64::from(alpha_phi_sq.iter().any(|v| not_below(*v, 2.0)));
    }
}

/// `value` violates `value < bound` (NaN violates it too).
#[inline]
pub fn not_below(value: f64, bound: f64) -> bool {
    value.partial_cmp(&bound) != Some(core::cmp::Ordering::Less)
}

/// Indicator statistics kept by the controller: the fraction of samples with I = 1 after a
/// warm-up of [`INDICATOR_WARMUP_SAMPLES`] samples (the recorder's own `indicator_on_fraction`
/// covers every sample).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct IndicatorCounts {
    /// Samples seen.
    pub samples: u64,
    /// Samples after the warm-up.
    pub samples_after_warmup: u64,
    /// Samples after the warm-up with I = 1.
    pub on_after_warmup: u64,
}

/// The warm-up of the "after warm-up" indicator fraction **\[rec\]**: 100 samples, one period of
/// the sheet's y_d(k) = sin(2πk/100) + 0.5 sin(2πk/37).
pub const INDICATOR_WARMUP_SAMPLES: u64 = 100;

impl IndicatorCounts {
    /// Counts one sample.
    #[inline]
    pub fn record(&mut self, indicator: bool) {
        if self.samples >= INDICATOR_WARMUP_SAMPLES {
            self.samples_after_warmup += 1;
            self.on_after_warmup += u64::from(indicator);
        }
        self.samples += 1;
    }

    /// Fraction of the samples after the warm-up with I = 1 (`None` before any).
    pub fn on_fraction_after_warmup(&self) -> Option<f64> {
        (self.samples_after_warmup > 0)
            .then(|| self.on_after_warmup as f64 / self.samples_after_warmup as f64)
    }
}

/// The floor projection of a net linear in its output weights (ĝ = Wᵀφ): the smallest change of
/// W (Euclidean) with Wᵀφ ≥ `floor`, i.e. W ← W + max(0, floor − Wᵀφ) φ/‖φ‖². Returns whether
/// it changed W. A zero φ (nothing to project along) leaves W unchanged.
///
/// It is the projection onto the half-space {W : Wᵀφ ≥ floor}, which contains the ideal weights
/// wherever g(x) ≥ floor up to the approximation error, so it does not increase the W̃_g term
/// of the Lyapunov function (the standard parameter-projection argument; same as Table 6.3.1's
/// [`crate::brunovsky::nn_unknown_g::GProjection::Floor`]).
#[inline]
pub fn project_floor(w: &mut [f64], phi: &[f64], floor: f64) -> bool {
    let y: f64 = w.iter().zip(phi).map(|(a, b)| a * b).sum();
    let norm_sq: f64 = phi.iter().map(|p| p * p).sum();
    let deficit = floor - y;
    if not_below(0.0, deficit) || not_below(0.0, norm_sq) {
        return false;
    }
    let step = deficit / norm_sq;
    for (wi, pi) in w.iter_mut().zip(phi) {
        *wi += step * pi;
    }
    true
}

/// The ceiling projection of a net linear in its output weights: the smallest change of W with
/// Wᵀφ ≤ `ceiling`, i.e. W ← W − max(0, Wᵀφ − ceiling) φ/‖φ‖² ([`project_floor`] mirrored:
/// the projection onto the half-space {W : Wᵀφ ≤ ceiling}, which holds the ideal weights
/// wherever g(x) ≤ ceiling up to the approximation error). Returns whether it changed W.
#[inline]
pub fn project_ceiling(w: &mut [f64], phi: &[f64], ceiling: f64) -> bool {
    let y: f64 = w.iter().zip(phi).map(|(a, b)| a * b).sum();
    let norm_sq: f64 = phi.iter().map(|p| p * p).sum();
    let excess = y - ceiling;
    if not_below(0.0, excess) || not_below(0.0, norm_sq) {
        return false;
    }
    let step = excess / norm_sq;
    for (wi, pi) in w.iter_mut().zip(phi) {
        *wi -= step * pi;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design(robust: RobustControl) -> SwitchingDesign {
        SwitchingDesign {
            g_low: 0.5,
            s: 10.0,
            gamma: 0.05,
            robust,
        }
    }

    #[test]
    fn indicator_and_blend_follow_eq_8_3_81() {
        let d = design(RobustControl::CertaintyEquivalenceGLow);
        // ĝ = 1.5, −f̂ + v = 3 ⇒ u_c = 2, u_r = 6, I = 1, c = ½e^{0.05(2 − 10)}.
        let s = d.switch(3.0, 1.5, 0.1);
        assert!(s.indicator);
        assert_eq!(s.u_c, 2.0);
        assert_eq!(s.u_r, 6.0);
        let c = 0.5 * (0.05f64 * -8.0).exp();
        assert!((s.blend - c).abs() < 1e-15);
        assert!((s.u - (2.0 + c * 4.0)).abs() < 1e-12);
        // ĝ below g_low ⇒ I = 0, u = u_r − c(u_r − u_c) with c = ½e^{−γ(|u_c| − s)}.
        let s = d.switch(3.0, 0.4, 0.1);
        assert!(!s.indicator);
        let c = 0.5 * (-0.05f64 * (7.5 - 10.0)).exp();
        assert!((s.u - (6.0 - c * (6.0 - 7.5))).abs() < 1e-12);
        // |u_c| > s ⇒ I = 0 even with ĝ ≥ g_low.
        assert!(!d.switch(30.0, 1.5, 0.1).indicator);
    }

    #[test]
    fn blend_always_mixes_at_least_a_quarter_of_u_r_with_gamma_below_ln2_over_s() {
        // The discrete-time hazard of the sign-type u_r rests on this bound (module docs).
        let d = design(RobustControl::CertaintyEquivalenceGLow);
        for num in [-14.0, -3.0, -1e-9, 0.0, 1e-9, 0.5, 3.0, 14.9] {
            let s = d.switch(num, 1.5, 1.0);
            assert!(s.indicator);
            assert!(s.blend > 0.25 && s.blend <= 0.5, "{num}: {}", s.blend);
        }
    }

    #[test]
    fn floored_ce_u_r_equals_u_c_while_the_indicator_is_on() {
        let d = design(RobustControl::CertaintyEquivalenceFloored);
        let s = d.switch(3.0, 1.5, -1.0);
        assert!(s.indicator);
        assert_eq!(s.u, s.u_c);
        // ĝ < g_low: u_r divides by g_low.
        let s = d.switch(3.0, 0.25, -1.0);
        assert_eq!(s.u_r, 6.0);
    }

    #[test]
    fn certainty_equivalence_u_r_keeps_u_between_u_c_and_u_r() {
        // γ < ln2/s makes every blend a convex combination: |u| ≤ max(|u_c|, |u_r|).
        let d = design(RobustControl::CertaintyEquivalenceGLow);
        for g_hat in [0.1, 0.3, 0.5, 1.0, 2.0] {
            for num in [-20.0, -2.0, 0.3, 4.0, 25.0] {
                let s = d.switch(num, g_hat, 1.0);
                let (lo, hi) = (s.u_c.min(s.u_r), s.u_c.max(s.u_r));
                assert!(
                    s.u >= lo - 1e-12 && s.u <= hi + 1e-12,
                    "{g_hat} {num}: {s:?}"
                );
            }
        }
    }

    #[test]
    fn sign_type_u_r_opposes_r_and_is_finite_at_zero_g_hat() {
        let d = design(RobustControl::Sign { mu: 2.0 });
        let s = d.switch(3.0, 0.0, 0.2);
        assert!(!s.indicator);
        assert_eq!(s.u, -12.0);
        assert_eq!(d.switch(3.0, 1.5, -0.2).u_r, 12.0);
    }

    #[test]
    fn static_conditions_are_named() {
        let mut d = design(RobustControl::CertaintyEquivalenceGLow);
        d.gamma = 0.07;
        assert!(matches!(
            d.validate(),
            Err(DesignError::GammaTooLarge { .. })
        ));
        d.gamma = 0.05;
        d.g_low = 0.0;
        assert!(matches!(
            d.validate(),
            Err(DesignError::NotPositive { param: "g_low", .. })
        ));
        d.g_low = 0.5;
        d.robust = RobustControl::Sign { mu: 1.0 };
        assert!(matches!(d.validate(), Err(DesignError::MuTooSmall { .. })));
        d.robust = RobustControl::Sign { mu: 2.0 };
        assert!(d.validate().is_ok());
    }

    #[test]
    fn condition_counts_follow_theorem_8_3_2() {
        let mut n = ConditionCounts::default();
        let ok = UpdateConditions {
            alpha_phi_f: 0.2,
            beta_phi_g_uc: 0.01,
            delta_term: 0.1,
            rho_term: 0.1,
        };
        // η = 0.21, P = 0.31² ⇒ 0.3061 < 1.
        assert!((ok.eta_plus_p() - (0.21 + 0.31 * 0.31)).abs() < 1e-12);
        n.record(&ok);
        assert_eq!(n, ConditionCounts::default());
        n.record(&UpdateConditions {
            alpha_phi_f: 0.9,
            beta_phi_g_uc: 0.0,
            ..ok
        });
        assert_eq!((n.alpha_phi_f, n.beta_phi_g_uc, n.eta_p), (0, 0, 1));
        n.record(&UpdateConditions {
            beta_phi_g_uc: 1.0,
            ..ok
        });
        assert_eq!((n.alpha_phi_f, n.beta_phi_g_uc, n.eta_p), (0, 1, 2));
        n.record(&UpdateConditions {
            alpha_phi_f: f64::NAN,
            ..ok
        });
        assert_eq!((n.alpha_phi_f, n.eta_p), (1, 3));
        n.record_inner(&[0.1, 1.9]);
        assert_eq!(n.inner_layers, 0);
        n.record_inner(&[0.1, 2.0]);
        assert_eq!(n.inner_layers, 1);
    }

    #[test]
    fn indicator_fraction_skips_the_warm_up() {
        let mut c = IndicatorCounts::default();
        for k in 0..200 {
            c.record(k >= INDICATOR_WARMUP_SAMPLES && k % 2 == 0);
        }
        assert_eq!(c.samples_after_warmup, 100);
        assert_eq!(c.on_fraction_after_warmup(), Some(0.5));
        assert_eq!(IndicatorCounts::default().on_fraction_after_warmup(), None);
    }

    #[test]
    fn ceiling_projection_is_the_minimum_norm_correction() {
        let phi = [1.0, 0.5, -0.25];
        let mut w = [3.0, 1.0, 0.0];
        assert!(project_ceiling(&mut w, &phi, 2.0));
        let y: f64 = w.iter().zip(&phi).map(|(a, b)| a * b).sum();
        assert!((y - 2.0).abs() < 1e-12);
        let dw = [w[0] - 3.0, w[1] - 1.0, w[2]];
        assert!((dw[1] / dw[0] - 0.5).abs() < 1e-12 && dw[0] < 0.0);
        let before = w;
        assert!(!project_ceiling(&mut w, &phi, 2.5));
        assert_eq!(w, before);
        assert!(!project_ceiling(&mut w, &[0.0; 3], -10.0));
        assert_eq!(w, before);
    }

    #[test]
    fn floor_projection_is_the_minimum_norm_correction() {
        let phi = [1.0, 0.5, -0.25];
        let mut w = [0.2, 0.0, 0.0];
        assert!(project_floor(&mut w, &phi, 0.55));
        let y: f64 = w.iter().zip(&phi).map(|(a, b)| a * b).sum();
        assert!((y - 0.55).abs() < 1e-12);
        // The change is along φ.
        let dw = [w[0] - 0.2, w[1], w[2]];
        assert!((dw[1] / dw[0] - 0.5).abs() < 1e-12);
        // Already above the floor, or φ = 0: unchanged.
        let before = w;
        assert!(!project_floor(&mut w, &phi, 0.5));
        assert_eq!(w, before);
        assert!(!project_floor(&mut w, &[0.0; 3], 10.0));
        assert_eq!(w, before);
    }
}
