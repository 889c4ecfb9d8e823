//! The knee's payload in a serialized FMU state ([`fmi_layer::saved_state`]):
//! its fields in byte order, and the validation that reads back only what
//! a run could have saved — each field passes the check of the call that
//! sets it (the variable table's ranges, the codes of the choice parameters, the
//! interface's derivative sources), and the parameters fit together after
//! initialization.

use super::dispatch::{self, REAL_SETTERS};
use super::variables::{CHOICE_COUNT, Storage, VARIABLES};
use super::{History, Knee, derivative_source};
use fmi_layer::instance::InterfaceType;
use fmi_layer::model::{Context, Phase};
use fmi_layer::saved_state::{FieldIo, Payload};
use knee_model::{Inputs, parameter_index};

/// The knee's fields as stored.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KneePayload {
    pub inputs: [f64; Inputs::COUNT],
    pub input_derivatives: [[f64; 2]; Inputs::COUNT],
    pub parameters: [f64; parameter_index::COUNT],
    /// Codes of friction_model, derivative_source and grf_point.
    pub choices: [i32; CHOICE_COUNT],
    pub history_len: u8,
    pub history_time: [f64; 2],
    pub history_theta: [[f64; 2]; 2],
    pub history_current_time: f64,
}

impl Payload for KneePayload {
    const MAGIC: [u8; 8] = *b"TFKNEEST";
    /// Version 2 added the time of the current θ sample; version 3 the
    /// inputs cop_dx, cop_dy and the parameter grf_point.
    const FORMAT_VERSION: u32 = 3;

    /// Every field, in byte order.
    fn visit(&mut self, io: &mut impl FieldIo) {
        for (i, v) in self.inputs.iter_mut().enumerate() {
            io.f64("inputs", i, v);
        }
        for (i, v) in self.input_derivatives.iter_mut().flatten().enumerate() {
            io.f64("input_derivatives", i, v);
        }
        for (i, v) in self.parameters.iter_mut().enumerate() {
            io.f64("parameters", i, v);
        }
        for (i, v) in self.choices.iter_mut().enumerate() {
            io.i32("choices", i, v);
        }
        io.u8("history.len", 0, &mut self.history_len);
        for (i, v) in self.history_time.iter_mut().enumerate() {
            io.f64("history.time", i, v);
        }
        for (i, v) in self.history_theta.iter_mut().flatten().enumerate() {
            io.f64("history.theta", i, v);
        }
        io.f64("history.current_time", 0, &mut self.history_current_time);
    }
}

impl KneePayload {
    pub fn of(knee: &Knee) -> Self {
        KneePayload {
            inputs: knee.inputs,
            input_derivatives: knee.input_derivatives,
            parameters: knee.parameters,
            choices: knee.choice_codes(),
            history_len: knee.history.len as u8,
            history_time: knee.history.time,
            history_theta: knee.history.theta,
            history_current_time: knee.history.current_time,
        }
    }

