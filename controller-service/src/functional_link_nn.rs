//! One-layer functional-link NN controller of section 4.2 (Tables 4.2.1 and 4.2.2):
//!
//! ```text
//! τ = Wᵀ φ(x) + Kv r
//! Table 4.2.1 (backprop):  Ẇ = F φ rᵀ
//! Table 4.2.2 (e-mod):     Ẇ = F φ rᵀ − κ F ‖r‖ W
//! ```
//!
//! φ is a fixed basis; W(0) = 0. Two documented bases ([`FlnnBasis`]):
//!
//! * `physics` (default): the partitioned physics basis of the two-link arm, 14 functions
//!   `[ζ1₁, ζ1₂, c2 ζ1₁, c2 ζ1₂, s2 q̇1 ζ2₁, s2 q̇2 ζ2₁, s2 (q̇1+q̇2) ζ2₂, c1, c12, q̇1, q̇2,
//!   sgn q̇1, sgn q̇2, 1]` with ζ1 = q̈_d + Λ ė, ζ2 = q̇_d + Λ e, c2 = cos q2, s2 = sin q2,
//!   c1 = cos q1, c12 = cos(q1 + q2). `f(x) = M ζ1 + Vm ζ2 + G + F_v q̇ + F_c sgn q̇` is exactly
//!   Wᵀφ for some constant W (the basis contains every term of the Ex 3.4.1 regression with
//!   the masses and lengths folded into W), so the functional-link net has zero reconstruction
//!   error on this arm.
//! * `random_sigmoid`: `φ = [1; σ(V₀ᵀ x)]` with the two-layer net's input x and a fixed V₀
//!   drawn uniformly in ±1 from `seed` (a "random vector functional link" basis).

use crate::filtered_error::{filtered_error, zetas};
use crate::two_layer_nn::{nn_input, sigmoid, VMatrix, N_IN};
use crate::{ArmControlLaw, ArmSample, Vec2};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use shared_types::config::{FlnnBasis, FlnnTuning, MAX_HIDDEN};
use shared_types::rng::SplitMix64;
use shared_types::two_link_arm::sgn;

/// Size of the physics basis.
pub const PHYSICS_BASIS_LEN: usize = 14;
/// Largest basis (random sigmoid: MAX_HIDDEN neurons + bias).
pub const MAX_BASIS: usize = MAX_HIDDEN + 1;

pub type BasisVec = SVector<f64, MAX_BASIS>;
pub type FlnnWeights = SMatrix<f64, MAX_BASIS, 2>;

/// Scalar gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlnnGains {
    pub kv: f64,
    pub lambda: f64,
    /// F = f I.
    pub f: f64,
    pub kappa: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FunctionalLinkNn {
    pub gains: FlnnGains,
    pub tuning: FlnnTuning,
    pub basis: FlnnBasis,
    /// Used length of φ.
    pub basis_len: usize,
    /// Fixed first layer of the random sigmoid basis.
    v0: VMatrix,
    pub w: FlnnWeights,
    phi: BasisVec,
    r: Vec2,
    r_norm: f64,
}

impl FunctionalLinkNn {
    /// `hidden` is the neuron count of the random sigmoid basis (ignored for `physics`).
    pub fn new(
        gains: FlnnGains,
        tuning: FlnnTuning,
        basis: FlnnBasis,
        hidden: usize,
        seed: u64,
    ) -> Self {
        let (basis_len, v0) = match basis {
            FlnnBasis::Physics => (PHYSICS_BASIS_LEN, VMatrix::zeros()),
            FlnnBasis::RandomSigmoid => {
                let hidden = hidden.clamp(1, MAX_HIDDEN);
                let mut rng = SplitMix64::new(seed);
                let mut v0 = VMatrix::zeros();
                for j in 0..hidden {
                    for i in 0..N_IN {
                        v0[(i, j)] = rng.uniform(-1.0, 1.0);
                    }
                }
                (hidden + 1, v0)
            }
        };
        Self {
            gains,
            tuning,
            basis,
            basis_len,
            v0,
            w: FlnnWeights::zeros(),
            phi: BasisVec::zeros(),
            r: Vec2::zeros(),
            r_norm: 0.0,
        }
    }

    /// ‖W‖_F.
    pub fn w_norm(&self) -> f64 {
        self.w.norm()
    }

