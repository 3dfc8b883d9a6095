//! Scenario configuration (TOML).
//!
//! A scenario file has five parts: an optional `name`/`description`, `[run]`, `[plant]`,
//! `[reference]` and `[controller]`. Unknown keys are rejected, and so is every value outside
//! its range; errors name the file, the dotted key and the value, and TOML errors the line of
//! the offending key ([`parse`]).
//!
//! One module per concern: [`run`], [`plant`] (one config type per plant kind),
//! [`reference`], [`controller`] (one config type per book table, each validated by its own
//! `validate`), the range checks in `validate` and the span-keeping reader in `parse`.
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
//! | `controller.tuning` (partitioned NN) | `"backprop"` (Table 4.2.1) |
//! | `controller.preprocessing` (partitioned NN) | `"trig"` (§4.4.2) |
//! | `controller.hidden_m`, `hidden_v`, `hidden_g` (partitioned NN) | 6, 6, 6 |
//! | `controller.seed` / `init_scale` (partitioned NN) | 1 / 1.0 |
//! | `controller.g_projection` / `g_projection_margin` (Table 6.3.1) | `"floor"` / 0.05 |
//! | `plant.start` (CSTR) | `"x0"` (start from `plant.x0`) |
//! | `plant.i0`, `inductance`, `resistance`, `back_emf`, `torque_constant` (RLED arm) | `[0, 0]`, 0.01 H, 1 Ω, 0.5 V·s/rad, 2 N·m/A per joint |
//! | `controller.networks` / `torque_knowledge` / `k_r` (Table 5.4.1) | `"tuned"` / `"known"` / 4 |
//! | `controller.torque_constant` / `voltage_limit` / `kz`, `zb` (Table 5.4.1) | the plant's / none (unlimited) / 0, 0 |
//! | `controller.correction` / `fast_poles` / `kz`, `zb` (Table 5.3.1) | `"boundary_layer"` / `[[-4, 6.928], [-9, 15.588]]` / 0, 0 |
//! | `reference.start_time` (quintic) | 0 |
//! | `plant.alpha`, `beta`, `eta`, `a1`, `a2`, `g` (constrained arm) | 0.8, 0.32, 0.4, 1, 0.8, 9.8 (Ex 5.1.1) |
//! | `plant.radius` / `q0`, `dq0` / `force_output` (constrained arm) | the circle with q2 = 80° / 0, 0 / `"multiplier"` |
//! | `reference.angle_unit` (`sweep_and_force`) | `"radian"` |
//! | `controller.kz`, `zb` / `force_filter_gain` (Table 5.1.1) | 0, 0 / 0.05 |

mod controller;
mod discrete;
mod discrete_fb;
mod force_position;
mod parse;
mod plant;
mod reference;
mod rled;
mod run;
mod singular_perturbation;
mod urdf_model;
mod urdf_plant;
mod validate;

pub use controller::*;
pub use discrete::*;
pub use discrete_fb::*;
pub use force_position::*;
pub use plant::*;
pub use reference::*;
pub use rled::*;
pub use run::*;
pub use singular_perturbation::*;
pub use urdf_model::*;
pub use urdf_plant::*;
pub use validate::{GRAVITY_RANGE, LENGTH_RANGE, MASS_RANGE, MAX_MAGNITUDE, PERIOD_RANGE};

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;
use validate::Validator;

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

