//! [`JointController`]: the closed set of n-joint arm laws a scenario on a URDF plant can
//! select, its builder from a `[controller]` table and its saved state ([`JointLearned`]).

use crate::arm::joints::functional_link::{JointFlnn, JointFlnnGains, JointFlnnLearned};
use crate::arm::joints::law::{JointLaw, JointSample, MAX_JOINTS};
use crate::arm::joints::model_based::{
    BelievedArm, JointComputedTorque, JointModelLearned, JointPdGravity, JointRobustSaturation,
};
use crate::arm::joints::partitioned::{JointPartitionedLearned, JointPartitionedNn};
use crate::arm::joints::pd::{JointNoNn, JointPd};
use crate::arm::joints::two_layer::{JointTwoLayerLearned, JointTwoLayerNn};
use crate::arm::nn::two_layer::{InitialWeights, TwoLayerGains};
use crate::build_error::BuildError;
use crate::saved_state::{self, SavedState, StateError};
use serde::{Deserialize, Serialize};
use shared_types::config::{ControllerConfig, FlnnBasis, MAX_HIDDEN};
use shared_types::rigid_body::JointVec;

/// Every n-joint law.
#[derive(Debug, Clone, PartialEq)]
pub enum JointController {
    IndependentJointPd(JointPd),
    NoNn(JointNoNn),
    Flnn(Box<JointFlnn>),
    TwoLayerNn(Box<JointTwoLayerNn>),
    PartitionedNn(Box<JointPartitionedNn>),
    PdComputedTorque(Box<JointComputedTorque>),
    PidComputedTorque(Box<JointComputedTorque>),
    PdGravity(Box<JointPdGravity>),
    RobustSaturation(Box<JointRobustSaturation>),
}

macro_rules! dispatch {
    ($self:ident, $c:ident => $e:expr) => {
        match $self {
            JointController::IndependentJointPd($c) => $e,
            JointController::NoNn($c) => $e,
            JointController::Flnn($c) => $e,
            JointController::TwoLayerNn($c) => $e,
            JointController::PartitionedNn($c) => $e,
            JointController::PdComputedTorque($c) => $e,
            JointController::PidComputedTorque($c) => $e,
            JointController::PdGravity($c) => $e,
            JointController::RobustSaturation($c) => $e,
        }
    };
}

impl JointLaw for JointController {
    #[inline]
    fn torque(&mut self, s: &JointSample, tau: &mut JointVec) {
        dispatch!(self, c => c.torque(s, tau))
    }
    #[inline]
    fn advance(&mut self, h: f64) {
        dispatch!(self, c => c.advance(h))
    }
    fn r_norm(&self) -> f64 {
        dispatch!(self, c => c.r_norm())
    }
    fn state_names(&self) -> &'static [&'static str] {
        dispatch!(self, c => c.state_names())
    }
    fn state_values(&self, out: &mut [f64]) {
        dispatch!(self, c => c.state_values(out))
    }
}

