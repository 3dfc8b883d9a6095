//! The model-free PD laws on n joints:
//!
//! * [`JointPd`], classical independent-joint PD (§3.3.3): `τ = Kv ė + Kp e`, each joint on its
//!   own, no model at all.
//! * [`JointNoNn`], the PD outer loop of chapter 4 with nothing compensating f(x) (the "no NN"
//!   baseline): `τ = Kv r`, `r = ė + Λ e` — the Table 4.3.2 controller with its net removed, so
//!   the same Kv and Λ compare the two.

use crate::arm::joints::law::{JointLaw, JointSample};
use serde::{Deserialize, Serialize};
use shared_types::rigid_body::JointVec;

/// Independent-joint PD, §3.3.3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointPd {
    pub kp: f64,
    pub kv: f64,
    r_norm: f64,
}

impl JointPd {
    pub fn new(kp: f64, kv: f64) -> Self {
        Self {
            kp,
            kv,
            r_norm: 0.0,
        }
    }
}

/// ‖ė + (Kp/Kv) e‖: the filtered error of a PD law (Kv r = Kv ė + Kp e).
#[inline]
pub(crate) fn pd_r_norm(s: &JointSample, kp: f64, kv: f64) -> f64 {
    let ratio = if kv > 0.0 { kp / kv } else { 0.0 };
    (s.de() + s.e() * ratio).norm()
}

impl JointLaw for JointPd {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        self.r_norm = pd_r_norm(s, self.kp, self.kv);
        *tau = s.de() * self.kv + s.e() * self.kp;
    }
    fn r_norm(&self) -> f64 {
        self.r_norm
    }
}

/// The chapter 4 baseline `τ = Kv r`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointNoNn {
    pub kv: f64,
    pub lambda: f64,
    r_norm: f64,
}

impl JointNoNn {
    pub fn new(kv: f64, lambda: f64) -> Self {
        Self {
            kv,
            lambda,
            r_norm: 0.0,
        }
    }
}

impl JointLaw for JointNoNn {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let r = s.r(self.lambda);
        self.r_norm = r.norm();
        *tau = r * self.kv;
    }
    fn r_norm(&self) -> f64 {
        self.r_norm
    }
}

/// The mutable state of the stateless laws: ‖r‖ of the last sample.
macro_rules! r_norm_state {
    ($($t:ty),*) => {$(
        impl $t {
            pub(crate) fn learned(&self) -> f64 {
                self.r_norm
            }
            pub(crate) fn set_learned(&mut self, r_norm: f64) {
                self.r_norm = r_norm;
            }
        }
    )*};
}
r_norm_state!(JointPd, JointNoNn);

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> JointSample {
        let mut s = JointSample::zeros(n);
        for i in 0..n {
            s.q[i] = 0.1 * i as f64;
            s.dq[i] = -0.2 * i as f64;
            s.qd[i] = 0.3;
            s.dqd[i] = 0.5;
        }
        s
    }

    #[test]
    fn pd_acts_joint_by_joint_and_leaves_the_unused_joints_zero() {
        let s = sample(7);
        let (mut pd, mut nonn) = (JointPd::new(50.0, 10.0), JointNoNn::new(10.0, 5.0));
        let (mut a, mut b) = (JointVec::zeros(), JointVec::zeros());
        pd.torque(&s, &mut a);
        nonn.torque(&s, &mut b);
        for i in 0..7 {
            let (e, de) = (s.qd[i] - s.q[i], s.dqd[i] - s.dq[i]);
            assert_eq!(a[i], de * 10.0 + e * 50.0);
            assert_eq!(b[i], (de + e * 5.0) * 10.0);
        }
        assert!(a.iter().skip(7).chain(b.iter().skip(7)).all(|v| *v == 0.0));
        // Kv r = Kv ė + Kv Λ e: the two laws agree for Kp = Kv λ.
        assert!((a - b).amax() < 1e-12);
        assert_eq!(pd.r_norm(), nonn.r_norm());
    }
}
