//! GaitPlayback as a model of the FMI layer: the record is read at
//! fmi2Instantiate from `resources/trial.csv`, every output is the record
//! at the FMU's time (after a step: the step's end), and
//! fmi2GetRealOutputDerivatives gives the interpolant's first and second
//! derivatives for masters that extrapolate between communication points.

use super::variables::{self as table, INTERPOLATION_CODES, INTERPOLATION_VR, SIGNALS};
use super::{Interpolation, Record};
use crate::fmi::instance::{CallResult, Failure, Function, ModelState, Status};
use crate::fmi::model::{Capabilities, Context, Model};
use crate::fmi::saved_state::{FieldIo, Payload};
use std::path::Path;
use std::sync::Arc;

/// A playback instance: the record (shared by copies such as saved FMU
/// states) and the interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitPlayback {
    pub record: Arc<Record>,
    pub interpolation: Interpolation,
}

const CAPABILITIES: Capabilities = Capabilities {
    model_exchange: false,
    max_output_derivative_order: 2,
    max_input_derivative_order: 0,
    can_interpolate_inputs: false,
    can_handle_variable_communication_step_size: true,
    provides_directional_derivative: false,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    can_not_use_memory_management_functions: true,
    completed_integrator_step_not_needed: true,
};

/// The saved-state payload: the interpolation code.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlaybackPayload {
    pub interpolation: i32,
}

impl Payload for PlaybackPayload {
    const MAGIC: [u8; 8] = *b"GAITPLAY";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        io.i32("interpolation", 0, &mut self.interpolation);
    }
}

fn name_of(vr: u32) -> String {
    match SIGNALS.get(vr as usize) {
        Some(s) => s.name.to_owned(),
        None if vr == INTERPOLATION_VR => "interpolation".into(),
        None => format!("value reference {vr}"),
    }
}

fn unknown(f: Function, vr: u32) -> Failure {
    Failure::error(format!(
        "{}: value reference {vr} is not a variable of GaitPlayback (0 to {INTERPOLATION_VR})",
        f.name()
    ))
}

