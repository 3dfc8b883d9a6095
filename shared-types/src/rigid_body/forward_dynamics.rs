//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)) by CRBA, RNEA and a Cholesky solve of the
//! n×n block of M (Featherstone 2008, §6.1). M is symmetric positive definite for a chain in
//! which every joint moves mass; when it is not (a joint that moves nothing), the solve says so.

use super::crba::crba_at;
use super::rnea::rnea_at;
use super::{Chain, JointMat, JointVec};
use nalgebra::Vector3;

/// M(q) was not positive definite: pivot `joint` of the Cholesky factorisation was `pivot`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the inertia matrix is singular at joint {joint} (Cholesky pivot {pivot:e}): a joint moves no mass")]
pub struct SingularInertia {
    pub joint: usize,
    pub pivot: f64,
}

/// Solves `M x = b` for the symmetric positive definite leading n×n block of `m` in place of a
/// copy (Cholesky–Banachiewicz, M = L Lᵀ).
pub fn cholesky_solve(m: &JointMat, b: &JointVec, n: usize) -> Result<JointVec, SingularInertia> {
    let mut l = JointMat::zeros();
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            if i == j {
                // Relative floor: a pivot lost in rounding against M's own scale is singular.
                if s.is_nan() || s <= 1e-14 * m[(i, i)].abs() || s <= 0.0 {
                    return Err(SingularInertia { joint: i, pivot: s });
                }
                l[(i, i)] = s.sqrt();
            } else {
                l[(i, j)] = s / l[(j, j)];
            }
        }
    }
    let mut y = JointVec::zeros();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * y[k];
        }
        y[i] = s / l[(i, i)];
    }
    let mut x = JointVec::zeros();
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    Ok(x)
}

/// q̈ for the joint torques `tau` (friction, if any, already subtracted by the caller).
pub fn forward_dynamics(
    chain: &Chain,
    gravity: &Vector3<f64>,
    q: &JointVec,
    dq: &JointVec,
    tau: &JointVec,
) -> Result<JointVec, SingularInertia> {
    let x = chain.transforms(q);
    let rhs = tau - rnea_at(chain, &x, gravity, dq, &JointVec::zeros());
    cholesky_solve(&crba_at(chain, &x), &rhs, chain.joints())
}

#[cfg(test)]
mod tests {
    use super::super::rnea::rnea;
    use super::super::test_chains::{all, random_state, relative_error};
    use super::*;

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        for (name, chain, g) in all() {
            for seed in 0..50 {
                let (q, dq, ddq) = random_state(&chain, seed);
                let tau = rnea(&chain, &g, &q, &dq, &ddq);
                let back = forward_dynamics(&chain, &g, &q, &dq, &tau).unwrap();
                let e = relative_error(&back, &ddq);
                assert!(e < 1e-9, "{name} seed {seed}: {e:e}");
            }
        }
    }

    /// Armature adds J_i to M_ii and J_i q̈_i to the inverse dynamics; forward dynamics still
    /// inverts inverse dynamics, and scaling the inertia by s scales M (without armature) by s.
    #[test]
    fn armature_and_inertia_scale_enter_m_and_the_inverse_dynamics() {
        use super::super::crba::crba;
        for (name, plain, g) in all() {
            let mut chain = plain.clone();
            let armature: Vec<f64> = (0..chain.joints()).map(|i| 0.1 + 0.05 * i as f64).collect();
            chain.set_armature(&armature);
            for seed in 0..20 {
                let (q, dq, ddq) = random_state(&chain, seed);
                let (m0, m1) = (crba(&plain, &q), crba(&chain, &q));
                for i in 0..chain.joints() {
                    assert_eq!(m1[(i, i)], m0[(i, i)] + armature[i], "{name}");
                }
                let tau = rnea(&chain, &g, &q, &dq, &ddq);
                let extra = tau - rnea(&plain, &g, &q, &dq, &ddq);
                for i in 0..chain.joints() {
                    assert!((extra[i] - armature[i] * ddq[i]).abs() < 1e-9 * (1.0 + tau.amax()));
                }
                let back = forward_dynamics(&chain, &g, &q, &dq, &tau).unwrap();
                assert!(relative_error(&back, &ddq) < 1e-9, "{name} seed {seed}");
            }
            let mut heavy = plain.clone();
            heavy.scale_inertia(1.2);
            let (q, _, _) = random_state(&plain, 7);
            let d = crba(&heavy, &q) - crba(&plain, &q) * 1.2;
            assert!(d.amax() < 1e-12 * crba(&plain, &q).amax(), "{name}");
        }
    }

    #[test]
    fn a_singular_matrix_is_refused_not_solved() {
        let mut m = JointMat::zeros();
        m[(0, 0)] = 1.0;
        m[(0, 1)] = 1.0;
        m[(1, 0)] = 1.0;
        m[(1, 1)] = 1.0;
        let e = cholesky_solve(&m, &JointVec::zeros(), 2).unwrap_err();
        assert_eq!(e.joint, 1);
    }
}
