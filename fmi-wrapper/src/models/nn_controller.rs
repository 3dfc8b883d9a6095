//! `NnController`: a controller of `controller-service` as a co-simulation FMU.
//!
//! # Behaviour (the sampled-data contract of `docs/semantics.md`)
//!
//! * At ExitInitializationMode the scenario `resources/<scenario>.toml` is loaded
//!   ([`shared_types::Scenario::from_toml_str`]), the parameters the master **set** override its
//!   `[controller]` table, the result is validated again ([`shared_types::Scenario::validate`],
//!   hence the scenario files' error messages), and the controller is built with
//!   [`ArmController::from_config`] and the reference with [`Reference::from_config`].
//! * After the master sets the inputs at `t_k`, reading `tau` (or `r_norm`) returns
//!   `τ_k = ArmControlLaw::torque(&ArmSample{..})` from those inputs and the controller state at
//!   `t_k`; `tau` depends directly on the inputs (ModelStructure).
//! * `DoStep(t_k, h)` computes τ_k first if the master never read it, then calls
//!   `ArmControlLaw::advance(h)` (one forward-Euler step of the weights, Table 4.3.2) with the
//!   inputs held.
//! * The reference: with `use_external_reference = false` (default) the scenario's reference
//!   evaluated at `t_k` (computed as in [`super::SampleClock`]); with `true` the inputs `qd`,
//!   `dqd`, `ddqd`.
//!
//! # Parameters and the controller kinds
//!
//! FMI semantics: every parameter has a value from the start. The declared start values are
//! those of the FMU's default scenario ([`DeclaredStarts`]: Ex 4.3.1 for the standard FMU, the
//! packaged scenario for a dedicated FMU built with `fmu-package --scenario FILE`). A parameter
//! the master did not set, **or set to its declared start**, takes the chosen scenario's value;
//! so an importer that sets every start value runs the scenario unchanged. A parameter that was
//! set but that the chosen kind does not use is ignored with a logged warning at
//! ExitInitializationMode. A kind chosen with `controller` takes the gains it needs from the
//! set parameters, then from the scenario, then from the parameters' declared starts.
//!
//! | FMU parameter | scenario key | used by |
//! |---|---|---|
//! | `Kv` | `kv` (gain on the filtered error r = ė + Λe) | `two_layer_nn`, `flnn`, `no_nn`, `adaptive`, `robust_saturation` |
//! | `lambda` | `lambda` (Λ) | the same |
//! | `Kd` | `kv` (derivative gain) | `pd_computed_torque`, `pid_computed_torque`, `pd_gravity`, `independent_joint_pd` |
//! | `Kp` | `kp` | the same |
//! | `Ki` | `ki` | `pid_computed_torque` |
//! | `F`, `kappa` | `f`, `kappa` | `two_layer_nn`, `flnn` |
//! | `G`, `Kz`, `Zb` | `g`, `kz`, `zb` | `two_layer_nn` |
//! | `Gamma` | `gamma` | `adaptive` |
//! | `hidden` | `hidden` | `two_layer_nn`, `flnn` (`basis = "random_sigmoid"` only) |
//! | `m1`, `m2`, `a1`, `a2`, `g` | `model.*` (the arm the controller believes) | `pd_computed_torque`, `pid_computed_torque`, `pd_gravity`, `adaptive`, `robust_saturation` |
//!
//! Setting any of `m1 … g` writes a `[controller.model]` table: the scenario's own model (or the
//! scenario's plant parameters, which model-based controllers default to) with the set values
//! replaced.
//!
//! `controller` (String, default empty = the scenario's kind) selects another kind; its table
//! then starts from the scenario's numeric gains that the new kind accepts (`kv`, `lambda`,
//! `kp`, `ki`, `f`, `g`, `kappa`, `kz`, `zb`, `gamma`, `model`) plus the set parameters, and
//! takes a gain still missing from the FMU parameter's declared start.

use super::{scenarios, ModelError, SampleClock};
use crate::model::{
    codec, Causality as C, DefaultExperiment, FmuModel, InstanceContext, Log, Start, VarKind as K,
    Variability as V, VariableDesc,
};
use controller_service::{ArmControlLaw, ArmController, ArmSample, SavedState, Vec2};
use serde::{Deserialize, Serialize};
use shared_types::config::{ControllerConfig, ParamError, PlantConfig, ARM_NUMERIC_KEYS};
use shared_types::reference::Reference;
use shared_types::two_link_arm::ArmParams;
use shared_types::{ConfigError, Scenario};
use std::path::PathBuf;

// ---- the variable table ------------------------------------------------------------------

/// Index of each variable in [`VARIABLES`].
pub mod var {
    pub const Q: usize = 0;
    pub const DQ: usize = 1;
    pub const QD: usize = 2;
    pub const DQD: usize = 3;
    pub const DDQD: usize = 4;
    pub const TAU: usize = 5;
    pub const R_NORM: usize = 6;
    pub const W_NORM: usize = 7;
    pub const V_NORM: usize = 8;
    pub const SCENARIO: usize = 9;
    pub const CONTROLLER: usize = 10;
    pub const USE_EXTERNAL_REFERENCE: usize = 11;
    /// First of the Float64 gain/model parameters (see [`super::GAINS`]).
    pub const FIRST_GAIN: usize = 12;
    pub const HIDDEN: usize = FIRST_GAIN + super::GAINS.len();
}

const INPUTS: &[usize] = &[var::Q, var::DQ, var::QD, var::DQD, var::DDQD];
/// The Float64 input scalars, two per input in table order ([`FmuModel::f64_inputs`]): input
/// `var` (0..5) is `[2 var, 2 var + 1]`.
const INPUT_SCALARS: usize = 2 * INPUTS.len();
const _: () = assert!(var::Q == 0 && var::DDQD == INPUTS.len() - 1);

/// The arm controller kinds NnController runs (the scenario model's list).
pub fn controller_kinds() -> impl Iterator<Item = &'static str> {
    ARM_NUMERIC_KEYS.iter().map(|(kind, _)| *kind)
}

/// Which kinds with the scenario key of a parameter it applies to: `kv` is `Kv` for the laws
/// on the filtered error r = ė + Λe (they have a `lambda`) and `Kd` for the PD laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applies {
    /// Every kind that has the key.
    Any,
    /// Kinds with a filtered error (a `lambda` key).
    FilteredError,
    /// Kinds without one (the PD / PID laws).
    Pd,
}

/// One Float64 parameter of the controller: FMU name and the scenario key it sets (`kv`,
/// `model.m1`); which kinds use it comes from the scenario model
/// ([`ControllerConfig::kind_has`]), not from a list here.
#[derive(Debug, Clone, Copy)]
pub struct GainParameter {
    pub name: &'static str,
    pub key: &'static str,
    pub applies: Applies,
    pub start: f64,
    pub unit: Option<&'static str>,
    pub description: &'static str,
}

impl GainParameter {
    /// Does controller kind `kind` use this parameter?
    pub fn used_by(&self, kind: &str) -> bool {
        ControllerConfig::kind_has(kind, self.key)
            && match self.applies {
                Applies::Any => true,
                Applies::FilteredError => ControllerConfig::kind_has(kind, "lambda"),
                Applies::Pd => !ControllerConfig::kind_has(kind, "lambda"),
            }
    }

