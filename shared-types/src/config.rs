//! Scenario configuration (TOML).
//!
//! A scenario file has five parts: an optional `name`/`description`, `[run]`, `[plant]`,
//! `[reference]` and `[controller]`. Unknown keys are rejected, and so is every value outside
//! its range; errors name the file, the dotted key and the value.
//!
//! # Defaults (the one place they are defined)
//!
//! | key | default |
//! |---|---|
//! | `name` | the file stem |
//! | `run.substeps` | 1 (RK4 sub-steps per control period) |
//! | `run.mode` | `"lockstep"` |
//! | `plant.m1`, `m2`, `a1`, `a2`, `g` | 0.8, 2.3, 1.0, 1.0, 9.8 (Ex 3.4.1) |
//! | `plant.q0`, `plant.dq0` | `[0, 0]` |
//! | `plant.friction`, `plant.disturbance` | absent (none) |
//! | `reference.phase`, `reference.offset` (sinusoid) | zeros |
//! | `controller.model` (model-based controllers) | the plant's own parameters (exact model) |
//! | `controller.regression` (adaptive) | `"full"` |
//! | `controller.phi0` (adaptive) | `[0, 0]` |
//! | `controller.kappa` (NN) | 0.0 |
//! | `controller.kz`, `controller.zb` (two-layer NN) | 0.0, 0.0 |
//! | `controller.tuning` (two-layer NN) | `"augmented_backprop"` (Table 4.3.2) |
//! | `controller.tuning` (FLNN) | `"backprop"` (Table 4.2.1) |
//! | `controller.basis` (FLNN) | `"physics"` |
//! | `controller.init` (NN) | `"deterministic"` |
//! | `controller.seed` / `init_scale` (NN, `init = "random"`) | 1 / 0.1 |
//! | `controller.ideal_w_law` (Table 4.3.1) | `"sheet"` |

use crate::error::ConfigError;
use crate::two_link_arm::ArmParams;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest number of hidden neurons a two-layer or random-basis net may have: weights live in
/// statically sized matrices of this size.
pub const MAX_HIDDEN: usize = 64;

/// A loaded, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Scenario name (the file stem unless `name` is given).
    pub name: String,
    /// Free text.
    pub description: String,
    pub run: RunConfig,
    pub plant: PlantConfig,
    pub reference: ReferenceConfig,
    pub controller: ControllerConfig,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    run: RunConfig,
    plant: PlantConfig,
    reference: ReferenceConfig,
    controller: ControllerConfig,
}

/// How the loop is run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Control period h (s), > 0.
    pub period: f64,
    /// Duration T (s), > 0. The run has N = round(T/h) steps and N + 1 samples.
    pub duration: f64,
    /// RK4 sub-steps of the plant per control period, ≥ 1.
    #[serde(default = "one")]
    pub substeps: u32,
    /// Timing mode of the two-process transports.
    #[serde(default)]
    pub mode: TimingMode,
}

fn one() -> u32 {
    1
}

/// Timing mode of the co-simulation over a transport (see docs/semantics.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingMode {
    /// The plant waits for the command answering each state: as fast as possible, exact.
    #[default]
    Lockstep,
    /// The plant runs on the wall clock with absolute deadlines.
    Realtime,
}

impl RunConfig {
    /// Number of control steps N = round(T / h).
    pub fn steps(&self) -> u64 {
        (self.duration / self.period).round() as u64
    }

    /// Sample time t_k = k·h (computed, never accumulated).
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.period
    }
}

/// Viscous and Coulomb friction F(q̇) = F_v q̇ + F_c sgn(q̇).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    #[serde(default)]
    pub viscous: [f64; 2],
    #[serde(default)]
    pub coulomb: [f64; 2],
}

/// Bounded disturbance τ_d(t) = constant + amplitude · sin(omega · t), per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceConfig {
    #[serde(default)]
    pub constant: [f64; 2],
    #[serde(default)]
    pub amplitude: [f64; 2],
    #[serde(default)]
    pub omega: f64,
}

/// The two-link arm of chapter 3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmPlantConfig {
    #[serde(default = "d_m1")]
    pub m1: f64,
    #[serde(default = "d_m2")]
    pub m2: f64,
    #[serde(default = "d_a")]
    pub a1: f64,
    #[serde(default = "d_a")]
    pub a2: f64,
    #[serde(default = "d_g")]
    pub g: f64,
    #[serde(default)]
    pub q0: [f64; 2],
    #[serde(default)]
    pub dq0: [f64; 2],
    pub friction: Option<FrictionConfig>,
    pub disturbance: Option<DisturbanceConfig>,
}

fn d_m1() -> f64 {
    ArmParams::default().m1
}
fn d_m2() -> f64 {
    ArmParams::default().m2
}
fn d_a() -> f64 {
    1.0
}
fn d_g() -> f64 {
    9.8
}

impl ArmPlantConfig {
    pub fn params(&self) -> ArmParams {
        ArmParams {
            m1: self.m1,
            m2: self.m2,
            a1: self.a1,
            a2: self.a2,
            g: self.g,
        }
    }
}

