//! Two-layer NN controller of section 4.3 (Tables 4.3.1, 4.3.2, 4.3.3).
//!
//! NN input `x = [1, eᵀ, ėᵀ, q_dᵀ, q̇_dᵀ, q̈_dᵀ]ᵀ` (n_in = 11; the leading 1 carries the hidden
//! thresholds), L sigmoid hidden neurons, `σ̄ = [1; σ(Vᵀx)]` (the 1 carries the output
//! thresholds), `σ̂' = [0; diag(σ(1 − σ))]`. V is n_in × L, W is (L+1) × 2.
//!
//! ```text
//! τ = Wᵀ σ̄ + Kv r − v,   v = −Kz (‖Z‖_F + Z_B) r,   ‖Z‖_F² = ‖W‖_F² + ‖V‖_F²
//! ```
//!
//! Tuning laws (F = f I, G = g I):
//! * Table 4.3.1, ideal case — a **reconstruction** in the equation sheet ([rec]), so the W law
//!   is an option ([`IdealWLaw`]): `Ẇ = F σ̄ rᵀ` (sheet) or `Ẇ = F (σ̄ − σ̂'Vᵀx) rᵀ`
//!   (Taylor-corrected); `V̇ = G x (σ̂'ᵀ W r)ᵀ`; v = 0 (Kz is ignored).
//! * Table 4.3.2, augmented backprop:
//!   `Ẇ = F σ̄ rᵀ − F σ̂' Vᵀx rᵀ − κ F ‖r‖ W`, `V̇ = G x (σ̂'ᵀ W r)ᵀ − κ G ‖r‖ V`.
//! * Table 4.3.3, augmented Hebbian ([rec]): `Ẇ = F σ̄ rᵀ − κ F ‖r‖ W`,
//!   `V̇ = G ‖r‖ x σᵀ − κ G ‖r‖ V` (σ without the leading 1).
//!
//! Weights live in statically sized matrices of [`MAX_HIDDEN`] neurons; only the first L are
//! used, so a step allocates nothing. The derivatives are formed in [`advance`] from the values
//! cached by [`torque`] at t_k (the sampled-data contract): both laws use W_k and V_k.
//!
//! [`advance`]: ArmControlLaw::advance
//! [`torque`]: ArmControlLaw::torque

use crate::arm::filtered_error::filtered_error;
use crate::arm::law::ArmControlLaw;
use crate::arm::law::ArmSample;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use shared_types::config::{IdealWLaw, TwoLayerTuning, WeightInit, MAX_HIDDEN};
use shared_types::rng::SplitMix64;
use shared_types::Vec2;

/// Inputs of the net: 1 + 5·(2 joints).
pub const N_IN: usize = 11;
/// Rows of W: MAX_HIDDEN + 1 (the output-threshold row).
pub const W_ROWS: usize = MAX_HIDDEN + 1;

pub type InputVec = SVector<f64, N_IN>;
pub type HiddenVec = SVector<f64, MAX_HIDDEN>;
pub type VMatrix = SMatrix<f64, N_IN, MAX_HIDDEN>;
pub type WMatrix = SMatrix<f64, W_ROWS, 2>;

/// The logistic sigmoid σ(z) = 1 / (1 + e^{−z}).
#[inline]
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// The NN input vector x of the sample (with the leading 1).
#[inline]
pub fn nn_input(s: &ArmSample) -> InputVec {
    let e = s.e();
    let de = s.de();
    InputVec::from([
        1.0, e[0], e[1], de[0], de[1], s.qd[0], s.qd[1], s.dqd[0], s.dqd[1], s.ddqd[0], s.ddqd[1],
    ])
}

/// Scalar gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwoLayerGains {
    pub kv: f64,
    pub lambda: f64,
    /// F = f I.
    pub f: f64,
    /// G = g I.
    pub g: f64,
    pub kappa: f64,
    pub kz: f64,
    /// Z_B, the bound on the ideal weights.
    pub zb: f64,
}

impl TwoLayerGains {
    /// Ex 4.3.1's gains (scenarios/ex4_3_1_two_layer_nn.toml), for benches and tests.
    pub const EX_4_3_1: TwoLayerGains = TwoLayerGains {
        kv: 20.0,
        lambda: 5.0,
        f: 10.0,
        g: 10.0,
        kappa: 0.01,
        kz: 0.1,
        zb: 10.0,
    };
}

