//! The n-joint laws as a [`LoopController`]: [`ReferencedJointController`] owns the reference
//! q_d(t), q̇_d(t), q̈_d(t) of n channels, builds the [`JointSample`] of t_k from the plant state
//! `[q1…qn, q̇1…q̇n]` and writes τ_k into `u[..n]`.

use crate::arm::joints::controller::{JointController, JointLearned};
use crate::arm::joints::law::{JointLaw, JointSample};
use crate::arm::joints::model_based::BelievedArm;
use crate::build_error::BuildError;
use crate::loop_controller::LoopController;
use crate::saved_state::{SavedState, StateError};
use nalgebra::Vector3;
use shared_types::config::{PlantConfig, Scenario};
use shared_types::reference::Reference;
use shared_types::rigid_body::JointVec;

/// An n-joint arm controller that evaluates its own reference.
#[derive(Debug, Clone)]
pub struct ReferencedJointController {
    pub reference: Reference,
    pub law: JointController,
    sample: JointSample,
    kind: &'static str,
}

impl ReferencedJointController {
    pub fn new(
        reference: Reference,
        law: JointController,
        joints: usize,
        kind: &'static str,
    ) -> Self {
        Self {
            reference,
            law,
            sample: JointSample::zeros(joints),
            kind,
        }
    }

    /// Number of joints n.
    pub fn joints(&self) -> usize {
        self.sample.n
    }

    /// The controller of a validated scenario on a URDF plant. A model-based law believes
    /// `controller.urdf_model` (default: the plant's own arm), in the plant's gravity.
    pub fn from_scenario(s: &Scenario) -> Result<Self, BuildError> {
        let PlantConfig::Urdf(plant) = &s.plant else {
            return Err(BuildError::WrongPlant {
                controller: s.controller.kind(),
                plant: s.plant.kind(),
            });
        };
        let n = plant.joints();
        let chain = match s.controller.urdf_model() {
            Some(m) => m.believed_chain(plant),
            None => plant.plant_chain(),
        };
        let model = chain.map(|chain| BelievedArm {
            chain,
            gravity: Vector3::from(plant.gravity),
        });
        let reference = Reference::from_config(&s.reference);
        if reference.len() < n {
            return Err(BuildError::Invalid(format!(
                "the reference has {} channels; the arm has {n} joints",
                reference.len()
            )));
        }
        Ok(Self::new(
            reference,
            JointController::from_config(&s.controller, n, model)?,
            n,
            s.controller.kind(),
        ))
    }
}

impl LoopController for ReferencedJointController {
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        let s = &mut self.sample;
        let n = s.n;
        s.q.as_mut_slice()[..n].copy_from_slice(&x[..n]);
        s.dq.as_mut_slice()[..n].copy_from_slice(&x[n..2 * n]);
        self.reference.joints(
            t,
            &mut s.qd.as_mut_slice()[..n],
            &mut s.dqd.as_mut_slice()[..n],
            &mut s.ddqd.as_mut_slice()[..n],
        );
        let mut tau = JointVec::zeros();
        self.law.torque(s, &mut tau);
        u[..n].copy_from_slice(&tau.as_slice()[..n]);
    }
    #[inline]
    fn advance(&mut self, h: f64) {
        self.law.advance(h);
    }
    fn r_norm(&self) -> f64 {
        self.law.r_norm()
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.law.state_names()
    }
    fn state_values(&self, out: &mut [f64]) {
        self.law.state_values(out)
    }
    fn kind(&self) -> &'static str {
        self.kind
    }
    /// The law's state with the arm's joint count, so that a state of another arm is refused.
    fn save_state(&self) -> Result<SavedState, StateError> {
        crate::saved_state::encode(
            self.law.kind_name(),
            &(self.sample.n as u64, self.law.learned()),
        )
    }
    /// Refuses a state of another law or of an arm of another joint count (naming both
    /// counts); on any error the law is unchanged.
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let (joints, learned): (u64, JointLearned) =
            crate::saved_state::decode(self.law.kind_name(), s)?;
        if joints != self.sample.n as u64 {
            return Err(StateError::Decode(format!(
                "it is the state of a {} on an arm of {joints} joints; this arm has {}",
                self.law.kind_name(),
                self.sample.n
            )));
        }
        let mut law = self.law.clone();
        law.set_learned(learned)?;
        self.law = law;
        Ok(())
    }
}