/// The plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PlantConfig {
    /// Two-link planar elbow arm (ch. 3).
    TwoLinkArm(ArmPlantConfig),
    /// Van der Pol oscillator in Brunovsky form, Ex 2.1.2 (open loop) and the controlled forms
    /// of Ex 6.3.1 / 6.3.2 (ch. 2 and 6).
    VanDerPol(VanDerPolConfig),
    /// The three-state feedback-linearization example of §2.4.1 (Ex 2.4.1).
    ThreeState(ThreeStateConfig),
    /// The continuous stirred-tank reactor of Ex 6.3.3, dimensionless model (6.3.37).
    Cstr(CstrConfig),
}

/// Input gain g(x) of the Van der Pol plant `x1' = x2`, `x2' = (1 − x1²) x2 − x1 + g(x) u`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VdpInputGain {
    /// g = 1: Ex 2.1.2 (with u = 0 the free oscillator and its limit cycle).
    #[default]
    Unit,
    /// Ex 6.3.1, eq. (6.3.33): g = 1 + x1² + x2² (well-defined relative degree, g ≥ 1).
    WellDefined,
    /// Ex 6.3.2, eq. (6.3.34): g = x1² (ill-defined relative degree: g = 0 at x1 = 0).
    IllDefined,
}

/// The Van der Pol plant (state [x1, x2], output x1, input u).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VanDerPolConfig {
    /// Input gain g(x) (default `"unit"`).
    #[serde(default)]
    pub input_gain: VdpInputGain,
    /// Initial state [x1, x2] (default [0, 0]).
    #[serde(default)]
    pub x0: [f64; 2],
}

/// The three-state example of §2.4.1 (state [x1, x2, x3], output y = x1, input u).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreeStateConfig {
    /// Initial state (default [0, 0, 0]; the book's is not in the extract).
    #[serde(default)]
    pub x0: [f64; 3],
}

/// How the physical inlet-temperature step ΔT_f (K) enters the dimensionless CSTR model as d.
/// The book only says "a 5 K increase"; the mapping is a reconstruction **[rec]**.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InletDisturbanceScaling {
    /// Default: d = γ ΔT_f / T_fd (x2 = γ (T − T_fd)/T_fd); 5 K ⇒ d = 1/3. Reproduces the
    /// book's open-loop figures.
    #[default]
    Dimensionless,
    /// d = ΔT_f numerically (5 K ⇒ d = 5); kept to document that it does not reproduce the
    /// book (rise ≈ 100 K in case 1).
    Raw,
}

/// The CSTR of Ex 6.3.3 in the dimensionless form (6.3.37):
/// `x1' = −x1 + Da(1 − x1)e^{x2/(1+x2/γ)}`,
/// `x2' = −x2 + B Da(1 − x1)e^{x2/(1+x2/γ)} − β(x2 − x2c) + d(t) + β u`.
/// The plant's state vector as every transport sees it is `[T_K, x1, x2]` with the reactor
/// temperature `T_K = T_fd (1 + x2/γ)` in kelvin first (the tracked output; see
/// [`CSTR_LAYOUT`]). Time is dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CstrConfig {
    /// Heat of reaction B (case 1/2/3: 7, 8, 11).
    pub b: f64,
    /// Heat-transfer coefficient β (0.5, 0.3, 1.5).
    pub beta: f64,
    /// Damköhler number Da (0.110, 0.072, 0.135).
    pub da: f64,
    /// Activation energy γ (default 20, the book's).
    #[serde(default = "d_cstr_gamma")]
    pub gamma: f64,
    /// Nominal coolant temperature x2c, dimensionless (default 0 **[rec]**).
    #[serde(default)]
    pub x2c: f64,
    /// Nominal feed temperature T_fd in K (default 300).
    #[serde(default = "d_cstr_t_fd")]
    pub t_fd: f64,
    /// Time of the inlet-temperature step (default 40).
    #[serde(default = "d_cstr_step_time")]
    pub step_time: f64,
    /// Size of the inlet-temperature step in K (default +5; 0 disables it).
    #[serde(default = "d_cstr_step_kelvin")]
    pub step_kelvin: f64,
    /// How the step enters the model (default `"dimensionless"`).
    #[serde(default)]
    pub disturbance_scaling: InletDisturbanceScaling,
    /// Initial [x1, x2] (default [0, 0] **[rec]**: x2 = 0 is T = T_fd).
    #[serde(default)]
    pub x0: [f64; 2],
}

fn d_cstr_gamma() -> f64 {
    20.0
}
fn d_cstr_t_fd() -> f64 {
    300.0
}
fn d_cstr_step_time() -> f64 {
    40.0
}
fn d_cstr_step_kelvin() -> f64 {
    5.0
}

/// Names of a plant's signals: CSV columns, and the dimensions every transport uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantLayout {
    /// The state vector x (the first `output_names.len()` entries are the tracked outputs).
    pub state_names: &'static [&'static str],
    /// The tracked outputs y (one reference channel each).
    pub output_names: &'static [&'static str],
    /// The control inputs u.
    pub input_names: &'static [&'static str],
}

/// The two-link arm's signals.
pub const TWO_LINK_ARM_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["q1", "q2", "dq1", "dq2"],
    output_names: &["q1", "q2"],
    input_names: &["tau1", "tau2"],
};

