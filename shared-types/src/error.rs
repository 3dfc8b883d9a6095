//! Typed errors of the shared layer.

use std::path::PathBuf;
use thiserror::Error;

/// Why a scenario could not be loaded. Every variant names the file; value errors also name the
/// key (dotted TOML path) and the offending value.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read scenario file {file}: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key, a missing key or a value of the wrong type.
    #[error("invalid scenario file {file}: {message}")]
    Parse { file: PathBuf, message: String },
    /// A key holds a value outside its valid range.
    #[error("invalid value in {file}: `{key}` = {value}: {reason}")]
    InvalidValue {
        file: PathBuf,
        key: String,
        value: String,
        reason: String,
    },
}
