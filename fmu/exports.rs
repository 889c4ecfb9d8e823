//! The FMI 2.0 C ABI: every function of the standard (common, Model Exchange
//! and Co-Simulation) with its exact signature, for the model the FMU crate
//! that includes this file exports (its `crate::ExportedModel`), and nothing
//! else.
//!
//! One source file for every FMU crate (`fmu/knee`, `fmu/gait-playback`),
//! compiled into each as its module `exports`: the C names exist only in the
//! shared libraries that ship, never in the `transfemoral_knee` library, so
//! a Rust or Python user of the library links no FMI symbols.
//!
//! The only code with `unsafe`. Each export converts its raw pointers with
//! NULL-checked helpers and calls the instance
//! (`transfemoral_knee::fmi::instance`) inside one panic boundary
//! ([`call`]); a panic never crosses into the importer. No export decides
//! anything of FMI or of the model. Specification:
//! <https://fmi-standard.org/docs/2.0.4/>.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use libc::{c_char, size_t};
use std::ffi::{CStr, CString};
use std::panic::{AssertUnwindSafe, catch_unwind};
use transfemoral_knee::fmi::abi::*;
use transfemoral_knee::fmi::instance::{
    CallResult, Failure, Function, Instance as GenericInstance, InterfaceType, Logger, ModelState,
    SavedState, Status,
};
use transfemoral_knee::fmi::model::Model;

const fmi2OK: fmi2Status = Status::Ok as fmi2Status;
const fmi2Error: fmi2Status = Status::Error as fmi2Status;
const fmi2Fatal: fmi2Status = Status::Fatal as fmi2Status;

/// Marks live instances and FMU states, to catch foreign or freed pointers.
const COMPONENT_MAGIC: u64 = 0x544b_4e45_455f_494e; // "TKNEE_IN"
const STATE_MAGIC: u64 = 0x544b_4e45_455f_5354; // "TKNEE_ST"

/// The model this library exports (one per FMU library).
type Exported = crate::ExportedModel;
type Instance = GenericInstance<Exported>;

struct Component {
    magic: u64,
    instance: Instance,
}

struct StateBox {
    magic: u64,
    saved: SavedState<Exported>,
}

/// A message for a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The panic boundary and dispatcher of every instance function: checks the
/// component pointer, the interface and the state machine, runs `body`,
/// logs a failure through the importer's logger and returns its status.
///
/// Inlined into every export: on success it is the pointer and state
/// checks around `body`; tracing, failures and panics are out of line
/// ([`traced`], [`failed`]), so that they add nothing to the call's frame.
#[inline(always)]
fn call(
    c: fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance) -> CallResult,
) -> fmi2Status {
    let Some(component) = component(c) else {
        return fmi2Error;
    };
    let instance = &mut component.instance;
    if !instance.may_call(f) {
        return refuse(instance, f);
    }
    // The status is passed out through a local rather than in the unwind
    // result, which then stays a pointer: on success nothing else moves.
    let mut status = fmi2OK;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if instance.tracing() {
            traced(instance, f);
        }
        status = match body(instance) {
            Ok(ok) => ok as fmi2Status,
            Err(failure) => failed(instance, failure),
        };
    }));
    match outcome {
        Ok(()) => status,
        Err(payload) => panicked(instance, f, payload),
    }
}

/// The call trace (category logAll).
#[cold]
#[inline(never)]
fn traced(instance: &mut Instance, f: Function) {
    instance.trace(f.name());
}

/// A call that failed: logged; its status.
#[cold]
#[inline(never)]
fn failed(instance: &mut Instance, failure: Failure) -> fmi2Status {
    instance.log(failure.status, &failure.message);
    failure.status as fmi2Status
}

/// A call that panicked: the instance becomes fatal and says why.
#[cold]
#[inline(never)]
fn panicked(
    instance: &mut Instance,
    f: Function,
    payload: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    instance.set_fatal();
    // Inside a panic boundary too: nothing here may unwind into the importer.
    let logged = catch_unwind(AssertUnwindSafe(move || {
        let text = panic_text(payload.as_ref());
        drop(payload);
        instance.log(
            Status::Fatal,
            &format!(
                "{}: internal error ({text}); the instance is unusable, free it",
                f.name()
            ),
        );
    }));
    // A second payload (a panic while logging the first) is leaked rather than dropped.
    if let Err(payload) = logged {
        std::mem::forget(payload);
    }
    fmi2Fatal
}