/// How V(0) is chosen (W(0) = 0 always, so the PD loop stabilises first).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum InitialWeights {
    /// V(0)[i][j] = 0.1·sin(1 + i + n_in·j).
    Deterministic,
    /// V(0) uniform in ±scale from a seeded SplitMix64.
    Random { seed: u64, scale: f64 },
}

impl InitialWeights {
    pub fn from_config(init: WeightInit, seed: u64, scale: f64) -> Self {
        match init {
            WeightInit::Deterministic => InitialWeights::Deterministic,
            WeightInit::Random => InitialWeights::Random { seed, scale },
        }
    }

    /// V(0) for `hidden` neurons (columns beyond `hidden` are zero).
    pub fn v0(&self, hidden: usize) -> VMatrix {
        let mut v = VMatrix::zeros();
        match *self {
            InitialWeights::Deterministic => {
                for j in 0..hidden {
                    for i in 0..N_IN {
                        v[(i, j)] = 0.1 * (1.0 + i as f64 + (N_IN * j) as f64).sin();
                    }
                }
            }
            InitialWeights::Random { seed, scale } => {
                let mut rng = SplitMix64::new(seed);
                for j in 0..hidden {
                    for i in 0..N_IN {
                        v[(i, j)] = rng.uniform(-scale, scale);
                    }
                }
            }
        }
        v
    }
}

/// Values of the sample at t_k that the tuning laws need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Cache {
    x: InputVec,
    /// z = Vᵀx.
    z: HiddenVec,
    /// σ(z).
    sigma: HiddenVec,
    r: Vec2,
    r_norm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwoLayerNn {
    pub gains: TwoLayerGains,
    pub hidden: usize,
    pub tuning: TwoLayerTuning,
    pub ideal_w_law: IdealWLaw,
    /// Input-to-hidden weights (first `hidden` columns used).
    v: VMatrix,
    /// Hidden-to-output weights (first `hidden + 1` rows used; row 0 the thresholds).
    w: WMatrix,
    cache: Cache,
    /// (‖W‖_F, ‖V‖_F) of the weights above, formed where they change ([`advance`], a
    /// restore): the torque's robust term and `state_values` read them, so the 132-term sums
    /// are off the path from x_k to τ_k (and formed once per step instead of twice). The same
    /// sums of the same weights, so every value is the same bit for bit.
    ///
    /// [`advance`]: ArmControlLaw::advance
    norms: (f64, f64),
}

impl TwoLayerNn {
    /// `hidden` must be in 1..=MAX_HIDDEN (the scenario validation checks it).
    pub fn new(
        gains: TwoLayerGains,
        hidden: usize,
        tuning: TwoLayerTuning,
        ideal_w_law: IdealWLaw,
        init: InitialWeights,
    ) -> Self {
        let hidden = hidden.clamp(1, MAX_HIDDEN);
        let mut nn = Self {
            gains,
            hidden,
            tuning,
            ideal_w_law,
            v: init.v0(hidden),
            w: WMatrix::zeros(),
            cache: Cache {
                x: InputVec::zeros(),
                z: HiddenVec::zeros(),
                sigma: HiddenVec::zeros(),
                r: Vec2::zeros(),
                r_norm: 0.0,
            },
            norms: (0.0, 0.0),
        };
        nn.keep_norms();
        nn
    }

    /// Input-to-hidden weights V (first `hidden` columns used).
    pub fn v(&self) -> &VMatrix {
        &self.v
    }

    /// Hidden-to-output weights W (first `hidden + 1` rows used; row 0 the thresholds).
    pub fn w(&self) -> &WMatrix {
        &self.w
    }

    /// Sets both weight matrices (a test's or a tool's chosen weights).
    pub fn set_weights(&mut self, v: VMatrix, w: WMatrix) {
        self.v = v;
        self.w = w;
        self.keep_norms();
    }

    /// ‖W‖_F over the used rows.
    #[inline]
    pub fn w_norm(&self) -> f64 {
        self.norms.0
    }

    /// ‖V‖_F over the used columns.
    #[inline]
    pub fn v_norm(&self) -> f64 {
        self.norms.1
    }

