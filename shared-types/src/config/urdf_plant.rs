//! `[plant] kind = "urdf"`: a serial arm read from a URDF file ([`crate::rigid_body`]).
//!
//! ```toml
//! [plant]
//! kind = "urdf"
//! file = "../robots/two_link.urdf"   # relative to the scenario file's folder
//! gravity = [0.0, -9.8, 0.0]         # base-frame gravity acceleration (m/s²)
//! q0 = [0.0, 0.0]                   # one value per moving joint (default zeros)
//! dq0 = [0.0, 0.0]
//! ```
//!
//! Any serial chain of 1…[`crate::sample::MAX_JOINTS`] moving joints: the state is x = [q1…qn, q̇1…q̇n], the
//! outputs q, the inputs τ ([`super::plant::urdf_layout`]).

use super::validate::Validator;
use crate::error::ConfigError;
use crate::rigid_body::forward_dynamics::forward_dynamics;
use crate::rigid_body::urdf::load_urdf;
use crate::rigid_body::{Chain, JointVec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfPlantConfig {
    /// The URDF file; after loading, resolved against the scenario file's folder.
    pub file: PathBuf,
    /// Gravity acceleration in the URDF's base frame (m/s²).
    pub gravity: [f64; 3],
    /// Initial joint positions, one per moving joint (default: all 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub q0: Vec<f64>,
    /// Initial joint velocities, one per moving joint (default: all 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dq0: Vec<f64>,
    /// Reflected rotor inertia J_m G² per moving joint (kg·m², kg for a prismatic joint), added
    /// to M(q)'s diagonal: the drive inertia URDF has no element for (MuJoCo's joint
    /// `armature`). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub armature: Vec<f64>,
    /// The arm read from `file` (by [`UrdfPlantConfig::load`], part of loading the scenario);
    /// boxed, the chain's fixed-size arrays being far larger than any other plant's table.
    #[serde(skip)]
    pub chain: Option<Box<Chain>>,
}

impl UrdfPlantConfig {
    /// Number of moving joints n (of the loaded chain; before loading, of `q0`, else 2).
    pub fn joints(&self) -> usize {
        match &self.chain {
            Some(c) => c.joints(),
            None if !self.q0.is_empty() => self.q0.len(),
            None => 2,
        }
    }

    /// The plant's arm: the chain read from `file` with `armature` applied (None before
    /// loading).
    pub fn plant_chain(&self) -> Option<Chain> {
        let mut chain = self.chain.as_deref()?.clone();
        chain.set_armature(&self.armature);
        Some(chain)
    }

    /// q0 as a joint vector (zeros when not given).
    pub fn q0_vec(&self) -> JointVec {
        joint_vec(&self.q0)
    }

    /// q̇0 as a joint vector (zeros when not given).
    pub fn dq0_vec(&self) -> JointVec {
        joint_vec(&self.dq0)
    }

    /// Resolves `file` against `scenario`'s folder and reads the arm; refuses a URDF that is
    /// invalid (the reader's errors name the file, the element and the value).
    pub(crate) fn load(&mut self, scenario: &Path, v: &Validator<'_>) -> Result<(), ConfigError> {
        let dir = scenario.parent().unwrap_or(Path::new(""));
        self.file = dir.join(&self.file);
        let chain = load_urdf(&self.file)
            .map_err(|e| v.err("plant.file", self.file.display(), &e.to_string()))?;
        self.chain = Some(Box::new(chain));
        Ok(())
    }

    /// Checks the values (q0, dq0 one per joint of the file) and that the arm was loaded and
    /// can move from q0.
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.finite_arr("plant.gravity", &self.gravity)?;
        let Some(chain) = &self.chain else {
            return Err(v.err("plant.file", self.file.display(), "was not loaded"));
        };
        let n = chain.joints();
        let keys = [
            ("plant.q0", &self.q0),
            ("plant.dq0", &self.dq0),
            ("plant.armature", &self.armature),
        ];
        for (key, xs) in keys {
            if !xs.is_empty() && xs.len() != n {
                return Err(v.err(
                    key,
                    format!("{xs:?}"),
                    &format!(
                        "needs exactly {n} values, one per moving joint of {} ({})",
                        self.file.display(),
                        chain.names().join(", ")
                    ),
                ));
            }
            v.finite_arr(key, xs)?;
        }
        v.nonneg_arr("plant.armature", &self.armature)?;
        let chain = &self.plant_chain().unwrap_or_else(|| (**chain).clone());
        let g = nalgebra::Vector3::from(self.gravity);
        if let Err(e) = forward_dynamics(
            chain,
            &g,
            &self.q0_vec(),
            &self.dq0_vec(),
            &JointVec::zeros(),
        ) {
            return Err(v.err("plant.file", self.file.display(), &format!("at q0: {e}")));
        }
        Ok(())
    }
}

fn joint_vec(xs: &[f64]) -> JointVec {
    let mut out = JointVec::zeros();
    for (o, x) in out.iter_mut().zip(xs) {
        *o = *x;
    }
    out
}