/// A call the state machine or the interface does not allow: logged and
/// refused (fmi2Fatal after a fatal error, fmi2Error otherwise).
#[cold]
#[inline(never)]
fn refuse(instance: &mut Instance, f: Function) -> fmi2Status {
    // Inside a panic boundary too: nothing here may unwind into the importer.
    catch_unwind(AssertUnwindSafe(|| {
        if instance.state() == ModelState::Fatal {
            instance.log(
                Status::Fatal,
                &format!(
                    "{}: the instance had a fatal error before; only fmi2FreeInstance is possible",
                    f.name()
                ),
            );
            return fmi2Fatal;
        }
        if instance.tracing() {
            instance.trace(f.name());
        }
        let failure = instance.refusal(f);
        instance.log(failure.status, &failure.message);
        failure.status as fmi2Status
    }))
    .unwrap_or_else(|_| {
        instance.set_fatal();
        fmi2Fatal
    })
}

/// The instance behind a component pointer, or None for NULL or a foreign pointer.
fn component<'a>(c: fmi2Component) -> Option<&'a mut Component> {
    if c.is_null() || (c as usize) % std::mem::align_of::<Component>() != 0 {
        return None;
    }
    // SAFETY: a non-NULL, aligned fmi2Component was returned by
    // fmi2Instantiate (the FMI contract) and is valid until fmi2FreeInstance;
    // the magic check catches a stale or foreign pointer in most cases.
    let component = unsafe { &mut *(c as *mut Component) };
    (component.magic == COMPONENT_MAGIC).then_some(component)
}

#[cold]
fn null_array(f: Function, what: &str, n: size_t) -> Failure {
    Failure::error(format!(
        "{}: {what} is NULL but its length is {n}",
        f.name()
    ))
}

/// An input array of `n` elements; NULL is allowed only when `n == 0`.
fn input_slice<'a, T>(f: Function, what: &str, ptr: *const T, n: size_t) -> CallResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(null_array(f, what, n));
    }
    // SAFETY: the importer passes an array of n elements (FMI contract),
    // checked non-NULL above; it outlives this call.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// An output array of `n` elements; NULL is allowed only when `n == 0`.
fn output_slice<'a, T>(f: Function, what: &str, ptr: *mut T, n: size_t) -> CallResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(null_array(f, what, n));
    }
    // SAFETY: the importer passes a writable array of n elements (FMI
    // contract), checked non-NULL above; it outlives this call.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A writable single value; NULL is an error naming the argument.
fn output_ref<'a, T>(f: Function, what: &str, ptr: *mut T) -> CallResult<&'a mut T> {
    if ptr.is_null() {
        return Err(Failure::error(format!("{}: {what} is NULL", f.name())));
    }
    // SAFETY: non-NULL pointer to a writable T supplied by the importer.
    Ok(unsafe { &mut *ptr })
}

/// A C string argument, or an error naming it when NULL.
fn c_str(f: Function, what: &str, ptr: fmi2String) -> CallResult<String> {
    if ptr.is_null() {
        return Err(Failure::error(format!("{}: {what} is NULL", f.name())));
    }
    // SAFETY: a non-NULL fmi2String is a NUL-terminated string (FMI contract).
    Ok(unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned())
}

fn state_box<'a>(f: Function, ptr: fmi2FMUstate) -> CallResult<&'a mut StateBox> {
    if ptr.is_null() {
        return Err(Failure::error(format!("{}: FMUstate is NULL", f.name())));
    }
    if (ptr as usize) % std::mem::align_of::<StateBox>() != 0 {
        return Err(Failure::error(format!(
            "{}: FMUstate was not created by this FMU",
            f.name()
        )));
    }
    // SAFETY: a non-NULL fmi2FMUstate comes from fmi2GetFMUstate or
    // fmi2DeSerializeFMUstate of this FMU and lives until fmi2FreeFMUstate.
    let state = unsafe { &mut *(ptr as *mut StateBox) };
    if state.magic != STATE_MAGIC {
        return Err(Failure::error(format!(
            "{}: FMUstate was not created by this FMU or was freed",
            f.name()
        )));
    }
    Ok(state)
}

fn new_state(saved: SavedState<Exported>) -> fmi2FMUstate {
    Box::into_raw(Box::new(StateBox {
        magic: STATE_MAGIC,
        saved,
    })) as fmi2FMUstate
}

