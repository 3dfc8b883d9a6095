//! The `[controller]` table: one config type per book table or example, validated once
//! ([`ControllerConfig::validate`]) and turned into its controller by the controller crate's
//! `TryFrom` impls. Gains are scalars multiplying the identity.

use super::discrete::{
    DiscreteOneLayerConfig, DiscreteOneLayerPeConfig, DiscretePdConfig, DiscreteThreeLayerConfig,
};
use super::discrete_fb::{
    DiscreteFbMultilayerConfig, DiscreteFbOneLayerConfig, DiscreteFbPdConfig,
    DiscreteIdentifierConfig,
};
use super::force_position::ForcePositionNnConfig;
use super::plant::PlantConfig;
use super::rled::RledBacksteppingConfig;
use super::singular_perturbation::SingularPerturbationNnConfig;
use super::urdf_model::UrdfModelConfig;
use super::validate::Validator;
use crate::error::ConfigError;
use crate::two_link_arm::ArmParams;
use serde::{Deserialize, Serialize};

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
    /// §4.4.3: the 13-function regression basis of the equation sheet, in which the arm's
    /// f(x) = Wᵀφ(x) holds exactly for a constant W known in closed form (no bias term).
    Exact,
}

/// Input preprocessing of the partitioned NN's subnets (§4.4.2, a **[rec]** of the sheet).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preprocessing {
    /// §4.4.2: a revolute joint angle q_i enters as (cos q_i, sin q_i); velocities as they are;
    /// sgn q̇_i is added for the friction subnet.
    #[default]
    Trig,
    /// No preprocessing: the subnets see q and q̇ themselves.
    Raw,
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

/// What keeps the g-net estimate ĝ above g_low in Table 6.3.1 (`g_projection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GProjectionKind {
    /// **[rec]** (default) after each I = 1 tuning step, the smallest change of the output
    /// weights W_g that makes ĝ(x_k) ≥ (1 + `g_projection_margin`)·g_low at the sample's x
    /// (projection onto a half-space that holds the ideal weights when g ≥ g_low — the guard
    /// issue 10 cites from the authors' papers, not checked against them here). I = 0 still
    /// freezes the g-net (6.3.25).
    #[default]
    Floor,
    /// Table 6.3.1 as printed: no projection; only the I = 0 freeze guards ĝ. At h = 1 ms in
    /// Ex 6.3.1 one tuning step of the start-up transient drops ĝ below g_low and the g-net
    /// stays frozen (I = 0) for the rest of the run.
    None,
}

/// Hidden-layer sizes the ch. 6 controllers are compiled for (weights are statically sized).
pub const BRUNOVSKY_HIDDEN: &[usize] = &[1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20];

/// What a controller's validation needs to know of the plant it runs on.
#[derive(Debug, Clone, Copy)]
pub struct PlantContext<'a> {
    pub plant: &'a PlantConfig,
    /// Length n of the Brunovsky chain (ch. 6 controllers): 2 for Van der Pol, 1 for the CSTR.
    pub chain_length: usize,
}

/// Ex 3.3.1 PD computed torque: τ = M(q)(q̈_d + Kv ė + Kp e) + Vm q̇ + G.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdComputedTorqueConfig {
    pub kp: f64,
    pub kv: f64,
    pub model: ModelConfig,
    /// The arm believed on a URDF plant (default: the plant's own; see [`UrdfModelConfig`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_model: Option<UrdfModelConfig>,
}

/// PID computed torque: adds Ki ∫e inside the outer loop (§3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidComputedTorqueConfig {
    pub kp: f64,
    pub kv: f64,
    pub ki: f64,
    pub model: ModelConfig,
    /// The arm believed on a URDF plant (default: the plant's own; see [`UrdfModelConfig`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_model: Option<UrdfModelConfig>,
}

/// PD-gravity (§3.3.3): τ = Kv ė + Kp e + G(q).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGravityConfig {
    pub kp: f64,
    pub kv: f64,
    pub model: ModelConfig,
    /// The arm believed on a URDF plant (default: the plant's own; see [`UrdfModelConfig`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_model: Option<UrdfModelConfig>,
}

/// Classical independent-joint PD (§3.3.3): τ = Kv ė + Kp e.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IndependentJointPdConfig {
    pub kp: f64,
    pub kv: f64,
}

/// Ex 3.4.1 adaptive controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveConfig {
    pub kv: f64,
    pub lambda: f64,
    pub gamma: f64,
    #[serde(default)]
    pub regression: RegressionKind,
    #[serde(default)]
    pub phi0: [f64; 2],
    pub model: ModelConfig,
}

/// Robust saturation controller (3.4.16) with f̂ = G(q).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSaturationConfig {
    pub kv: f64,
    pub lambda: f64,
    /// F(x): a constant bound on ‖f − f̂‖.
    pub bound: f64,
    pub epsilon: f64,
    pub model: ModelConfig,
    /// The arm believed on a URDF plant (default: the plant's own; see [`UrdfModelConfig`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_model: Option<UrdfModelConfig>,
}

/// One-layer functional-link NN, Tables 4.2.1 / 4.2.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlnnConfig {
    pub kv: f64,
    pub lambda: f64,
    pub f: f64,
    /// F_G for the basis functions that are not products with ζ (physics and exact bases;
    /// default: `f`).
    #[serde(default)]
    pub f_g: Option<f64>,
    #[serde(default)]
    pub kappa: f64,
    #[serde(default)]
    pub tuning: FlnnTuning,
    #[serde(default)]
    pub basis: FlnnBasis,
    /// Neurons of the random sigmoid basis.
    pub hidden: Option<usize>,
    #[serde(default = "d_seed")]
    pub seed: u64,
}

