//! The arm laws as a [`LoopController`]: [`ReferencedArmController`] owns the reference
//! q_d(t), q̇_d(t), q̈_d(t), builds the [`ArmSample`] of t_k from the plant state
//! `[q1, q2, q̇1, q̇2]` and writes τ_k.

use crate::arm::controller::ArmController;
use crate::arm::law::{ArmControlLaw, ArmSample};
use crate::arm::urdf_plant_model::urdf_plant_model;
use crate::build_error::BuildError;
use crate::loop_controller::LoopController;
use crate::saved_state::{SavedState, StateError};
use shared_types::config::{PlantConfig, Scenario};
use shared_types::reference::Reference;
use shared_types::sample::MAX_STATE_VALUES;
use shared_types::Vec2;

/// An arm controller that evaluates its own reference q_d(t), q̇_d(t), q̈_d(t).
#[derive(Debug, Clone)]
pub struct ReferencedArmController {
    pub reference: Reference,
    pub law: ArmController,
    kind: &'static str,
    /// q_d, q̇_d, q̈_d evaluated by [`LoopController::prepare`] for the time it was told; taken
    /// by the next `control` if its t is that one bit for bit.
    prepared: Option<(f64, ReferenceAt)>,
}

/// q_d(t), q̇_d(t), q̈_d(t).
type ReferenceAt = (Vec2, Vec2, Vec2);

impl ReferencedArmController {
    pub fn new(reference: Reference, law: ArmController, kind: &'static str) -> Self {
        Self {
            reference,
            law,
            kind,
            prepared: None,
        }
    }

    /// The controller of a validated scenario with the two-link arm.
    pub fn from_scenario(s: &Scenario) -> Result<Self, BuildError> {
        let plant_model = match &s.plant {
            PlantConfig::TwoLinkArm(arm) => arm.params(),
            PlantConfig::Urdf(_) => urdf_plant_model(&s.controller)?,
            _ => {
                return Err(BuildError::WrongPlant {
                    controller: s.controller.kind(),
                    plant: s.plant.kind(),
                })
            }
        };
        Ok(Self::new(
            Reference::from_config(&s.reference),
            ArmController::from_config(&s.controller, &plant_model)?,
            s.controller.kind(),
        ))
    }
}

impl LoopController for ReferencedArmController {
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        let (qd, dqd, ddqd) = match self.prepared.take() {
            Some((at, r)) if at.to_bits() == t.to_bits() => r,
            _ => self.reference.joint2(t),
        };
        let sample = ArmSample {
            q: Vec2::new(x[0], x[1]),
            dq: Vec2::new(x[2], x[3]),
            qd,
            dqd,
            ddqd,
        };
        let tau = self.law.torque(&sample);
        u[0] = tau[0];
        u[1] = tau[1];
    }
    #[inline]
    fn advance(&mut self, h: f64) {
        self.law.advance(h);
    }
    /// The reference's sines and cosines at t_{k+1} (≈ 40 ns for Ex 4.3.1), before x_{k+1}.
    fn prepare(&mut self, t_next: f64) {
        self.prepared = Some((t_next, self.reference.joint2(t_next)));
    }
    fn r_norm(&self) -> f64 {
        self.law.r_norm()
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.law.state_names()
    }
    fn state_values(&self, out: &mut [f64]) {
        debug_assert!(out.len() >= MAX_STATE_VALUES.min(self.state_names().len()));
        self.law.state_values(out)
    }
    fn kind(&self) -> &'static str {
        self.kind
    }
    fn save_state(&self) -> Result<SavedState, StateError> {
        self.law.save_state()
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        self.law.restore_state(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn ex4_3_1() -> ReferencedArmController {
        let p =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ex4_3_1_two_layer_nn.toml");
        ReferencedArmController::from_scenario(&Scenario::load(p).unwrap()).unwrap()
    }

    /// A prepared reference gives the torque and the weights of an unprepared one bit for bit;
    /// one prepared for another t is not used (the process's t_{k+1} = (k+1)·h is the plant's).
    #[test]
    fn prepare_changes_no_bit() {
        let (mut plain, mut prepared) = (ex4_3_1(), ex4_3_1());
        let h = 1e-3;
        for k in 0..2000u64 {
            let t = k as f64 * h;
            let x = [0.3 * t.sin(), 0.7 * t.cos(), 0.1 * t.cos(), -0.2 * t];
            let (mut u1, mut u2) = ([0.0; 2], [0.0; 2]);
            plain.control(t, &x, &mut u1);
            prepared.control(t, &x, &mut u2);
            assert_eq!(u1.map(f64::to_bits), u2.map(f64::to_bits), "k = {k}");
            plain.advance(h);
            prepared.advance(h);
            // every third step a wrong time: control must evaluate the reference itself
            let next = if k % 3 == 0 {
                (k + 2) as f64 * h
            } else {
                (k + 1) as f64 * h
            };
            prepared.prepare(next);
        }
        let (mut v1, mut v2) = ([0.0; 4], [0.0; 4]);
        plain.state_values(&mut v1);
        prepared.state_values(&mut v2);
        assert_eq!(v1.map(f64::to_bits), v2.map(f64::to_bits));
        assert!(v1[0] > 0.0, "the weights moved: {v1:?}");
    }
}
