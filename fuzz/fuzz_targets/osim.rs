//! A scaled OpenSim model (.osim): its bodies, joints and the leg's
//! segments read from it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use transfemoral_knee::osim::OsimModel;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    drop(OsimModel::parse(Path::new("fuzz.osim"), text));
});
