//! Plant and controller of a validated scenario.

use crate::plant::Plant;
use crate::two_link_arm::TwoLinkArm;
use controller_service::{LoopController, ReferencedArmController};
use shared_types::config::{PlantConfig, Scenario};

/// The scenario's plant in its initial state.
pub fn build_plant(s: &Scenario) -> Box<dyn Plant> {
    match &s.plant {
        PlantConfig::TwoLinkArm(cfg) => Box::new(TwoLinkArm::from_config(cfg, s.run.substeps)),
    }
}

/// The scenario's controller with its reference.
pub fn build_controller(s: &Scenario) -> Box<dyn LoopController> {
    match &s.plant {
        PlantConfig::TwoLinkArm(_) => Box::new(ReferencedArmController::from_scenario(s)),
    }
}