    /// Forms the kept norms of the weights as they now are (wherever the weights change).
    fn keep_norms(&mut self) {
        self.norms = (self.sum_w_norm(), self.sum_v_norm());
    }

    fn sum_w_norm(&self) -> f64 {
        let mut s = 0.0;
        for c in 0..2 {
            for i in 0..=self.hidden {
                s += self.w[(i, c)] * self.w[(i, c)];
            }
        }
        s.sqrt()
    }

    fn sum_v_norm(&self) -> f64 {
        let mut s = 0.0;
        for j in 0..self.hidden {
            for i in 0..N_IN {
                s += self.v[(i, j)] * self.v[(i, j)];
            }
        }
        s.sqrt()
    }

    /// The NN output Wᵀσ̄ for the cached hidden activations.
    #[inline]
    fn output(&self) -> Vec2 {
        let l = self.hidden;
        let mut y = Vec2::new(self.w[(0, 0)], self.w[(0, 1)]);
        for j in 0..l {
            let s = self.cache.sigma[j];
            y[0] += self.w[(j + 1, 0)] * s;
            y[1] += self.w[(j + 1, 1)] * s;
        }
        y
    }
}

impl ArmControlLaw for TwoLayerNn {
    #[inline]
    fn torque(&mut self, s: &ArmSample) -> Vec2 {
        let g = self.gains;
        let r = filtered_error(s, g.lambda);
        let x = nn_input(s);
        let l = self.hidden;
        for j in 0..l {
            let zj = self.v.fixed_view::<N_IN, 1>(0, j).dot(&x);
            self.cache.z[j] = zj;
            self.cache.sigma[j] = sigmoid(zj);
        }
        self.cache.x = x;
        self.cache.r = r;
        self.cache.r_norm = r.norm();
        let mut tau = self.output() + r * g.kv;
        if self.tuning != TwoLayerTuning::Ideal {
            // −v = Kz (‖Z‖_F + Z_B) r
            let z_norm = (self.w_norm().powi(2) + self.v_norm().powi(2)).sqrt();
            tau += r * (g.kz * (z_norm + g.zb));
        }
        tau
    }

    fn advance(&mut self, h: f64) {
        let g = self.gains;
        let l = self.hidden;
        let Cache {
            x,
            z,
            sigma,
            r,
            r_norm,
        } = &self.cache;
        let (r, r_norm) = (*r, *r_norm);
        let (kappa_w, kappa_v) = match self.tuning {
            TwoLayerTuning::Ideal => (0.0, 0.0),
            _ => (g.kappa * r_norm, g.kappa * r_norm),
        };
        // V law first: it needs W_k r.
        match self.tuning {
            TwoLayerTuning::Ideal | TwoLayerTuning::AugmentedBackprop => {
                for j in 0..l {
                    let sj = sigma[j];
                    let wr = self.w[(j + 1, 0)] * r[0] + self.w[(j + 1, 1)] * r[1];
                    // (σ̂'ᵀ W r)_j = σ_j (1 − σ_j) (W r)_{j+1}
                    let back = sj * (1.0 - sj) * wr;
                    for i in 0..N_IN {
                        let vij = self.v[(i, j)];
                        self.v[(i, j)] = vij + h * g.g * (x[i] * back - kappa_v * vij);
                    }
                }
            }
            TwoLayerTuning::Hebbian => {
                for j in 0..l {
                    let sj = sigma[j];
                    for i in 0..N_IN {
                        let vij = self.v[(i, j)];
                        self.v[(i, j)] = vij + h * g.g * r_norm * (x[i] * sj - g.kappa * vij);
                    }
                }
            }
        }
        // W law. Row 0 (thresholds): σ̄_0 = 1, σ̂' row 0 = 0.
        let taylor = match self.tuning {
            TwoLayerTuning::AugmentedBackprop => true,
            TwoLayerTuning::Ideal => self.ideal_w_law == IdealWLaw::TaylorCorrected,
            TwoLayerTuning::Hebbian => false,
        };
        for i in 0..=l {
            let a = if i == 0 {
                1.0
            } else {
                let sj = sigma[i - 1];
                if taylor {
                    sj - sj * (1.0 - sj) * z[i - 1]
                } else {
                    sj
                }
            };
            for c in 0..2 {
                let wic = self.w[(i, c)];
                self.w[(i, c)] = wic + h * g.f * (a * r[c] - kappa_w * wic);
            }
        }
        self.keep_norms();
    }

