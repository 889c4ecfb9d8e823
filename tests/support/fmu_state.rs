//! Shared by the FMU crates' random call sequences: an instance's FMU state
//! serialized, read back into a fresh instance of the same interface, and
//! serialized again from there (as read, and once more after
//! fmi2SetFMUstate and fmi2GetFMUstate) gives the same bytes. Included by
//! path into each test crate; the FMI functions are the including crate's
//! (`super::*`: its FMU library's exports and the layer's C types).

use super::*;

/// The check for instance `c` in `state` (for messages); `fresh` is a new
/// instance of the same interface, freed here.
pub(crate) fn round_trips_exactly(
    c: fmi2Component,
    fresh: fmi2Component,
    state: &dyn std::fmt::Debug,
) -> Result<(), TestCaseError> {
    // SAFETY: live instances; every buffer has the stated length; each
    // state is freed once by the instance that made it.
    unsafe {
        let serialized = |c: fmi2Component, s: fmi2FMUstate| -> Result<Vec<u8>, TestCaseError> {
            let mut size = 0usize;
            prop_assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), 0);
            let mut bytes = vec![0 as fmi2Byte; size];
            prop_assert_eq!(fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), 0);
            Ok(bytes.iter().map(|&b| b as u8).collect())
        };
        let mut saved = std::ptr::null_mut();
        prop_assert_eq!(fmi2GetFMUstate(c, &mut saved), 0, "in {:?}", state);
        let bytes = serialized(c, saved);
        fmi2FreeFMUstate(c, &mut saved);
        let bytes = bytes?;
        let mut back = std::ptr::null_mut();
        let status = fmi2DeSerializeFMUstate(fresh, bytes.as_ptr().cast(), bytes.len(), &mut back);
        let outcome = (|| {
            prop_assert_eq!(status, 0, "a state in {:?} was not read back", state);
            prop_assert_eq!(&serialized(fresh, back)?, &bytes);
            prop_assert_eq!(fmi2SetFMUstate(fresh, back), 0);
            let mut again = std::ptr::null_mut();
            prop_assert_eq!(fmi2GetFMUstate(fresh, &mut again), 0);
            let again_bytes = serialized(fresh, again);
            fmi2FreeFMUstate(fresh, &mut again);
            prop_assert_eq!(&again_bytes?, &bytes);
            Ok(())
        })();
        if !back.is_null() {
            fmi2FreeFMUstate(fresh, &mut back);
        }
        fmi2FreeInstance(fresh);
        outcome
    }
}
