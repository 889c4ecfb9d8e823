//! ExampleGain.fmu's shared library: the FMI 2.0 and 3.0 C functions
//! (`fmu/exports/`, shared by every FMU crate) for the template model.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]

/// The model this library exports.
pub type ExportedModel = example_gain::ExampleGain;

#[path = "../../exports/mod.rs"]
mod exports;

pub use exports::*;
