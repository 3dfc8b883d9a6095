//! The one place that maps a validated scenario to its controller: it sits above every
//! family (arm, the chapter 5 loops, Brunovsky, discrete) and each family's own builder.

use crate::arm::extensions::force_position::ForcePositionLoop;
use crate::arm::extensions::rled_backstepping::RledLoop;
use crate::arm::extensions::singular_perturbation::SingularPerturbationLoop;
use crate::arm::joints::tracking::ReferencedJointController;
use crate::arm::tracking::ReferencedArmController;
use crate::build_error::BuildError;
use crate::loop_controller::LoopController;
use shared_types::config::{ControllerConfig, PlantConfig, Scenario};

/// The controller (with its reference) of a validated scenario, for any plant kind.
pub fn build_loop_controller(s: &Scenario) -> Result<Box<dyn LoopController>, BuildError> {
    match &s.plant {
        PlantConfig::TwoLinkArm(_) => Ok(Box::new(ReferencedArmController::from_scenario(s)?)),
        PlantConfig::Urdf(_) if runs_two_link_law_on_urdf(s) => {
            Ok(Box::new(ReferencedArmController::from_scenario(s)?))
        }
        PlantConfig::Urdf(_) => Ok(Box::new(ReferencedJointController::from_scenario(s)?)),
        PlantConfig::RledArm(_) => Ok(Box::new(RledLoop::from_scenario(s)?)),
        PlantConfig::FlexibleLink(_)
            if matches!(s.controller, ControllerConfig::SingularPerturbationNn(_)) =>
        {
            Ok(Box::new(SingularPerturbationLoop::from_scenario(s)?))
        }
        PlantConfig::ConstrainedArm(_) => Ok(Box::new(ForcePositionLoop::from_scenario(s)?)),
        PlantConfig::VanDerPol(_)
        | PlantConfig::ThreeState(_)
        | PlantConfig::Cstr(_)
        | PlantConfig::FlexibleLink(_)
        | PlantConfig::DcMotor(_) => crate::brunovsky::from_scenario::build(s),
        PlantConfig::DiscreteBrunovsky(_) => crate::discrete::from_scenario::build(s),
    }
}

/// A URDF plant runs the n-joint family, except for the two-link laws that exist only for the
/// closed-form arm, on a 2-joint URDF: a law given the closed-form `controller.model`, the
/// adaptive law of Ex 3.4.1 and the FLNN's physics/exact bases (their regressions are that
/// arm's).
fn runs_two_link_law_on_urdf(s: &Scenario) -> bool {
    let PlantConfig::Urdf(u) = &s.plant else {
        return false;
    };
    let two_link_only = match &s.controller {
        ControllerConfig::Adaptive(_) => true,
        ControllerConfig::Flnn(c) => c.basis != shared_types::config::FlnnBasis::RandomSigmoid,
        c => c.closed_form_model().is_some(),
    };
    u.joints() == 2 && two_link_only
}
