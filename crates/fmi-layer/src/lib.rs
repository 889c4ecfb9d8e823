//! The FMI layer (2.0 and 3.0), model-agnostic: the C ABI, the state machine,
//! variable access, Co-Simulation steps, Model Exchange, FMU states,
//! directional derivatives and logging, for any model that implements
//! [`model::Model`]. It knows no model, and exports no C function: each FMU
//! crate (`fmu/knee`, `fmu/gait-playback`) compiles the exports
//! (`fmu/exports/`) for its one model.
//!
//! | module | what | `unsafe` |
//! |---|---|---|
//! | [`abi`], [`abi3`] | the C types of FMI 2.0 and 3.0 | no |
//! | [`status`], [`state_machine`] | the statuses and failures; the states and the table of every function (the layer's vocabulary, below the instance and the model trait) | no |
//! | [`instance`] | the instance, one file per FMI concept | no |
//! | [`variables`] | what a model declares of its variables; lookup by value reference; the refusals, worded once | no |
//! | [`model`] | the interface a model implements, version-neutral, with defaults for what a model lacks | no |
//! | [`saved_state`] | the byte layout of serialized FMU states | no |

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

pub mod abi;
pub mod abi3;
pub mod instance;
pub mod model;
pub mod resources;
pub mod saved_state;
pub mod state_machine;
pub mod status;
pub mod variables;

pub use abi::*;
pub use abi3::*;
