//! Tables 8.4.1 (PE, δ_if = ρ_ig = 0) and 8.4.2 (no PE): three-layer f- and g-nets 2-N-N-1
//! (plus biases) for the chapter 8 controller ([`crate::discrete::feedback::controller`]), each tuned by the
//! chapter 7 three-layer law ([`crate::nets::discrete::ThreeLayerNet::update`]; structure per the
//! weight-error eqs. 8.4.66–8.4.69 [book]):
//!
//! ```text
//! f-net:  Ŵ_if(k+1) = Ŵ_if − α_if φ̂_if [ŷ_if + B_i k_v r(k)]ᵀ − δ_if ‖I − α_if φ̂_ifφ̂_ifᵀ‖ Ŵ_if   (i = 1, 2)
//!         Ŵ_3f(k+1) = Ŵ_3f + α_3f φ̂_3f r(k+1)              − δ_3f ‖·‖ Ŵ_3f
//! g-net (only when I(k) = 1; frozen otherwise):
//!         Ŵ_ig(k+1) = Ŵ_ig − β_ig φ̂_ig [ŷ_ig + B_i k_v r(k)]ᵀ − ρ_ig ‖·‖ Ŵ_ig                    (i = 1, 2)
//!         Ŵ_3g(k+1) = Ŵ_3g + β_3g φ̂_3g u_c(k) r(k+1)        − ρ_3g ‖·‖ Ŵ_3g
//! α_3f = ξ_f/(ζ + ‖φ̂_3f‖²),  β_3g = ξ_g/(ζ + ‖φ̂_3g‖² u_c²);  inner rates fixed (the sheet's 1e-4)
//! ```
//!
//! The output layer's g-net leakage norm ‖I − β_3g ψψᵀ‖ is taken on its regressor ψ = φ̂_3g u_c
//! (the one β_3g is normalised on: β_3g‖ψ‖² < ξ_g, the induced 2-norm is 1) by default, on φ̂_3g
//! with `g_leakage_regressor = "phi"`; the inner layers' regressors φ̂_1g, φ̂_2g carry no u_c.
//!
//! Conditions (8.4.58–65): β_3g‖φ̂_3g u_c‖² < 1, α_3f‖φ̂_3f‖² < 1 and η + max(P1, P3, P4) < 1 on
//! the output layers **\[rec\]** (η = α_3f‖φ̂_3f‖² + β_3g‖φ̂_3g u_c‖²), plus the inner-layer
//! α_if‖φ̂_if‖² < 2, β_ig‖φ̂_ig‖² < 2, each counted per sample.
//!
//! Initial weights **\[rec\]**: Ŵ_1 ~ U(±5), Ŵ_2 ~ U(±1) (f-net from `seed`, g-net from
//! `seed + 1`), Ŵ_3f(0) = 0, Ŵ_3g(0) = [g_init, 0, …] (ĝ(x) = g_init at k = 0).

use crate::design_error::DesignError;
use crate::discrete::feedback::controller::{FbLeakage, FbNets, NetOutputs};
use crate::discrete::feedback::switching::{project_ceiling, project_floor, UpdateConditions};
use crate::nets::discrete::{InnerLayerGains, LayerRates, Rate, ThreeLayerEval, ThreeLayerNet};
use nalgebra::{Vector1, Vector3};
use serde::{Deserialize, Serialize};

/// One net 2-NH-NH-1 with biases (`NP = NH + 1`).
pub type FbNet<const NH: usize, const NP: usize> = ThreeLayerNet<3, NH, NP, NH, NP, 1>;
/// One forward pass of an [`FbNet`].
pub type FbNetEval<const NH: usize, const NP: usize> = ThreeLayerEval<3, NH, NP, NH, NP, 1>;

/// Both forward passes at x(k).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MultilayerEval<const NH: usize, const NP: usize> {
    pub f: FbNetEval<NH, NP>,
    pub g: FbNetEval<NH, NP>,
}

/// The tuned weights of both nets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MultilayerWeights<const NH: usize, const NP: usize> {
    pub f: FbNet<NH, NP>,
    pub g: FbNet<NH, NP>,
}

/// The three-layer f- and g-nets of Tables 8.4.1/8.4.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultilayerFbNets<const NH: usize, const NP: usize> {
    pub weights: MultilayerWeights<NH, NP>,
    /// α_1f, α_2f, α_3f.
    pub rates_f: [Rate; 3],
    /// β_1g, β_2g, β_3g (β_3g on ‖φ̂_3g u_c‖²).
    pub rates_g: [Rate; 3],
    /// B_1, B_2 of both nets.
    pub gains: InnerLayerGains<NH, NH, 1>,
    /// k_v of the inner-layer law.
    pub kv: f64,
}

impl<const NH: usize, const NP: usize> MultilayerFbNets<NH, NP> {
    /// Random inner layers (see the module docs), Ŵ_3f(0) = 0, ĝ(0) = `g_init`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        w_half_widths: [f64; 2],
        seed: u64,
        g_init: f64,
        rates_f: [Rate; 3],
        rates_g: [Rate; 3],
        b: [f64; 2],
        kv: f64,
    ) -> Result<Self, DesignError> {
        let f = FbNet::random(w_half_widths[0], w_half_widths[1], seed)?;
        let mut g = FbNet::random(w_half_widths[0], w_half_widths[1], seed.wrapping_add(1))?;
        g.w3[0] = g_init;
        Ok(Self {
            weights: MultilayerWeights { f, g },
            rates_f,
            rates_g,
            gains: InnerLayerGains::all_ones(b),
            kv,
        })
    }
}

