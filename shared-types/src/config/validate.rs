//! The range checks every config type's validation uses.

use super::{HiddenInitKind, NetInitConfig, BRUNOVSKY_HIDDEN, MAX_HIDDEN};
use crate::error::ConfigError;
use crate::two_link_arm::ArmParams;
use std::path::{Path, PathBuf};

/// Largest magnitude of any real-valued scenario value (gains, initial states, references,
/// disturbances, design constants): beyond it the models' numbers overflow long before they
/// mean anything physically.
pub const MAX_MAGNITUDE: f64 = 1e6;
/// Range of a link mass (kg).
pub const MASS_RANGE: (f64, f64) = (1e-3, 1e4);
/// Range of a link length (m).
pub const LENGTH_RANGE: (f64, f64) = (1e-3, 1e2);
/// Range of the gravitational acceleration (m/s²).
pub const GRAVITY_RANGE: (f64, f64) = (0.0, 100.0);
/// Range of the control period h (s).
pub const PERIOD_RANGE: (f64, f64) = (1e-7, 1.0);

/// A number as an error shows it: plain (`0.001`, `-1`, `NaN`) unless that is long, then in
/// exponent form (`5e-324`, `1e308`, not hundreds of digits).
pub(crate) fn num(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= 16 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// Range checks whose errors name the file, the dotted key and the value.
pub(crate) struct Validator<'a> {
    pub(crate) file: &'a Path,
}

impl Validator<'_> {
    pub(crate) fn err(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        reason: &str,
    ) -> ConfigError {
        ConfigError::InvalidValue {
            file: PathBuf::from(self.file),
            key: key.to_owned(),
            value: value.to_string(),
            reason: reason.to_owned(),
        }
    }

    pub(crate) fn finite(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        if !x.is_finite() {
            Err(self.err(key, num(x), "must be a finite number"))
        } else if x.abs() > MAX_MAGNITUDE {
            Err(self.err(
                key,
                num(x),
                "must be within ±1e6 (larger values are not physically meaningful here)",
            ))
        } else {
            Ok(())
        }
    }

    /// `lo <= x <= hi`, with the unit named in the error.
    pub(crate) fn in_range(
        &self,
        key: &str,
        x: f64,
        (lo, hi): (f64, f64),
        unit: &str,
    ) -> Result<(), ConfigError> {
        if x.is_finite() && (lo..=hi).contains(&x) {
            Ok(())
        } else {
            Err(self.err(key, num(x), &format!("must be in {lo:e}..={hi:e} {unit}")))
        }
    }

    pub(crate) fn positive(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        self.finite(key, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, num(x), "must be > 0"))
        }
    }

    pub(crate) fn nonneg(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        self.finite(key, x)?;
        if x >= 0.0 {
            Ok(())
        } else {
            Err(self.err(key, num(x), "must be >= 0 (negative gains are not allowed)"))
        }
    }

    pub(crate) fn finite_arr(&self, key: &str, xs: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in xs.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *x)?;
        }
        Ok(())
    }

    pub(crate) fn nonneg_arr(&self, key: &str, xs: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in xs.iter().enumerate() {
            self.nonneg(&format!("{key}[{i}]"), *x)?;
        }
        Ok(())
    }

    pub(crate) fn channels(&self, key: &str, xs: &[f64], n: usize) -> Result<(), ConfigError> {
        if xs.len() != n {
            return Err(self.err(
                key,
                format!("{xs:?}"),
                &format!("needs exactly {n} values, one per plant output"),
            ));
        }
        self.finite_arr(key, xs)
    }

    pub(crate) fn channels_named(
        &self,
        key: &str,
        xs: &[f64],
        n: usize,
        what: &str,
    ) -> Result<(), ConfigError> {
        if xs.len() != n {
            return Err(self.err(
                key,
                format!("{xs:?}"),
                &format!("needs exactly {n} values, one per {what}"),
            ));
        }
        self.finite_arr(key, xs)
    }

    /// Λ = [λ1 … λ_{n−1}, 1] (eq. 6.3.22): n entries, λ_i > 0, the last exactly 1.
    pub(crate) fn lambda_chain(
        &self,
        key: &str,
        lambda: &[f64],
        n: usize,
    ) -> Result<(), ConfigError> {
        if lambda.len() != n {
            return Err(self.err(
                key,
                format!("{lambda:?}"),
                &format!("needs exactly {n} values (the Brunovsky chain length of this plant)"),
            ));
        }
        for (i, l) in lambda.iter().enumerate().take(n - 1) {
            self.positive(&format!("{key}[{i}]"), *l)?;
        }
        if lambda[n - 1] != 1.0 {
            return Err(self.err(
                &format!("{key}[{}]", n - 1),
                lambda[n - 1],
                "must be 1 (Λ = [λ1 … λ_(n-1), 1], eq. 6.3.22)",
            ));
        }
        Ok(())
    }

    pub(crate) fn brunovsky_hidden(&self, key: &str, h: usize) -> Result<(), ConfigError> {
        if BRUNOVSKY_HIDDEN.contains(&h) {
            Ok(())
        } else {
            Err(self.err(key, h, &format!("must be one of {BRUNOVSKY_HIDDEN:?}")))
        }
    }

    pub(crate) fn net_init(&self, key: &str, n: &NetInitConfig) -> Result<(), ConfigError> {
        self.finite(&format!("{key}.w0"), n.w0)?;
        match n.hidden {
            HiddenInitKind::Uniform => self.nonneg(&format!("{key}.half_width"), n.half_width),
            HiddenInitKind::Constant => self.finite(&format!("{key}.value"), n.value),
        }
    }

    pub(crate) fn hidden(&self, key: &str, h: usize) -> Result<(), ConfigError> {
        if (1..=MAX_HIDDEN).contains(&h) {
            Ok(())
        } else {
            Err(self.err(key, h, &format!("must be in 1..={MAX_HIDDEN}")))
        }
    }

    pub(crate) fn arm(&self, prefix: &str, p: &ArmParams) -> Result<(), ConfigError> {
        self.in_range(&format!("{prefix}.m1"), p.m1, MASS_RANGE, "kg")?;
        self.in_range(&format!("{prefix}.m2"), p.m2, MASS_RANGE, "kg")?;
        self.in_range(&format!("{prefix}.a1"), p.a1, LENGTH_RANGE, "m")?;
        self.in_range(&format!("{prefix}.a2"), p.a2, LENGTH_RANGE, "m")?;
        self.in_range(&format!("{prefix}.g"), p.g, GRAVITY_RANGE, "m/s^2")
    }
}