/// Two-layer NN, Tables 4.3.1 / 4.3.2 / 4.3.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoLayerNnConfig {
    pub kv: f64,
    pub lambda: f64,
    pub hidden: usize,
    pub f: f64,
    pub g: f64,
    #[serde(default)]
    pub kappa: f64,
    #[serde(default)]
    pub kz: f64,
    #[serde(default)]
    pub zb: f64,
    #[serde(default)]
    pub tuning: TwoLayerTuning,
    #[serde(default)]
    pub ideal_w_law: IdealWLaw,
    #[serde(default)]
    pub init: WeightInit,
    #[serde(default = "d_seed")]
    pub seed: u64,
    #[serde(default = "d_init_scale")]
    pub init_scale: f64,
}

fn d_subnet_hidden() -> usize {
    6
}

/// Most sigmoid neurons of one partitioned-NN subnet (the basis is statically sized).
pub const MAX_SUBNET_HIDDEN: usize = 16;

/// §4.4 partitioned NN: subnets for M(q)ζ1, Vm(q,q̇)ζ2, G(q), F(q̇), each a one-layer net with
/// a fixed sigmoid layer on the preprocessed inputs, which together are one functional-link
/// net with the Kronecker-product basis, tuned by the whole-net law of Table 4.2.1 / 4.2.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartitionedNnConfig {
    pub kv: f64,
    pub lambda: f64,
    /// F = f I for the M ζ1 and Vm ζ2 subnets.
    pub f: f64,
    /// F_G = f_g I for the G and F subnets (default: `f`).
    #[serde(default)]
    pub f_g: Option<f64>,
    #[serde(default)]
    pub kappa: f64,
    #[serde(default)]
    pub tuning: FlnnTuning,
    #[serde(default)]
    pub preprocessing: Preprocessing,
    /// Sigmoid neurons of the M subnet (default 6).
    #[serde(default = "d_subnet_hidden")]
    pub hidden_m: usize,
    /// Sigmoid neurons of the Vm subnet (default 6).
    #[serde(default = "d_subnet_hidden")]
    pub hidden_v: usize,
    /// Sigmoid neurons of the G subnet (default 6).
    #[serde(default = "d_subnet_hidden")]
    pub hidden_g: usize,
    /// Seed of the fixed first layers.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Half width of the uniform fixed first layers (default 1).
    #[serde(default = "d_one_f")]
    pub init_scale: f64,
}

/// τ = Kv r: the "no NN" baseline of chapter 4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoNnConfig {
    pub kv: f64,
    pub lambda: f64,
}

/// Open loop: u = the nominal input (default 0 per input), e.g. the CSTR's nominal coolant
/// temperature x2c, the free Van der Pol oscillator (ch. 2 and 6 plants).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenLoopConfig {
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    /// A scheduled input instead of the constant `u` (the §5.2 open-loop tests).
    #[serde(default)]
    pub schedule: Option<OpenLoopSchedule>,
}

/// A scheduled open-loop input u(t_k), evaluated at the sample times (then held by the plant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum OpenLoopSchedule {
    /// Bang–bang (Figs. 5.2.1–5.2.3 **[rec]**): +amplitude on [0, switch_time),
    /// −amplitude on [switch_time, 2·switch_time), 0 after.
    BangBang { amplitude: f64, switch_time: f64 },
    /// A step: 0 before `time`, `amplitude` from `time` on (§5.2.2's 1 V step at t = 0).
    Step {
        amplitude: f64,
        #[serde(default)]
        time: f64,
    },
    /// amplitude · sin(2π t / period + phase): the exogenous input of the ch. 9 identifier
    /// example, u(k) = sin(2πk/25) (period in units of t: samples with h = 1).
    Sine {
        amplitude: f64,
        period: f64,
        #[serde(default)]
        phase: f64,
    },
}

/// Input–output feedback linearization (§2.4.1): u = (−f + y_d'' + Kd ė + Kp e [+ Ki ∫e])/g,
/// eqs. 2.4.14 (PD) / 2.4.19 (PID, when `ki` is given) / 2.4.24 (Brunovsky form). The
/// controller uses the exact plant model (three_state or van_der_pol plants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackLinearizationConfig {
    pub kp: f64,
    pub kd: f64,
    pub ki: Option<f64>,
}

/// NN controller with known g, Table 6.2.1 (van_der_pol plants).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NnKnownGConfig {
    pub lambda: Vec<f64>,
    pub k_n: f64,
    pub kappa: f64,
    pub m_f: f64,
    pub n_f: f64,
    pub hidden: usize,
    pub f_init: NetInitConfig,
}

/// NN controller with unknown f and g, Table 6.3.1 (van_der_pol and cstr plants).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NnUnknownGConfig {
    pub lambda: Vec<f64>,
    pub k_n: f64,
    #[serde(default)]
    pub kv_schedule: KvSchedule,
    #[serde(default)]
    pub k_z: f64,
    #[serde(default)]
    pub theta_fm: f64,
    pub s: f64,
    pub gamma: f64,
    pub mu: f64,
    pub g_low: f64,
    pub kappa: f64,
    pub m_f: f64,
    pub n_f: f64,
    pub m_g: f64,
    pub n_g: f64,
    #[serde(default)]
    pub sign: SignKind,
    #[serde(default = "d_one_f")]
    pub sign_width: f64,
    pub hidden: usize,
    pub f_init: NetInitConfig,
    pub g_init: NetInitConfig,
    /// ĝ ≥ g_low projection of the g-net update (default `"floor"`).
    #[serde(default)]
    pub g_projection: GProjectionKind,
    /// Relative margin of the floor: ĝ(x_k) ≥ (1 + margin)·g_low after each I = 1 step
    /// (default 0.05; 0 ..= 1; only with `g_projection = "floor"`).
    #[serde(default = "d_g_projection_margin")]
    pub g_projection_margin: f64,
}

fn d_g_projection_margin() -> f64 {
    0.05
}