fn codes() -> String {
    INTERPOLATION_CODES
        .iter()
        .enumerate()
        .map(|(i, (name, _))| format!("{} = {name}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

impl GaitPlayback {
    /// A playback of `record` with the start interpolation.
    pub fn of(record: Record) -> Self {
        GaitPlayback {
            record: Arc::new(record),
            interpolation: Interpolation::from_code(table::INTERPOLATION_START).expect("a code"),
        }
    }
}

impl Model for GaitPlayback {
    fn guid() -> &'static str {
        table::guid()
    }
    const CAPABILITIES: Capabilities = CAPABILITIES;

    fn instantiate(resources: Option<&Path>) -> Result<Self, String> {
        let dir = resources.ok_or_else(|| {
            "fmuResourceLocation is not a file URI of the FMU's resources folder, where GaitPlayback reads its record (trial.csv)".to_owned()
        })?;
        let record = Record::read(&dir.join(table::RECORD_FILE))?;
        Ok(GaitPlayback::of(record))
    }

    fn reset(&mut self) {
        self.interpolation = Interpolation::from_code(table::INTERPOLATION_START).expect("a code");
    }

    fn enter_initialization(&mut self, _: &Context) {}

    fn exit_initialization(&mut self, _: &Context) -> CallResult<()> {
        Ok(())
    }

    fn get_real(&mut self, ctx: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult {
        let f = Function::GetReal;
        for &vr in vrs {
            if vr as usize >= SIGNALS.len() {
                return Err(if vr == INTERPOLATION_VR {
                    Failure::error(format!(
                        "{}: interpolation is an Integer: read it with fmi2GetInteger",
                        f.name()
                    ))
                } else {
                    unknown(f, vr)
                });
            }
        }
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.record.at(vr as usize, ctx.time, self.interpolation)[0];
        }
        Ok(Status::Ok)
    }

    fn set_real(&mut self, _: &Context, vrs: &[u32], _: &[f64]) -> CallResult {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) if (vr as usize) < SIGNALS.len() => Err(Failure::error(format!(
                "fmi2SetReal: {} is an output of GaitPlayback (it has no Real inputs or parameters); nothing was set",
                name_of(vr)
            ))),
            Some(&vr) if vr == INTERPOLATION_VR => Err(Failure::error(
                "fmi2SetReal: interpolation is an Integer: set it with fmi2SetInteger; nothing was set",
            )),
            Some(&vr) => Err(unknown(Function::SetReal, vr)),
        }
    }

    fn get_integer(&mut self, _: &Context, vrs: &[u32], values: &mut [i32]) -> CallResult {
        for &vr in vrs {
            if vr != INTERPOLATION_VR {
                return Err(if (vr as usize) < SIGNALS.len() {
                    Failure::error(format!(
                        "fmi2GetInteger: {} is a Real: read it with fmi2GetReal",
                        name_of(vr)
                    ))
                } else {
                    unknown(Function::GetInteger, vr)
                });
            }
        }
        values.fill(self.interpolation.code());
        Ok(Status::Ok)
    }

    fn set_integer(&mut self, ctx: &Context, vrs: &[u32], values: &[i32]) -> CallResult {
        let f = Function::SetInteger;
        let mut chosen = self.interpolation;
        for (&vr, &code) in vrs.iter().zip(values) {
            if vr != INTERPOLATION_VR {
                return Err(if (vr as usize) < SIGNALS.len() {
                    Failure::error(format!(
                        "{}: {} is a Real output; nothing was set",
                        f.name(),
                        name_of(vr)
                    ))
                } else {
                    unknown(f, vr)
                });
            }
            if !matches!(
                ctx.state,
                ModelState::Instantiated | ModelState::InitializationMode
            ) {
                return Err(Failure::error(format!(
                    "{}: interpolation is a fixed parameter: it can be set before fmi2ExitInitializationMode only; it stays {}",
                    f.name(),
                    self.interpolation.code()
                )));
            }
            chosen = Interpolation::from_code(code).ok_or_else(|| {
                Failure::error(format!(
                    "{}: interpolation = {code} rejected: not a code ({}); it stays {}",
                    f.name(),
                    codes(),
                    self.interpolation.code()
                ))
            })?;
        }
        self.interpolation = chosen;
        Ok(Status::Ok)
    }

    fn access_other(&mut self, _: &Context, f: Function, vrs: &[u32]) -> CallResult {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => Err(Failure::error(format!(
                "{}: GaitPlayback has no variables of that type ({} is not one)",
                f.name(),
                name_of(vr)
            ))),
        }
    }

    fn directional_derivative(
        &mut self,
        _: &Context,
        _: &[u32],
        _: &[u32],
        _: &[f64],
        _: &mut [f64],
    ) -> CallResult {
        Err(Failure::error(
            "fmi2GetDirectionalDerivative: GaitPlayback has no inputs (providesDirectionalDerivative is false)",
        ))
    }

    fn set_real_input_derivatives(
        &mut self,
        _: &Context,
        vrs: &[u32],
        _: &[i32],
        _: &[f64],
    ) -> CallResult {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => Err(Failure::error(format!(
                "fmi2SetRealInputDerivatives: GaitPlayback has no inputs ({} is not one)",
                name_of(vr)
            ))),
        }
    }

    fn get_real_output_derivatives(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> CallResult {
        let f = Function::GetRealOutputDerivatives;
        for (&vr, &order) in vrs.iter().zip(orders) {
            if vr as usize >= SIGNALS.len() {
                return Err(unknown(f, vr));
            }
            if !(1..=2).contains(&order) {
                return Err(Failure::error(format!(
                    "{}: order {order} of {}: the orders are 1 and 2 (maxOutputDerivativeOrder = 2)",
                    f.name(),
                    name_of(vr)
                )));
            }
        }
        for ((v, &vr), &order) in values.iter_mut().zip(vrs).zip(orders) {
            *v = self.record.at(vr as usize, ctx.time, self.interpolation)[order as usize];
        }
        Ok(Status::Ok)
    }

    fn do_step(&mut self, _: &Context, _: f64, _: f64) -> CallResult {
        // The outputs are the record at the FMU's time, which the layer
        // moves to the step's end.
        Ok(Status::Ok)
    }

    type Payload = PlaybackPayload;

    fn payload(&self) -> PlaybackPayload {
        PlaybackPayload {
            interpolation: self.interpolation.code(),
        }
    }

    fn restored(&self, payload: &PlaybackPayload, _: &Context) -> Result<Self, String> {
        let interpolation = Interpolation::from_code(payload.interpolation).ok_or_else(|| {
            format!(
                "interpolation = {} is not a code ({})",
                payload.interpolation,
                codes()
            )
        })?;
        Ok(GaitPlayback {
            record: self.record.clone(),
            interpolation,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::GaitPlayback;
    use crate::fmi::instance::{InterfaceType, interface_refusal};

    /// The playback is Co-Simulation only: the layer refuses it as Model
    /// Exchange and says how to instantiate it instead.
    #[test]
    fn model_exchange_is_refused_with_what_to_do() {
        let why = interface_refusal::<GaitPlayback>(InterfaceType::ModelExchange).expect("refused");
        assert!(
            why.contains("Co-Simulation only")
                && why.contains("instantiate it as fmi2CoSimulation")
        );
        assert_eq!(
            interface_refusal::<GaitPlayback>(InterfaceType::CoSimulation),
            None
        );
    }
}
