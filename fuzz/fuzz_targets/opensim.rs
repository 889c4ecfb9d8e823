//! OpenSim's text files, by the first byte: a .trc marker file, a .mot/.sto
//! storage, an ExternalLoads .xml.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use transfemoral_knee::opensim::{ExternalLoads, Storage, TrcFile};

fuzz_target!(|data: &[u8]| {
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    match kind % 3 {
        0 => drop(TrcFile::parse(Path::new("fuzz.trc"), text)),
        1 => drop(Storage::parse(Path::new("fuzz.mot"), text)),
        _ => drop(ExternalLoads::parse(Path::new("fuzz.xml"), text)),
    }
});