/// Declares [`ControllerConfig`] (one newtype variant per config type), its kind strings and
/// the plants each kind runs on, from one list.
macro_rules! controller_kinds {
    ($( $(#[$doc:meta])* $variant:ident($ty:ident) = $kind:literal on $plants:expr; )*) => {
        /// The controller: one variant per config type, tagged by `kind` in the file.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind")]
        pub enum ControllerConfig {
            $( $(#[$doc])* #[serde(rename = $kind)] $variant($ty), )*
        }

        impl ControllerConfig {
            /// Every `kind` string, in declaration order.
            pub const KINDS: &'static [&'static str] = &[$($kind),*];

            /// The `kind` string as written in the file.
            pub fn kind(&self) -> &'static str {
                match self { $(ControllerConfig::$variant(_) => $kind,)* }
            }

            /// The plant kinds this controller runs on.
            pub fn plant_kinds(&self) -> &'static [&'static str] {
                match self { $(ControllerConfig::$variant(_) => $plants,)* }
            }

            /// Reads the `[controller]` table of kind `kind` from `text`.
            pub(crate) fn parse(kind: &str, text: &str) -> Result<Self, toml::de::Error> {
                use super::parse::{section, Tagged};
                match kind {
                    $($kind => section::<Tagged<$ty>>(text, "controller")
                        .map(|t| ControllerConfig::$variant(t.0)),)*
                    other => unreachable!("kind {other:?} was checked against KINDS"),
                }
            }
        }
    };
}

const ARM: &[&str] = &["two_link_arm", "urdf"];
const DISCRETE: &[&str] = &["discrete_brunovsky"];

controller_kinds! {
    /// Ex 3.3.1.
    PdComputedTorque(PdComputedTorqueConfig) = "pd_computed_torque" on ARM;
    /// PID computed torque.
    PidComputedTorque(PidComputedTorqueConfig) = "pid_computed_torque" on ARM;
    /// PD-gravity.
    PdGravity(PdGravityConfig) = "pd_gravity" on ARM;
    /// Independent-joint PD.
    IndependentJointPd(IndependentJointPdConfig) = "independent_joint_pd" on ARM;
    /// Ex 3.4.1.
    Adaptive(AdaptiveConfig) = "adaptive" on ARM;
    /// Eq. 3.4.16.
    RobustSaturation(RobustSaturationConfig) = "robust_saturation" on ARM;
    /// Tables 4.2.1 / 4.2.2.
    Flnn(FlnnConfig) = "flnn" on ARM;
    /// Tables 4.3.1 / 4.3.2 / 4.3.3.
    TwoLayerNn(TwoLayerNnConfig) = "two_layer_nn" on ARM;
    /// §4.4 partitioned NN.
    PartitionedNn(PartitionedNnConfig) = "partitioned_nn" on ARM;
    /// The ch. 4 baseline τ = Kv r.
    NoNn(NoNnConfig) = "no_nn" on ARM;
    /// Open loop (ch. 2/6 plants).
    OpenLoop(OpenLoopConfig) = "open_loop" on &["van_der_pol", "three_state", "cstr", "flexible_link", "dc_motor", "discrete_brunovsky"];
    /// §2.4.1.
    FeedbackLinearization(FeedbackLinearizationConfig) = "feedback_linearization" on &["three_state", "van_der_pol"];
    /// Table 6.2.1.
    NnKnownG(NnKnownGConfig) = "nn_known_g" on &["van_der_pol"];
    /// Table 6.3.1.
    NnUnknownG(NnUnknownGConfig) = "nn_unknown_g" on &["van_der_pol", "cstr"];
    /// Table 5.4.1 NN backstepping / the Fig. 5.4.3 PD-only baseline (RLED arm).
    RledBackstepping(RledBacksteppingConfig) = "rled_backstepping" on &["rled_arm"];
    /// Table 5.3.1 NN slow controller + boundary-layer correction (flexible link).
    SingularPerturbationNn(SingularPerturbationNnConfig) = "singular_perturbation_nn" on &["flexible_link"];
    /// The PD-only discrete baseline of chapter 7.
    DiscretePd(DiscretePdConfig) = "discrete_pd" on DISCRETE;
    /// Table 7.2.1 (and its projection variant).
    DiscreteOneLayerPe(DiscreteOneLayerPeConfig) = "discrete_one_layer_pe" on DISCRETE;
    /// Table 7.2.2.
    DiscreteOneLayer(DiscreteOneLayerConfig) = "discrete_one_layer" on DISCRETE;
    /// Table 7.3.1.
    DiscreteThreeLayerPe(DiscreteThreeLayerConfig) = "discrete_three_layer_pe" on DISCRETE;
    /// Table 7.3.2.
    DiscreteThreeLayer(DiscreteThreeLayerConfig) = "discrete_three_layer" on DISCRETE;
    /// The PD-only baseline of chapter 8 (u = v/g_nominal).
    DiscreteFbPd(DiscreteFbPdConfig) = "discrete_fb_pd" on DISCRETE;
    /// Table 8.3.1.
    DiscreteFbOneLayerPe(DiscreteFbOneLayerConfig) = "discrete_fb_one_layer_pe" on DISCRETE;
    /// Table 8.3.2.
    DiscreteFbOneLayer(DiscreteFbOneLayerConfig) = "discrete_fb_one_layer" on DISCRETE;
    /// Table 8.4.1.
    DiscreteFbMultilayerPe(DiscreteFbMultilayerConfig) = "discrete_fb_multilayer_pe" on DISCRETE;
    /// Table 8.4.2.
    DiscreteFbMultilayer(DiscreteFbMultilayerConfig) = "discrete_fb_multilayer" on DISCRETE;
    /// Table 9.3.1 identifier (drives the plant with its exogenous input).
    DiscreteIdentifier(DiscreteIdentifierConfig) = "discrete_identifier" on DISCRETE;
    /// Table 5.1.1 NN force/position control (circle-constrained arm).
    ForcePositionNn(ForcePositionNnConfig) = "force_position_nn" on &["constrained_arm"];
}

impl ControllerConfig {
    /// Checks the pairing with the plant and every value range; errors name the key.
    pub(crate) fn validate(
        &self,
        v: &Validator<'_>,
        ctx: PlantContext<'_>,
    ) -> Result<(), ConfigError> {
        let allowed = self.plant_kinds();
        let plant_kind = ctx.plant.kind();
        if !allowed.contains(&plant_kind) {
            let reason = if plant_kind == "rled_arm" {
                "is not available for plant.kind = \"rled_arm\" (voltage input: use rled_backstepping)"
                    .to_owned()
            } else if plant_kind == "constrained_arm" {
                "is not available for plant.kind = \"constrained_arm\" (one DOF with a contact force: use force_position_nn)"
                    .to_owned()
            } else if allowed == ARM {
                format!(
                    "is a robot-arm controller (ch. 3-4); plant.kind = {plant_kind:?} takes open_loop, \
                     feedback_linearization, nn_known_g or nn_unknown_g"
                )
            } else {
                format!("is not available for plant.kind = {plant_kind:?} (it needs one of {allowed:?})")
            };
            return Err(v.err("controller.kind", format!("{:?}", self.kind()), &reason));
        }
        let checked = match self {
            ControllerConfig::PdComputedTorque(c) => c.validate(v),
            ControllerConfig::PidComputedTorque(c) => c.validate(v),
            ControllerConfig::PdGravity(c) => c.validate(v),
            ControllerConfig::IndependentJointPd(c) => c.validate(v),
            ControllerConfig::Adaptive(c) => c.validate(v),
            ControllerConfig::RobustSaturation(c) => c.validate(v),
            ControllerConfig::Flnn(c) => c.validate(v),
            ControllerConfig::TwoLayerNn(c) => c.validate(v),
            ControllerConfig::PartitionedNn(c) => c.validate(v),
            ControllerConfig::NoNn(c) => c.validate(v),
            ControllerConfig::OpenLoop(c) => c.validate(v, ctx),
            ControllerConfig::FeedbackLinearization(c) => c.validate(v),
            ControllerConfig::NnKnownG(c) => c.validate(v, ctx),
            ControllerConfig::NnUnknownG(c) => c.validate(v, ctx),
            ControllerConfig::RledBackstepping(c) => c.validate(v),
            ControllerConfig::SingularPerturbationNn(c) => c.validate(v),
            ControllerConfig::DiscretePd(c) => c.validate(v),
            ControllerConfig::DiscreteOneLayerPe(c) => c.validate(v),
            ControllerConfig::DiscreteOneLayer(c) => c.validate(v),
            ControllerConfig::DiscreteThreeLayerPe(c) => c.validate(v, false),
            ControllerConfig::DiscreteThreeLayer(c) => c.validate(v, true),
            ControllerConfig::DiscreteFbPd(c) => c.validate(v),
            ControllerConfig::DiscreteFbOneLayerPe(c) => c.validate(v, false),
            ControllerConfig::DiscreteFbOneLayer(c) => c.validate(v, true),
            ControllerConfig::DiscreteFbMultilayerPe(c) => c.validate(v, false),
            ControllerConfig::DiscreteFbMultilayer(c) => c.validate(v, true),
            ControllerConfig::DiscreteIdentifier(c) => c.validate(v),
            ControllerConfig::ForcePositionNn(c) => c.validate(v),
        };
        checked?;
        if let Some(m) = self.urdf_model() {
            let plant = match ctx.plant {
                PlantConfig::Urdf(u) => Some(u),
                _ => None,
            };
            m.validate(v, plant)?;
            if self.closed_form_model().is_some() {
                return Err(v.err(
                    "controller.urdf_model",
                    "(a table)",
                    "and `controller.model` both give the believed arm: keep one",
                ));
            }
        }
        Ok(())
    }

    /// The believed URDF arm's table of a model-based law (`controller.urdf_model`).
    pub fn urdf_model(&self) -> Option<&UrdfModelConfig> {
        match self {
            ControllerConfig::PdComputedTorque(c) => c.urdf_model.as_ref(),
            ControllerConfig::PidComputedTorque(c) => c.urdf_model.as_ref(),
            ControllerConfig::PdGravity(c) => c.urdf_model.as_ref(),
            ControllerConfig::RobustSaturation(c) => c.urdf_model.as_ref(),
            _ => None,
        }
    }

    pub(crate) fn urdf_model_mut(&mut self) -> Option<&mut UrdfModelConfig> {
        match self {
            ControllerConfig::PdComputedTorque(c) => c.urdf_model.as_mut(),
            ControllerConfig::PidComputedTorque(c) => c.urdf_model.as_mut(),
            ControllerConfig::PdGravity(c) => c.urdf_model.as_mut(),
            ControllerConfig::RobustSaturation(c) => c.urdf_model.as_mut(),
            _ => None,
        }
    }

    /// The closed-form two-link model a model-based law was given (`controller.model`).
    pub fn closed_form_model(&self) -> Option<&ArmParams> {
        match self {
            ControllerConfig::PdComputedTorque(c) => c.model.as_ref(),
            ControllerConfig::PidComputedTorque(c) => c.model.as_ref(),
            ControllerConfig::PdGravity(c) => c.model.as_ref(),
            ControllerConfig::Adaptive(c) => c.model.as_ref(),
            ControllerConfig::RobustSaturation(c) => c.model.as_ref(),
            _ => None,
        }
    }
}

fn model(v: &Validator<'_>, m: &ModelConfig) -> Result<(), ConfigError> {
    match m {
        Some(p) => v.arm("controller.model", p),
        None => Ok(()),
    }
}

impl PdComputedTorqueConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.nonneg("controller.kp", self.kp)?;
        v.nonneg("controller.kv", self.kv)?;
        model(v, &self.model)
    }
}

