//! §5.1 / Ex 5.1.1: the circle-constrained two-link arm (`plant.kind = "constrained_arm"`) and
//! the NN hybrid force/position controller of Table 5.1.1 (`controller.kind =
//! "force_position_nn"`). Kept in one module so that the plant and controller lists elsewhere
//! change by one line each.

use super::validate::Validator;
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// The book's elbow angle on the circle of Ex 5.1.1 **[rec]**: the radius that matches
/// q(0) = (−70°, 80°), so q2 ≡ 80° (r_c² = a1² + a2² + 2a1a2 cos 80° = 1.917837 for the
/// sheet's links).
pub const EX5_1_1_ELBOW_DEG: f64 = 80.0;

/// What the plant's force output reports (the two readings of the book's "λd = 10 nt").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceOutput {
    /// Default: the Lagrange multiplier λ of `Jᵀλ` itself (the book's J = ∂φ/∂q is
    /// unnormalised, so λ_d = 10 is a multiplier; the normal force is then 2 r_c λ = 27.7 N).
    #[default]
    Multiplier,
    /// The signed normal contact force 2 r_c λ in N (`(∂φ/∂y)ᵀλ = 2yλ`, radial): with it a
    /// reference force of 10 is the "10 N" reading, λ_d = 10/(2 r_c) = 3.6105.
    NormalForce,
}

/// The circle-constrained two-link arm of Ex 5.1.1 in the book's parameters:
/// `M = [[α+β+2η c2, β+η c2], [β+η c2, β]]`, Vm and `G = [α e1 c1 + η e1 c12, η e1 c12]` as in
/// ch. 3 with e1 = g/a1, no friction. The tip stays on the circle y1² + y2² = r_c², which fixes
/// q2 = acos((r_c² − a1² − a2²)/(2a1a2)) ∈ (0, π); q1 is the one free coordinate, and the
/// contact force multiplier λ (`M q̈ + Vm q̇ + G = τ + Jᵀλ`, J = [0, −2a1a2 sin q2]) is algebraic
/// in the applied torque.
///
/// State as the transports see it: [q1, force, q̇1] (the outputs q1 and the force first,
/// [`CONSTRAINED_ARM_LAYOUT`]); input τ = [τ1, τ2] (N·m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstrainedArmConfig {
    /// α = (m1 + m2) a1² (default 0.8).
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// β = m2 a2² (default 0.32).
    #[serde(default = "d_beta")]
    pub beta: f64,
    /// η = m2 a1 a2 (default 0.4).
    #[serde(default = "d_eta")]
    pub eta: f64,
    /// Link 1 length (m, default 1).
    #[serde(default = "d_a1")]
    pub a1: f64,
    /// Link 2 length (m, default 0.8).
    #[serde(default = "d_a2")]
    pub a2: f64,
    /// Gravity (m/s², default 9.8).
    #[serde(default = "d_g")]
    pub g: f64,
    /// Circle radius r_c (m); default: the circle on which q2 = 80° (Ex 5.1.1 **[rec]**).
    #[serde(default)]
    pub radius: Option<f64>,
    /// q1(0) (rad, default 0).
    #[serde(default)]
    pub q0: f64,
    /// q̇1(0) (rad/s, default 0).
    #[serde(default)]
    pub dq0: f64,
    /// `"multiplier"` (default) or `"normal_force"` (N).
    #[serde(default)]
    pub force_output: ForceOutput,
}

fn d_alpha() -> f64 {
    0.8
}
fn d_beta() -> f64 {
    0.32
}
fn d_eta() -> f64 {
    0.4
}
fn d_a1() -> f64 {
    1.0
}
fn d_a2() -> f64 {
    0.8
}
fn d_g() -> f64 {
    9.8
}

impl ConstrainedArmConfig {
    /// r_c (m): `radius`, or the circle through q2 = 80°.
    pub fn circle_radius(&self) -> f64 {
        self.radius.unwrap_or_else(|| {
            let c2 = EX5_1_1_ELBOW_DEG.to_radians().cos();
            (self.a1 * self.a1 + self.a2 * self.a2 + 2.0 * self.a1 * self.a2 * c2).sqrt()
        })
    }

    /// cos q2 of the elbow the circle fixes.
    fn elbow_cosine(&self) -> f64 {
        let rc = self.circle_radius();
        (rc * rc - self.a1 * self.a1 - self.a2 * self.a2) / (2.0 * self.a1 * self.a2)
    }

    /// q2 ∈ (0, π) (the unique constant solution of a1² + a2² + 2a1a2 cos q2 = r_c² with the
    /// elbow on the side of the book's q2(0) = 80°).
    pub fn elbow_angle(&self) -> f64 {
        self.elbow_cosine().clamp(-1.0, 1.0).acos()
    }

