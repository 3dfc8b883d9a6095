//! The `[plant]` table: one config type per plant kind, and each plant's signal layout.

use super::validate::Validator;
use crate::error::ConfigError;
use crate::two_link_arm::ArmParams;
use serde::{Deserialize, Serialize};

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
    /// The rigid-link electrically driven two-link arm of §5.2.3 (input: motor voltages).
    RledArm(super::rled::RledArmConfig),
    /// The one-link flexible arm of §5.2.1 (two clamped–free modes).
    FlexibleLink(FlexibleLinkConfig),
    /// The DC motor driving a load through a compliant shaft, §5.2.2 (Fig. 5.2.5).
    DcMotor(DcMotorConfig),
    /// The discrete-time Brunovsky plant of §7.1.3 (chapters 7–9): one step per period.
    DiscreteBrunovsky(super::discrete::DiscreteBrunovskyConfig),
    /// The circle-constrained two-link arm of Ex 5.1.1 (one DOF q1, contact force λ).
    ConstrainedArm(super::force_position::ConstrainedArmConfig),
    /// A serial arm read from a URDF file (two joints for now).
    Urdf(super::urdf_plant::UrdfPlantConfig),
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

/// Where a CSTR run starts (`plant.start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CstrStart {
    /// Default: from `plant.x0`.
    #[default]
    X0,
    /// From the reactor's steady state with the nominal coolant (u = 0) and the nominal inlet
    /// temperature (d = 0): the lowest-temperature equilibrium (the one a cold start x = 0
    /// settles at), solved when the plant is built (`plant-service`, `Cstr::steady_state`).
    /// `plant.x0` is then not used. Needs `x2c > −γ` (coolant above 0 K).
    SteadyState,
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
    /// Start from `x0` (default) or from the steady state.
    #[serde(default)]
    pub start: CstrStart,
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

/// The flexible link of §5.2.1 **[rec]**: a horizontal uniform Euler–Bernoulli beam (ℓ = 1 m,
/// ρ = 1 kg/m, hub J_h = 0.1 kg·m², no tip mass, no gravity) with two clamped–free assumed
/// modes normalised to φ_i(ℓ) = 1, so `M q̈ + D q̇ + K q = B τ` with the sheet's constant M,
/// K = EI·diag(0, 3.0906, 121.3797), B = [1, 0, 0]ᵀ and D = 2ζ√(K_ff M_ff) on the modes.
/// Only the stiffness EI and the modal damping ζ are parameters; the beam's M is fixed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlexibleLinkConfig {
    /// Flexural rigidity EI in N·m² (default 4.786 ⇔ the book's ε = 0.26 with ε² = 1/k_min,
    /// k_min = 3.0906·EI; ε = 0.1 ⇔ EI = 32.36).
    #[serde(default = "d_flex_ei")]
    pub ei: f64,
    /// Modal damping ratio ζ of both modes (default 0: the undamped beam of the sheet).
    #[serde(default)]
    pub zeta: f64,
    /// Initial [q_r, q_f1, q_f2] (default 0).
    #[serde(default)]
    pub q0: [f64; 3],
    /// Initial [q̇_r, q̇_f1, q̇_f2] (default 0).
    #[serde(default)]
    pub dq0: [f64; 3],
}

fn d_flex_ei() -> f64 {
    4.786
}

/// The DC motor with shaft compliance of §5.2.2 (Fig. 5.2.5), the sheet's parameters **[rec]**:
/// `L di/dt + R i + K_b θ̇_m = u`, `J_m θ̈_m + B_m θ̇_m + k (θ_m − θ_L) = K_T i`,
/// `J_L θ̈_L + B_L θ̇_L − k (θ_m − θ_L) = 0`. Starts at rest with no current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DcMotorConfig {
    /// Armature inductance L in H (default 0.01).
    #[serde(default = "d_motor_inductance")]
    pub inductance: f64,
    /// Armature resistance R in Ω (default 1).
    #[serde(default = "d_one")]
    pub resistance: f64,
    /// Back-EMF constant K_b in V·s/rad (default 0.5).
    #[serde(default = "d_half")]
    pub k_b: f64,
    /// Torque constant K_T in N·m/A (default 0.5).
    #[serde(default = "d_half")]
    pub k_t: f64,
    /// Motor inertia J_m in kg·m² (default 0.01).
    #[serde(default = "d_motor_inertia")]
    pub j_m: f64,
    /// Load inertia J_L in kg·m² (default 0.05).
    #[serde(default = "d_load_inertia")]
    pub j_l: f64,
    /// Motor viscous friction B_m in N·m·s/rad (default 0.001).
    #[serde(default = "d_motor_friction")]
    pub b_m: f64,
    /// Load viscous friction B_L in N·m·s/rad (default 0.001).
    #[serde(default = "d_motor_friction")]
    pub b_l: f64,
    /// Shaft stiffness k in N·m/rad (the sheet: 1000 rigid-like, 1 very flexible).
    pub k: f64,
}

