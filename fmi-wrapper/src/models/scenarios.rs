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

/// A scenario made self-contained for an FMU's `resources/`: the robot descriptions it names
/// (`plant.file` of a URDF plant, `controller.urdf_model.file`) packed beside it under their
/// file names, and its text with those keys pointing at them. The FMU then loads the same
/// chain from its own `resources/` wherever the importer unpacked it.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedScenario {
    pub text: String,
    /// (file name in `resources/`, bytes) of every robot description the text names.
    pub files: Vec<(String, Vec<u8>)>,
}

/// The keys of a scenario that name a file, as (table path, key).
const FILE_KEYS: [(&[&str], &str); 2] = [
    (&["plant"], "file"),
    (&["controller", "urdf_model"], "file"),
];

/// The table at `path` of `doc`, if every level is a table.
fn table_at<'a>(doc: &'a mut toml::Table, path: &[&str]) -> Option<&'a mut toml::Table> {
    match path.split_first() {
        None => Some(doc),
        Some((first, rest)) => table_at(doc.get_mut(*first)?.as_table_mut()?, rest),
    }
}

/// Packs scenario `file`'s `text`. `origin` is the folder its relative paths start from (the
/// scenario file's); `None` for an embedded scenario, whose `../robots/NAME.urdf` are the
/// embedded [`ROBOT_FILES`]. A scenario naming no file comes back unchanged.
pub fn pack(file: &str, text: &str, origin: Option<&Path>) -> Result<PackedScenario, ModelError> {
    let bad = |message: String| ModelError::Resource {
        file: file.to_owned(),
        message,
    };
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for (tables, key) in FILE_KEYS {
        let Some(table) = table_at(&mut doc, tables) else {
            continue;
        };
        let path = match table.get(key) {
            Some(toml::Value::String(p)) => p.clone(),
            _ => continue,
        };
        let shown = format!("{}.{key} = {path:?}", tables.join("."));
        let name = Path::new(&path)
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| bad(format!("{shown}: no file name")))?
            .to_owned();
        let bytes = match origin {
            Some(dir) => std::fs::read(dir.join(&path))
                .map_err(|e| bad(format!("{shown}: {}: {e}", dir.join(&path).display())))?,
            None => ROBOT_FILES
                .iter()
                .find(|(f, _)| path == format!("../robots/{f}"))
                .map(|(_, t)| t.as_bytes().to_vec())
                .ok_or_else(|| bad(format!("{shown}: not one of the shipped robots/*.urdf")))?,
        };
        // Two different files of one name: the second gets a prefix of its key.
        let name = match files.iter().find(|(n, _)| *n == name) {
            Some((_, b)) if *b == bytes => name,
            Some(_) => format!("{}_{name}", tables.join("_")),
            None => name,
        };
        if !files.iter().any(|(n, _)| *n == name) {
            files.push((name.clone(), bytes));
        }
        table.insert(key.to_owned(), toml::Value::String(name));
    }
    if files.is_empty() {
        return Ok(PackedScenario {
            text: text.to_owned(),
            files,
        });
    }
    let body = toml::to_string(&doc).map_err(|e| bad(e.to_string()))?;
    Ok(PackedScenario {
        text: format!(
            "# {file} as fmu-package packed it: the files it names are beside it in resources/.\n{body}"
        ),
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(stem: &str) -> String {
        read(stem, None).unwrap().1
    }

    #[test]
    fn a_scenario_naming_no_file_is_packed_unchanged() {
        let text = shipped("ex4_3_1_two_layer_nn");
        let p = pack("ex4_3_1_two_layer_nn.toml", &text, None).unwrap();
        assert_eq!(p.text, text);
        assert!(p.files.is_empty());
    }

    #[test]
    fn a_urdf_scenario_packs_its_robot_beside_it() {
        let p = pack(
            "arm3_two_layer_nn.toml",
            &shipped("arm3_two_layer_nn"),
            None,
        )
        .unwrap();
        assert_eq!(p.files.len(), 1);
        assert_eq!(p.files[0].0, "planar3.urdf");
        let shipped_urdf = ROBOT_FILES
            .iter()
            .find(|(f, _)| *f == "planar3.urdf")
            .unwrap()
            .1;
        assert_eq!(p.files[0].1, shipped_urdf.as_bytes());
        let doc: toml::Table = toml::from_str(&p.text).unwrap();
        assert_eq!(doc["plant"]["file"].as_str(), Some("planar3.urdf"));
        // Everything else is the scenario's.
        let orig: toml::Table = toml::from_str(&shipped("arm3_two_layer_nn")).unwrap();
        assert_eq!(doc["controller"], orig["controller"]);
        assert_eq!(doc["reference"], orig["reference"]);
        assert_eq!(doc["run"], orig["run"]);
    }

    #[test]
    fn a_missing_robot_file_names_the_key_and_the_path() {
        let text = "[plant]\nkind = \"urdf\"\nfile = \"nowhere/arm.urdf\"\n";
        let e = pack("x.toml", text, Some(Path::new("/nonexistent"))).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("plant.file") && msg.contains("nowhere/arm.urdf"),
            "{msg}"
        );
        let e = pack("x.toml", text, None).unwrap_err().to_string();
        assert!(e.contains("not one of the shipped robots"), "{e}");
    }

    #[test]
    fn two_different_files_of_one_name_both_go_in() {
        let dir = std::env::temp_dir().join(format!("pack-test-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("a")).unwrap();
        std::fs::create_dir_all(dir.join("b")).unwrap();
        std::fs::write(dir.join("a/arm.urdf"), "one").unwrap();
        std::fs::write(dir.join("b/arm.urdf"), "two").unwrap();
        let text = "[plant]\nkind = \"urdf\"\nfile = \"a/arm.urdf\"\n[controller]\nkind = \"pd\"\nurdf_model = { file = \"b/arm.urdf\" }\n";
        let p = pack("x.toml", text, Some(&dir)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let names: Vec<&str> = p.files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["arm.urdf", "controller_urdf_model_arm.urdf"]);
        let doc: toml::Table = toml::from_str(&p.text).unwrap();
        assert_eq!(
            doc["controller"]["urdf_model"]["file"].as_str(),
            Some("controller_urdf_model_arm.urdf")
        );
    }
}