    /// j2 of J = [0, j2] = ∂φ/∂q, φ(q) = a1² + a2² + 2a1a2 cos q2 − r_c²: j2 = −2a1a2 sin q2.
    pub fn constraint_jacobian(&self) -> f64 {
        -2.0 * self.a1 * self.a2 * self.elbow_angle().sin()
    }

    /// Force output per unit λ: 1 (multiplier) or 2 r_c (normal force in N).
    pub fn force_scale(&self) -> f64 {
        match self.force_output {
            ForceOutput::Multiplier => 1.0,
            ForceOutput::NormalForce => 2.0 * self.circle_radius(),
        }
    }

    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("plant.alpha", self.alpha)?;
        v.positive("plant.beta", self.beta)?;
        v.positive("plant.eta", self.eta)?;
        if self.alpha * self.beta <= self.eta * self.eta {
            // det M = αβ − η² c2², positive at every q2 only if αβ > η².
            return Err(v.err(
                "plant.eta",
                self.eta,
                "must satisfy eta^2 < alpha*beta (M positive definite)",
            ));
        }
        v.in_range("plant.a1", self.a1, super::LENGTH_RANGE, "m")?;
        v.in_range("plant.a2", self.a2, super::LENGTH_RANGE, "m")?;
        v.in_range("plant.g", self.g, super::GRAVITY_RANGE, "m/s^2")?;
        if let Some(rc) = self.radius {
            v.positive("plant.radius", rc)?;
        }
        // The circle must cut the elbow's reach strictly inside: sin q2 = 0 would make J = 0
        // and the contact force undetermined.
        let c2 = self.elbow_cosine();
        if c2.is_nan() || c2.abs() >= 1.0 - 1e-9 {
            return Err(v.err(
                "plant.radius",
                self.circle_radius(),
                &format!(
                    "must lie strictly between |a1 - a2| = {} and a1 + a2 = {} (sin q2 != 0)",
                    (self.a1 - self.a2).abs(),
                    self.a1 + self.a2
                ),
            ));
        }
        v.finite("plant.q0", self.q0)?;
        v.finite("plant.dq0", self.dq0)
    }
}

/// The constrained arm's signals: q1 and the contact force (λ, or the normal force in N with
/// `force_output = "normal_force"`) are the tracked outputs, followed by q̇1.
pub const CONSTRAINED_ARM_LAYOUT: super::PlantLayout = super::PlantLayout {
    state_names: &["q1", "lambda", "dq1"],
    output_names: &["q1", "lambda"],
    input_names: &["tau1", "tau2"],
};

/// Table 5.1.1 with the Table 4.3.2 tuning on L·r, and the measurement filter of the force
/// loop (the sheet's hazard, option (b)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcePositionNnConfig {
    /// Λ of r = ė + Λ e.
    pub lambda: f64,
    /// Kv (Kv·I₂, acting on L r).
    pub kv: f64,
    /// K_f of the force feedback Jᵀ[λ_d + K_f λ̃].
    pub k_f: f64,
    /// F = f I (W law).
    pub f: f64,
    /// G = g I (V law).
    pub g: f64,
    /// e-modification κ (> 0).
    pub kappa: f64,
    /// Kz of v = −Kz(‖Ẑ‖_F + Z_B) L r.
    #[serde(default)]
    pub kz: f64,
    /// Z_B.
    #[serde(default)]
    pub zb: f64,
    /// a of the force measurement filter λ̂_k = λ̂_{k−1} + a(λ_k − λ̂_{k−1}), 0 < a ≤ 1
    /// (default 0.05); 1 is the raw measurement (the naive loop, unstable for K_f > 1). The
    /// sampled loop is stable iff a < 2/(1 + K_f).
    #[serde(default = "d_force_filter_gain")]
    pub force_filter_gain: f64,
}

fn d_force_filter_gain() -> f64 {
    0.05
}

impl ForcePositionNnConfig {
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.lambda", self.lambda)?;
        v.positive("controller.kv", self.kv)?;
        v.nonneg("controller.k_f", self.k_f)?;
        v.positive("controller.f", self.f)?;
        v.positive("controller.g", self.g)?;
        v.positive("controller.kappa", self.kappa)?;
        v.nonneg("controller.kz", self.kz)?;
        v.nonneg("controller.zb", self.zb)?;
        v.positive("controller.force_filter_gain", self.force_filter_gain)?;
        if self.force_filter_gain > 1.0 {
            return Err(v.err(
                "controller.force_filter_gain",
                self.force_filter_gain,
                "must be in (0, 1] (1: the raw measurement)",
            ));
        }
        Ok(())
    }

    /// Whether the sampled force loop is stable: its pole 1 − a(1 + K_f) inside the unit
    /// circle, i.e. a < 2/(1 + K_f) (the sheet's hazard, derived in the controller's docs).
    pub fn force_loop_stable(&self) -> bool {
        (1.0 - self.force_filter_gain * (1.0 + self.k_f)).abs() < 1.0
    }
}