    /// The kinds that use it, for error messages.
    fn users(&self) -> String {
        controller_kinds()
            .filter(|k| self.used_by(k))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

const fn gain(
    name: &'static str,
    key: &'static str,
    applies: Applies,
    start: f64,
    unit: Option<&'static str>,
    description: &'static str,
) -> GainParameter {
    GainParameter {
        name,
        key,
        applies,
        start,
        unit,
        description,
    }
}

/// The Float64 parameters, in table order (variables `FIRST_GAIN..`).
pub const GAINS: [GainParameter; 16] = [
    gain("Kv", "kv", Applies::FilteredError, 20.0, None, "Kv: gain on the filtered error r = de + lambda e (NN, no_nn, adaptive, robust kinds); unset = the scenario's kv"),
    gain("lambda", "lambda", Applies::Any, 5.0, Some("1/s"), "Lambda of r = de + Lambda e; unset = the scenario's lambda"),
    gain("F", "f", Applies::Any, 10.0, None, "F: output-layer (W) tuning gain, Table 4.3.2; unset = the scenario's f"),
    gain("G", "g", Applies::Any, 10.0, None, "G: hidden-layer (V) tuning gain, Table 4.3.2; unset = the scenario's g"),
    gain("kappa", "kappa", Applies::Any, 0.01, None, "kappa: e-modification gain; unset = the scenario's kappa"),
    gain("Kz", "kz", Applies::Any, 0.1, None, "Kz: robustifying-term gain, Table 4.3.2; unset = the scenario's kz"),
    gain("Zb", "zb", Applies::Any, 10.0, None, "Z_B: bound on the ideal weights, Table 4.3.2; unset = the scenario's zb"),
    gain("Gamma", "gamma", Applies::Any, 10.0, None, "Gamma: adaptation gain (Ex 3.4.1); unset = the scenario's gamma"),
    gain("Kp", "kp", Applies::Any, 100.0, None, "Kp: proportional gain of the PD/PID kinds; unset = the scenario's kp"),
    gain("Kd", "kv", Applies::Pd, 20.0, None, "Kd: derivative gain of the PD/PID kinds (the scenario's kv of those kinds); unset = the scenario's value"),
    gain("Ki", "ki", Applies::Any, 500.0, None, "Ki: integral gain of pid_computed_torque; unset = the scenario's ki"),
    gain("m1", "model.m1", Applies::Any, 0.8, Some("kg"), "Link-1 mass the model-based controller believes; unset = the scenario's model/plant"),
    gain("m2", "model.m2", Applies::Any, 2.3, Some("kg"), "Link-2 mass the model-based controller believes"),
    gain("a1", "model.a1", Applies::Any, 1.0, Some("m"), "Link-1 length the model-based controller believes"),
    gain("a2", "model.a2", Applies::Any, 1.0, Some("m"), "Link-2 length the model-based controller believes"),
    gain("g", "model.g", Applies::Any, 9.8, Some("m/s2"), "Gravity the model-based controller believes"),
];

/// Default scenario (Ex 4.3.1, Table 4.3.2).
pub const DEFAULT_SCENARIO: &str = "ex4_3_1_two_layer_nn";

const fn input(name: &'static str, unit: &'static str, description: &'static str) -> VariableDesc {
    VariableDesc {
        len: 2,
        unit: Some(unit),
        description,
        ..VariableDesc::new(
            name,
            K::Float64,
            C::Input,
            V::Continuous,
            Start::Float64(0.0),
        )
    }
}

const fn output(
    name: &'static str,
    len: usize,
    unit: Option<&'static str>,
    depends_on: &'static [usize],
    description: &'static str,
) -> VariableDesc {
    VariableDesc {
        len,
        unit,
        description,
        depends_on,
        ..VariableDesc::new(name, K::Float64, C::Output, V::Continuous, Start::None)
    }
}

const fn gain_var(i: usize) -> VariableDesc {
    let g = &GAINS[i];
    VariableDesc {
        unit: g.unit,
        description: g.description,
        ..VariableDesc::new(
            g.name,
            K::Float64,
            C::Parameter,
            V::Fixed,
            Start::Float64(g.start),
        )
    }
}

/// The variable table: the C API and modelDescription.xml are both derived from it.
pub static VARIABLES: [VariableDesc; var::HIDDEN + 1] = [
    input("q", "rad", "Measured joint angles q_k"),
    input("dq", "rad/s", "Measured joint rates dq_k"),
    input("qd", "rad", "Desired joint angles (used only if use_external_reference)"),
    input("dqd", "rad/s", "Desired joint rates (used only if use_external_reference)"),
    input("ddqd", "rad/s2", "Desired joint accelerations (used only if use_external_reference)"),
    output("tau", 2, Some("N.m"), INPUTS, "Joint torques tau_k from the inputs and the controller state at t_k"),
    output("r_norm", 1, None, INPUTS, "Norm of the filtered tracking error r = de + Lambda e at t_k"),
    output("W_norm", 1, None, &[], "Frobenius norm of the output-layer weights W at t_k (0 for kinds without W)"),
    output("V_norm", 1, None, &[], "Frobenius norm of the hidden-layer weights V at t_k (0 for kinds without V)"),
    VariableDesc {
        description: "Scenario file in resources/ (name without .toml); its parameters are the defaults",
        ..VariableDesc::new("scenario", K::String, C::Parameter, V::Fixed, Start::String(DEFAULT_SCENARIO))
    },
    VariableDesc {
        description: "Controller kind overriding the scenario's (pd_computed_torque, pid_computed_torque, pd_gravity, independent_joint_pd, adaptive, robust_saturation, flnn, two_layer_nn, partitioned_nn, no_nn); empty = the scenario's",
        ..VariableDesc::new("controller", K::String, C::Parameter, V::Fixed, Start::String(""))
    },
    VariableDesc {
        description: "false: the scenario's reference evaluated at t_k; true: read qd, dqd, ddqd from the inputs",
        ..VariableDesc::new("use_external_reference", K::Boolean, C::Parameter, V::Fixed, Start::Boolean(false))
    },
    gain_var(0),
    gain_var(1),
    gain_var(2),
    gain_var(3),
    gain_var(4),
    gain_var(5),
    gain_var(6),
    gain_var(7),
    gain_var(8),
    gain_var(9),
    gain_var(10),
    gain_var(11),
    gain_var(12),
    gain_var(13),
    gain_var(14),
    gain_var(15),
    VariableDesc {
        description: "Hidden neurons L of the two-layer NN (1..=64) or of the FLNN random-sigmoid basis; unset = the scenario's hidden",
        ..VariableDesc::new("hidden", K::Int32, C::StructuralParameter, V::Fixed, Start::Int32(10))
    },
];

// ---- declared start values ---------------------------------------------------------------

/// The resource file of a dedicated FMU (`fmu-package --scenario`) that names its default
/// scenario, `resources/<stem>.toml` beside it.
pub const DEFAULT_SCENARIO_FILE: &str = "default_scenario.txt";

/// The parameters' declared start values: those of the FMU's default scenario (Ex 4.3.1 for
/// the standard FMU, the packaged one for `fmu-package --scenario`). modelDescription.xml
/// declares them and the model treats a set equal to them as no change, so an importer that
/// sets every start value runs the scenario unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct DeclaredStarts {
    /// Start of `scenario`.
    pub scenario: String,
    /// Starts of the [`GAINS`] parameters, in table order.
    pub gains: [f64; GAINS.len()],
    /// Start of `hidden`.
    pub hidden: i32,
}

impl DeclaredStarts {
    /// The standard FMU's starts: the static table's ([`VARIABLES`]), which are Ex 4.3.1's
    /// (pinned by a test).
    pub fn default_fmu() -> DeclaredStarts {
        let hidden = match VARIABLES[var::HIDDEN].start {
            Start::Int32(h) => h,
            _ => 10,
        };
        DeclaredStarts {
            scenario: DEFAULT_SCENARIO.to_owned(),
            gains: GAINS.map(|g| g.start),
            hidden,
        }
    }