fn bool_arg(b: fmi2Boolean) -> bool {
    b != fmi2False
}

/// The logger bridge: calls the importer's logger with `"%s"` and the text.
fn make_logger(functions: &fmi2CallbackFunctions, instance_name: &str) -> Logger {
    let logger = functions.logger;
    let environment = functions.componentEnvironment as usize;
    let name = CString::new(instance_name.replace('\0', " ")).expect("no NUL left");
    Box::new(move |status: Status, category: &str, message: &str| {
        let Some(log) = logger else { return };
        let category = CString::new(category).expect("category names have no NUL");
        let message = CString::new(message.replace('\0', " ")).expect("no NUL left");
        // SAFETY: the logger and environment were supplied by the importer
        // in fmi2Instantiate and stay valid for the instance's life; all
        // strings are NUL-terminated and live across the call.
        unsafe {
            log(
                environment as fmi2ComponentEnvironment,
                name.as_ptr(),
                status as fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    })
}

// ---------------------------------------------------------------------------
// Common functions (FMI 2.0 section 2.1)
// ---------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: size_t,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetDebugLogging;
    call(c, f, |inst| {
        let pointers = input_slice(f, "categories[]", categories, nCategories)?;
        let mut names = Vec::with_capacity(pointers.len());
        for (i, &p) in pointers.iter().enumerate() {
            names.push(c_str(f, &format!("categories[{i}]"), p)?);
        }
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        inst.set_debug_logging(bool_arg(loggingOn), &names)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let outcome = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL pointer to the importer's callback struct, valid
        // for this call; the function pointers it holds stay valid for the
        // instance's life (FMI contract).
        let functions = unsafe { &*functions };
        let name = if instanceName.is_null() {
            None
        } else {
            // SAFETY: non-NULL NUL-terminated string (FMI contract).
            Some(
                unsafe { CStr::from_ptr(instanceName) }
                    .to_string_lossy()
                    .into_owned(),
            )
        };
        let mut log = make_logger(functions, name.as_deref().unwrap_or("(NULL)"));
        let mut fail = |message: String| {
            log(Status::Error, "logStatusError", &message);
            std::ptr::null_mut()
        };
        let Some(name) = name else {
            return fail("fmi2Instantiate: instanceName is NULL".into());
        };
        if name.trim().is_empty() {
            return fail(format!(
                "fmi2Instantiate: instanceName {name:?} is empty: FMI 2.0 requires a non-empty name, which the FMU uses in its messages"
            ));
        }
        let interface = match fmuType {
            0 => InterfaceType::ModelExchange,
            1 => InterfaceType::CoSimulation,
            other => {
                return fail(format!(
                    "fmi2Instantiate: fmuType = {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ));
            }
        };
        if fmuGUID.is_null() {
            return fail("fmi2Instantiate: fmuGUID is NULL".into());
        }
        // SAFETY: non-NULL NUL-terminated string (FMI contract).
        let guid = unsafe { CStr::from_ptr(fmuGUID) }
            .to_string_lossy()
            .into_owned();
        let expected = Exported::guid();
        if guid != expected {
            return fail(format!(
                "fmi2Instantiate: fmuGUID {guid} does not match this binary's GUID {expected}: the modelDescription.xml and the binary are from different builds"
            ));
        }
        if let Some(why) =
            transfemoral_knee::fmi::instance::interface_refusal::<Exported>(interface)
        {
            return fail(why);
        }
        // The resources folder (None when the importer gives no file URI;
        // a model that needs it says so).
        let resources = if fmuResourceLocation.is_null() {
            None
        } else {
            // SAFETY: non-NULL NUL-terminated string (FMI contract).
            let uri = unsafe { CStr::from_ptr(fmuResourceLocation) }.to_string_lossy();
            transfemoral_knee::fmi::resources::resource_path(&uri)
        };
        let model = match Exported::instantiate(resources.as_deref()) {
            Ok(model) => model,
            Err(why) => return fail(format!("fmi2Instantiate: {why}")),
        };
        let instance = Instance::with_model(&name, interface, bool_arg(loggingOn), log, model);
        Box::into_raw(Box::new(Component {
            magic: COMPONENT_MAGIC,
            instance,
        })) as fmi2Component
    });
    outcome.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let status = call(c, Function::FreeInstance, |_| Ok(Status::Ok));
    if status == fmi2OK {
        let component = component(c).expect("checked by call");
        component.magic = 0;
        // SAFETY: c came from Box::into_raw in fmi2Instantiate and, with its
        // magic cleared, is never used again by this FMU.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    call(c, Function::SetupExperiment, |inst| {
        inst.setup_experiment(
            bool_arg(toleranceDefined).then_some(tolerance),
            startTime,
            bool_arg(stopTimeDefined).then_some(stopTime),
        )
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::EnterInitializationMode,
        Instance::enter_initialization_mode,
    )
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::ExitInitializationMode,
        Instance::exit_initialization_mode,
    )
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, Function::Terminate, Instance::terminate)
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, Function::Reset, Instance::reset)
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetReal;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let values = output_slice(f, "value[]", value, nvr)?;
        inst.get_real(vrs, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = Function::GetInteger;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let values = output_slice(f, "value[]", value, nvr)?;
        inst.get_integer(vrs, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::GetBoolean;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        output_slice(f, "value[]", value, nvr)?;
        inst.access_other(f, vrs)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = Function::GetString;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        output_slice(f, "value[]", value, nvr)?;
        inst.access_other(f, vrs)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = Function::SetReal;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let values = input_slice(f, "value[]", value, nvr)?;
        inst.set_real(vrs, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2Integer,
) -> fmi2Status {
    let f = Function::SetInteger;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let values = input_slice(f, "value[]", value, nvr)?;
        inst.set_integer(vrs, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let f = Function::SetBoolean;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        input_slice(f, "value[]", value, nvr)?;
        inst.access_other(f, vrs)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetString;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        input_slice(f, "value[]", value, nvr)?;
        inst.access_other(f, vrs)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::GetFMUstate;
    call(c, f, |inst| {
        let slot = output_ref(f, "FMUstate", FMUstate)?;
        let saved = inst.get_fmu_state();
        if slot.is_null() {
            *slot = new_state(saved);
        } else {
            // An existing state is overwritten (FMI 2.0 section 2.1.8).
            state_box(f, *slot)?.saved = saved;
        }
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    let f = Function::SetFMUstate;
    call(c, f, |inst| {
        let saved = state_box(f, FMUstate)?.saved.clone();
        inst.set_fmu_state(&saved)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::FreeFMUstate;
    call(c, f, |_| {
        let slot = output_ref(f, "FMUstate", FMUstate)?;
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        let state = state_box(f, *slot)?;
        state.magic = 0;
        // SAFETY: the pointer came from Box::into_raw in new_state and its
        // magic was valid; it is cleared and the importer's pointer set to NULL.
        drop(unsafe { Box::from_raw(*slot as *mut StateBox) });
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut size_t,
) -> fmi2Status {
    let f = Function::SerializedFMUstateSize;
    call(c, f, |inst| {
        state_box(f, FMUstate)?;
        *output_ref(f, "size", size)? = inst.serialized_size();
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: size_t,
) -> fmi2Status {
    let f = Function::SerializeFMUstate;
    call(c, f, |inst| {
        let state = state_box(f, FMUstate)?;
        let bytes = inst.serialize(&state.saved);
        if size < bytes.len() {
            return Err(Failure::error(format!(
                "fmi2SerializeFMUstate: size = {size} is too small: the state needs {} bytes (fmi2SerializedFMUstateSize)",
                bytes.len()
            )));
        }
        let out = output_slice(
            f,
            "serializedState[]",
            serializedState as *mut u8,
            bytes.len(),
        )?;
        out.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: size_t,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::DeSerializeFMUstate;
    call(c, f, |inst| {
        let bytes = input_slice(f, "serializedState[]", serializedState as *const u8, size)?;
        let slot = output_ref(f, "FMUstate", FMUstate)?;
        let saved = inst.deserialize(bytes)?;
        if slot.is_null() {
            *slot = new_state(saved);
        } else {
            state_box(f, *slot)?.saved = saved;
        }
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: size_t,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: size_t,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetDirectionalDerivative;
    call(c, f, |inst| {
        let unknowns = input_slice(f, "vUnknown_ref[]", vUnknown_ref, nUnknown)?;
        let knowns = input_slice(f, "vKnown_ref[]", vKnown_ref, nKnown)?;
        let dv_known = input_slice(f, "dvKnown[]", dvKnown, nKnown)?;
        let dv_unknown = output_slice(f, "dvUnknown[]", dvUnknown, nUnknown)?;
        inst.get_directional_derivative(unknowns, knowns, dv_known, dv_unknown)
    })
}

// ---------------------------------------------------------------------------
// Model Exchange (FMI 2.0 chapter 3): no continuous states, no event indicators
// ---------------------------------------------------------------------------

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    call(c, Function::EnterEventMode, Instance::enter_event_mode)
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    fmi2eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = Function::NewDiscreteStates;
    call(c, f, |_| {
        let info = output_ref(f, "fmi2eventInfo", fmi2eventInfo)?;
        *info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::EnterContinuousTimeMode,
        Instance::enter_continuous_time_mode,
    )
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::CompletedIntegratorStep;
    call(c, f, |_| {
        let enter = output_ref(f, "enterEventMode", enterEventMode)?;
        let terminate = output_ref(f, "terminateSimulation", terminateSimulation)?;
        *enter = fmi2False;
        *terminate = fmi2False;
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    call(c, Function::SetTime, |inst| inst.set_time(time))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::SetContinuousStates;
    call(c, f, |inst| inst.check_no_states(f, "nx", nx))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetDerivatives;
    call(c, f, |inst| inst.check_no_states(f, "nx", nx))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: size_t,
) -> fmi2Status {
    let f = Function::GetEventIndicators;
    call(c, f, |inst| inst.check_no_states(f, "ni", ni))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetContinuousStates;
    call(c, f, |inst| inst.check_no_states(f, "nx", nx))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    let f = Function::GetNominalsOfContinuousStates;
    call(c, f, |inst| inst.check_no_states(f, "nx", nx))
}

// ---------------------------------------------------------------------------
// Co-Simulation (FMI 2.0 chapter 4)
// ---------------------------------------------------------------------------

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = Function::SetRealInputDerivatives;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let orders = input_slice(f, "order[]", order, nvr)?;
        let values = input_slice(f, "value[]", value, nvr)?;
        inst.set_real_input_derivatives(vrs, orders, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetRealOutputDerivatives;
    call(c, f, |inst| {
        let vrs = input_slice(f, "vr[]", vr, nvr)?;
        let orders = input_slice(f, "order[]", order, nvr)?;
        let values = output_slice(f, "value[]", value, nvr)?;
        inst.get_real_output_derivatives(vrs, orders, values)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
#[allow(unused_variables)] // unused arguments keep their standard names in the header
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    call(c, Function::DoStep, |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // The state table allows no state (steps are synchronous): always an
    // illegal call, reported by `call`.
    call(c, Function::CancelStep, |_| Ok(Status::Ok))
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let f = Function::GetStatus;
    call(c, f, |inst| {
        let out = output_ref(f, "value", value)?;
        *out = inst.get_status(s)? as fmi2Status;
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetRealStatus;
    call(c, f, |inst| {
        let out = output_ref(f, "value", value)?;
        *out = inst.get_real_status(s)?;
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = Function::GetIntegerStatus;
    call(c, f, |inst| {
        let out = output_ref(f, "value", value)?;
        *out = inst.get_integer_status(s)?;
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::GetBooleanStatus;
    call(c, f, |inst| {
        let out = output_ref(f, "value", value)?;
        *out = inst.get_boolean_status(s)? as fmi2Boolean;
        Ok(Status::Ok)
    })
}

/// # Safety
/// The FMI 2.0 calling contract: `c` comes from `fmi2Instantiate` and is not
/// freed; every pointer is NULL or valid for its stated length.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = Function::GetStringStatus;
    call(c, f, |inst| {
        let out = output_ref(f, "value", value)?;
        *out = inst.get_string_status(s)?.as_ptr();
        Ok(Status::Ok)
    })
}

// The importer-side function types above are the exports' own types.
const _: fmi2InstantiateTYPE = fmi2Instantiate;
const _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
const _: fmi2ComponentFunctionTYPE = fmi2EnterInitializationMode;
const _: fmi2ComponentFunctionTYPE = fmi2ExitInitializationMode;
const _: fmi2ComponentFunctionTYPE = fmi2Terminate;
const _: fmi2ComponentFunctionTYPE = fmi2EnterContinuousTimeMode;
const _: fmi2SetRealTYPE = fmi2SetReal;
const _: fmi2GetRealTYPE = fmi2GetReal;
const _: fmi2DoStepTYPE = fmi2DoStep;
const _: fmi2SetTimeTYPE = fmi2SetTime;
const _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
