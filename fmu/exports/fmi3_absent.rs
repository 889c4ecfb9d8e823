//! FMI 3.0's get and set of the types no model here has (every type but
//! Float64, Int32 and String: the layer refuses all but the empty call, naming the
//! variable's own type), and its clocks and Configuration Mode, which no
//! model here has either (refused with the flag that says so). Each export
//! is written out rather than made by a macro: cbindgen, which writes the
//! header that is compiled against `fmi3Functions.h`, does not expand
//! macros. The Safety contract of `fmi3.rs` holds here too.

#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)] // the contract of the exports, once

use super::boundary::*;
use super::fmi3::{get_values, not_provided, scalars, set_values};
use fmi_layer::abi3::*;
use fmi_layer::instance::Function;
use libc::size_t;

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Float32,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetFloat32, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetFloat32, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Float32,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetFloat32, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetFloat32, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Int8,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetInt8, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetInt8, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Int8,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetInt8, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetInt8, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetUInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3UInt8,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetUInt8, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetUInt8, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetUInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3UInt8,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetUInt8, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetUInt8, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Int16,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetInt16, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetInt16, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Int16,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetInt16, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetInt16, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetUInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3UInt16,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetUInt16, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetUInt16, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetUInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3UInt16,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetUInt16, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetUInt16, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetUInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3UInt32,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetUInt32, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetUInt32, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetUInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3UInt32,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetUInt32, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetUInt32, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Int64,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetInt64, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetInt64, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Int64,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetInt64, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetInt64, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetUInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3UInt64,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetUInt64, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetUInt64, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetUInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3UInt64,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetUInt64, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetUInt64, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Boolean,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    get_values(instance, Function::GetBoolean, arrays, |inst, vrs, _| {
        inst.access_other(Function::GetBoolean, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Boolean,
    nValues: size_t,
) -> fmi3Status {
    let arrays = (valueReferences, nValueReferences, values, nValues);
    set_values(instance, Function::SetBoolean, arrays, |inst, vrs, _| {
        inst.access_other(Function::SetBoolean, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    valueSizes: *mut size_t,
    values: *mut fmi3Binary,
    nValues: size_t,
) -> fmi3Status {
    let f = Function::GetBinary;
    call(instance, f, |inst| {
        scalars(f, nValueReferences, nValues)?;
        let vrs = input_slice(f, "valueReferences[]", valueReferences, nValueReferences)?;
        output_slice(f, "valueSizes[]", valueSizes, nValues)?;
        output_slice(f, "values[]", values, nValues)?;
        inst.access_other(f, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    valueSizes: *const size_t,
    values: *const fmi3Binary,
    nValues: size_t,
) -> fmi3Status {
    let f = Function::SetBinary;
    call(instance, f, |inst| {
        scalars(f, nValueReferences, nValues)?;
        let vrs = input_slice(f, "valueReferences[]", valueReferences, nValueReferences)?;
        input_slice(f, "valueSizes[]", valueSizes, nValues)?;
        input_slice(f, "values[]", values, nValues)?;
        inst.access_other(f, vrs)
    })
}

const NO_CLOCKS: &str =
    "this FMU has no clocks (its modelDescription.xml declares no <Clock> variable)";

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3GetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Clock,
) -> fmi3Status {
    not_provided(instance, "fmi3GetClock", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3SetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Clock,
) -> fmi3Status {
    not_provided(instance, "fmi3SetClock", NO_CLOCKS)
}

const NO_STRUCTURAL_PARAMETERS: &str =
    "this FMU has no structural parameters, so no Configuration Mode";

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    not_provided(
        instance,
        "fmi3EnterConfigurationMode",
        NO_STRUCTURAL_PARAMETERS,
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    not_provided(
        instance,
        "fmi3ExitConfigurationMode",
        NO_STRUCTURAL_PARAMETERS,
    )
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3GetIntervalDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    not_provided(instance, "fmi3GetIntervalDecimal", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3GetIntervalFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    counters: *mut fmi3UInt64,
    resolutions: *mut fmi3UInt64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    not_provided(instance, "fmi3GetIntervalFraction", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3GetShiftDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    shifts: *mut fmi3Float64,
) -> fmi3Status {
    not_provided(instance, "fmi3GetShiftDecimal", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3GetShiftFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    counters: *mut fmi3UInt64,
    resolutions: *mut fmi3UInt64,
) -> fmi3Status {
    not_provided(instance, "fmi3GetShiftFraction", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3SetIntervalDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    intervals: *const fmi3Float64,
) -> fmi3Status {
    not_provided(instance, "fmi3SetIntervalDecimal", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3SetIntervalFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    counters: *const fmi3UInt64,
    resolutions: *const fmi3UInt64,
) -> fmi3Status {
    not_provided(instance, "fmi3SetIntervalFraction", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3SetShiftDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    shifts: *const fmi3Float64,
) -> fmi3Status {
    not_provided(instance, "fmi3SetShiftDecimal", NO_CLOCKS)
}

#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi3SetShiftFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    counters: *const fmi3UInt64,
    resolutions: *const fmi3UInt64,
) -> fmi3Status {
    not_provided(instance, "fmi3SetShiftFraction", NO_CLOCKS)
}