    /// The starts of an FMU whose default scenario is `scenario`: the value each parameter
    /// has in it, else (a gain the scenario's kind does not use) the standard table's start;
    /// the believed model `m1 … g` of a model-free kind is the scenario's plant.
    pub fn of(scenario: &Scenario) -> Result<DeclaredStarts, ModelError> {
        let unsupported = |reason: String| ModelError::UnsupportedScenario {
            scenario: scenario.name.clone(),
            reason,
        };
        let PlantConfig::TwoLinkArm(arm) = &scenario.plant else {
            return Err(unsupported(format!(
                "plant `{}` is not the two-link arm NnController drives",
                scenario.plant.kind()
            )));
        };
        let kind = scenario.controller.kind();
        if !controller_kinds().any(|k| k == kind) {
            return Err(unsupported(format!(
                "controller kind `{kind}` is not an arm controller NnController runs"
            )));
        }
        let plant = arm.params();
        let mut gains = GAINS.map(|g| g.start);
        for (g, start) in GAINS.iter().zip(gains.iter_mut()) {
            let from_scenario = if g.used_by(kind) {
                scenario.controller.numeric(g.key, &plant)
            } else {
                None
            };
            let from_plant = match g.key {
                "model.m1" => Some(plant.m1),
                "model.m2" => Some(plant.m2),
                "model.a1" => Some(plant.a1),
                "model.a2" => Some(plant.a2),
                "model.g" => Some(plant.g),
                _ => None,
            };
            if let Some(v) = from_scenario.or(from_plant) {
                *start = v;
            }
        }
        let hidden = scenario
            .controller
            .numeric("hidden", &plant)
            .map_or(Self::default_fmu().hidden, |h| h as i32);
        Ok(DeclaredStarts {
            scenario: scenario.name.clone(),
            gains,
            hidden,
        })
    }

    /// The starts of the FMU unpacked at `resource_dir`: its dedicated scenario's if it has a
    /// [`DEFAULT_SCENARIO_FILE`], else the standard FMU's.
    pub fn for_resources(resource_dir: Option<&std::path::Path>) -> Result<Self, ModelError> {
        let Some(marker) = resource_dir
            .map(|d| d.join(DEFAULT_SCENARIO_FILE))
            .filter(|m| m.is_file())
        else {
            return Ok(Self::default_fmu());
        };
        let name = std::fs::read_to_string(&marker).map_err(|e| ModelError::Resource {
            file: marker.display().to_string(),
            message: e.to_string(),
        })?;
        let (file, text) = scenarios::read(name.trim(), resource_dir)?;
        let shown = PathBuf::from("resources").join(&file);
        let scenario = Scenario::from_toml_str(&text, &shown, file.trim_end_matches(".toml"))
            .map_err(|source| ModelError::Config {
                source,
                hint: String::new(),
            })?;
        Self::of(&scenario)
    }

    /// [`VARIABLES`] with these starts (the variable table of a dedicated FMU's
    /// modelDescription.xml; the value references and everything else are unchanged).
    /// `scenario` is the `scenario` start as a `'static` string (the packager leaks it).
    pub fn variables(&self, scenario: &'static str) -> Vec<VariableDesc> {
        let mut vars = VARIABLES.to_vec();
        for (i, v) in self.gains.iter().enumerate() {
            vars[var::FIRST_GAIN + i].start = Start::Float64(*v);
        }
        vars[var::HIDDEN].start = Start::Int32(self.hidden);
        vars[var::SCENARIO].start = Start::String(scenario);
        vars
    }
}

// ---- the model -----------------------------------------------------------------------------

impl ArmInputs {
    fn from_scalars(x: &[f64; INPUT_SCALARS]) -> Self {
        let two = |var: usize| [x[2 * var], x[2 * var + 1]];
        ArmInputs {
            q: two(var::Q),
            dq: two(var::DQ),
            qd: two(var::QD),
            dqd: two(var::DQD),
            ddqd: two(var::DDQD),
        }
    }
    fn scalars(&self) -> [f64; INPUT_SCALARS] {
        let mut x = [0.0; INPUT_SCALARS];
        for (var, v) in [self.q, self.dq, self.qd, self.dqd, self.ddqd]
            .into_iter()
            .enumerate()
        {
            x[2 * var..2 * var + 2].copy_from_slice(&v);
        }
        x
    }
}

/// The arm inputs at the current communication point, as the FMU state stores them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct ArmInputs {
    q: [f64; 2],
    dq: [f64; 2],
    qd: [f64; 2],
    dqd: [f64; 2],
    ddqd: [f64; 2],
}

/// What the master set (only set values override the scenario).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
struct ParameterOverrides {
    scenario: Option<String>,
    controller: Option<String>,
    use_external_reference: bool,
    gains: [Option<f64>; GAINS.len()],
    hidden: Option<i32>,
}

/// The built controller (after ExitInitializationMode).
#[derive(Debug, Clone)]
struct Running {
    law: ArmController,
    reference: Reference,
    /// The effective `[controller]` after the overrides (for the parameter getters).
    config: ControllerConfig,
    plant_params: ArmParams,
    /// The scenario's control period h (the communication step it was designed for).
    period: f64,
    /// The last reference evaluation: (t_k's bits, (q_d, q̇_d, q̈_d)).
    reference_cache: Option<(u64, (Vec2, Vec2, Vec2))>,
}

impl Running {
    /// q_d, q̇_d, q̈_d at `t`, evaluated once per sample time: a master that sets the inputs
    /// again after a Get at the same t_k (fmpy's set, doStep, get does it on every step) pays
    /// for the torque again but not for the reference's `sin_cos`. The cache is a pure function
    /// of `t` and lives with the reference it was computed from.
    #[inline]
    fn reference_at(&mut self, t: f64) -> (Vec2, Vec2, Vec2) {
        match self.reference_cache {
            Some((bits, r)) if bits == t.to_bits() => r,
            _ => {
                let r = self.reference.joint2(t);
                self.reference_cache = Some((t.to_bits(), r));
                r
            }
        }
    }
}

/// What [`FmuModel::save_state`] writes (bincode): everything that influences the future.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Snapshot {
    inputs: ArmInputs,
    overrides: ParameterOverrides,
    running: Option<RunningImage>,
    clock: SampleClock,
    tau: [f64; 2],
    r_norm: f64,
    torque_is_current: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunningImage {
    /// The law's learned state only ([`controller_service::SavedState`]): on restore the law,
    /// its reference and its design are rebuilt from the scenario and the overrides exactly as
    /// at ExitInitializationMode, so a state can never change a gain or a hidden size.
    learned: SavedState,
}

/// The controller FMU. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct NnController {
    /// q, dq, qd, dqd, ddqd ([`INPUT_SCALARS`]; the slice SetReal writes).
    inputs: [f64; INPUT_SCALARS],
    overrides: ParameterOverrides,
    /// The parameters' declared start values (this FMU's default scenario).
    starts: DeclaredStarts,
    resource_dir: Option<PathBuf>,
    running: Option<Running>,
    clock: SampleClock,
    /// τ_k (two) and ‖r‖: the first Float64 outputs, the slice GetReal reads.
    outputs: [f64; 3],
    /// τ_k and ‖r‖ have been computed from the current inputs at the current t_k.
    torque_is_current: bool,
    /// A communication step other than the scenario's period was reported (once per run).
    step_reported: bool,
}

