//! §5.2.3 / §5.4: the rigid-link electrically driven (RLED) two-link arm (`plant.kind =
//! "rled_arm"`) and its controllers, Table 5.4.1 NN backstepping and the PD-only baseline of
//! Fig. 5.4.3 (`controller.kind = "rled_backstepping"`). Kept in one module so that the plant
//! and controller lists elsewhere change by one line each.

use super::validate::Validator;
use crate::error::ConfigError;
use crate::two_link_arm::ArmParams;
use serde::{Deserialize, Serialize};

/// Hidden sigmoids of each of the two nets of Table 5.4.1 (the sheet's 10; the weights are
/// statically sized for exactly this many).
pub const RLED_HIDDEN: usize = 10;

/// The RLED arm (§5.2.3): the ch. 3 arm `M q̈ + Vm q̇ + G = K_T i` driven through one armature
/// circuit per joint, `L i̇ + R i + K_B q̇ = u_e` (the sheet's DC-motor R(i, q̇) = R i + K_B q̇,
/// τ_e = 0). State [q, q̇, i], input u_e (V). Motor constants per joint; the defaults are the
/// sheet's proposal **[rec]** (L = 0.01 H, R = 1 Ω, K_B = 0.5 V·s/rad, K_T = 2 N·m/A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RledArmConfig {
    #[serde(default = "d_m1")]
    pub m1: f64,
    #[serde(default = "d_m2")]
    pub m2: f64,
    #[serde(default = "d_one")]
    pub a1: f64,
    #[serde(default = "d_one")]
    pub a2: f64,
    #[serde(default = "d_g")]
    pub g: f64,
    #[serde(default)]
    pub q0: [f64; 2],
    #[serde(default)]
    pub dq0: [f64; 2],
    /// Initial armature currents (A).
    #[serde(default)]
    pub i0: [f64; 2],
    /// Armature inductance L (H) per joint.
    #[serde(default = "d_inductance")]
    pub inductance: [f64; 2],
    /// Armature resistance R (Ω) per joint.
    #[serde(default = "d_resistance")]
    pub resistance: [f64; 2],
    /// Back-EMF constant K_B (V·s/rad) per joint.
    #[serde(default = "d_back_emf")]
    pub back_emf: [f64; 2],
    /// Torque constant K_T (N·m/A) per joint.
    #[serde(default = "d_torque_constant")]
    pub torque_constant: [f64; 2],
}

fn d_m1() -> f64 {
    ArmParams::default().m1
}
fn d_m2() -> f64 {
    ArmParams::default().m2
}
fn d_one() -> f64 {
    1.0
}
fn d_g() -> f64 {
    9.8
}
fn d_inductance() -> [f64; 2] {
    [0.01; 2]
}
fn d_resistance() -> [f64; 2] {
    [1.0; 2]
}
fn d_back_emf() -> [f64; 2] {
    [0.5; 2]
}
fn d_torque_constant() -> [f64; 2] {
    [2.0; 2]
}

impl RledArmConfig {
    pub fn params(&self) -> ArmParams {
        ArmParams {
            m1: self.m1,
            m2: self.m2,
            a1: self.a1,
            a2: self.a2,
            g: self.g,
        }
    }

    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.arm("plant", &self.params())?;
        v.finite_arr("plant.q0", &self.q0)?;
        v.finite_arr("plant.dq0", &self.dq0)?;
        v.finite_arr("plant.i0", &self.i0)?;
        for (key, xs) in [
            ("plant.inductance", &self.inductance),
            ("plant.resistance", &self.resistance),
            ("plant.torque_constant", &self.torque_constant),
        ] {
            for (j, &x) in xs.iter().enumerate() {
                v.positive(&format!("{key}[{}]", j + 1), x)?;
            }
        }
        v.nonneg_arr("plant.back_emf", &self.back_emf)
    }
}

