//! What both targets share: the plugin registry and the error contract.

// Every plugin crate a stage file can name, from the facade's own list (typetag registers
// at link time); the crates themselves are this package's dependencies.
#[path = "../../crates/resodrive/src/link.rs"]
mod link;
pub use link::link_plugins;

/// A refusal names where it came from: the file given (`file`), a file a table was taken
/// from by reference (an absolute path or one beside `file`), or the `--set` at fault.
pub fn check_refusal(message: &str, file: &str) {
    assert!(!message.is_empty());
    let named = message.starts_with(file)
        || message.starts_with('/')
        || message.starts_with("--set ")
        || message.contains(&format!("(referenced from {file}:"));
    assert!(named, "names no file: {message}");
}