impl NnController {
    /// A controller with all start values, reading scenarios from `resource_dir` (or the
    /// embedded copies).
    pub fn with_resources(resource_dir: Option<PathBuf>) -> Self {
        Self::with_starts(resource_dir, DeclaredStarts::default_fmu())
    }

    /// A controller whose parameters start at `starts` (a dedicated FMU's scenario).
    pub fn with_starts(resource_dir: Option<PathBuf>, starts: DeclaredStarts) -> Self {
        NnController {
            inputs: [0.0; INPUT_SCALARS],
            overrides: ParameterOverrides::default(),
            starts,
            resource_dir,
            running: None,
            clock: SampleClock::new(0.0),
            outputs: [0.0; 3],
            torque_is_current: false,
            step_reported: false,
        }
    }

    fn scenario_name(&self) -> &str {
        self.overrides
            .scenario
            .as_deref()
            .unwrap_or(&self.starts.scenario)
    }

    /// The declared start of the FMU parameter that sets `key` for `kind` (the value a
    /// parameter has when the master does not set it and the scenario lacks the key).
    fn declared_start(&self, kind: &str, key: &str) -> Option<f64> {
        if key == "hidden" {
            return Some(f64::from(self.starts.hidden));
        }
        GAINS
            .iter()
            .position(|g| g.key == key && g.used_by(kind))
            .map(|i| self.starts.gains[i])
    }

    /// "`Gamma` = 3" for every parameter the master set that `kind` does not use: they are
    /// ignored, with a warning at ExitInitializationMode (FMI: a parameter always has a value;
    /// one a law does not read changes nothing).
    fn unused_overrides(&self, kind: &str) -> Vec<String> {
        let o = &self.overrides;
        let mut unused: Vec<String> = GAINS
            .iter()
            .zip(&o.gains)
            .filter(|(g, v)| v.is_some() && !g.used_by(kind))
            .map(|(g, v)| {
                format!(
                    "`{}` = {} (used by: {})",
                    g.name,
                    v.unwrap_or_default(),
                    g.users()
                )
            })
            .collect();
        if let (Some(h), false) = (o.hidden, ControllerConfig::kind_has(kind, "hidden")) {
            unused.push(format!("`hidden` = {h}"));
        }
        unused
    }

    /// τ_k from the current inputs and the controller state at t_k (once per t_k and inputs).
    #[inline(always)]
    fn ensure_torque(&mut self) {
        // the check inlined into every getter and DoStep; the evaluation once per t_k and inputs
        if !self.torque_is_current {
            self.compute_torque();
        }
    }

    #[inline(never)]
    fn compute_torque(&mut self) {
        let Some(run) = self.running.as_mut() else {
            return;
        };
        let i = &self.inputs;
        let input = |var: usize| Vec2::new(i[2 * var], i[2 * var + 1]);
        let (qd, dqd, ddqd) = if self.overrides.use_external_reference {
            (input(var::QD), input(var::DQD), input(var::DDQD))
        } else {
            run.reference_at(self.clock.now())
        };
        let sample = ArmSample {
            q: input(var::Q),
            dq: input(var::DQ),
            qd,
            dqd,
            ddqd,
        };
        let tau = run.law.torque(&sample);
        self.outputs = [tau[0], tau[1], run.law.r_norm()];
        self.torque_is_current = true;
    }

    // off the per-step Get path (kept out of the inlined getter)
    #[inline(never)]
    fn tau(&self) -> [f64; 2] {
        [self.outputs[0], self.outputs[1]]
    }

    fn named_state(&self, name: &str) -> f64 {
        self.running
            .as_ref()
            .and_then(|r| {
                r.law
                    .named_state()
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| v)
            })
            .unwrap_or(0.0)
    }

    /// The scenario with the master's overrides applied and validated.
    pub fn effective_scenario(&self) -> Result<Scenario, ModelError> {
        let (file, text) = scenarios::read(self.scenario_name(), self.resource_dir.as_deref())?;
        let shown = PathBuf::from("resources").join(&file);
        let stem = file.trim_end_matches(".toml");
        let mut scenario =
            Scenario::from_toml_str(&text, &shown, stem).map_err(|source| ModelError::Config {
                source,
                hint: String::new(),
            })?;
        scenario.controller = self.overridden_controller(&scenario)?;
        scenario.validate(&shown).map_err(|source| {
            let hint = match &source {
                ConfigError::InvalidValue { key, .. } => {
                    fmu_parameter_of(scenario.controller.kind(), key)
                        .map(|p| format!(" (FMU parameter `{p}`)"))
                        .unwrap_or_default()
                }
                _ => String::new(),
            };
            ModelError::Config { source, hint }
        })?;
        Ok(scenario)
    }

    /// The controller of the effective scenario, as ExitInitializationMode builds it.
    fn build_running(&self) -> Result<Running, ModelError> {
        let scenario = self.effective_scenario()?;
        let PlantConfig::TwoLinkArm(arm) = &scenario.plant else {
            return Err(ModelError::UnsupportedScenario {
                scenario: scenario.name.clone(),
                reason: format!(
                    "plant `{}` is not the two-link arm NnController drives",
                    scenario.plant.kind()
                ),
            });
        };
        let plant_params = arm.params();
        Ok(Running {
            law: ArmController::from_config(&scenario.controller, &plant_params)?,
            reference: Reference::from_config(&scenario.reference),
            config: scenario.controller,
            plant_params,
            period: scenario.run.period,
            reference_cache: None,
        })
    }

    fn overridden_controller(&self, scenario: &Scenario) -> Result<ControllerConfig, ModelError> {
        let o = &self.overrides;
        let scenario_kind = scenario.controller.kind();
        let kind: &'static str = match o.controller.as_deref() {
            None | Some("") => scenario_kind,
            Some(k) => controller_kinds().find(|c| *c == k).ok_or_else(|| {
                ModelError::ControllerOverride(format!(
                    "unknown controller kind {k:?}; expected one of {}",
                    controller_kinds().collect::<Vec<_>>().join(", ")
                ))
            })?,
        };
        // parameters the kind does not use are ignored (a warning at ExitInitializationMode)
        let hidden = o
            .hidden
            .filter(|_| ControllerConfig::kind_has(kind, "hidden"));
        let used = |(g, v): (&GainParameter, &Option<f64>)| v.filter(|_| g.used_by(kind));
        let nothing_set = kind == scenario_kind
            && GAINS.iter().zip(&o.gains).all(|gv| used(gv).is_none())
            && hidden.is_none();
        if nothing_set {
            return Ok(scenario.controller.clone());
        }
        let PlantConfig::TwoLinkArm(arm) = &scenario.plant else {
            return Err(ModelError::ControllerOverride(format!(
                "scenario plant `{}` is not the two-link arm NnController drives",
                scenario.plant.kind()
            )));
        };
        let plant = arm.params();
        let set = |key: &str| {
            GAINS
                .iter()
                .zip(&o.gains)
                .find(|(g, v)| v.is_some() && g.key == key && g.used_by(kind))
                .and_then(|(_, v)| *v)
                .or_else(|| (key == "hidden").then_some(hidden.map(f64::from)).flatten())
        };
        let mut config = if kind == scenario_kind {
            scenario.controller.clone()
        } else {
            // A new kind starts from the scenario's numeric values it also has, plus what the
            // master set, then the parameters' declared starts (a parameter always has a value).
            ControllerConfig::arm_from_values(
                kind,
                |key| {
                    set(key)
                        .or_else(|| scenario.controller.numeric(key, &plant))
                        .or_else(|| self.declared_start(kind, key))
                },
                None,
            )
            .map_err(|e| {
                let hint = match &e {
                    ParamError::Missing { key, .. } => fmu_parameter_of(kind, key)
                        .map(|p| format!(" (set the FMU parameter `{p}`)"))
                        .unwrap_or_default(),
                    _ => String::new(),
                };
                ModelError::ControllerOverride(format!("{e}{hint}"))
            })?
        };
        for gv in GAINS.iter().zip(&o.gains) {
            if let Some(v) = used(gv) {
                config
                    .set_numeric(gv.0.key, v, &plant)
                    .map_err(|e| ModelError::ControllerOverride(e.to_string()))?;
            }
        }
        if let Some(h) = hidden {
            if h < 1 {
                return Err(ModelError::InvalidParameter {
                    parameter: "hidden",
                    value: h.to_string(),
                    reason: "must be in 1..=64",
                });
            }
            config
                .set_numeric("hidden", f64::from(h), &plant)
                .map_err(|e| ModelError::ControllerOverride(e.to_string()))?;
        }
        Ok(config)
    }

    /// The effective value of Float64 parameter `i`: what the master set, else (after
    /// ExitInitializationMode) the value the controller uses, else the start value.
    #[inline(never)]
    fn gain_value(&self, i: usize) -> f64 {
        if let Some(v) = self.overrides.gains[i] {
            return v;
        }
        let g = &GAINS[i];
        let start = self.starts.gains[i];
        match &self.running {
            Some(run) if g.used_by(run.config.kind()) => run
                .config
                .numeric(g.key, &run.plant_params)
                .unwrap_or(start),
            _ => start,
        }
    }

    fn hidden_value(&self) -> i32 {
        if let Some(h) = self.overrides.hidden {
            return h;
        }
        match self.running.as_ref().map(|r| &r.config) {
            Some(ControllerConfig::TwoLayerNn(c)) => c.hidden as i32,
            Some(ControllerConfig::Flnn(c)) => c.hidden.map_or(self.starts.hidden, |h| h as i32),
            _ => self.starts.hidden,
        }
    }

    fn snapshot(&self) -> Result<Snapshot, ModelError> {
        let running = match &self.running {
            None => None,
            Some(r) => Some(RunningImage {
                learned: r.law.save_state()?,
            }),
        };
        // The scenario by name even when it is this FMU's default: a dedicated FMU (`fmu-package
        // --scenario`) shares NnController's token, and an unset `scenario` would otherwise
        // mean the restoring FMU's default — another scenario's design under these weights.
        let mut overrides = self.overrides.clone();
        overrides.scenario = Some(self.scenario_name().to_owned());
        Ok(Snapshot {
            inputs: ArmInputs::from_scalars(&self.inputs),
            overrides,
            running,
            clock: self.clock,
            tau: self.tau(),
            r_norm: self.outputs[2],
            torque_is_current: self.torque_is_current,
        })
    }

    fn restore(&mut self, mut s: Snapshot) -> Result<(), ModelError> {
        // this FMU's own default scenario is "not set" (FMI: set to its start = no change)
        if s.overrides.scenario.as_deref() == Some(self.starts.scenario.as_str()) {
            s.overrides.scenario = None;
        }
        let i = &s.inputs;
        for (what, v) in [
            ("q", i.q),
            ("dq", i.dq),
            ("qd", i.qd),
            ("dqd", i.dqd),
            ("ddqd", i.ddqd),
            ("tau", s.tau),
        ] {
            super::check_finite_state(what, &v)?;
        }
        super::check_finite_state("r_norm", &[s.r_norm])?;
        s.clock.check_finite()?;
        let running = match &s.running {
            None => None,
            Some(r) => {
                // The design comes from the scenario and the saved overrides, never from the blob.
                let mut with_overrides = self.clone();
                with_overrides.overrides = s.overrides.clone();
                let mut running = with_overrides.build_running()?;
                running.law.restore_state(&r.learned)?;
                Some(running)
            }
        };
        // assign only once everything decoded (atomic)
        self.inputs = s.inputs.scalars();
        self.overrides = s.overrides;
        self.running = running;
        self.clock = s.clock;
        self.outputs = [s.tau[0], s.tau[1], s.r_norm];
        self.torque_is_current = s.torque_is_current;
        Ok(())
    }
}

