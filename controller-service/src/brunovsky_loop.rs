//! The chapter 2 and 6 controllers as [`LoopController`]s: each owns its reference (it
//! evaluates y_d and its derivatives up to the chain length at t_k), maps the plant's state
//! vector to the controller's and writes u_k.
//!
//! | plant | controller kinds | controller's x | reference |
//! |---|---|---|---|
//! | `van_der_pol` | `open_loop`, `feedback_linearization` (2.4.24), `nn_known_g` (Table 6.2.1), `nn_unknown_g` (Table 6.3.1) | [x1, x2] | y_d = x1_d |
//! | `three_state` | `open_loop`, `feedback_linearization` (2.4.14 / 2.4.19) | [x1, x2, x3] | y_d = x1_d |
//! | `flexible_link`, `dc_motor` | `open_loop` (constant or scheduled) | the plant state | none (y_d only recorded) |
//! | `cstr` | `open_loop`, `nn_unknown_g` | [x1, x2] (plant state `[T_K, x1, x2]` minus T_K) | T_d in K, converted to x2_d = γ(T_d/T_fd − 1) |
//!
//! The NN sizes are compile-time constants; `hidden` in a scenario selects one of the compiled
//! sizes ([`BRUNOVSKY_HIDDEN`]).

use crate::brunovsky::{Controller, ControllerState, DiagnosticValues, SignApprox};
use crate::feedback_linearization::{
    FeedbackLinearization, FlConfig, OuterLoop, ThreeStateModel, VanDerPolModel,
};
use crate::nn_known_g::{KnownGConfig, NnKnownG};
use crate::nn_unknown_g::{GProjection, GainSchedule, NetInit, NnUnknownG, UnknownGConfig};
use crate::open_loop::OpenLoop;
use crate::saved_state::{self, SavedState, StateError};
use crate::sigmoid_net::HiddenInit;
use crate::BuildError;
use crate::{LoopController, MAX_STATE_VALUES};
use shared_types::config::{
    ControllerConfig, FeedbackLinearizationConfig, GProjectionKind, HiddenInitKind, KvSchedule,
    NetInitConfig, NnKnownGConfig, NnUnknownGConfig, PlantConfig, Scenario, SignKind,
    BRUNOVSKY_HIDDEN,
};
use shared_types::reference::{Reference, MAX_DERIVATIVE};

/// How the reference (in plant output units) becomes the controller's y_d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutputMap {
    /// y_d as is.
    Identity,
    /// CSTR: T_d (K) → x2_d = γ (T_d/T_fd − 1), derivatives × γ/T_fd.
    CstrTemperature {
        /// γ.
        gamma: f64,
        /// T_fd (K).
        t_fd: f64,
    },
}

/// A ch. 2/6 controller with its reference, under the sampled-data contract.
#[derive(Debug, Clone)]
pub struct BrunovskyLoop<C: Controller> {
    /// The control law.
    pub law: C,
    reference: Reference,
    map: OutputMap,
    /// Derivatives of y_d the law uses (the chain length / relative degree).
    order: usize,
    /// Index in the plant state of the controller's first state, and how many.
    offset: usize,
    len: usize,
    kind: &'static str,
    last: Option<C::Diagnostics>,
}

impl<C: Controller> BrunovskyLoop<C>
where
    C::Diagnostics: DiagnosticValues,
{
    /// `law` reading `x[offset..offset + len]` of the plant state and the reference's
    /// derivatives up to `order`.
    pub fn new(
        law: C,
        reference: Reference,
        map: OutputMap,
        order: usize,
        offset: usize,
        len: usize,
        kind: &'static str,
    ) -> Self {
        Self {
            law,
            reference,
            map,
            order: order.min(MAX_DERIVATIVE),
            offset,
            len,
            kind,
            last: None,
        }
    }

    /// The diagnostics of the last sample.
    pub fn last_diagnostics(&self) -> Option<&C::Diagnostics> {
        self.last.as_ref()
    }
}

/// The mutable state of a [`BrunovskyLoop`]: the law's [`ControllerState`] and the diagnostics
/// of the last sample (the reference, the output map and the design are fixed at build).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LoopState<S, D> {
    /// The control law's state.
    pub law: S,
    /// The diagnostics of the last sample.
    pub last: Option<D>,
}

impl<C: ControllerState> BrunovskyLoop<C>
where
    C::Diagnostics: DiagnosticValues,
{
    /// A copy of the mutable state.
    pub fn loop_state(&self) -> LoopState<C::State, C::Diagnostics> {
        LoopState {
            law: self.law.controller_state(),
            last: self.last,
        }
    }

    /// Restores a state taken with [`BrunovskyLoop::loop_state`] from a loop built from the
    /// same scenario.
    pub fn set_loop_state(&mut self, s: LoopState<C::State, C::Diagnostics>) {
        self.law.set_controller_state(s.law);
        self.last = s.last;
    }
}

