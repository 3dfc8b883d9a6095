//! The scenario files packed under the controller FMU's `resources/`.
//!
//! The build script embeds every `scenarios/*.toml` of the workspace; `fmu-package` writes them
//! to `resources/`, and the controller reads `resources/<scenario>.toml` at
//! ExitInitializationMode. If the importer gives no resource location, the embedded copy (the
//! same bytes) is used.

use super::ModelError;
use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/scenario_files.rs"));

/// The scenario file name for a `scenario` parameter value: `ex4_3_1_two_layer_nn` or
/// `ex4_3_1_two_layer_nn.toml`. Only plain file names are accepted (no paths).
pub fn file_name(name: &str) -> Result<String, ModelError> {
    let stem = name.strip_suffix(".toml").unwrap_or(name);
    let plain = !stem.is_empty()
        && stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !plain {
        return Err(unknown(name));
    }
    Ok(format!("{stem}.toml"))
}

fn unknown(name: &str) -> ModelError {
    let available: Vec<&str> = SCENARIO_FILES
        .iter()
        .map(|(f, _)| f.trim_end_matches(".toml"))
        .collect();
    ModelError::UnknownScenario {
        name: name.to_owned(),
        available: available.join(", "),
    }
}

/// The text of scenario `name`, from `resource_dir` if given, else the embedded copy.
pub fn read(name: &str, resource_dir: Option<&Path>) -> Result<(String, String), ModelError> {
    let file = file_name(name)?;
    if let Some(dir) = resource_dir {
        let path = dir.join(&file);
        if path.is_file() {
            return std::fs::read_to_string(&path)
                .map(|text| (file.clone(), text))
                .map_err(|e| ModelError::Resource {
                    file: path.display().to_string(),
                    message: e.to_string(),
                });
        }
    }
    SCENARIO_FILES
        .iter()
        .find(|(f, _)| *f == file)
        .map(|(f, text)| ((*f).to_owned(), (*text).to_owned()))
        .ok_or_else(|| unknown(name))
}

/// `(resources/ path, bytes)` of every two-link-arm scenario (the ones NnController can run),
/// for [`crate::FmuModel::resource_files`].
pub fn resource_files() -> Vec<(String, Vec<u8>)> {
    SCENARIO_FILES
        .iter()
        .filter(|(f, text)| {
            shared_types::Scenario::from_toml_str(text, Path::new(f), f.trim_end_matches(".toml"))
                .is_ok_and(|s| matches!(s.plant, shared_types::config::PlantConfig::TwoLinkArm(_)))
        })
        .map(|(f, text)| ((*f).to_owned(), text.as_bytes().to_vec()))
        .collect()
}