/// The FMU parameter that sets scenario key `key` (`kv`, `controller.kv`, `model.m1`) of
/// controller kind `kind`.
fn fmu_parameter_of(kind: &str, key: &str) -> Option<&'static str> {
    let key = key.strip_prefix("controller.").unwrap_or(key);
    if key == "hidden" {
        return Some("hidden");
    }
    GAINS
        .iter()
        .find(|g| g.key == key && g.used_by(kind))
        .map(|g| g.name)
}

impl FmuModel for NnController {
    const MODEL_NAME: &'static str = "NnController";
    const INSTANTIATION_TOKEN: &'static str = "{8f2b6c1e-4c1a-4e55-9a3f-2d6b1e7c4a11}";
    const DESCRIPTION: &'static str = "Robot-arm controller of Lewis, Jagannathan & Yesildirek (1999), default the two-layer NN of Table 4.3.2 (Ex 4.3.1), built from a scenario file";

    fn variables() -> &'static [VariableDesc] {
        &VARIABLES
    }
    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.001,
            tolerance: None,
        }
    }
    fn resource_files() -> Vec<(String, Vec<u8>)> {
        scenarios::resource_files()
    }
    fn new(ctx: &InstanceContext) -> Result<Self, ModelError> {
        let starts = DeclaredStarts::for_resources(ctx.resource_dir.as_deref())?;
        Ok(NnController::with_starts(ctx.resource_dir.clone(), starts))
    }

    // inlined into the per-step SetReal/GetReal loops (`DynModel::set_f64_vrs`)
    #[inline(always)]
    fn set_f64(&mut self, var: usize, elem: usize, v: f64) -> Result<(), ModelError> {
        match var {
            var::Q..=var::DDQD if elem < 2 => self.inputs[2 * var + elem] = v,
            g if (var::FIRST_GAIN..var::HIDDEN).contains(&g) => {
                // FMI: setting a parameter to its start value changes nothing
                let i = g - var::FIRST_GAIN;
                self.overrides.gains[i] = (v != self.starts.gains[i]).then_some(v)
            }
            _ => {
                return Err(ModelError::Access {
                    var,
                    kind: "Float64",
                })
            }
        }
        self.torque_is_current = false;
        Ok(())
    }

    // inlined into the per-step SetReal/GetReal loops (`DynModel::set_f64_vrs`)
    #[inline(always)]
    fn get_f64(&mut self, var: usize, elem: usize) -> Result<f64, ModelError> {
        Ok(match var {
            var::Q..=var::DDQD if elem < 2 => self.inputs[2 * var + elem],
            var::TAU => {
                self.ensure_torque();
                self.tau()[elem]
            }
            var::R_NORM => {
                self.ensure_torque();
                self.outputs[2]
            }
            var::W_NORM => self.named_state("W_norm"),
            var::V_NORM => self.named_state("V_norm"),
            g if (var::FIRST_GAIN..var::HIDDEN).contains(&g) => {
                self.gain_value(g - var::FIRST_GAIN)
            }
            _ => {
                return Err(ModelError::Access {
                    var,
                    kind: "Float64",
                })
            }
        })
    }

    fn set_i32(&mut self, var: usize, _elem: usize, v: i32) -> Result<(), ModelError> {
        match var {
            var::HIDDEN => {
                self.overrides.hidden = (v != self.starts.hidden).then_some(v);
                Ok(())
            }
            _ => Err(ModelError::Access { var, kind: "Int32" }),
        }
    }
    fn get_i32(&mut self, var: usize, _elem: usize) -> Result<i32, ModelError> {
        match var {
            var::HIDDEN => Ok(self.hidden_value()),
            _ => Err(ModelError::Access { var, kind: "Int32" }),
        }
    }
    fn set_bool(&mut self, var: usize, _elem: usize, v: bool) -> Result<(), ModelError> {
        match var {
            var::USE_EXTERNAL_REFERENCE => {
                self.overrides.use_external_reference = v;
                self.torque_is_current = false;
                Ok(())
            }
            _ => Err(ModelError::Access {
                var,
                kind: "Boolean",
            }),
        }
    }
    fn get_bool(&mut self, var: usize, _elem: usize) -> Result<bool, ModelError> {
        match var {
            var::USE_EXTERNAL_REFERENCE => Ok(self.overrides.use_external_reference),
            _ => Err(ModelError::Access {
                var,
                kind: "Boolean",
            }),
        }
    }
    fn set_str(&mut self, var: usize, _elem: usize, v: &str) -> Result<(), ModelError> {
        match var {
            var::SCENARIO => {
                self.overrides.scenario = (v != self.starts.scenario).then(|| v.to_owned())
            }
            var::CONTROLLER => self.overrides.controller = (!v.is_empty()).then(|| v.to_owned()),
            _ => {
                return Err(ModelError::Access {
                    var,
                    kind: "String",
                })
            }
        }
        Ok(())
    }
    fn get_str(&mut self, var: usize, _elem: usize) -> Result<String, ModelError> {
        match var {
            var::SCENARIO => Ok(self.scenario_name().to_owned()),
            var::CONTROLLER => Ok(match (&self.running, &self.overrides.controller) {
                (Some(r), _) => r.config.kind().to_owned(),
                (None, Some(k)) => k.clone(),
                (None, None) => String::new(),
            }),
            _ => Err(ModelError::Access {
                var,
                kind: "String",
            }),
        }
    }

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &Log,
    ) -> Result<(), ModelError> {
        self.clock = SampleClock::new(start_time);
        self.torque_is_current = false;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &Log) -> Result<(), ModelError> {
        let running = self.build_running()?;
        for p in self.unused_overrides(running.config.kind()) {
            log.warning(&format!(
                "NnController: parameter {p} was set, but controller kind `{}` does not use it: ignored",
                running.config.kind()
            ));
        }
        log.info(&format!(
            "NnController: scenario {}, controller {}, reference {}, overrides: {}",
            self.scenario_name(),
            running.config.kind(),
            if self.overrides.use_external_reference {
                "from the inputs qd/dqd/ddqd"
            } else {
                "the scenario's"
            },
            {
                let set: Vec<String> = GAINS
                    .iter()
                    .zip(&self.overrides.gains)
                    .filter(|(g, _)| g.used_by(running.config.kind()))
                    .filter_map(|(g, v)| v.map(|v| format!("{} = {v}", g.name)))
                    .chain(self.overrides.hidden.map(|h| format!("hidden = {h}")))
                    .collect();
                if set.is_empty() {
                    "none".to_owned()
                } else {
                    set.join(", ")
                }
            }
        ));
        self.running = Some(running);
        self.torque_is_current = false;
        self.step_reported = false;
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64, log: &Log) -> Result<(), ModelError> {
        if let Some(run) = self.running.as_ref().filter(|_| !self.step_reported) {
            if (h - run.period).abs() > 1e-9 * run.period {
                self.step_reported = true;
                log.warning(&format!(
                    "NnController: communication step {h} s differs from the scenario's period {} s: the controller samples at the step (pass output_interval = {} to fmpy.simulate_fmu, which otherwise picks its own)",
                    run.period, run.period
                ));
            }
        }
        self.ensure_torque();
        if !self.outputs.iter().all(|v| v.is_finite()) {
            // Never let a non-finite sample into the learned weights.
            return Err(ModelError::NonFiniteStep {
                t,
                h,
                what: format!("tau = {:?} (|r| = {})", self.tau(), self.outputs[2]),
                kept: "the weights are not advanced",
            });
        }
        self.clock.advance(t, h);
        if let Some(run) = self.running.as_mut() {
            if !self.overrides.use_external_reference {
                run.reference_at(self.clock.now());
            }
            run.law.advance(h);
        }
        self.torque_is_current = false;
        Ok(())
    }

    #[inline]
    fn f64_inputs(&mut self) -> Option<&mut [f64]> {
        // a new input invalidates τ_k, as set_f64 does
        self.torque_is_current = false;
        Some(&mut self.inputs)
    }

    /// τ_k and ‖r‖ (W_norm and V_norm, the other outputs, through `get_f64`).
    #[inline]
    fn f64_outputs(&mut self) -> Option<&[f64]> {
        self.ensure_torque();
        Some(&self.outputs)
    }

    fn save_state(&self) -> Result<Vec<u8>, ModelError> {
        codec::encode(&self.snapshot()?)
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let s: Snapshot = codec::decode(bytes)?;
        self.restore(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn built(set: impl FnOnce(&mut NnController)) -> Result<NnController, ModelError> {
        let mut c = NnController::with_resources(None);
        set(&mut c);
        c.enter_initialization(0.0, None, &Log::discard())?;
        c.exit_initialization(&Log::discard())?;
        Ok(c)
    }

    #[test]
    fn crafted_state_cannot_change_the_design_or_poison_the_weights() {
        let mut c = built(|_| {}).unwrap();
        for k in 0..20 {
            c.do_step(k as f64 * 1e-3, 1e-3, &Log::discard()).unwrap();
        }
        let good = c.save_state().unwrap();
        // A valid blob whose overrides ask for 100 hidden neurons: the rebuild validates it
        // like a scenario file and refuses it (it used to panic in the next DoStep).
        let mut snap: Snapshot = codec::decode(&good).unwrap();
        snap.overrides.hidden = Some(100);
        let e = c
            .load_state(&codec::encode(&snap).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("hidden"), "{e}");
        // A NaN in the learned weights is refused.
        let mut snap: Snapshot = codec::decode(&good).unwrap();
        let learned = &mut snap.running.as_mut().unwrap().learned;
        let at = learned.data.len() - 8;
        learned.data[at..].copy_from_slice(&f64::NAN.to_le_bytes());
        let e = c
            .load_state(&codec::encode(&snap).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
        // Both refusals left the instance as it was.
        assert_eq!(c.save_state().unwrap(), good);
        c.load_state(&good).unwrap();
        c.do_step(20e-3, 1e-3, &Log::discard()).unwrap();
    }

    /// A master that reads τ after a Step (stale inputs) and then sets the new inputs at the
    /// same t_k (fmpy's set, doStep, get) gets, bit for bit, the torques of the scenario's
    /// reference evaluated afresh at every t_k (fed in as the external reference): the reference
    /// cached at a Get is the one of that t_k, never of an earlier one.
    #[test]
    fn torque_after_a_get_at_the_same_sample_time_uses_the_reference_of_that_time() {
        let mut get_then_set = built(|_| {}).unwrap();
        let mut external = built(|c| {
            c.set_bool(var::USE_EXTERNAL_REFERENCE, 0, true).unwrap();
        })
        .unwrap();
        let reference =
            Reference::from_config(&get_then_set.effective_scenario().unwrap().reference);
        let h = 1e-3;
        let tau_of = |c: &mut NnController| {
            [
                c.get_f64(var::TAU, 0).unwrap(),
                c.get_f64(var::TAU, 1).unwrap(),
            ]
        };
        for k in 0..50 {
            let t = k as f64 * h;
            // the stale read at t_k (the previous inputs), then the new inputs
            tau_of(&mut get_then_set);
            let x = [0.9 * t.sin(), 0.9 * t.cos(), 0.9 * t.cos(), -0.9 * t.sin()];
            for c in [&mut get_then_set, &mut external] {
                for (i, (v, e)) in [(var::Q, 0), (var::Q, 1), (var::DQ, 0), (var::DQ, 1)]
                    .into_iter()
                    .enumerate()
                {
                    c.set_f64(v, e, x[i]).unwrap();
                }
            }
            let (qd, dqd, ddqd) = reference.joint2(t);
            for (v, r) in [(var::QD, qd), (var::DQD, dqd), (var::DDQD, ddqd)] {
                for e in 0..2 {
                    external.set_f64(v, e, r[e]).unwrap();
                }
            }
            let (a, b) = (tau_of(&mut get_then_set), tau_of(&mut external));
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t}");
            for c in [&mut get_then_set, &mut external] {
                c.do_step(t, h, &Log::discard()).unwrap();
            }
        }
    }

    fn gain_index(name: &str) -> usize {
        var::FIRST_GAIN + GAINS.iter().position(|g| g.name == name).unwrap()
    }

    #[test]
    fn table_matches_the_gain_list() {
        for (i, g) in GAINS.iter().enumerate() {
            assert_eq!(VARIABLES[var::FIRST_GAIN + i].name, g.name);
        }
        assert_eq!(VARIABLES[var::HIDDEN].name, "hidden");
        assert!(crate::validate_model(&crate::ModelEntry::of::<NnController>()).is_empty());
    }

    #[test]
    fn unset_parameters_come_from_the_scenario() {
        let mut c = built(|c| c.set_str(var::SCENARIO, 0, "ex4_no_nn").unwrap()).unwrap();
        assert_eq!(c.get_str(var::CONTROLLER, 0).unwrap(), "no_nn");
        assert_eq!(c.get_f64(gain_index("Kv"), 0).unwrap(), 20.0);
    }

    #[test]
    fn set_gain_overrides_and_invalid_gain_is_reported_with_the_fmu_name() {
        let mut c = built(|c| c.set_f64(gain_index("Kv"), 0, 7.5).unwrap()).unwrap();
        assert_eq!(c.get_f64(gain_index("Kv"), 0).unwrap(), 7.5);
        match &c.running.as_ref().unwrap().config {
            ControllerConfig::TwoLayerNn(c) => assert_eq!(c.kv, 7.5),
            other => panic!("{other:?}"),
        }
        let e = built(|c| c.set_f64(gain_index("Kv"), 0, -1.0).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("controller.kv") && e.contains("`Kv`"), "{e}");
    }

    /// Builds like [`built`] and returns the warnings logged at ExitInitializationMode.
    fn built_with_warnings(
        set: impl FnOnce(&mut NnController),
    ) -> Result<(NnController, Vec<String>), ModelError> {
        let mut c = NnController::with_resources(None);
        set(&mut c);
        let w = super::super::initialize_collecting_warnings(&mut c)?;
        Ok((c, w))
    }

    #[test]
    fn parameter_unused_by_the_kind_is_ignored_with_a_warning() {
        let (plain, none) = built_with_warnings(|_| {}).unwrap();
        assert!(none.is_empty(), "{none:?}");
        let (c, w) = built_with_warnings(|c| {
            c.set_f64(gain_index("Gamma"), 0, 3.0).unwrap();
            c.set_f64(gain_index("Kd"), 0, 3.0).unwrap();
        })
        .unwrap();
        let cfg = |c: &NnController| c.running.as_ref().unwrap().config.clone();
        assert_eq!(cfg(&c), cfg(&plain), "an unused parameter changed the law");
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("`Gamma` = 3")
                && w[0].contains("two_layer_nn")
                && w[0].contains("adaptive"),
            "{w:?}"
        );
        assert!(
            w[1].contains("`Kd` = 3") && w[1].contains("ignored"),
            "{w:?}"
        );
    }

    /// What many importers do: set every parameter to its declared start. Nothing changes.
    #[test]
    fn setting_every_declared_start_changes_nothing() {
        let set_all_starts = |c: &mut NnController| {
            for (i, v) in VARIABLES.iter().enumerate() {
                if v.causality != C::Parameter && v.causality != C::StructuralParameter {
                    continue;
                }
                match v.start {
                    Start::Float64(x) => c.set_f64(i, 0, x).unwrap(),
                    Start::Int32(x) => c.set_i32(i, 0, x).unwrap(),
                    Start::Boolean(x) => c.set_bool(i, 0, x).unwrap(),
                    Start::String(x) => c.set_str(i, 0, x).unwrap(),
                    Start::None | Start::TableString(_) => {}
                }
            }
        };
        let (mut all, w) = built_with_warnings(set_all_starts).unwrap();
        assert!(w.is_empty(), "{w:?}");
        let mut plain = built(|_| {}).unwrap();
        assert_eq!(all.overrides, ParameterOverrides::default());
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            for c in [&mut all, &mut plain] {
                c.set_f64(var::Q, 0, 0.3 * t.sin()).unwrap();
                c.do_step(t, 1e-3, &Log::discard()).unwrap();
            }
        }
        assert_eq!(all.save_state().unwrap(), plain.save_state().unwrap());
        // the pd kind without its gains set takes Kp's and Kd's declared starts
        let c = built(|c| {
            set_all_starts(c);
            c.set_str(var::CONTROLLER, 0, "pd_computed_torque").unwrap();
        })
        .unwrap();
        match &c.running.as_ref().unwrap().config {
            ControllerConfig::PdComputedTorque(p) => assert_eq!((p.kp, p.kv), (100.0, 20.0)),
            other => panic!("{other:?}"),
        }
    }

    /// modelDescription.xml declares the static table's starts; they must be Ex 4.3.1's, the
    /// scenario the standard FMU runs when nothing is set.
    #[test]
    fn declared_starts_of_the_default_scenario_are_the_static_table() {
        let (file, text) = scenarios::read(DEFAULT_SCENARIO, None).unwrap();
        let s = Scenario::from_toml_str(&text, Path::new(&file), DEFAULT_SCENARIO).unwrap();
        assert_eq!(
            DeclaredStarts::of(&s).unwrap(),
            DeclaredStarts::default_fmu()
        );
    }

    /// A dedicated FMU (`fmu-package --scenario`): its resources name the scenario, its starts
    /// are that scenario's, and setting them changes nothing.
    #[test]
    fn dedicated_fmu_starts_follow_its_scenario() {
        let dir = std::env::temp_dir().join(format!("nnc-dedicated-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (_, text) = scenarios::read(DEFAULT_SCENARIO, None).unwrap();
        let text = text.replacen("kv = 20.0", "kv = 40.0", 1);
        assert!(
            text.contains("kv = 40.0"),
            "the default scenario's kv line changed"
        );
        std::fs::write(dir.join("my_arm.toml"), &text).unwrap();
        std::fs::write(dir.join(DEFAULT_SCENARIO_FILE), "my_arm\n").unwrap();
        let starts = DeclaredStarts::for_resources(Some(&dir)).unwrap();
        assert_eq!(starts.scenario, "my_arm");
        assert_eq!(starts.gains[gain_index("Kv") - var::FIRST_GAIN], 40.0);
        let mut c = NnController::with_starts(Some(dir.clone()), starts);
        assert_eq!(c.get_f64(gain_index("Kv"), 0).unwrap(), 40.0);
        assert_eq!(c.get_str(var::SCENARIO, 0).unwrap(), "my_arm");
        c.set_f64(gain_index("Kv"), 0, 40.0).unwrap();
        c.enter_initialization(0.0, None, &Log::discard()).unwrap();
        c.exit_initialization(&Log::discard()).unwrap();
        match &c.running.as_ref().unwrap().config {
            ControllerConfig::TwoLayerNn(n) => assert_eq!(n.kv, 40.0),
            other => panic!("{other:?}"),
        }
        // its state names its scenario: the standard FMU (same token, no my_arm) refuses it,
        // another instance of the dedicated FMU continues it
        c.do_step(0.0, 1e-3, &Log::discard()).unwrap();
        let blob = c.save_state().unwrap();
        let mut standard = built(|_| {}).unwrap();
        let before = standard.save_state().unwrap();
        let e = standard.load_state(&blob).unwrap_err();
        assert!(matches!(e, ModelError::UnknownScenario { .. }), "{e}");
        assert_eq!(standard.save_state().unwrap(), before);
        let starts = DeclaredStarts::for_resources(Some(&dir)).unwrap();
        let mut twin = NnController::with_starts(Some(dir.clone()), starts);
        twin.load_state(&blob).unwrap();
        assert_eq!(twin.get_str(var::SCENARIO, 0).unwrap(), "my_arm");
        assert_eq!(twin.save_state().unwrap(), blob);
        std::fs::write(dir.join(DEFAULT_SCENARIO_FILE), "no_such_file").unwrap();
        assert!(matches!(
            DeclaredStarts::for_resources(Some(&dir)),
            Err(ModelError::UnknownScenario { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn kind_override_carries_gains_and_takes_missing_ones_from_the_starts() {
        let c = built(|c| c.set_str(var::CONTROLLER, 0, "no_nn").unwrap()).unwrap();
        assert_eq!(
            c.running.as_ref().unwrap().config,
            ControllerConfig::NoNn(shared_types::config::NoNnConfig {
                kv: 20.0,
                lambda: 5.0
            })
        );
        let c = built(|c| c.set_str(var::CONTROLLER, 0, "pd_computed_torque").unwrap()).unwrap();
        match &c.running.as_ref().unwrap().config {
            ControllerConfig::PdComputedTorque(p) => assert_eq!((p.kp, p.kv), (100.0, 20.0)),
            other => panic!("{other:?}"),
        }
        let c = built(|c| {
            c.set_str(var::CONTROLLER, 0, "pd_computed_torque").unwrap();
            c.set_f64(gain_index("Kp"), 0, 100.0).unwrap();
            c.set_f64(gain_index("Kd"), 0, 20.0).unwrap();
            c.set_f64(gain_index("m2"), 0, 2.0).unwrap();
        })
        .unwrap();
        match &c.running.as_ref().unwrap().config {
            ControllerConfig::PdComputedTorque(shared_types::config::PdComputedTorqueConfig {
                kp,
                kv,
                model: Some(m),
                ..
            }) => {
                assert_eq!((*kp, *kv, m.m1, m.m2), (100.0, 20.0, 0.8, 2.0));
            }
            other => panic!("{other:?}"),
        }
        let e = built(|c| c.set_str(var::CONTROLLER, 0, "fuzzy").unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown controller kind"), "{e}");
    }

    #[test]
    fn unknown_scenario_and_bad_hidden_are_errors() {
        let e = built(|c| c.set_str(var::SCENARIO, 0, "../etc/passwd").unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown scenario") && e.contains("ex4_3_1_two_layer_nn"),
            "{e}"
        );
        let e = built(|c| c.set_i32(var::HIDDEN, 0, 0).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("hidden"), "{e}");
        let e = built(|c| c.set_i32(var::HIDDEN, 0, 65).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("controller.hidden"), "{e}");
    }

    #[test]
    fn every_shipped_scenario_builds() {
        for (file, text) in scenarios::SCENARIO_FILES {
            let name = file.trim_end_matches(".toml").to_owned();
            let arm = Scenario::from_toml_str(text, std::path::Path::new(file), &name)
                .map(|s| matches!(s.plant, PlantConfig::TwoLinkArm(_)))
                .unwrap_or(true);
            let result = built(|c| c.set_str(var::SCENARIO, 0, &name).unwrap());
            if arm {
                result.unwrap_or_else(|e| panic!("{file}: {e}"));
            } else {
                // The ch. 2/6 scenarios (Brunovsky plants) are not for the arm controller FMU,
                // nor are the URDF arms (their URDF is not among the FMU's resources).
                let e = result
                    .err()
                    .unwrap_or_else(|| panic!("{file}: accepted"))
                    .to_string();
                let urdf =
                    text.contains("kind = \"urdf\"") && e.contains(".urdf: cannot read the file");
                assert!(e.contains("not the two-link arm") || urdf, "{file}: {e}");
            }
        }
    }

    #[test]
    fn state_round_trip_is_exact() {
        let mut a = built(|_| {}).unwrap();
        for k in 0..50 {
            a.set_f64(var::Q, 0, 0.01 * k as f64).unwrap();
            let _ = a.get_f64(var::TAU, 0).unwrap();
            a.do_step(k as f64 * 1e-3, 1e-3, &Log::discard()).unwrap();
        }
        let blob = a.save_state().unwrap();
        let mut b = NnController::with_resources(None);
        b.load_state(&blob).unwrap();
        for k in 50..100 {
            for m in [&mut a, &mut b] {
                m.set_f64(var::DQ, 1, 0.02 * k as f64).unwrap();
            }
            assert_eq!(
                a.get_f64(var::TAU, 1).unwrap().to_bits(),
                b.get_f64(var::TAU, 1).unwrap().to_bits()
            );
            assert_eq!(
                a.get_f64(var::W_NORM, 0).unwrap().to_bits(),
                b.get_f64(var::W_NORM, 0).unwrap().to_bits()
            );
            a.do_step(k as f64 * 1e-3, 1e-3, &Log::discard()).unwrap();
            b.do_step(k as f64 * 1e-3, 1e-3, &Log::discard()).unwrap();
        }
        assert!(b.load_state(&blob[..blob.len() - 3]).is_err());
    }

    #[test]
    fn unused_path_helpers() {
        assert_eq!(fmu_parameter_of("pd_gravity", "controller.kv"), Some("Kd"));
        assert_eq!(fmu_parameter_of("no_nn", "controller.kv"), Some("Kv"));
        assert_eq!(
            fmu_parameter_of("adaptive", "controller.model.m1"),
            Some("m1")
        );
        assert!(Path::new(DEFAULT_SCENARIO).extension().is_none());
    }

    /// Every float field of an early state (every gain overridden) and of a running one, in
    /// turn NaN, +inf and -inf: refused naming the field.
    #[test]
    fn a_non_finite_value_in_any_field_of_a_state_is_refused_naming_it() {
        let mut c = NnController::with_resources(None);
        for g in 0..GAINS.len() {
            let v = c.get_f64(var::FIRST_GAIN + g, 0).unwrap();
            c.set_f64(var::FIRST_GAIN + g, 0, 2.0 * v + 0.5).unwrap();
        }
        let early =
            super::super::assert_every_float_field_refuses_non_finite::<Snapshot, _>(&mut c);
        assert!(early > GAINS.len(), "{early}");
        // The running state from the scenario's own gains (the doubled ones break its design).
        let mut c = NnController::with_resources(None);
        c.enter_initialization(0.0, None, &Log::discard()).unwrap();
        c.exit_initialization(&Log::discard()).unwrap();
        c.do_step(0.0, 1e-3, &Log::discard()).unwrap();
        assert_eq!(
            super::super::assert_every_float_field_refuses_non_finite::<Snapshot, _>(&mut c),
            early - GAINS.len()
        );
    }
}