/// The Van der Pol plant's signals.
pub const VAN_DER_POL_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["x1", "x2"],
    output_names: &["x1"],
    input_names: &["u"],
};

/// The three-state example's signals (y = x1; x2 is the internal dynamics).
pub const THREE_STATE_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["x1", "x2", "x3"],
    output_names: &["x1"],
    input_names: &["u"],
};

/// The CSTR's signals. The output is the reactor temperature, which is a function of x2; so
/// that the recorder's rule "the first `output_names.len()` states are the outputs" holds, the
/// state vector starts with `T_K = T_fd (1 + x2/γ)` in kelvin, followed by the model states x1
/// (conversion) and x2 (dimensionless temperature). The reference, e, the plot and summary.json
/// are therefore in kelvin.
pub const CSTR_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["T_K", "x1", "x2"],
    output_names: &["T_K"],
    input_names: &["u"],
};

impl PlantConfig {
    pub fn kind(&self) -> &'static str {
        match self {
            PlantConfig::TwoLinkArm(_) => "two_link_arm",
            PlantConfig::VanDerPol(_) => "van_der_pol",
            PlantConfig::ThreeState(_) => "three_state",
            PlantConfig::Cstr(_) => "cstr",
        }
    }

    /// The plant's signal names (the one place they are defined).
    pub fn layout(&self) -> PlantLayout {
        match self {
            PlantConfig::TwoLinkArm(_) => TWO_LINK_ARM_LAYOUT,
            PlantConfig::VanDerPol(_) => VAN_DER_POL_LAYOUT,
            PlantConfig::ThreeState(_) => THREE_STATE_LAYOUT,
            PlantConfig::Cstr(_) => CSTR_LAYOUT,
        }
    }
}

/// The desired trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceConfig {
    /// Per channel `offset + amplitude · sin(omega · t + phase)`; omega in rad/s.
    Sinusoid {
        amplitude: Vec<f64>,
        omega: Vec<f64>,
        phase: Option<Vec<f64>>,
        offset: Option<Vec<f64>>,
    },
    /// Constant set point.
    Constant { value: Vec<f64> },
}

/// The model a model-based controller believes (defaults to the plant's parameters).
pub type ModelConfig = Option<ArmParams>;

/// Which regression matrix the adaptive controller of Ex 3.4.1 uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegressionKind {
    /// The full, correct regression matrix of the equation sheet.
    #[default]
    Full,
    /// The book's deliberately wrong matrix ("unmodelled dynamics", Fig. 3.4.4).
    Unmodelled,
}

/// Weight tuning of the one-layer functional-link net.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlnnTuning {
    /// Table 4.2.1: Ẇ = F φ rᵀ.
    #[default]
    Backprop,
    /// Table 4.2.2: Ẇ = F φ rᵀ − κ F ‖r‖ W (e-modification).
    Emod,
}

/// Basis of the functional-link net.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlnnBasis {
    /// The partitioned physics basis of the two-link arm (see controller docs).
    #[default]
    Physics,
    /// A fixed random sigmoid layer σ(V₀ᵀ x) (V₀ drawn from `seed`), plus a bias.
    RandomSigmoid,
}

/// Weight tuning of the two-layer net.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TwoLayerTuning {
    /// Table 4.3.1, ideal case.
    Ideal,
    /// Table 4.3.2, augmented backprop.
    #[default]
    AugmentedBackprop,
    /// Table 4.3.3, augmented Hebbian.
    Hebbian,
}

/// The W law of Table 4.3.1 (marked [rec] in the equation sheet, hence an option).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IdealWLaw {
    /// The sheet's reconstruction: Ẇ = F σ̄ rᵀ.
    #[default]
    Sheet,
    /// With the Taylor-series correction of Table 4.3.2 but no e-mod: Ẇ = F(σ̄ − σ̂'Vᵀx) rᵀ.
    TaylorCorrected,
}

/// Initial weights of an NN controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightInit {
    /// W(0) = 0, V(0)[i][j] = 0.1·sin(1 + i + n_in·j).
    #[default]
    Deterministic,
    /// W(0) = 0, V(0) uniform in ±init_scale from `seed`.
    Random,
}

fn d_seed() -> u64 {
    1
}
fn d_init_scale() -> f64 {
    0.1
}

/// First-layer (V) initialisation of a ch. 6 net. The book states "Θ_f(0) = 0, g-net weights
/// 0.4" without saying whether Θ includes V: an explicit **[rec]** option.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HiddenInitKind {
    /// V uniform in ±half_width from a SplitMix64 stream seeded by `seed` (default).
    #[default]
    Uniform,
    /// Every V entry equals `value` (literal reading; all neurons stay identical).
    Constant,
}

/// Initial weights of one ch. 6 net: output weights all `w0`, first layer per `hidden`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetInitConfig {
    /// Every output weight's initial value.
    pub w0: f64,
    /// First-layer initialisation (default `"uniform"`).
    #[serde(default)]
    pub hidden: HiddenInitKind,
    /// Half width of the uniform V (default 1).
    #[serde(default = "d_one_f")]
    pub half_width: f64,
    /// Seed of the uniform V (default 1).
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Value of every V entry with `hidden = "constant"` (default 0).
    #[serde(default)]
    pub value: f64,
}