impl JointController {
    /// The law of a validated `[controller]` table on an arm of `joints` joints; the
    /// model-based laws believe `model` (a URDF plant's scenario always has one to give).
    pub fn from_config(
        cfg: &ControllerConfig,
        joints: usize,
        model: Option<BelievedArm>,
    ) -> Result<Self, BuildError> {
        if !(1..=MAX_JOINTS).contains(&joints) {
            return Err(BuildError::Invalid(format!(
                "an arm of {joints} joints: the n-joint laws take 1..={MAX_JOINTS}"
            )));
        }
        let hidden_ok = |h: usize, what: &str| {
            if (1..=MAX_HIDDEN).contains(&h) {
                Ok(h)
            } else {
                Err(BuildError::Hidden {
                    hidden: h,
                    supported: format!("1..={MAX_HIDDEN}{what}"),
                })
            }
        };
        let believed = || {
            model.clone().ok_or_else(|| {
                BuildError::Invalid(format!(
                    "controller kind {} believes a model of the arm and was given none",
                    cfg.kind()
                ))
            })
        };
        Ok(match cfg {
            ControllerConfig::IndependentJointPd(c) => {
                JointController::IndependentJointPd(JointPd::new(c.kp, c.kv))
            }
            ControllerConfig::NoNn(c) => JointController::NoNn(JointNoNn::new(c.kv, c.lambda)),
            ControllerConfig::TwoLayerNn(c) => {
                let hidden = hidden_ok(c.hidden, "")?;
                JointController::TwoLayerNn(Box::new(JointTwoLayerNn::new(
                    TwoLayerGains {
                        kv: c.kv,
                        lambda: c.lambda,
                        f: c.f,
                        g: c.g,
                        kappa: c.kappa,
                        kz: c.kz,
                        zb: c.zb,
                    },
                    joints,
                    hidden,
                    c.tuning,
                    c.ideal_w_law,
                    InitialWeights::from_config(c.init, c.seed, c.init_scale),
                )))
            }
            ControllerConfig::Flnn(c) => {
                if c.basis != FlnnBasis::RandomSigmoid {
                    return Err(BuildError::Invalid(format!(
                        "controller.basis = {:?} is the closed-form two-link arm's regression (Ex 3.4.1); \
                         on an arm of {joints} joints use basis = \"random_sigmoid\"",
                        c.basis
                    )));
                }
                let hidden = hidden_ok(c.hidden.unwrap_or(0), " (basis = \"random_sigmoid\")")?;
                JointController::Flnn(Box::new(JointFlnn::new(
                    JointFlnnGains {
                        kv: c.kv,
                        lambda: c.lambda,
                        f: c.f,
                        kappa: c.kappa,
                    },
                    c.tuning,
                    joints,
                    hidden,
                    c.seed,
                )))
            }
            ControllerConfig::PdComputedTorque(c) => JointController::PdComputedTorque(Box::new(
                JointComputedTorque::new(c.kp, c.kv, 0.0, believed()?),
            )),
            ControllerConfig::PidComputedTorque(c) => JointController::PidComputedTorque(Box::new(
                JointComputedTorque::new(c.kp, c.kv, c.ki, believed()?),
            )),
            ControllerConfig::PdGravity(c) => {
                JointController::PdGravity(Box::new(JointPdGravity::new(c.kp, c.kv, believed()?)))
            }
            ControllerConfig::RobustSaturation(c) => JointController::RobustSaturation(Box::new(
                JointRobustSaturation::new(c.kv, c.lambda, c.bound, c.epsilon, believed()?),
            )),
            ControllerConfig::PartitionedNn(c) => {
                for h in [c.hidden_m, c.hidden_v, c.hidden_g] {
                    if h > shared_types::config::MAX_SUBNET_HIDDEN {
                        return Err(BuildError::Hidden {
                            hidden: h,
                            supported: format!(
                                "0..={} per subnet",
                                shared_types::config::MAX_SUBNET_HIDDEN
                            ),
                        });
                    }
                }
                JointController::PartitionedNn(Box::new(JointPartitionedNn::from_config(c, joints)))
            }
            ControllerConfig::Adaptive(_) => {
                return Err(BuildError::Invalid(format!(
                "controller kind {} is written for the closed-form two-link arm (its regression \
                     matrix is that arm's, Ex 3.4.1); it runs on a URDF plant of 2 joints with \
                     `controller.model`, not on an arm of {joints} joints",
                cfg.kind()
            )))
            }
            other => {
                return Err(BuildError::WrongPlant {
                    controller: other.kind(),
                    plant: "urdf",
                })
            }
        })
    }

