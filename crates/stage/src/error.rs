//! The one error of every input loader: where, which key, what, and what is allowed.
//!
//! [`InputError`] lives in `resodrive-core` so that every crate's loader (stage files,
//! friction-law files and traces, trajectory tables) returns the same type, and
//! `resodrive_core::Error::Located` carries it whole to the command line (exit status 2).

pub use resodrive_core::InputError;
