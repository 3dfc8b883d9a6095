//! The chapters 7–9 controllers of a validated scenario on the discrete Brunovsky plant: maps
//! the `[controller]` table to a law with its compiled NN sizes and wraps it in a
//! [`DiscreteLoop`](crate::discrete::tracking::DiscreteLoop). A new discrete controller kind adds
//! one arm here.

use crate::build_error::BuildError;
use crate::discrete::feedback::controller::{DiscreteFbPd, FbController, FbDesign, FbLeakage};
use crate::discrete::feedback::multilayer::MultilayerFbNets;
use crate::discrete::feedback::one_layer::OneLayerFbNets;
use crate::discrete::feedback::switching::{RobustControl, SwitchingDesign};
use crate::discrete::one_layer::OneLayerNn;
use crate::discrete::pd::DiscretePd;
use crate::discrete::three_layer::ThreeLayerNn;
use crate::discrete::tracking::{boxed, tracking_gains, with_sizes};
use crate::loop_controller::LoopController;
use shared_types::config::{
    ControllerConfig, DiscreteGProjectionKind, RateConfig, RobustControlKind, Scenario,
    SwitchingConfig,
};

/// `controller.w0` [rec]: Ŵ(0) ~ U(±half_width) entry by entry from its own SplitMix64 stream
/// (absent: Ŵ(0) = 0 as built).
fn initial_weights<const NP: usize>(
    w: &mut nalgebra::SMatrix<f64, NP, 1>,
    w0: Option<shared_types::config::InitialWeightsConfig>,
) {
    if let Some(c) = w0 {
        let mut rng = shared_types::rng::SplitMix64::new(c.seed);
        for x in w.iter_mut() {
            *x = rng.uniform(-c.half_width, c.half_width);
        }
    }
}

/// The controller of a validated scenario with the discrete Brunovsky plant. A new discrete
/// controller kind (ch. 8) adds one arm here.
pub fn build(s: &Scenario) -> Result<Box<dyn LoopController>, BuildError> {
    use ControllerConfig as C;
    match &s.controller {
        C::OpenLoop(_) => crate::brunovsky::from_scenario::build(s),
        C::DiscretePd(c) => Ok(boxed(DiscretePd, tracking_gains(&c.lambda, c.kv)?, s)),
        C::DiscreteOneLayerPe(c) => {
            let gains = tracking_gains(&c.lambda, c.kv)?;
            with_sizes!(c.hidden, NH, NP, [10 => 11, 20 => 21, 40 => 41] => {
                let mut law = OneLayerNn::<NH, NP>::table_7_2_1(c)?;
                initial_weights(&mut law.learned.net.w, c.w0);
                Ok(boxed(law, gains, s))
            })
        }
        C::DiscreteOneLayer(c) => {
            let gains = tracking_gains(&c.lambda, c.kv)?;
            with_sizes!(c.hidden, NH, NP, [10 => 11, 20 => 21, 40 => 41] => {
                let mut law = OneLayerNn::<NH, NP>::table_7_2_2(c)?;
                initial_weights(&mut law.learned.net.w, c.w0);
                Ok(boxed(law, gains, s))
            })
        }
        C::DiscreteThreeLayerPe(c) | C::DiscreteThreeLayer(c) => {
            let gains = tracking_gains(&c.lambda, c.kv)?;
            with_sizes!(c.hidden, N, P, [10 => 11, 20 => 21] => {
                Ok(boxed(ThreeLayerNn::<N, P>::from_config(c)?, gains, s))
            })
        }
        // Chapters 8 and 9.
        C::DiscreteFbPd(_)
        | C::DiscreteFbOneLayerPe(_)
        | C::DiscreteFbOneLayer(_)
        | C::DiscreteFbMultilayerPe(_)
        | C::DiscreteFbMultilayer(_)
        | C::DiscreteIdentifier(_) => build_feedback(s),
        other => Err(BuildError::WrongPlant {
            controller: other.kind(),
            plant: s.plant.kind(),
        }),
    }
}

