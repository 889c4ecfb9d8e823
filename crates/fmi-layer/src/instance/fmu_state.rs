//! FMU states (FMI 2.0 section 2.1.8): a copy of the instance's state,
//! restorable into an instance of the same interface, and its serialized
//! form ([`crate::saved_state`]), read back only when every field is
//! one a run could have produced.

use super::{
    CallResult, Failure, FmiVersion, Function, Instance, InterfaceType, ModelState, Status,
    time_tolerance,
};
use crate::model::{Context, Model, Phase};
use crate::saved_state::{self, RawState};

/// An FMU state saved by fmi2GetFMUstate.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedState<M> {
    pub interface: InterfaceType,
    pub state: ModelState,
    pub time: f64,
    pub stop_time: Option<f64>,
    pub last_step: Status,
    pub model: M,
}

impl<M: Model> Instance<M> {
    pub fn get_fmu_state(&self) -> SavedState<M> {
        SavedState {
            interface: self.ctx.interface,
            state: self.state,
            time: self.ctx.time,
            stop_time: self.stop_time,
            last_step: self.last_step,
            model: self.model.clone(),
        }
    }

    pub fn set_fmu_state(&mut self, saved: &SavedState<M>) -> CallResult {
        let f = Function::SetFMUstate.name();
        if saved.interface != self.ctx.interface {
            return Err(Failure::error(format!(
                "{f}: the FMU state was saved by a {} instance and this instance is {}: a state can be restored only into an instance of the interface that saved it",
                saved.interface.name(),
                self.ctx.interface.name()
            )));
        }
        if saved.state == ModelState::Fatal {
            return Err(Failure::error(format!(
                "{f}: the state is of a failed instance"
            )));
        }
        self.set_state(saved.state);
        self.outputs_changed();
        self.ctx.time = saved.time;
        self.stop_time = saved.stop_time;
        self.last_step = saved.last_step;
        self.model = saved.model.clone();
        Ok(Status::Ok)
    }

    /// The length of every serialized state (the format has no variable part).
    pub fn serialized_size(&self) -> usize {
        saved_state::serialized_len::<M::Payload>()
    }

    /// The serialized form ([`crate::saved_state`]).
    pub fn serialize(&self, saved: &SavedState<M>) -> Vec<u8> {
        let mut raw = RawState {
            magic: M::STATE_MAGIC,
            version: M::STATE_FORMAT_VERSION,
            interface: saved.interface as u8,
            state: saved.state as u32,
            time: saved.time,
            has_stop: saved.stop_time.is_some() as u8,
            stop: saved.stop_time.unwrap_or(0.0),
            payload: saved.model.payload(),
            last_step: saved.last_step as u8,
            ..RawState::default()
        };
        raw.guid.copy_from_slice(M::guid().as_bytes());
        saved_state::to_bytes::<M::Payload>(raw)
    }

    /// A serialized state read back: intact (magic, version, length,
    /// checksum), of this FMU and this interface, and every field one that
    /// the calls setting it would have accepted.
    pub fn deserialize(&self, bytes: &[u8]) -> CallResult<SavedState<M>> {
        let f = Function::DeSerializeFMUstate.name();
        let bad = |why: String| {
            Failure::error(format!(
                "{f}: rejected state buffer of {} bytes: {why}",
                bytes.len()
            ))
        };
        let raw = saved_state::from_bytes::<M::Payload>(bytes).map_err(bad)?;
        if raw.guid != M::guid().as_bytes() {
            return Err(bad("saved by an FMU with another GUID".into()));
        }
        let interface = match raw.interface {
            0 => InterfaceType::ModelExchange,
            1 => InterfaceType::CoSimulation,
            other => {
                return Err(bad(format!(
                    "interface code {other} is neither Model Exchange (0) nor Co-Simulation (1)"
                )));
            }
        };
        if interface != self.ctx.interface {
            return Err(bad(format!(
                "saved by a {} instance, this one is {}",
                interface.name(),
                self.ctx.interface.name()
            )));
        }
        let envelope = validated_envelope::<M>(&raw, interface, self.ctx.version).map_err(bad)?;
        if interface == InterfaceType::CoSimulation
            && envelope.state == ModelState::EventMode
            && !self.ctx.event_mode_used
        {
            return Err(bad(
                "saved in Event Mode by an instance with eventModeUsed = true, and this one was instantiated with eventModeUsed = false: restore it into an instance that uses Event Mode".into(),
            ));
        }
        let ctx = Context {
            interface,
            version: self.ctx.version,
            phase: Phase::of(envelope.state),
            time: envelope.time,
            early_return_allowed: self.ctx.early_return_allowed,
            event_mode_used: self.ctx.event_mode_used,
        };
        Ok(SavedState {
            interface,
            state: envelope.state,
            time: envelope.time,
            stop_time: envelope.stop_time,
            last_step: envelope.last_step,
            model: self.model.restored(&raw.payload, &ctx).map_err(bad)?,
        })
    }
}

