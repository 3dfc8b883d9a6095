//! Tables 7.2.1 and 7.2.2 (equation sheet, chapter 7 [rec; lit? Jagannathan & Lewis, IEEE TAC
//! 41(11), 1996]): a one-layer NN f̂(x) = Ŵᵀφ(x) on the fixed random sigmoid basis
//! φ = [1; σ(V0ᵀ[1, x])] in the discrete tracking loop of §7.1.3,
//!
//! ```text
//! u(k) = x_2d(k+1) − Ŵᵀ(k)φ(x(k)) + k_v r(k) − λ1 e2(k)
//! Ŵ(k+1) = Ŵ(k) + α φ(x(k)) rᵀ(k+1)                           Table 7.2.1 (PE needed)
//! Ŵ(k+1) = Ŵ(k) + α φ(x(k)) rᵀ(k+1) − Γ ‖I − αφφᵀ‖ Ŵ(k)        Table 7.2.2 (no PE)
//! ```
//!
//! with α fixed or by projection α(k) = ξ/(ζ + ‖φ(x(k))‖²) (the "projection variant" of Table
//! 7.2.1). The update runs at the start of step k+1, when r(k+1) is known, on φ(x(k)) and α(k)
//! stored at step k ([`crate::nets::discrete`]'s timing note).
//!
//! **State-dependent conditions** (sheet): α‖φ‖² < 1 and k_v² < 1 − α‖φ‖² at every sample.
//! With projection both hold by construction once the static checks pass (α‖φ‖² < ξ,
//! k_v² < 1 − ξ); with a fixed α they may not: the samples that violate either are counted
//! (`condition_violations`, reported in summary.json's `controller_state`).

use crate::design_error::DesignError;
use crate::discrete::tracking::{DiscreteLaw, TrackingSample};
use crate::nets::discrete::{Leakage, OneLayerNet, Pending, RandomSigmoidBasis, Rate, Regressor};
use nalgebra::{Vector1, Vector3};
use serde::{Deserialize, Serialize};
use shared_types::config::{DiscreteOneLayerConfig, DiscreteOneLayerPeConfig};

/// The mutable state of a [`OneLayerNn`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OneLayerLearned<const NP: usize> {
    pub net: OneLayerNet<NP, 1>,
    /// φ(k) with ‖φ(k)‖², r(k), α(k) for the update at k + 1.
    pub pending: Option<Pending<Regressor<NP>>>,
    /// α‖φ‖² of the last sample.
    pub alpha_phi_sq: f64,
    /// Samples where α‖φ‖² < 1 or k_v² < 1 − α‖φ‖² failed.
    pub condition_violations: u64,
}

/// Tables 7.2.1 / 7.2.2 with `NH` hidden units in the basis (`NP = NH + 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct OneLayerNn<const NH: usize, const NP: usize> {
    pub basis: RandomSigmoidBasis<3, NH, NP>,
    pub rate: Rate,
    /// None: Table 7.2.1; Some: Table 7.2.2.
    pub leakage: Option<Leakage>,
    pub kv: f64,
    pub learned: OneLayerLearned<NP>,
}

impl<const NH: usize, const NP: usize> OneLayerNn<NH, NP> {
    /// Ŵ(0) = 0 on a basis V0 ~ U(±v0_half_width) from `seed`.
    pub fn new(
        kv: f64,
        v0_half_width: f64,
        seed: u64,
        rate: Rate,
        leakage: Option<Leakage>,
    ) -> Result<Self, DesignError> {
        Ok(Self {
            basis: RandomSigmoidBasis::new(v0_half_width, seed)?,
            rate,
            leakage,
            kv,
            learned: OneLayerLearned {
                net: OneLayerNet::zero(),
                pending: None,
                alpha_phi_sq: 0.0,
                condition_violations: 0,
            },
        })
    }

    /// Table 7.2.1 (and its projection variant).
    pub fn table_7_2_1(c: &DiscreteOneLayerPeConfig) -> Result<Self, DesignError> {
        Self::new(c.kv, c.v0_half_width, c.seed, (&c.rate).into(), None)
    }

    /// Table 7.2.2.
    pub fn table_7_2_2(c: &DiscreteOneLayerConfig) -> Result<Self, DesignError> {
        let leakage = Leakage {
            gamma: c.gamma,
            norm: c.norm.into(),
        };
        Self::new(
            c.kv,
            c.v0_half_width,
            c.seed,
            (&c.rate).into(),
            Some(leakage),
        )
    }
}

