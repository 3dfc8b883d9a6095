//! Library part of `fmu-package` (cargo feature `packager`): locate/build the cdylib, read its
//! manifest through `fmiw_manifest`, and write one `.fmu` per model and FMI version.
//!
//! FMUs are ZIP archives written with the `zip` crate, every entry *stored* (method 0, no
//! compression, as before: any FMI importer can read it and the archive is byte-reproducible),
//! dated 1980-01-01 00:00, mode `-rw-r--r--`, forward-slash paths, no ZIP64.

use crate::packaging::manifest::{decode, PackagedModel};
use serde::Deserialize;
use std::io::{Cursor, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Everything that can go wrong while packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("FMI 2.0 defines no platform folder for {arch}-{os}")]
    NoFmi2Platform {
        arch: &'static str,
        os: &'static str,
    },
    #[error("only Linux is supported by this packager, not {0}")]
    UnsupportedOs(&'static str),
    #[error("cannot run cargo")]
    CargoSpawn(#[source] std::io::Error),
    #[error("cargo build failed ({0})")]
    CargoFailed(ExitStatus),
    #[error("cannot parse cargo's JSON message {line:?}")]
    CargoJson {
        line: String,
        #[source]
        source: serde_json::Error,
    },
    #[error(
        "cargo did not report a cdylib for crate {0} (is crate-type = [\"cdylib\", ...] set?)"
    )]
    NoCdylib(String),
    #[error("cannot load {}", path.display())]
    Load {
        path: PathBuf,
        #[source]
        source: libloading::Error,
    },
    #[error("{} does not export {missing:?}", path.display())]
    MissingSymbols {
        path: PathBuf,
        missing: Vec<&'static str>,
    },
    #[error("{} has no fmiw_manifest symbol (did it use fmi_wrapper::export_fmus!?)", .0.display())]
    NoManifestSymbol(PathBuf),
    #[error("fmiw_manifest of {} failed", .0.display())]
    ManifestFailed(PathBuf),
    #[error("fmiw_manifest of {} changed its size between two calls", .0.display())]
    ManifestSizeChanged(PathBuf),
    #[error("invalid manifest in {}: {reason}", path.display())]
    BadManifest {
        path: PathBuf,
        #[source]
        reason: crate::packaging::manifest::ManifestError,
    },
    #[error("cannot locate the running executable")]
    CurrentExe(#[source] std::io::Error),
    #[error("{} does not exist; build it with `cargo build --release -p fmi-wrapper` (or run `cargo run --release -p fmi-wrapper --bin fmu-package`)", .0.display())]
    LibraryMissing(PathBuf),
    #[error("model {name} has an invalid variable table:\n  {}", problems.join("\n  "))]
    InvalidModel { name: String, problems: Vec<String> },
    #[error("unknown FMI version {0}")]
    UnknownFmiVersion(u8),
    #[error("invalid path in archive: {0:?}")]
    InvalidArchivePath(String),
    #[error("duplicate path in archive: {0:?}")]
    DuplicateArchivePath(String),
    #[error("cannot write {0:?} into the archive")]
    Zip(String, #[source] zip::result::ZipError),
    #[error("{op} {}", path.display())]
    Io {
        op: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("none of the models {0:?} is in the library")]
    NoSuchModel(Vec<String>),
    #[error("--scenario")]
    Scenario(#[source] shared_types::ConfigError),
    #[error("--scenario {}: {reason}", file.display())]
    UnsupportedScenario { file: PathBuf, reason: String },
    #[error(
        "--name {0:?}: a model identifier is a letter or `_` followed by letters, digits and `_`"
    )]
    InvalidName(String),
    #[error("the library {} is not the one this packager was built with: its {model} table differs (pass the libfmi_wrapper.so of the same build)", path.display())]
    LibraryMismatch { path: PathBuf, model: &'static str },
}

fn io_err(op: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> PackageError {
    let path = path.to_path_buf();
    move |source| PackageError::Io { op, path, source }
}

/// FMI 2.0 platform folder of the running host.
pub fn fmi2_platform() -> Result<&'static str, PackageError> {
    match (std::env::consts::ARCH, std::env::consts::OS) {
        ("x86_64", "linux") => Ok("linux64"),
        ("x86", "linux") => Ok("linux32"),
        (arch, os) => Err(PackageError::NoFmi2Platform { arch, os }),
    }
}

/// FMI 3.0 platform tuple of the running host.
pub fn fmi3_platform() -> Result<String, PackageError> {
    match std::env::consts::OS {
        "linux" => Ok(format!("{}-linux", std::env::consts::ARCH)),
        o => Err(PackageError::UnsupportedOs(o)),
    }
}

/// The parts of a cargo `--message-format=json` line that locate a built cdylib.
#[derive(Deserialize)]
struct CargoMessage {
    reason: String,
    target: Option<CargoTarget>,
    #[serde(default)]
    filenames: Vec<PathBuf>,
}

#[derive(Deserialize)]
struct CargoTarget {
    name: String,
    kind: Vec<String>,
}

/// The cdylib of `crate_name` among cargo's JSON messages (one per line), if cargo built one.
fn cdylib_in_messages(stdout: &str, crate_name: &str) -> Result<Option<PathBuf>, PackageError> {
    let lib_name = crate_name.replace('-', "_");
    let mut found = None;
    for line in stdout.lines().filter(|l| !l.trim().is_empty()) {
        let msg: CargoMessage =
            serde_json::from_str(line).map_err(|source| PackageError::CargoJson {
                line: line.to_string(),
                source,
            })?;
        let Some(target) = msg.target else { continue };
        if msg.reason != "compiler-artifact"
            || target.name != lib_name
            || !target.kind.iter().any(|k| k == "cdylib")
        {
            continue;
        }
        if let Some(so) = msg.filenames.into_iter().rev().find(|f| {
            f.to_str()
                .is_some_and(|s| s.ends_with(std::env::consts::DLL_SUFFIX))
        }) {
            found = Some(so);
        }
    }
    Ok(found)
}

/// Build `crate_name` as a library with cargo and return the cdylib path.
pub fn build_cdylib(
    crate_name: &str,
    release: bool,
    manifest_path: Option<&Path>,
) -> Result<PathBuf, PackageError> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--lib",
        "-p",
        crate_name,
        "--message-format=json-render-diagnostics",
    ]);
    if release {
        cmd.arg("--release");
    }
    if let Some(m) = manifest_path {
        cmd.arg("--manifest-path").arg(m);
    }
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .map_err(PackageError::CargoSpawn)?;
    if !out.status.success() {
        return Err(PackageError::CargoFailed(out.status));
    }
    cdylib_in_messages(&String::from_utf8_lossy(&out.stdout), crate_name)?
        .ok_or_else(|| PackageError::NoCdylib(crate_name.to_string()))
}

