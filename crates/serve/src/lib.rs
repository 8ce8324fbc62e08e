//! A virtual PI C-867 motion controller: PI's GCS 2.0 over TCP in front of a simulated
//! resodrive stage, so that an unchanged PIPython script can drive the simulation.
//!
//! - [`gcs`]: framing, number formats and error codes as PIPython speaks them;
//! - [`profile`]: the online trapezoidal profile `MOV` follows;
//! - [`recorder`]: the data recorder (`RTR`, `DRC`, `DRT`, `DRL?`, `DRR?`, `HDR?`);
//! - [`device`]: the controller state machine around the engine (servo, referencing,
//!   moves, on-target, parameters);
//! - [`server`]: the listener, the client threads and the paced simulation loop.
//!
//! `resodrive serve STAGE` is the command line in front of it.
#![warn(missing_docs)]

pub mod device;
pub mod gcs;
pub mod profile;
pub mod recorder;
pub mod server;

pub use device::{Device, DeviceSetup, DriveChoices, Input, Response};
pub use gcs::GcsError;
pub use server::{BindError, RunStats, ServerOptions, bind, run};
