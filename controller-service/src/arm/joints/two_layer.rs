//! Two-layer NN controller of section 4.3 (Tables 4.3.1, 4.3.2, 4.3.3) on an n-joint arm.
//!
//! NN input `x = [1, eᵀ, ėᵀ, q_dᵀ, q̇_dᵀ, q̈_dᵀ]ᵀ` of n_in = 1 + 5n entries (the leading 1 carries
//! the hidden thresholds), L sigmoid hidden neurons, `σ̄ = [1; σ(Vᵀx)]`,
//! `σ̂' = [0; diag(σ(1 − σ))]`; V is n_in × L, W is (L+1) × n (equation sheet, chapter 4):
//!
//! ```text
//! τ = Wᵀ σ̄ + Kv r − v,   v = −Kz (‖Z‖_F + Z_B) r,   ‖Z‖_F² = ‖W‖_F² + ‖V‖_F²
//! Table 4.3.1 (ideal, [rec]): Ẇ = F σ̄ rᵀ (or F (σ̄ − σ̂'Vᵀx) rᵀ), V̇ = G x (σ̂'ᵀ W r)ᵀ, v = 0
//! Table 4.3.2:  Ẇ = F σ̄ rᵀ − F σ̂' Vᵀx rᵀ − κ F ‖r‖ W,   V̇ = G x (σ̂'ᵀ W r)ᵀ − κ G ‖r‖ V
//! Table 4.3.3 ([rec]): Ẇ = F σ̄ rᵀ − κ F ‖r‖ W,   V̇ = G ‖r‖ x σᵀ − κ G ‖r‖ V
//! ```
//!
//! The formulas, the initial weights (V(0) = 0.1·sin(1 + i + n_in·j) or seeded uniform, W(0) = 0)
//! and the order of the updates are those of the two-link law
//! ([`crate::arm::nn::two_layer`]); for n = 2 the two agree to rounding (a URDF of the book's
//! arm reproduces the closed-form Ex 4.3.1 run to 1e-9, tested). ‖W‖_F and ‖V‖_F are summed in
//! the forward pass that reads the weights anyway, so a step reads every weight twice (forward
//! pass, update), and the sums run in four interleaved lanes ([`dot4`]).

use crate::arm::joints::law::{JointLaw, JointSample, MAX_JOINTS};
use crate::arm::nn::two_layer::{sigmoid, InitialWeights, TwoLayerGains};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use shared_types::config::{IdealWLaw, TwoLayerTuning, MAX_HIDDEN};
use shared_types::rigid_body::JointVec;
use shared_types::rng::SplitMix64;

/// Most NN inputs: 1 + 5·[`MAX_JOINTS`].
pub const MAX_N_IN: usize = 1 + 5 * MAX_JOINTS;
/// Rows of W: MAX_HIDDEN + 1 (the output-threshold row).
pub const W_ROWS: usize = MAX_HIDDEN + 1;

pub type JointInput = SVector<f64, MAX_N_IN>;
pub type JointHidden = SVector<f64, MAX_HIDDEN>;
/// V: n_in × L used.
pub type JointV = SMatrix<f64, MAX_N_IN, MAX_HIDDEN>;
/// W: (L+1) × n used.
pub type JointW = SMatrix<f64, W_ROWS, MAX_JOINTS>;

