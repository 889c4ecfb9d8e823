//! GaitPlayback as a model of the FMI layer: the record is read at
//! fmi2Instantiate from `resources/trial.csv`, every output is the record
//! at the FMU's time (after a step: the step's end), and
//! fmi2GetRealOutputDerivatives gives the interpolant's first and second
//! derivatives for masters that extrapolate between communication points.

use super::variables::{self as table, INTERPOLATION_VR, TABLE};
use super::{Interpolation, Record};
use fmi_layer::model::{Capabilities, Context, Model};
use fmi_layer::saved_state::{FieldIo, Payload};
use fmi_layer::status::{CallResult, Status};
use fmi_layer::variables::VariableTable;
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

fn codes() -> String {
    table::CHOICES[0].codes()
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

/// The playback writes what it has: the record at the time, its output
/// derivatives, the interpolation code. The layer checks every call against
/// its table (value references, types, the fixed parameter's phase, the
/// orders of the output derivatives) and refuses what it lacks (inputs,
/// Model Exchange, directional derivatives).
impl Model for GaitPlayback {
    const VARIABLES: VariableTable = TABLE;
    const CAPABILITIES: Capabilities = CAPABILITIES;
    fn guid() -> &'static str {
        table::guid()
    }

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

    /// Every Real is a played signal (checked by the layer).
    fn get_real(&mut self, ctx: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult {
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.record.at(vr as usize, ctx.time, self.interpolation)[0];
        }
        Ok(Status::Ok)
    }

    /// The one Integer is `interpolation` (checked by the layer).
    fn get_integer(&mut self, _: &Context, vrs: &[u32], values: &mut [i32]) -> CallResult {
        debug_assert!(vrs.iter().all(|&vr| vr == INTERPOLATION_VR));
        values[..vrs.len()].fill(self.interpolation.code());
        Ok(Status::Ok)
    }

    fn set_integer(&mut self, _: &Context, vrs: &[u32], values: &[i32]) -> CallResult {
        let mut chosen = self.interpolation;
        for &code in &values[..vrs.len()] {
            chosen = Interpolation::from_code(code).ok_or_else(|| {
                TABLE.not_a_code(&table::VARIABLES[INTERPOLATION_VR as usize], code)
            })?;
        }
        self.interpolation = chosen;
        Ok(Status::Ok)
    }

    fn get_real_output_derivatives(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> CallResult {
        for ((v, &vr), &order) in values.iter_mut().zip(vrs).zip(orders) {
            *v = self.record.at(vr as usize, ctx.time, self.interpolation)[order as usize];
        }
        Ok(Status::Ok)
    }

    /// The outputs are the record at the FMU's time, which the layer moves
    /// to the step's end: nothing to do (the default).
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
    use fmi_layer::instance::{InterfaceType, interface_refusal};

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
