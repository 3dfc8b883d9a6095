//! `controller.urdf_model`: the arm a model-based law believes on a URDF plant (computed torque
//! §3.3, PD-gravity §3.3.3, robust saturation's f̂ = G(q), eq. 3.4.16).
//!
//! ```toml
//! [controller]
//! kind = "pd_computed_torque"
//! kp = 100.0
//! kv = 20.0
//! urdf_model = { mass_scale = 1.2 }   # the plant's own URDF, every link 20 % heavier
//! # urdf_model = { file = "../robots/other.urdf" }   # another description of the arm
//! ```
//!
//! Without `urdf_model` such a law believes the plant's own arm exactly (the plant's URDF with
//! its `armature`), as the closed-form laws believe the plant's parameters by default.

use super::urdf_plant::UrdfPlantConfig;
use super::validate::Validator;
use crate::error::ConfigError;
use crate::rigid_body::urdf::load_urdf;
use crate::rigid_body::Chain;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfModelConfig {
    /// The URDF the law believes, relative to the scenario file (default: the plant's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Every believed link's spatial inertia (mass, first moment, rotational inertia) times
    /// this factor, > 0 (default 1: the file as written).
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// The arm read from `file` when loading the scenario.
    #[serde(skip)]
    pub chain: Option<Box<Chain>>,
}

fn one() -> f64 {
    1.0
}

impl UrdfModelConfig {
    /// Resolves `file` against `scenario`'s folder and reads it.
    pub(crate) fn load(&mut self, scenario: &Path, v: &Validator<'_>) -> Result<(), ConfigError> {
        let Some(file) = &self.file else {
            return Ok(());
        };
        let file = scenario.parent().unwrap_or(Path::new("")).join(file);
        let chain = load_urdf(&file)
            .map_err(|e| v.err("controller.urdf_model.file", file.display(), &e.to_string()))?;
        self.file = Some(file);
        self.chain = Some(Box::new(chain));
        Ok(())
    }

    /// Checks the scale, and that the believed arm has the plant's joints.
    pub(crate) fn validate(
        &self,
        v: &Validator<'_>,
        plant: Option<&UrdfPlantConfig>,
    ) -> Result<(), ConfigError> {
        let Some(plant) = plant else {
            return Err(v.err(
                "controller.urdf_model",
                "(a table)",
                "is the model believed on plant.kind = \"urdf\"; other arms take `controller.model`",
            ));
        };
        v.positive("controller.urdf_model.mass_scale", self.mass_scale)?;
        if let (Some(chain), Some(file)) = (&self.chain, &self.file) {
            let n = plant.joints();
            if chain.joints() != n {
                return Err(v.err(
                    "controller.urdf_model.file",
                    file.display(),
                    &format!(
                        "has {} moving joints; the plant {} has {n}",
                        chain.joints(),
                        plant.file.display()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The believed arm: `file`'s chain (or the plant's) with the plant's armature, its
    /// inertia times `mass_scale`. None when neither is loaded.
    pub fn believed_chain(&self, plant: &UrdfPlantConfig) -> Option<Chain> {
        let mut chain = match &self.chain {
            Some(c) => {
                let mut c = (**c).clone();
                c.set_armature(&plant.armature);
                c
            }
            None => plant.plant_chain()?,
        };
        chain.scale_inertia(self.mass_scale);
        Some(chain)
    }
}