impl PidComputedTorqueConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.nonneg("controller.kp", self.kp)?;
        v.nonneg("controller.kv", self.kv)?;
        v.nonneg("controller.ki", self.ki)?;
        model(v, &self.model)
    }
}

impl PdGravityConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.nonneg("controller.kp", self.kp)?;
        v.nonneg("controller.kv", self.kv)?;
        model(v, &self.model)
    }
}

impl IndependentJointPdConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.nonneg("controller.kp", self.kp)?;
        v.nonneg("controller.kv", self.kv)
    }
}

impl AdaptiveConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)?;
        v.positive("controller.gamma", self.gamma)?;
        v.finite_arr("controller.phi0", &self.phi0)?;
        model(v, &self.model)
    }
}

impl RobustSaturationConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)?;
        v.nonneg("controller.bound", self.bound)?;
        v.positive("controller.epsilon", self.epsilon)?;
        model(v, &self.model)
    }
}

impl FlnnConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)?;
        v.positive("controller.f", self.f)?;
        if let Some(f_g) = self.f_g {
            v.positive("controller.f_g", f_g)?;
            if self.basis == FlnnBasis::RandomSigmoid {
                return Err(v.err(
                    "controller.f_g",
                    f_g,
                    "is for the physics and exact bases (basis = \"random_sigmoid\" has one F)",
                ));
            }
        }
        v.nonneg("controller.kappa", self.kappa)?;
        if self.tuning == FlnnTuning::Emod && self.kappa <= 0.0 {
            return Err(v.err(
                "controller.kappa",
                self.kappa,
                "must be > 0 with tuning = \"emod\" (Table 4.2.2)",
            ));
        }
        match (self.basis, self.hidden) {
            (FlnnBasis::RandomSigmoid, None) => Err(v.err(
                "controller.hidden",
                "(missing)",
                "basis = \"random_sigmoid\" needs the number of neurons",
            )),
            (FlnnBasis::RandomSigmoid, Some(h)) => v.hidden("controller.hidden", h),
            (FlnnBasis::Physics | FlnnBasis::Exact, Some(h)) => Err(v.err(
                "controller.hidden",
                h,
                "the physics and exact bases have a fixed size; `hidden` is for basis = \"random_sigmoid\"",
            )),
            (FlnnBasis::Physics | FlnnBasis::Exact, None) => Ok(()),
        }
    }
}