impl<C> LoopController for BrunovskyLoop<C>
where
    C: ControllerState + Send,
    C::Diagnostics: DiagnosticValues + serde::Serialize + serde::de::DeserializeOwned,
{
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        // y_d … y_d^(n) from one sin_cos; orders above n stay zero
        let all = self.reference.derivatives::<{ MAX_DERIVATIVE + 1 }>(0, t);
        let mut yd = [0.0; MAX_DERIVATIVE + 1];
        yd[..=self.order].copy_from_slice(&all[..=self.order]);
        if let OutputMap::CstrTemperature { gamma, t_fd } = self.map {
            yd[0] = gamma * (yd[0] / t_fd - 1.0);
            for v in yd.iter_mut().skip(1) {
                *v = gamma * *v / t_fd;
            }
        }
        let out = self
            .law
            .control(t, &x[self.offset..self.offset + self.len], &yd);
        u[0] = out.u;
        self.last = Some(out.diagnostics);
    }
    #[inline]
    fn advance(&mut self, h: f64) {
        self.law.advance(h);
    }
    fn r_norm(&self) -> f64 {
        self.last.map_or(0.0, |d| d.r_abs())
    }
    fn weight_norm_names(&self) -> &'static [&'static str] {
        C::WEIGHT_NORM_NAMES
    }
    fn weight_norms(&self, out: &mut [f64]) {
        self.law.weight_norms(out)
    }
    fn state_names(&self) -> &'static [&'static str] {
        C::Diagnostics::NAMES
    }
    fn state_values(&self, out: &mut [f64]) {
        let n = C::Diagnostics::NAMES.len().min(MAX_STATE_VALUES);
        match &self.last {
            Some(d) => d.values(out),
            None => out[..n].fill(0.0),
        }
    }
    fn kind(&self) -> &'static str {
        self.kind
    }
    fn save_state(&self) -> Result<SavedState, StateError> {
        saved_state::encode(self.kind, &self.loop_state())
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        self.set_loop_state(saved_state::decode(self.kind, s)?);
        Ok(())
    }
}

/// Expands `$body` (a `Result<_, BuildError>`) with `$l` bound to the compile-time hidden size
/// equal to `$h` (one of [`BRUNOVSKY_HIDDEN`]); another size is [`crate::BuildError::Hidden`].
#[macro_export]
macro_rules! with_hidden {
    ($h:expr, $l:ident => $body:expr) => {
        match $h {
            1 => {
                const $l: usize = 1;
                $body
            }
            2 => {
                const $l: usize = 2;
                $body
            }
            3 => {
                const $l: usize = 3;
                $body
            }
            4 => {
                const $l: usize = 4;
                $body
            }
            5 => {
                const $l: usize = 5;
                $body
            }
            6 => {
                const $l: usize = 6;
                $body
            }
            8 => {
                const $l: usize = 8;
                $body
            }
            10 => {
                const $l: usize = 10;
                $body
            }
            12 => {
                const $l: usize = 12;
                $body
            }
            16 => {
                const $l: usize = 16;
                $body
            }
            20 => {
                const $l: usize = 20;
                $body
            }
            h => Err($crate::BuildError::Hidden {
                hidden: h,
                supported: format!("{:?}", $crate::brunovsky_loop::HIDDEN_SIZES),
            }),
        }
    };
}

/// The compiled hidden sizes (= [`BRUNOVSKY_HIDDEN`]).
pub const HIDDEN_SIZES: &[usize] = BRUNOVSKY_HIDDEN;

/// A net's initial weights from the scenario.
pub fn net_init(c: &NetInitConfig) -> NetInit {
    NetInit {
        w0: c.w0,
        hidden: match c.hidden {
            HiddenInitKind::Uniform => HiddenInit::Uniform {
                half_width: c.half_width,
                seed: c.seed,
            },
            HiddenInitKind::Constant => HiddenInit::Constant(c.value),
        },
    }
}

fn lambda<const N: usize>(l: &[f64]) -> Result<[f64; N], BuildError> {
    let mut a = [0.0; N];
    if l.len() != N {
        return Err(BuildError::Invalid(format!(
            "`lambda` has {} entries; this plant's Brunovsky chain needs {N}",
            l.len()
        )));
    }
    a.copy_from_slice(l);
    Ok(a)
}

/// The Table 6.3.1 design of an `nn_unknown_g` config (chain length `N`, first chain state at
/// `chain_start` of the controller's x).
pub fn unknown_g_config<const N: usize>(
    c: &NnUnknownGConfig,
    chain_start: usize,
) -> Result<UnknownGConfig<N>, BuildError> {
    Ok(UnknownGConfig {
        lambda: lambda::<N>(&c.lambda)?,
        k_n: c.k_n,
        gain_schedule: match c.kv_schedule {
            KvSchedule::Constant => GainSchedule::Constant,
            KvSchedule::WeightNorm => GainSchedule::WeightNorm {
                k_z: c.k_z,
                theta_fm: c.theta_fm,
            },
        },
        s: c.s,
        gamma: c.gamma,
        mu: c.mu,
        g_low: c.g_low,
        kappa: c.kappa,
        m_f: c.m_f,
        n_f: c.n_f,
        m_g: c.m_g,
        n_g: c.n_g,
        sign: match c.sign {
            SignKind::Tanh => SignApprox::Tanh {
                width: c.sign_width,
            },
            SignKind::Sign => SignApprox::Sign,
        },
        chain_start,
        f_init: net_init(&c.f_init),
        g_init: net_init(&c.g_init),
        g_projection: match c.g_projection {
            GProjectionKind::Floor => GProjection::Floor {
                margin: c.g_projection_margin,
            },
            GProjectionKind::None => GProjection::None,
        },
    })
}

