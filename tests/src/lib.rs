//! Helpers for the cross-crate integration tests: where the workspace, its scenarios and its
//! binaries are; the latency harness ([`latency`]).

pub mod latency;

use shared_types::Scenario;
use std::path::PathBuf;

/// The workspace root (the folder holding `scenarios/`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// Path of `scenarios/<name>.toml`.
pub fn scenario_path(name: &str) -> PathBuf {
    workspace_root()
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// Loads `scenarios/<name>.toml`, panicking with the error (tests only).
pub fn load_scenario(name: &str) -> Scenario {
    Scenario::load(scenario_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Path of a workspace binary built in the same profile as the running test
/// (`target/<profile>/<name>`).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    // Tests live in target/<profile>/deps/, harness binaries in target/<profile>/.
    let mut dir = exe.parent().expect("binary has a folder");
    if dir.ends_with("deps") {
        dir = dir.parent().expect("deps has a parent");
    }
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: build the workspace binaries first (cargo build --release --workspace --bins)",
        path.display()
    );
    path
}

/// A fresh, empty temporary directory unique to this process and `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nncontrol-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}