/// Signature of the `fmiw_manifest` export (see [`crate::packaging::manifest::write_manifest`]).
type ManifestFn = unsafe extern "C" fn(*mut u8, usize) -> usize;

/// Load the library, check every FMI symbol and read its manifest.
pub fn read_library(lib: &Path) -> Result<Vec<PackagedModel>, PackageError> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    let path = lib.to_path_buf();
    // SAFETY: loading runs the library's initialisers; the FMU libraries this tool packs are
    // Rust cdylibs of this workspace (export_fmus!) without load-time side effects. RTLD_NOW
    // reports unresolved symbols here rather than at the first call.
    let library = unsafe { Library::open(Some(lib), RTLD_NOW | RTLD_LOCAL) }.map_err(|source| {
        PackageError::Load {
            path: path.clone(),
            source,
        }
    })?;
    let missing: Vec<&'static str> = crate::abi::fmi2::FMI2_FUNCTIONS
        .iter()
        .chain(crate::abi::fmi3::FMI3_FUNCTIONS.iter())
        .copied()
        // SAFETY: only the presence of the symbol is checked; it is never called or read.
        .filter(|n| unsafe { library.get::<*const u8>(n.as_bytes()) }.is_err())
        .collect();
    if !missing.is_empty() {
        return Err(PackageError::MissingSymbols { path, missing });
    }
    // SAFETY: export_fmus! defines fmiw_manifest with exactly this signature.
    let manifest = unsafe { library.get::<ManifestFn>(b"fmiw_manifest") }
        .map_err(|_| PackageError::NoManifestSymbol(path.clone()))?;
    // SAFETY: fmiw_manifest(NULL, 0) returns the size without writing; with a buffer of that
    // size it writes at most `cap` bytes into it.
    let n = unsafe { manifest(std::ptr::null_mut(), 0) };
    if n == 0 {
        return Err(PackageError::ManifestFailed(path));
    }
    let mut buf = vec![0u8; n];
    // SAFETY: see above; `buf` has room for `n` bytes.
    if unsafe { manifest(buf.as_mut_ptr(), n) } != n {
        return Err(PackageError::ManifestSizeChanged(path));
    }
    decode(&buf).map_err(|reason| PackageError::BadManifest { path, reason })
}

