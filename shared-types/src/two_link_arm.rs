//! Rigid-body model of the two-link planar elbow arm of chapter 3 (equation sheet, "Two-link
//! planar elbow arm"): point masses `m1`, `m2` at the link ends, lengths `a1`, `a2`, gravity `g`.
//!
//! ```text
//! M(q) q̈ + Vm(q, q̇) q̇ + F(q̇) + G(q) + τ_d = τ
//! ```
//!
//! The plant integrates this model; the model-based controllers (computed torque, PD-gravity,
//! the adaptive regression of Ex 3.4.1) evaluate the same functions with the parameters *they*
//! believe, which may differ from the plant's.

use crate::{Mat2, Vec2};
use serde::{Deserialize, Serialize};

/// Physical parameters of the arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Mass at the end of link 1 (kg).
    pub m1: f64,
    /// Mass at the end of link 2 (kg).
    pub m2: f64,
    /// Length of link 1 (m).
    pub a1: f64,
    /// Length of link 2 (m).
    pub a2: f64,
    /// Gravity (m/s²).
    pub g: f64,
}

impl Default for ArmParams {
    /// The arm of Ex 3.4.1 and Ex 4.3.1: m1 = 0.8, m2 = 2.3, a1 = a2 = 1, g = 9.8.
    fn default() -> Self {
        Self {
            m1: 0.8,
            m2: 2.3,
            a1: 1.0,
            a2: 1.0,
            g: 9.8,
        }
    }
}

impl ArmParams {
    /// Inertia matrix M(q) (symmetric positive definite, Table 3.2.1 property 1).
    #[inline]
    pub fn mass_matrix(&self, q: &Vec2) -> Mat2 {
        let Self { m1, m2, a1, a2, .. } = *self;
        let c2 = q[1].cos();
        let m11 = (m1 + m2) * a1 * a1 + m2 * a2 * a2 + 2.0 * m2 * a1 * a2 * c2;
        let m12 = m2 * a2 * a2 + m2 * a1 * a2 * c2;
        let m22 = m2 * a2 * a2;
        Mat2::new(m11, m12, m12, m22)
    }

    /// Coriolis/centripetal matrix Vm(q, q̇) in the form for which Ṁ − 2Vm is skew-symmetric.
    #[inline]
    pub fn coriolis_matrix(&self, q: &Vec2, dq: &Vec2) -> Mat2 {
        let k = self.m2 * self.a1 * self.a2 * q[1].sin();
        Mat2::new(-k * dq[1], -k * (dq[0] + dq[1]), k * dq[0], 0.0)
    }

    /// Gravity vector G(q) = ∂P/∂q.
    #[inline]
    pub fn gravity(&self, q: &Vec2) -> Vec2 {
        let Self { m1, m2, a1, a2, g } = *self;
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        Vec2::new(
            (m1 + m2) * g * a1 * c1 + m2 * g * a2 * c12,
            m2 * g * a2 * c12,
        )
    }

    /// Time derivative Ṁ(q, q̇) of the inertia matrix.
    pub fn mass_matrix_derivative(&self, q: &Vec2, dq: &Vec2) -> Mat2 {
        let k = self.m2 * self.a1 * self.a2 * q[1].sin() * dq[1];
        Mat2::new(-2.0 * k, -k, -k, 0.0)
    }

    /// Kinetic energy ½ q̇ᵀ M q̇.
    pub fn kinetic_energy(&self, q: &Vec2, dq: &Vec2) -> f64 {
        0.5 * dq.dot(&(self.mass_matrix(q) * dq))
    }

    /// Potential energy P(q) with G = ∂P/∂q (zero with both links horizontal).
    pub fn potential_energy(&self, q: &Vec2) -> f64 {
        let Self { m1, m2, a1, a2, g } = *self;
        (m1 + m2) * g * a1 * q[0].sin() + m2 * g * a2 * (q[0] + q[1]).sin()
    }

    /// Scalar bounds μ1 I ≤ M(q) ≤ μ2 I valid for every q (Table 3.2.1, property 1).
    ///
    /// μ2 is the largest trace of M; μ1 = min det M / max trace M, with
    /// det M = m2 a1² a2² (m1 + m2 sin² q2) ≥ m1 m2 a1² a2².
    pub fn inertia_bounds(&self) -> (f64, f64) {
        let Self { m1, m2, a1, a2, .. } = *self;
        let trace_max = (m1 + m2) * a1 * a1 + 2.0 * m2 * a2 * a2 + 2.0 * m2 * a1 * a2;
        let det_min = m1 * m2 * a1 * a1 * a2 * a2;
        (det_min / trace_max, trace_max)
    }

    /// The regression matrix of Ex 3.4.1 (equation sheet, "[lit, derived]"):
    /// `M ζ1 + Vm ζ2 + G = W(q, q̇, ζ1, ζ2) [m1, m2]ᵀ` with `ζ1 = q̈_d + Λ ė`, `ζ2 = q̇_d + Λ e`.
    /// It is linear in the masses only; a1, a2, g are taken from `self`.
    #[inline]
    pub fn regression(&self, q: &Vec2, dq: &Vec2, zeta1: &Vec2, zeta2: &Vec2) -> Mat2 {
        let Self { a1, a2, g, .. } = *self;
        let c1 = q[0].cos();
        let c2 = q[1].cos();
        let s2 = q[1].sin();
        let c12 = (q[0] + q[1]).cos();
        let w11 = a1 * a1 * zeta1[0] + a1 * g * c1;
        let w12 = (a1 * a1 + a2 * a2 + 2.0 * a1 * a2 * c2) * zeta1[0]
            + (a2 * a2 + a1 * a2 * c2) * zeta1[1]
            - a1 * a2 * s2 * (dq[1] * zeta2[0] + (dq[0] + dq[1]) * zeta2[1])
            + a2 * g * c12
            + a1 * g * c1;
        let w22 = (a2 * a2 + a1 * a2 * c2) * zeta1[0]
            + a2 * a2 * zeta1[1]
            + a1 * a2 * s2 * dq[0] * zeta2[0]
            + a2 * g * c12;
        Mat2::new(w11, w12, 0.0, w22)
    }

    /// The deliberately wrong regression of the book's "unmodelled dynamics" case of Ex 3.4.1
    /// (Fig. 3.4.4). The extract says one entry of W was given an incorrect value and "the rest
    /// of W(x) was not changed", but the OCR loses which entry. **Reconstruction** (documented
    /// choice): `W11 = a1² ζ1₁`, i.e. the gravity term `a1 g cos q1` of link 1 is left out of the
    /// model, so part of the dynamics that m1 multiplies is unmodelled. The estimates can then no
    /// longer converge to the true masses and tracking degrades, as the book reports.
    #[inline]
    pub fn regression_unmodelled(&self, q: &Vec2, dq: &Vec2, zeta1: &Vec2, zeta2: &Vec2) -> Mat2 {
        let mut w = self.regression(q, dq, zeta1, zeta2);
        w[(0, 0)] = self.a1 * self.a1 * zeta1[0];
        w
    }
}

/// Solves the 2×2 system `M x = b` in closed form (M is symmetric positive definite here).
#[inline]
pub fn solve2(m: &Mat2, b: &Vec2) -> Vec2 {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vec2::new(
        (m[(1, 1)] * b[0] - m[(0, 1)] * b[1]) / det,
        (m[(0, 0)] * b[1] - m[(1, 0)] * b[0]) / det,
    )
}

/// sgn with sgn(0) = 0 (Coulomb friction F_c sgn(q̇) and the FLNN physics basis).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
