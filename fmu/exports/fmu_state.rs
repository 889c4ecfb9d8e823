//! The instance's release and the FMU-state functions, shared by FMI 2.0's
//! and FMI 3.0's exports: the two versions differ only in the functions'
//! names (fmi2GetFMUstate, fmi3GetFMUState), and their pointers are the
//! same C types (`void *`). The module's Safety contract holds here too.

use super::boundary::*;
use super::{Function, Status};
use fmi_layer::instance::Failure;
use libc::{c_void, size_t};

/// fmi2FreeInstance, fmi3FreeInstance: the instance is released if the
/// pointer is one of this library's live instances.
pub(super) fn free_component(c: *mut c_void, f: Function) {
    let status = call(c, f, |_| Ok(Status::Ok));
    if status == Status::Ok as i32 {
        let component = component(c).expect("checked by call");
        component.magic = 0;
        // SAFETY: c came from Box::into_raw at instantiation and, with its
        // magic cleared, is never used again by this FMU.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

pub(super) fn get_fmu_state(c: *mut c_void, slot: *mut *mut c_void) -> i32 {
    let f = Function::GetFMUstate;
    call(c, f, |inst| {
        let slot = output_ref(f, "FMUstate", slot)?;
        let saved = inst.get_fmu_state();
        if slot.is_null() {
            *slot = new_state(saved);
        } else {
            // An existing state is overwritten (FMI 2.0 section 2.1.8, FMI
            // 3.0 section 2.3.5).
            state_box(f, *slot)?.saved = saved;
        }
        Ok(Status::Ok)
    })
}

pub(super) fn set_fmu_state(c: *mut c_void, state: *mut c_void) -> i32 {
    let f = Function::SetFMUstate;
    call(c, f, |inst| {
        let saved = state_box(f, state)?.saved.clone();
        inst.set_fmu_state(&saved)
    })
}

pub(super) fn free_fmu_state(c: *mut c_void, slot: *mut *mut c_void) -> i32 {
    let f = Function::FreeFMUstate;
    call(c, f, |_| {
        let slot = output_ref(f, "FMUstate", slot)?;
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

pub(super) fn serialized_fmu_state_size(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut size_t,
) -> i32 {
    let f = Function::SerializedFMUstateSize;
    call(c, f, |inst| {
        state_box(f, state)?;
        *output_ref(f, "size", size)? = inst.serialized_size();
        Ok(Status::Ok)
    })
}

pub(super) fn serialize_fmu_state(
    c: *mut c_void,
    state: *mut c_void,
    serialized: *mut u8,
    size: size_t,
) -> i32 {
    let f = Function::SerializeFMUstate;
    call(c, f, |inst| {
        let state = state_box(f, state)?;
        let bytes = inst.serialize(&state.saved);
        if size < bytes.len() {
            return Err(Failure::error(format!(
                "{}: size = {size} is too small: the state needs {} bytes ({})",
                f.name(),
                bytes.len(),
                Function::SerializedFMUstateSize.name()
            )));
        }
        let out = output_slice(f, "serializedState[]", serialized, bytes.len())?;
        out.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}

pub(super) fn deserialize_fmu_state(
    c: *mut c_void,
    serialized: *const u8,
    size: size_t,
    slot: *mut *mut c_void,
) -> i32 {
    let f = Function::DeSerializeFMUstate;
    call(c, f, |inst| {
        let bytes = input_slice(f, "serializedState[]", serialized, size)?;
        let slot = output_ref(f, "FMUstate", slot)?;
        let saved = inst.deserialize(bytes)?;
        if slot.is_null() {
            *slot = new_state(saved);
        } else {
            state_box(f, *slot)?.saved = saved;
        }
        Ok(Status::Ok)
    })
}
