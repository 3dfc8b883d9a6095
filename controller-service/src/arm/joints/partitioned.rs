//! Partitioned NN of §4.4 (Figs. 4.4.1–4.4.5) on an n-joint arm, with the signal preprocessing
//! of §4.4.2: the two-link law's partition ([`crate::arm::nn::partitioned`]) written for n
//! joints, which it generalises without change of structure:
//!
//! ```text
//! f(x) = M(q) ζ1 + Vm(q,q̇) ζ2 + G(q) + F(q̇),   ζ1 = q̈d + Λė,  ζ2 = q̇d + Λe
//! φ = [ φ_M(q) ⊗ ζ1 ; φ_V(q,q̇) ⊗ ζ2 ; φ_G(q) ; φ_F(q̇) ],   τ = Ŵᵀ φ + Kv r
//! ```
//!
//! NN_M has input q and n² outputs m̂_ij = w_ijᵀ φ_M followed by the product layer
//! (f̂_M)_i = Σ_j m̂_ij ζ1_j, so its block of the whole basis is φ_M ⊗ ζ1 ((L_M + 1)·n rows, row
//! n·k + j = φ_M,k ζ1_j); likewise NN_V with ζ2; NN_G has n outputs on φ_G; NN_F is linear in
//! `[q̇; sgn q̇]`. Each φ_X = [1; σ(V_Xᵀ x_X)] with a fixed V_X drawn uniformly in ±`init_scale`
//! from `seed` (M, then V, then G, each neuron's inputs in turn); Ŵ (rows × n) is tuned by
//! Table 4.2.1 (`Ẇ = F φ rᵀ`) or 4.2.2 (`− κ F ‖r‖ Ŵ`), at F for the M and V blocks and F_G for
//! the G and F blocks; W(0) = 0.
//!
//! Preprocessing: `trig` feeds every joint angle as (cos q_i, sin q_i) — x_M = x_G =
//! [1, cos q1, sin q1, …, cos qn, sin qn], x_V = [x_M, q̇1 … q̇n], φ_F = [q̇; sgn q̇] — which is
//! §4.4.2's choice for revolute joints (on a prismatic joint use `raw`); `raw` feeds
//! x_M = x_G = [1, q], x_V = [1, q, q̇], φ_F = q̇. For n = 2 every input, basis row and random draw
//! is the two-link law's, so the two agree to rounding (tested).

use crate::arm::joints::law::{JointLaw, JointSample, MAX_JOINTS};
use crate::arm::joints::two_layer::dot4;
use crate::arm::nn::two_layer::sigmoid;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use shared_types::config::{FlnnTuning, PartitionedNnConfig, Preprocessing, MAX_SUBNET_HIDDEN};
use shared_types::rigid_body::JointVec;
use shared_types::rng::SplitMix64;

/// Most inputs of the M and G subnets: [1, cos q_i, sin q_i …].
pub const MAX_QNET_IN: usize = 1 + 2 * MAX_JOINTS;
/// Most inputs of the Vm subnet: [1, cos q_i, sin q_i …, q̇_i …].
pub const MAX_VNET_IN: usize = 1 + 3 * MAX_JOINTS;
/// Length of one subnet basis [1; σ(·)] at most.
pub const SUBNET_BASIS: usize = MAX_SUBNET_HIDDEN + 1;
/// Largest whole basis: two Kronecker blocks of n·SUBNET_BASIS, the G block, the friction block.
pub const MAX_JOINT_PARTITIONED_BASIS: usize =
    2 * SUBNET_BASIS * MAX_JOINTS + SUBNET_BASIS + 2 * MAX_JOINTS;

pub type JointPartitionedBasis = SVector<f64, MAX_JOINT_PARTITIONED_BASIS>;
pub type JointPartitionedWeights = SMatrix<f64, MAX_JOINT_PARTITIONED_BASIS, MAX_JOINTS>;
type QLayer = SMatrix<f64, MAX_QNET_IN, MAX_SUBNET_HIDDEN>;
type VLayer = SMatrix<f64, MAX_VNET_IN, MAX_SUBNET_HIDDEN>;

/// Scalar gains (as the two-link law's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointPartitionedGains {
    pub kv: f64,
    pub lambda: f64,
    pub f: f64,
    pub f_g: f64,
    pub kappa: f64,
}