impl TwoLayerNnConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)?;
        v.hidden("controller.hidden", self.hidden)?;
        v.positive("controller.f", self.f)?;
        v.positive("controller.g", self.g)?;
        v.nonneg("controller.kappa", self.kappa)?;
        v.nonneg("controller.kz", self.kz)?;
        v.nonneg("controller.zb", self.zb)?;
        v.nonneg("controller.init_scale", self.init_scale)?;
        if self.tuning != TwoLayerTuning::Ideal && self.kappa <= 0.0 {
            return Err(v.err(
                "controller.kappa",
                self.kappa,
                "must be > 0 for the augmented tunings (Tables 4.3.2, 4.3.3)",
            ));
        }
        Ok(())
    }
}

impl PartitionedNnConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)?;
        v.positive("controller.f", self.f)?;
        if let Some(f_g) = self.f_g {
            v.positive("controller.f_g", f_g)?;
        }
        v.nonneg("controller.kappa", self.kappa)?;
        v.nonneg("controller.init_scale", self.init_scale)?;
        if self.tuning == FlnnTuning::Emod && self.kappa <= 0.0 {
            return Err(v.err(
                "controller.kappa",
                self.kappa,
                "must be > 0 with tuning = \"emod\" (Table 4.2.2)",
            ));
        }
        for (key, h) in [
            ("controller.hidden_m", self.hidden_m),
            ("controller.hidden_v", self.hidden_v),
            ("controller.hidden_g", self.hidden_g),
        ] {
            if h > MAX_SUBNET_HIDDEN {
                return Err(v.err(
                    key,
                    h,
                    &format!("must be in 0..={MAX_SUBNET_HIDDEN} (0: the subnet is its bias only)"),
                ));
            }
        }
        Ok(())
    }
}

impl NoNnConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.lambda", self.lambda)
    }
}

impl OpenLoopConfig {
    fn validate(&self, v: &Validator<'_>, ctx: PlantContext<'_>) -> Result<(), ConfigError> {
        if let Some(u) = &self.u {
            v.channels_named(
                "controller.u",
                u,
                ctx.plant.layout().input_names.len(),
                "plant input",
            )?;
        }
        match self.schedule {
            Some(OpenLoopSchedule::BangBang {
                amplitude,
                switch_time,
            }) => {
                v.finite("controller.schedule.amplitude", amplitude)?;
                v.positive("controller.schedule.switch_time", switch_time)?;
            }
            Some(OpenLoopSchedule::Step { amplitude, time }) => {
                v.finite("controller.schedule.amplitude", amplitude)?;
                v.nonneg("controller.schedule.time", time)?;
            }
            Some(OpenLoopSchedule::Sine {
                amplitude,
                period,
                phase,
            }) => {
                v.finite("controller.schedule.amplitude", amplitude)?;
                v.positive("controller.schedule.period", period)?;
                v.finite("controller.schedule.phase", phase)?;
            }
            None => {}
        }
        Ok(())
    }
}