/// File name of the FMU of `model` for FMI `version`: `<Model>.fmu` (FMI 2.0) and
/// `<Model>_fmi3.fmu` (FMI 3.0); both have the modelIdentifier `<Model>`.
pub fn fmu_file_name(model: &str, version: u8) -> String {
    if version == 2 {
        format!("{model}.fmu")
    } else {
        format!("{model}_fmi{version}.fmu")
    }
}

/// The FMU library built with the running executable: `libfmi_wrapper.so` in the same
/// directory (`<target>/release/` for `cargo run --release`), so that packaging never rebuilds.
pub fn library_next_to_executable() -> Result<PathBuf, PackageError> {
    let exe = std::env::current_exe().map_err(PackageError::CurrentExe)?;
    let lib = exe.with_file_name(format!(
        "{}fmi_wrapper{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(PackageError::LibraryMissing(lib))
    }
}

/// Default output folder: `<target>/fmu`, where `<target>` is the target directory holding the
/// running executable (so `CARGO_TARGET_DIR` is honoured), else `target/fmu`.
pub fn default_out_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.parent()
                .and_then(|profile| profile.parent())
                .map(|t| t.join("fmu"))
        })
        .unwrap_or_else(|| PathBuf::from("target/fmu"))
}

/// An FMU archive being written in memory: stored entries with checked, unique relative paths.
pub struct FmuArchive {
    zip: ZipWriter<Cursor<Vec<u8>>>,
    names: Vec<String>,
}

impl Default for FmuArchive {
    fn default() -> Self {
        Self::new()
    }
}

impl FmuArchive {
    pub fn new() -> FmuArchive {
        FmuArchive {
            zip: ZipWriter::new(Cursor::new(Vec::new())),
            names: Vec::new(),
        }
    }

    /// Adds the file `name` (a relative, forward-slash path without `..`) with `data`.
    pub fn add(&mut self, name: &str, data: &[u8]) -> Result<(), PackageError> {
        if name.is_empty()
            || name.starts_with('/')
            || name.contains('\\')
            || name.split('/').any(|c| c == "..")
        {
            return Err(PackageError::InvalidArchivePath(name.to_string()));
        }
        if self.names.iter().any(|n| n == name) {
            return Err(PackageError::DuplicateArchivePath(name.to_string()));
        }
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Stored)
            .last_modified_time(DateTime::default())
            .unix_permissions(0o644)
            .large_file(false);
        let zip_err = |e| PackageError::Zip(name.to_string(), e);
        self.zip.start_file(name, options).map_err(zip_err)?;
        self.zip
            .write_all(data)
            .map_err(|e| zip_err(zip::result::ZipError::Io(e)))?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// The finished archive.
    pub fn finish(self) -> Result<Vec<u8>, PackageError> {
        self.zip
            .finish()
            .map(Cursor::into_inner)
            .map_err(|e| PackageError::Zip("central directory".into(), e))
    }
}