/// Where each subnet's rows lie in the whole basis of an n-joint arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct JointLayout {
    pub joints: usize,
    pub hidden_m: usize,
    pub hidden_v: usize,
    pub hidden_g: usize,
    /// Length of φ_F (2n with sgn q̇, n without).
    pub friction_len: usize,
}

impl JointLayout {
    /// First row of the Vm block (the M block starts at 0).
    pub fn v_start(&self) -> usize {
        self.joints * (self.hidden_m + 1)
    }
    /// First row of the G block.
    pub fn g_start(&self) -> usize {
        self.v_start() + self.joints * (self.hidden_v + 1)
    }
    /// First row of the friction block.
    pub fn f_start(&self) -> usize {
        self.g_start() + self.hidden_g + 1
    }
    /// Used length of φ.
    pub fn len(&self) -> usize {
        self.f_start() + self.friction_len
    }
    /// Never empty (each subnet has at least its bias).
    pub fn is_empty(&self) -> bool {
        false
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct JointPartitionedNn {
    pub gains: JointPartitionedGains,
    pub tuning: FlnnTuning,
    pub preprocessing: Preprocessing,
    pub layout: JointLayout,
    v_m: QLayer,
    v_g: QLayer,
    v_v: VLayer,
    pub w: JointPartitionedWeights,
    phi: JointPartitionedBasis,
    r: JointVec,
    r_norm: f64,
}

fn fixed_layer<const R: usize>(
    rng: &mut SplitMix64,
    inputs: usize,
    hidden: usize,
    scale: f64,
) -> SMatrix<f64, R, MAX_SUBNET_HIDDEN> {
    let mut v = SMatrix::<f64, R, MAX_SUBNET_HIDDEN>::zeros();
    for j in 0..hidden {
        for i in 0..inputs {
            v[(i, j)] = rng.uniform(-scale, scale);
        }
    }
    v
}

/// `[1; σ(Vᵀx)]` over the first `inputs` entries into `out[..hidden + 1]`.
#[inline]
fn subnet_basis<const R: usize>(
    v: &SMatrix<f64, R, MAX_SUBNET_HIDDEN>,
    x: &[f64],
    hidden: usize,
    out: &mut [f64; SUBNET_BASIS],
) {
    out[0] = 1.0;
    let vs = v.as_slice();
    for j in 0..hidden {
        let col = &vs[j * R..j * R + x.len()];
        out[j + 1] = sigmoid(dot4(col, x));
    }
}

impl JointPartitionedNn {
    /// The law of `joints` joints (subnet sizes clamped to 0..=[`MAX_SUBNET_HIDDEN`]).
    pub fn new(
        gains: JointPartitionedGains,
        tuning: FlnnTuning,
        preprocessing: Preprocessing,
        joints: usize,
        hidden: [usize; 3],
        seed: u64,
        init_scale: f64,
    ) -> Self {
        let n = joints.clamp(1, MAX_JOINTS);
        let [hm, hv, hg] = hidden.map(|h| h.min(MAX_SUBNET_HIDDEN));
        let (q_in, v_in, friction_len) = match preprocessing {
            Preprocessing::Trig => (1 + 2 * n, 1 + 3 * n, 2 * n),
            Preprocessing::Raw => (1 + n, 1 + 2 * n, n),
        };
        let mut rng = SplitMix64::new(seed);
        let v_m = fixed_layer::<MAX_QNET_IN>(&mut rng, q_in, hm, init_scale);
        let v_v = fixed_layer::<MAX_VNET_IN>(&mut rng, v_in, hv, init_scale);
        let v_g = fixed_layer::<MAX_QNET_IN>(&mut rng, q_in, hg, init_scale);
        Self {
            gains,
            tuning,
            preprocessing,
            layout: JointLayout {
                joints: n,
                hidden_m: hm,
                hidden_v: hv,
                hidden_g: hg,
                friction_len,
            },
            v_m,
            v_g,
            v_v,
            w: JointPartitionedWeights::zeros(),
            phi: JointPartitionedBasis::zeros(),
            r: JointVec::zeros(),
            r_norm: 0.0,
        }
    }

    /// The whole Kronecker basis φ of the sample into `self.phi`.
    #[inline]
    fn evaluate_basis(&mut self, s: &JointSample) {
        let lay = self.layout;
        let n = lay.joints;
        let lambda = self.gains.lambda;
        let (mut xq, mut xv) = ([0.0; MAX_QNET_IN], [0.0; MAX_VNET_IN]);
        let (q_in, v_in) = match self.preprocessing {
            Preprocessing::Trig => {
                xq[0] = 1.0;
                for i in 0..n {
                    let (sn, cs) = s.q[i].sin_cos();
                    xq[1 + 2 * i] = cs;
                    xq[2 + 2 * i] = sn;
                }
                xv[..1 + 2 * n].copy_from_slice(&xq[..1 + 2 * n]);
                xv[1 + 2 * n..1 + 3 * n].copy_from_slice(&s.dq.as_slice()[..n]);
                (1 + 2 * n, 1 + 3 * n)
            }
            Preprocessing::Raw => {
                xq[0] = 1.0;
                xq[1..1 + n].copy_from_slice(&s.q.as_slice()[..n]);
                xv[..1 + n].copy_from_slice(&xq[..1 + n]);
                xv[1 + n..1 + 2 * n].copy_from_slice(&s.dq.as_slice()[..n]);
                (1 + n, 1 + 2 * n)
            }
        };
        // ζ1 = q̈d + Λ ė, ζ2 = q̇d + Λ e.
        let z1 = s.ddqd + s.de() * lambda;
        let z2 = s.dqd + s.e() * lambda;
        let mut sub = [0.0; SUBNET_BASIS];
        subnet_basis(&self.v_m, &xq[..q_in], lay.hidden_m, &mut sub);
        for (k, &p) in sub.iter().take(lay.hidden_m + 1).enumerate() {
            for j in 0..n {
                self.phi[n * k + j] = p * z1[j];
            }
        }
        subnet_basis(&self.v_v, &xv[..v_in], lay.hidden_v, &mut sub);
        let v0 = lay.v_start();
        for (k, &p) in sub.iter().take(lay.hidden_v + 1).enumerate() {
            for j in 0..n {
                self.phi[v0 + n * k + j] = p * z2[j];
            }
        }
        subnet_basis(&self.v_g, &xq[..q_in], lay.hidden_g, &mut sub);
        let g0 = lay.g_start();
        for (k, &p) in sub.iter().take(lay.hidden_g + 1).enumerate() {
            self.phi[g0 + k] = p;
        }
        let f0 = lay.f_start();
        for i in 0..n {
            self.phi[f0 + i] = s.dq[i];
        }
        if lay.friction_len == 2 * n {
            for i in 0..n {
                self.phi[f0 + n + i] = shared_types::two_link_arm::sgn(s.dq[i]);
            }
        }
    }

    /// ‖Ŵ‖_F over the rows `from..to`.
    fn block_norm(&self, from: usize, to: usize) -> f64 {
        let mut s = 0.0;
        for c in 0..self.layout.joints {
            for i in from..to {
                s += self.w[(i, c)] * self.w[(i, c)];
            }
        }
        s.sqrt()
    }

    /// ‖Ŵ‖_F of the whole net.
    pub fn w_norm(&self) -> f64 {
        self.block_norm(0, self.layout.len())
    }

    /// One forward-Euler step of Table 4.2.1/4.2.2 over the rows `rows` at rate `f`.
    fn update(&mut self, rows: std::ops::Range<usize>, f: f64, leak: f64, h: f64) {
        let hf = h * f;
        for c in 0..self.layout.joints {
            let rc = self.r[c];
            let col = &mut self.w.as_mut_slice()
                [c * MAX_JOINT_PARTITIONED_BASIS..(c + 1) * MAX_JOINT_PARTITIONED_BASIS];
            for (wic, p) in col[rows.clone()]
                .iter_mut()
                .zip(&self.phi.as_slice()[rows.clone()])
            {
                *wic += hf * (p * rc - leak * *wic);
            }
        }
    }
}

impl JointLaw for JointPartitionedNn {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let r = s.r(self.gains.lambda);
        self.r = r;
        self.r_norm = r.norm();
        self.evaluate_basis(s);
        let len = self.layout.len();
        let ws = self.w.as_slice();
        *tau = JointVec::zeros();
        for c in 0..self.layout.joints {
            let col = &ws[c * MAX_JOINT_PARTITIONED_BASIS..c * MAX_JOINT_PARTITIONED_BASIS + len];
            let y = dot4(col, &self.phi.as_slice()[..len]);
            tau[c] = y + r[c] * self.gains.kv;
        }
    }

    fn advance(&mut self, h: f64) {
        let g = self.gains;
        let leak = match self.tuning {
            FlnnTuning::Backprop => 0.0,
            FlnnTuning::Emod => g.kappa * self.r_norm,
        };
        let split = self.layout.g_start();
        self.update(0..split, g.f, leak, h);
        self.update(split..self.layout.len(), g.f_g, leak, h);
    }

    fn r_norm(&self) -> f64 {
        self.r_norm
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["W_norm", "W_M_norm", "W_V_norm", "W_G_norm"]
    }

    fn state_values(&self, out: &mut [f64]) {
        let lay = self.layout;
        out[0] = self.w_norm();
        out[1] = self.block_norm(0, lay.v_start());
        out[2] = self.block_norm(lay.v_start(), lay.g_start());
        out[3] = self.block_norm(lay.g_start(), lay.f_start());
    }
}

impl JointPartitionedNn {
    /// The law of a validated `[controller]` table on `joints` joints.
    pub fn from_config(c: &PartitionedNnConfig, joints: usize) -> Self {
        JointPartitionedNn::new(
            JointPartitionedGains {
                kv: c.kv,
                lambda: c.lambda,
                f: c.f,
                f_g: c.f_g.unwrap_or(c.f),
                kappa: c.kappa,
            },
            c.tuning,
            c.preprocessing,
            joints,
            [c.hidden_m, c.hidden_v, c.hidden_g],
            c.seed,
            c.init_scale,
        )
    }
}

/// The mutable state of [`JointPartitionedNn`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointPartitionedLearned {
    w: JointPartitionedWeights,
    phi: JointPartitionedBasis,
    r: JointVec,
    r_norm: f64,
}

