//! One-layer functional-link NN controller of section 4.2 (Tables 4.2.1 and 4.2.2) on an
//! n-joint arm, with the sigmoid basis:
//!
//! ```text
//! τ = Wᵀ φ(x) + Kv r,   φ = [1; σ(V₀ᵀ x)]
//! Table 4.2.1 (backprop):  Ẇ = F φ rᵀ
//! Table 4.2.2 (e-mod):     Ẇ = F φ rᵀ − κ F ‖r‖ W
//! ```
//!
//! x is the two-layer net's input `[1, e, ė, q_d, q̇_d, q̈_d]` (1 + 5n entries) and V₀ a fixed
//! first layer drawn uniformly in ±1 from `seed` (a "random vector functional link" basis,
//! drawn in the two-link law's order); W(0) = 0, W is (L+1) × n. The two-link law's `physics`
//! and `exact` bases are the closed-form two-link regression (Ex 3.4.1) and do not generalise to
//! an arbitrary chain; an n-joint arm takes `basis = "random_sigmoid"`.

use crate::arm::joints::law::{JointLaw, JointSample};
use crate::arm::joints::two_layer::{
    dot4, joint_nn_input, n_in, JointInput, JointV, JointW, MAX_N_IN, W_ROWS,
};
use crate::arm::nn::two_layer::sigmoid;
use serde::{Deserialize, Serialize};
use shared_types::config::{FlnnTuning, MAX_HIDDEN};
use shared_types::rigid_body::JointVec;
use shared_types::rng::SplitMix64;

/// Scalar gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointFlnnGains {
    pub kv: f64,
    pub lambda: f64,
    /// F = f I.
    pub f: f64,
    pub kappa: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointFlnn {
    pub gains: JointFlnnGains,
    pub tuning: FlnnTuning,
    pub joints: usize,
    /// L, the neurons of the basis (φ has L + 1 entries).
    pub hidden: usize,
    v0: JointV,
    pub w: JointW,
    x: JointInput,
    phi: Basis,
    r: JointVec,
    r_norm: f64,
}

/// φ = [1; σ(V₀ᵀ x)] (L + 1 entries used).
type Basis = nalgebra::SVector<f64, W_ROWS>;

impl JointFlnn {
    pub fn new(
        gains: JointFlnnGains,
        tuning: FlnnTuning,
        joints: usize,
        hidden: usize,
        seed: u64,
    ) -> Self {
        let hidden = hidden.clamp(1, MAX_HIDDEN);
        let ni = n_in(joints);
        let mut rng = SplitMix64::new(seed);
        let mut v0 = JointV::zeros();
        for j in 0..hidden {
            for i in 0..ni {
                v0[(i, j)] = rng.uniform(-1.0, 1.0);
            }
        }
        Self {
            gains,
            tuning,
            joints,
            hidden,
            v0,
            w: JointW::zeros(),
            x: JointInput::zeros(),
            phi: Basis::zeros(),
            r: JointVec::zeros(),
            r_norm: 0.0,
        }
    }

    /// ‖W‖_F.
    pub fn w_norm(&self) -> f64 {
        self.w.norm()
    }
}

impl JointLaw for JointFlnn {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let (n, l) = (self.joints, self.hidden);
        let ni = n_in(n);
        let r = s.r(self.gains.lambda);
        self.r = r;
        self.r_norm = r.norm();
        joint_nn_input(s, &mut self.x);
        let x = &self.x.as_slice()[..ni];
        let vs = self.v0.as_slice();
        self.phi[0] = 1.0;
        for j in 0..l {
            let col = &vs[j * MAX_N_IN..j * MAX_N_IN + ni];
            self.phi[j + 1] = sigmoid(dot4(col, x));
        }
        let ws = self.w.as_slice();
        *tau = JointVec::zeros();
        for c in 0..n {
            let col = &ws[c * W_ROWS..c * W_ROWS + l + 1];
            let y = dot4(col, &self.phi.as_slice()[..l + 1]);
            tau[c] = y + r[c] * self.gains.kv;
        }
    }

    fn advance(&mut self, h: f64) {
        let g = self.gains;
        let leak = match self.tuning {
            FlnnTuning::Backprop => 0.0,
            FlnnTuning::Emod => g.kappa * self.r_norm,
        };
        let rows = self.hidden + 1;
        let hf = h * g.f;
        for c in 0..self.joints {
            let rc = self.r[c];
            let col = &mut self.w.as_mut_slice()[c * W_ROWS..c * W_ROWS + rows];
            for (wic, p) in col.iter_mut().zip(&self.phi.as_slice()[..rows]) {
                *wic += hf * (p * rc - leak * *wic);
            }
        }
    }

    fn r_norm(&self) -> f64 {
        self.r_norm
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["W_norm"]
    }

    fn state_values(&self, out: &mut [f64]) {
        out[0] = self.w_norm();
    }
}

/// The mutable state of [`JointFlnn`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointFlnnLearned {
    w: JointW,
    phi: Basis,
    r: JointVec,
    r_norm: f64,
}

impl JointFlnn {
    pub(crate) fn learned(&self) -> JointFlnnLearned {
        JointFlnnLearned {
            w: self.w,
            phi: self.phi,
            r: self.r,
            r_norm: self.r_norm,
        }
    }
    pub(crate) fn set_learned(&mut self, s: JointFlnnLearned) {
        self.w = s.w;
        self.phi = s.phi;
        self.r = s.r;
        self.r_norm = s.r_norm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::law::{ArmControlLaw, ArmSample};
    use crate::arm::nn::functional_link::{FlnnGains, FunctionalLinkNn};
    use shared_types::config::FlnnBasis;
    use shared_types::Vec2;

    /// For n = 2 the law is the two-link random-sigmoid FLNN (the same V₀, to rounding).
    #[test]
    fn two_joints_agree_with_the_two_link_random_sigmoid_law() {
        let g = JointFlnnGains {
            kv: 20.0,
            lambda: 5.0,
            f: 10.0,
            kappa: 0.1,
        };
        let g2 = FlnnGains {
            kv: 20.0,
            lambda: 5.0,
            f: 10.0,
            f_g: 10.0,
            kappa: 0.1,
        };
        let mut a = FunctionalLinkNn::new(g2, FlnnTuning::Emod, FlnnBasis::RandomSigmoid, 12, 5);
        let mut b = JointFlnn::new(g, FlnnTuning::Emod, 2, 12, 5);
        let mut worst = 0.0f64;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let s2 = ArmSample {
                q: Vec2::new(0.2 * t, -0.1 * t.sin()),
                dq: Vec2::new(0.2, -0.1 * t.cos()),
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
        assert!(worst < 1e-12, "{worst:e}");
    }
}
