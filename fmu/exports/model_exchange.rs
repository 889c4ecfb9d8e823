//! The Model Exchange functions (FMI 2.0 chapter 3): time, modes, the
//! model's continuous states and event indicators, event handling. The
//! module's Safety contract holds here too.

#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)] // the contract of the exports, once

use super::Instance;
use super::boundary::*;
use fmi_layer::abi::*;
use fmi_layer::instance::{Array, Function, Status};
use libc::size_t;

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    call(c, Function::EnterEventMode, Instance::enter_event_mode)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    fmi2eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = Function::NewDiscreteStates;
    call(c, f, |inst| {
        let info = output_ref(f, "fmi2eventInfo", fmi2eventInfo)?;
        let update = inst.new_discrete_states()?;
        let flag = |b: bool| if b { fmi2True } else { fmi2False };
        *info = fmi2EventInfo {
            newDiscreteStatesNeeded: flag(update.new_discrete_states_needed),
            terminateSimulation: flag(update.terminate_simulation),
            nominalsOfContinuousStatesChanged: flag(update.nominals_changed),
            valuesOfContinuousStatesChanged: flag(update.states_changed),
            nextEventTimeDefined: flag(update.next_event_time.is_some()),
            nextEventTime: update.next_event_time.unwrap_or(0.0),
        };
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::EnterContinuousTimeMode,
        Instance::enter_continuous_time_mode,
    )
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::CompletedIntegratorStep;
    call(c, f, |inst| {
        let enter = output_ref(f, "enterEventMode", enterEventMode)?;
        let terminate = output_ref(f, "terminateSimulation", terminateSimulation)?;
        *enter = if inst.completed_integrator_step()? {
            fmi2True
        } else {
            fmi2False
        };
        *terminate = fmi2False;
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    call(c, Function::SetTime, |inst| inst.set_time(time))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::SetContinuousStates;
    call(c, f, |inst| {
        inst.check_size(f, Array::States, nx)?;
        inst.set_continuous_states(input_slice(f, "x[]", x, nx)?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetDerivatives;
    call(c, f, |inst| {
        inst.check_size(f, Array::States, nx)?;
        inst.get_derivatives(output_slice(f, "derivatives[]", derivatives, nx)?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: size_t,
) -> fmi2Status {
    let f = Function::GetEventIndicators;
    call(c, f, |inst| {
        inst.check_size(f, Array::EventIndicators, ni)?;
        inst.get_event_indicators(output_slice(f, "eventIndicators[]", eventIndicators, ni)?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetContinuousStates;
    call(c, f, |inst| {
        inst.check_size(f, Array::States, nx)?;
        inst.get_continuous_states(output_slice(f, "x[]", x, nx)?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetNominalsOfContinuousStates;
    call(c, f, |inst| {
        inst.check_size(f, Array::States, nx)?;
        inst.get_nominals(output_slice(f, "x_nominal[]", x_nominal, nx)?)
    })
}

// The importer-side function types are the exports' own types.
const _: fmi2ComponentFunctionTYPE = fmi2EnterContinuousTimeMode;
const _: fmi2SetTimeTYPE = fmi2SetTime;
