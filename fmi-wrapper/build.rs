//! Embeds every `scenarios/*.toml` (and `robots/*.urdf`) of the workspace in the library, so that the FMUs can pack
//! them under `resources/` (and fall back to them when an importer gives no resource folder).

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    // the C header check (tests/c_bindings.rs) asks `cc` for the compiler of this target
    for v in ["TARGET", "HOST"] {
        let val = std::env::var(v).unwrap_or_default();
        println!("cargo:rustc-env=FMIW_{v}={val}");
    }
    let manifest_dir =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let scenarios = manifest_dir.join("..").join("scenarios");
    println!("cargo:rerun-if-changed={}", scenarios.display());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&scenarios)
        .map(|dir| {
            dir.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let mut out = String::from("/// (file name, contents) of every shipped scenario, sorted by name.\npub static SCENARIO_FILES: &[(&str, &str)] = &[\n");
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
        let name = f
            .file_name()
            .and_then(|n| n.to_str())
            .expect("scenario file name is UTF-8");
        let _ = writeln!(
            out,
            "    ({name:?}, include_str!({:?})),",
            f.display().to_string()
        );
    }
    out.push_str("];\n");
    // The robot descriptions the shipped scenarios name (`plant.file = "../robots/NAME.urdf"`),
    // so that the default generic FMUs of URDF scenarios pack them too.
    let robots = manifest_dir.join("..").join("robots");
    println!("cargo:rerun-if-changed={}", robots.display());
    let mut urdfs: Vec<PathBuf> = std::fs::read_dir(&robots)
        .map(|dir| {
            dir.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
                .collect()
        })
        .unwrap_or_default();
    urdfs.sort();
    out.push_str("/// (file name, contents) of every shipped robots/*.urdf, sorted by name.\npub static ROBOT_FILES: &[(&str, &str)] = &[\n");
    for f in &urdfs {
        println!("cargo:rerun-if-changed={}", f.display());
        let name = f
            .file_name()
            .and_then(|n| n.to_str())
            .expect("robot file name is UTF-8");
        let _ = writeln!(
            out,
            "    ({name:?}, include_str!({:?})),",
            f.display().to_string()
        );
    }
    out.push_str("];\n");
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("scenario_files.rs");
    std::fs::write(dest, out).expect("write scenario_files.rs");
}
