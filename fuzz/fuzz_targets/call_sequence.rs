//! Call sequences on any of the five models, FMI 2.0 or 3.0, either
//! interface, FMI 3.0's Event Mode and early return in Co-Simulation
//! included: each byte pair is one call with an argument, made only where
//! the state table allows it (as the exports do; an illegal call never
//! reaches the instance). No call panics, and every state the sequence
//! reaches serializes and reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use transfemoral_knee::fmi::instance::{FmiVersion, Function, InterfaceType};
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee_fuzz::{for_model, instance_of, pick, real_references};

fn value(byte: u8) -> f64 {
    // Ordinary values, the stops' neighbourhood, and the awkward ones.
    const SPECIAL: [f64; 8] = [
        0.0,
        -0.0,
        1e-12,
        -1e-12,
        f64::NAN,
        f64::INFINITY,
        1e300,
        -2.4,
    ];
    if byte < 8 {
        SPECIAL[byte as usize]
    } else {
        (f64::from(byte) - 128.0) / 32.0
    }
}

fn run<M: Model>(version: FmiVersion, interface: InterfaceType, options: u8, ops: &[u8]) {
    let configured = || {
        instance_of::<M>(version, interface).map(|i| {
            i.allowing_early_return(version == FmiVersion::Fmi3 && options & 1 != 0)
                .using_event_mode(version == FmiVersion::Fmi3 && options & 2 != 0)
        })
    };
    // The instance called, and a fresh one, as an importer instantiated
    // it, that every state reached must read back into.
    let (Some(mut inst), Some(fresh)) = (configured(), configured()) else {
        return;
    };
    let reals = real_references::<M>();
    let mut out = vec![0.0; reals.len()];
    let mut saved = None;
    for pair in ops.chunks_exact(2) {
        let (op, arg) = (pair[0], pair[1]);
        let allowed = |f| inst.may_call(f);
        match op % 14 {
            0 if allowed(Function::SetReal) && !reals.is_empty() => {
                let vr = reals[arg as usize % reals.len()];
                let _ = inst.set_real(&[vr], &[value(arg.rotate_left(3))]);
            }
            1 if allowed(Function::GetReal) => drop(inst.get_real(&reals, &mut out)),
            2 if allowed(Function::EnterInitializationMode) => {
                let _ = inst.setup_experiment(None, 0.0, None);
                let _ = inst.enter_initialization_mode();
            }
            3 if allowed(Function::ExitInitializationMode) => drop(inst.exit_initialization_mode()),
            4 if allowed(Function::DoStep) => {
                drop(inst.do_step(inst.time(), 1e-4 * f64::from(arg.max(1))))
            }
            5 if allowed(Function::EnterEventModeCoSimulation) => {
                drop(inst.enter_event_mode_co_simulation())
            }
            6 if allowed(Function::UpdateDiscreteStatesCoSimulation) => {
                drop(inst.update_discrete_states_co_simulation())
            }
            7 if allowed(Function::EnterStepMode) => drop(inst.enter_step_mode()),
            8 if allowed(Function::EnterEventMode) => drop(inst.enter_event_mode()),
            9 if allowed(Function::NewDiscreteStates) => drop(inst.new_discrete_states()),
            10 if allowed(Function::EnterContinuousTimeMode) => {
                drop(inst.enter_continuous_time_mode())
            }
            11 if allowed(Function::SetTime) => {
                drop(inst.set_time(inst.time() + 1e-3 * f64::from(arg)))
            }
            12 if allowed(Function::GetFMUstate) => saved = Some(inst.get_fmu_state()),
            13 if allowed(Function::SetFMUstate) => {
                if let Some(s) = &saved {
                    let _ = inst.set_fmu_state(s);
                }
            }
            _ if arg == 0xff && allowed(Function::Reset) => drop(inst.reset()),
            _ if arg == 0xfe && allowed(Function::Terminate) => drop(inst.terminate()),
            _ => {}
        }
        // Every reachable state reads back into a fresh instance.
        let bytes = inst.serialize(&inst.get_fmu_state());
        assert!(
            fresh.deserialize(&bytes).is_ok(),
            "the instance's own state did not read back"
        );
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&byte, ops)) = data.split_first() else {
        return;
    };
    let (version, interface, model, options) = pick(byte);
    for_model!(model, run(version, interface, options, ops));
});
