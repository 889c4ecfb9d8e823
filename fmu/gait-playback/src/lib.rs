//! GaitPlayback.fmu's shared library: the FMI 2.0 C functions
//! (`fmu/exports/`, shared by every FMU crate) for the playback model.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]

/// The model this library exports.
pub type ExportedModel = gait_playback::fmu::GaitPlayback;

#[path = "../../exports/mod.rs"]
mod exports;

pub use exports::*;
