//! resodrive: simulate resonance-drive piezoelectric ultrasonic motors and the stacked
//! precision stages built from them.
//!
//! This facade re-exports the framework's crates and links every plugin crate, so the
//! typetag registry the stage loader uses holds them all. Call [`link_plugins`] once (the
//! `resodrive` binary does) before loading stage files from code that does not otherwise
//! name a plugin.
#![warn(missing_docs)]

pub use resodrive_bench as bench;
pub use resodrive_control as control;
pub use resodrive_core as core;
pub use resodrive_drive as drive;
pub use resodrive_motor as motor;
pub use resodrive_record as record;
pub use resodrive_reproduce as reproduce;
pub use resodrive_sim as sim;
pub use resodrive_stage as stage;

/// The friction laws (`resodrive-friction`), with their file loader (`load`, from
/// `resodrive-stage`) where it used to be.
pub mod friction {
    pub use resodrive_friction::*;
    pub use resodrive_stage::friction as load;
}

/// The plugins linked into this build (drive schemes, motor families, controllers).
pub mod plugins {
    pub use resodrive_dsdf as dsdf;
    pub use resodrive_friction_compensation as friction_compensation;
    pub use resodrive_inertia_drive as inertia_drive;
    pub use resodrive_single_source as single_source;
    pub use resodrive_two_source_phase as two_source_phase;
}

mod link;
pub use link::link_plugins;