impl FeedbackLinearizationConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.kp", self.kp)?;
        v.positive("controller.kd", self.kd)?;
        if let Some(ki) = self.ki {
            v.nonneg("controller.ki", ki)?;
            if ki >= self.kp * self.kd {
                return Err(v.err(
                    "controller.ki",
                    ki,
                    &format!(
                        "must be < kp*kd = {} (Hurwitz s^3 + kd s^2 + kp s + ki, eq. 2.4.19)",
                        self.kp * self.kd
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl NnKnownGConfig {
    /// The design conditions of Table 6.2.1.
    fn validate(&self, v: &Validator<'_>, ctx: PlantContext<'_>) -> Result<(), ConfigError> {
        v.lambda_chain("controller.lambda", &self.lambda, ctx.chain_length)?;
        v.positive("controller.k_n", self.k_n)?;
        v.positive("controller.kappa", self.kappa)?;
        v.positive("controller.m_f", self.m_f)?;
        v.positive("controller.n_f", self.n_f)?;
        v.brunovsky_hidden("controller.hidden", self.hidden)?;
        v.net_init("controller.f_init", &self.f_init)
    }
}

impl NnUnknownGConfig {
    /// The design conditions of Table 6.3.1: s > 0, 0 < γ < ln 2 / s, μ ≥ 2, g_low > 0.
    fn validate(&self, v: &Validator<'_>, ctx: PlantContext<'_>) -> Result<(), ConfigError> {
        v.lambda_chain("controller.lambda", &self.lambda, ctx.chain_length)?;
        v.positive("controller.k_n", self.k_n)?;
        if self.kv_schedule == KvSchedule::WeightNorm {
            v.nonneg("controller.k_z", self.k_z)?;
            v.nonneg("controller.theta_fm", self.theta_fm)?;
        } else if self.k_z != 0.0 || self.theta_fm != 0.0 {
            let (key, value) = if self.k_z != 0.0 {
                ("controller.k_z", self.k_z)
            } else {
                ("controller.theta_fm", self.theta_fm)
            };
            return Err(v.err(
                key,
                value,
                "is used only with kv_schedule = \"weight_norm\"",
            ));
        }
        v.positive("controller.s", self.s)?;
        v.positive("controller.gamma", self.gamma)?;
        let limit = std::f64::consts::LN_2 / self.s;
        if self.gamma >= limit {
            return Err(v.err(
                "controller.gamma",
                self.gamma,
                &format!(
                    "must be < ln 2 / s = {limit:.6} (s = {}; Table 6.3.1 design condition)",
                    self.s
                ),
            ));
        }
        v.finite("controller.mu", self.mu)?;
        if self.mu < 2.0 {
            return Err(v.err(
                "controller.mu",
                self.mu,
                "must be >= 2 (Table 6.3.1 design condition)",
            ));
        }
        v.positive("controller.g_low", self.g_low)?;
        v.positive("controller.kappa", self.kappa)?;
        v.positive("controller.m_f", self.m_f)?;
        v.positive("controller.n_f", self.n_f)?;
        v.positive("controller.m_g", self.m_g)?;
        v.positive("controller.n_g", self.n_g)?;
        if self.sign == SignKind::Tanh {
            v.positive("controller.sign_width", self.sign_width)?;
        }
        v.brunovsky_hidden("controller.hidden", self.hidden)?;
        v.net_init("controller.f_init", &self.f_init)?;
        v.net_init("controller.g_init", &self.g_init)?;
        if self.g_init.w0 <= 0.0 {
            // ĝ(0) = w0 Σ σ(·) must estimate g(x) > 0: with w0 = 0 the first u_c = (−f̂ + v)/ĝ
            // is infinite.
            return Err(v.err(
                "controller.g_init.w0",
                self.g_init.w0,
                "must be > 0 (the g-net's initial estimate ĝ = w0 Σσ of g(x) > 0 divides u_c)",
            ));
        }
        match self.g_projection {
            GProjectionKind::Floor => {
                v.nonneg("controller.g_projection_margin", self.g_projection_margin)?;
                if self.g_projection_margin > 1.0 {
                    return Err(v.err(
                        "controller.g_projection_margin",
                        self.g_projection_margin,
                        "must be <= 1 (the floor is (1 + margin)·g_low)",
                    ));
                }
            }
            GProjectionKind::None => {
                if self.g_projection_margin != d_g_projection_margin() {
                    return Err(v.err(
                        "controller.g_projection_margin",
                        self.g_projection_margin,
                        "is used only with g_projection = \"floor\"",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The numeric parameters of the arm controllers by scenario key (`kv`, `model.m1`, …): what
/// an FMU master or a parameter sweep may read and set, without going through TOML text.
/// `hidden` is the two-layer NN's (and the random-basis FLNN's) neuron count.
pub const ARM_NUMERIC_KEYS: &[(&str, &[&str])] = &[
    ("pd_computed_torque", &["kp", "kv", "model"]),
    ("pid_computed_torque", &["kp", "kv", "ki", "model"]),
    ("pd_gravity", &["kp", "kv", "model"]),
    ("independent_joint_pd", &["kp", "kv"]),
    ("adaptive", &["kv", "lambda", "gamma", "model"]),
    (
        "robust_saturation",
        &["kv", "lambda", "bound", "epsilon", "model"],
    ),
    ("flnn", &["kv", "lambda", "f", "kappa", "hidden"]),
    (
        "two_layer_nn",
        &[
            "kv",
            "lambda",
            "f",
            "g",
            "kappa",
            "kz",
            "zb",
            "hidden",
            "init_scale",
        ],
    ),
    ("partitioned_nn", &["kv", "lambda", "f", "kappa"]),
    ("no_nn", &["kv", "lambda"]),
];

/// The numeric keys of the Brunovsky-form controller kinds (chapters 2 and 6), which the
/// NnBrunovsky FMU exposes as parameters.
pub const BRUNOVSKY_NUMERIC_KEYS: &[(&str, &[&str])] = &[
    ("feedback_linearization", &["kp", "kd", "ki"]),
    ("nn_known_g", &["k_n", "kappa", "m_f", "n_f", "hidden"]),
    (
        "nn_unknown_g",
        &[
            "k_n", "kappa", "m_f", "n_f", "m_g", "n_g", "s", "gamma", "mu", "g_low", "hidden",
        ],
    ),
];

/// The model keys under `model`.
pub const MODEL_KEYS: &[&str] = &["m1", "m2", "a1", "a2", "g"];

/// A parameter that a controller kind does not have, or that a new kind needs and nobody gave.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamError {
    #[error("controller kind `{kind}` has no parameter `{key}`")]
    Unused { kind: &'static str, key: String },
    #[error("controller kind `{kind}` needs `{key}`")]
    Missing {
        kind: &'static str,
        key: &'static str,
    },
    #[error("`{kind}` is not a robot-arm controller kind")]
    NotArm { kind: String },
}

fn model_field<'a>(m: &'a mut ArmParams, key: &str) -> Option<&'a mut f64> {
    match key {
        "m1" => Some(&mut m.m1),
        "m2" => Some(&mut m.m2),
        "a1" => Some(&mut m.a1),
        "a2" => Some(&mut m.a2),
        "g" => Some(&mut m.g),
        _ => None,
    }
}

impl ControllerConfig {
    /// The numeric keys of an arm controller kind (None: not an arm kind).
    pub fn arm_numeric_keys(kind: &str) -> Option<&'static [&'static str]> {
        ARM_NUMERIC_KEYS
            .iter()
            .find(|(k, _)| *k == kind)
            .map(|(_, keys)| *keys)
    }

    /// Does `kind` have the numeric parameter `key` (`model.m1` counts as `model`)?
    pub fn kind_has(kind: &str, key: &str) -> bool {
        let root = key.split('.').next().unwrap_or(key);
        Self::arm_numeric_keys(kind)
            .or_else(|| {
                BRUNOVSKY_NUMERIC_KEYS
                    .iter()
                    .find(|(k, _)| *k == kind)
                    .map(|(_, keys)| *keys)
            })
            .is_some_and(|keys| keys.contains(&root))
    }

    fn model_mut(&mut self) -> Option<&mut ModelConfig> {
        match self {
            ControllerConfig::PdComputedTorque(c) => Some(&mut c.model),
            ControllerConfig::PidComputedTorque(c) => Some(&mut c.model),
            ControllerConfig::PdGravity(c) => Some(&mut c.model),
            ControllerConfig::Adaptive(c) => Some(&mut c.model),
            ControllerConfig::RobustSaturation(c) => Some(&mut c.model),
            _ => None,
        }
    }

    fn field_mut(&mut self, key: &str) -> Option<&mut f64> {
        use ControllerConfig as C;
        Some(match (self, key) {
            (C::PdComputedTorque(c), "kp") => &mut c.kp,
            (C::PdComputedTorque(c), "kv") => &mut c.kv,
            (C::PidComputedTorque(c), "kp") => &mut c.kp,
            (C::PidComputedTorque(c), "kv") => &mut c.kv,
            (C::PidComputedTorque(c), "ki") => &mut c.ki,
            (C::PdGravity(c), "kp") => &mut c.kp,
            (C::PdGravity(c), "kv") => &mut c.kv,
            (C::IndependentJointPd(c), "kp") => &mut c.kp,
            (C::IndependentJointPd(c), "kv") => &mut c.kv,
            (C::Adaptive(c), "kv") => &mut c.kv,
            (C::Adaptive(c), "lambda") => &mut c.lambda,
            (C::Adaptive(c), "gamma") => &mut c.gamma,
            (C::RobustSaturation(c), "kv") => &mut c.kv,
            (C::RobustSaturation(c), "lambda") => &mut c.lambda,
            (C::RobustSaturation(c), "bound") => &mut c.bound,
            (C::RobustSaturation(c), "epsilon") => &mut c.epsilon,
            (C::Flnn(c), "kv") => &mut c.kv,
            (C::Flnn(c), "lambda") => &mut c.lambda,
            (C::Flnn(c), "f") => &mut c.f,
            (C::Flnn(c), "kappa") => &mut c.kappa,
            (C::TwoLayerNn(c), "kv") => &mut c.kv,
            (C::TwoLayerNn(c), "lambda") => &mut c.lambda,
            (C::TwoLayerNn(c), "f") => &mut c.f,
            (C::TwoLayerNn(c), "g") => &mut c.g,
            (C::TwoLayerNn(c), "kappa") => &mut c.kappa,
            (C::TwoLayerNn(c), "kz") => &mut c.kz,
            (C::TwoLayerNn(c), "zb") => &mut c.zb,
            (C::TwoLayerNn(c), "init_scale") => &mut c.init_scale,
            (C::PartitionedNn(c), "kv") => &mut c.kv,
            (C::PartitionedNn(c), "lambda") => &mut c.lambda,
            (C::PartitionedNn(c), "f") => &mut c.f,
            (C::PartitionedNn(c), "kappa") => &mut c.kappa,
            (C::NoNn(c), "kv") => &mut c.kv,
            (C::NoNn(c), "lambda") => &mut c.lambda,
            (C::FeedbackLinearization(c), "kp") => &mut c.kp,
            (C::FeedbackLinearization(c), "kd") => &mut c.kd,
            (C::FeedbackLinearization(c), "ki") => c.ki.get_or_insert(0.0),
            (C::NnKnownG(c), "k_n") => &mut c.k_n,
            (C::NnKnownG(c), "kappa") => &mut c.kappa,
            (C::NnKnownG(c), "m_f") => &mut c.m_f,
            (C::NnKnownG(c), "n_f") => &mut c.n_f,
            (C::NnUnknownG(c), "k_n") => &mut c.k_n,
            (C::NnUnknownG(c), "kappa") => &mut c.kappa,
            (C::NnUnknownG(c), "m_f") => &mut c.m_f,
            (C::NnUnknownG(c), "n_f") => &mut c.n_f,
            (C::NnUnknownG(c), "m_g") => &mut c.m_g,
            (C::NnUnknownG(c), "n_g") => &mut c.n_g,
            (C::NnUnknownG(c), "s") => &mut c.s,
            (C::NnUnknownG(c), "gamma") => &mut c.gamma,
            (C::NnUnknownG(c), "mu") => &mut c.mu,
            (C::NnUnknownG(c), "g_low") => &mut c.g_low,
            _ => return None,
        })
    }

    /// The value of numeric parameter `key`: a gain, `model.<m1|m2|a1|a2|g>` (the model the
    /// controller believes: its own, else `plant`), or `hidden`. None if the kind has no such key.
    pub fn numeric(&self, key: &str, plant: &ArmParams) -> Option<f64> {
        if key == "hidden" {
            return match self {
                ControllerConfig::TwoLayerNn(c) => Some(c.hidden as f64),
                ControllerConfig::Flnn(c) => c.hidden.map(|h| h as f64),
                ControllerConfig::NnKnownG(c) => Some(c.hidden as f64),
                ControllerConfig::NnUnknownG(c) => Some(c.hidden as f64),
                _ => None,
            };
        }
        if let (ControllerConfig::FeedbackLinearization(c), "ki") = (self, key) {
            // absent = no integral action, i.e. Ki = 0
            return Some(c.ki.unwrap_or(0.0));
        }
        let mut copy = self.clone();
        if let Some(m) = key.strip_prefix("model.") {
            let mut model = copy.model_mut()?.unwrap_or(*plant);
            return model_field(&mut model, m).map(|v| *v);
        }
        copy.field_mut(key).map(|v| *v)
    }

    /// Sets numeric parameter `key` (see [`numeric`](Self::numeric)); setting one `model.*`
    /// value starts the controller's model from `plant`. Range checks are the scenario
    /// validation's ([`super::Scenario::validate`]).
    pub fn set_numeric(
        &mut self,
        key: &str,
        value: f64,
        plant: &ArmParams,
    ) -> Result<(), ParamError> {
        let kind = self.kind();
        let unused = || ParamError::Unused {
            kind,
            key: key.to_owned(),
        };
        if key == "hidden" {
            let h = if value >= 0.0 && value.fract() == 0.0 && value <= usize::MAX as f64 {
                value as usize
            } else {
                // Out of every range: the validation names it.
                0
            };
            return match self {
                ControllerConfig::TwoLayerNn(c) => {
                    c.hidden = h;
                    Ok(())
                }
                ControllerConfig::Flnn(c) => {
                    c.hidden = Some(h);
                    Ok(())
                }
                ControllerConfig::NnKnownG(c) => {
                    c.hidden = h;
                    Ok(())
                }
                ControllerConfig::NnUnknownG(c) => {
                    c.hidden = h;
                    Ok(())
                }
                _ => Err(unused()),
            };
        }
        if let Some(m) = key.strip_prefix("model.") {
            let model = self.model_mut().ok_or_else(unused)?;
            let params = model.get_or_insert(*plant);
            *model_field(params, m).ok_or_else(unused)? = value;
            return Ok(());
        }
        *self.field_mut(key).ok_or_else(unused)? = value;
        Ok(())
    }

    /// A config of arm controller `kind` whose numeric parameters come from `value` (e.g. the
    /// scenario's gains that the new kind also has, and what the user set); the other keys take
    /// their documented defaults. A required parameter that `value` lacks is
    /// [`ParamError::Missing`].
    pub fn arm_from_values(
        kind: &str,
        value: impl Fn(&str) -> Option<f64>,
        model: ModelConfig,
    ) -> Result<Self, ParamError> {
        let (kind, _) = ARM_NUMERIC_KEYS
            .iter()
            .find(|(k, _)| *k == kind)
            .ok_or_else(|| ParamError::NotArm {
                kind: kind.to_owned(),
            })?;
        let need = |key: &'static str| value(key).ok_or(ParamError::Missing { kind, key });
        let or = |key: &str, default: f64| value(key).unwrap_or(default);
        let hidden = |v: f64| {
            if v >= 1.0 && v.fract() == 0.0 {
                v as usize
            } else {
                0
            }
        };
        Ok(match *kind {
            "pd_computed_torque" => ControllerConfig::PdComputedTorque(PdComputedTorqueConfig {
                kp: need("kp")?,
                kv: need("kv")?,
                model,
                urdf_model: None,
            }),
            "pid_computed_torque" => ControllerConfig::PidComputedTorque(PidComputedTorqueConfig {
                kp: need("kp")?,
                kv: need("kv")?,
                ki: need("ki")?,
                model,
                urdf_model: None,
            }),
            "pd_gravity" => ControllerConfig::PdGravity(PdGravityConfig {
                kp: need("kp")?,
                kv: need("kv")?,
                model,
                urdf_model: None,
            }),
            "independent_joint_pd" => {
                ControllerConfig::IndependentJointPd(IndependentJointPdConfig {
                    kp: need("kp")?,
                    kv: need("kv")?,
                })
            }
            "adaptive" => ControllerConfig::Adaptive(AdaptiveConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
                gamma: need("gamma")?,
                regression: RegressionKind::default(),
                phi0: [0.0; 2],
                model,
            }),
            "robust_saturation" => ControllerConfig::RobustSaturation(RobustSaturationConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
                bound: need("bound")?,
                epsilon: need("epsilon")?,
                model,
                urdf_model: None,
            }),
            "flnn" => ControllerConfig::Flnn(FlnnConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
                f: need("f")?,
                f_g: None,
                kappa: or("kappa", 0.0),
                tuning: FlnnTuning::default(),
                basis: if value("hidden").is_some() {
                    FlnnBasis::RandomSigmoid
                } else {
                    FlnnBasis::Physics
                },
                hidden: value("hidden").map(hidden),
                seed: d_seed(),
            }),
            "two_layer_nn" => ControllerConfig::TwoLayerNn(TwoLayerNnConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
                hidden: hidden(need("hidden")?),
                f: need("f")?,
                g: need("g")?,
                kappa: or("kappa", 0.0),
                kz: or("kz", 0.0),
                zb: or("zb", 0.0),
                tuning: TwoLayerTuning::default(),
                ideal_w_law: IdealWLaw::default(),
                init: WeightInit::default(),
                seed: d_seed(),
                init_scale: or("init_scale", d_init_scale()),
            }),
            "partitioned_nn" => ControllerConfig::PartitionedNn(PartitionedNnConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
                f: need("f")?,
                f_g: None,
                kappa: or("kappa", 0.0),
                tuning: FlnnTuning::default(),
                preprocessing: Preprocessing::default(),
                hidden_m: d_subnet_hidden(),
                hidden_v: d_subnet_hidden(),
                hidden_g: d_subnet_hidden(),
                seed: d_seed(),
                init_scale: d_one_f(),
            }),
            _ => ControllerConfig::NoNn(NoNnConfig {
                kv: need("kv")?,
                lambda: need("lambda")?,
            }),
        })
    }
}
