//! Tables 8.3.1 (PE, δ = ρ = 0) and 8.3.2 (no PE): one-layer f- and g-nets for the
//! chapter 8 controller ([`crate::discrete::feedback::controller`]), on one fixed random sigmoid basis
//! φ = φ_f = φ_g = [1; σ(V0ᵀ[1, x])] (the sheet's "ch. 7 fixed 40-unit random sigmoid basis").
//!
//! ```text
//! f̂ = Ŵ_fᵀφ(x(k)),   ĝ = Ŵ_gᵀφ(x(k))
//! Ŵ_f(k+1) = Ŵ_f + α φ(k) r(k+1)        − δ ‖I − α φφᵀ‖ Ŵ_f
//! Ŵ_g(k+1) = Ŵ_g + β ψ(k) r(k+1) − ρ ‖I − β ψψᵀ‖ Ŵ_g,  ψ = φ(k) u_c(k)   if I(k) = 1,   Ŵ_g   if I(k) = 0
//! α = ξ_f/(ζ_f + ‖φ‖²),   β = ξ_g/(ζ_g + ‖ψ‖²)                                  [book: 8.3.2; rec: rates]
//! ```
//!
//! Both leakage norms are taken on the regressor their net's rate is normalised on (φ for the
//! f-net, ψ = φu_c for the g-net), so α‖φ‖² < ξ_f and β‖ψ‖² < ξ_g and the induced 2-norms are 1;
//! `g_leakage_regressor = "phi"` takes the g-net's on φ instead
//! ([`crate::nets::discrete::LeakageRegressor`]).
//!
//! Initial weights **\[rec\]**: Ŵ_f(0) = 0, Ŵ_g(0) = [g_init, 0, …, 0] (the bias weight, so
//! ĝ(x) = g_init ≥ g_low everywhere at k = 0; the sheet's 1.5).

use crate::design_error::DesignError;
use crate::discrete::feedback::controller::{FbLeakage, FbNets, NetOutputs};
use crate::discrete::feedback::switching::{project_ceiling, project_floor, UpdateConditions};
use crate::nets::discrete::{
    Leakage, LeakageRegressor, OneLayerNet, RandomSigmoidBasis, Rate, Regressor,
};
use nalgebra::{Vector1, Vector3};
use serde::{Deserialize, Serialize};

/// φ(k) with f̂ and ĝ.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct OneLayerEval<const NP: usize> {
    /// φ(k) and ‖φ(k)‖² (used by the rates, the conditions and the leakage).
    pub regressor: Regressor<NP>,
    pub f_hat: f64,
    pub g_hat: f64,
}

/// The tuned weights Ŵ_f, Ŵ_g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OneLayerWeights<const NP: usize> {
    pub f: OneLayerNet<NP, 1>,
    pub g: OneLayerNet<NP, 1>,
}

/// The one-layer f- and g-nets of Tables 8.3.1/8.3.2 (`NH` hidden units, `NP = NH + 1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneLayerFbNets<const NH: usize, const NP: usize> {
    /// The fixed basis (never tuned).
    pub basis: RandomSigmoidBasis<3, NH, NP>,
    pub weights: OneLayerWeights<NP>,
    /// α (projection).
    pub rate_f: Rate,
    /// β (projection on ‖φ u_c‖²).
    pub rate_g: Rate,
    /// Ŵ_g before the floor projection of the last control, if it moved Ŵ_g (read-only for the
    /// §8.5 passivity monitor: never read by the law, not part of the saved state).
    pub g_unprojected: Option<OneLayerNet<NP, 1>>,
}

impl<const NH: usize, const NP: usize> OneLayerFbNets<NH, NP> {
    /// V0 ~ U(±`v0_half_width`) from `seed`, Ŵ_f(0) = 0, ĝ(0) = `g_init`.
    pub fn new(
        v0_half_width: f64,
        seed: u64,
        g_init: f64,
        rate_f: Rate,
        rate_g: Rate,
    ) -> Result<Self, DesignError> {
        let basis = RandomSigmoidBasis::new(v0_half_width, seed)?;
        let mut g = OneLayerNet::zero();
        g.w[0] = g_init;
        Ok(Self {
            basis,
            weights: OneLayerWeights {
                f: OneLayerNet::zero(),
                g,
            },
            rate_f,
            rate_g,
            g_unprojected: None,
        })
    }
}

/// The leakage of one net, if the table has it, with the regressor its norm is taken on (the
/// f-net's is always φ).
fn leak(l: Option<&FbLeakage>, of_g: bool) -> Option<(Leakage, LeakageRegressor)> {
    l.map(|l| {
        (
            Leakage {
                gamma: if of_g { l.rho[2] } else { l.delta[2] },
                norm: l.norm,
            },
            if of_g {
                l.g_regressor
            } else {
                LeakageRegressor::Phi
            },
        )
    })
}

impl<const NH: usize, const NP: usize> FbNets for OneLayerFbNets<NH, NP> {
    type Eval = OneLayerEval<NP>;
    type Weights = OneLayerWeights<NP>;