/// The FMI layer's fields of a saved state.
struct Envelope {
    state: ModelState,
    time: f64,
    stop_time: Option<f64>,
    last_step: Status,
}

/// The FMI layer's fields of a deserialized state, or why no run could have
/// saved them: a state of the interface's state machine (Error and Fatal are
/// never saved), a finite time, a stop time as fmi2SetupExperiment accepts
/// it and not before the time, and a step status that fits the state in
/// the instance's `version` (both versions share the format, but not every
/// state: FMI 3.0 has no StepFailed, and its discarded step stays in Step
/// Mode, which FMI 2.0's never does).
fn validated_envelope<M: Model>(
    raw: &RawState<M::Payload>,
    interface: InterfaceType,
    version: FmiVersion,
) -> Result<Envelope, String> {
    let state = ModelState::from_bits(raw.state)
        .filter(|s| !matches!(s, ModelState::Error | ModelState::Fatal))
        .ok_or_else(|| format!("invalid model state code {}", raw.state))?;
    if version == FmiVersion::Fmi3 && state == ModelState::StepFailed {
        return Err(
            "model state StepFailed: an FMI 2.0 instance saved it after a discarded step, and FMI 3.0 has no such state (its instance stays in Step Mode); restore it into an FMI 2.0 instance"
                .into(),
        );
    }
    if !state.belongs_to(interface, version) {
        return Err(format!(
            "model state {state} is not a state of {}",
            interface.name()
        ));
    }
    if !raw.time.is_finite() {
        return Err(format!("time = {:?} must be finite", raw.time));
    }
    // Model Exchange's time may pass the stop time (fmi2SetTime accepts
    // it); a Co-Simulation step may not.
    let time_within_stop = interface == InterfaceType::ModelExchange
        || raw.time <= raw.stop + time_tolerance(raw.time, raw.stop);
    let stop_time = match raw.has_stop {
        0 if raw.stop.to_bits() == 0 => None,
        1 if raw.stop.is_finite() && time_within_stop => Some(raw.stop),
        0 | 1 => {
            return Err(format!(
                "stopTime = {:?} (defined: {}) with time = {:?}: a defined stop time must be finite (in Co-Simulation not before the time), an undefined one 0",
                raw.stop, raw.has_stop, raw.time
            ));
        }
        other => return Err(format!("stop-time flag {other} is neither 0 nor 1")),
    };
    let last_step = match raw.last_step {
        0 => Status::Ok,
        2 => Status::Discard,
        other => {
            return Err(format!(
                "step status {other} is neither fmi2OK (0) nor fmi2Discard (2)"
            ));
        }
    };
    let consistent = match state {
        ModelState::StepFailed => last_step == Status::Discard,
        ModelState::Terminated => true,
        ModelState::StepComplete if version == FmiVersion::Fmi3 => true,
        _ => last_step == Status::Ok,
    };
    if !consistent {
        return Err(format!(
            "step status {last_step:?} cannot go with model state {state}"
        ));
    }
    Ok(Envelope {
        state,
        time: raw.time,
        stop_time,
        last_step,
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_model::{Doubler, instance};
    use super::*;

    fn stepped(interface: InterfaceType) -> Instance<Doubler> {
        let (mut i, _) = instance(interface);
        i.setup_experiment(None, 0.0, Some(2.0)).unwrap();
        i.enter_initialization_mode().unwrap();
        i.set_real(&[0], &[3.0]).unwrap();
        i.exit_initialization_mode().unwrap();
        i
    }

    #[test]
    fn a_state_restores_the_instance_and_its_model() {
        let mut i = stepped(InterfaceType::CoSimulation);
        let saved = i.get_fmu_state();
        i.do_step(0.0, 0.5).unwrap();
        i.set_real(&[0], &[7.0]).unwrap();
        i.set_fmu_state(&saved).unwrap();
        assert_eq!((i.time(), i.model().u, i.model().steps), (0.0, 3.0, 0));
        let bytes = i.serialize(&saved);
        assert_eq!(bytes.len(), i.serialized_size());
        assert_eq!(i.deserialize(&bytes).unwrap(), saved);
    }

    #[test]
    fn a_state_of_the_other_interface_is_refused_in_both_forms() {
        let me = stepped(InterfaceType::ModelExchange);
        let mut cs = stepped(InterfaceType::CoSimulation);
        let saved = me.get_fmu_state();
        assert!(
            cs.set_fmu_state(&saved)
                .unwrap_err()
                .message
                .contains("interface")
        );
        let bytes = me.serialize(&saved);
        assert!(
            cs.deserialize(&bytes)
                .unwrap_err()
                .message
                .contains("Model Exchange")
        );
        assert_eq!(cs.state(), ModelState::StepComplete);
    }

    #[test]
    fn the_envelope_is_validated_before_the_payload() {
        let i = stepped(InterfaceType::CoSimulation);
        let mut saved = i.get_fmu_state();
        saved.state = ModelState::EventMode; // not a Co-Simulation state
        assert!(i.deserialize(&i.serialize(&saved)).is_err());
        let mut saved = i.get_fmu_state();
        saved.last_step = Status::Discard; // a discarded step needs StepFailed
        assert!(i.deserialize(&i.serialize(&saved)).is_err());
        let mut saved = i.get_fmu_state();
        saved.model.u = f64::NAN; // the model's own check
        assert!(
            i.deserialize(&i.serialize(&saved))
                .unwrap_err()
                .message
                .contains("u = NaN")
        );
    }

    /// FMI 3.0 §4.2.2: after a discarded fmi3DoStep the instance stays in
    /// Step Mode and may go on, so its own state from there reads back; an
    /// FMI 2.0 state in StepFailed, which FMI 3.0 has not, does not.
    #[test]
    fn each_version_reads_back_the_step_states_it_has() {
        let (mut i, _) = instance(InterfaceType::CoSimulation);
        let mut i3 = {
            let (j, _) = instance(InterfaceType::CoSimulation);
            j.in_version(FmiVersion::Fmi3)
        };
        for instance in [&mut i, &mut i3] {
            instance.enter_initialization_mode().unwrap();
            instance.exit_initialization_mode().unwrap();
            instance.set_real(&[0], &[1e7]).unwrap();
            assert_eq!(
                instance.do_step(0.0, 0.5).unwrap_err().status,
                Status::Discard
            );
        }
        assert_eq!(i.state(), ModelState::StepFailed);
        assert_eq!(i3.state(), ModelState::StepComplete);
        let saved3 = i3.get_fmu_state();
        assert_eq!(saved3.last_step, Status::Discard);
        assert_eq!(i3.deserialize(&i3.serialize(&saved3)).unwrap(), saved3);
        let failed2 = i.serialize(&i.get_fmu_state());
        assert_eq!(i.deserialize(&failed2).unwrap(), i.get_fmu_state());
        let why = i3.deserialize(&failed2).unwrap_err().message;
        assert!(
            why.contains("StepFailed") && why.contains("FMI 3.0"),
            "{why}"
        );
        // The FMI 2.0 instance still refuses a Discard in StepComplete.
        assert!(i.deserialize(&i3.serialize(&saved3)).is_err());
    }
}
