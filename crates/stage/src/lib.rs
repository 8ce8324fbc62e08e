//! Stage files of resodrive: the schema, command-line overrides (`--set`), validation, and
//! the one error locator every input loader uses.
//!
//! A stage file is TOML (JSON is accepted too), one stage a file, one `[[axis]]` table per
//! axis, every plugin table chosen by `type`. Loading goes:
//! 1. parse the text into a tree (syntax errors carry line:column);
//! 2. resolve references (`from = "piline-single-axis.toml#x"`: a table taken from
//!    another stage file, local keys overriding; [`compose`]);
//! 3. apply `--set KEY=VALUE` overrides to the tree;
//! 4. deserialize into [`StageConfig`] (typetag picks each plugin by `type`; an unknown
//!    `type` lists the registered ones), tracking the key path of any error;
//! 5. [`StageConfig::validate`] every value (physical ranges, clock constraints).
//!
//! Any error on the way is an [`InputError`]: located back in the original text by its key
//! path ([`locate::Locator`]), or naming the `--set` that caused it. Friction-law files and
//! input traces of the friction laboratory load through the same locator ([`friction`]).
#![warn(missing_docs)]
// An input error ends the command (exit 2): carrying its file, position, key, list and
// reference chain by value costs nothing on any hot path, and boxing it would only make
// every loader's signature noisier.
#![allow(clippy::result_large_err)]

pub mod compose;
mod de;
pub mod encoder;
pub mod error;
pub mod friction;
pub mod json_schema;
pub mod load;
pub mod locate;
pub mod overrides;
pub mod schema;

pub use encoder::EncoderConfig;
pub use error::InputError;
pub use load::{LoadedStage, StageSource, check_stage, load_stage, parse_stage, text_of};
pub use overrides::{Override, apply_override};
pub use schema::{AxisConfig, AxisKind, BaseVibration, Mounting, PayloadConfig, StageConfig};
