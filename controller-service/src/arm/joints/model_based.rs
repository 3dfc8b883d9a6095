//! The chapter 3 laws that believe a model of the arm, on n joints, with the model a URDF
//! chain (`controller.urdf_model`, by default the plant's own arm): the terms are the
//! rigid-body algorithms of `shared_types::rigid_body` (RNEA, Featherstone 2008 §5.3), so no
//! closed form is needed.
//!
//! * [`JointComputedTorque`], §3.3 / Ex 3.3.1 and its PID variant:
//!   `τ = M̂(q) u + V̂m(q, q̇) q̇ + Ĝ(q) + F̂(q̇)`, `u = q̈_d + Kv ė + Kp e (+ Ki ε)`, `ε̇ = e`. The
//!   first three terms are one inverse-dynamics pass of the believed arm with q̈ = u; F̂ is its
//!   URDF friction. With the exact model the error obeys `ë + Kv ė + Kp e (+ Ki ε) = 0` on every
//!   joint; with a wrong one (a mass scale, another file) it does not, which is the point of
//!   §3.3's robustness discussion. Run at a long period, this is the digital CT of Ex 3.3.4.
//! * [`JointPdGravity`], §3.3.3: `τ = Kv ė + Kp e + Ĝ(q)`.
//! * [`JointRobustSaturation`], eq. (3.4.16): `τ = f̂ + Kv r − v`, `−v = r F/max(‖r‖, ε)`,
//!   with f̂ = Ĝ(q) and F a constant bound on ‖f − f̂‖ (the two-link law's simplification).

use crate::arm::joints::law::{JointLaw, JointSample};
use crate::arm::joints::pd::pd_r_norm;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use shared_types::rigid_body::rnea::{gravity_torque, rnea};
use shared_types::rigid_body::{Chain, JointVec};

/// The arm a law believes: a chain and the gravity it is in.
#[derive(Debug, Clone, PartialEq)]
pub struct BelievedArm {
    pub chain: Chain,
    pub gravity: Vector3<f64>,
}

impl BelievedArm {
    /// `M̂(q) u + V̂m q̇ + Ĝ + F̂(q̇)`: inverse dynamics with q̈ = u, plus the believed friction.
    #[inline]
    pub fn computed_torque(&self, s: &JointSample, u: &JointVec) -> JointVec {
        rnea(&self.chain, &self.gravity, &s.q, &s.dq, u) + self.chain.friction_torque(&s.dq)
    }
    /// Ĝ(q).
    #[inline]
    pub fn gravity(&self, q: &JointVec) -> JointVec {
        gravity_torque(&self.chain, &self.gravity, q)
    }
}

/// PD (ki = 0) or PID computed torque on the believed arm.
#[derive(Debug, Clone, PartialEq)]
pub struct JointComputedTorque {
    pub kp: f64,
    pub kv: f64,
    pub ki: f64,
    pub model: BelievedArm,
    /// ε = ∫ e dt (PID only).
    pub integral: JointVec,
    last_e: JointVec,
    r_norm: f64,
}

impl JointComputedTorque {
    pub fn new(kp: f64, kv: f64, ki: f64, model: BelievedArm) -> Self {
        Self {
            kp,
            kv,
            ki,
            model,
            integral: JointVec::zeros(),
            last_e: JointVec::zeros(),
            r_norm: 0.0,
        }
    }
}

impl JointLaw for JointComputedTorque {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let e = s.e();
        self.last_e = e;
        self.r_norm = pd_r_norm(s, self.kp, self.kv);
        let mut u = s.ddqd + s.de() * self.kv + e * self.kp;
        if self.ki != 0.0 {
            u += self.integral * self.ki;
        }
        *tau = self.model.computed_torque(s, &u);
    }
    fn advance(&mut self, h: f64) {
        if self.ki != 0.0 {
            self.integral += self.last_e * h;
        }
    }
    fn r_norm(&self) -> f64 {
        self.r_norm
    }
    fn state_names(&self) -> &'static [&'static str] {
        if self.ki != 0.0 {
            &["integral_norm"]
        } else {
            &[]
        }
    }
    fn state_values(&self, out: &mut [f64]) {
        if self.ki != 0.0 {
            out[0] = self.integral.norm();
        }
    }
}

/// PD-gravity on the believed arm.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPdGravity {
    pub kp: f64,
    pub kv: f64,
    pub model: BelievedArm,
    r_norm: f64,
}

impl JointPdGravity {
    pub fn new(kp: f64, kv: f64, model: BelievedArm) -> Self {
        Self {
            kp,
            kv,
            model,
            r_norm: 0.0,
        }
    }
}

impl JointLaw for JointPdGravity {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        self.r_norm = pd_r_norm(s, self.kp, self.kv);
        *tau = s.de() * self.kv + s.e() * self.kp + self.model.gravity(&s.q);
    }
    fn r_norm(&self) -> f64 {
        self.r_norm
    }
}

