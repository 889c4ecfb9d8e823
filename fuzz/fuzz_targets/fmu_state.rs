//! A serialized FMU state of any of the five models, FMI 2.0 or 3.0,
//! Co-Simulation or Model Exchange (the first byte picks): read back as
//! fmi2DeSerializeFMUstate/fmi3DeserializeFMUState does, it is refused or
//! restored, and a restored instance serializes to the same bytes, answers
//! its gets, steps and serializes again without a panic.
//!
//! With the first option bit set the state's checksum is rewritten over the
//! mutated bytes first (`saved_state::reseal`): most mutations otherwise
//! stop at the checksum, and the forged fields would never reach the
//! checks that every field passes as the call that sets it would.
#![no_main]

use libfuzzer_sys::fuzz_target;
use transfemoral_knee::fmi::instance::{FmiVersion, Function, InterfaceType};
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::fmi::saved_state::reseal;
use transfemoral_knee_fuzz::{for_model, instance_of, pick, real_references};

fn exercise<M: Model>(version: FmiVersion, interface: InterfaceType, bytes: &[u8]) {
    let Some(mut inst) = instance_of::<M>(version, interface) else {
        return;
    };
    let Ok(saved) = inst.deserialize(bytes) else {
        return;
    };
    if inst.set_fmu_state(&saved).is_err() {
        return;
    }
    let restored = inst.get_fmu_state();
    let bytes_again = inst.serialize(&restored);
    assert_eq!(
        bytes_again, bytes,
        "a restored state serializes to other bytes"
    );
    let reals = real_references::<M>();
    let mut values = vec![0.0; reals.len()];
    let _ = inst.get_real(&reals, &mut values);
    if inst.may_call(Function::DoStep) {
        let _ = inst.do_step(inst.time(), 1e-3);
    }
    let again = inst.get_fmu_state();
    let _ = inst.serialize(&again);
}

fuzz_target!(|data: &[u8]| {
    let Some((&byte, bytes)) = data.split_first() else {
        return;
    };
    let (version, interface, model, options) = pick(byte);
    let mut bytes = bytes.to_vec();
    if options & 1 == 1 {
        reseal(&mut bytes);
    }
    let bytes = bytes.as_slice();
    for_model!(model, exercise(version, interface, bytes));
});
