use crate::Real;
use std::fmt;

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

    /// `Ok` if `value` is finite, `in_bounds` and not subnormal; else an error naming `key`
    /// that says `must be {what}, got {value}`.
    fn bounded(
        key: &str,
        value: Real,
        in_bounds: bool,
        what: impl std::fmt::Display,
    ) -> Result<(), ParamError> {
        if value.is_finite() && in_bounds {
            Self::not_subnormal(key, value)
        } else {
            Err(Self::new(key, format!("must be {what}, got {value}")))
        }
    }

    /// `Ok` if `value` is finite and ≥ 0, else an error naming `key`.
    pub fn non_negative(key: &str, value: Real) -> Result<(), ParamError> {
        Self::bounded(key, value, value >= 0.0, "a finite number ≥ 0")
    }

    /// `Ok` if `value` is finite and > 0, else an error naming `key`.
    pub fn positive(key: &str, value: Real) -> Result<(), ParamError> {
        Self::bounded(key, value, value > 0.0, "a finite number > 0")
    }

    /// `Ok` if `value` is finite and within `[lo, hi]`, else an error naming `key`.
    pub fn in_range(key: &str, value: Real, lo: Real, hi: Real) -> Result<(), ParamError> {
        let within = value >= lo && value <= hi;
        Self::bounded(key, value, within, format_args!("within [{lo}, {hi}]"))
    }

    /// `Ok` if `value` is finite (any sign), else an error naming `key`.
    pub fn finite(key: &str, value: Real) -> Result<(), ParamError> {
        Self::bounded(key, value, true, "a finite number")
    }
}

/// Bad input, located: the file (or the `--set` that caused it), the 1-based line and
/// column of the offending key in that file, the key path, what is wrong, and the allowed
/// values where there is a list.
///
/// Displayed as `file:line:column: key.path: message (allowed: `a`, `b`, `c`)`; parts that
/// are absent (no position, no key, no list) are left out with their separators.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    /// The file named in the message (`stages/u781-xy.toml`), or `--set KEY=VALUE` when the
    /// error comes from a command-line override.
    pub file: String,
    /// 1-based line in `file`, when known.
    pub line: Option<usize>,
    /// 1-based column (in characters) in `file`, when known.
    pub column: Option<usize>,
    /// Key path of the offending value (`axis[0].controller.kd_s_per_m`); empty for errors
    /// that belong to no key (a syntax error between keys).
    pub key: String,
    /// What is wrong (`expected a number, found the string "1000"`).
    pub message: String,
    /// The allowed values, where there is a list (registered plugin names, enum variants,
    /// known keys, axis names).
    pub allowed: Vec<String>,
    /// Where this file was reached from, innermost first, when the offending table was
    /// taken by reference from another file (`stage.toml:12:1`).
    pub referenced_from: Vec<String>,
}

impl InputError {
    /// An error in `file` with no position, key or list yet.
    pub fn new(file: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.into(),
            line: None,
            column: None,
            key: String::new(),
            message: message.into(),
            allowed: Vec::new(),
            referenced_from: Vec::new(),
        }
    }

    /// The same error at `line`:`column` (1-based).
    pub fn at(mut self, line: usize, column: usize) -> Self {
        self.line = Some(line);
        self.column = Some(column);
        self
    }

    /// The same error naming `key`.
    pub fn key(mut self, key: impl Into<String>) -> Self {
        self.key = key.into();
        self
    }

    /// The same error with its list of allowed values.
    pub fn allowed<S: Into<String>>(mut self, allowed: impl IntoIterator<Item = S>) -> Self {
        self.allowed = allowed.into_iter().map(Into::into).collect();
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        f.write_str(": ")?;
        if !self.key.is_empty() {
            write!(f, "{}: ", self.key)?;
        }
        f.write_str(&self.message)?;
        if !self.allowed.is_empty() {
            let list: Vec<String> = self.allowed.iter().map(|a| format!("`{a}`")).collect();
            write!(f, " (allowed: {})", list.join(", "))?;
        }
        for via in &self.referenced_from {
            write!(f, " (referenced from {via})")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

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
    /// Bad input that belongs to no file: a command-line flag's value (exit status 2).
    #[error("{0}")]
    Input(String),
    /// Bad input in a file (or a `--set`), located: every loader's error (exit status 2).
    #[error(transparent)]
    Located(Box<InputError>),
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

impl From<InputError> for Error {
    /// Bad input: exit status 2 at the command line.
    fn from(e: InputError) -> Self {
        Error::Located(Box::new(e))
    }
}

impl Error {
    /// The command-line exit status for this error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Param(_) | Error::Input(_) | Error::Located(_) => 2,
            Error::Run(_) | Error::Io { .. } => 1,
            Error::Interrupted => 130,
        }
    }
}