    /// The knee of this payload, or why no run could have saved it.
    pub fn validated(&self, ctx: &Context) -> Result<Knee, String> {
        let interface = ctx.interface;
        // Inputs and real parameters: the ranges fmi2SetReal applies.
        let setters = &REAL_SETTERS[dispatch::BEFORE_INITIALIZED];
        for (vr, v) in VARIABLES.iter().enumerate() {
            let value = match v.storage {
                Storage::Input(i) => self.inputs[i],
                Storage::Parameter(i) => self.parameters[i],
                _ => continue,
            };
            if !setters.accepts(vr as u32, value) {
                let r = v.real().expect("inputs and parameters are real");
                return Err(format!(
                    "{} = {value:?} is outside {} or not finite",
                    v.name,
                    r.range()
                ));
            }
        }
        for (i, pair) in self.input_derivatives.iter().enumerate() {
            if pair.iter().any(|d| !d.is_finite()) {
                return Err(format!(
                    "the derivatives of {} = {pair:?} must be finite",
                    Inputs::NAMES[i]
                ));
            }
            if !ctx.sets_input_derivatives() && pair.iter().any(|d| *d != 0.0) {
                return Err(format!(
                    "input derivatives of {} = {pair:?}, which an {} {} instance cannot be given (a state saved by an FMI 2.0 Co-Simulation instance)",
                    Inputs::NAMES[i],
                    ctx.version.name(),
                    interface.name()
                ));
            }
        }
        // The choices: the codes fmi2SetInteger accepts.
        let mut knee = Knee::new();
        for (i, &code) in self.choices.iter().enumerate() {
            if !knee.set_choice(i, code) {
                return Err(format!(
                    "choice codes {:?} are not codes of friction_model, derivative_source and grf_point",
                    self.choices
                ));
            }
        }
        if let Some(why) = derivative_source::source_unavailable(ctx, knee.derivative_source) {
            return Err(why);
        }
        let history = History {
            len: self.history_len as usize,
            time: self.history_time,
            theta: self.history_theta,
            current_time: self.history_current_time,
        };
        // Model Exchange never differentiates, and its time may be set back;
        // before initialization fmi2SetupExperiment may move the time back.
        let why = match interface {
            InterfaceType::CoSimulation => {
                history.invalid_reason((ctx.phase != Phase::Instantiated).then_some(ctx.time))
            }
            InterfaceType::ModelExchange => history.invalid_reason(None).or_else(|| {
                (history.len != 0).then(|| "θ samples in a Model Exchange state".into())
            }),
        };
        if let Some(why) = why {
            return Err(why);
        }
        knee.inputs = self.inputs;
        knee.parameters = self.parameters;
        knee.history = history;
        knee.set_input_derivatives(self.input_derivatives);
        if !ctx.phase.parameters_settable() {
            let params = knee.stored_params();
            params
                .validate()
                .map_err(|e| format!("invalid parameters: {e}"))?;
            knee.use_params(params);
        }
        Ok(knee)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_layer::model::Model;
    use fmi_layer::saved_state::{self, CHECKSUM_LEN, RawState, layout, serialized_len};

    #[test]
    fn the_layout_covers_the_declared_length_without_gaps() {
        let fields = layout::<KneePayload>();
        let last = fields.last().unwrap();
        assert_eq!(
            last.offset + last.width + CHECKSUM_LEN,
            serialized_len::<KneePayload>()
        );
        for pair in fields.windows(2) {
            assert_eq!(pair[0].offset + pair[0].width, pair[1].offset);
        }
        // version 3 of the format: version 2 (490 bytes, unchanged when the
        // FMI layer became generic) with two more inputs, their derivatives
        // and one more enumeration: 490 + 2 × 3 × 8 + 4
        assert_eq!(serialized_len::<KneePayload>(), 542);
    }

    #[test]
    fn fields_round_trip_bit_for_bit() {
        let mut raw = RawState::<KneePayload> {
            magic: Knee::STATE_MAGIC,
            version: Knee::STATE_FORMAT_VERSION,
            ..RawState::default()
        };
        raw.time = 1.25;
        raw.payload.inputs[3] = -0.0;
        raw.payload.input_derivatives[10][1] = f64::MIN_POSITIVE;
        raw.payload.history_current_time = 7.0;
        raw.last_step = 2;
        let bytes = saved_state::to_bytes::<KneePayload>(raw);
        let back = saved_state::from_bytes::<KneePayload>(&bytes).unwrap();
        assert_eq!(saved_state::to_bytes::<KneePayload>(back), bytes);
        assert_eq!(back.payload.inputs[3].to_bits(), (-0.0f64).to_bits());
        let mut damaged = bytes.clone();
        damaged[40] ^= 4;
        assert!(
            saved_state::from_bytes::<KneePayload>(&damaged)
                .unwrap_err()
                .contains("checksum")
        );
    }
}