    fn r_norm(&self) -> f64 {
        self.cache.r_norm
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["W_norm", "V_norm"]
    }

    fn state_values(&self, out: &mut [f64]) {
        out[0] = self.w_norm();
        out[1] = self.v_norm();
    }
}

/// Table 4.3.1 / 4.3.2 / 4.3.3 from its validated config; a hidden size outside
/// 1..=[`MAX_HIDDEN`] is an error (never silently clamped).
impl TryFrom<&shared_types::config::TwoLayerNnConfig> for TwoLayerNn {
    type Error = crate::build_error::BuildError;
    fn try_from(c: &shared_types::config::TwoLayerNnConfig) -> Result<Self, Self::Error> {
        if !(1..=MAX_HIDDEN).contains(&c.hidden) {
            return Err(crate::build_error::BuildError::Hidden {
                hidden: c.hidden,
                supported: format!("1..={MAX_HIDDEN}"),
            });
        }
        Ok(TwoLayerNn::new(
            TwoLayerGains {
                kv: c.kv,
                lambda: c.lambda,
                f: c.f,
                g: c.g,
                kappa: c.kappa,
                kz: c.kz,
                zb: c.zb,
            },
            c.hidden,
            c.tuning,
            c.ideal_w_law,
            InitialWeights::from_config(c.init, c.seed, c.init_scale),
        ))
    }
}

/// The mutable state of [`TwoLayerNn`] (see [`crate::saved_state`]): the weights and the sample
/// stored for `advance`. The sizes are the design's: unused rows and columns stay as they are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwoLayerLearned {
    v: VMatrix,
    w: WMatrix,
    cache: Cache,
}

impl TwoLayerNn {
    pub(crate) fn learned(&self) -> TwoLayerLearned {
        TwoLayerLearned {
            v: self.v,
            w: self.w,
            cache: self.cache.clone(),
        }
    }
    pub(crate) fn set_learned(&mut self, s: TwoLayerLearned) {
        self.v = s.v;
        self.w = s.w;
        self.cache = s.cache;
        self.keep_norms();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::config::{IdealWLaw, TwoLayerTuning};

    /// The kept norms are the sums over the weights as they are, bit for bit, after steps of
    /// every tuning law, a restore and a set.
    #[test]
    fn kept_norms_are_the_weights_norms() {
        let gains = TwoLayerGains::EX_4_3_1;
        let fresh = |nn: &TwoLayerNn| (nn.sum_w_norm().to_bits(), nn.sum_v_norm().to_bits());
        let kept = |nn: &TwoLayerNn| (nn.w_norm().to_bits(), nn.v_norm().to_bits());
        for tuning in [
            TwoLayerTuning::Ideal,
            TwoLayerTuning::AugmentedBackprop,
            TwoLayerTuning::Hebbian,
        ] {
            let init = InitialWeights::Random {
                seed: 7,
                scale: 0.3,
            };
            let mut nn = TwoLayerNn::new(gains, 10, tuning, IdealWLaw::Sheet, init);
            assert_eq!(kept(&nn), fresh(&nn));
            for k in 0..500 {
                let t = k as f64 * 1e-3;
                let s = ArmSample {
                    q: Vec2::new(0.2 * t.sin(), 0.1),
                    dq: Vec2::new(0.2 * t.cos(), 0.0),
                    qd: Vec2::new(t.sin(), t.cos()),
                    dqd: Vec2::new(t.cos(), -t.sin()),
                    ddqd: Vec2::new(-t.sin(), -t.cos()),
                };
                nn.torque(&s);
                nn.advance(1e-3);
                assert_eq!(kept(&nn), fresh(&nn), "{tuning:?}, k = {k}");
            }
            assert!(nn.w_norm() > 0.0, "{tuning:?}: W moved");
            let saved = nn.learned();
            let mut other = TwoLayerNn::new(gains, 10, tuning, IdealWLaw::Sheet, init);
            other.set_learned(saved);
            assert_eq!(kept(&other), kept(&nn));
            other.set_weights(VMatrix::from_element(0.5), WMatrix::from_element(-0.25));
            assert_eq!(kept(&other), fresh(&other));
        }
    }
}
