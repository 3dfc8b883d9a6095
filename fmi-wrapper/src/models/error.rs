//! The one error type of model calls ([`crate::FmuModel`]): the generic layer logs its text
//! (`<function>: model error: …`) and returns `Error`; tests match on the variant.

use shared_types::ConfigError;

/// Why a model call failed.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// `scenario` names no scenario in `resources/` (nor among the embedded ones).
    #[error("unknown scenario {name:?}; available: {available}")]
    UnknownScenario { name: String, available: String },
    /// A scenario the model cannot drive (another plant or controller family).
    #[error("scenario {scenario}: {reason}")]
    UnsupportedScenario { scenario: String, reason: String },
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
    /// A computed variable (output) written through a generated accessor (a table bug).
    #[error("variable {var} is computed by the model and cannot be set")]
    ReadOnly { var: usize },
    /// The (overridden) scenario's controller cannot be built.
    #[error("cannot build the controller: {0}")]
    Build(#[from] controller_service::BuildError),
    /// A step whose result (a control or a plant state) is not finite: refused, nothing
    /// advanced, so no NaN reaches a learned or integrated state.
    #[error("doStep(t = {t}, h = {h}): {what} is not finite: refused, {kept}")]
    NonFiniteStep {
        t: f64,
        h: f64,
        /// The signal and its values, e.g. `tau = [NaN, 1.0] (|r| = NaN)`.
        what: String,
        /// What was kept, e.g. `the weights are not advanced`.
        kept: &'static str,
    },
    /// The model's state could not be encoded.
    #[error("state encoding failed: {0}")]
    StateEncode(#[source] bincode::Error),
    /// A serialized model state that does not decode.
    #[error("state decoding failed: {0}")]
    StateDecode(#[source] bincode::Error),
    /// A decoded model state whose content is inconsistent (e.g. a wrong length).
    #[error("invalid state: {0}")]
    InvalidState(String),
    /// A saved state (a controller's learned values, a plant's state vector) refused by its
    /// owner: kind, version, dimensions, finiteness.
    #[error("{0}")]
    SavedState(#[from] shared_types::StateError),
}
