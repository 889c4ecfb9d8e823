//! Knee and hip torques of a single-leg transfemoral prosthesis during
//! walking: the model of Kameni Nteutse & Geletu (2024), its analysis on
//! Winter's normal-gait data, and an FMI 2.0 export (`TransfemoralKnee`).
//!
//! - [`model`]: the equations (pure; no FFI, no `unsafe`).
//! - [`analysis`]: NRMSE, the friction threshold, optimal (β2, F1, F2).
//! - [`c3d`]: C3D files (points, analog channels, events, parameters);
//!   [`forceplate`]: their force plates in the lab frame.
//! - [`gait`]: marker data → kinematics, gait events.
//! - [`opensim`]: OpenSim's marker, storage and ExternalLoads files.
//! - [`osim`]: a scaled OpenSim model's bodies as segment parameters.
//! - [`trial`]: a gait lab's trial (joint centres, ground reaction force)
//!   as the model's inputs: axes, units, gaps, events, strides.
//! - [`lab`]: a gait lab's trial analysed end to end (`knee analyze`).
//! - [`study`]: the paper's study on a record (windows, force modes).
//! - [`plant`]: the leg as a plant under a prescribed thigh, integrated
//!   with its knee's stops as events; [`swing`]: the passive swing study.
//! - [`table`]: kinematics and output tables (CSV).
//! - [`text`]: numeric text tables (the fast reader), with their own error.
//! - [`variables`]: the FMU's variable table, the single source of truth.
//! - [`fmi`]: the FMI 2.0 layer, model-agnostic: the C types, the instance
//!   and its state machine. The C functions are not here: each FMU crate
//!   (`fmu/knee`, `fmu/gait-playback`) compiles them for its model.
//! - [`knee_fmu`]: the knee as a model of that layer.
//! - [`playback`]: GaitPlayback, a recorded trial played as the knee's
//!   inputs, the second model of that layer.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

pub mod analysis;
pub mod c3d;
pub mod closed_loop;
pub mod forceplate;
pub mod gait;
pub mod lab;
pub mod opensim;
pub mod osim;
pub mod simulate;
pub mod study;
pub mod swing;
pub mod table;
pub mod trial;
mod vec3;

// The FMU wing lives in crates of its own (crates/), so that an FMU's
// library links none of the lab's dependencies; Rust users keep the paths
// they had.
pub use controller_fmu;
pub use fmi_layer as fmi;
pub use gait_playback as playback;
pub use knee_fmu;
pub use knee_model as model;
pub use knee_model::plant;
pub use leg_fmu;
pub use leg_fmu::free_leg as free_leg_fmu;
pub use text_table as text;

/// The knee FMU's variable table, where its users have always found it.
pub use knee_fmu::variables;

pub use model::{FrictionModel, GrfPoint, Inputs, ModelError, Outputs, Params, Tau2Components};
