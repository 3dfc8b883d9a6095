//! Why a controller could not be built from its config: the typed error of every `TryFrom`
//! and builder in this crate (scenario validation at load time rules these out for files; the
//! FMU and other callers that assemble configs in code get an error, never a panic).

use crate::design_error::DesignError;
use thiserror::Error;

/// A controller config that cannot become a controller.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    /// The controller does not run on this plant.
    #[error("controller kind {controller} is not available for plant kind {plant}")]
    WrongPlant {
        controller: &'static str,
        plant: &'static str,
    },
    /// A design condition of the controller's table is violated.
    #[error("design condition violated: {0}")]
    Design(#[from] DesignError),
    /// The NN has more hidden neurons than its statically sized weights hold.
    #[error("`hidden` = {hidden} is not supported: must be one of {supported}")]
    Hidden { hidden: usize, supported: String },
    /// A config value the law cannot use (e.g. a reference with too few channels).
    #[error("{0}")]
    Invalid(String),
}
