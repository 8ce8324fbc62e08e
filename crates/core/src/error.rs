use crate::Real;

/// A parameter that failed validation: its key (relative to the table that holds it),
/// what is wrong and, where there is a list, the allowed values.
///
/// The stage loader prefixes the key with the table's path
/// (`axis[1].friction.sigma0_n_per_m`) and adds file, line and column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct ParamError {
    /// Key path relative to the validated table, e.g. `sigma0_n_per_m` or `tones[1].q`.
    pub key: String,
    /// What is wrong, including the allowed values or range.
    pub message: String,
}

impl ParamError {
    /// A new error for `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }

    /// The same error with its key nested under `prefix` (`prefix.key`).
    pub fn within(mut self, prefix: &str) -> Self {
        self.key = if self.key.is_empty() {
            prefix.to_string()
        } else if self.key.starts_with('[') {
            format!("{prefix}{}", self.key)
        } else {
            format!("{prefix}.{}", self.key)
        };
        self
    }

    /// `Ok` unless `value` is subnormal (nonzero and below 2.2e-308 in magnitude, where
    /// f64 loses precision and reciprocals overflow to infinity): such an input is a typo or
    /// a fuzz, never a physical value, and would reach a result as NaN. The checks below
    /// all apply it.
    fn not_subnormal(key: &str, value: Real) -> Result<(), ParamError> {
        if value == 0.0 || value.is_normal() {
            Ok(())
        } else {
            Err(Self::new(
                key,
                format!("{value:e} is subnormal (below 2.2e-308): give 0 or a normal number"),
            ))
        }
    }

    /// `Ok` if `value` is finite and ≥ 0, else an error naming `key`.
    pub fn non_negative(key: &str, value: Real) -> Result<(), ParamError> {
        if value.is_finite() && value >= 0.0 {
            Self::not_subnormal(key, value)
        } else {
            Err(Self::new(
                key,
                format!("must be a finite number ≥ 0, got {value}"),
            ))
        }
    }

    /// `Ok` if `value` is finite and > 0, else an error naming `key`.
    pub fn positive(key: &str, value: Real) -> Result<(), ParamError> {
        if value.is_finite() && value > 0.0 {
            Self::not_subnormal(key, value)
        } else {
            Err(Self::new(
                key,
                format!("must be a finite number > 0, got {value}"),
            ))
        }
    }

    /// `Ok` if `value` is finite and within `[lo, hi]`, else an error naming `key`.
    pub fn in_range(key: &str, value: Real, lo: Real, hi: Real) -> Result<(), ParamError> {
        if value.is_finite() && value >= lo && value <= hi {
            Self::not_subnormal(key, value)
        } else {
            Err(Self::new(
                key,
                format!("must be within [{lo}, {hi}], got {value}"),
            ))
        }
    }

    /// `Ok` if `value` is finite (any sign), else an error naming `key`.
    pub fn finite(key: &str, value: Real) -> Result<(), ParamError> {
        if value.is_finite() {
            Self::not_subnormal(key, value)
        } else {
            Err(Self::new(
                key,
                format!("must be a finite number, got {value}"),
            ))
        }
    }
}

/// Parameters that can check themselves after deserialization.
pub trait Validate {
    /// `Ok` if every parameter is physically meaningful; otherwise the first bad key.
    fn validate(&self) -> Result<(), ParamError>;
}

/// Errors of resodrive's libraries.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad parameter (exit status 2 at the command line).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// Bad input with its location already formatted (file:line:column: key: message).
    #[error("{0}")]
    Input(String),
    /// A run that failed (exit status 1), e.g. a NaN in the state.
    #[error("run failed: {0}")]
    Run(String),
    /// The run was interrupted (SIGINT); its files were closed (exit status 130).
    #[error("interrupted")]
    Interrupted,
    /// An I/O error while reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    /// The command-line exit status for this error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Param(_) | Error::Input(_) => 2,
            Error::Run(_) | Error::Io { .. } => 1,
            Error::Interrupted => 130,
        }
    }
}
