//! A model that is not the knee, for the FMI layer's own unit tests: one
//! input `u` (value reference 0) and one output `y = 2 u` (1). It shows what
//! the layer asks of a model, and that the layer works without the knee.

use super::{CallResult, Failure, Function, Status};
use crate::fmi::model::{Capabilities, Context, Model};
use crate::fmi::saved_state::{FieldIo, Payload};

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Doubler {
    pub u: f64,
    /// How many steps were taken (to see that a discarded one is not).
    pub steps: u32,
}

impl Model for Doubler {
    fn guid() -> &'static str {
        "{00000000-0000-4000-8000-000000000002}"
    }
    const CAPABILITIES: Capabilities = Capabilities {
        model_exchange: true,
        max_output_derivative_order: 0,
        max_input_derivative_order: 0,
        can_interpolate_inputs: false,
        can_handle_variable_communication_step_size: true,
        provides_directional_derivative: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        can_not_use_memory_management_functions: true,
        completed_integrator_step_not_needed: true,
    };
    fn instantiate(_: Option<&std::path::Path>) -> Result<Self, String> {
        Ok(Doubler::default())
    }
    fn reset(&mut self) {
        *self = Doubler::default();
    }
    fn enter_initialization(&mut self, _: &Context) {}
    fn exit_initialization(&mut self, _: &Context) -> CallResult<()> {
        Ok(())
    }
    fn get_real(&mut self, _: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult {
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = match vr {
                0 => self.u,
                1 => 2.0 * self.u,
                _ => return Err(Failure::error(format!("fmi2GetReal: unknown {vr}"))),
            };
        }
        Ok(Status::Ok)
    }
    fn set_real(&mut self, _: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        match (vrs, values) {
            ([0], [u]) if u.is_finite() => {
                self.u = *u;
                Ok(Status::Ok)
            }
            _ => Err(Failure::error("fmi2SetReal: u only, finite")),
        }
    }
    fn get_integer(&mut self, _: &Context, vrs: &[u32], _: &mut [i32]) -> CallResult {
        none(vrs)
    }
    fn set_integer(&mut self, _: &Context, vrs: &[u32], _: &[i32]) -> CallResult {
        none(vrs)
    }
    fn access_other(&mut self, _: &Context, _: Function, vrs: &[u32]) -> CallResult {
        none(vrs)
    }
    fn directional_derivative(
        &mut self,
        _: &Context,
        _: &[u32],
        _: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        out[0] = 2.0 * seeds[0];
        Ok(Status::Ok)
    }
    fn set_real_input_derivatives(
        &mut self,
        _: &Context,
        vrs: &[u32],
        _: &[i32],
        _: &[f64],
    ) -> CallResult {
        none(vrs)
    }
    fn get_real_output_derivatives(
        &mut self,
        _: &Context,
        vrs: &[u32],
        _: &[i32],
        _: &mut [f64],
    ) -> CallResult {
        none(vrs)
    }
    /// Discards a step when u is huge (the model's domain ends there).
    fn do_step(&mut self, _: &Context, _: f64, _: f64) -> CallResult {
        if self.u.abs() > 1e6 {
            return Err(Failure::discard("fmi2DoStep: u is outside the domain"));
        }
        self.steps += 1;
        Ok(Status::Ok)
    }

    type Payload = Doubler;
    fn payload(&self) -> Doubler {
        *self
    }
    fn restored(&self, payload: &Doubler, _: &Context) -> Result<Self, String> {
        if payload.u.is_finite() {
            Ok(*payload)
        } else {
            Err(format!("u = {} must be finite", payload.u))
        }
    }
}

fn none(vrs: &[u32]) -> CallResult {
    if vrs.is_empty() {
        Ok(Status::Ok)
    } else {
        Err(Failure::error("no such variables"))
    }
}

/// The log lines an instance sent: (status, message).
pub type Log = std::sync::Arc<std::sync::Mutex<Vec<(Status, String)>>>;

/// An instance of the test model whose log lines are collected.
pub fn instance(interface: super::InterfaceType) -> (super::Instance<Doubler>, Log) {
    let log = Log::default();
    let sink = log.clone();
    let instance = super::Instance::new(
        "test",
        interface,
        false,
        Box::new(move |status, _, message| sink.lock().unwrap().push((status, message.into()))),
    );
    (instance, log)
}

impl Payload for Doubler {
    const MAGIC: [u8; 8] = *b"DOUBLER!";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        io.f64("u", 0, &mut self.u);
        let mut steps = self.steps as i32;
        io.i32("steps", 0, &mut steps);
        self.steps = steps as u32;
    }
}