/// Write `<out>/<Model>.fmu` (FMI 2.0) and/or `<out>/<Model>_fmi3.fmu` (FMI 3.0).
pub fn write_fmus(
    models: &[PackagedModel],
    lib: &Path,
    out: &Path,
    versions: &[u8],
    only: &[String],
) -> Result<Vec<PathBuf>, PackageError> {
    let so = std::fs::read(lib).map_err(io_err("read", lib))?;
    let mut written = Vec::new();
    for m in models {
        if !only.is_empty() && !only.iter().any(|o| o == &m.name) {
            continue;
        }
        for &v in versions {
            written.push(write_fmu(m, &so, out, v)?);
        }
    }
    if !only.is_empty() && written.is_empty() {
        return Err(PackageError::NoSuchModel(only.to_vec()));
    }
    Ok(written)
}

/// Write the FMU of `m` for FMI `version` into `out`, with the library bytes `so`.
fn write_fmu(
    m: &PackagedModel,
    so: &[u8],
    out: &Path,
    version: u8,
) -> Result<PathBuf, PackageError> {
    if !m.problems.is_empty() {
        return Err(PackageError::InvalidModel {
            name: m.name.clone(),
            problems: m.problems.clone(),
        });
    }
    let (xml, platform) = match version {
        2 => (&m.fmi2_xml, fmi2_platform()?.to_string()),
        3 => (&m.fmi3_xml, fmi3_platform()?),
        _ => return Err(PackageError::UnknownFmiVersion(version)),
    };
    let mut z = FmuArchive::new();
    z.add("modelDescription.xml", xml.as_bytes())?;
    z.add(&format!("binaries/{platform}/{}.so", m.name), so)?;
    for (name, data) in &m.resources {
        let name = name.trim_start_matches('/');
        z.add(&format!("resources/{name}"), data)?;
    }
    std::fs::create_dir_all(out).map_err(io_err("mkdir", out))?;
    let path = out.join(fmu_file_name(&m.name, version));
    std::fs::write(&path, z.finish()?).map_err(io_err("write", &path))?;
    Ok(path)
}

/// The model identifier of a dedicated FMU: `name`, else `NnController_<scenario stem>`.
fn dedicated_name(name: Option<&str>, stem: &str) -> Result<String, PackageError> {
    let name = name.map_or_else(
        || format!("NnController_{}", stem.replace('-', "_")),
        str::to_owned,
    );
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(name)
    } else {
        Err(PackageError::InvalidName(name))
    }
}

/// The library's NnController, checked to be the one this packager was built with (its
/// modelDescription.xml equals the one this build writes): the dedicated and generic FMUs are
/// written from this build's tables and pack that library.
fn same_build<'a>(
    models: &'a [PackagedModel],
    lib: &Path,
) -> Result<&'a PackagedModel, PackageError> {
    use crate::models::NnController;
    use crate::packaging::xml::{fmi2_model_description, Description};
    let entry = crate::ModelEntry::of::<NnController>();
    let Some(packaged) = models.iter().find(|m| m.token == entry.token) else {
        return Err(PackageError::NoSuchModel(vec![entry.name.to_owned()]));
    };
    if packaged.fmi2_xml != fmi2_model_description(&Description::of(&entry)) {
        return Err(PackageError::LibraryMismatch {
            path: lib.to_path_buf(),
            model: entry.name,
        });
    }
    Ok(packaged)
}

/// The scenarios the default `fmu-package` run also writes generic FMU pairs of (their stems
/// and the FMUs' base names): the chapter 4.4 and 5 plants and controllers that have no
/// hand-written model, and Ex 4.3.1.
pub const DEFAULT_GENERIC_SCENARIOS: &[(&str, &str)] = &[
    ("ex5_4_1_rled_backstepping_nn", "RledBackstepping"),
    ("ex5_2_1_flexible_link_open_loop", "FlexibleLinkOpenLoop"),
    ("ex4_4_partitioned_nn", "PartitionedNn"),
    // the default scenario's controller without NnController's reference inputs
    ("ex4_3_1_two_layer_nn", "TwoLayerNn"),
    // Table 6.3.1 with its nets' weight norms (issue 14)
    ("ex6_3_1_van_der_pol", "VanDerPolNn"),
    // Table 5.1.1 on the circle-constrained arm, Table 5.3.1 on the flexible link (issue 9)
    ("ex5_1_1_force_position", "ForcePosition"),
    ("ex5_3_1_flexible_link_eps026", "FlexibleLinkNn"),
    // the discrete-time chapters: one doStep = one sample (issue 10)
    ("ex7_3_2_three_layer", "DiscreteThreeLayer"),
    ("ex8_3_1_one_layer_pe", "DiscreteFbOneLayer"),
    ("ex9_3_1_identifier", "DiscreteIdentifier"),
    // Table 4.3.2 on a three-joint URDF arm: robots/planar3.urdf packed in resources/
    ("arm3_two_layer_nn", "Arm3TwoLayerNn"),
];