fn d_motor_inductance() -> f64 {
    0.01
}
fn d_one() -> f64 {
    1.0
}
fn d_half() -> f64 {
    0.5
}
fn d_motor_inertia() -> f64 {
    0.01
}
fn d_load_inertia() -> f64 {
    0.05
}
fn d_motor_friction() -> f64 {
    0.001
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

/// The flexible link's signals. The tip angle y = q_r + q_f1 + q_f2 is not a state; so that
/// the recorder's rule "the first `output_names.len()` states are the outputs" holds, the state
/// vector as transports see it starts with it (as the CSTR's starts with T_K), followed by the
/// integrated state [q_r, q_f1, q_f2, q̇_r, q̇_f1, q̇_f2]. The outputs are the tip, the rigid
/// coordinate and the two modes: the panels of Figs. 5.2.1–5.2.3 (tip motion and modes).
pub const FLEXIBLE_LINK_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["y_tip", "q_r", "q_f1", "q_f2", "dq_r", "dq_f1", "dq_f2"],
    output_names: &["y_tip", "q_r", "q_f1", "q_f2"],
    input_names: &["tau"],
};

/// The DC motor's signals. The integrated state is [i, θ_m, θ̇_m, θ_L, θ̇_L]; the transports
/// see it reordered with the outputs first: the load and motor speeds (Figs. 5.2.6, 5.2.7),
/// then the load angle, the current and the motor angle.
pub const DC_MOTOR_LAYOUT: PlantLayout = PlantLayout {
    state_names: &["omega_l", "omega_m", "theta_l", "i", "theta_m"],
    output_names: &["omega_l", "omega_m"],
    input_names: &["u"],
};

/// The signal names of an n-joint URDF arm (1 ≤ n ≤ [`crate::sample::MAX_JOINTS`]; n is clamped to that range).
pub fn urdf_layout(n: usize) -> PlantLayout {
    URDF_LAYOUTS[n.clamp(1, crate::sample::MAX_JOINTS) - 1]
}

/// The signal names of a URDF arm of n = index + 1 joints: x = [q1..qn, dq1..dqn], y = q, u = τ.
const URDF_LAYOUTS: [PlantLayout; crate::sample::MAX_JOINTS] = [
    PlantLayout {
        state_names: &["q1", "dq1"],
        output_names: &["q1"],
        input_names: &["tau1"],
    },
    PlantLayout {
        state_names: &["q1", "q2", "dq1", "dq2"],
        output_names: &["q1", "q2"],
        input_names: &["tau1", "tau2"],
    },
    PlantLayout {
        state_names: &["q1", "q2", "q3", "dq1", "dq2", "dq3"],
        output_names: &["q1", "q2", "q3"],
        input_names: &["tau1", "tau2", "tau3"],
    },
    PlantLayout {
        state_names: &["q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4"],
        output_names: &["q1", "q2", "q3", "q4"],
        input_names: &["tau1", "tau2", "tau3", "tau4"],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "dq1", "dq2", "dq3", "dq4", "dq5",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5"],
        input_names: &["tau1", "tau2", "tau3", "tau4", "tau5"],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "dq1", "dq2", "dq3", "dq4", "dq5", "dq6",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5", "q6"],
        input_names: &["tau1", "tau2", "tau3", "tau4", "tau5", "tau6"],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "dq1", "dq2", "dq3", "dq4", "dq5", "dq6",
            "dq7",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5", "q6", "q7"],
        input_names: &["tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7"],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "dq1", "dq2", "dq3", "dq4", "dq5",
            "dq6", "dq7", "dq8",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8"],
        input_names: &[
            "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8",
        ],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "dq1", "dq2", "dq3", "dq4",
            "dq5", "dq6", "dq7", "dq8", "dq9",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9"],
        input_names: &[
            "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8", "tau9",
        ],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "dq1", "dq2", "dq3",
            "dq4", "dq5", "dq6", "dq7", "dq8", "dq9", "dq10",
        ],
        output_names: &["q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10"],
        input_names: &[
            "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8", "tau9", "tau10",
        ],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "q11", "dq1", "dq2",
            "dq3", "dq4", "dq5", "dq6", "dq7", "dq8", "dq9", "dq10", "dq11",
        ],
        output_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "q11",
        ],
        input_names: &[
            "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8", "tau9", "tau10",
            "tau11",
        ],
    },
    PlantLayout {
        state_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "q11", "q12", "dq1",
            "dq2", "dq3", "dq4", "dq5", "dq6", "dq7", "dq8", "dq9", "dq10", "dq11", "dq12",
        ],
        output_names: &[
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "q11", "q12",
        ],
        input_names: &[
            "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8", "tau9", "tau10",
            "tau11", "tau12",
        ],
    },
];