impl<const NH: usize, const NP: usize> FbNets for MultilayerFbNets<NH, NP> {
    type Eval = MultilayerEval<NH, NP>;
    type Weights = MultilayerWeights<NH, NP>;

    #[inline]
    fn forward_into(&self, x: [f64; 2], e: &mut MultilayerEval<NH, NP>) {
        let phi1 = Vector3::new(1.0, x[0], x[1]);
        self.weights.f.forward_into(&phi1, &mut e.f);
        self.weights.g.forward_into(&phi1, &mut e.g);
    }

    #[inline]
    fn outputs(e: &MultilayerEval<NH, NP>) -> NetOutputs {
        NetOutputs {
            f_hat: e.f.out[0],
            g_hat: e.g.out[0],
        }
    }

    #[inline]
    fn project_g_floor(&mut self, e: &mut MultilayerEval<NH, NP>, floor: f64) {
        // ĝ is linear in the output layer Ŵ_3g: the projection there is exact.
        if project_floor(self.weights.g.w3.as_mut_slice(), e.g.phi3.as_slice(), floor) {
            e.g.out = self.weights.g.w3.tr_mul(&e.g.phi3);
        }
    }

    fn project_g_ceiling(
        &mut self,
        e: &mut MultilayerEval<NH, NP>,
        ceiling: f64,
        _after_floor: bool,
    ) {
        if project_ceiling(
            self.weights.g.w3.as_mut_slice(),
            e.g.phi3.as_slice(),
            ceiling,
        ) {
            e.g.out = self.weights.g.w3.tr_mul(&e.g.phi3);
        }
    }

    #[inline]
    fn rates(&self, e: &MultilayerEval<NH, NP>, u_c: f64) -> ([f64; 3], [f64; 3]) {
        let (f_sq, g_sq) = (e.f.sq, e.g.sq);
        let f = [
            self.rates_f[0].alpha(f_sq[0]),
            self.rates_f[1].alpha(f_sq[1]),
            self.rates_f[2].alpha(f_sq[2]),
        ];
        let g3 = if u_c.is_finite() {
            self.rates_g[2].alpha(g_sq[2] * u_c * u_c)
        } else {
            0.0
        };
        let g = [
            self.rates_g[0].alpha(g_sq[0]),
            self.rates_g[1].alpha(g_sq[1]),
            g3,
        ];
        (f, g)
    }

    #[inline]
    fn conditions(
        &self,
        e: &MultilayerEval<NH, NP>,
        (a, b): &([f64; 3], [f64; 3]),
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    ) -> (UpdateConditions, [f64; 4]) {
        let on = |v: f64| if indicator { v } else { 0.0 };
        let (f_sq, g_sq) = (e.f.sq, e.g.sq);
        let (f3, g3) = (f_sq[2], g_sq[2]);
        let (delta, rho, norm, g_regressor) = leakage
            .map_or((0.0, 0.0, Default::default(), Default::default()), |l| {
                (l.delta[2], l.rho[2], l.norm, l.g_regressor)
            });
        let c = UpdateConditions {
            alpha_phi_f: a[2] * f3,
            beta_phi_g_uc: on(b[2] * g3 * u_c * u_c),
            delta_term: delta * norm.of(a[2] * f3, NP),
            rho_term: on(rho * norm.of(g_regressor.beta_psi_sq(b[2], g3, u_c), NP)),
        };
        let inner = [
            a[0] * f_sq[0],
            a[1] * f_sq[1],
            on(b[0] * g_sq[0]),
            on(b[1] * g_sq[1]),
        ];
        (c, inner)
    }

    #[inline]
    fn update(
        &mut self,
        e: &MultilayerEval<NH, NP>,
        (a, b): &([f64; 3], [f64; 3]),
        r_k: f64,
        r_next: f64,
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    ) {
        let r_k = Vector1::new(r_k);
        self.weights.f.update(
            &e.f,
            &r_k,
            &Vector1::new(r_next),
            self.kv,
            &self.gains,
            LayerRates(*a),
            leakage.map(|l| (l.delta, l.norm)),
        );
        if indicator {
            self.weights.g.update_scaled(
                &e.g,
                &r_k,
                &Vector1::new(u_c * r_next),
                self.kv,
                &self.gains,
                LayerRates(*b),
                leakage.map(|l| (l.rho, l.norm)),
                leakage.map_or(1.0, |l| l.g_regressor.scale_sq(u_c)),
            );
        }
    }

    fn norms(&self) -> (f64, f64) {
        let n = |net: &FbNet<NH, NP>| {
            (net.w1.norm_squared() + net.w2.norm_squared() + net.w3.norm_squared()).sqrt()
        };
        (n(&self.weights.f), n(&self.weights.g))
    }

    fn weights(&self) -> MultilayerWeights<NH, NP> {
        self.weights
    }

    fn set_weights(&mut self, w: MultilayerWeights<NH, NP>) {
        self.weights = w;
    }
}
