//! Misuse from Rust through the exported C functions: the standard statuses,
//! and an instance that stays usable after every rejected call.

mod common;

use std::ffi::CString;
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::variables;
use transfemoral_knee_fmu::*;

const OK: fmi2Status = 0;
const DISCARD: fmi2Status = 2;
const ERROR: fmi2Status = 3;

use common::vr;

struct Cs {
    c: fmi2Component,
}

impl Cs {
    fn new(kind: fmi2Type) -> Cs {
        Cs {
            c: common::instantiate("rust-test", kind),
        }
    }

    fn initialized(kind: fmi2Type) -> Cs {
        let cs = Cs::new(kind);
        common::initialize(cs.c, &[]);
        cs
    }

    fn set(&self, names: &[&str], values: &[f64]) -> fmi2Status {
        let vrs: Vec<_> = names.iter().map(|n| vr(n)).collect();
        // SAFETY: arrays of the stated length.
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    fn get(&self, name: &str) -> f64 {
        let mut v = 0.0;
        // SAFETY: arrays of length 1.
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut v) }, OK);
        v
    }
}

impl Drop for Cs {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

/// The statuses; what each refusal logs is checked with a logger in
/// `tests/python/test_fmu_misuse.py::test_refused_instantiation_says_why`
/// (the importer's logger is a C variadic function, which stable Rust cannot
/// define).
#[test]
fn instantiate_refuses_bad_arguments() {
    let name = CString::new("x").unwrap();
    let guid = CString::new(variables::guid()).unwrap();
    let wrong = CString::new("{not-the-guid}").unwrap();
    let callbacks = common::callbacks();
    // SAFETY: pointers are valid or NULL, as each case states.
    unsafe {
        assert!(
            fmi2Instantiate(name.as_ptr(), 1, wrong.as_ptr(), null(), &callbacks, 0, 0).is_null()
        );
        assert!(fmi2Instantiate(name.as_ptr(), 1, null(), null(), &callbacks, 0, 0).is_null());
        assert!(fmi2Instantiate(null(), 1, guid.as_ptr(), null(), &callbacks, 0, 0).is_null());
        assert!(
            fmi2Instantiate(name.as_ptr(), 7, guid.as_ptr(), null(), &callbacks, 0, 0).is_null()
        );
        assert!(fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0).is_null());
        fmi2FreeInstance(null_mut()); // a no-op
    }
}

#[test]
fn co_simulation_outputs_are_the_model_outputs() {
    let cs = Cs::initialized(1);
    let x = [
        0.3, -0.2, 1.5, -2.0, 10.0, -12.0, 0.5, -0.7, 0.4, 150.0, 600.0, 0.05, -0.4,
    ];
    assert_eq!(cs.set(&transfemoral_knee::Inputs::NAMES, &x), OK);
    let expected = transfemoral_knee::Params::default()
        .evaluate(&transfemoral_knee::Inputs::from_array(x))
        .unwrap();
    assert_eq!(cs.get("tau2"), expected.tau2);
    assert_eq!(cs.get("tau_hip"), expected.tau_hip);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2DoStep(cs.c, 0.0, 0.01, 1) }, OK);
}