/// Robust saturation (3.4.16) with f̂ = Ĝ(q).
#[derive(Debug, Clone, PartialEq)]
pub struct JointRobustSaturation {
    pub kv: f64,
    pub lambda: f64,
    /// F(x), the bound on ‖f − f̂‖.
    pub bound: f64,
    /// ε, the saturation width.
    pub epsilon: f64,
    pub model: BelievedArm,
    r_norm: f64,
}

impl JointRobustSaturation {
    pub fn new(kv: f64, lambda: f64, bound: f64, epsilon: f64, model: BelievedArm) -> Self {
        Self {
            kv,
            lambda,
            bound,
            epsilon,
            model,
            r_norm: 0.0,
        }
    }
}

impl JointLaw for JointRobustSaturation {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        let r = s.r(self.lambda);
        let rn = r.norm();
        self.r_norm = rn;
        // −v = r F / max(‖r‖, ε): the two cases of (3.4.16) in one expression.
        let minus_v = r * (self.bound / rn.max(self.epsilon));
        *tau = self.model.gravity(&s.q) + r * self.kv + minus_v;
    }
    fn r_norm(&self) -> f64 {
        self.r_norm
    }
}

/// The mutable state of the model-based laws: ∫e, the last e and ‖r‖.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointModelLearned {
    integral: JointVec,
    last_e: JointVec,
    r_norm: f64,
}

impl JointComputedTorque {
    pub(crate) fn learned(&self) -> JointModelLearned {
        JointModelLearned {
            integral: self.integral,
            last_e: self.last_e,
            r_norm: self.r_norm,
        }
    }
    pub(crate) fn set_learned(&mut self, s: JointModelLearned) {
        self.integral = s.integral;
        self.last_e = s.last_e;
        self.r_norm = s.r_norm;
    }
}

macro_rules! r_norm_only {
    ($($t:ty),*) => {$(
        impl $t {
            pub(crate) fn learned(&self) -> JointModelLearned {
                JointModelLearned {
                    integral: JointVec::zeros(),
                    last_e: JointVec::zeros(),
                    r_norm: self.r_norm,
                }
            }
            pub(crate) fn set_learned(&mut self, s: JointModelLearned) {
                self.r_norm = s.r_norm;
            }
        }
    )*};
}
r_norm_only!(JointPdGravity, JointRobustSaturation);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::classical::computed_torque::computed_torque;
    use crate::arm::law::ArmSample;
    use shared_types::rigid_body::urdf::parse_urdf;
    use shared_types::two_link_arm::ArmParams;
    use shared_types::Vec2;

    fn two_link() -> BelievedArm {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/two_link.urdf");
        let chain = parse_urdf(&std::fs::read_to_string(path).unwrap(), path).unwrap();
        BelievedArm {
            chain,
            gravity: Vector3::new(0.0, -9.8, 0.0),
        }
    }

    /// On the book's arm (robots/two_link.urdf) the URDF-believed computed torque is the
    /// closed-form M u + Vm q̇ + G of Ex 3.3.1.
    #[test]
    fn computed_torque_on_the_two_link_urdf_is_the_closed_form_one() {
        let arm = two_link();
        let p = ArmParams::default();
        for k in 0..50 {
            let t = k as f64 * 0.37;
            let s2 = ArmSample {
                q: Vec2::new(t.sin(), 0.7 * t.cos()),
                dq: Vec2::new(-0.3 * t, 1.1),
                qd: Vec2::zeros(),
                dqd: Vec2::zeros(),
                ddqd: Vec2::zeros(),
            };
            let u = Vec2::new((2.0 * t).cos(), -t.sin());
            let closed = computed_torque(&p, &s2, &u);
            let mut s = JointSample::zeros(2);
            let mut un = JointVec::zeros();
            for i in 0..2 {
                s.q[i] = s2.q[i];
                s.dq[i] = s2.dq[i];
                un[i] = u[i];
            }
            let ours = arm.computed_torque(&s, &un);
            for i in 0..2 {
                assert!((ours[i] - closed[i]).abs() < 1e-9 * (1.0 + closed[i].abs()));
            }
        }
    }

    /// With a model 20 % heavy the computed torque of a still arm is 20 % larger (gravity
    /// scales with the mass).
    #[test]
    fn a_mass_scale_scales_the_believed_torque() {
        let exact = two_link();
        let mut heavy = two_link();
        heavy.chain.scale_inertia(1.2);
        let mut s = JointSample::zeros(2);
        s.q[0] = 0.3;
        s.q[1] = -0.4;
        let (a, b) = (exact.gravity(&s.q), heavy.gravity(&s.q));
        for i in 0..2 {
            assert!((b[i] - 1.2 * a[i]).abs() < 1e-9 * a[i].abs());
        }
    }
}
