//! Rigid-body dynamics of a serial arm of revolute and prismatic joints, the standard algorithms
//! of Featherstone, *Rigid Body Dynamics Algorithms* (2008), on fixed-size nalgebra types:
//!
//! * [`rnea`]: inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) (recursive Newton–Euler, §5.3),
//!   and from it the bias C(q, q̇) q̇ + G(q) and the gravity G(q).
//! * [`crba`]: the joint-space inertia matrix M(q) (composite rigid body, §6.2).
//! * [`forward_dynamics`]: q̈ = M⁻¹ (τ − bias) by a Cholesky solve of M.
//! * [`kinematics`]: each body's pose, the energies (for checks).
//! * [`urdf`]: a [`Chain`] from a URDF file.
//!
//! In the book's notation (Table 3.2.1) M(q) q̈ + Vm(q, q̇) q̇ + F(q̇) + G(q) = τ: the bias is
//! Vm q̇ + G; the friction F(q̇) of each joint is [`Chain::friction_torque`], kept apart because
//! it is the plant's, not the rigid body's. No evaluation allocates.

pub mod crba;
pub mod forward_dynamics;
pub mod kinematics;
pub mod rnea;
pub mod spatial;
pub mod urdf;

use nalgebra::{SMatrix, SVector, Vector3};
use spatial::{axis_rotation, Pose, Spatial, Spatial6, Transform};

/// Most joints a chain may have (the messages and per-step buffers are sized by the same
/// maximum); the 12×12 matrices stay on the stack.
pub use crate::sample::MAX_JOINTS;

/// Joint-space vector (only the first [`Chain::joints`] entries are used; the rest are zero).
pub type JointVec = SVector<f64, MAX_JOINTS>;
/// Joint-space matrix (only the leading n×n block is used; the rest is zero).
pub type JointMat = SMatrix<f64, MAX_JOINTS, MAX_JOINTS>;

/// How a joint moves its child body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by q (rad) about the axis.
    Revolute,
    /// Translation by q (m) along the axis.
    Prismatic,
}

/// One joint and the rigid body it moves, as given to [`Chain::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    /// Unit axis in the joint's (= child body's) frame.
    pub axis: Vector3<f64>,
    /// Pose of the joint frame at q = 0 in the parent body's frame.
    pub origin: Pose,
    /// Spatial inertia of the child body (with every link rigidly fixed to it) about the joint
    /// frame's origin, in that frame ([`spatial::inertia`]).
    pub inertia: Spatial6,
    /// Viscous friction coefficient (N·m·s/rad or N·s/m), ≥ 0.
    pub damping: f64,
    /// Coulomb friction (N·m or N), ≥ 0.
    pub friction: f64,
    /// Largest |τ| the actuator gives (N·m or N); `f64::INFINITY` when unlimited.
    pub effort: f64,
}

/// A serial chain of 1…[`MAX_JOINTS`] joints on a fixed base.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    n: usize,
    kind: [JointKind; MAX_JOINTS],
    axis: [Vector3<f64>; MAX_JOINTS],
    origin: [Pose; MAX_JOINTS],
    inertia: [Spatial6; MAX_JOINTS],
    damping: [f64; MAX_JOINTS],
    friction: [f64; MAX_JOINTS],
    effort: [f64; MAX_JOINTS],
    /// Reflected rotor inertia J_m G² of each joint's drive (kg·m² or kg), added to M_ii.
    armature: [f64; MAX_JOINTS],
    names: Vec<String>,
}

/// Why [`Chain::new`] refused its joints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    #[error("a chain needs at least one moving joint")]
    Empty,
    #[error("{count} moving joints, more than the maximum of {MAX_JOINTS}")]
    TooManyJoints { count: usize },
}

impl Chain {
    /// The chain of `joints`, base first. The axes are taken as given (unit length).
    pub fn new(joints: &[ChainJoint]) -> Result<Self, ChainError> {
        if joints.is_empty() {
            return Err(ChainError::Empty);
        }
        if joints.len() > MAX_JOINTS {
            return Err(ChainError::TooManyJoints {
                count: joints.len(),
            });
        }
        let mut c = Chain {
            n: joints.len(),
            kind: [JointKind::Revolute; MAX_JOINTS],
            axis: [Vector3::zeros(); MAX_JOINTS],
            origin: [Pose::identity(); MAX_JOINTS],
            inertia: [Spatial6::zeros(); MAX_JOINTS],
            damping: [0.0; MAX_JOINTS],
            friction: [0.0; MAX_JOINTS],
            effort: [f64::INFINITY; MAX_JOINTS],
            armature: [0.0; MAX_JOINTS],
            names: joints.iter().map(|j| j.name.clone()).collect(),
        };
        for (i, j) in joints.iter().enumerate() {
            c.kind[i] = j.kind;
            c.axis[i] = j.axis;
            c.origin[i] = j.origin;
            c.inertia[i] = j.inertia;
            c.damping[i] = j.damping;
            c.friction[i] = j.friction;
            c.effort[i] = j.effort;
        }
        Ok(c)
    }