impl JointPartitionedNn {
    pub(crate) fn learned(&self) -> JointPartitionedLearned {
        JointPartitionedLearned {
            w: self.w,
            phi: self.phi,
            r: self.r,
            r_norm: self.r_norm,
        }
    }
    pub(crate) fn set_learned(&mut self, s: JointPartitionedLearned) {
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
    use crate::arm::nn::partitioned::{PartitionedGains, PartitionedNn};
    use shared_types::Vec2;

    /// For n = 2 the n-joint partition is the two-link law's, to rounding, for both
    /// preprocessings and tunings.
    #[test]
    fn two_joints_agree_with_the_two_link_partitioned_law() {
        for (pre, tuning) in [
            (Preprocessing::Trig, FlnnTuning::Backprop),
            (Preprocessing::Raw, FlnnTuning::Emod),
        ] {
            let g = JointPartitionedGains {
                kv: 20.0,
                lambda: 5.0,
                f: 1.0,
                f_g: 30.0,
                kappa: 0.01,
            };
            let g2 = PartitionedGains {
                kv: 20.0,
                lambda: 5.0,
                f: 1.0,
                f_g: 30.0,
                kappa: 0.01,
            };
            let mut a = PartitionedNn::new(g2, tuning, pre, [6, 5, 4], 3, 1.0);
            let mut b = JointPartitionedNn::new(g, tuning, pre, 2, [6, 5, 4], 3, 1.0);
            assert_eq!(a.layout.len(), b.layout.len());
            let mut worst = 0.0f64;
            for k in 0..3000 {
                let t = k as f64 * 1e-3;
                let s2 = ArmSample {
                    q: Vec2::new(0.2 * t.sin(), -0.1 * t),
                    dq: Vec2::new(0.2 * t.cos(), -0.1),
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
            assert!(worst < 1e-12, "{pre:?}: {worst:e}");
            let (mut sa, mut sb) = ([0.0; 4], [0.0; 4]);
            a.state_values(&mut sa);
            b.state_values(&mut sb);
            for i in 0..4 {
                assert!(
                    (sa[i] - sb[i]).abs() < 1e-9 * (1.0 + sa[i]),
                    "{sa:?} {sb:?}"
                );
            }
        }
    }

    /// On 6 joints the blocks have the sizes of the partition: (L+1)·n rows for M ζ1 and Vm ζ2,
    /// L+1 for G, 2n for F.
    #[test]
    fn six_joints_have_the_partition_sizes() {
        let g = JointPartitionedGains {
            kv: 20.0,
            lambda: 5.0,
            f: 1.0,
            f_g: 30.0,
            kappa: 0.01,
        };
        let nn = JointPartitionedNn::new(
            g,
            FlnnTuning::Backprop,
            Preprocessing::Trig,
            6,
            [16, 16, 16],
            1,
            1.0,
        );
        let l = nn.layout;
        assert_eq!(
            (l.v_start(), l.g_start(), l.f_start(), l.len()),
            (102, 204, 221, 233)
        );
    }
}