impl<const NH: usize, const NP: usize> DiscreteLaw for OneLayerNn<NH, NP> {
    type Learned = OneLayerLearned<NP>;
    const NAMES: &'static [&'static str] = &["W_norm", "alpha_phi_sq", "condition_violations"];

    #[inline]
    fn control(&mut self, s: &TrackingSample) -> f64 {
        let l = &mut self.learned;
        if let Some(p) = &l.pending {
            // Ŵ(k) from Ŵ(k−1), φ(k−1), α(k−1) and r(k), now known.
            l.net
                .delta_update(&p.eval, &Vector1::new(s.r), p.rates[0], self.leakage);
        }
        // φ(k) goes straight into the pending slot (the update above was its last reader).
        let p = l.pending.get_or_insert_with(Pending::default);
        self.basis
            .regressor_into(&Vector3::new(1.0, s.x[0], s.x[1]), &mut p.eval);
        let alpha = self.rate.alpha(p.eval.norm_sq);
        l.alpha_phi_sq = alpha * p.eval.norm_sq;
        if !(l.alpha_phi_sq < 1.0 && self.kv * self.kv < 1.0 - l.alpha_phi_sq) {
            l.condition_violations += 1;
        }
        p.r = s.r;
        p.rates = [alpha, 0.0, 0.0];
        s.v - l.net.output(&p.eval.phi)[0]
    }
    fn values(&self, out: &mut [f64]) {
        out[0] = self.learned.net.w.norm();
        out[1] = self.learned.alpha_phi_sq;
        out[2] = self.learned.condition_violations as f64;
    }
    fn learned(&self) -> Self::Learned {
        self.learned
    }
    fn set_learned(&mut self, l: Self::Learned) {
        self.learned = l;
    }
    fn begin_new_run(&mut self) {
        self.learned.pending = None;
        self.learned.condition_violations = 0;
    }
    fn one_layer_view(&self, v: f64) -> Option<crate::nets::one_layer_view::OneLayerView<'_>> {
        self.view(v)
    }
}

// ---- Read-only view for the §7.4 passivity monitor (no effect on the law's numbers). ----

impl<const NH: usize, const NP: usize> OneLayerNn<NH, NP> {
    /// Ŵ(k) and what was stored at step k for the update at k + 1 (None before the first
    /// sample); `v` = v(k) of the sample.
    pub fn view(&self, v: f64) -> Option<crate::nets::one_layer_view::OneLayerView<'_>> {
        let p = self.learned.pending.as_ref()?;
        Some(crate::nets::one_layer_view::OneLayerView {
            w_hat: self.learned.net.w.as_slice(),
            phi: p.eval.phi.as_slice(),
            alpha: p.rates[0],
            r: p.r,
            kv: self.kv,
            leakage: self.leakage,
            v,
            g_net: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discrete::tracking::TrackingGains;

    /// The first two samples by hand: u(0) = v(0) (Ŵ(0) = 0); at k = 1 the update
    /// Ŵ(1) = α(0) φ(0) r(1) runs before u(1) = v(1) − Ŵ(1)ᵀφ(1).
    #[test]
    fn update_waits_for_r_next_then_precedes_the_control() {
        let mut law = OneLayerNn::<10, 11>::new(
            0.2,
            5.0,
            1,
            Rate::Projection {
                xi: 0.5,
                zeta: 1e-3,
            },
            None,
        )
        .unwrap();
        let g = TrackingGains {
            lambda1: 0.2,
            kv: 0.2,
        };
        let s0 = g.sample([0.5, -0.5], 0.0, 0.1, 0.2);
        let u0 = law.control(&s0);
        assert_eq!(u0, s0.v);
        let phi0 = law.basis.eval(&Vector3::new(1.0, 0.5, -0.5));
        let alpha0 = 0.5 / (1e-3 + phi0.norm_squared());
        let s1 = g.sample([-0.5, 0.3], 0.1, 0.2, 0.3);
        let u1 = law.control(&s1);
        let w1 = phi0 * (alpha0 * s1.r);
        let phi1 = law.basis.eval(&Vector3::new(1.0, -0.5, 0.3));
        assert!((law.learned.net.w - w1).norm() < 1e-15);
        assert!((u1 - (s1.v - w1.dot(&phi1))).abs() < 1e-14);
        assert_eq!(law.learned.condition_violations, 0);
    }

    /// A fixed α with α‖φ‖² ≥ 1 is counted at every sample.
    #[test]
    fn violations_are_counted() {
        let mut law = OneLayerNn::<10, 11>::new(0.2, 5.0, 1, Rate::Fixed(1.0), None).unwrap();
        let g = TrackingGains {
            lambda1: 0.2,
            kv: 0.2,
        };
        for k in 0..5 {
            law.control(&g.sample([0.1 * k as f64, 0.0], 0.0, 0.0, 0.0));
        }
        assert_eq!(law.learned.condition_violations, 5);
    }
}