/// `Σ a_i b_i` in four interleaved partial sums (lane i mod 4, then (s0 + s1) + (s2 + s3)):
/// four independent addition chains instead of one, which is what keeps an n = 7, L = 50 step
/// near 1 µs (a single chain waits on every addition's latency).
#[inline]
pub fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (p, q) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += p[k] * q[k];
        }
    }
    for (k, (p, q)) in ra.iter().zip(rb).enumerate() {
        s[k] += p * q;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// [`dot4`] of `a` and `b`, adding the squares of `a` to `sq` in the same pass (lane i mod 4):
/// the forward pass reads each column of V once for both z_j and ‖V‖_F².
#[inline]
fn dot4_sq(a: &[f64], b: &[f64], sq: &mut [f64; 4]) -> f64 {
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (p, q) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += p[k] * q[k];
            sq[k] += p[k] * p[k];
        }
    }
    for (k, (p, q)) in ra.iter().zip(rb).enumerate() {
        s[k] += p * q;
        sq[k] += p * p;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Adds the squares of `col` to the four lanes in [`dot4`]'s order (lane i mod 4).
#[inline]
fn add_squares(col: &[f64], lanes: &mut [f64; 4]) {
    let c = col.chunks_exact(4);
    let rest = c.remainder();
    for p in c {
        for k in 0..4 {
            lanes[k] += p[k] * p[k];
        }
    }
    for (k, p) in rest.iter().enumerate() {
        lanes[k] += p * p;
    }
}

/// The sum of the four lanes.
#[inline]
fn lanes_total(l: &[f64; 4]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// Inputs of the net for `n` joints.
#[inline]
pub const fn n_in(n: usize) -> usize {
    1 + 5 * n
}

/// The NN input x of the sample into `x[..1 + 5n]`.
#[inline]
pub fn joint_nn_input(s: &JointSample, x: &mut JointInput) {
    let n = s.n;
    x[0] = 1.0;
    for i in 0..n {
        x[1 + i] = s.qd[i] - s.q[i];
        x[1 + n + i] = s.dqd[i] - s.dq[i];
        x[1 + 2 * n + i] = s.qd[i];
        x[1 + 3 * n + i] = s.dqd[i];
        x[1 + 4 * n + i] = s.ddqd[i];
    }
}

/// V(0) of `hidden` neurons on `inputs` inputs (the two-link rule with n_in = `inputs`).
pub fn joint_v0(init: InitialWeights, inputs: usize, hidden: usize) -> JointV {
    let mut v = JointV::zeros();
    match init {
        InitialWeights::Deterministic => {
            for j in 0..hidden {
                for i in 0..inputs {
                    v[(i, j)] = 0.1 * (1.0 + i as f64 + (inputs * j) as f64).sin();
                }
            }
        }
        InitialWeights::Random { seed, scale } => {
            let mut rng = SplitMix64::new(seed);
            for j in 0..hidden {
                for i in 0..inputs {
                    v[(i, j)] = rng.uniform(-scale, scale);
                }
            }
        }
    }
    v
}

/// Values of the sample at t_k that the tuning laws need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Cache {
    x: JointInput,
    z: JointHidden,
    sigma: JointHidden,
    r: JointVec,
    r_norm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTwoLayerNn {
    pub gains: TwoLayerGains,
    pub joints: usize,
    pub hidden: usize,
    pub tuning: TwoLayerTuning,
    pub ideal_w_law: IdealWLaw,
    /// Input-to-hidden weights (n_in × L used).
    pub v: JointV,
    /// Hidden-to-output weights ((L+1) × n used; row 0 the thresholds).
    pub w: JointW,
    /// ‖W‖_F², ‖V‖_F² of the weights the last torque used (t_k), or of the weights as built
    /// or restored before any torque.
    norms_sq: (f64, f64),
    cache: Cache,
}

impl JointTwoLayerNn {
    /// `joints` in 1..=MAX_JOINTS and `hidden` in 1..=MAX_HIDDEN (checked by the builder).
    pub fn new(
        gains: TwoLayerGains,
        joints: usize,
        hidden: usize,
        tuning: TwoLayerTuning,
        ideal_w_law: IdealWLaw,
        init: InitialWeights,
    ) -> Self {
        let joints = joints.clamp(1, MAX_JOINTS);
        let hidden = hidden.clamp(1, MAX_HIDDEN);
        let mut nn = Self {
            gains,
            joints,
            hidden,
            tuning,
            ideal_w_law,
            v: joint_v0(init, n_in(joints), hidden),
            w: JointW::zeros(),
            norms_sq: (0.0, 0.0),
            cache: Cache {
                x: JointInput::zeros(),
                z: JointHidden::zeros(),
                sigma: JointHidden::zeros(),
                r: JointVec::zeros(),
                r_norm: 0.0,
            },
        };
        nn.norms_sq = nn.norms_sq_of_weights();
        nn
    }

    /// ‖W‖_F², ‖V‖_F² over the used block, summed in the order [`JointLaw::torque`] sums them
    /// (column by column, four lanes).
    fn norms_sq_of_weights(&self) -> (f64, f64) {
        let (ni, rows) = (n_in(self.joints), self.hidden + 1);
        let mut w = [0.0; 4];
        for c in 0..self.joints {
            add_squares(&self.w.as_slice()[c * W_ROWS..c * W_ROWS + rows], &mut w);
        }
        let mut v = [0.0; 4];
        for j in 0..self.hidden {
            add_squares(&self.v.as_slice()[j * MAX_N_IN..j * MAX_N_IN + ni], &mut v);
        }
        (lanes_total(&w), lanes_total(&v))
    }

    /// ‖W‖_F over the used block (of the weights at the last torque, t_k).
    pub fn w_norm(&self) -> f64 {
        self.norms_sq.0.sqrt()
    }

    /// ‖V‖_F over the used block (of the weights at the last torque, t_k).
    pub fn v_norm(&self) -> f64 {
        self.norms_sq.1.sqrt()
    }
}

impl JointLaw for JointTwoLayerNn {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let g = self.gains;
        let (n, l) = (self.joints, self.hidden);
        let ni = n_in(n);
        let r = s.r(g.lambda);
        joint_nn_input(s, &mut self.cache.x);
        let x = &self.cache.x.as_slice()[..ni];
        let vs = self.v.as_slice();
        let mut v_sq = [0.0; 4];
        for j in 0..l {
            let col = &vs[j * MAX_N_IN..j * MAX_N_IN + ni];
            let zj = dot4_sq(col, x, &mut v_sq);
            self.cache.z[j] = zj;
            self.cache.sigma[j] = sigmoid(zj);
        }
        self.cache.r = r;
        self.cache.r_norm = r.norm();
        let ws = self.w.as_slice();
        let sigma = &self.cache.sigma.as_slice()[..l];
        let (mut y, mut w_sq) = ([0.0; MAX_JOINTS], [0.0; 4]);
        for (c, yc) in y.iter_mut().enumerate().take(n) {
            let col = &ws[c * W_ROWS..c * W_ROWS + l + 1];
            add_squares(col, &mut w_sq);
            *yc = col[0] + dot4(&col[1..], sigma);
        }
        self.norms_sq = (lanes_total(&w_sq), lanes_total(&v_sq));
        // −v = Kz (‖Z‖_F + Z_B) r (Tables 4.3.2/4.3.3; Table 4.3.1 has v = 0).
        let robust = if self.tuning != TwoLayerTuning::Ideal {
            g.kz * ((self.norms_sq.0 + self.norms_sq.1).sqrt() + g.zb)
        } else {
            0.0
        };
        *tau = JointVec::zeros();
        for c in 0..n {
            tau[c] = y[c] + r[c] * g.kv + r[c] * robust;
        }
    }

    fn advance(&mut self, h: f64) {
        let g = self.gains;
        let (n, l) = (self.joints, self.hidden);
        let ni = n_in(n);
        let Cache {
            x,
            z,
            sigma,
            r,
            r_norm,
        } = &self.cache;
        let r_norm = *r_norm;
        let leak = match self.tuning {
            TwoLayerTuning::Ideal => 0.0,
            _ => g.kappa * r_norm,
        };
        let x = &x.as_slice()[..ni];
        // V law first: it needs W_k r.
        // Each law is V ← V (1 − h G κ‖r‖) + x (h G b_j)ᵀ column by column: one multiply and one
        // multiply-add per weight.
        let hg = h * g.g;
        for j in 0..l {
            let sj = sigma[j];
            let col = &mut self.v.as_mut_slice()[j * MAX_N_IN..j * MAX_N_IN + ni];
            let (decay, coef) = match self.tuning {
                TwoLayerTuning::Ideal | TwoLayerTuning::AugmentedBackprop => {
                    let mut wr = 0.0;
                    for c in 0..n {
                        wr += self.w[(j + 1, c)] * r[c];
                    }
                    // (σ̂'ᵀ W r)_j = σ_j (1 − σ_j) (W r)_{j+1}
                    (1.0 - hg * leak, hg * (sj * (1.0 - sj) * wr))
                }
                TwoLayerTuning::Hebbian => {
                    let hgr = hg * r_norm;
                    (1.0 - hgr * g.kappa, hgr * sj)
                }
            };
            for (vij, xi) in col.iter_mut().zip(x) {
                *vij = *vij * decay + xi * coef;
            }
        }
        // W law. Row 0 (thresholds): σ̄_0 = 1, σ̂' row 0 = 0.
        let taylor = match self.tuning {
            TwoLayerTuning::AugmentedBackprop => true,
            TwoLayerTuning::Ideal => self.ideal_w_law == IdealWLaw::TaylorCorrected,
            TwoLayerTuning::Hebbian => false,
        };
        let mut a = [0.0; W_ROWS];
        a[0] = 1.0;
        for j in 0..l {
            let sj = sigma[j];
            a[j + 1] = if taylor {
                sj - sj * (1.0 - sj) * z[j]
            } else {
                sj
            };
        }
        let hf = h * g.f;
        let decay = 1.0 - hf * leak;
        for c in 0..n {
            let coef = hf * r[c];
            let col = &mut self.w.as_mut_slice()[c * W_ROWS..c * W_ROWS + l + 1];
            for (wic, ai) in col.iter_mut().zip(&a[..l + 1]) {
                *wic = *wic * decay + ai * coef;
            }
        }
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

/// The mutable state of [`JointTwoLayerNn`]: the weights and the sample stored for `advance`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTwoLayerLearned {
    v: JointV,
    w: JointW,
    cache: Cache,
}

impl JointTwoLayerNn {
    pub(crate) fn learned(&self) -> JointTwoLayerLearned {
        JointTwoLayerLearned {
            v: self.v,
            w: self.w,
            cache: self.cache.clone(),
        }
    }
    pub(crate) fn set_learned(&mut self, s: JointTwoLayerLearned) {
        self.v = s.v;
        self.w = s.w;
        self.cache = s.cache;
        self.norms_sq = self.norms_sq_of_weights();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::law::{ArmControlLaw, ArmSample};
    use crate::arm::nn::two_layer::TwoLayerNn;
    use shared_types::Vec2;

    fn gains() -> TwoLayerGains {
        TwoLayerGains {
            zb: 1.0,
            ..TwoLayerGains::EX_4_3_1
        }
    }

    /// For n = 2 the n-joint law is the two-link law of Table 4.3.2 (to rounding: only the
    /// order of the sums differs) over many steps, for every tuning.
    #[test]
    fn two_joints_agree_with_the_two_link_law() {
        for tuning in [
            TwoLayerTuning::Ideal,
            TwoLayerTuning::AugmentedBackprop,
            TwoLayerTuning::Hebbian,
        ] {
            let init = InitialWeights::Deterministic;
            let law = IdealWLaw::Sheet;
            let mut a = TwoLayerNn::new(gains(), 10, tuning, law, init);
            let mut b = JointTwoLayerNn::new(gains(), 2, 10, tuning, law, init);
            assert!((a.v_norm() - b.v_norm()).abs() < 1e-15 * a.v_norm());
            let mut worst = 0.0f64;
            for k in 0..2000 {
                let t = k as f64 * 1e-3;
                let s2 = ArmSample {
                    q: Vec2::new(0.3 * t.sin(), -0.2 * t),
                    dq: Vec2::new(0.3 * t.cos(), -0.2),
                    qd: Vec2::new(t.sin(), t.cos()),
                    dqd: Vec2::new(t.cos(), -t.sin()),
                    ddqd: Vec2::new(-t.sin(), -t.cos()),
                };
                let mut sn = JointSample::zeros(2);
                for i in 0..2 {
                    sn.q[i] = s2.q[i];
                    sn.dq[i] = s2.dq[i];
                    sn.qd[i] = s2.qd[i];
                    sn.dqd[i] = s2.dqd[i];
                    sn.ddqd[i] = s2.ddqd[i];
                }
                let ta = a.torque(&s2);
                let mut tb = JointVec::zeros();
                b.torque(&sn, &mut tb);
                for i in 0..2 {
                    worst = worst.max((ta[i] - tb[i]).abs() / (1.0 + ta[i].abs()));
                }
                a.advance(1e-3);
                b.advance(1e-3);
            }
            assert!(worst < 1e-12, "{tuning:?}: {worst:e}");
            let bw = b.norms_sq_of_weights().0.sqrt();
            assert!((a.w_norm() - bw).abs() < 1e-12 * (1.0 + a.w_norm()));
        }
    }

    /// Only the leading n_in × L and (L+1) × n blocks ever change; τ beyond n stays zero.
    #[test]
    fn unused_rows_and_columns_stay_untouched() {
        let init = InitialWeights::Random {
            seed: 3,
            scale: 0.2,
        };
        let mut nn = JointTwoLayerNn::new(
            gains(),
            7,
            20,
            TwoLayerTuning::AugmentedBackprop,
            IdealWLaw::Sheet,
            init,
        );
        let mut s = JointSample::zeros(7);
        for i in 0..7 {
            s.qd[i] = 0.1 * (i + 1) as f64;
            s.dqd[i] = -0.05 * i as f64;
        }
        let mut tau = JointVec::zeros();
        for _ in 0..50 {
            nn.torque(&s, &mut tau);
            nn.advance(1e-3);
        }
        assert!(tau.iter().skip(7).all(|v| *v == 0.0));
        assert!(tau.iter().take(7).all(|v| *v != 0.0));
        for j in 0..MAX_HIDDEN {
            for i in 0..MAX_N_IN {
                if i >= n_in(7) || j >= 20 {
                    assert_eq!(nn.v[(i, j)], 0.0);
                }
            }
        }
        for c in 0..MAX_JOINTS {
            for i in 0..W_ROWS {
                if c >= 7 || i > 20 {
                    assert_eq!(nn.w[(i, c)], 0.0);
                }
            }
        }
        // The norms are those of the weights the last torque used.
        nn.torque(&s, &mut tau);
        let (w, v) = nn.norms_sq_of_weights();
        assert!((w.sqrt() - nn.w_norm()).abs() < 1e-12 && (v.sqrt() - nn.v_norm()).abs() < 1e-12);
        // Saved and restored, the law continues bit for bit.
        let mut copy = JointTwoLayerNn::new(
            gains(),
            7,
            20,
            TwoLayerTuning::AugmentedBackprop,
            IdealWLaw::Sheet,
            init,
        );
        copy.set_learned(nn.learned());
        let (mut t1, mut t2) = (JointVec::zeros(), JointVec::zeros());
        nn.advance(1e-3);
        copy.advance(1e-3);
        nn.torque(&s, &mut t1);
        copy.torque(&s, &mut t2);
        assert_eq!(t1, t2);
    }
}
