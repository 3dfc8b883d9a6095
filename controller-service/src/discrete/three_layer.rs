//! Tables 7.3.1 and 7.3.2 (equation sheet, chapter 7 [rec; structure confirmed by the ch. 8
//! weight-error equations 8.4.66–8.4.69]): a three-layer NN f̂ = Ŵ3ᵀφ̂3 with every layer tuned,
//! φ̂1 = [1; x], φ̂2 = [1; σ(Ŵ1ᵀφ̂1)], φ̂3 = [1; σ(Ŵ2ᵀφ̂2)], ŷ_i = Ŵ_iᵀφ̂_i, in the discrete
//! tracking loop of §7.1.3 (u = x_2d(k+1) − f̂ + k_v r − λ1 e2):
//!
//! ```text
//! Ŵ_i(k+1) = Ŵ_i(k) − α_i φ̂_i [ŷ_i + B_i k_v r(k)]ᵀ − Γ_i ‖I − α_iφ̂_iφ̂_iᵀ‖ Ŵ_i(k)   i = 1, 2
//! Ŵ3(k+1)  = Ŵ3(k)  + α3 φ̂3 rᵀ(k+1)               − Γ3 ‖I − α3φ̂3φ̂3ᵀ‖ Ŵ3(k)
//! ```
//!
//! Table 7.3.1: Γ_i = 0 (PE needed); Table 7.3.2: 0 < Γ_i < 1. All three updates run at the
//! start of step k+1 on the forward pass of step k ([`crate::nets::discrete`]'s timing note).
//!
//! **State-dependent conditions** (sheet): α_i‖φ̂_i‖² < 2 (i = 1, 2), α3‖φ̂3‖² < 1 and
//! k_v² < 1 − α3‖φ̂3‖²; violating samples are counted (`condition_violations`).
//!
//! **Hazard: hidden-layer collapse** (sheet). The inner law contracts ŷ_i toward −B_i k_v r, so
//! with α_i‖φ̂_i‖² near its bound every hidden unit drifts to the same output (σ → ½) and the
//! net degenerates to a bias. Choice (scenarios): small fixed inner rates, 1e-5 — the sheet's
//! 1e-4 already contracts the layers within 5000 steps — and inner leakage 1e-6, so that the
//! random initial hidden layers survive; [`ThreeLayerNn::hidden_spread`] measures it and
//! `tests/tests/discrete_ch7_claims.rs` asserts it stays above a floor (and shows that the
//! sheet's values and projection-sized inner rates fall below it).

use crate::design_error::DesignError;
use crate::discrete::tracking::{DiscreteLaw, TrackingSample};
use crate::nets::discrete::{
    InnerLayerGains, LayerRates, LeakageNorm, Pending, Rate, ThreeLayerEval, ThreeLayerNet,
};
use nalgebra::{Vector1, Vector3};
use serde::{Deserialize, Serialize};
use shared_types::config::DiscreteThreeLayerConfig;

/// The forward pass of the 2-N-N-1 net.
pub type Eval<const N: usize, const P: usize> = ThreeLayerEval<3, N, P, N, P, 1>;

/// The mutable state of a [`ThreeLayerNn`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThreeLayerLearned<const N: usize, const P: usize> {
    pub net: ThreeLayerNet<3, N, P, N, P, 1>,
    /// The forward pass, r(k) and α_i(k) for the update at k + 1.
    pub pending: Option<Pending<Eval<N, P>>>,
    /// Samples where a state-dependent condition failed.
    pub condition_violations: u64,
}

/// Tables 7.3.1 / 7.3.2, 2-N-N-1 plus biases (`P = N + 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct ThreeLayerNn<const N: usize, const P: usize> {
    pub rates: [Rate; 3],
    pub gains: InnerLayerGains<N, N, 1>,
    /// None: Table 7.3.1; Some((Γ1, Γ2, Γ3), norm): Table 7.3.2.
    pub leakage: Option<([f64; 3], LeakageNorm)>,
    pub kv: f64,
    pub learned: ThreeLayerLearned<N, P>,
}

impl<const N: usize, const P: usize> ThreeLayerNn<N, P> {
    /// The law of a validated config (Table 7.3.2 if it has `gamma`).
    pub fn from_config(c: &DiscreteThreeLayerConfig) -> Result<Self, DesignError> {
        Ok(Self {
            rates: [
                (&c.rates[0]).into(),
                (&c.rates[1]).into(),
                (&c.rates[2]).into(),
            ],
            gains: InnerLayerGains::all_ones(c.b),
            leakage: c.gamma.map(|g| (g, c.norm.into())),
            kv: c.kv,
            learned: ThreeLayerLearned {
                net: ThreeLayerNet::random(c.w1_half_width, c.w2_half_width, c.seed)?,
                pending: None,
                condition_violations: 0,
            },
        })
    }

    /// The hidden-layer spread of the last sample's forward pass (0 before the first).
    pub fn hidden_spread(&self) -> f64 {
        self.learned.pending.map_or(0.0, |p| p.eval.hidden_spread())
    }
}

impl<const N: usize, const P: usize> DiscreteLaw for ThreeLayerNn<N, P> {
    type Learned = ThreeLayerLearned<N, P>;
    const NAMES: &'static [&'static str] =
        &["W1_norm", "W2_norm", "W3_norm", "condition_violations"];

    #[inline]
    fn control(&mut self, s: &TrackingSample) -> f64 {
        let l = &mut self.learned;
        if let Some(p) = &l.pending {
            l.net.update(
                &p.eval,
                &Vector1::new(p.r),
                &Vector1::new(s.r),
                self.kv,
                &self.gains,
                LayerRates(p.rates),
                self.leakage,
            );
        }
        // The forward pass at k goes straight into the pending slot (the update above was the
        // last reader of the pass at k − 1).
        let p = l.pending.get_or_insert_with(Pending::default);
        l.net
            .forward_into(&Vector3::new(1.0, s.x[0], s.x[1]), &mut p.eval);
        let sq = p.eval.sq;
        let alpha = [
            self.rates[0].alpha(sq[0]),
            self.rates[1].alpha(sq[1]),
            self.rates[2].alpha(sq[2]),
        ];
        let out_load = alpha[2] * sq[2];
        let ok = alpha[0] * sq[0] < 2.0
            && alpha[1] * sq[1] < 2.0
            && out_load < 1.0
            && self.kv * self.kv < 1.0 - out_load;
        if !ok {
            l.condition_violations += 1;
        }
        p.r = s.r;
        p.rates = alpha;
        s.v - p.eval.out[0]
    }
    fn values(&self, out: &mut [f64]) {
        let net = &self.learned.net;
        out[0] = net.w1.norm();
        out[1] = net.w2.norm();
        out[2] = net.w3.norm();
        out[3] = self.learned.condition_violations as f64;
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
}
