//! Typed errors of the models; the generic layer logs their text and returns `Error`.

use shared_types::ConfigError;

/// Why a model call failed.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// `scenario` names no scenario in `resources/` (nor among the embedded ones).
    #[error("unknown scenario {name:?}; available: {available}")]
    UnknownScenario { name: String, available: String },
    /// A scenario file of `resources/` exists but cannot be read.
    #[error("cannot read {file}: {message}")]
    Resource { file: String, message: String },
    /// The scenario (with the FMU's parameter overrides applied) is invalid; the message names
    /// the scenario key and, where there is one, the FMU parameter.
    #[error("{source}{hint}")]
    Config {
        #[source]
        source: ConfigError,
        hint: String,
    },
    /// A parameter the master set is not used by the chosen controller kind.
    #[error("parameter `{parameter}` was set, but controller kind `{kind}` does not use it (it is used by: {users})")]
    UnusedParameter {
        parameter: &'static str,
        kind: String,
        users: String,
    },
    /// The `controller` override names no controller kind, or the overridden controller table
    /// does not deserialize (e.g. a required gain is missing).
    #[error("controller override: {0}")]
    ControllerOverride(String),
    /// A parameter value outside its range (checked before the scenario validation).
    #[error("parameter `{parameter}` = {value}: {reason}")]
    InvalidParameter {
        parameter: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A variable index the model does not handle with this accessor (a table bug).
    #[error("variable {var} cannot be accessed as {kind}")]
    Access { var: usize, kind: &'static str },
    /// The (overridden) scenario's controller cannot be built.
    #[error("cannot build the controller: {0}")]
    Build(#[from] controller_service::BuildError),
    /// A serialized model state that does not decode.
    #[error("{0}")]
    State(String),
}

impl From<ModelError> for String {
    fn from(e: ModelError) -> String {
        e.to_string()
    }
}
