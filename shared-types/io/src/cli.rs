//! Small helpers both binaries share: logging setup and the default scenario.

use std::path::{Path, PathBuf};

/// The default scenario (the two-layer NN of Table 4.3.2), relative to the workspace root.
pub const DEFAULT_SCENARIO: &str = "scenarios/ex4_3_1_two_layer_nn.toml";

/// The scenario path given, or the default one: relative to the working directory if it exists
/// there, else to the source tree the binary was built from.
pub fn scenario_path(arg: Option<PathBuf>) -> PathBuf {
    if let Some(p) = arg {
        return p;
    }
    let cwd = PathBuf::from(DEFAULT_SCENARIO);
    if cwd.exists() {
        return cwd;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(DEFAULT_SCENARIO)
}

/// Parses a duration in seconds for a CLI flag (finite, > 0).
pub fn parse_seconds(s: &str) -> Result<std::time::Duration, String> {
    let v: f64 = s
        .trim_end_matches('s')
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v < 1e9 {
        Ok(std::time::Duration::from_secs_f64(v))
    } else {
        Err(format!("{s:?} must be a positive number of seconds"))
    }
}

/// tracing to stderr, filtered by RUST_LOG (default `info`).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}