impl PlantConfig {
    pub fn kind(&self) -> &'static str {
        match self {
            PlantConfig::TwoLinkArm(_) => "two_link_arm",
            PlantConfig::VanDerPol(_) => "van_der_pol",
            PlantConfig::ThreeState(_) => "three_state",
            PlantConfig::Cstr(_) => "cstr",
            PlantConfig::RledArm(_) => "rled_arm",
            PlantConfig::FlexibleLink(_) => "flexible_link",
            PlantConfig::DcMotor(_) => "dc_motor",
            PlantConfig::DiscreteBrunovsky(_) => "discrete_brunovsky",
            PlantConfig::ConstrainedArm(_) => "constrained_arm",
            PlantConfig::Urdf(_) => "urdf",
        }
    }

    /// The plant's signal names (the one place they are defined).
    pub fn layout(&self) -> PlantLayout {
        match self {
            PlantConfig::TwoLinkArm(_) => TWO_LINK_ARM_LAYOUT,
            PlantConfig::VanDerPol(_) => VAN_DER_POL_LAYOUT,
            PlantConfig::ThreeState(_) => THREE_STATE_LAYOUT,
            PlantConfig::Cstr(_) => CSTR_LAYOUT,
            PlantConfig::RledArm(_) => super::rled::RLED_ARM_LAYOUT,
            PlantConfig::FlexibleLink(_) => FLEXIBLE_LINK_LAYOUT,
            PlantConfig::DcMotor(_) => DC_MOTOR_LAYOUT,
            PlantConfig::DiscreteBrunovsky(_) => super::discrete::DISCRETE_BRUNOVSKY_LAYOUT,
            PlantConfig::ConstrainedArm(_) => super::force_position::CONSTRAINED_ARM_LAYOUT,
            PlantConfig::Urdf(u) => urdf_layout(u.joints()),
        }
    }
}

impl PlantConfig {
    /// Every `kind` string.
    pub const KINDS: &'static [&'static str] = &[
        "two_link_arm",
        "van_der_pol",
        "three_state",
        "cstr",
        "rled_arm",
        "flexible_link",
        "dc_motor",
        "discrete_brunovsky",
        "constrained_arm",
        "urdf",
    ];

    /// Reads the `[plant]` table of kind `kind` from `text`.
    pub(crate) fn parse(kind: &str, text: &str) -> Result<Self, toml::de::Error> {
        use super::parse::{section, Tagged};
        Ok(match kind {
            "two_link_arm" => PlantConfig::TwoLinkArm(section::<Tagged<_>>(text, "plant")?.0),
            "van_der_pol" => PlantConfig::VanDerPol(section::<Tagged<_>>(text, "plant")?.0),
            "three_state" => PlantConfig::ThreeState(section::<Tagged<_>>(text, "plant")?.0),
            "cstr" => PlantConfig::Cstr(section::<Tagged<_>>(text, "plant")?.0),
            "rled_arm" => PlantConfig::RledArm(section::<Tagged<_>>(text, "plant")?.0),
            "flexible_link" => PlantConfig::FlexibleLink(section::<Tagged<_>>(text, "plant")?.0),
            "dc_motor" => PlantConfig::DcMotor(section::<Tagged<_>>(text, "plant")?.0),
            "discrete_brunovsky" => {
                PlantConfig::DiscreteBrunovsky(section::<Tagged<_>>(text, "plant")?.0)
            }
            "constrained_arm" => {
                PlantConfig::ConstrainedArm(section::<Tagged<_>>(text, "plant")?.0)
            }
            "urdf" => PlantConfig::Urdf(section::<Tagged<_>>(text, "plant")?.0),
            other => unreachable!("kind {other:?} was checked against KINDS"),
        })
    }

    /// Checks every value range; errors name the key.
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        match self {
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
                Ok(())
            }
            PlantConfig::VanDerPol(p) => v.finite_arr("plant.x0", &p.x0),
            PlantConfig::ThreeState(p) => v.finite_arr("plant.x0", &p.x0),
            PlantConfig::RledArm(p) => p.validate(v),
            PlantConfig::ConstrainedArm(p) => p.validate(v),
            PlantConfig::Urdf(p) => p.validate(v),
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
                if p.start == CstrStart::SteadyState && p.x2c <= -p.gamma {
                    // (1+β)x2 = B x1 + β x2c has a solution above x2 = −γ only if the coolant
                    // is above 0 K; the solver brackets the lowest one from there.
                    return Err(v.err(
                        "plant.x2c",
                        p.x2c,
                        "must be > -gamma (coolant above 0 K) for start = \"steady_state\"",
                    ));
                }
                Ok(())
            }
            PlantConfig::FlexibleLink(p) => {
                v.positive("plant.ei", p.ei)?;
                v.nonneg("plant.zeta", p.zeta)?;
                v.finite_arr("plant.q0", &p.q0)?;
                v.finite_arr("plant.dq0", &p.dq0)
            }
            PlantConfig::DcMotor(p) => {
                v.positive("plant.inductance", p.inductance)?;
                v.positive("plant.resistance", p.resistance)?;
                v.positive("plant.k_b", p.k_b)?;
                v.positive("plant.k_t", p.k_t)?;
                v.positive("plant.j_m", p.j_m)?;
                v.positive("plant.j_l", p.j_l)?;
                v.nonneg("plant.b_m", p.b_m)?;
                v.nonneg("plant.b_l", p.b_l)?;
                v.positive("plant.k", p.k)
            }
            PlantConfig::DiscreteBrunovsky(p) => p.validate(v),
        }
    }
}