fn d_one_f() -> f64 {
    1.0
}

/// K_v of the ch. 6 controllers, v = −K_v r − Y_d (6.3.16–6.3.17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KvSchedule {
    /// K_v = K_N (default; the book's time-varying terms are lost in the OCR).
    #[default]
    Constant,
    /// **[rec]** K_v = K_N + K_Z (‖Θ̂_f‖_F + Θ_fm) (the sheet's formula, truncated after the
    /// f-net term).
    WeightNorm,
}

/// Approximation of sgn(r) in the robustifying term u_r (6.3.15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SignKind {
    /// tanh(r / sign_width) (default; Ex 6.3.1: "sgn(r) is approximated by a hyperbolic
    /// tangent"; the width is **[rec]**).
    #[default]
    Tanh,
    /// The exact signum.
    Sign,
}

/// Hidden-layer sizes the ch. 6 controllers are compiled for (weights are statically sized).
pub const BRUNOVSKY_HIDDEN: &[usize] = &[1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20];

/// The controller and its gains. Gains are scalars multiplying the identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerConfig {
    /// Ex 3.3.1: τ = M(q)(q̈_d + Kv ė + Kp e) + Vm q̇ + G.
    PdComputedTorque {
        kp: f64,
        kv: f64,
        model: ModelConfig,
    },
    /// PID computed torque: adds Ki ∫e inside the outer loop.
    PidComputedTorque {
        kp: f64,
        kv: f64,
        ki: f64,
        model: ModelConfig,
    },
    /// PD-gravity: τ = Kv ė + Kp e + G(q).
    PdGravity {
        kp: f64,
        kv: f64,
        model: ModelConfig,
    },
    /// Classical independent-joint PD: τ = Kv ė + Kp e.
    IndependentJointPd { kp: f64, kv: f64 },
    /// Ex 3.4.1 adaptive controller.
    Adaptive {
        kv: f64,
        lambda: f64,
        gamma: f64,
        #[serde(default)]
        regression: RegressionKind,
        #[serde(default)]
        phi0: [f64; 2],
        model: ModelConfig,
    },
    /// Robust saturation controller (3.4.16) with f̂ = G(q).
    RobustSaturation {
        kv: f64,
        lambda: f64,
        /// F(x): a constant bound on ‖f − f̂‖.
        bound: f64,
        epsilon: f64,
        model: ModelConfig,
    },
    /// One-layer functional-link NN, Tables 4.2.1 / 4.2.2.
    Flnn {
        kv: f64,
        lambda: f64,
        f: f64,
        #[serde(default)]
        kappa: f64,
        #[serde(default)]
        tuning: FlnnTuning,
        #[serde(default)]
        basis: FlnnBasis,
        /// Neurons of the random sigmoid basis.
        hidden: Option<usize>,
        #[serde(default = "d_seed")]
        seed: u64,
    },
    /// Two-layer NN, Tables 4.3.1 / 4.3.2 / 4.3.3.
    TwoLayerNn {
        kv: f64,
        lambda: f64,
        hidden: usize,
        f: f64,
        g: f64,
        #[serde(default)]
        kappa: f64,
        #[serde(default)]
        kz: f64,
        #[serde(default)]
        zb: f64,
        #[serde(default)]
        tuning: TwoLayerTuning,
        #[serde(default)]
        ideal_w_law: IdealWLaw,
        #[serde(default)]
        init: WeightInit,
        #[serde(default = "d_seed")]
        seed: u64,
        #[serde(default = "d_init_scale")]
        init_scale: f64,
    },
    /// τ = Kv r: the "no NN" baseline of chapter 4.
    NoNn { kv: f64, lambda: f64 },
    /// Open loop: u = the nominal input (default 0 per input), e.g. the CSTR's nominal coolant
    /// temperature x2c, the free Van der Pol oscillator (ch. 2 and 6 plants).
    OpenLoop {
        #[serde(default)]
        u: Option<Vec<f64>>,
    },
    /// Input–output feedback linearization (§2.4.1): u = (−f + y_d'' + Kd ė + Kp e [+ Ki ∫e])/g,
    /// eqs. 2.4.14 (PD) / 2.4.19 (PID, when `ki` is given) / 2.4.24 (Brunovsky form). The
    /// controller uses the exact plant model (three_state or van_der_pol plants).
    FeedbackLinearization { kp: f64, kd: f64, ki: Option<f64> },
    /// NN controller with known g, Table 6.2.1 (van_der_pol plants).
    NnKnownG {
        lambda: Vec<f64>,
        k_n: f64,
        kappa: f64,
        m_f: f64,
        n_f: f64,
        hidden: usize,
        f_init: NetInitConfig,
    },
    /// NN controller with unknown f and g, Table 6.3.1 (van_der_pol and cstr plants).
    NnUnknownG {
        lambda: Vec<f64>,
        k_n: f64,
        #[serde(default)]
        kv_schedule: KvSchedule,
        #[serde(default)]
        k_z: f64,
        #[serde(default)]
        theta_fm: f64,
        s: f64,
        gamma: f64,
        mu: f64,
        g_low: f64,
        kappa: f64,
        m_f: f64,
        n_f: f64,
        m_g: f64,
        n_g: f64,
        #[serde(default)]
        sign: SignKind,
        #[serde(default = "d_one_f")]
        sign_width: f64,
        hidden: usize,
        f_init: NetInitConfig,
        g_init: NetInitConfig,
    },
}

