//! The sample an n-joint arm law sees and the n-joint law trait: the same sampled-data
//! contract as the two-link laws (docs/semantics.md), [`JointLaw::torque`] at t_k, then
//! [`JointLaw::advance`] by one forward-Euler step. Vectors hold [`MAX_JOINTS`] entries; those
//! beyond the arm's n joints are zero and stay zero.

use shared_types::rigid_body::JointVec;
pub use shared_types::sample::MAX_JOINTS;

/// One sample at t_k of an n-joint arm: the measured joint state and the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample {
    /// Number of joints n.
    pub n: usize,
    pub q: JointVec,
    pub dq: JointVec,
    pub qd: JointVec,
    pub dqd: JointVec,
    pub ddqd: JointVec,
}

impl JointSample {
    /// All-zero sample of `n` joints.
    pub fn zeros(n: usize) -> Self {
        let z = JointVec::zeros();
        Self {
            n,
            q: z,
            dq: z,
            qd: z,
            dqd: z,
            ddqd: z,
        }
    }
    /// Tracking error e = q_d − q.
    #[inline]
    pub fn e(&self) -> JointVec {
        self.qd - self.q
    }
    /// Velocity error ė = q̇_d − q̇.
    #[inline]
    pub fn de(&self) -> JointVec {
        self.dqd - self.dq
    }
    /// The filtered error r = ė + Λ e with Λ = λ I (equation sheet, "Notation").
    #[inline]
    pub fn r(&self, lambda: f64) -> JointVec {
        self.de() + self.e() * lambda
    }
}

/// An n-joint control law under the sampled-data contract.
pub trait JointLaw {
    /// τ_k from the sample at t_k into `tau[..n]` (the rest is left zero). Remembers what
    /// [`advance`](Self::advance) needs.
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec);
    /// Moves the internal state from t_k to t_{k+1}: one forward-Euler step of length `h` with
    /// the derivatives of the last sample. Laws without state do nothing.
    fn advance(&mut self, _h: f64) {}
    /// ‖r‖ of the last sample.
    fn r_norm(&self) -> f64;
    /// Names of the values [`state_values`](Self::state_values) writes.
    fn state_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Writes the current internal state values into `out[..state_names().len()]`.
    fn state_values(&self, _out: &mut [f64]) {}
}