/// The top level of a file; the sections are read on their own (see [`parse`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    run: RunConfig,
    #[serde(rename = "plant")]
    _plant: serde::de::IgnoredAny,
    reference: ReferenceConfig,
    #[serde(rename = "controller")]
    _controller: serde::de::IgnoredAny,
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
        let parse_error = |e: toml::de::Error| ConfigError::Parse {
            file: file.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        };
        let top: ScenarioFile = toml::from_str(text).map_err(parse_error)?;
        let plant_kind =
            parse::section_kind(text, "plant", PlantConfig::KINDS).map_err(parse_error)?;
        let mut plant = PlantConfig::parse(plant_kind, text).map_err(parse_error)?;
        if let PlantConfig::Urdf(u) = &mut plant {
            u.load(file, &Validator { file })?;
        }
        let controller_kind = parse::section_kind(text, "controller", ControllerConfig::KINDS)
            .map_err(parse_error)?;
        let mut controller = ControllerConfig::parse(controller_kind, text).map_err(parse_error)?;
        if let Some(m) = controller.urdf_model_mut() {
            m.load(file, &Validator { file })?;
        }
        let scenario = Scenario {
            name: top.name.unwrap_or_else(|| default_name.to_owned()),
            description: top.description,
            run: top.run,
            plant,
            reference: top.reference,
            controller,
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
        v.in_range("run.period", self.run.period, validate::PERIOD_RANGE, "s")?;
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
        self.plant.validate(&v)?;
        self.reference
            .validate(&v, self.plant.layout().output_names.len())?;
        if let PlantConfig::Cstr(_) = &self.plant {
            // The CSTR's output is the reactor temperature in kelvin.
            let lowest = self.reference.lowest(0);
            if lowest <= 0.0 {
                return Err(v.err(
                    self.reference.level_key(),
                    lowest,
                    "the CSTR reference is a temperature in K and must stay > 0 K \
                     (offset - |amplitude| for a sinusoid)",
                ));
            }
        }
        self.controller.validate(
            &v,
            PlantContext {
                plant: &self.plant,
                chain_length: self.chain_length(),
            },
        )?;
        // §7.4 teacher plant: the one-layer controllers' basis must be the teacher's.
        if let PlantConfig::DiscreteBrunovsky(p) = &self.plant {
            let basis = match &self.controller {
                ControllerConfig::DiscreteOneLayerPe(c) => {
                    Some((c.hidden, c.v0_half_width, c.seed))
                }
                ControllerConfig::DiscreteOneLayer(c) => Some((c.hidden, c.v0_half_width, c.seed)),
                ControllerConfig::DiscreteFbOneLayerPe(c)
                | ControllerConfig::DiscreteFbOneLayer(c) => {
                    p.validate_teacher_g_low(&v, c.switching.g_low)?;
                    Some((c.hidden, c.v0_half_width, c.seed))
                }
                ControllerConfig::DiscreteFbMultilayerPe(c)
                | ControllerConfig::DiscreteFbMultilayer(c) => {
                    p.validate_teacher_g_low(&v, c.switching.g_low)?;
                    None
                }
                _ => None,
            };
            if let Some(basis) = basis {
                p.validate_teacher_basis(&v, basis)?;
            }
        }
        Ok(())
    }

    /// Length n of the Brunovsky chain the ch. 6 NN controllers work on: 2 for the Van der Pol
    /// plants, 1 for the CSTR (relative degree 1 in x2).
    pub fn chain_length(&self) -> usize {
        match &self.plant {
            PlantConfig::Cstr(_) => 1,
            _ => 2,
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
        fnv1a(self.design_toml().as_bytes())
    }

    /// The TOML text [`Scenario::fingerprint`] hashes (period, sub-steps, plant, reference,
    /// controller): a saved controller state carries it, so that a refusal can name the keys
    /// that differ.
    pub fn design_toml(&self) -> String {
        #[derive(Serialize)]
        struct Numbers<'a> {
            period: f64,
            substeps: u32,
            plant: &'a PlantConfig,
            reference: &'a ReferenceConfig,
            controller: &'a ControllerConfig,
        }
        // A URDF counts by the arm it describes, not by where the file is: the same scenario
        // started from another folder, another host's checkout or an FMU's resources/ is the
        // same run.
        let arm =
            |chain: &Option<Box<crate::rigid_body::Chain>>, file: &std::path::Path| match chain {
                Some(c) => std::path::PathBuf::from(format!(
                    "arm {:016x}",
                    fnv1a(format!("{c:?}").as_bytes())
                )),
                None => file.to_path_buf(),
            };
        let mut plant = std::borrow::Cow::Borrowed(&self.plant);
        if let PlantConfig::Urdf(u) = &self.plant {
            let file = arm(&u.chain, &u.file);
            if let PlantConfig::Urdf(u) = plant.to_mut() {
                u.file = file;
            }
        }
        let mut controller = std::borrow::Cow::Borrowed(&self.controller);
        if let Some(m) = self.controller.urdf_model() {
            if let Some(f) = &m.file {
                let file = arm(&m.chain, f);
                if let Some(m) = controller.to_mut().urdf_model_mut() {
                    m.file = Some(file);
                }
            }
        }
        toml::to_string(&Numbers {
            period: self.run.period,
            substeps: self.run.substeps,
            plant: &plant,
            reference: &self.reference,
            controller: &controller,
        })
        .unwrap_or_default()
    }
}

/// 64-bit FNV-1a of `bytes` (the scenario fingerprint; the saved-state file's checksum).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
