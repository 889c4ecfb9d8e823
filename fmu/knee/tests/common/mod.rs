//! Helpers shared by the tests that drive the exported C functions.
#![allow(dead_code)] // each test binary uses a subset

use std::ffi::CString;
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::variables::{self, KneeVariable};
use transfemoral_knee_fmu::*;

/// Callbacks without a logger or memory functions.
pub(crate) fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

/// A new instance (`kind`: 0 Model Exchange, 1 Co-Simulation); panics if refused.
pub(crate) fn instantiate(name: &str, kind: fmi2Type) -> fmi2Component {
    let name = CString::new(name).unwrap();
    let guid = CString::new(variables::guid()).unwrap();
    // SAFETY: valid strings and callbacks; the FMU copies what it keeps.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            kind,
            guid.as_ptr(),
            null(),
            &callbacks(),
            0,
            0,
        )
    };
    assert!(!c.is_null(), "fmi2Instantiate refused");
    c
}

/// Setup, enter and exit initialization, with the enumeration values given
/// (value reference, item) set in initialization mode.
pub(crate) fn initialize(c: fmi2Component, enumerations: &[(fmi2ValueReference, fmi2Integer)]) {
    // SAFETY: a live instance and values of the stated lengths.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        for (vr, value) in enumerations {
            assert_eq!(fmi2SetInteger(c, vr, 1, value), 0);
        }
        assert_eq!(fmi2ExitInitializationMode(c), 0);
    }
}

/// The value reference of a variable by name.
pub(crate) fn vr(name: &str) -> fmi2ValueReference {
    variables::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference()
}

/// The value references of the model inputs, in model order.
pub(crate) fn input_vrs() -> Vec<fmi2ValueReference> {
    (0..transfemoral_knee::Inputs::COUNT)
        .map(variables::input_value_reference)
        .collect()
}

#[path = "../../../../tests/support/proptest_config.rs"]
mod proptest_settings;
#[allow(unused_imports)] // each test binary uses a subset
pub(crate) use proptest_settings::proptest_config;
