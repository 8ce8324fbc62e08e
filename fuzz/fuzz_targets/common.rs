//! What both targets share: the plugin registry and the error contract.

/// Links every plugin crate a stage file can name (typetag registers at link time).
pub fn link_plugins() {
    resodrive_single_source::link();
    resodrive_dsdf::link();
    resodrive_inertia_drive::link();
    resodrive_friction_compensation::link();
    resodrive_two_source_phase::link();
}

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
