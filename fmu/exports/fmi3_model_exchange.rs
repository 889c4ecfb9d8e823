//! FMI 3.0's event handling and Model Exchange (FMI 3.0 chapter 3): the
//! layer's functions of FMI 2.0 under their FMI 3.0 names and signatures
//! (fmi3UpdateDiscreteStates' flags as out-arguments, the numbers of states
//! and event indicators as functions). The Safety contract of `fmi3.rs`
//! holds here too.

#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)] // the contract of the exports, once

use super::Instance;
use super::boundary::*;
use super::fmi3::{co_simulation, not_provided};
use fmi_layer::abi3::*;
use fmi_layer::instance::{Array, Function, Status};
use libc::size_t;

// ---------------------------------------------------------------------------
// Discrete states (FMI 3.0 section 2.3.6)
// ---------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    not_provided(
        instance,
        "fmi3EvaluateDiscreteStates",
        "this FMU does not provide it (providesEvaluateDiscreteStates is false): its discrete states change in fmi3UpdateDiscreteStates",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    // Model Exchange's, or Co-Simulation's in its Event Mode: the same
    // flags, another line of the state table.
    let cs = co_simulation(instance);
    let f = if cs {
        Function::UpdateDiscreteStatesCoSimulation
    } else {
        Function::NewDiscreteStates
    };
    call(instance, f, |inst| {
        let need_update = output_ref(f, "discreteStatesNeedUpdate", discreteStatesNeedUpdate)?;
        let terminate = output_ref(f, "terminateSimulation", terminateSimulation)?;
        let nominals = output_ref(
            f,
            "nominalsOfContinuousStatesChanged",
            nominalsOfContinuousStatesChanged,
        )?;
        let values = output_ref(
            f,
            "valuesOfContinuousStatesChanged",
            valuesOfContinuousStatesChanged,
        )?;
        let time_defined = output_ref(f, "nextEventTimeDefined", nextEventTimeDefined)?;
        let time = output_ref(f, "nextEventTime", nextEventTime)?;
        let update = if cs {
            inst.update_discrete_states_co_simulation()?
        } else {
            inst.new_discrete_states()?
        };
        *need_update = update.new_discrete_states_needed;
        *terminate = update.terminate_simulation;
        *nominals = update.nominals_changed;
        *values = update.states_changed;
        *time_defined = update.next_event_time.is_some();
        *time = update.next_event_time.unwrap_or(0.0);
        Ok(Status::Ok)
    })
}

// ---------------------------------------------------------------------------
// Model Exchange (FMI 3.0 chapter 3)
// ---------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    call(
        instance,
        Function::EnterContinuousTimeMode,
        Instance::enter_continuous_time_mode,
    )
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    let f = Function::CompletedIntegratorStep;
    call(instance, f, |inst| {
        let enter = output_ref(f, "enterEventMode", enterEventMode)?;
        let terminate = output_ref(f, "terminateSimulation", terminateSimulation)?;
        *enter = inst.completed_integrator_step()?;
        *terminate = false;
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    call(instance, Function::SetTime, |inst| inst.set_time(time))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    let f = Function::SetContinuousStates;
    call(instance, f, |inst| {
        inst.check_size(f, Array::States, nContinuousStates)?;
        let x = input_slice(f, "continuousStates[]", continuousStates, nContinuousStates)?;
        inst.set_continuous_states(x)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    let f = Function::GetDerivatives;
    call(instance, f, |inst| {
        inst.check_size(f, Array::States, nContinuousStates)?;
        inst.get_derivatives(output_slice(
            f,
            "derivatives[]",
            derivatives,
            nContinuousStates,
        )?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: size_t,
) -> fmi3Status {
    let f = Function::GetEventIndicators;
    call(instance, f, |inst| {
        inst.check_size(f, Array::EventIndicators, nEventIndicators)?;
        inst.get_event_indicators(output_slice(
            f,
            "eventIndicators[]",
            eventIndicators,
            nEventIndicators,
        )?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    let f = Function::GetContinuousStates;
    call(instance, f, |inst| {
        inst.check_size(f, Array::States, nContinuousStates)?;
        inst.get_continuous_states(output_slice(
            f,
            "continuousStates[]",
            continuousStates,
            nContinuousStates,
        )?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    let f = Function::GetNominalsOfContinuousStates;
    call(instance, f, |inst| {
        inst.check_size(f, Array::States, nContinuousStates)?;
        inst.get_nominals(output_slice(f, "nominals[]", nominals, nContinuousStates)?)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut size_t,
) -> fmi3Status {
    let f = Function::GetNumberOfEventIndicators;
    call(instance, f, |inst| {
        *output_ref(f, "nEventIndicators", nEventIndicators)? =
            inst.number_of(Array::EventIndicators);
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    nContinuousStates: *mut size_t,
) -> fmi3Status {
    let f = Function::GetNumberOfContinuousStates;
    call(instance, f, |inst| {
        *output_ref(f, "nContinuousStates", nContinuousStates)? = inst.number_of(Array::States);
        Ok(Status::Ok)
    })
}
