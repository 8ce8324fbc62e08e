//! The one error of every input loader: where, which key, what, and what is allowed.

use std::fmt;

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

impl From<InputError> for resodrive_core::Error {
    /// Bad input: exit status 2 at the command line.
    fn from(e: InputError) -> Self {
        resodrive_core::Error::Input(e.to_string())
    }
}