    fn evaluate_basis(&mut self, s: &ArmSample) {
        match self.basis {
            FlnnBasis::Physics => {
                let (z1, z2) = zetas(s, self.gains.lambda);
                let (s2, c2) = s.q[1].sin_cos();
                let c1 = s.q[0].cos();
                let c12 = (s.q[0] + s.q[1]).cos();
                let (dq1, dq2) = (s.dq[0], s.dq[1]);
                let b = [
                    z1[0],
                    z1[1],
                    c2 * z1[0],
                    c2 * z1[1],
                    s2 * dq1 * z2[0],
                    s2 * dq2 * z2[0],
                    s2 * (dq1 + dq2) * z2[1],
                    c1,
                    c12,
                    dq1,
                    dq2,
                    sgn(dq1),
                    sgn(dq2),
                    1.0,
                ];
                self.phi
                    .fixed_rows_mut::<PHYSICS_BASIS_LEN>(0)
                    .copy_from_slice(&b);
            }
            FlnnBasis::RandomSigmoid => {
                let x = nn_input(s);
                self.phi[0] = 1.0;
                for j in 0..self.basis_len - 1 {
                    self.phi[j + 1] = sigmoid(self.v0.fixed_view::<N_IN, 1>(0, j).dot(&x));
                }
            }
        }
    }

    /// The fixed first layer V₀ of the `random_sigmoid` basis (first `basis_len − 1` columns
    /// used; all zero for `physics`).
    pub fn basis_first_layer(&self) -> &VMatrix {
        &self.v0
    }
}

impl ArmControlLaw for FunctionalLinkNn {
    #[inline]
    fn torque(&mut self, s: &ArmSample) -> Vec2 {
        let r = filtered_error(s, self.gains.lambda);
        self.r = r;
        self.r_norm = r.norm();
        self.evaluate_basis(s);
        let mut y = Vec2::zeros();
        for i in 0..self.basis_len {
            y[0] += self.w[(i, 0)] * self.phi[i];
            y[1] += self.w[(i, 1)] * self.phi[i];
        }
        y + r * self.gains.kv
    }

    fn advance(&mut self, h: f64) {
        let g = self.gains;
        let leak = match self.tuning {
            FlnnTuning::Backprop => 0.0,
            FlnnTuning::Emod => g.kappa * self.r_norm,
        };
        for i in 0..self.basis_len {
            for c in 0..2 {
                let wic = self.w[(i, c)];
                self.w[(i, c)] = wic + h * g.f * (self.phi[i] * self.r[c] - leak * wic);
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

/// Table 4.2.1 / 4.2.2 from its validated config; the random sigmoid basis needs `hidden` in
/// 1..=[`MAX_HIDDEN`].
impl TryFrom<&shared_types::config::FlnnConfig> for FunctionalLinkNn {
    type Error = crate::BuildError;
    fn try_from(c: &shared_types::config::FlnnConfig) -> Result<Self, Self::Error> {
        let hidden = match (c.basis, c.hidden) {
            (FlnnBasis::RandomSigmoid, Some(h)) if (1..=MAX_HIDDEN).contains(&h) => h,
            (FlnnBasis::RandomSigmoid, h) => {
                return Err(crate::BuildError::Hidden {
                    hidden: h.unwrap_or(0),
                    supported: format!("1..={MAX_HIDDEN} (basis = \"random_sigmoid\")"),
                })
            }
            (FlnnBasis::Physics, _) => 0,
        };
        Ok(FunctionalLinkNn::new(
            FlnnGains {
                kv: c.kv,
                lambda: c.lambda,
                f: c.f,
                kappa: c.kappa,
            },
            c.tuning,
            c.basis,
            hidden,
            c.seed,
        ))
    }
}

/// The mutable state of [`FunctionalLinkNn`] (see [`crate::saved_state`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlnnLearned {
    w: FlnnWeights,
    phi: BasisVec,
    r: Vec2,
    r_norm: f64,
}

impl FunctionalLinkNn {
    pub(crate) fn learned(&self) -> FlnnLearned {
        FlnnLearned {
            w: self.w,
            phi: self.phi,
            r: self.r,
            r_norm: self.r_norm,
        }
    }
    pub(crate) fn set_learned(&mut self, s: FlnnLearned) {
        self.w = s.w;
        self.phi = s.phi;
        self.r = s.r;
        self.r_norm = s.r_norm;
    }
}
