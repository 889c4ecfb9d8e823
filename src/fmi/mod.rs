//! The FMI 2.0 layer, model-agnostic: the C ABI, the state machine,
//! variable access, Co-Simulation steps, Model Exchange, FMU states,
//! directional derivatives and logging, for any model that implements
//! [`model::Model`]. It knows no model: the library's exported model is
//! named once, by [`crate::ExportedModel`].
//!
//! | module | what | `unsafe` |
//! |---|---|---|
//! | [`abi`] | the C types of the standard | no |
//! | `exports` | the exported C functions, the panic boundary, pointer checks | the only place |
//! | [`instance`] | the instance and its state machine, one file per FMI concept | no |
//! | [`model`] | the interface a model implements | no |
//! | [`saved_state`] | the byte layout of serialized FMU states | no |

pub mod abi;
#[allow(unsafe_code)]
mod exports;
pub mod instance;
pub mod model;
pub mod resources;
pub mod saved_state;

pub use abi::*;
pub use exports::*;
