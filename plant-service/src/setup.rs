//! Plant and controller of a validated scenario.

use crate::plant::Plant;
use crate::two_link_arm::TwoLinkArm;
use controller_service::LoopController;
use shared_types::config::{PlantConfig, Scenario};

/// The scenario's plant in its initial state.
pub fn build_plant(s: &Scenario) -> Box<dyn Plant> {
    match &s.plant {
        PlantConfig::TwoLinkArm(cfg) => Box::new(TwoLinkArm::from_config(cfg, s.run.substeps)),
    }
}

/// The scenario's controller with its reference.
pub fn build_controller(s: &Scenario) -> Box<dyn LoopController> {
    controller_service::build_loop_controller(s)
}