impl ControllerConfig {
    /// The `kind` string as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerConfig::PdComputedTorque { .. } => "pd_computed_torque",
            ControllerConfig::PidComputedTorque { .. } => "pid_computed_torque",
            ControllerConfig::PdGravity { .. } => "pd_gravity",
            ControllerConfig::IndependentJointPd { .. } => "independent_joint_pd",
            ControllerConfig::Adaptive { .. } => "adaptive",
            ControllerConfig::RobustSaturation { .. } => "robust_saturation",
            ControllerConfig::Flnn { .. } => "flnn",
            ControllerConfig::TwoLayerNn { .. } => "two_layer_nn",
            ControllerConfig::NoNn { .. } => "no_nn",
            ControllerConfig::OpenLoop { .. } => "open_loop",
            ControllerConfig::FeedbackLinearization { .. } => "feedback_linearization",
            ControllerConfig::NnKnownG { .. } => "nn_known_g",
            ControllerConfig::NnUnknownG { .. } => "nn_unknown_g",
        }
    }
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned());
        Self::from_toml_str(&text, path, &stem)
    }

    /// Parses and validates scenario text; `file` is used in error messages and `default_name`
    /// when the text has no `name`.
    pub fn from_toml_str(text: &str, file: &Path, default_name: &str) -> Result<Self, ConfigError> {
        let parsed: ScenarioFile = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        let scenario = Scenario {
            name: parsed.name.unwrap_or_else(|| default_name.to_owned()),
            description: parsed.description,
            run: parsed.run,
            plant: parsed.plant,
            reference: parsed.reference,
            controller: parsed.controller,
        };
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// Checks every value range; the error names `file`, the key and the value.
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let v = Validator { file };
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(v.err(
                "name",
                format!("{:?}", self.name),
                "must be non-empty ASCII letters, digits, '_' or '-' (it names services and folders)",
            ));
        }
        v.positive("run.period", self.run.period)?;
        v.positive("run.duration", self.run.duration)?;
        if self.run.duration < self.run.period {
            return Err(v.err(
                "run.duration",
                self.run.duration,
                "must be at least one period",
            ));
        }
        if self.run.steps() > 1_000_000_000 {
            return Err(v.err(
                "run.duration",
                self.run.duration,
                "more than 1e9 steps; increase run.period or shorten the run",
            ));
        }
        if self.run.substeps == 0 || self.run.substeps > 10_000 {
            return Err(v.err("run.substeps", self.run.substeps, "must be in 1..=10000"));
        }
        match &self.plant {
            PlantConfig::TwoLinkArm(p) => {
                v.arm("plant", &p.params())?;
                v.finite_arr("plant.q0", &p.q0)?;
                v.finite_arr("plant.dq0", &p.dq0)?;
                if let Some(fr) = &p.friction {
                    v.nonneg_arr("plant.friction.viscous", &fr.viscous)?;
                    v.nonneg_arr("plant.friction.coulomb", &fr.coulomb)?;
                }
                if let Some(d) = &p.disturbance {
                    v.finite_arr("plant.disturbance.constant", &d.constant)?;
                    v.finite_arr("plant.disturbance.amplitude", &d.amplitude)?;
                    v.nonneg("plant.disturbance.omega", d.omega)?;
                }
            }
            PlantConfig::VanDerPol(p) => v.finite_arr("plant.x0", &p.x0)?,
            PlantConfig::ThreeState(p) => v.finite_arr("plant.x0", &p.x0)?,
            PlantConfig::Cstr(p) => {
                v.positive("plant.b", p.b)?;
                v.positive("plant.beta", p.beta)?;
                v.positive("plant.da", p.da)?;
                v.positive("plant.gamma", p.gamma)?;
                v.positive("plant.t_fd", p.t_fd)?;
                v.finite("plant.x2c", p.x2c)?;
                v.nonneg("plant.step_time", p.step_time)?;
                v.finite("plant.step_kelvin", p.step_kelvin)?;
                v.finite_arr("plant.x0", &p.x0)?;
                if p.x0[1] <= -p.gamma {
                    return Err(v.err(
                        "plant.x0[1]",
                        p.x0[1],
                        "must be > -gamma (T = T_fd (1 + x2/gamma) > 0 K)",
                    ));
                }
            }
        }
        let channels = self.plant.layout().output_names.len();
        match &self.reference {
            ReferenceConfig::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                v.channels("reference.amplitude", amplitude, channels)?;
                v.channels("reference.omega", omega, channels)?;
                for (i, w) in omega.iter().enumerate() {
                    v.nonneg(&format!("reference.omega[{i}]"), *w)?;
                }
                if let Some(p) = phase {
                    v.channels("reference.phase", p, channels)?;
                }
                if let Some(o) = offset {
                    v.channels("reference.offset", o, channels)?;
                }
            }
            ReferenceConfig::Constant { value } => {
                v.channels("reference.value", value, channels)?
            }
        }
        self.validate_controller(&v)
    }

    fn validate_controller(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        if let Some(allowed) = self.brunovsky_controller_plants() {
            if !allowed.contains(&self.plant.kind()) {
                return Err(v.err(
                    "controller.kind",
                    format!("{:?}", self.controller.kind()),
                    &format!(
                        "is not available for plant.kind = {:?} (it needs one of {allowed:?})",
                        self.plant.kind()
                    ),
                ));
            }
            return self.validate_brunovsky_controller(v);
        }
        if !matches!(self.plant, PlantConfig::TwoLinkArm(_)) {
            return Err(v.err(
                "controller.kind",
                format!("{:?}", self.controller.kind()),
                &format!(
                    "is a robot-arm controller (ch. 3-4); plant.kind = {:?} takes open_loop, \
                     feedback_linearization, nn_known_g or nn_unknown_g",
                    self.plant.kind()
                ),
            ));
        }
        let model = |m: &ModelConfig| -> Result<(), ConfigError> {
            match m {
                Some(p) => v.arm("controller.model", p),
                None => Ok(()),
            }
        };
        match &self.controller {
            ControllerConfig::PdComputedTorque { kp, kv, model: m }
            | ControllerConfig::PdGravity { kp, kv, model: m } => {
                v.nonneg("controller.kp", *kp)?;
                v.nonneg("controller.kv", *kv)?;
                model(m)
            }
            ControllerConfig::PidComputedTorque {
                kp,
                kv,
                ki,
                model: m,
            } => {
                v.nonneg("controller.kp", *kp)?;
                v.nonneg("controller.kv", *kv)?;
                v.nonneg("controller.ki", *ki)?;
                model(m)
            }
            ControllerConfig::IndependentJointPd { kp, kv } => {
                v.nonneg("controller.kp", *kp)?;
                v.nonneg("controller.kv", *kv)
            }
            ControllerConfig::Adaptive {
                kv,
                lambda,
                gamma,
                phi0,
                model: m,
                ..
            } => {
                v.positive("controller.kv", *kv)?;
                v.positive("controller.lambda", *lambda)?;
                v.positive("controller.gamma", *gamma)?;
                v.finite_arr("controller.phi0", phi0)?;
                model(m)
            }
            ControllerConfig::RobustSaturation {
                kv,
                lambda,
                bound,
                epsilon,
                model: m,
            } => {
                v.positive("controller.kv", *kv)?;
                v.positive("controller.lambda", *lambda)?;
                v.nonneg("controller.bound", *bound)?;
                v.positive("controller.epsilon", *epsilon)?;
                model(m)
            }
            ControllerConfig::Flnn {
                kv,
                lambda,
                f,
                kappa,
                tuning,
                basis,
                hidden,
                ..
            } => {
                v.positive("controller.kv", *kv)?;
                v.positive("controller.lambda", *lambda)?;
                v.positive("controller.f", *f)?;
                v.nonneg("controller.kappa", *kappa)?;
                if *tuning == FlnnTuning::Emod && *kappa <= 0.0 {
                    return Err(v.err(
                        "controller.kappa",
                        *kappa,
                        "must be > 0 with tuning = \"emod\" (Table 4.2.2)",
                    ));
                }
                match (basis, hidden) {
                    (FlnnBasis::RandomSigmoid, None) => Err(v.err(
                        "controller.hidden",
                        "(missing)",
                        "basis = \"random_sigmoid\" needs the number of neurons",
                    )),
                    (FlnnBasis::RandomSigmoid, Some(h)) => v.hidden("controller.hidden", *h),
                    (FlnnBasis::Physics, Some(h)) => Err(v.err(
                        "controller.hidden",
                        *h,
                        "the physics basis has a fixed size; `hidden` is for basis = \"random_sigmoid\"",
                    )),
                    (FlnnBasis::Physics, None) => Ok(()),
                }
            }
            ControllerConfig::TwoLayerNn {
                kv,
                lambda,
                hidden,
                f,
                g,
                kappa,
                kz,
                zb,
                tuning,
                init_scale,
                ..
            } => {
                v.positive("controller.kv", *kv)?;
                v.positive("controller.lambda", *lambda)?;
                v.hidden("controller.hidden", *hidden)?;
                v.positive("controller.f", *f)?;
                v.positive("controller.g", *g)?;
                v.nonneg("controller.kappa", *kappa)?;
                v.nonneg("controller.kz", *kz)?;
                v.nonneg("controller.zb", *zb)?;
                v.nonneg("controller.init_scale", *init_scale)?;
                if *tuning != TwoLayerTuning::Ideal && *kappa <= 0.0 {
                    return Err(v.err(
                        "controller.kappa",
                        *kappa,
                        "must be > 0 for the augmented tunings (Tables 4.3.2, 4.3.3)",
                    ));
                }
                Ok(())
            }
            ControllerConfig::NoNn { kv, lambda } => {
                v.positive("controller.kv", *kv)?;
                v.positive("controller.lambda", *lambda)
            }
            ControllerConfig::OpenLoop { .. }
            | ControllerConfig::FeedbackLinearization { .. }
            | ControllerConfig::NnKnownG { .. }
            | ControllerConfig::NnUnknownG { .. } => unreachable!("handled above"),
        }
    }

    /// The plant kinds a ch. 2/6 controller runs on (None for the arm controllers).
    fn brunovsky_controller_plants(&self) -> Option<&'static [&'static str]> {
        match &self.controller {
            ControllerConfig::OpenLoop { .. } => Some(&["van_der_pol", "three_state", "cstr"]),
            ControllerConfig::FeedbackLinearization { .. } => Some(&["three_state", "van_der_pol"]),
            ControllerConfig::NnKnownG { .. } => Some(&["van_der_pol"]),
            ControllerConfig::NnUnknownG { .. } => Some(&["van_der_pol", "cstr"]),
            _ => None,
        }
    }

    /// Length n of the Brunovsky chain the ch. 6 NN controllers work on: 2 for the Van der Pol
    /// plants, 1 for the CSTR (relative degree 1 in x2).
    pub fn chain_length(&self) -> usize {
        match &self.plant {
            PlantConfig::Cstr(_) => 1,
            _ => 2,
        }
    }

    /// The design conditions of §2.4.1 and Tables 6.2.1 / 6.3.1, checked at load time.
    fn validate_brunovsky_controller(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        match &self.controller {
            ControllerConfig::OpenLoop { u } => {
                if let Some(u) = u {
                    v.channels_named(
                        "controller.u",
                        u,
                        self.plant.layout().input_names.len(),
                        "plant input",
                    )?;
                }
                Ok(())
            }
            ControllerConfig::FeedbackLinearization { kp, kd, ki } => {
                v.positive("controller.kp", *kp)?;
                v.positive("controller.kd", *kd)?;
                if let Some(ki) = ki {
                    v.nonneg("controller.ki", *ki)?;
                    if *ki >= kp * kd {
                        return Err(v.err(
                            "controller.ki",
                            *ki,
                            &format!(
                                "must be < kp*kd = {} (Hurwitz s^3 + kd s^2 + kp s + ki, eq. 2.4.19)",
                                kp * kd
                            ),
                        ));
                    }
                }
                Ok(())
            }
            ControllerConfig::NnKnownG {
                lambda,
                k_n,
                kappa,
                m_f,
                n_f,
                hidden,
                f_init,
            } => {
                v.lambda_chain("controller.lambda", lambda, self.chain_length())?;
                v.positive("controller.k_n", *k_n)?;
                v.positive("controller.kappa", *kappa)?;
                v.positive("controller.m_f", *m_f)?;
                v.positive("controller.n_f", *n_f)?;
                v.brunovsky_hidden("controller.hidden", *hidden)?;
                v.net_init("controller.f_init", f_init)
            }
            ControllerConfig::NnUnknownG {
                lambda,
                k_n,
                kv_schedule,
                k_z,
                theta_fm,
                s,
                gamma,
                mu,
                g_low,
                kappa,
                m_f,
                n_f,
                m_g,
                n_g,
                sign,
                sign_width,
                hidden,
                f_init,
                g_init,
            } => {
                v.lambda_chain("controller.lambda", lambda, self.chain_length())?;
                v.positive("controller.k_n", *k_n)?;
                if *kv_schedule == KvSchedule::WeightNorm {
                    v.nonneg("controller.k_z", *k_z)?;
                    v.nonneg("controller.theta_fm", *theta_fm)?;
                } else if *k_z != 0.0 || *theta_fm != 0.0 {
                    return Err(v.err(
                        if *k_z != 0.0 {
                            "controller.k_z"
                        } else {
                            "controller.theta_fm"
                        },
                        if *k_z != 0.0 { *k_z } else { *theta_fm },
                        "is used only with kv_schedule = \"weight_norm\"",
                    ));
                }
                // Table 6.3.1 design conditions: s > 0, 0 < γ < ln 2 / s, μ ≥ 2, g_low > 0.
                v.positive("controller.s", *s)?;
                v.positive("controller.gamma", *gamma)?;
                let limit = std::f64::consts::LN_2 / s;
                if *gamma >= limit {
                    return Err(v.err(
                        "controller.gamma",
                        *gamma,
                        &format!(
                            "must be < ln 2 / s = {limit:.6} (s = {s}; Table 6.3.1 design condition)"
                        ),
                    ));
                }
                v.finite("controller.mu", *mu)?;
                if *mu < 2.0 {
                    return Err(v.err(
                        "controller.mu",
                        *mu,
                        "must be >= 2 (Table 6.3.1 design condition)",
                    ));
                }
                v.positive("controller.g_low", *g_low)?;
                v.positive("controller.kappa", *kappa)?;
                v.positive("controller.m_f", *m_f)?;
                v.positive("controller.n_f", *n_f)?;
                v.positive("controller.m_g", *m_g)?;
                v.positive("controller.n_g", *n_g)?;
                if *sign == SignKind::Tanh {
                    v.positive("controller.sign_width", *sign_width)?;
                }
                v.brunovsky_hidden("controller.hidden", *hidden)?;
                v.net_init("controller.f_init", f_init)?;
                v.net_init("controller.g_init", g_init)
            }
            _ => unreachable!("only ch. 2/6 controllers"),
        }
    }

    /// Steps N of the run.
    pub fn steps(&self) -> u64 {
        self.run.steps()
    }

    /// A 64-bit fingerprint (FNV-1a) of everything that decides the numbers both processes
    /// compute: plant, reference, controller, period and sub-steps. Duration, timing mode and
    /// name are left out, so a plant run shortened with `--duration` still matches its controller.
    pub fn fingerprint(&self) -> u64 {
        #[derive(Serialize)]
        struct Numbers<'a> {
            period: f64,
            substeps: u32,
            plant: &'a PlantConfig,
            reference: &'a ReferenceConfig,
            controller: &'a ControllerConfig,
        }
        let text = toml::to_string(&Numbers {
            period: self.run.period,
            substeps: self.run.substeps,
            plant: &self.plant,
            reference: &self.reference,
            controller: &self.controller,
        })
        .unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h
    }
}