/// The default base name of a generic pair: the stem in UpperCamelCase
/// (`ex5_4_1_rled_backstepping_nn` → `Ex541RledBacksteppingNn`).
pub fn generic_base_name(stem: &str) -> String {
    stem.split(['_', '-'])
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// `fmu-package --scenario FILE --generic [--name NAME]`: the generic FMU pair of one scenario
/// file, `<NAME>Controller` and `<NAME>Plant` (default NAME: [`generic_base_name`] of the stem).
pub fn write_generic_fmus(
    models: &[PackagedModel],
    lib: &Path,
    scenario_file: &Path,
    name: Option<&str>,
    out: &Path,
    versions: &[u8],
) -> Result<Vec<PathBuf>, PackageError> {
    // the same checks and messages as a scenario file anywhere else
    shared_types::Scenario::load(scenario_file).map_err(PackageError::Scenario)?;
    let stem = scenario_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let text = std::fs::read_to_string(scenario_file).map_err(io_err("read", scenario_file))?;
    let base = name.map_or_else(|| generic_base_name(&stem), str::to_owned);
    let origin = scenario_file.parent().filter(|d| !d.as_os_str().is_empty());
    let origin = origin.unwrap_or(Path::new("."));
    write_generic_pair(
        models,
        lib,
        &stem,
        &text,
        Some(origin),
        &base,
        out,
        versions,
    )
    .map_err(|e| match e {
        PackageError::UnsupportedScenario { reason, .. } => PackageError::UnsupportedScenario {
            file: scenario_file.to_path_buf(),
            reason,
        },
        e => e,
    })
}

/// The generic pair of the scenario `text` (file stem `stem`): `<base>Controller` and
/// `<base>Plant`, FMI `versions`. Each packs `resources/<stem>.toml` and the marker
/// [`GENERIC_SCENARIO_FILE`]; its modelDescription.xml is written from the table
/// [`ScenarioSource::controller_table`] / [`ScenarioSource::plant_table`] computes — the code
/// the instance runs on the same resources — and its instantiation token is
/// [`crate::generic_token`] of that table.
///
/// [`GENERIC_SCENARIO_FILE`]: crate::models::scenario_fmus::GENERIC_SCENARIO_FILE
/// [`ScenarioSource::controller_table`]: crate::models::scenario_fmus::ScenarioSource::controller_table
/// [`ScenarioSource::plant_table`]: crate::models::scenario_fmus::ScenarioSource::plant_table
#[allow(clippy::too_many_arguments)]
pub fn write_generic_pair(
    models: &[PackagedModel],
    lib: &Path,
    stem: &str,
    text: &str,
    origin: Option<&Path>,
    base: &str,
    out: &Path,
    versions: &[u8],
) -> Result<Vec<PathBuf>, PackageError> {
    use crate::models::scenario_fmus::{ScenarioSource, GENERIC_SCENARIO_FILE};
    use crate::models::{ScenarioController, ScenarioPlant};
    use crate::packaging::xml::{fmi2_model_description, fmi3_model_description, Description};

    let file = format!("{stem}.toml");
    let unsupported = |reason: String| PackageError::UnsupportedScenario {
        file: PathBuf::from(&file),
        reason,
    };
    crate::models::scenarios::file_name(stem).map_err(|_| {
        unsupported(format!(
            "the file stem {stem:?} is not a plain scenario name (letters, digits, `_`, `-`)"
        ))
    })?;
    same_build(models, lib)?;
    // The robot descriptions it names go into resources/ beside it; the packed text is parsed
    // from a folder laid out as the FMU's resources/ will be, so what is checked here is what
    // the FMU loads.
    let packed = crate::models::scenarios::pack(&file, text, origin)
        .map_err(|e| unsupported(e.to_string()))?;
    let text = packed.text.as_str();
    let staged = std::env::temp_dir().join(format!("fmu-package-{}-{stem}", std::process::id()));
    let stage = || -> std::io::Result<()> {
        std::fs::create_dir_all(&staged)?;
        for (name, bytes) in &packed.files {
            std::fs::write(staged.join(name), bytes)?;
        }
        Ok(())
    };
    stage().map_err(io_err("write", &staged))?;
    let source = ScenarioSource::parse(&file, text, Some(&staged));
    let _ = std::fs::remove_dir_all(&staged);
    let source = source.map_err(|e| unsupported(e.to_string()))?;
    let pairs = [
        (
            crate::ModelEntry::of::<ScenarioController>(),
            source.controller_table(),
            "Controller",
        ),
        (
            crate::ModelEntry::of::<ScenarioPlant>(),
            source.plant_table(),
            "Plant",
        ),
    ];
    let so = std::fs::read(lib).map_err(io_err("read", lib))?;
    let mut written = Vec::new();
    for (entry, table, suffix) in pairs {
        let table = table.map_err(|e| unsupported(e.to_string()))?.table;
        let name = dedicated_name(Some(&format!("{base}{suffix}")), stem)?;
        let problems: Vec<String> = crate::validate_table(&entry, &table)
            .iter()
            .map(ToString::to_string)
            .collect();
        let token = crate::generic_token(entry.token, &table);
        let description = format!(
            "{} — scenario {stem} (plant {}, controller {})",
            entry.description,
            source.scenario.plant.kind(),
            source.scenario.controller.kind()
        );
        let d = Description {
            name: &name,
            token: &token,
            description: &description,
            default_experiment: crate::DefaultExperiment {
                start_time: 0.0,
                stop_time: source.scenario.run.duration,
                step_size: source.scenario.run.period,
                tolerance: None,
            },
            ..Description::of_table(&entry, &table)
        };
        let model = PackagedModel {
            name: name.clone(),
            token: token.clone(),
            fmi2_xml: fmi2_model_description(&d),
            fmi3_xml: fmi3_model_description(&d),
            problems,
            resources: [
                (file.clone(), text.as_bytes().to_vec()),
                (
                    GENERIC_SCENARIO_FILE.to_owned(),
                    format!("{stem}\n").into_bytes(),
                ),
            ]
            .into_iter()
            .chain(packed.files.iter().cloned())
            .collect(),
        };
        for &v in versions {
            written.push(write_fmu(&model, &so, out, v)?);
        }
    }
    Ok(written)
}

/// The generic pairs of [`DEFAULT_GENERIC_SCENARIOS`], from the scenario files embedded in
/// this build.
pub fn write_default_generic_fmus(
    models: &[PackagedModel],
    lib: &Path,
    out: &Path,
    versions: &[u8],
) -> Result<Vec<PathBuf>, PackageError> {
    let mut written = Vec::new();
    for &(stem, base) in DEFAULT_GENERIC_SCENARIOS {
        let (_, text) = crate::models::scenarios::read(stem, None).map_err(|e| {
            PackageError::UnsupportedScenario {
                file: PathBuf::from(format!("{stem}.toml")),
                reason: e.to_string(),
            }
        })?;
        written.extend(write_generic_pair(
            models, lib, stem, &text, None, base, out, versions,
        )?);
    }
    Ok(written)
}

/// `fmu-package --scenario FILE [--name NAME]`: an NnController FMU dedicated to one scenario.
/// Its declared start values, `scenario` start and DefaultExperiment (stop = `run.duration`,
/// step = `run.period`) are the scenario's; it packs the scenario as `resources/<stem>.toml`
/// with the marker [`nn_controller::DEFAULT_SCENARIO_FILE`], from which the model takes the same
/// starts at run time ([`DeclaredStarts::for_resources`]). The value references and the binary
/// are the standard NnController's (checked against the library's own table).
///
/// [`nn_controller::DEFAULT_SCENARIO_FILE`]: crate::models::nn_controller::DEFAULT_SCENARIO_FILE
/// [`DeclaredStarts::for_resources`]: crate::models::nn_controller::DeclaredStarts::for_resources
pub fn write_dedicated_fmus(
    models: &[PackagedModel],
    lib: &Path,
    scenario_file: &Path,
    name: Option<&str>,
    out: &Path,
    versions: &[u8],
) -> Result<Vec<PathBuf>, PackageError> {
    use crate::models::nn_controller::{DeclaredStarts, DEFAULT_SCENARIO_FILE};
    use crate::models::NnController;
    use crate::packaging::xml::{fmi2_model_description, fmi3_model_description, Description};
    use crate::FmuModel;

    let scenario = shared_types::Scenario::load(scenario_file).map_err(PackageError::Scenario)?;
    let unsupported = |reason: String| PackageError::UnsupportedScenario {
        file: scenario_file.to_path_buf(),
        reason,
    };
    let stem = scenario.name.clone();
    crate::models::scenarios::file_name(&stem).map_err(|_| {
        unsupported(format!(
            "the file stem {stem:?} is not a plain scenario name (letters, digits, `_`, `-`)"
        ))
    })?;
    let starts = DeclaredStarts::of(&scenario).map_err(|e| {
        unsupported(format!(
            "{e} (dedicated FMUs are NnController FMUs of two-link-arm scenarios; `--scenario FILE --generic` writes the controller and plant FMUs of any scenario, an n-joint URDF arm's among them)"
        ))
    })?;
    let entry = crate::ModelEntry::of::<NnController>();
    let standard = Description::of(&entry);
    let packaged = same_build(models, lib)?;
    let name = dedicated_name(name, &stem)?;
    // The XML generator takes 'static tables (as the library's own); this one-shot tool
    // leaks the two small ones it builds.
    let stem_static: &'static str = Box::leak(stem.clone().into_boxed_str());
    let variables: &'static [crate::VariableDesc] =
        Box::leak(starts.variables(stem_static).into_boxed_slice());
    let description = format!(
        "{} — dedicated to scenario {stem}: its parameters' start values are the scenario's",
        NnController::DESCRIPTION
    );
    let dedicated = Description {
        name: &name,
        description: &description,
        variables,
        default_experiment: crate::DefaultExperiment {
            start_time: 0.0,
            stop_time: scenario.run.duration,
            step_size: scenario.run.period,
            tolerance: None,
        },
        ..standard
    };
    let file = format!("{stem}.toml");
    let text = std::fs::read(scenario_file).map_err(io_err("read", scenario_file))?;
    let mut resources: Vec<(String, Vec<u8>)> = packaged
        .resources
        .iter()
        .filter(|(n, _)| n.trim_start_matches('/') != file)
        .cloned()
        .collect();
    resources.push((file, text));
    resources.push((
        DEFAULT_SCENARIO_FILE.to_owned(),
        format!("{stem}\n").into_bytes(),
    ));
    let model = PackagedModel {
        name: name.clone(),
        token: entry.token.to_owned(),
        fmi2_xml: fmi2_model_description(&dedicated),
        fmi3_xml: fmi3_model_description(&dedicated),
        problems: Vec::new(),
        resources,
    };
    let so = std::fs::read(lib).map_err(io_err("read", lib))?;
    versions
        .iter()
        .map(|&v| write_fmu(&model, &so, out, v))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read as _;

    #[test]
    fn archive_rejects_bad_and_duplicate_names() {
        let mut z = FmuArchive::new();
        for bad in ["", "../x", "a/../../x", "a\\b", "/abs"] {
            assert!(
                matches!(z.add(bad, b""), Err(PackageError::InvalidArchivePath(n)) if n == bad),
                "{bad:?} accepted"
            );
        }
        z.add("a/b.txt", b"hi").unwrap();
        assert!(matches!(
            z.add("a/b.txt", b"hi"),
            Err(PackageError::DuplicateArchivePath(_))
        ));
        let bytes = z.finish().unwrap();
        assert_eq!(&bytes[..4], b"PK\x03\x04");
    }

    #[test]
    fn archive_entries_are_stored_dated_1980_and_read_back() {
        let mut z = FmuArchive::new();
        z.add("modelDescription.xml", b"<fmiModelDescription/>")
            .unwrap();
        z.add("binaries/linux64/M.so", &[0u8, 1, 2, 255]).unwrap();
        z.add("resources/empty.toml", b"").unwrap();
        let bytes = z.finish().unwrap();
        let mut a = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        assert_eq!(a.len(), 3);
        let expect: [(&str, &[u8]); 3] = [
            ("modelDescription.xml", b"<fmiModelDescription/>"),
            ("binaries/linux64/M.so", &[0, 1, 2, 255]),
            ("resources/empty.toml", b""),
        ];
        for (i, (name, data)) in expect.into_iter().enumerate() {
            let mut f = a.by_index(i).unwrap();
            assert_eq!(f.name(), name);
            assert_eq!(f.compression(), CompressionMethod::Stored);
            assert_eq!(f.compressed_size(), data.len() as u64);
            assert_eq!(f.crc32(), crc32fast::hash(data));
            assert_eq!(f.last_modified(), Some(DateTime::default()));
            assert_eq!(f.unix_mode().map(|m| m & 0o777), Some(0o644));
            let mut back = Vec::new();
            f.read_to_end(&mut back).unwrap();
            assert_eq!(back, data);
        }
    }

    #[test]
    fn archives_are_reproducible() {
        let build = || {
            let mut z = FmuArchive::new();
            z.add("a.txt", b"same").unwrap();
            z.finish().unwrap()
        };
        assert_eq!(build(), build());
    }

    #[test]
    fn finds_the_cdylib_of_the_crate_in_cargo_messages() {
        let stdout = concat!(
            r#"{"reason":"compiler-artifact","package_id":"x","target":{"name":"other","kind":["cdylib"],"crate_types":["cdylib"]},"filenames":["/t/release/libother.so"]}"#,
            "\n",
            r#"{"reason":"build-script-executed","package_id":"y","out_dir":"/t/o"}"#,
            "\n",
            r#"{"reason":"compiler-artifact","package_id":"z","target":{"name":"fmi_wrapper","kind":["cdylib","rlib"]},"filenames":["/t/release/libfmi_wrapper.so","/t/release/libfmi_wrapper.rlib"],"fresh":true}"#,
            "\n",
            r#"{"reason":"build-finished","success":true}"#,
            "\n"
        );
        assert_eq!(
            cdylib_in_messages(stdout, "fmi-wrapper").unwrap(),
            Some(PathBuf::from("/t/release/libfmi_wrapper.so"))
        );
        assert_eq!(cdylib_in_messages(stdout, "absent").unwrap(), None);
        let rlib_only = r#"{"reason":"compiler-artifact","target":{"name":"fmi_wrapper","kind":["rlib"]},"filenames":["/t/libfmi_wrapper.rlib"]}"#;
        assert_eq!(cdylib_in_messages(rlib_only, "fmi-wrapper").unwrap(), None);
        assert!(matches!(
            cdylib_in_messages("not json", "fmi-wrapper"),
            Err(PackageError::CargoJson { .. })
        ));
    }

    #[test]
    fn generic_base_names_are_upper_camel_case() {
        assert_eq!(
            generic_base_name("ex5_4_1_rled_backstepping_nn"),
            "Ex541RledBacksteppingNn"
        );
        assert_eq!(generic_base_name("my-arm"), "MyArm");
    }

    #[test]
    fn fmu_file_names() {
        assert_eq!(fmu_file_name("TwoLinkArm", 2), "TwoLinkArm.fmu");
        assert_eq!(fmu_file_name("TwoLinkArm", 3), "TwoLinkArm_fmi3.fmu");
    }
}
