//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3, Table 5.1), and from it
//! the bias C(q, q̇) q̇ + G(q) and the gravity torque G(q) of the arm equation
//! M(q) q̈ + Vm(q, q̇) q̇ + G(q) = τ (Table 3.2.1).

use super::spatial::{cross_force, cross_motion, Spatial, Transform};
use super::{Chain, JointVec, MAX_JOINTS};
use nalgebra::Vector3;

/// τ = M(q) q̈ + C(q, q̇) q̇ + G(q) for the base-frame gravity acceleration `gravity`
/// (e.g. `[0, 0, −9.81]`), friction excluded.
pub fn rnea(
    chain: &Chain,
    gravity: &Vector3<f64>,
    q: &JointVec,
    dq: &JointVec,
    ddq: &JointVec,
) -> JointVec {
    rnea_at(chain, &chain.transforms(q), gravity, dq, ddq)
}

/// [`rnea`] with the joint transforms at q already computed ([`Chain::transforms`]), so that
/// forward dynamics computes them once for CRBA and RNEA.
pub(crate) fn rnea_at(
    chain: &Chain,
    x: &[Transform; MAX_JOINTS],
    gravity: &Vector3<f64>,
    dq: &JointVec,
    ddq: &JointVec,
) -> JointVec {
    let n = chain.joints();
    // Gravity as a fictitious upward acceleration of the base (Featherstone §5.3).
    let a_base = Spatial::new(0.0, 0.0, 0.0, -gravity[0], -gravity[1], -gravity[2]);
    let mut f = [Spatial::zeros(); MAX_JOINTS];
    let (mut v, mut a) = (Spatial::zeros(), a_base);
    for i in 0..n {
        let s = chain.subspace(i);
        let vj = s * dq[i];
        v = x[i].motion(&v) + vj;
        a = x[i].motion(&a) + s * ddq[i] + cross_motion(&v, &vj);
        let inertia = chain.inertia(i);
        f[i] = inertia * a + cross_force(&v, &(inertia * v));
    }
    let mut tau = JointVec::zeros();
    for i in (0..n).rev() {
        tau[i] = chain.subspace(i).dot(&f[i]) + chain.armature(i) * ddq[i];
        if i > 0 {
            let back = x[i].force_back(&f[i]);
            f[i - 1] += back;
        }
    }
    tau
}

/// The bias C(q, q̇) q̇ + G(q): the torque that holds q̈ = 0 (MuJoCo's `qfrc_bias`).
pub fn bias(chain: &Chain, gravity: &Vector3<f64>, q: &JointVec, dq: &JointVec) -> JointVec {
    rnea(chain, gravity, q, dq, &JointVec::zeros())
}

/// The gravity torque G(q).
pub fn gravity_torque(chain: &Chain, gravity: &Vector3<f64>, q: &JointVec) -> JointVec {
    rnea(chain, gravity, q, &JointVec::zeros(), &JointVec::zeros())
}