/// The switching design of a validated `[controller.switching]` table.
pub fn switching_design(c: &SwitchingConfig) -> SwitchingDesign {
    SwitchingDesign {
        g_low: c.g_low,
        s: c.s,
        gamma: c.gamma,
        robust: match c.robust {
            RobustControlKind::CeGLow => RobustControl::CertaintyEquivalenceGLow,
            RobustControlKind::CeFloored => RobustControl::CertaintyEquivalenceFloored,
            RobustControlKind::Sign => RobustControl::Sign { mu: c.mu },
        },
    }
}

fn fb_design(
    kv: f64,
    switching: &SwitchingConfig,
    leakage: Option<FbLeakage>,
) -> Result<FbDesign, BuildError> {
    let sw = switching_design(switching);
    sw.validate()?;
    Ok(FbDesign {
        kv,
        switching: sw,
        leakage,
        g_floor: match switching.g_projection {
            DiscreteGProjectionKind::Floor => Some(switching.g_projection_margin),
            DiscreteGProjectionKind::None => None,
        },
        g_ceiling: switching.g_high,
    })
}

/// The chapter 8 / 9 controller of a validated scenario on the discrete Brunovsky plant
/// (`discrete_fb_*`, `discrete_identifier`).
pub fn build_feedback(s: &Scenario) -> Result<Box<dyn LoopController>, BuildError> {
    use ControllerConfig as C;
    match &s.controller {
        C::DiscreteFbPd(c) => Ok(boxed(
            DiscreteFbPd {
                g_nominal: c.g_nominal,
            },
            tracking_gains(&c.lambda, c.kv)?,
            s,
        )),
        C::DiscreteFbOneLayerPe(c) | C::DiscreteFbOneLayer(c) => {
            let gains = tracking_gains(&c.lambda, c.kv)?;
            let leakage = match (c.delta, c.rho) {
                (Some(d), Some(r)) => Some(FbLeakage {
                    delta: [0.0, 0.0, d],
                    rho: [0.0, 0.0, r],
                    norm: c.norm.into(),
                    g_regressor: c.g_leakage_regressor.unwrap_or_default().into(),
                }),
                _ => None,
            };
            let design = fb_design(c.kv, &c.switching, leakage)?;
            with_sizes!(c.hidden, NH, NP, [10 => 11, 20 => 21, 40 => 41] => {
                let nets = OneLayerFbNets::<NH, NP>::new(
                    c.v0_half_width,
                    c.seed,
                    c.switching.g_init,
                    (&c.rate_f).into(),
                    (&c.rate_g).into(),
                )?;
                Ok(boxed(FbController::new(design, nets), gains, s))
            })
        }
        C::DiscreteFbMultilayerPe(c) | C::DiscreteFbMultilayer(c) => {
            let gains = tracking_gains(&c.lambda, c.kv)?;
            let leakage = match (c.delta, c.rho) {
                (Some(delta), Some(rho)) => Some(FbLeakage {
                    delta,
                    rho,
                    norm: c.norm.into(),
                    g_regressor: c.g_leakage_regressor.unwrap_or_default().into(),
                }),
                _ => None,
            };
            let design = fb_design(c.kv, &c.switching, leakage)?;
            let rates = |r: &[RateConfig; 3]| [(&r[0]).into(), (&r[1]).into(), (&r[2]).into()];
            with_sizes!(c.hidden, NH, NP, [10 => 11, 20 => 21] => {
                let nets = MultilayerFbNets::<NH, NP>::new(
                    [c.w1_half_width, c.w2_half_width],
                    c.seed,
                    c.switching.g_init,
                    rates(&c.rates_f),
                    rates(&c.rates_g),
                    c.b,
                    c.kv,
                )?;
                Ok(boxed(FbController::new(design, nets), gains, s))
            })
        }
        C::DiscreteIdentifier(c) => crate::discrete::identifier::build(c, s),
        other => Err(BuildError::WrongPlant {
            controller: other.kind(),
            plant: s.plant.kind(),
        }),
    }
}