    /// The scenario `kind` of the law.
    pub fn kind_name(&self) -> &'static str {
        match self {
            JointController::IndependentJointPd(_) => "independent_joint_pd",
            JointController::NoNn(_) => "no_nn",
            JointController::Flnn(_) => "flnn",
            JointController::TwoLayerNn(_) => "two_layer_nn",
            JointController::PartitionedNn(_) => "partitioned_nn",
            JointController::PdComputedTorque(_) => "pd_computed_torque",
            JointController::PidComputedTorque(_) => "pid_computed_torque",
            JointController::PdGravity(_) => "pd_gravity",
            JointController::RobustSaturation(_) => "robust_saturation",
        }
    }
}

/// The mutable state of a [`JointController`], one variant per law (see [`saved_state`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum JointLearned {
    IndependentJointPd(f64),
    NoNn(f64),
    Flnn(Box<JointFlnnLearned>),
    TwoLayerNn(Box<JointTwoLayerLearned>),
    PartitionedNn(Box<JointPartitionedLearned>),
    PdComputedTorque(JointModelLearned),
    PidComputedTorque(JointModelLearned),
    PdGravity(JointModelLearned),
    RobustSaturation(JointModelLearned),
}

impl JointController {
    /// The law's mutable state.
    pub fn learned(&self) -> JointLearned {
        match self {
            JointController::IndependentJointPd(c) => JointLearned::IndependentJointPd(c.learned()),
            JointController::NoNn(c) => JointLearned::NoNn(c.learned()),
            JointController::Flnn(c) => JointLearned::Flnn(Box::new(c.learned())),
            JointController::TwoLayerNn(c) => JointLearned::TwoLayerNn(Box::new(c.learned())),
            JointController::PartitionedNn(c) => JointLearned::PartitionedNn(Box::new(c.learned())),
            JointController::PdComputedTorque(c) => JointLearned::PdComputedTorque(c.learned()),
            JointController::PidComputedTorque(c) => JointLearned::PidComputedTorque(c.learned()),
            JointController::PdGravity(c) => JointLearned::PdGravity(c.learned()),
            JointController::RobustSaturation(c) => JointLearned::RobustSaturation(c.learned()),
        }
    }

    /// Restores a state of the same law; a state of another law is refused.
    pub fn set_learned(&mut self, s: JointLearned) -> Result<(), StateError> {
        match (self, s) {
            (JointController::IndependentJointPd(c), JointLearned::IndependentJointPd(s)) => {
                c.set_learned(s)
            }
            (JointController::NoNn(c), JointLearned::NoNn(s)) => c.set_learned(s),
            (JointController::Flnn(c), JointLearned::Flnn(s)) => c.set_learned(*s),
            (JointController::TwoLayerNn(c), JointLearned::TwoLayerNn(s)) => c.set_learned(*s),
            (JointController::PartitionedNn(c), JointLearned::PartitionedNn(s)) => {
                c.set_learned(*s)
            }
            (JointController::PdComputedTorque(c), JointLearned::PdComputedTorque(s))
            | (JointController::PidComputedTorque(c), JointLearned::PidComputedTorque(s)) => {
                c.set_learned(s)
            }
            (JointController::PdGravity(c), JointLearned::PdGravity(s)) => c.set_learned(s),
            (JointController::RobustSaturation(c), JointLearned::RobustSaturation(s)) => {
                c.set_learned(s)
            }
            (c, s) => {
                return Err(StateError::KindMismatch {
                    saved: format!("{s:?}").split('(').next().unwrap_or("?").to_owned(),
                    ours: c.kind_name(),
                })
            }
        }
        Ok(())
    }

    /// The law's mutable state as a [`SavedState`].
    pub fn save_state(&self) -> Result<SavedState, StateError> {
        saved_state::encode(self.kind_name(), &self.learned())
    }

    /// Restores a state saved by a law built from the same configuration; on any error the
    /// law is unchanged.
    pub fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        let learned = saved_state::decode(self.kind_name(), s)?;
        let mut law = self.clone();
        law.set_learned(learned)?;
        *self = law;
        Ok(())
    }
}
