//! Typed design-condition errors returned by controller constructors.

use thiserror::Error;

/// A violated design condition. Every variant names the offending parameter and its value.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum DesignError {
    /// The parameter is NaN or infinite.
    #[error("design parameter `{param}` must be finite, got {value}")]
    NotFinite {
        /// Parameter name as it appears in the config struct.
        param: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The parameter must be strictly positive.
    #[error("design parameter `{param}` must be > 0, got {value}")]
    NotPositive {
        /// Parameter name.
        param: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The parameter must be ≥ 0.
    #[error("design parameter `{param}` must be >= 0, got {value}")]
    Negative {
        /// Parameter name.
        param: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The parameter exceeds its upper limit.
    #[error("design parameter `{param}` must be <= {max}, got {value}")]
    TooLarge {
        /// Parameter name.
        param: &'static str,
        /// Offending value.
        value: f64,
        /// The largest allowed value.
        max: f64,
    },
    /// Table 6.3.1 requires γ < ln 2 / s.
    #[error("design parameter `gamma` = {value} violates gamma < ln2/s = {limit} (s = {s})")]
    GammaTooLarge {
        /// Offending γ.
        value: f64,
        /// The switching parameter s.
        s: f64,
        /// ln 2 / s.
        limit: f64,
    },
    /// Table 6.3.1 requires μ ≥ 2.
    #[error("design parameter `mu` must be >= 2, got {value}")]
    MuTooSmall {
        /// Offending μ.
        value: f64,
    },
    /// Λ = [λ1 … λ_{n−1}, 1]: the last entry must be exactly 1 (eq. 6.3.22).
    #[error("design parameter `lambda[last]` must be 1 (Λ = [λ1 … λ_(n-1), 1]), got {value}")]
    LambdaLastNotOne {
        /// Offending value.
        value: f64,
    },
    /// A state index is inconsistent with the chosen dimensions.
    /// A statically sized net whose bias-augmented size is not its inner size + 1.
    #[error("net size `{param}`: expected {expected} rows (units + bias), got {got}")]
    Dimension {
        /// Parameter name.
        param: &'static str,
        /// The size it must have.
        expected: usize,
        /// The size it has.
        got: usize,
    },
    #[error("design parameter `{param}` = {value} is out of range")]
    IndexOutOfRange {
        /// Parameter name.
        param: &'static str,
        /// Offending value.
        value: usize,
    },
}

/// Checks `value` is finite.
pub(crate) fn finite(param: &'static str, value: f64) -> Result<f64, DesignError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DesignError::NotFinite { param, value })
    }
}

/// Checks `value` is finite and > 0.
pub(crate) fn positive(param: &'static str, value: f64) -> Result<f64, DesignError> {
    finite(param, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(DesignError::NotPositive { param, value })
    }
}

/// Checks `value` is finite and ≥ 0.
pub(crate) fn non_negative(param: &'static str, value: f64) -> Result<f64, DesignError> {
    finite(param, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(DesignError::Negative { param, value })
    }
}

/// Static names `prefix[i]` for indexed parameters (i < 8; larger indices share `prefix[i]`).
pub(crate) fn indexed(prefix: &'static str, i: usize) -> &'static str {
    const LAMBDA: [&str; 8] = [
        "lambda[0]",
        "lambda[1]",
        "lambda[2]",
        "lambda[3]",
        "lambda[4]",
        "lambda[5]",
        "lambda[6]",
        "lambda[7]",
    ];
    const GAINS: [&str; 8] = [
        "gains[0]", "gains[1]", "gains[2]", "gains[3]", "gains[4]", "gains[5]", "gains[6]",
        "gains[7]",
    ];
    match prefix {
        "lambda" => LAMBDA.get(i).copied().unwrap_or("lambda[i]"),
        _ => GAINS.get(i).copied().unwrap_or("gains[i]"),
    }
}

/// The filtered-error weights Λ = [λ1 … λ_{n−1}, 1] of chapter 6 (r = Λᵀe): a non-empty chain,
/// every λ_i > 0 and the last entry exactly 1.
pub(crate) fn filtered_error_weights<const N: usize>(lambda: &[f64; N]) -> Result<(), DesignError> {
    if N == 0 {
        return Err(DesignError::IndexOutOfRange {
            param: "N",
            value: 0,
        });
    }
    for (i, &l) in lambda.iter().enumerate().take(N - 1) {
        positive(indexed("lambda", i), l)?;
    }
    let last = finite("lambda[last]", lambda[N - 1])?;
    if last != 1.0 {
        return Err(DesignError::LambdaLastNotOne { value: last });
    }
    Ok(())
}
