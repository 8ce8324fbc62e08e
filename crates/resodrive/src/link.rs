//! The plugin crates to link, listed once: the fuzz targets include this file
//! (`fuzz/fuzz_targets/common.rs`), since they build the loader without the facade.

/// Makes sure every plugin crate is linked (typetag registers at link time: a plugin
/// crate nothing references is dropped by the linker and vanishes from the registry).
pub fn link_plugins() {
    resodrive_single_source::link();
    resodrive_dsdf::link();
    resodrive_inertia_drive::link();
    resodrive_friction_compensation::link();
    resodrive_two_source_phase::link();
}
