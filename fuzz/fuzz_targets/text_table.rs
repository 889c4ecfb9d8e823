//! The numeric text tables (`knee` reads kinematics and marker CSVs with
//! them) and a GaitPlayback record, which the `record` parameter reads.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use transfemoral_knee::playback::{Interpolation, Record};
use transfemoral_knee::text::read_numeric_table;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.csv");
    drop(read_numeric_table(path, text));
    if let Ok(record) = Record::parse(path, text) {
        // Played at, before and after its times, in every interpolation.
        let (a, b) = (record.start(), record.end());
        for t in [a - 1.0, a, 0.5 * (a + b), b, b + 1.0] {
            for i in [
                Interpolation::Hold,
                Interpolation::Linear,
                Interpolation::Cubic,
            ] {
                let _ = record.at(0, t, i);
            }
        }
    }
});