#[test]
fn rejected_calls_leave_the_instance_usable() {
    let cs = Cs::new(1);
    // SAFETY: each call passes the pointers it describes (some deliberately NULL).
    unsafe {
        assert_eq!(fmi2DoStep(cs.c, 0.0, 0.1, 1), ERROR); // before initialization
        assert_eq!(fmi2ExitInitializationMode(cs.c), ERROR);
        assert_eq!(fmi2SetupExperiment(cs.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(cs.c), OK);
        assert_eq!(fmi2ExitInitializationMode(cs.c), OK);
        let mut v = [0.0; 2];
        assert_eq!(fmi2GetReal(cs.c, null(), 2, v.as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetReal(cs.c, &vr("tau2"), 1, null_mut()), ERROR);
        assert_eq!(fmi2GetReal(cs.c, &9999, 1, v.as_mut_ptr()), ERROR);
        assert_eq!(fmi2SetTime(cs.c, 1.0), ERROR); // a Model Exchange function
        assert_eq!(fmi2DoStep(cs.c, 0.0, -1.0, 1), ERROR);
        assert_eq!(fmi2DoStep(cs.c, f64::NAN, 0.1, 1), ERROR);
        assert_eq!(fmi2GetFMUstate(cs.c, null_mut()), ERROR);
        assert_eq!(fmi2SetFMUstate(cs.c, null_mut()), ERROR);
        let mut size = 0usize;
        assert_eq!(
            fmi2SerializedFMUstateSize(cs.c, null_mut(), &mut size),
            ERROR
        );
    }
    assert_eq!(cs.set(&["theta1"], &[f64::NAN]), ERROR);
    assert_eq!(cs.set(&["m2"], &[4.0]), ERROR); // fixed parameter after initialization
    assert_eq!(cs.set(&["tau1"], &[1.0]), ERROR); // an output
    assert_eq!(cs.set(&["beta2"], &[-1.0]), ERROR); // below min
    assert_eq!(cs.get("theta1"), 0.0);
    assert_eq!(cs.get("m2"), 3.46);
    assert_eq!(cs.get("beta2"), 0.3);
    assert_eq!(cs.set(&["theta1"], &[0.2]), OK);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2DoStep(cs.c, 0.0, 0.01, 1) }, OK);
}

#[test]
fn overflow_is_a_discard_and_a_saved_state_recovers() {
    let cs = Cs::initialized(1);
    let mut state: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and a state pointer owned by this test.
    unsafe {
        assert_eq!(fmi2GetFMUstate(cs.c, &mut state), OK);
        assert_eq!(cs.set(&["theta1", "omega1"], &[1.0, 1e200]), OK);
        assert_eq!(fmi2DoStep(cs.c, 0.0, 0.01, 1), DISCARD);
        assert_eq!(fmi2DoStep(cs.c, 0.0, 0.01, 1), ERROR); // step failed: restore first
        assert_eq!(fmi2SetFMUstate(cs.c, state), OK);
        assert_eq!(fmi2DoStep(cs.c, 0.0, 0.01, 1), OK);
        assert_eq!(fmi2FreeFMUstate(cs.c, &mut state), OK);
        assert!(state.is_null());
    }
}

#[test]
fn model_exchange_has_no_states() {
    let me = Cs::initialized(0);
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 1,
        nominalsOfContinuousStatesChanged: 1,
        valuesOfContinuousStatesChanged: 1,
        nextEventTimeDefined: 1,
        nextEventTime: 1.0,
    };
    // SAFETY: a live instance and valid out-pointers.
    unsafe {
        assert_eq!(fmi2NewDiscreteStates(me.c, &mut info), OK);
        assert_eq!(info.newDiscreteStatesNeeded + info.nextEventTimeDefined, 0);
        assert_eq!(fmi2EnterContinuousTimeMode(me.c), OK);
        assert_eq!(fmi2SetTime(me.c, 0.5), OK);
        assert_eq!(fmi2GetDerivatives(me.c, null_mut(), 0), OK);
        let mut x = [0.0];
        assert_eq!(fmi2GetContinuousStates(me.c, x.as_mut_ptr(), 1), ERROR);
        let (mut enter, mut terminate) = (1, 1);
        assert_eq!(
            fmi2CompletedIntegratorStep(me.c, 1, &mut enter, &mut terminate),
            OK
        );
        assert_eq!((enter, terminate), (0, 0));
        assert_eq!(fmi2DoStep(me.c, 0.0, 0.1, 1), ERROR); // a Co-Simulation function
    }
}

#[test]
fn a_step_to_a_non_finite_time_is_refused() {
    // found by tests/fmi_random_sequences.rs: two steps of 1e308 reached t = inf
    let cs = Cs::initialized(1);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2DoStep(cs.c, 0.0, 1e308, 1), OK);
        assert_eq!(fmi2DoStep(cs.c, 1e308, 1e308, 1), ERROR);
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(cs.c, 2, &mut t), OK);
        assert_eq!(t, 1e308);
    }
}