    /// Number of moving joints n.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// The joints' names, base first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn kind(&self, i: usize) -> JointKind {
        self.kind[i]
    }

    /// Body `i`'s spatial inertia about its joint frame.
    pub fn inertia(&self, i: usize) -> &Spatial6 {
        &self.inertia[i]
    }

    /// Sets each joint's armature (the drive's reflected rotor inertia J_m G², MuJoCo's joint
    /// `armature`): M(q) gains it on its diagonal and inverse dynamics the torque
    /// `armature_i q̈_i`. URDF has no element for it; the scenario's `plant.armature` gives it.
    /// Entries beyond the chain's joints are ignored.
    pub fn set_armature(&mut self, armature: &[f64]) {
        for (a, v) in self.armature.iter_mut().zip(armature).take(self.n) {
            *a = *v;
        }
    }

    /// Joint `i`'s armature (0 unless [`Chain::set_armature`] gave one).
    pub fn armature(&self, i: usize) -> f64 {
        self.armature[i]
    }

    /// Scales every body's spatial inertia (mass, first moment and rotational inertia) by
    /// `s`: the same arm with every link `s` times as heavy (a model believed `s − 1` off).
    /// Friction, effort and armature are kept.
    pub fn scale_inertia(&mut self, s: f64) {
        for i in 0..self.n {
            self.inertia[i] *= s;
        }
    }

    /// Joint `i`'s actuator limit |τ_i| ≤ effort (`f64::INFINITY` when unlimited).
    pub fn effort(&self, i: usize) -> f64 {
        self.effort[i]
    }

    /// Viscous and Coulomb friction coefficients of joint `i`.
    pub fn friction_coefficients(&self, i: usize) -> (f64, f64) {
        (self.damping[i], self.friction[i])
    }

    /// F(q̇) of the book's arm model: `damping_i q̇_i + friction_i sgn(q̇_i)` (sgn(0) = 0).
    pub fn friction_torque(&self, dq: &JointVec) -> JointVec {
        let mut f = JointVec::zeros();
        for i in 0..self.n {
            let s = if dq[i] > 0.0 {
                1.0
            } else if dq[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            f[i] = self.damping[i] * dq[i] + self.friction[i] * s;
        }
        f
    }

    /// Motion subspace S_i of joint `i` in its body's frame.
    #[inline]
    pub(crate) fn subspace(&self, i: usize) -> Spatial {
        let a = self.axis[i];
        match self.kind[i] {
            JointKind::Revolute => Spatial::new(a[0], a[1], a[2], 0.0, 0.0, 0.0),
            JointKind::Prismatic => Spatial::new(0.0, 0.0, 0.0, a[0], a[1], a[2]),
        }
    }

    /// Pose of body `i`'s frame in its parent's frame at joint position `q`.
    #[inline]
    pub(crate) fn joint_pose(&self, i: usize, q: f64) -> Pose {
        let o = &self.origin[i];
        match self.kind[i] {
            JointKind::Revolute => Pose {
                rot: o.rot * axis_rotation(&self.axis[i], q),
                pos: o.pos,
            },
            JointKind::Prismatic => Pose {
                rot: o.rot,
                pos: o.pos + o.rot * (self.axis[i] * q),
            },
        }
    }

    /// The Plücker transforms parent → body i for every joint at `q`.
    #[inline]
    pub(crate) fn transforms(&self, q: &JointVec) -> [Transform; MAX_JOINTS] {
        let mut x = [Transform {
            e: nalgebra::Matrix3::identity(),
            r: Vector3::zeros(),
        }; MAX_JOINTS];
        for (i, xi) in x.iter_mut().enumerate().take(self.n) {
            *xi = self.joint_pose(i, q[i]).to_child();
        }
        x
    }
}

#[cfg(test)]
mod consistency_tests;
#[cfg(test)]
pub(crate) mod test_chains;
#[cfg(test)]
mod urdf_tests;