/// The Table 6.2.1 design of an `nn_known_g` config.
pub fn known_g_config<const N: usize>(
    c: &NnKnownGConfig,
    chain_start: usize,
) -> Result<KnownGConfig<N>, BuildError> {
    Ok(KnownGConfig {
        lambda: lambda::<N>(&c.lambda)?,
        k_n: c.k_n,
        kappa: c.kappa,
        m_f: c.m_f,
        n_f: c.n_f,
        chain_start,
        f_init: net_init(&c.f_init),
    })
}

/// The feedback-linearization outer loop of a `feedback_linearization` config.
impl From<&FeedbackLinearizationConfig> for FlConfig<2> {
    fn from(c: &FeedbackLinearizationConfig) -> Self {
        FlConfig {
            gains: [c.kp, c.kd],
            outer: match c.ki {
                None => OuterLoop::Pd,
                Some(ki) => OuterLoop::Pid { ki },
            },
        }
    }
}

fn boxed<C>(
    law: C,
    s: &Scenario,
    map: OutputMap,
    order: usize,
    offset: usize,
    len: usize,
) -> Box<dyn LoopController>
where
    C: ControllerState + Send + 'static,
    C::Diagnostics: DiagnosticValues + serde::Serialize + serde::de::DeserializeOwned,
{
    Box::new(BrunovskyLoop::new(
        law,
        Reference::from_config(&s.reference),
        map,
        order,
        offset,
        len,
        s.controller.kind(),
    ))
}

/// The controller of a validated scenario with a ch. 2/6 plant.
pub fn build(s: &Scenario) -> Result<Box<dyn LoopController>, BuildError> {
    let id = OutputMap::Identity;
    Ok(match (&s.plant, &s.controller) {
        (p, ControllerConfig::OpenLoop(c)) => {
            let n = p.layout().state_names.len();
            let law = OpenLoop {
                u: c.u.as_ref().and_then(|u| u.first().copied()).unwrap_or(0.0),
                schedule: c.schedule,
            };
            boxed(law, s, id, 0, 0, n)
        }
        (PlantConfig::ThreeState(_), ControllerConfig::FeedbackLinearization(c)) => {
            let law = FeedbackLinearization::new(ThreeStateModel, c.into())?;
            boxed(law, s, id, 2, 0, 3)
        }
        (PlantConfig::VanDerPol(p), ControllerConfig::FeedbackLinearization(c)) => {
            let model = VanDerPolModel { gain: p.input_gain };
            let law = FeedbackLinearization::new(model, c.into())?;
            boxed(law, s, id, 2, 0, 2)
        }
        (PlantConfig::VanDerPol(p), ControllerConfig::NnKnownG(c)) => {
            let model = VanDerPolModel { gain: p.input_gain };
            let cfg = known_g_config::<2>(c, 0)?;
            return with_hidden!(c.hidden, L => {
                NnKnownG::<_, 2, 3, L>::new(cfg, move |x: &[f64]| model.g(x))
                    .map(|law| boxed(law, s, id, 2, 0, 2))
                    .map_err(BuildError::from)
            });
        }
        (PlantConfig::VanDerPol(_), ControllerConfig::NnUnknownG(c)) => {
            let cfg = unknown_g_config::<2>(c, 0)?;
            return with_hidden!(c.hidden, L => {
                NnUnknownG::<2, 3, L>::new(cfg)
                    .map(|law| boxed(law, s, id, 2, 0, 2))
                    .map_err(BuildError::from)
            });
        }
        (PlantConfig::Cstr(p), ControllerConfig::NnUnknownG(c)) => {
            // Relative degree 1 in x2: chain [x2] at index 1 of the controller's x = [x1, x2].
            let cfg = unknown_g_config::<1>(c, 1)?;
            let map = OutputMap::CstrTemperature {
                gamma: p.gamma,
                t_fd: p.t_fd,
            };
            return with_hidden!(c.hidden, L => {
                NnUnknownG::<1, 3, L>::new(cfg)
                    .map(|law| boxed(law, s, map, 1, 1, 2))
                    .map_err(BuildError::from)
            });
        }
        (p, c) => {
            return Err(BuildError::WrongPlant {
                controller: c.kind(),
                plant: p.kind(),
            })
        }
    })
}