/// The RLED arm's signals: the first two states are the tracked joint angles.
pub const RLED_ARM_LAYOUT: super::PlantLayout = super::PlantLayout {
    state_names: &["q1", "q2", "dq1", "dq2", "i1", "i2"],
    output_names: &["q1", "q2"],
    input_names: &["ue1", "ue2"],
};

/// Whether the two nets of Table 5.4.1 act (`controller.networks`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RledNetworks {
    /// Table 5.4.1: both nets and their robustifying terms v1, v2, tuned by Table 4.3.2.
    #[default]
    Tuned,
    /// Fig. 5.4.3's PD-only baseline: both NN outputs held at 0 and v1 = v2 = 0, so
    /// τ_des = Kv r and u_e = K_η η + K_T r (no tuning).
    Off,
}

/// What the controller knows of the torque constant (Table 5.4.1 and its K_T-unknown remark).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TorqueConstantKnowledge {
    /// Default: K_T known (`controller.torque_constant`, or the plant's): i_d = K_T⁻¹ τ_des and
    /// the cross term of u_e is K_T r.
    #[default]
    Known,
    /// **[rec]** K_T unknown: NN1 outputs i_d directly (i_d = Ŵ1ᵀσ̄1 + Kv r − v1, Kv then in
    /// A per unit of r) and the cross term is K_r r with `controller.k_r` ≥ ‖K_T‖.
    Unknown,
}

/// Table 5.4.1: NN backstepping for the RLED arm (NN1 → desired current, NN2 → voltage), with
/// the Table 4.3.2 tuning for both nets (NN1 on r, NN2 on η); or the PD-only baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RledBacksteppingConfig {
    /// Λ of r = ė + Λ e.
    pub lambda: f64,
    /// Kv of τ_des.
    pub kv: f64,
    /// K_η of u_e.
    pub k_eta: f64,
    /// F = f I (W laws).
    pub f: f64,
    /// G = g I (V laws).
    pub g: f64,
    /// e-modification κ (> 0).
    pub kappa: f64,
    /// Kz of the robustifying terms.
    #[serde(default)]
    pub kz: f64,
    /// Z_B, the bound on the ideal weights.
    #[serde(default)]
    pub zb: f64,
    /// `"tuned"` (default, Table 5.4.1) or `"off"` (the PD-only baseline).
    #[serde(default)]
    pub networks: RledNetworks,
    /// `"known"` (default) or `"unknown"` K_T.
    #[serde(default)]
    pub torque_knowledge: TorqueConstantKnowledge,
    /// The K_T the controller believes (known reading; default: the plant's).
    #[serde(default)]
    pub torque_constant: Option<[f64; 2]>,
    /// K_r of the K_T-unknown reading (default 4, twice the sheet's K_T).
    #[serde(default = "d_k_r")]
    pub k_r: f64,
    /// Amplifier limit |u_e| ≤ `voltage_limit` (V) per joint; absent: unlimited (the table as
    /// printed, u_e(0) ≈ 1 kV).
    #[serde(default)]
    pub voltage_limit: Option<f64>,
}

fn d_k_r() -> f64 {
    4.0
}

impl RledBacksteppingConfig {
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.lambda", self.lambda)?;
        v.positive("controller.kv", self.kv)?;
        v.positive("controller.k_eta", self.k_eta)?;
        v.positive("controller.f", self.f)?;
        v.positive("controller.g", self.g)?;
        v.positive("controller.kappa", self.kappa)?;
        v.nonneg("controller.kz", self.kz)?;
        v.nonneg("controller.zb", self.zb)?;
        v.positive("controller.k_r", self.k_r)?;
        if let Some(kt) = &self.torque_constant {
            for (j, &x) in kt.iter().enumerate() {
                v.positive(&format!("controller.torque_constant[{}]", j + 1), x)?;
            }
        }
        if let Some(limit) = self.voltage_limit {
            v.positive("controller.voltage_limit", limit)?;
        }
        Ok(())
    }
}
