//! Knee and hip torques of a single-leg transfemoral prosthesis during
//! walking: the model of Kameni Nteutse & Geletu (2024), its analysis on
//! Winter's normal-gait data, and an FMI 2.0 export (`TransfemoralKnee`).
//!
//! - [`model`]: the equations (pure; no FFI, no `unsafe`).
//! - [`analysis`]: NRMSE, the friction threshold, optimal (β2, F1, F2).
//! - [`gait`]: marker data → kinematics, gait events.

pub mod analysis;
pub mod gait;
pub mod model;

pub use model::{FrictionModel, Inputs, ModelError, Outputs, Params, Tau2Components};