    #[inline]
    fn forward_into(&self, x: [f64; 2], e: &mut OneLayerEval<NP>) {
        self.basis
            .regressor_into(&Vector3::new(1.0, x[0], x[1]), &mut e.regressor);
        let phi = &e.regressor.phi;
        e.f_hat = self.weights.f.output(phi)[0];
        e.g_hat = self.weights.g.output(phi)[0];
    }

    #[inline]
    fn outputs(e: &OneLayerEval<NP>) -> NetOutputs {
        NetOutputs {
            f_hat: e.f_hat,
            g_hat: e.g_hat,
        }
    }

    #[inline]
    fn project_g_floor(&mut self, e: &mut OneLayerEval<NP>, floor: f64) {
        let phi = &e.regressor.phi;
        let before = self.weights.g;
        self.g_unprojected = None;
        if project_floor(self.weights.g.w.as_mut_slice(), phi.as_slice(), floor) {
            e.g_hat = self.weights.g.output(phi)[0];
            self.g_unprojected = Some(before);
        }
    }

    fn project_g_ceiling(&mut self, e: &mut OneLayerEval<NP>, ceiling: f64, after_floor: bool) {
        let phi = &e.regressor.phi;
        let before = self.weights.g;
        if !after_floor {
            self.g_unprojected = None;
        }
        if project_ceiling(self.weights.g.w.as_mut_slice(), phi.as_slice(), ceiling) {
            e.g_hat = self.weights.g.output(phi)[0];
            // The weights before every projection of this control (the floor's, if it acted).
            self.g_unprojected.get_or_insert(before);
        }
    }

    #[inline]
    fn rates(&self, e: &OneLayerEval<NP>, u_c: f64) -> ([f64; 3], [f64; 3]) {
        let phi_sq = e.regressor.norm_sq;
        let alpha = self.rate_f.alpha(phi_sq);
        // ĝ = 0 exactly (u_c = ±∞) happens only with I = 0, when the g-net is not updated.
        let beta = if u_c.is_finite() {
            self.rate_g.alpha(phi_sq * u_c * u_c)
        } else {
            0.0
        };
        ([0.0, 0.0, alpha], [0.0, 0.0, beta])
    }

    #[inline]
    fn conditions(
        &self,
        e: &OneLayerEval<NP>,
        rates: &([f64; 3], [f64; 3]),
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    ) -> (UpdateConditions, [f64; 4]) {
        let phi_sq = e.regressor.norm_sq;
        let (alpha, beta) = (rates.0[2], rates.1[2]);
        let (delta, rho, norm, g_regressor) = leakage
            .map_or((0.0, 0.0, Default::default(), Default::default()), |l| {
                (l.delta[2], l.rho[2], l.norm, l.g_regressor)
            });
        let c = UpdateConditions {
            alpha_phi_f: alpha * phi_sq,
            beta_phi_g_uc: if indicator {
                beta * phi_sq * u_c * u_c
            } else {
                0.0
            },
            delta_term: delta * norm.of(alpha * phi_sq, NP),
            rho_term: if indicator {
                rho * norm.of(g_regressor.beta_psi_sq(beta, phi_sq, u_c), NP)
            } else {
                0.0
            },
        };
        (c, [0.0; 4])
    }

    #[inline]
    fn update(
        &mut self,
        e: &OneLayerEval<NP>,
        rates: &([f64; 3], [f64; 3]),
        _r_k: f64,
        r_next: f64,
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    ) {
        self.weights.f.delta_update(
            &e.regressor,
            &Vector1::new(r_next),
            rates.0[2],
            leak(leakage, false).map(|(l, _)| l),
        );
        if indicator {
            let beta = rates.1[2];
            let keep = leak(leakage, true).map_or(1.0, |(l, regressor)| {
                let beta_psi_sq = regressor.beta_psi_sq(beta, e.regressor.norm_sq, u_c);
                l.norm.keep(l.gamma, beta_psi_sq, NP)
            });
            self.weights
                .g
                .tune(&e.regressor.phi, &Vector1::new(u_c * r_next), beta, keep);
        }
    }

    fn norms(&self) -> (f64, f64) {
        (self.weights.f.w.norm(), self.weights.g.w.norm())
    }

    fn weights(&self) -> OneLayerWeights<NP> {
        self.weights
    }

    fn set_weights(&mut self, w: OneLayerWeights<NP>) {
        self.weights = w;
    }

    fn f_net_view<'a>(&'a self, e: &'a OneLayerEval<NP>) -> Option<(&'a [f64], &'a [f64])> {
        Some((self.weights.f.w.as_slice(), e.regressor.phi.as_slice()))
    }

    fn g_net_view(&self) -> Option<(&[f64], Option<&[f64]>)> {
        Some((
            self.weights.g.w.as_slice(),
            self.g_unprojected.as_ref().map(|g| g.w.as_slice()),
        ))
    }
}