struct Validator<'a> {
    file: &'a Path,
}

impl Validator<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, reason: &str) -> ConfigError {
        ConfigError::InvalidValue {
            file: PathBuf::from(self.file),
            key: key.to_owned(),
            value: value.to_string(),
            reason: reason.to_owned(),
        }
    }

    fn finite(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.err(key, x, "must be a finite number"))
        }
    }

    fn positive(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        self.finite(key, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, x, "must be > 0"))
        }
    }

    fn nonneg(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        self.finite(key, x)?;
        if x >= 0.0 {
            Ok(())
        } else {
            Err(self.err(key, x, "must be >= 0 (negative gains are not allowed)"))
        }
    }

    fn finite_arr(&self, key: &str, xs: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in xs.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *x)?;
        }
        Ok(())
    }

    fn nonneg_arr(&self, key: &str, xs: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in xs.iter().enumerate() {
            self.nonneg(&format!("{key}[{i}]"), *x)?;
        }
        Ok(())
    }

    fn channels(&self, key: &str, xs: &[f64], n: usize) -> Result<(), ConfigError> {
        if xs.len() != n {
            return Err(self.err(
                key,
                format!("{xs:?}"),
                &format!("needs exactly {n} values, one per plant output"),
            ));
        }
        self.finite_arr(key, xs)
    }

    fn channels_named(
        &self,
        key: &str,
        xs: &[f64],
        n: usize,
        what: &str,
    ) -> Result<(), ConfigError> {
        if xs.len() != n {
            return Err(self.err(
                key,
                format!("{xs:?}"),
                &format!("needs exactly {n} values, one per {what}"),
            ));
        }
        self.finite_arr(key, xs)
    }

    /// Λ = [λ1 … λ_{n−1}, 1] (eq. 6.3.22): n entries, λ_i > 0, the last exactly 1.
    fn lambda_chain(&self, key: &str, lambda: &[f64], n: usize) -> Result<(), ConfigError> {
        if lambda.len() != n {
            return Err(self.err(
                key,
                format!("{lambda:?}"),
                &format!("needs exactly {n} values (the Brunovsky chain length of this plant)"),
            ));
        }
        for (i, l) in lambda.iter().enumerate().take(n - 1) {
            self.positive(&format!("{key}[{i}]"), *l)?;
        }
        if lambda[n - 1] != 1.0 {
            return Err(self.err(
                &format!("{key}[{}]", n - 1),
                lambda[n - 1],
                "must be 1 (Λ = [λ1 … λ_(n-1), 1], eq. 6.3.22)",
            ));
        }
        Ok(())
    }

    fn brunovsky_hidden(&self, key: &str, h: usize) -> Result<(), ConfigError> {
        if BRUNOVSKY_HIDDEN.contains(&h) {
            Ok(())
        } else {
            Err(self.err(key, h, &format!("must be one of {BRUNOVSKY_HIDDEN:?}")))
        }
    }

    fn net_init(&self, key: &str, n: &NetInitConfig) -> Result<(), ConfigError> {
        self.finite(&format!("{key}.w0"), n.w0)?;
        match n.hidden {
            HiddenInitKind::Uniform => self.nonneg(&format!("{key}.half_width"), n.half_width),
            HiddenInitKind::Constant => self.finite(&format!("{key}.value"), n.value),
        }
    }

    fn hidden(&self, key: &str, h: usize) -> Result<(), ConfigError> {
        if (1..=MAX_HIDDEN).contains(&h) {
            Ok(())
        } else {
            Err(self.err(key, h, &format!("must be in 1..={MAX_HIDDEN}")))
        }
    }

    fn arm(&self, prefix: &str, p: &ArmParams) -> Result<(), ConfigError> {
        self.positive(&format!("{prefix}.m1"), p.m1)?;
        self.positive(&format!("{prefix}.m2"), p.m2)?;
        self.positive(&format!("{prefix}.a1"), p.a1)?;
        self.positive(&format!("{prefix}.a2"), p.a2)?;
        self.nonneg(&format!("{prefix}.g"), p.g)
    }
}
